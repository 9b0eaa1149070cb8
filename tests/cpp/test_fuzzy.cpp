#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "hpso/fuzzy.hpp"

using namespace hpso;

namespace {

// Inputs in the middle of each pure term (default breakpoints): one term has degree 1.
constexpr double kSigma[3] = {0.05, 0.4, 0.9};        // S, M, B
constexpr double kSigmaDot[3] = {-1.0, 0.0, 1.0};  // N, Z, P

double sum(const std::array<double, 3>& a) { return a[0] + a[1] + a[2]; }

}  // namespace

TEST_CASE("fuzzy defaults: w_B = 1 (Table 4), w_M = 0.5, w_S = 1 - w_B, documented breakpoints") {
    const FuzzyConfig c;
    CHECK(c.w_big == 1.0);
    CHECK(c.w_small() == 0.0);
    CHECK(FuzzyConfig::w_medium == 0.5);
    CHECK(c.sigma_small == 0.1);
    CHECK(c.sigma_medium == 0.4);
    CHECK(c.sigma_big == 0.7);
    CHECK(c.sigma_dot_negative == -0.5);
    CHECK(c.sigma_dot_zero == 0.0);
    CHECK(c.sigma_dot_positive == 0.5);
    CHECK_NOTHROW(c.validate());
}

TEST_CASE("Table 1: each pure rule cell gives exactly its singleton") {
    for (const double w_big : {1.0, 0.6}) {
        FuzzyConfig c;
        c.w_big = w_big;
        const double S = 1.0 - w_big, M = 0.5, B = w_big;
        const double expected[3][3] = {{S, S, M}, {S, M, B}, {M, B, B}};
        for (int i = 0; i < 3; ++i) {
            for (int j = 0; j < 3; ++j) {
                CAPTURE(i);
                CAPTURE(j);
                CHECK(fuzzy_w_field(kSigma[i], kSigmaDot[j], c) == expected[i][j]);
            }
        }
    }
}

TEST_CASE("memberships: shoulders, triangle peaks and partition of unity") {
    const FuzzyConfig c;
    auto m = fuzzy_memberships(0.25, 0.0, c);  // halfway from 0.1 to 0.4
    CHECK(m.sigma[0] == doctest::Approx(0.5));
    CHECK(m.sigma[1] == doctest::Approx(0.5));
    CHECK(m.sigma[2] == 0.0);
    CHECK(m.sigma_dot[1] == 1.0);
    m = fuzzy_memberships(0.61, 0.4, c);  // B: 0.21 / 0.3 = 0.7; P: 0.4 / 0.5 = 0.8
    CHECK(m.sigma[1] == doctest::Approx(0.3));
    CHECK(m.sigma[2] == doctest::Approx(0.7));
    CHECK(m.sigma_dot[1] == doctest::Approx(0.2));
    CHECK(m.sigma_dot[2] == doctest::Approx(0.8));
    m = fuzzy_memberships(-3.0, 7.0, c);  // saturated beyond the outer breakpoints
    CHECK(m.sigma[0] == 1.0);
    CHECK(m.sigma_dot[2] == 1.0);
    m = fuzzy_memberships(5.0, -7.0, c);
    CHECK(m.sigma[2] == 1.0);
    CHECK(m.sigma_dot[0] == 1.0);
    for (int a = 0; a <= 130; ++a) {
        for (int b = 0; b <= 40; ++b) {
            const double s = -0.1 + 0.01 * a, d = -1.0 + 0.05 * b;
            const auto mm = fuzzy_memberships(s, d, c);
            CHECK(sum(mm.sigma) == doctest::Approx(1.0).epsilon(1e-12));
            CHECK(sum(mm.sigma_dot) == doctest::Approx(1.0).epsilon(1e-12));
            for (int k = 0; k < 3; ++k) {
                CHECK(mm.sigma[k] >= 0.0);
                CHECK(mm.sigma_dot[k] >= 0.0);
            }
        }
    }
}

