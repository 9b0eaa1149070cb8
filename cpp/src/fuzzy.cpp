// Behaviour identification (paper section 3.2, eq. 9) and the fuzzy logic controller
// (section 3.3, Table 1).
//
// Each input is fuzzified by three piecewise-linear terms over breakpoints lo < mid < hi:
// a left shoulder (1 up to lo, 0 from mid), a triangle (0 at lo and hi, 1 at mid) and a right
// shoulder (0 up to mid, 1 from hi). At most two adjacent terms are non-zero and they sum to 1.
// The nine rules of Table 1 fire with strength min(mu_sigma, mu_sigma_dot); W_field is the
// strength-weighted average of their singleton outputs. Since both partitions sum to 1, at
// least one rule has strength >= 1/2 and the average is always defined.
#include "hpso/fuzzy.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>
#include <string>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace hpso {

namespace {

// Throws unless lo < mid < hi (all finite), naming the fields.
void require_increasing(double lo, double mid, double hi, const char* lo_name,
                        const char* mid_name, const char* hi_name) {
    require_finite(lo, lo_name);
    require_finite(mid, mid_name);
    require_finite(hi, hi_name);
    const auto fail = [](const char* a, double va, const char* b, double vb) {
        std::ostringstream os;
        os << a << " (" << va << ") must be less than " << b << " (" << vb << ")";
        throw InvalidArgument(os.str());
    };
    if (!(lo < mid)) fail(lo_name, lo, mid_name, mid);
    if (!(mid < hi)) fail(mid_name, mid, hi_name, hi);
}

// Degrees of the left shoulder, triangle and right shoulder at x (see the file header).
std::array<double, 3> three_terms(double x, double lo, double mid, double hi) {
    if (x <= lo) return {1.0, 0.0, 0.0};
    if (x >= hi) return {0.0, 0.0, 1.0};
    if (x <= mid) {
        const double rise = (x - lo) / (mid - lo);
        return {1.0 - rise, rise, 0.0};
    }
    const double rise = (x - mid) / (hi - mid);
    return {0.0, 1.0 - rise, rise};
}

// Output terms, indices into the singletons (w_S, w_M, w_B).
constexpr std::size_t Small = 0, Medium = 1, Big = 2;

// Table 1: the output term for sigma row i (S, M, B) and sigma_dot column j (N, Z, P).
constexpr std::size_t kRules[3][3] = {
    {Small, Small, Medium},  // sigma S
    {Small, Medium, Big},    // sigma M
    {Medium, Big, Big},      // sigma B
};

}  // namespace

void FuzzyConfig::validate() const {
    require_finite(w_big, "w_big");
    if (!(w_big >= 0.5 && w_big <= 1.0)) {
        std::ostringstream os;
        os << "w_big must be in [0.5, 1], got " << w_big;
        throw InvalidArgument(os.str());
    }
    require_increasing(sigma_small, sigma_medium, sigma_big, "sigma_small", "sigma_medium",
                       "sigma_big");
    require_increasing(sigma_dot_negative, sigma_dot_zero, sigma_dot_positive,
                       "sigma_dot_negative", "sigma_dot_zero", "sigma_dot_positive");
}

namespace {

// The memberships of finite inputs under a valid config.
FuzzyMemberships memberships_of(double sigma_ratio, double sigma_dot_ratio,
                                const FuzzyConfig& config) {
    FuzzyMemberships m;
    m.sigma = three_terms(sigma_ratio, config.sigma_small, config.sigma_medium, config.sigma_big);
    m.sigma_dot = three_terms(sigma_dot_ratio, config.sigma_dot_negative, config.sigma_dot_zero,
                              config.sigma_dot_positive);
    return m;
}

// W_field from the memberships (Table 1, weighted-average defuzzification).
double w_field_of(const FuzzyMemberships& m, const FuzzyConfig& config) {
    const std::array<double, 3> singleton = {config.w_small(), FuzzyConfig::w_medium,
                                             config.w_big};
    // A rule of strength 0 adds +0 to both sums, which leaves them as they are (both start at
    // +0 and only grow), so only the at most two by two rules of non-zero terms are summed,
    // in the same order.
    double weighted = 0.0, total = 0.0;
    for (std::size_t i = 0; i < 3; ++i) {
        if (m.sigma[i] == 0.0) continue;
        for (std::size_t j = 0; j < 3; ++j) {
            if (m.sigma_dot[j] == 0.0) continue;
            const double strength = std::min(m.sigma[i], m.sigma_dot[j]);  // rule (i, j), Table 1
            weighted += strength * singleton[kRules[i][j]];
            total += strength;
        }
    }
    return weighted / total;  // weighted-average defuzzification; total >= 1/2
}

}  // namespace

FuzzyMemberships fuzzy_memberships(double sigma_ratio, double sigma_dot_ratio,
                                   const FuzzyConfig& config) {
    config.validate();
    require_finite(sigma_ratio, "sigma_ratio");
    require_finite(sigma_dot_ratio, "sigma_dot_ratio");
    return memberships_of(sigma_ratio, sigma_dot_ratio, config);
}

double fuzzy_w_field(double sigma_ratio, double sigma_dot_ratio, const FuzzyConfig& config) {
    return w_field_of(fuzzy_memberships(sigma_ratio, sigma_dot_ratio, config), config);
}

double fuzzy_w_field_validated(double sigma_ratio, double sigma_dot_ratio,
                               const FuzzyConfig& config) {
    if (!std::isfinite(sigma_ratio) || !std::isfinite(sigma_dot_ratio)) {
        return fuzzy_w_field(sigma_ratio, sigma_dot_ratio, config);  // throws, naming it
    }
    return w_field_of(memberships_of(sigma_ratio, sigma_dot_ratio, config), config);
}