TEST_CASE("mixed points, computed by hand") {
    FuzzyConfig c;  // w_S = 0, w_M = 0.5, w_B = 1
    // (0.25, 0): S = M = 0.5, Z = 1. Rules S-Z -> S (0.5), M-Z -> M (0.5).
    // W = (0.5 * 0 + 0.5 * 0.5) / 1 = 0.25.
    CHECK(fuzzy_w_field(0.25, 0.0, c) == doctest::Approx(0.25));
    // (0.55, 0.25): M = B = 0.5, Z = P = 0.5. Rules M-Z -> M, M-P -> B, B-Z -> B, B-P -> B,
    // each 0.5. W = (0.5 * 0.5 + 3 * 0.5 * w_B) / 2 = (0.25 + 1.5) / 2 = 0.875.
    CHECK(fuzzy_w_field(0.55, 0.25, c) == doctest::Approx(0.875));
    // (0.16, -0.4): S = 0.24 / 0.3 = 0.8, M = 0.2; N = 0.4 / 0.5 = 0.8, Z = 0.2.
    // S-N -> S 0.8, S-Z -> S 0.2, M-N -> S 0.2, M-Z -> M 0.2; total 1.4.
    // W = (1.2 * w_S + 0.2 * 0.5) / 1.4 = 0.1 / 1.4 = 1 / 14.
    CHECK(fuzzy_w_field(0.16, -0.4, c) == doctest::Approx(1.0 / 14.0));
    // (0.61, 0.04): M = 0.3, B = 0.7; Z = 0.2, P = 0.8.
    // M-Z -> M 0.2, M-P -> B 0.3, B-Z -> B 0.2, B-P -> B 0.7; total 1.4.
    // W = (0.2 * 0.5 + 1.2 * 1) / 1.4 = 1.3 / 1.4 = 13 / 14.
    CHECK(fuzzy_w_field(0.61, 0.4, c) == doctest::Approx(13.0 / 14.0));

    // The same points with w_B = 0.6 (w_S = 0.4).
    c.w_big = 0.6;
    // (0.25, 0): (0.5 * 0.4 + 0.5 * 0.5) / 1 = 0.45.
    CHECK(fuzzy_w_field(0.25, 0.0, c) == doctest::Approx(0.45));
    // (0.55, 0.25): (0.25 + 1.5 * 0.6) / 2 = 0.575.
    CHECK(fuzzy_w_field(0.55, 0.25, c) == doctest::Approx(0.575));
    // (0.16, -0.4): (1.2 * 0.4 + 0.1) / 1.4 = 0.58 / 1.4.
    CHECK(fuzzy_w_field(0.16, -0.4, c) == doctest::Approx(0.58 / 1.4));
}

TEST_CASE("control surface: within [w_S, w_B], non-decreasing in both inputs") {
    // Every row and column of Table 1 is non-decreasing (S <= M <= B), so W_field should not
    // fall when either the spread or its growth rises.
    for (const double w_big : {1.0, 0.8, 0.6, 0.5}) {
        FuzzyConfig c;
        c.w_big = w_big;
        const int n = 120;
        std::vector<double> grid(static_cast<std::size_t>((n + 1) * (n + 1)));
        for (int a = 0; a <= n; ++a) {
            for (int b = 0; b <= n; ++b) {
                const double s = -0.1 + 1.2 * a / n, d = -1.0 + 2.0 * b / n;
                const double w = fuzzy_w_field(s, d, c);
                CHECK(w >= c.w_small() - 1e-15);
                CHECK(w <= c.w_big + 1e-15);
                grid[static_cast<std::size_t>(a * (n + 1) + b)] = w;
            }
        }
        for (int a = 0; a <= n; ++a) {
            for (int b = 0; b <= n; ++b) {
                const double w = grid[static_cast<std::size_t>(a * (n + 1) + b)];
                const auto at = [&](int i, int j) {
                    return grid[static_cast<std::size_t>(i * (n + 1) + j)];
                };
                if (a < n) CHECK(at(a + 1, b) >= w - 1e-12);
                if (b < n) CHECK(at(a, b + 1) >= w - 1e-12);
            }
        }
    }
    // w_B = 0.5 collapses every singleton to 0.5.
    FuzzyConfig flat;
    flat.w_big = 0.5;
    CHECK(fuzzy_w_field(0.3, 0.1, flat) == doctest::Approx(0.5));
}

TEST_CASE("w_B = 0.6 narrows the surface compared with 1.0") {
    FuzzyConfig strong, weak;
    weak.w_big = 0.6;
    CHECK(fuzzy_w_field(0.9, 1.0, strong) == 1.0);
    CHECK(fuzzy_w_field(0.9, 1.0, weak) == 0.6);
    CHECK(fuzzy_w_field(0.05, -1.0, strong) == 0.0);
    CHECK(fuzzy_w_field(0.05, -1.0, weak) == doctest::Approx(0.4));
    CHECK(fuzzy_w_field(0.4, 0.0, strong) == fuzzy_w_field(0.4, 0.0, weak));  // both w_M
}

TEST_CASE("fuzzy_w_field_validated gives fuzzy_w_field's bits and its errors") {
    FuzzyConfig narrow;
    narrow.w_big = 0.7;
    narrow.sigma_small = 0.02;
    for (const FuzzyConfig& config : {FuzzyConfig{}, narrow}) {
        for (double s = -0.2; s <= 1.4; s += 0.0137) {
            for (double d = -1.6; d <= 1.6; d += 0.0419) {
                CAPTURE(s);
                CAPTURE(d);
                REQUIRE(fuzzy_w_field_validated(s, d, config) == fuzzy_w_field(s, d, config));
            }
        }
    }
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    CHECK_THROWS_WITH_AS((void)fuzzy_w_field_validated(nan, 0.0, FuzzyConfig{}),
                         doctest::Contains("sigma_ratio"), InvalidArgument);
    CHECK_THROWS_WITH_AS((void)fuzzy_w_field_validated(0.5, inf, FuzzyConfig{}),
                         doctest::Contains("sigma_dot_ratio"), InvalidArgument);
}

TEST_CASE("fuzzy_w_field: the bits of all nine rules summed in Table 1's order") {
    FuzzyConfig narrow;
    narrow.w_big = 0.7;
    narrow.sigma_small = 0.02;
    for (const FuzzyConfig& config : {FuzzyConfig{}, narrow}) {
        const std::array<double, 3> singleton = {config.w_small(), FuzzyConfig::w_medium,
                                                 config.w_big};
        constexpr int kOutput[3][3] = {{0, 0, 1}, {0, 1, 2}, {1, 2, 2}};
        // Breakpoints exactly, and points between them.
        for (double s = -0.2; s <= 1.4; s += 0.0125) {
            for (double d = -1.6; d <= 1.6; d += 0.03125) {
                const FuzzyMemberships m = fuzzy_memberships(s, d, config);
                double weighted = 0.0, total = 0.0;
                for (int i = 0; i < 3; ++i) {
                    for (int j = 0; j < 3; ++j) {
                        const double strength = std::min(m.sigma[static_cast<std::size_t>(i)],
                                                         m.sigma_dot[static_cast<std::size_t>(j)]);
                        weighted += strength * singleton[static_cast<std::size_t>(kOutput[i][j])];
                        total += strength;
                    }
                }
                CAPTURE(s);
                CAPTURE(d);
                REQUIRE(fuzzy_w_field(s, d, config) == weighted / total);
            }
        }
    }
}

TEST_CASE("fuzzy validation names the bad field") {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const double inf = std::numeric_limits<double>::infinity();
    const FuzzyConfig ok;
    CHECK_THROWS_WITH_AS((void)fuzzy_w_field(nan, 0.0, ok), doctest::Contains("sigma_ratio"),
                         InvalidArgument);
    CHECK_THROWS_WITH_AS((void)fuzzy_w_field(0.5, inf, ok), doctest::Contains("sigma_dot_ratio"),
                         InvalidArgument);
    CHECK_THROWS_AS((void)fuzzy_memberships(nan, 0.0, ok), InvalidArgument);

    FuzzyConfig c;
    c.w_big = 0.4;
    CHECK_THROWS_WITH_AS(c.validate(), doctest::Contains("w_big"), InvalidArgument);
    c.w_big = 1.01;
    CHECK_THROWS_WITH_AS((void)fuzzy_w_field(0.5, 0.0, c), doctest::Contains("w_big"),
                         InvalidArgument);
    c.w_big = nan;
    CHECK_THROWS_WITH_AS(c.validate(), doctest::Contains("w_big"), InvalidArgument);
    c.w_big = 0.5;
    CHECK_NOTHROW(c.validate());

    c = FuzzyConfig{};
    c.sigma_medium = 0.8;  // above sigma_big
    CHECK_THROWS_WITH_AS(c.validate(), doctest::Contains("sigma_big"), InvalidArgument);
    c = FuzzyConfig{};
    c.sigma_small = 0.4;  // equal to sigma_medium
    CHECK_THROWS_WITH_AS(c.validate(), doctest::Contains("sigma_small"), InvalidArgument);
    c = FuzzyConfig{};
    c.sigma_dot_zero = -0.6;
    CHECK_THROWS_WITH_AS(c.validate(), doctest::Contains("sigma_dot_negative"), InvalidArgument);
    c = FuzzyConfig{};
    c.sigma_dot_positive = inf;
    CHECK_THROWS_WITH_AS(c.validate(), doctest::Contains("sigma_dot_positive"), InvalidArgument);
}