namespace {

// Section 3.2: sigma(t) = sum over coordinates of the population standard deviation across
// particles, each in two passes (mean, then squared deviations) for accuracy, every sum over
// the particles in particle order. spread_of_column adds column c's deviation to `spread`.
double spread_of_column(const double* positions, std::size_t rows, std::size_t cols,
                        std::size_t c, double spread) {
    double mean = 0.0, squares = 0.0;
    for (std::size_t p = 0; p < rows; ++p) mean += positions[p * cols + c];
    mean /= static_cast<double>(rows);
    for (std::size_t p = 0; p < rows; ++p) {
        const double d = positions[p * cols + c] - mean;
        squares += d * d;
    }
    return spread + std::sqrt(squares / static_cast<double>(rows));
}

#if defined(__SSE2__)
// The same for the 2 Pairs columns from c0 at once, two to a vector held in registers all
// through both passes: each lane does a column's operations in the scalar order (the same
// doubles), and the deviations join `spread` in column order.
template <int Pairs>
double spread_of_pairs(const double* positions, std::size_t rows, std::size_t cols,
                       std::size_t c0, double spread) {
    __m128d mean[Pairs], squares[Pairs];
    for (int k = 0; k < Pairs; ++k) mean[k] = squares[k] = _mm_setzero_pd();
    for (std::size_t p = 0; p < rows; ++p) {
        const double* row = positions + p * cols + c0;
        for (int k = 0; k < Pairs; ++k) mean[k] = _mm_add_pd(mean[k], _mm_loadu_pd(row + 2 * k));
    }
    const __m128d n = _mm_set1_pd(static_cast<double>(rows));
    for (int k = 0; k < Pairs; ++k) mean[k] = _mm_div_pd(mean[k], n);
    for (std::size_t p = 0; p < rows; ++p) {
        const double* row = positions + p * cols + c0;
        for (int k = 0; k < Pairs; ++k) {
            const __m128d d = _mm_sub_pd(_mm_loadu_pd(row + 2 * k), mean[k]);
            squares[k] = _mm_add_pd(squares[k], _mm_mul_pd(d, d));
        }
    }
    for (int k = 0; k < Pairs; ++k) {
        const __m128d deviation = _mm_sqrt_pd(_mm_div_pd(squares[k], n));
        spread += _mm_cvtsd_f64(deviation);
        spread += _mm_cvtsd_f64(_mm_unpackhi_pd(deviation, deviation));
    }
    return spread;
}
#endif

}  // namespace

double swarm_spread(const double* positions, int particles, int coordinates) {
    if (particles < 1) {
        throw InvalidArgument("particles must be at least 1, got " + std::to_string(particles));
    }
    if (coordinates < 0) {
        throw InvalidArgument("coordinates must be >= 0, got " + std::to_string(coordinates));
    }
    if (coordinates == 0) return 0.0;
    if (positions == nullptr) throw InvalidArgument("positions must not be null");
    const auto rows = static_cast<std::size_t>(particles);
    const auto cols = static_cast<std::size_t>(coordinates);
    // A non-finite position makes the sum non-finite; only then are the positions searched
    // for the culprit.
    double spread = 0.0;
    std::size_t c = 0;
#if defined(__SSE2__)
    // 14 columns a pass (the H-PSO default's D; the 16 vector registers hold their means and
    // squares) while there are as many, then the remaining pairs in one pass.
    for (; c + 14 <= cols; c += 14) spread = spread_of_pairs<7>(positions, rows, cols, c, spread);
    switch ((cols - c) / 2) {
        case 6: spread = spread_of_pairs<6>(positions, rows, cols, c, spread); break;
        case 5: spread = spread_of_pairs<5>(positions, rows, cols, c, spread); break;
        case 4: spread = spread_of_pairs<4>(positions, rows, cols, c, spread); break;
        case 3: spread = spread_of_pairs<3>(positions, rows, cols, c, spread); break;
        case 2: spread = spread_of_pairs<2>(positions, rows, cols, c, spread); break;
        case 1: spread = spread_of_pairs<1>(positions, rows, cols, c, spread); break;
        default: break;
    }
    c += 2 * ((cols - c) / 2);
#endif
    for (; c < cols; ++c) spread = spread_of_column(positions, rows, cols, c, spread);
    if (!std::isfinite(spread)) {
        for (std::size_t k = 0; k < rows * cols; ++k) {
            if (!std::isfinite(positions[k])) {
                std::ostringstream os;
                os << "positions must be finite, got " << positions[k] << " at particle "
                   << k / cols << ", coordinate " << k % cols;
                throw InvalidArgument(os.str());
            }
        }
    }
    return spread;
}

FuzzyInputs behaviour_inputs(double sigma, double sigma_prev, double sigma0) {
    // Checked inline, as every iteration of a fuzzy plan calls this; a bad value is named by
    // require_non_negative.
    const auto valid = [](double value) {
        return value >= 0.0 && value <= std::numeric_limits<double>::max();
    };
    if (!(valid(sigma) && valid(sigma_prev) && valid(sigma0))) {
        require_non_negative(sigma, "sigma");
        require_non_negative(sigma_prev, "sigma_prev");
        require_non_negative(sigma0, "sigma0");
    }
    FuzzyInputs in;
    in.sigma_ratio = sigma0 > 0.0 ? sigma / sigma0 : 0.0;  // collapsed start: "small"
    const double sigma_dot = sigma - sigma_prev;             // Eq. (9)
    in.sigma_dot_ratio = sigma_prev > 0.0 ? sigma_dot / sigma_prev : 0.0;  // no relative change
    return in;
}

}  // namespace hpso