TEST_CASE("swarm_spread: sum over coordinates of the population standard deviation") {
    // 3 particles x 2 coordinates. Column 0: 0, 3, 6 -> mean 3, squared deviations 9, 0, 9,
    // variance 6. Column 1: 1, 1, 4 -> mean 2, squared deviations 1, 1, 4, variance 2.
    const double positions[] = {0.0, 1.0, 3.0, 1.0, 6.0, 4.0};
    CHECK(swarm_spread(positions, 3, 2) == doctest::Approx(std::sqrt(6.0) + std::sqrt(2.0)));
    const double alternating[] = {1.0, 3.0, 1.0, 3.0};  // 4 x 1: standard deviation 1
    CHECK(swarm_spread(alternating, 4, 1) == doctest::Approx(1.0));
    CHECK(swarm_spread(positions, 1, 6) == 0.0);  // one particle has no spread
    CHECK(swarm_spread(nullptr, 5, 0) == 0.0);
    CHECK_THROWS_WITH_AS((void)swarm_spread(positions, 0, 2), doctest::Contains("particles"),
                         InvalidArgument);
    CHECK_THROWS_WITH_AS((void)swarm_spread(positions, 3, -1), doctest::Contains("coordinates"),
                         InvalidArgument);
    CHECK_THROWS_AS((void)swarm_spread(nullptr, 3, 2), InvalidArgument);
    const double bad[] = {0.0, std::numeric_limits<double>::quiet_NaN()};
    CHECK_THROWS_WITH_AS((void)swarm_spread(bad, 1, 2), doctest::Contains("positions"),
                         InvalidArgument);
}

TEST_CASE("swarm_spread: the same doubles as one column at a time, for any shape") {
    // The reference: each column's mean and squared deviations summed over the particles in
    // particle order, the deviations summed in column order.
    const auto reference = [](const std::vector<double>& x, int rows, int cols) {
        double spread = 0.0;
        for (int c = 0; c < cols; ++c) {
            double mean = 0.0, squares = 0.0;
            for (int p = 0; p < rows; ++p) mean += x[static_cast<std::size_t>(p * cols + c)];
            mean /= rows;
            for (int p = 0; p < rows; ++p) {
                const double d = x[static_cast<std::size_t>(p * cols + c)] - mean;
                squares += d * d;
            }
            spread += std::sqrt(squares / rows);
        }
        return spread;
    };
    std::uint64_t state = 12345;
    const auto draw = [&state] {  // uniform-ish in [-500, 500), full mantissas
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        return static_cast<double>(state >> 11) * 0x1.0p-53 * 1000.0 - 500.0;
    };
    for (const int rows : {1, 2, 3, 7, 10, 33}) {
        for (const int cols : {1, 2, 3, 5, 6, 7, 8, 9, 13, 14, 15, 16, 17, 31, 200}) {
            std::vector<double> x(static_cast<std::size_t>(rows * cols));
            for (double& v : x) v = draw();
            CAPTURE(rows);
            CAPTURE(cols);
            CHECK(swarm_spread(x.data(), rows, cols) == reference(x, rows, cols));
        }
    }
    // A NaN in the last, scalar column is still found.
    std::vector<double> odd(3 * 9, 1.0);
    odd[2 * 9 + 8] = std::numeric_limits<double>::quiet_NaN();
    CHECK_THROWS_WITH_AS((void)swarm_spread(odd.data(), 3, 9), doctest::Contains("coordinate 8"),
                         InvalidArgument);
}

TEST_CASE("behaviour_inputs: normalised eq. 9 with explicit zero cases") {
    FuzzyInputs in = behaviour_inputs(30.0, 40.0, 120.0);
    CHECK(in.sigma_ratio == doctest::Approx(0.25));
    CHECK(in.sigma_dot_ratio == doctest::Approx(-0.25));  // (30 - 40) / 40
    in = behaviour_inputs(120.0, 120.0, 120.0);  // first iteration: no change yet
    CHECK(in.sigma_ratio == 1.0);
    CHECK(in.sigma_dot_ratio == 0.0);
    in = behaviour_inputs(5.0, 0.0, 0.0);
    CHECK(in.sigma_ratio == 0.0);
    CHECK(in.sigma_dot_ratio == 0.0);
    CHECK_THROWS_WITH_AS((void)behaviour_inputs(-1.0, 1.0, 1.0), doctest::Contains("sigma"),
                         InvalidArgument);
    CHECK_THROWS_WITH_AS((void)behaviour_inputs(1.0, std::nan(""), 1.0),
                         doctest::Contains("sigma_prev"), InvalidArgument);
    CHECK_THROWS_WITH_AS((void)behaviour_inputs(1.0, 1.0, -2.0), doctest::Contains("sigma0"),
                         InvalidArgument);
    const double inf = std::numeric_limits<double>::infinity();
    CHECK_THROWS_WITH_AS((void)behaviour_inputs(inf, 1.0, 1.0), doctest::Contains("sigma"),
                         InvalidArgument);
    CHECK_THROWS_WITH_AS((void)behaviour_inputs(1.0, 1.0, std::nan("")),
                         doctest::Contains("sigma0"), InvalidArgument);
    CHECK_THROWS_WITH_AS((void)behaviour_inputs(1.0, -0.5, inf), doctest::Contains("sigma_prev"),
                         InvalidArgument);
    // The largest finite value and -0 are accepted.
    CHECK(behaviour_inputs(std::numeric_limits<double>::max(), -0.0, 1.0).sigma_dot_ratio == 0.0);
}
