// Potential field navigation, paper section 2.
//
// Repulsion (eqs. 1-5) is summed over each obstacle's influence region only, so the exact cost
// is the sum of the regions' areas (at most pixels x obstacles). The boundary form sweeps the
// map row by row (BoundarySweep); the centroid form and the reference implementation of
// both (detail::*_reference) go obstacle by obstacle. With FieldConfig::exact these reproduce
// the reference's floats bit for bit, on any number of threads; without, the sweep and the
// normalisation run in float arithmetic. When that sum would visit many times the map's
// pixels, the small obstacles' far field is summed on coarser grids instead
// (CoarseFarField), within a stated tolerance. Attraction (section 2.2) and normalisation
// (eq. 6) are one pass over the pixels.
#include "hpso/potential_field.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <exception>
#include <iterator>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <system_error>
#include <thread>
#include <unordered_map>
#include <utility>
#include <opencv2/imgproc.hpp>

#include "hpso/interrupt.hpp"
#include "hpso/limits.hpp"

namespace hpso {

void FieldConfig::validate() const {
    require_non_negative(k_region, "k_region", /*strict=*/true);
    require_non_negative(tau, "tau", /*strict=*/true);
    require_non_negative(k_decay, "k_decay");
    require_non_negative(q_robot, "q_robot");
    require_non_negative(q_line, "q_line");
    require_non_negative(cutoff, "cutoff");
    require_non_negative(edge_strip, "edge_strip", /*strict=*/true);
    require_field_magnitudes(q_robot, q_line, k_region);
}

Vec2 repulsion(const Vec2& r, double charge, const FieldConfig& config) {
    const double distance = r.norm();  // eq. 2
    if (distance == 0.0) return Vec2::Zero();
    const Vec2 unit = r / distance;  // eq. 3
    double magnitude = config.q_robot * charge;  // eq. 5, inside tau
    if (distance > config.tau) {
        // Eq. 5 beyond tau, with the exponent's typo read as in PAPER_NOTES.md.
        magnitude *= std::exp(-config.k_decay * (distance - config.tau) / config.tau);
    }
    return magnitude * unit;
}

double influence_radius(double charge, const FieldConfig& config) {
    const double threshold = config.cutoff * config.q_robot * config.q_line;
    if (config.k_decay == 0.0 || threshold == 0.0) return std::numeric_limits<double>::infinity();
    const double peak = config.q_robot * charge;
    if (peak <= threshold) return 0.0;  // weaker than the cutoff everywhere
    return config.tau * (1.0 + std::log(peak / threshold) / config.k_decay);
}

Vec2 attraction_direction(const Segment& finish, const Vec2& p) {
    const Vec2 d = finish.b - finish.a;
    const double len2 = d.squaredNorm();
    Vec2 target;
    if (len2 == 0.0) {
        target = finish.a;
    } else {
        const double t = (p - finish.a).dot(d) / len2;
        if (t < 0.0) {
            target = finish.a;  // region C or D: radial to the nearer endpoint
        } else if (t > 1.0) {
            target = finish.b;
        } else {
            target = finish.a + t * d;  // regions A and B: orthogonal to the line
        }
    }
    const Vec2 v = target - p;
    const double n = v.norm();
    return n == 0.0 ? Vec2::Zero() : Vec2(v / n);
}

namespace {

// The per-pixel loops are compiled twice, for the build's target and for AVX2, and the
// loader picks the AVX2 one on machines that have it: the same IEEE operations in the same
// order on wider vectors (no fused multiply-add, which AVX2 does not imply), so the same floats.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__ELF__)
#define HPSO_ALSO_AVX2 __attribute__((target_clones("avx2", "default")))
#else
#define HPSO_ALSO_AVX2
#endif

// px[2k] += sx t[2k], px[2k + 1] += sy t[2k + 1] for k < n: the boundary sweep's float runs.
HPSO_ALSO_AVX2 void add_scaled_pairs(float* px, const float* t, float sx, float sy, std::ptrdiff_t n) {
    for (std::ptrdiff_t k = 0; k < n; ++k) {
        px[2 * k] += sx * t[2 * k];
        px[2 * k + 1] += sy * t[2 * k + 1];
    }
}

// A field of unset floats, for the passes that write every one of them.
VectorField unset_field(int height, int width) {
    VectorField f;
    f.height = height;
    f.width = width;
    f.data.resize(2 * static_cast<std::size_t>(height) * static_cast<std::size_t>(width));
    return f;
}

VectorField zero_field(int height, int width) {
    VectorField f = unset_field(height, width);
    std::fill(f.data.begin(), f.data.end(), 0.0f);
    return f;
}

void add(VectorField& f, int x, int y, const Vec2& v) {
    const std::size_t i = f.offset(x, y);
    f.data[i] += static_cast<float>(v.x());
    f.data[i + 1] += static_cast<float>(v.y());
}

// The map rectangle [x0, x1) x [y0, y1) covering `box` grown by `margin` pixels.
cv::Rect grown_region(const cv::Rect& box, double margin, int height, int width) {
    const double m = std::min(margin, static_cast<double>(std::max(height, width)));
    const int grow = static_cast<int>(std::ceil(m));
    const int x0 = std::max(0, box.x - grow), y0 = std::max(0, box.y - grow);
    const int x1 = std::min(width, box.x + box.width + grow);
    const int y1 = std::min(height, box.y + box.height + grow);
    return {x0, y0, x1 - x0, y1 - y0};
}

// The exact Euclidean feature transform of a w x h region: for every pixel, the nearest
// source pixel (ties broken by the scan order), or (-1, -1) when the region has no source.
// Felzenszwalb and Huttenlocher's two passes: the nearest source row within each column,
// then per row the lower envelope of the parabolas (u - x)^2 + g(x)^2. O(w h).
class FeatureTransform {
   public:
    // `is_source(x, y)` for region coordinates; results in nearest_x()/nearest_y().
    template <class IsSource>
    void compute(int w, int h, IsSource is_source) {
        w_ = w;
        h_ = h;
        const auto n = static_cast<std::size_t>(w) * static_cast<std::size_t>(h);
        column_row_.assign(n, -1);
        nearest_x_.assign(n, -1);
        nearest_y_.assign(n, -1);
        // Pass 1, row by row for the cache: the last source row above, then below, per column.
        last_.assign(static_cast<std::size_t>(w), -1);
        for (int y = 0; y < h; ++y) {
            int* row = column_row_.data() + static_cast<std::ptrdiff_t>(y) * w;
            for (int x = 0; x < w; ++x) {
                if (is_source(x, y)) last_[static_cast<std::size_t>(x)] = y;
                row[x] = last_[static_cast<std::size_t>(x)];
            }
        }
        last_.assign(static_cast<std::size_t>(w), -1);
        for (int y = h - 1; y >= 0; --y) {
            int* row = column_row_.data() + static_cast<std::ptrdiff_t>(y) * w;
            for (int x = 0; x < w; ++x) {
                if (row[x] == y) last_[static_cast<std::size_t>(x)] = y;  // y is a source
                const int below = last_[static_cast<std::size_t>(x)];
                if (below >= 0 && (row[x] < 0 || below - y < y - row[x])) row[x] = below;
            }
        }
        // Pass 2: per row, the lower envelope of the columns' parabolas.
        vertex_.resize(static_cast<std::size_t>(w));
        bound_.resize(static_cast<std::size_t>(w) + 1);
        for (int y = 0; y < h; ++y) {
            const int* row = column_row_.data() + static_cast<std::ptrdiff_t>(y) * w;
            int k = -1;
            auto height2 = [&](int x) {
                const double g = row[x] - y;
                return g * g;
            };
            for (int x = 0; x < w; ++x) {
                if (row[x] < 0) continue;
                const double fx = height2(x) + static_cast<double>(x) * x;
                double s = 0.0;
                while (k >= 0) {
                    const int v = vertex_[static_cast<std::size_t>(k)];
                    const double fv = height2(v) + static_cast<double>(v) * v;
                    s = (fx - fv) / (2.0 * (x - v));  // where parabolas v and x meet
                    if (s > bound_[static_cast<std::size_t>(k)]) break;
                    --k;
                }
                ++k;
                vertex_[static_cast<std::size_t>(k)] = x;
                bound_[static_cast<std::size_t>(k)] =
                    k == 0 ? -std::numeric_limits<double>::infinity() : s;
                bound_[static_cast<std::size_t>(k) + 1] = std::numeric_limits<double>::infinity();
            }
            if (k < 0) continue;  // no source in the whole region
            int j = 0;
            int* nx = nearest_x_.data() + static_cast<std::ptrdiff_t>(y) * w;
            int* ny = nearest_y_.data() + static_cast<std::ptrdiff_t>(y) * w;
            for (int u = 0; u < w; ++u) {
                while (bound_[static_cast<std::size_t>(j) + 1] < u) ++j;
                const int v = vertex_[static_cast<std::size_t>(j)];
                nx[u] = v;
                ny[u] = row[v];
            }
        }
    }

    [[nodiscard]] int nearest_x(int x, int y) const { return nearest_x_[index(x, y)]; }
    [[nodiscard]] int nearest_y(int x, int y) const { return nearest_y_[index(x, y)]; }

   private:
    [[nodiscard]] std::size_t index(int x, int y) const {
        return static_cast<std::size_t>(y) * static_cast<std::size_t>(w_) + static_cast<std::size_t>(x);
    }
    int w_ = 0, h_ = 0;
    std::vector<int> column_row_, nearest_x_, nearest_y_, last_, vertex_;
    std::vector<double> bound_;
};

// Eq. 5's decay h(d) / d for integer squared distances d^2 = 0 ... size - 1, so that the
// boundary form needs no exp or sqrt per pixel: repulsion = q_R q_I h(d) r / d.
class DecayTable {
   public:
    DecayTable(const FieldConfig& config, double radius, double diagonal) {
        const double size = size_for(radius, diagonal);
        if (size == 0.0) return;  // too big: per-pixel arithmetic instead
        per_distance_.resize(static_cast<std::size_t>(size));
        per_distance_[0] = 0.0;
        for (std::size_t d2 = 1; d2 < per_distance_.size(); ++d2) {
            const double d = std::sqrt(static_cast<double>(d2));
            const double decay =
                d > config.tau ? std::exp(-config.k_decay * (d - config.tau) / config.tau) : 1.0;
            per_distance_[d2] = decay / d;
        }
    }
    //! The entries needed for squared distances up to min(radius, diagonal)^2; 0 when that
    //! is too many to tabulate.
    static double size_for(double radius, double diagonal) {
        const double reach = std::min(radius, diagonal);
        const double size = std::floor(reach * reach) + 1.0;
        return size > kMaxEntries ? 0.0 : size;
    }
    [[nodiscard]] bool usable() const { return !per_distance_.empty(); }
    //! h(d) / d for d^2 = d2 (which must be below size()).
    [[nodiscard]] double operator[](std::size_t d2) const { return per_distance_[d2]; }
    [[nodiscard]] std::size_t size() const { return per_distance_.size(); }

   private:
    static constexpr double kMaxEntries = 1 << 22;
    std::vector<double> per_distance_;
};

void add_centroid_repulsion(VectorField& f, const Obstacle& o, double charge,
                            const FieldConfig& config) {
    const double radius = influence_radius(charge, config);
    const cv::Rect box(static_cast<int>(std::floor(o.centroid.x())),
                       static_cast<int>(std::floor(o.centroid.y())), 1, 1);
    const cv::Rect region = grown_region(box, radius, f.height, f.width);
    for (int y = region.y; y < region.y + region.height; ++y) {
        for (int x = region.x; x < region.x + region.width; ++x) {
            const Vec2 r = Vec2(x, y) - o.centroid;  // eq. 1
            if (r.norm() <= radius) add(f, x, y, repulsion(r, charge, config));
        }
    }
}

void add_inside_push(VectorField& f, const ObstacleMap& map, const Obstacle& o, double charge,
                     const FieldConfig& config, FeatureTransform& nearest);

void add_boundary_repulsion(VectorField& f, const ObstacleMap& map, const Obstacle& o,
                            double charge, const FieldConfig& config, FeatureTransform& nearest,
                            const DecayTable& decay) {
    const double radius = influence_radius(charge, config);
    if (radius == 0.0) return;  // weaker than the cutoff everywhere, inside too
    const cv::Rect box(o.x, o.y, o.width, o.height);
    const cv::Rect region = grown_region(box, radius, f.height, f.width);
    const int W = map.width();
    const std::int32_t* labels = map.labels().data();
    auto label_at = [&](int x, int y) { return labels[static_cast<std::ptrdiff_t>(y) * W + x]; };

    // Outside: from this obstacle's nearest pixel (not in paper), within the cutoff radius.
    nearest.compute(region.width, region.height, [&](int x, int y) {
        return label_at(region.x + x, region.y + y) == o.label;
    });
    const double radius2 = radius * radius;
    const double strength = config.q_robot * charge;
    for (int y = 0; y < region.height; ++y) {
        for (int x = 0; x < region.width; ++x) {
            const int qx = nearest.nearest_x(x, y), qy = nearest.nearest_y(x, y);
            const int dx = x - qx, dy = y - qy;
            if (dx == 0 && dy == 0) continue;  // the obstacle's own pixels: handled below
            const double d2 = static_cast<double>(dx) * dx + static_cast<double>(dy) * dy;
            if (d2 > radius2) continue;
            const Vec2 r(dx, dy);
            if (decay.usable() && d2 < static_cast<double>(decay.size())) {
                add(f, region.x + x, region.y + y, (strength * decay[static_cast<std::size_t>(d2)]) * r);
            } else {
                add(f, region.x + x, region.y + y, repulsion(r, charge, config));
            }
        }
    }

    add_inside_push(f, map, o, charge, config, nearest);
}

// Inside the obstacle the boundary form has no direction of its own. Not in paper: push
// towards the nearest pixel outside the obstacle, at full strength (as within tau).
void add_inside_push(VectorField& f, const ObstacleMap& map, const Obstacle& o, double charge,
                     const FieldConfig& config, FeatureTransform& nearest) {
    const cv::Rect box(o.x, o.y, o.width, o.height);
    const int W = map.width();
    const std::int32_t* labels = map.labels().data();
    auto label_at = [&](int x, int y) { return labels[static_cast<std::ptrdiff_t>(y) * W + x]; };
    const cv::Rect inner = grown_region(box, 1.0, f.height, f.width);
    bool any_free = false;
    nearest.compute(inner.width, inner.height, [&](int x, int y) {
        const bool free = label_at(inner.x + x, inner.y + y) != o.label;
        any_free = any_free || free;
        return free;
    });
    if (!any_free) return;  // no free pixel anywhere near: nothing to push towards
    for (int y = 0; y < inner.height; ++y) {
        for (int x = 0; x < inner.width; ++x) {
            if (label_at(inner.x + x, inner.y + y) != o.label) continue;
            const Vec2 out(nearest.nearest_x(x, y) - x, nearest.nearest_y(x, y) - y);
            const double n = out.norm();
            if (n > 0.0) add(f, inner.x + x, inner.y + y, (config.q_robot * charge / n) * out);
        }
    }
}

// The push inside obstacle o as add_inside_push adds it, for the pixels of its bounding box:
// two floats per pixel, row-major over the box, NaN where it adds none.
void inside_pushes(const ObstacleMap& map, const Obstacle& o, double charge,
                   const FieldConfig& config, FeatureTransform& nearest, float* push) {
    const auto nb = static_cast<std::size_t>(o.width);
    std::fill(push, push + 2 * nb * static_cast<std::size_t>(o.height),
              std::numeric_limits<float>::quiet_NaN());
    const int W = map.width();
    const std::int32_t* labels = map.labels().data();
    auto label_at = [&](int x, int y) { return labels[static_cast<std::ptrdiff_t>(y) * W + x]; };
    const cv::Rect inner = grown_region(cv::Rect(o.x, o.y, o.width, o.height), 1.0, map.height(), W);
    bool any_free = false;
    nearest.compute(inner.width, inner.height, [&](int x, int y) {
        const bool free = label_at(inner.x + x, inner.y + y) != o.label;
        any_free = any_free || free;
        return free;
    });
    if (!any_free) return;
    for (int y = 0; y < inner.height; ++y) {
        for (int x = 0; x < inner.width; ++x) {
            if (label_at(inner.x + x, inner.y + y) != o.label) continue;
            const Vec2 out(nearest.nearest_x(x, y) - x, nearest.nearest_y(x, y) - y);
            const double n = out.norm();
            if (!(n > 0.0)) continue;
            const Vec2 v = (config.q_robot * charge / n) * out;
            const std::size_t at = 2 * (static_cast<std::size_t>(inner.y + y - o.y) * nb +
                                        static_cast<std::size_t>(inner.x + x - o.x));
            push[at] = static_cast<float>(v.x());
            push[at + 1] = static_cast<float>(v.y());
        }
    }
}

// Eq. 5's h(d) / d for the boundary form by offset (|dx|, |dy|): the same doubles as
// DecayTable's entries for d^2 = dx^2 + dy^2, laid out so that a run of pixels in one row reads
// one row of this table in order; entries beyond `limit2` are never read and left 0. Either
// the doubles for every offset (row()) or, for the float sweep, the floats of pairs() with the
// doubles of dx = 0 only (axis()). The entries depend only on tau and K_Decay, so each thread
// keeps its last table of each kind (up to 16 MiB) for the next field with the same parameters.
class OffsetDecayTable {
   public:
    //! `pairs`: the float rows of pairs() (for the float sweep) if they fit, else the doubles.
    static std::shared_ptr<const OffsetDecayTable> get(const FieldConfig& config, int rows,
                                                       int cols, double limit2, bool pairs) {
        thread_local std::shared_ptr<const OffsetDecayTable> kept[2];  // without, with pairs
        auto fits = [&](const std::shared_ptr<const OffsetDecayTable>& table) {
            return table && table->tau_ == config.tau && table->k_decay_ == config.k_decay &&
                   table->rows_ >= rows && table->cols_ >= static_cast<std::size_t>(cols) &&
                   table->limit2_ >= limit2;
        };
        if (pairs && fits(kept[1])) return kept[1];
        if ((!pairs || !pairs_fit(rows, cols)) && fits(kept[0])) return kept[0];
        auto table = std::make_shared<const OffsetDecayTable>(config, rows, cols, limit2, pairs);
        if (static_cast<double>(rows) * cols <= static_cast<double>(1 << 21)) {
            kept[table->has_pairs() ? 1 : 0] = table;
        }
        return table;
    }

    OffsetDecayTable(const FieldConfig& config, int rows, int cols, double limit2, bool pairs)
        : tau_(config.tau), k_decay_(config.k_decay), limit2_(limit2), rows_(rows),
          cols_(static_cast<std::size_t>(cols)) {
        // Row a has entries up to column within(a) - 1 (a^2 + b^2 <= limit2), zeros beyond.
        auto within = [&](int a) {
            const double room = limit2 - static_cast<double>(a) * a;
            if (room < 0.0) return 0;
            double b = std::floor(std::sqrt(room));
            while ((b + 1.0) * (b + 1.0) <= room) b += 1.0;
            while (b > 0.0 && b * b > room) b -= 1.0;
            return static_cast<int>(std::min(b + 1.0, static_cast<double>(cols)));
        };
        // Eq. 5's factor once per squared distance: many offsets share one (25 = 0 + 25 = 9 + 16).
        const int n = std::max(rows, cols);
        const double largest = std::min(limit2, 2.0 * (n - 1.0) * (n - 1.0));
        std::vector<double, UninitialisedAllocator<double>> per_distance(static_cast<std::size_t>(largest) + 1);
        std::vector<std::uint8_t> known(per_distance.size(), 0);
        for (int a = 0; a < n; ++a) {
            for (int b = a; b < n; ++b) {
                const double d2 = static_cast<double>(a) * a + static_cast<double>(b) * b;
                if (d2 > limit2) break;
                const auto at = static_cast<std::size_t>(d2);
                if (known[at] != 0) continue;
                double v = 0.0;
                if (d2 > 0.0) {  // as in DecayTable
                    const double d = std::sqrt(d2);
                    const double decay = d > tau_ ? std::exp(-k_decay_ * (d - tau_) / tau_) : 1.0;
                    v = decay / d;
                }
                per_distance[at] = v;
                known[at] = 1;
            }
        }
        auto at = [](int a, int b) {
            return static_cast<std::size_t>(a) * static_cast<std::size_t>(a) +
                   static_cast<std::size_t>(b) * static_cast<std::size_t>(b);
        };
        axis_.resize(static_cast<std::size_t>(rows));
        for (int a = 0; a < rows; ++a) axis_[static_cast<std::size_t>(a)] = within(a) > 0 ? per_distance[at(a, 0)] : 0.0;
        if (pairs && pairs_fit(rows, cols)) {
            // Row dy: for dx = -(cols - 1) ... cols - 1 the floats (h/d dx, h/d), in order;
            // float(h/d (-dx)) is -float(h/d dx) (rounding to nearest is symmetric).
            pair_row_ = 2 * (2 * cols_ - 1);
            pairs_.resize(static_cast<std::size_t>(rows) * pair_row_);
            for (int a = 0; a < rows; ++a) {
                float* p = pairs_.data() + static_cast<std::size_t>(a) * pair_row_ + 2 * (cols_ - 1);
                const int e = within(a);
                for (int dx = 0; dx < e; ++dx) {
                    const double v = per_distance[at(a, dx)];
                    p[2 * dx] = static_cast<float>(v * dx);
                    p[2 * dx + 1] = static_cast<float>(v);
                }
                std::fill(p + 2 * e, p + 2 * cols_, 0.0f);
                for (int dx = 1; dx < cols; ++dx) {
                    p[-2 * dx] = -p[2 * dx];
                    p[-2 * dx + 1] = p[2 * dx + 1];
                }
            }
            return;
        }
        table_.resize(static_cast<std::size_t>(rows) * cols_);
        for (int a = 0; a < rows; ++a) {
            double* t = table_.data() + static_cast<std::size_t>(a) * cols_;
            const int e = within(a);
            for (int b = 0; b < e; ++b) t[b] = per_distance[at(a, b)];
            std::fill(t + e, t + cols_, 0.0);
        }
    }
    //! h(d) / d for offsets (dx, |dy|), indexed by |dx| (only without pairs()).
    [[nodiscard]] const double* row(int dy) const {
        return table_.data() + static_cast<std::size_t>(std::abs(dy)) * cols_;
    }
    //! h(d) / d for the offset (0, |dy|).
    [[nodiscard]] double axis(int dy) const { return axis_[static_cast<std::size_t>(std::abs(dy))]; }
    [[nodiscard]] bool has_pairs() const { return !pairs_.empty(); }
    //! The floats (h/d dx, h/d) for offsets (dx, |dy|), indexed by 2 dx (dx may be negative).
    [[nodiscard]] const float* pairs(int dy) const {
        return pairs_.data() + static_cast<std::size_t>(std::abs(dy)) * pair_row_ + 2 * (cols_ - 1);
    }

   private:
    static constexpr double kMaxPairFloats = 1 << 22;  // 16 MiB
    static bool pairs_fit(int rows, int cols) { return 2.0 * rows * (2.0 * cols - 1.0) <= kMaxPairFloats; }
    double tau_, k_decay_, limit2_;
    int rows_;
    std::size_t cols_, pair_row_ = 0;
    std::vector<double> axis_;
    std::vector<double, UninitialisedAllocator<double>> table_;
    FieldFloats pairs_;
};

// One obstacle of the boundary form, prepared for the row sweep below.
struct BoundaryObstacle {
    std::int32_t label = 0;
    double charge = 0.0, radius2 = 0.0, strength = 0.0;
    cv::Rect region;             // the influence region, as in add_boundary_repulsion
    int bx = 0, by = 0;          // the bounding box's corner in region coordinates
    int bw = 0, bh = 0;          // and its size
    std::size_t nearest_row = 0; // offset of its bh x bw nearest obstacle rows per column
    std::size_t flat = 0;        // offset of its bh flags: that row of nearest rows is flat
    std::size_t flat_envelope = 0;  // offset of its bw vertices and ends of a flat row
    std::size_t push = 0;        // offset of its bh x bw inside pushes (NaN: none)
};

// The boundary form's repulsion with the reference's values in the reference's order per
// pixel, with less work. Obstacle pixels lie only inside the bounding box, so the feature
// transform's column pass runs there alone (above the box each column's nearest obstacle row
// is its topmost, below it the bottommost), and each row's lower envelope holds at most
// box-width parabolas (none to build where the box's edge is straight). Along a run of
// columns sharing one nearest pixel the influence disc is an integer interval, and eq. 5's
// factor is read from a table row in order. The sweep goes row by row over all obstacles in
// label order, so each pixel sums its contributions in the reference's order while the row
// being summed stays in cache, and bands of rows are independent: threads give the same
// floats. Cost: the pixels within each obstacle's radius plus, per row it reaches, its box
// width.
class BoundarySweep {
   public:
    struct Scratch {
        std::vector<int> vertex, end;
        std::vector<std::int64_t> num, den, height;
        std::vector<double> bound;
        std::vector<std::size_t> active, merged;
    };

    //! The obstacles whose flag in `skip` (by index in map.obstacles(), empty: none) is set
    //! are left out.
    BoundarySweep(const ObstacleMap& map, const FieldConfig& config,
                  const std::vector<std::uint8_t>& skip = {})
        : map_(map), config_(config) {
        double largest_radius = 0.0;
        const auto& all = map.obstacles();
        for (std::size_t i = 0; i < all.size(); ++i) {
            if (!skip.empty() && skip[i] != 0) continue;
            interruption_point();
            const double charge = static_cast<double>(all[i].area) / config.k_region;  // eq. 4
            largest_radius = std::max(largest_radius, influence_radius(charge, config));
            prepare(all[i], charge);
        }
        const double size =
            DecayTable::size_for(largest_radius, std::hypot(map.width(), map.height()));
        if (size > 0.0) {
            const double reach = std::floor(std::min(largest_radius, 1e9));
            const int rows = static_cast<int>(std::min(reach, map.height() - 1.0)) + 1;
            const int cols = static_cast<int>(std::min(reach, map.width() - 1.0)) + 1;
            decay_ = OffsetDecayTable::get(config, rows, cols, size - 1.0, !config.exact);
            floats_ = !config.exact && decay_->has_pairs();
        }
        // Obstacles enter the sweep at their region's first row.
        starting_.resize(static_cast<std::size_t>(map.height()));
        for (std::size_t i = 0; i < obstacles_.size(); ++i) {
            starting_[static_cast<std::size_t>(obstacles_[i].region.y)].push_back(i);
        }
    }

    //! Adds the repulsion of rows [y0, y1) to f; independent for disjoint bands.
    void add_rows(VectorField& f, int y0, int y1, Scratch& s) const {
        // `active` holds, in label order, the obstacles whose region covers row y.
        auto& active = s.active;
        auto& merged = s.merged;
        s.vertex.resize(widest_);
        s.end.resize(widest_);
        for (auto* v : {&s.num, &s.den, &s.height}) v->resize(widest_ + 1);
        s.bound.resize(widest_ + 1);
        active.clear();
        for (std::size_t i = 0; i < obstacles_.size(); ++i) {
            const cv::Rect& r = obstacles_[i].region;
            if (r.y < y0 && y0 < r.y + r.height) active.push_back(i);
        }
        for (int y = y0; y < y1; ++y) {
            const auto& fresh = starting_[static_cast<std::size_t>(y)];
            if (!fresh.empty()) {
                merged.clear();
                std::merge(active.begin(), active.end(), fresh.begin(), fresh.end(),
                           std::back_inserter(merged));
                active.swap(merged);
            }
            std::size_t kept = 0;
            for (const std::size_t i : active) {
                const BoundaryObstacle& b = obstacles_[i];
                add_row(f, b, y - b.region.y, s);
                if (y + 1 < b.region.y + b.region.height) active[kept++] = i;
            }
            active.resize(kept);
        }
    }

   private:
    void prepare(const Obstacle& o, double charge) {
        const double radius = influence_radius(charge, config_);
        if (radius == 0.0) return;  // weaker than the cutoff everywhere, inside too
        const std::int32_t* labels = map_.labels().data();
        const int W = map_.width();
        auto label_at = [&](int x, int y) { return labels[static_cast<std::ptrdiff_t>(y) * W + x]; };
        BoundaryObstacle b;
        b.label = o.label;
        b.charge = charge;
        b.radius2 = radius * radius;
        b.strength = config_.q_robot * charge;
        const cv::Rect box(o.x, o.y, o.width, o.height);
        b.region = grown_region(box, radius, map_.height(), map_.width());
        b.bx = o.x - b.region.x;
        b.by = o.y - b.region.y;
        b.bw = o.width;
        b.bh = o.height;
        // Column pass of the feature transform, in region coordinates as in the reference.
        const auto nb = static_cast<std::size_t>(b.bw);
        b.nearest_row = nearest_rows_.size();
        nearest_rows_.resize(b.nearest_row + nb * static_cast<std::size_t>(b.bh), -1);
        int* block = nearest_rows_.data() + b.nearest_row;
        last_.assign(nb, -1);
        for (int yy = 0; yy < b.bh; ++yy) {
            int* row = block + static_cast<std::ptrdiff_t>(yy) * b.bw;
            for (int xx = 0; xx < b.bw; ++xx) {
                if (label_at(o.x + xx, o.y + yy) == o.label) last_[static_cast<std::size_t>(xx)] = b.by + yy;
                row[xx] = last_[static_cast<std::size_t>(xx)];
            }
        }
        last_.assign(nb, -1);
        for (int yy = b.bh - 1; yy >= 0; --yy) {
            const int y = b.by + yy;
            int* row = block + static_cast<std::ptrdiff_t>(yy) * b.bw;
            for (int xx = 0; xx < b.bw; ++xx) {
                if (row[xx] == y) last_[static_cast<std::size_t>(xx)] = y;
                const int below = last_[static_cast<std::size_t>(xx)];
                if (below >= 0 && (row[xx] < 0 || below - y < y - row[xx])) row[xx] = below;
            }
        }
        // Rows of the column pass that are flat (one obstacle row for every column) have the
        // trivial envelope, the same for each (parabolas of one height meet half-way between
        // their columns): each box column is nearest to itself, the first and the last also
        // to the region's columns beyond them.
        b.flat = flat_.size();
        for (int yy = 0; yy < b.bh; ++yy) {
            const int* row = block + static_cast<std::ptrdiff_t>(yy) * b.bw;
            flat_.push_back(static_cast<std::uint8_t>(
                row[0] >= 0 && std::all_of(row, row + b.bw, [&](int r) { return r == row[0]; })));
        }
        b.flat_envelope = flat_vertex_.size();
        for (int xx = 0; xx < b.bw; ++xx) {
            flat_vertex_.push_back(b.bx + xx);
            flat_end_.push_back(xx + 1 < b.bw ? b.bx + xx : b.region.width - 1);
        }
        b.push = pushes_.size();
        pushes_.resize(b.push + 2 * nb * static_cast<std::size_t>(b.bh));
        inside_pushes(map_, o, charge, config_, inner_, pushes_.data() + b.push);
        widest_ = std::max(widest_, nb);
        obstacles_.push_back(b);
    }

    // The lower envelope of the parabolas (u - x)^2 + g(x)^2, g(x) = rows[x] - y, over the
    // box's columns (region coordinates): vertex_[j] is the nearest obstacle column of the
    // region's columns up to end_[j]. Returns the last index, -1 if no column has an obstacle.
    //
    // The reference compares the parabolas' intersections as rounded doubles; within 4096 px
    // two distinct intersections differ by at least 1 / (2 W)^2, far more than their rounding
    // errors, so exact integer comparisons (no division) decide the same. Larger regions use
    // the reference's arithmetic. Only for rows that are not flat (the flat ones have theirs
    // in flat_vertex_ and flat_end_); s's arrays hold the widest box (add_rows sizes them).
    static int envelope(const BoundaryObstacle& b, const int* rows, int y, Scratch& s) {
        int* vertex_ = s.vertex.data();
        int* end_ = s.end.data();
        int k = -1;
        if (b.region.width <= 4096 && b.region.height <= 4096) {
            std::int64_t* num_ = s.num.data();
            std::int64_t* den_ = s.den.data();
            std::int64_t* height_ = s.height.data();  // g(x)^2 + x^2 of each vertex
            for (int xx = 0; xx < b.bw; ++xx) {
                if (rows[xx] < 0) continue;
                const int x = b.bx + xx;
                const std::int64_t g = rows[xx] - y;
                const std::int64_t fx = g * g + std::int64_t{x} * x;
                std::int64_t num = 0, den = 1;
                while (k >= 0) {
                    num = fx - height_[k];
                    den = 2 * std::int64_t{x - vertex_[k]};  // parabolas meet at num / den
                    if (k == 0 || num * den_[k] > num_[k] * den) break;
                    --k;
                }
                ++k;
                vertex_[k] = x;
                height_[k] = fx;
                num_[k] = num;
                den_[k] = den;
            }
            const double last = b.region.width - 1.0;
            for (int j = 0; j < k; ++j) {
                // floor(num / den) of the next intersection, clamped to [-1, last]. The double
                // quotient floors exactly: it is exact at integers and otherwise at least
                // 1 / den from one, far beyond its rounding error.
                const double q = std::floor(static_cast<double>(num_[static_cast<std::size_t>(j) + 1]) /
                                            static_cast<double>(den_[static_cast<std::size_t>(j) + 1]));
                end_[static_cast<std::size_t>(j)] = static_cast<int>(std::clamp(q, -1.0, last));
            }
        } else {
            double* bound_ = s.bound.data();
            auto height2 = [&](int xx) {
                const double g = rows[xx] - y;
                return g * g;
            };
            for (int xx = 0; xx < b.bw; ++xx) {
                if (rows[xx] < 0) continue;
                const int x = b.bx + xx;
                const double fx = height2(xx) + static_cast<double>(x) * x;
                double s = 0.0;
                while (k >= 0) {
                    const int v = vertex_[static_cast<std::size_t>(k)];
                    const double fv = height2(v - b.bx) + static_cast<double>(v) * v;
                    s = (fx - fv) / (2.0 * (x - v));
                    if (s > bound_[static_cast<std::size_t>(k)]) break;
                    --k;
                }
                ++k;
                vertex_[static_cast<std::size_t>(k)] = x;
                bound_[static_cast<std::size_t>(k)] = k == 0 ? -std::numeric_limits<double>::infinity() : s;
            }
            const double last = b.region.width - 1.0;
            for (int j = 0; j < k; ++j) {
                const double upper = bound_[static_cast<std::size_t>(j) + 1];
                end_[static_cast<std::size_t>(j)] =
                    upper >= last ? b.region.width - 1 : (upper < 0.0 ? -1 : static_cast<int>(upper));
            }
        }
        if (k >= 0) end_[static_cast<std::size_t>(k)] = b.region.width - 1;
        return k;
    }

    // Row y (region coordinates) of obstacle b.
    void add_row(VectorField& f, const BoundaryObstacle& b, int y, Scratch& scratch) const {
        const int* block = nearest_rows_.data() + b.nearest_row;
        const int* rows = y < b.by ? block
                          : y >= b.by + b.bh ? block + static_cast<std::ptrdiff_t>(b.bh - 1) * b.bw
                                             : block + static_cast<std::ptrdiff_t>(y - b.by) * b.bw;
        const int clamped = std::clamp(y - b.by, 0, b.bh - 1);
        const bool flat = flat_[b.flat + static_cast<std::size_t>(clamped)] != 0;
        const int k = flat ? b.bw - 1 : envelope(b, rows, y, scratch);
        if (k < 0) return;
        const int* vertex_ = flat ? flat_vertex_.data() + b.flat_envelope : scratch.vertex.data();
        const int* end_ = flat ? flat_end_.data() + b.flat_envelope : scratch.end.data();
        float* out = f.data.data() + 2 * (static_cast<std::ptrdiff_t>(b.region.y + y) * f.width + b.region.x);
        const float* push = pushes_.data() + b.push;
        int u0 = 0;  // columns u0 ... end[j] take vertex j
        for (int j = 0; j <= k && u0 <= b.region.width - 1; ++j) {
            const int u1 = end_[static_cast<std::size_t>(j)];
            if (u1 < u0) continue;
            const int first = u0;
            u0 = u1 + 1;
            const int v = vertex_[static_cast<std::size_t>(j)];
            const int dy = y - rows[v - b.bx];
            const double dy2 = static_cast<double>(dy) * dy;
            if (dy2 > b.radius2) continue;
            int lo = first, hi = u1;
            const double far = std::max(std::abs(first - v), std::abs(u1 - v));
            if (far * far + dy2 > b.radius2) {
                // |u - v| <= reach keeps (u - v)^2 + dy^2 <= radius^2, as the reference tests.
                double reach = std::min(std::floor(std::sqrt(b.radius2 - dy2)), far);
                while (reach < far && (reach + 1.0) * (reach + 1.0) + dy2 <= b.radius2) reach += 1.0;
                while (reach > 0.0 && reach * reach + dy2 > b.radius2) reach -= 1.0;
                const int r = static_cast<int>(reach);
                lo = std::max(lo, v - r);
                hi = std::min(hi, v + r);
                if (lo > hi) continue;
            }
            if (dy != 0 && lo == v && hi == v && decay_) {
                // A run of columns each nearest to itself, dy rows away (above or below a
                // straight edge): the same value for each.
                int j_end = j;
                if (flat) {
                    // Each box column is its own run, the last one too if it ends the region.
                    j_end = end_[k] == vertex_[k] ? k : std::max(j, k - 1);
                }
                while (!flat && j_end < k && vertex_[static_cast<std::size_t>(j_end) + 1] == vertex_[static_cast<std::size_t>(j_end)] + 1 &&
                       end_[static_cast<std::size_t>(j_end) + 1] == vertex_[static_cast<std::size_t>(j_end)] + 1 &&
                       rows[vertex_[static_cast<std::size_t>(j_end)] + 1 - b.bx] == rows[v - b.bx]) {
                    ++j_end;
                }
                const double factor = b.strength * decay_->axis(dy);
                const float ox = static_cast<float>(factor * 0.0);
                const float oy = static_cast<float>(factor * dy);
                const int v_end = vertex_[static_cast<std::size_t>(j_end)];
                for (int u = v; u <= v_end; ++u) {
                    out[2 * u] += ox;
                    out[2 * u + 1] += oy;
                }
                j = j_end;
                u0 = v_end + 1;
                continue;
            }
            if (dy == 0 && lo <= v && v <= hi) {
                // The obstacle's own pixel: its inside push instead of a repulsion.
                span(out, lo, v - 1, v, dy, b);
                const std::size_t at = 2 * (static_cast<std::size_t>(y - b.by) * static_cast<std::size_t>(b.bw) +
                                            static_cast<std::size_t>(v - b.bx));
                if (!std::isnan(push[at])) {
                    out[2 * v] += push[at];
                    out[2 * v + 1] += push[at + 1];
                }
                span(out, v + 1, hi, v, dy, b);
            } else {
                span(out, lo, hi, v, dy, b);
            }
        }
    }

    // Columns u0 ... u1 of a run whose nearest obstacle pixel is column v, dy rows away.
    void span(float* out, int u0, int u1, int v, int dy, const BoundaryObstacle& b) const {
        if (u0 > u1) return;
        float* px = out + 2 * static_cast<std::ptrdiff_t>(u0);
        if (floats_) {
            // Float arithmetic on the table's pairs (h/d dx, h/d): the pixels' x and y
            // components in one stream, which the compiler vectorises.
            const float* t = decay_->pairs(dy) + 2 * static_cast<std::ptrdiff_t>(u0 - v);
            add_scaled_pairs(px, t, static_cast<float>(b.strength), static_cast<float>(b.strength * dy),
                             u1 - u0 + 1);
            return;
        }
        if (decay_) {
            const double* factor = decay_->row(dy);
            const double sy = dy;
            for (int u = u0; u <= u1; ++u, px += 2) {
                const int dx = u - v;
                const double s = b.strength * factor[std::abs(dx)];
                px[0] += static_cast<float>(s * dx);
                px[1] += static_cast<float>(s * sy);
            }
        } else {
            for (int u = u0; u <= u1; ++u, px += 2) {
                const Vec2 r = repulsion(Vec2(u - v, dy), b.charge, config_);
                px[0] += static_cast<float>(r.x());
                px[1] += static_cast<float>(r.y());
            }
        }
    }

    const ObstacleMap& map_;
    const FieldConfig& config_;
    std::vector<BoundaryObstacle> obstacles_;
    std::vector<std::vector<std::size_t>> starting_;
    std::vector<int> nearest_rows_, last_;
    std::vector<std::uint8_t> flat_;
    std::vector<int> flat_vertex_, flat_end_;
    std::size_t widest_ = 0;  // the widest bounding box
    std::vector<float> pushes_;
    FeatureTransform inner_;
    std::shared_ptr<const OffsetDecayTable> decay_;
    bool floats_ = false;  // not exact: span in float arithmetic on decay_'s pairs
};


// The far field of many small obstacles on coarser grids (not in paper; FieldConfig::exact
// false). Each small obstacle's repulsion is split by the distance d from its bounding box
// with weights that sum to 1 (hats in log2(d / kNearReach)): level 0, the pixels, alone up to
// kNearReach px and fading out by twice that; level l (spacing 2^l px) centred on
// kNearReach 2^l px; the last level taking everything beyond kNearReach 2^kCoarseLevels px.
// A level's nodes sum the exact value times its weight; every pixel then adds its level-0
// terms (the reference's values where the weight is 1) and the bilinear interpolation of
// each grid. An obstacle's value varies on the scale of d and a grid's spacing is at most
// d / (kNearReach / 2), so the interpolation error is a few per cent of the local value; the
// cutoff's step at the influence radius is smoothed over one spacing of the last grid.
//
// Obstacles of one shape (the same pixels relative to their box corner, and for level l the
// same corner modulo 2^l) have the same weighted values relative to their corner, so each
// such class computes them once (a stencil) and adds the stencil for each member: the noise
// and room maps hold a few hundred shapes among thousands of obstacles. Classes, and the
// members within one, go in a fixed order, so every node and pixel sums in the same order on
// any number of threads.
constexpr int kCoarseLevels = 3;             // grids of 2, 4 and 8 px spacing
constexpr double kNearReach = 4.5;           // px from the box where level 0 has weight 1
constexpr int kSmallSide = 16;               // boundary form: box sides of a small obstacle
constexpr double kExactVisitsPerPixel = 24;  // the exact sum beyond this: coarse far field

class CoarseFarField {
   public:
    //! Builds the far field of the obstacles flagged in `small` (by index in map.obstacles()).
    CoarseFarField(const ObstacleMap& map, const FieldConfig& config,
                   const std::vector<std::uint8_t>& small)
        : map_(map), config_(config) {
        // Weights by integer squared distance from the box, up to where the last level has 1.
        const double top = kNearReach * (1 << kCoarseLevels);
        weight_size_ = static_cast<std::size_t>(std::ceil(top * top)) + 1;
        weights_.assign(static_cast<std::size_t>(kCoarseLevels + 1) * weight_size_, 0.0);
        for (std::size_t d2 = 0; d2 < weight_size_; ++d2) {
            const double t = d2 == 0 ? -1.0 : 0.5 * std::log2(static_cast<double>(d2)) - std::log2(kNearReach);
            for (int l = 0; l <= kCoarseLevels; ++l) {
                double w = std::max(0.0, 1.0 - std::abs(t - l));
                if (l == 0 && t <= 0.0) w = 1.0;
                if (l == kCoarseLevels && t >= l) w = 1.0;
                weights_[static_cast<std::size_t>(l) * weight_size_ + d2] = w;
            }
        }
        collect(small);
        for (int l = 0; l <= kCoarseLevels; ++l) classify(l);
        if (config.repulsion == RepulsionForm::Boundary) {
            // The inside pushes, for the one obstacle of each shape whose stencil level 0 uses.
            FeatureTransform inner;
            for_classes(0, [&](const std::size_t* members, std::size_t) {
                Source& p = sources_[members[0]];
                const Obstacle& o = map.obstacles()[p.obstacle];
                p.push = pushes_.size();
                pushes_.resize(p.push + 2 * static_cast<std::size_t>(p.x1 - p.x0 + 1) * static_cast<std::size_t>(p.y1 - p.y0 + 1));
                inside_pushes(map, o, p.charge, config, inner, pushes_.data() + p.push);
            });
        }
        for (int l = 1; l <= kCoarseLevels; ++l) {
            const int c = 1 << l;
            Grid g;
            g.rows = (map.height() - 1) / c + 2;
            g.cols = (map.width() - 1) / c + 2;
            g.values.assign(2 * static_cast<std::size_t>(g.rows) * static_cast<std::size_t>(g.cols), 0.0f);
            grids_.push_back(std::move(g));
        }
    }

    [[nodiscard]] bool empty() const { return sources_.empty(); }
    [[nodiscard]] int grid_rows(int level) const { return grids_[static_cast<std::size_t>(level - 1)].rows; }
    [[nodiscard]] int grid_cols(int level) const { return grids_[static_cast<std::size_t>(level - 1)].cols; }

    //! Sums node rows [i0, i1) of level `level` (1 ... kCoarseLevels); disjoint bands are
    //! independent.
    void accumulate(int level, int i0, int i1) {
        Grid& g = grids_[static_cast<std::size_t>(level - 1)];
        const int c = 1 << level;
        const double* w = weights_.data() + static_cast<std::size_t>(level) * weight_size_;
        const bool last = level == kCoarseLevels;
        const double outer = kNearReach * (1 << (level + 1));  // weight 0 beyond (not last)
        const double inner = kNearReach * (1 << (level - 1));  // weight 0 within
        const double diagonal = std::hypot(map_.width(), map_.height()) + c;
        Stencil st;
        Batch batch;
        // Node offsets from the corner's node that p's reach touches: rows [ra, rb], columns
        // [ca, cb].
        auto bounds = [&](const Source& p, int& ra, int& rb, int& ca, int& cb) {
            const double reach = std::min(last ? p.radius : outer, diagonal);
            const int r = static_cast<int>(std::ceil(reach));
            const int rx = p.x0 - c * floor_div(p.x0, c), ry = p.y0 - c * floor_div(p.y0, c);
            ra = ceil_div(ry - r, c);
            rb = floor_div(ry + (p.y1 - p.y0) + r, c);
            ca = ceil_div(rx - r, c);
            cb = floor_div(rx + (p.x1 - p.x0) + r, c);
        };
        // p's weighted values at the node offsets of rows [na, nb] (within its bounds), at the
        // column offsets [ja_need, jb_need] (the others stay 0).
        auto evaluate = [&](const Source& p, int na, int nb, int ja_need, int jb_need) {
            int ra = 0, rb = 0, cb = 0;
            bounds(p, ra, rb, st.ca, cb);
            st.na = std::max(na, ra);
            st.nb = std::min(nb, rb);
            st.any = false;
            if (st.na > st.nb) return;
            const double reach = std::min(last ? p.radius : outer, diagonal);
            st.width = cb - st.ca + 1;
            const auto rows = static_cast<std::size_t>(st.nb - st.na + 1);
            st.values.assign(2 * rows * static_cast<std::size_t>(st.width), 0.0f);
            const int pi = floor_div(p.y0, c), pj = floor_div(p.x0, c);
            const double reach2 = reach * reach, inner2 = inner * inner;
            // Per stencil row, the columns [first, last] (offsets from ca) holding a value.
            st.extent.assign(2 * rows, 0);
            for (int ri = st.na; ri <= st.nb; ++ri) {
                int* span = st.extent.data() + 2 * (ri - st.na);
                span[0] = st.width;
                span[1] = -1;
                const int y = (pi + ri) * c;
                const std::int64_t ey = y < p.y0 ? p.y0 - y : (y > p.y1 ? y - p.y1 : 0);
                float* row = st.values.data() + 2 * static_cast<std::size_t>(ri - st.na) * static_cast<std::size_t>(st.width);
                // The row's columns within reach: |x - box| <= m.
                const double room = reach2 - static_cast<double>(ey * ey);
                if (room < 0.0) continue;
                auto m = static_cast<std::int64_t>(std::sqrt(room));
                while (static_cast<double>((m + 1) * (m + 1) + ey * ey) <= reach2) ++m;
                while (m > 0 && static_cast<double>(m * m + ey * ey) > reach2) --m;
                const int ja = std::max({st.ca, ja_need, ceil_div(p.x0 - static_cast<int>(m), c) - pj});
                const int jb = std::min({cb, jb_need, floor_div(p.x1 + static_cast<int>(m), c) - pj});
                // The row's nodes of non-zero weight, then their values in one batch.
                batch.clear(jb - ja + 1);
                for (int rj = ja; rj <= jb; ++rj) {
                    const int x = (pj + rj) * c;
                    const std::int64_t ex = x < p.x0 ? p.x0 - x : (x > p.x1 ? x - p.x1 : 0);
                    const std::int64_t d2 = ex * ex + ey * ey;
                    if (static_cast<double>(d2) <= inner2 || static_cast<double>(d2) > reach2) continue;
                    const double weight = static_cast<std::size_t>(d2) < weight_size_ ? w[d2] : (last ? 1.0 : 0.0);
                    if (weight == 0.0) continue;
                    batch.add(x, rj - st.ca, weight);
                }
                if (batch.size() == 0) continue;
                // The columns rise: the first and the last node hold the row's extent.
                span[0] = batch.column[0];
                span[1] = batch.column[batch.size() - 1];
                st.any = true;
                values(p, y, batch, row);
            }
        };
        // Adds the stencil with its corner's node at (bi, bj), rows in the band.
        auto add = [&](int bi, int bj) {
            for (int ri = std::max(st.na, i0 - bi); ri <= std::min(st.nb, i1 - 1 - bi); ++ri) {
                if (bi + ri < 0 || bi + ri >= g.rows) continue;
                const int* span = st.extent.data() + 2 * (ri - st.na);
                const int ja = std::max(0, bj + st.ca + span[0]);
                const int jb = std::min(g.cols - 1, bj + st.ca + span[1]);
                if (ja > jb) continue;
                const float* from = st.values.data() + 2 * (static_cast<std::size_t>(ri - st.na) * static_cast<std::size_t>(st.width) +
                                                            static_cast<std::size_t>(ja - bj - st.ca));
                float* to = g.values.data() + 2 * (static_cast<std::size_t>(bi + ri) * static_cast<std::size_t>(g.cols) +
                                                    static_cast<std::size_t>(ja));
                const std::size_t n = 2 * static_cast<std::size_t>(jb - ja + 1);
                for (std::size_t k = 0; k < n; ++k) to[k] += from[k];
            }
        };
        const auto& order = orders_[static_cast<std::size_t>(level)];
        const auto& starts = class_starts_[static_cast<std::size_t>(level)];
        auto members_of = [&](std::size_t k) { return order.data() + starts[k]; };
        auto count_of = [&](std::size_t k) { return starts[k + 1] - starts[k]; };
        const std::size_t classes = starts.size() - 1;
        for (std::size_t k = 0; k < classes; ++k) {
            const std::size_t* members = members_of(k);
            // The stencil's rows that the members' corners in the band need, and its columns
            // that fall on the grid for some member.
            int ka = 0, kb = 0, kc = 0, kd = 0;
            bounds(sources_[members[0]], ka, kb, kc, kd);
            int a = kb + 1, b = ka - 1, ja = kd + 1, jb = kc - 1;
            for (std::size_t m = 0; m < count_of(k); ++m) {
                const int bi = floor_div(corners_[members[m]][1], c);
                const int bj = floor_div(corners_[members[m]][0], c);
                a = std::min(a, i0 - bi);
                b = std::max(b, i1 - 1 - bi);
                ja = std::min(ja, -bj);
                jb = std::max(jb, g.cols - 1 - bj);
            }
            evaluate(sources_[members[0]], a, b, ja, jb);
            if (!st.any) continue;
            for (std::size_t m = 0; m < count_of(k); ++m) {
                const auto& corner = corners_[members[m]];
                add(floor_div(corner[1], c), floor_div(corner[0], c));
            }
        }
    }

    //! Adds rows [y0, y1) of the small obstacles' repulsion to f: level 0 class by class,
    //! then the grids' interpolation (all levels accumulated first).
    void add_rows(VectorField& f, int y0, int y1) const {
        const int W = map_.width();
        const double* w0 = weights_.data();
        const int reach = static_cast<int>(std::ceil(2.0 * kNearReach));
        std::vector<float> stencil;
        Batch batch;
        for_classes(0, [&](const std::size_t* members, std::size_t count) {
            const Source& p = sources_[members[0]];
            const int bw = p.x1 - p.x0 + 1, bh = p.y1 - p.y0 + 1;
            int na = bh + reach, nb = -reach - 1;  // the row offsets some member needs
            for (std::size_t m = 0; m < count; ++m) {
                const int sy = corners_[members[m]][1];
                na = std::min(na, std::max(-reach, y0 - sy));
                nb = std::max(nb, std::min(bh - 1 + reach, y1 - 1 - sy));
            }
            if (na > nb) return;
            const int width = bw + 2 * reach;
            stencil.assign(2 * static_cast<std::size_t>(nb - na + 1) * static_cast<std::size_t>(width), 0.0f);
            for (int dy = na; dy <= nb; ++dy) {
                const std::int64_t ey = dy < 0 ? -dy : (dy >= bh ? dy - bh + 1 : 0);
                float* row = stencil.data() + 2 * static_cast<std::size_t>(dy - na) * static_cast<std::size_t>(width);
                batch.clear(bw + 2 * reach);
                for (int dx = -reach; dx < bw + reach; ++dx) {
                    const std::int64_t ex = dx < 0 ? -dx : (dx >= bw ? dx - bw + 1 : 0);
                    const auto d2 = static_cast<std::size_t>(ex * ex + ey * ey);
                    if (d2 >= weight_size_ || w0[d2] == 0.0) continue;
                    float* out = row + 2 * (dx + reach);
                    if (ex == 0 && ey == 0 && config_.repulsion == RepulsionForm::Boundary &&
                        masks_[p.mask + static_cast<std::size_t>(dy * bw + dx)] != 0) {
                        const std::size_t at = p.push + 2 * static_cast<std::size_t>(dy * bw + dx);
                        if (!std::isnan(pushes_[at])) {
                            out[0] = pushes_[at];
                            out[1] = pushes_[at + 1];
                        }
                        continue;
                    }
                    batch.add(p.x0 + dx, dx + reach, w0[d2]);
                }
                values(p, p.y0 + dy, batch, row);
            }
            for (std::size_t m = 0; m < count; ++m) {
                const int sx = corners_[members[m]][0], sy = corners_[members[m]][1];
                const int xa = std::max(0, sx - reach), xb = std::min(W - 1, sx + bw - 1 + reach);
                for (int dy = std::max(na, y0 - sy); dy <= std::min(nb, y1 - 1 - sy); ++dy) {
                    const float* from = stencil.data() + 2 * (static_cast<std::size_t>(dy - na) * static_cast<std::size_t>(width) +
                                                              static_cast<std::size_t>(xa - (sx - reach)));
                    float* to = f.data.data() + 2 * (static_cast<std::ptrdiff_t>(sy + dy) * W + xa);
                    const std::size_t n = 2 * static_cast<std::size_t>(xb - xa + 1);
                    for (std::size_t k = 0; k < n; ++k) to[k] += from[k];
                }
            }
        });
        interpolate(f, y0, y1);
    }

   private:
    struct Source {
        std::int32_t label = 0;
        int shape = 0;  // equal for obstacles with equal values relative to their corner
        double charge = 0.0, strength = 0.0, radius = 0.0, radius2 = 0.0;
        int reach2 = 0;  // the integer squared distances d2 <= radius2: d2 <= reach2
        Vec2 centroid = Vec2::Zero();
        int x0 = 0, y0 = 0, x1 = 0, y1 = 0;  // bounding box, inclusive (centroid form: its pixel)
        std::size_t mask = 0;                // offset in masks_ of its pixels over the box
        std::size_t edge = 0, edge_end = 0;  // its pixels that can be nearest (boundary form)
        std::size_t ends = 0, ends_end = 0;  // its edge columns' top and bottom pixels
        std::size_t push = 0;      // its inside pushes over the box (boundary form, class firsts)
        std::size_t obstacle = 0;  // index in map.obstacles()
    };
    struct Grid {
        int rows = 0, cols = 0;
        std::vector<float> values;  // (x, y) per node, node (i, j) at pixel (j 2^l, i 2^l)
    };

    static int floor_div(int a, int b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }
    static int ceil_div(int a, int b) { return -floor_div(-a, b); }

    void collect(const std::vector<std::uint8_t>& small) {
        const int W = map_.width(), H = map_.height();
        const std::int32_t* labels = map_.labels().data();
        auto label_at = [&](int x, int y) { return labels[static_cast<std::ptrdiff_t>(y) * W + x]; };
        double largest_radius = 0.0;
        FeatureTransform inner;
        struct Hash {
            std::size_t operator()(const std::vector<std::int64_t>& key) const {
                std::uint64_t h = 1469598103934665603ULL;
                for (const std::int64_t v : key) h = (h ^ static_cast<std::uint64_t>(v)) * 1099511628211ULL;
                return static_cast<std::size_t>(h);
            }
        };
        // Shapes by the hash of their key; equal hashes chain through next, keys compared.
        std::unordered_map<std::uint64_t, int> first_shape;
        std::vector<int> next;
        std::vector<std::size_t> key_at;
        std::vector<std::int64_t> keys, key;
        const auto& all = map_.obstacles();
        for (std::size_t i = 0; i < all.size(); ++i) {
            if (small[i] == 0) continue;
            const Obstacle& o = all[i];
            const double charge = static_cast<double>(o.area) / config_.k_region;  // eq. 4
            const double radius = influence_radius(charge, config_);
            if (radius == 0.0) continue;  // weaker than the cutoff everywhere, inside too
            largest_radius = std::max(largest_radius, radius);
            Source s;
            s.label = o.label;
            s.charge = charge;
            s.strength = config_.q_robot * charge;
            s.radius = radius;
            s.radius2 = radius * radius;
            s.reach2 = s.radius2 >= std::numeric_limits<int>::max()
                           ? std::numeric_limits<int>::max()
                           : static_cast<int>(std::floor(s.radius2));
            s.centroid = o.centroid;
            key.clear();
            if (config_.repulsion == RepulsionForm::Centroid) {
                // Distances for the weights from the pixel the reference grows its region from.
                s.x0 = s.x1 = static_cast<int>(std::floor(o.centroid.x()));
                s.y0 = s.y1 = static_cast<int>(std::floor(o.centroid.y()));
                const double fx = o.centroid.x() - s.x0, fy = o.centroid.y() - s.y0;
                std::int64_t bx = 0, by = 0;
                std::memcpy(&bx, &fx, sizeof bx);
                std::memcpy(&by, &fy, sizeof by);
                key = {o.area, bx, by};
            } else {
                s.x0 = o.x;
                s.y0 = o.y;
                s.x1 = o.x + o.width - 1;
                s.y1 = o.y + o.height - 1;
                s.mask = masks_.size();
                masks_.resize(s.mask + static_cast<std::size_t>(o.width) * static_cast<std::size_t>(o.height), 0);
                // The pixels that can be nearest from outside: those with a 4-neighbour in
                // the map that is not the obstacle's (a step towards any outside point from
                // another obstacle pixel would come closer), in scan order.
                s.edge = edge_.size();
                for (int y = s.y0; y <= s.y1; ++y) {
                    for (int x = s.x0; x <= s.x1; ++x) {
                        if (label_at(x, y) != o.label) continue;
                        masks_[s.mask + static_cast<std::size_t>((y - s.y0) * o.width + (x - s.x0))] = 1;
                        const bool edge = (x > 0 && label_at(x - 1, y) != o.label) ||
                                          (x + 1 < W && label_at(x + 1, y) != o.label) ||
                                          (y > 0 && label_at(x, y - 1) != o.label) ||
                                          (y + 1 < H && label_at(x, y + 1) != o.label);
                        if (edge) edge_.push_back({x - s.x0, y - s.y0});
                    }
                }
                s.edge_end = edge_.size();
                // By column, then row: values() takes the first of equal distance.
                std::sort(edge_.begin() + static_cast<std::ptrdiff_t>(s.edge), edge_.end());
                // Per edge column, its first (top) and last (bottom) pixel: the only
                // candidates of that column for a row above or below the box.
                s.ends = column_tops_.size();
                for (std::size_t e = s.edge; e < s.edge_end; ++e) {
                    if (e == s.edge || edge_[e][0] != edge_[e - 1][0]) {
                        column_tops_.push_back(static_cast<int>(e));
                        column_bottoms_.push_back(static_cast<int>(e));
                    } else {
                        column_bottoms_.back() = static_cast<int>(e);
                    }
                }
                s.ends_end = column_tops_.size();
                s.obstacle = i;
                // The inside push sees the map's edge: obstacles next to it are their own shape.
                const bool inside = o.x > 0 && o.y > 0 && o.x + o.width < W && o.y + o.height < H;
                key = {o.width, o.height, inside ? 0 : static_cast<std::int64_t>(o.label)};
                key.insert(key.end(), masks_.begin() + static_cast<std::ptrdiff_t>(s.mask), masks_.end());
            }
            const std::uint64_t hash = Hash{}(key);
            const auto found = first_shape.find(hash);
            int shape = found == first_shape.end() ? -1 : found->second;
            while (shape >= 0) {
                const std::size_t at = key_at[static_cast<std::size_t>(shape)];
                if (key_at[static_cast<std::size_t>(shape) + 1] - at == key.size() &&
                    std::equal(key.begin(), key.end(), keys.begin() + static_cast<std::ptrdiff_t>(at))) {
                    break;
                }
                shape = next[static_cast<std::size_t>(shape)];
            }
            if (shape < 0) {  // a new shape, first in its hash's chain
                shape = static_cast<int>(next.size());
                next.push_back(found == first_shape.end() ? -1 : found->second);
                first_shape[hash] = shape;
                if (key_at.empty()) key_at.push_back(0);
                keys.insert(keys.end(), key.begin(), key.end());
                key_at.push_back(keys.size());
            }
            s.shape = shape;
            corners_.push_back({s.x0, s.y0});
            sources_.push_back(std::move(s));
        }
        shape_count_ = next.size();
        decay_.emplace(config_, largest_radius, std::hypot(W, H));
    }

    // Level l's classes: sources sorted by shape, then corner modulo 2^l (x, then y), then
    // label: two stable counting sorts, by the corner's residue and then by shape.
    void classify(int level) {
        const int c = 1 << level;
        const std::size_t n = sources_.size();
        std::vector<std::size_t> residue(n), by_residue(n), order(n), starts;
        std::vector<std::size_t> count(static_cast<std::size_t>(c) * static_cast<std::size_t>(c) + 1, 0);
        for (std::size_t i = 0; i < n; ++i) {
            const Source& s = sources_[i];
            const int rx = s.x0 - c * floor_div(s.x0, c), ry = s.y0 - c * floor_div(s.y0, c);
            residue[i] = static_cast<std::size_t>(rx * c + ry);
            ++count[residue[i] + 1];
        }
        for (std::size_t k = 1; k < count.size(); ++k) count[k] += count[k - 1];
        for (std::size_t i = 0; i < n; ++i) by_residue[count[residue[i]]++] = i;
        std::vector<std::size_t> per_shape(shape_count_ + 1, 0);
        for (std::size_t i = 0; i < n; ++i) ++per_shape[static_cast<std::size_t>(sources_[i].shape) + 1];
        for (std::size_t k = 1; k < per_shape.size(); ++k) per_shape[k] += per_shape[k - 1];
        for (const std::size_t i : by_residue) order[per_shape[static_cast<std::size_t>(sources_[i].shape)]++] = i;
        for (std::size_t k = 0; k < n; ++k) {
            if (k == 0 || sources_[order[k]].shape != sources_[order[k - 1]].shape ||
                residue[order[k]] != residue[order[k - 1]]) {
                starts.push_back(k);
            }
        }
        starts.push_back(order.size());
        orders_.push_back(std::move(order));
        class_starts_.push_back(std::move(starts));
    }

    template <class Visit>
    void for_classes(int level, Visit visit) const {
        const auto& order = orders_[static_cast<std::size_t>(level)];
        const auto& starts = class_starts_[static_cast<std::size_t>(level)];
        for (std::size_t k = 0; k + 1 < starts.size(); ++k) {
            visit(order.data() + starts[k], starts[k + 1] - starts[k]);
        }
    }

    // Each level's bilinear interpolation, in float: per level, the row's two node rows
    // blended once (weights (1 - fy, fy)), then along x by the pixel's (1 - fx, fx).
    void interpolate(VectorField& f, int y0, int y1) const {
        const int W = map_.width();
        std::vector<float> blended;
        for (int y = y0; y < y1; ++y) {
            float* out = f.data.data() + 2 * static_cast<std::ptrdiff_t>(y) * W;
            for (int l = 1; l <= kCoarseLevels; ++l) {
                const Grid& g = grids_[static_cast<std::size_t>(l - 1)];
                const int c = 1 << l;
                const int i = y >> l;
                const float fy = static_cast<float>(y - i * c) / static_cast<float>(c);
                const float* a = g.values.data() + 2 * static_cast<std::size_t>(i) * static_cast<std::size_t>(g.cols);
                const float* b = a + 2 * static_cast<std::size_t>(g.cols);
                const auto n = 2 * static_cast<std::size_t>(g.cols);
                blended.resize(n);
                for (std::size_t k = 0; k < n; ++k) blended[k] = (1.0f - fy) * a[k] + fy * b[k];
                const float step = 1.0f / static_cast<float>(c);
                for (int x = 0; x < W; ++x) {
                    const int j = x >> l;
                    const float fx = static_cast<float>(x - j * c) * step;
                    const float* p = blended.data() + 2 * static_cast<std::size_t>(j);
                    out[2 * x] += (1.0f - fx) * p[0] + fx * p[2];
                    out[2 * x + 1] += (1.0f - fx) * p[1] + fx * p[3];
                }
            }
        }
    }

    // One class's weighted values at node offsets: rows [na, nb], columns from ca, width
    // columns; per row the columns [extent[0], extent[1]] holding a value.
    struct Stencil {
        int na = 0, nb = -1, ca = 0, width = 0;
        bool any = false;
        std::vector<float> values;
        std::vector<int> extent;
    };

    // Nodes of one row for values(): their x, stencil column and weight, in rising columns;
    // best and nearest are values()'s scratch.
    struct Batch {
        std::vector<int> x, column, best, nearest;
        std::vector<double> weight;
        std::size_t count = 0;
        //! Empties the batch for at most `capacity` nodes.
        void clear(int capacity) {
            const auto n = static_cast<std::size_t>(std::max(0, capacity));
            if (x.size() < n) {
                for (auto* v : {&x, &column, &best, &nearest}) v->resize(n);
                weight.resize(n);
            }
            count = 0;
        }
        void add(int at, int stencil_column, double w) {
            x[count] = at;
            column[count] = stencil_column;
            weight[count] = w;
            ++count;
        }
        [[nodiscard]] std::size_t size() const { return count; }
    };

    // value(s, x, y) times each node's weight for the batch's pixels of row y, as floats
    // into row[2 column], row[2 column + 1] (left as they are where the value is 0, which
    // the caller has zeroed). The boundary form searches the nearest edge pixel for all of
    // them at once (edge pixels by column, then row, so the first of equal distance is the
    // reference's choice), in integers the compiler vectorises.
    void values(const Source& s, int y, Batch& b, float* row) const {
        const std::size_t n = b.size();
        const bool small_offsets = map_.width() < 16384 && map_.height() < 16384;
        if (config_.repulsion == RepulsionForm::Centroid || !small_offsets) {
            for (std::size_t k = 0; k < n; ++k) {
                const Vec2 v = value(s, b.x[k], y);
                float* out = row + 2 * b.column[k];
                out[0] = static_cast<float>(b.weight[k] * v.x());
                out[1] = static_cast<float>(b.weight[k] * v.y());
            }
            return;
        }
        int* best = b.best.data();
        int* nearest = b.nearest.data();
        const int* xs = b.x.data();
        const int ry = y - s.y0;
        const std::size_t entries = decay_->usable() ? decay_->size() : 0;  // of the table
        // The first candidate sets every node's nearest, the others replace only a nearer one.
        auto candidate = [&](int index, bool first) {
            const auto e = static_cast<std::size_t>(index);
            const int ex = s.x0 + edge_[e][0];
            const int dy = ry - edge_[e][1];
            const int dy2 = dy * dy;
            if (first) {
                for (std::size_t k = 0; k < n; ++k) {
                    const int dx = xs[k] - ex;
                    best[k] = dx * dx + dy2;
                    nearest[k] = index;
                }
                return;
            }
            for (std::size_t k = 0; k < n; ++k) {
                const int dx = xs[k] - ex;
                const int d2 = dx * dx + dy2;
                const bool better = d2 < best[k];
                best[k] = better ? d2 : best[k];
                nearest[k] = better ? index : nearest[k];
            }
        };
        if (ry < 0 || ry > s.y1 - s.y0) {
            // Above (below) the box, a column's nearest pixel is its top (bottom) one; the
            // columns in order keep the first of equal distance.
            const std::vector<int>& ends = ry < 0 ? column_tops_ : column_bottoms_;
            for (std::size_t c = s.ends; c < s.ends_end; ++c) candidate(ends[c], c == s.ends);
        } else {
            for (std::size_t e = s.edge; e < s.edge_end; ++e) candidate(static_cast<int>(e), e == s.edge);
        }
        if (s.edge == s.edge_end) return;  // no pixel of s has a neighbour outside it
        for (std::size_t k = 0; k < n; ++k) {
            const int d2 = best[k];
            if (d2 == 0 || d2 > s.reach2) continue;
            const auto& q = edge_[static_cast<std::size_t>(nearest[k])];
            const double rx = xs[k] - s.x0 - q[0], rr = ry - q[1];
            double vx = 0.0, vy = 0.0;
            if (static_cast<std::size_t>(d2) < entries) {
                const double factor = s.strength * (*decay_)[static_cast<std::size_t>(d2)];
                vx = factor * rx;
                vy = factor * rr;
            } else {
                const Vec2 v = repulsion(Vec2(rx, rr), s.charge, config_);
                vx = v.x();
                vy = v.y();
            }
            float* out = row + 2 * b.column[k];
            out[0] = static_cast<float>(b.weight[k] * vx);
            out[1] = static_cast<float>(b.weight[k] * vy);
        }
    }

    // The repulsion of s at pixel (x, y) outside it, as the reference computes it: from the
    // nearest obstacle pixel (ties to the lower column, then row, as its feature transform
    // breaks them) or from the centroid.
    [[nodiscard]] Vec2 value(const Source& s, int x, int y) const {
        if (config_.repulsion == RepulsionForm::Centroid) {
            const Vec2 r = Vec2(x, y) - s.centroid;  // eq. 1
            return r.norm() <= s.radius ? repulsion(r, s.charge, config_) : Vec2::Zero();
        }
        std::int64_t best = std::numeric_limits<std::int64_t>::max();
        int bx = 0, by = 0;
        const int rx = x - s.x0, ry = y - s.y0;
        for (std::size_t k = s.edge; k < s.edge_end; ++k) {
            const std::int64_t dx = rx - edge_[k][0], dy = ry - edge_[k][1];
            const std::int64_t d2 = dx * dx + dy * dy;
            if (d2 < best || (d2 == best && (edge_[k][0] < bx || (edge_[k][0] == bx && edge_[k][1] < by)))) {
                best = d2;
                bx = edge_[k][0];
                by = edge_[k][1];
            }
        }
        const double d2 = static_cast<double>(best);
        if (best == 0 || d2 > s.radius2) return Vec2::Zero();
        const Vec2 r(rx - bx, ry - by);
        if (decay_->usable() && d2 < static_cast<double>(decay_->size())) {
            return (s.strength * (*decay_)[static_cast<std::size_t>(best)]) * r;
        }
        return repulsion(r, s.charge, config_);
    }

    const ObstacleMap& map_;
    const FieldConfig& config_;
    std::vector<Source> sources_;
    std::vector<std::array<int, 2>> corners_;  // (x0, y0) of each source, compact
    std::vector<std::array<int, 2>> edge_;  // relative to the source's corner
    std::vector<int> column_tops_, column_bottoms_;  // indices in edge_, per source's column
    std::vector<float> pushes_;
    std::vector<std::uint8_t> masks_;  // each boundary source's own pixels over its box
    std::size_t shape_count_ = 0;
    std::optional<DecayTable> decay_;
    std::size_t weight_size_ = 0;
    std::vector<double> weights_;  // (kCoarseLevels + 1) rows of weight_size_ entries
    std::vector<std::vector<std::size_t>> orders_, class_starts_;  // per level
    std::vector<Grid> grids_;
};

// GCC turns the branches of a loop into vector selects only if floating-point comparisons
// may be assumed not to trap; the values computed are the same either way.
#if defined(__GNUC__) && !defined(__clang__)
#define HPSO_SELECTS_DO_NOT_TRAP __attribute__((optimize("no-trapping-math")))
#else
#define HPSO_SELECTS_DO_NOT_TRAP
#endif

// Attraction as attraction_field computes it (the operations of attraction_direction, in the
// same order, on plain doubles so that the compiler can vectorise across pixels).
// kRounded: the unit vector as v times magnitude / |v| (two divisions per pixel instead of
// three; a unit in the last place of a double apart). The projection keeps its division,
// which puts the target exactly on a pixel of the line, so that the line's own pixels keep 0.
template <bool kRounded>
HPSO_ALSO_AVX2 HPSO_SELECTS_DO_NOT_TRAP void fill_attraction(VectorField& f, const Segment& finish,
                                              const FieldConfig& config, int y0, int y1) {
    const double magnitude = config.q_robot * config.q_line;
    const double ax = finish.a.x(), ay = finish.a.y(), bx = finish.b.x(), by = finish.b.y();
    const double dx = bx - ax, dy = by - ay;
    const double len2 = dx * dx + dy * dy;
    const bool point = len2 == 0.0;
    for (int y = y0; y < y1; ++y) {
        float* out = f.data.data() + 2 * static_cast<std::ptrdiff_t>(y) * f.width;
        const double py = y;
        for (int x = 0; x < f.width; ++x) {
            const double px = x;
            const double q = ((px - ax) * dx + (py - ay) * dy) / len2;
            const double t = point ? -1.0 : q;  // a point finish: always its one point
            double tx = ax + t * dx, ty = ay + t * dy;
            tx = t > 1.0 ? bx : tx;
            ty = t > 1.0 ? by : ty;
            tx = t < 0.0 ? ax : tx;
            ty = t < 0.0 ? ay : ty;
            const double vx = tx - px, vy = ty - py;
            // 0 + float(...) as the reference adds to a zero field (turns -0 into +0).
            if constexpr (kRounded) {
                const double n2 = vx * vx + vy * vy;
                const double scale = magnitude / std::sqrt(n2);  // selected away where n2 == 0
                out[2 * x] = 0.0f + static_cast<float>(n2 == 0.0 ? 0.0 : scale * vx);
                out[2 * x + 1] = 0.0f + static_cast<float>(n2 == 0.0 ? 0.0 : scale * vy);
            } else {
                const double n = std::sqrt(vx * vx + vy * vy);
                const double qx = vx / n, qy = vy / n;  // selected away where n == 0
                const double ux = n == 0.0 ? 0.0 : qx, uy = n == 0.0 ? 0.0 : qy;
                out[2 * x] = 0.0f + static_cast<float>(magnitude * ux);
                out[2 * x + 1] = 0.0f + static_cast<float>(magnitude * uy);
            }
        }
    }
}

// Eq. 6's normalisation. Exact (kFloats false): float(f / hypot(f)) per component, bit for
// bit. f / sqrt(fx^2 + fy^2), computed with one reciprocal, is within a few units in the last
// place of f / hypot(f), so where the float of every double in a relative band much wider
// than that is the same float, it is the reference's float; elsewhere (and where the squares
// could under- or overflow, or f is 0) hypot decides. kFloats: in float arithmetic (a few
// units in the last place of a float from the reference's), f = a + r, f / sqrt(f.f) on
// several pixels at a time; where f.f could under- or overflow a float, or f is 0, hypot decides.
template <bool kFloats>
HPSO_ALSO_AVX2 void normalise(const VectorField& attraction, const VectorField& repulsion, VectorField& net,
               int y0, int y1) {
    constexpr double kSlack = 64.0 * std::numeric_limits<double>::epsilon();
    constexpr std::size_t kChunk = 512;  // pixels per vectorised pass
    const auto row = static_cast<std::size_t>(net.width);
    const std::size_t pixels = static_cast<std::size_t>(y1) * row;
    const float* a = attraction.data.data();
    const float* r = repulsion.data.data();
    float* out = net.data.data();
    std::uint8_t doubtful[kChunk];
    for (std::size_t begin = static_cast<std::size_t>(y0) * row; begin < pixels; begin += kChunk) {
        const std::size_t count = std::min(kChunk, pixels - begin);
        const std::size_t i0 = 2 * begin;
        std::uint8_t any_doubtful = 0;
        for (std::size_t k = 0; k < count; ++k) {
            const std::size_t i = i0 + 2 * k;
            if constexpr (kFloats) {
                const float fx = a[i] + r[i], fy = a[i + 1] + r[i + 1];
                const float n2 = fx * fx + fy * fy;
                const float inverse = 1.0f / std::sqrt(n2);
                out[i] = fx * inverse;
                out[i + 1] = fy * inverse;
                doubtful[k] = static_cast<std::uint8_t>(!(n2 > 1e-30f) | !(n2 < 1e30f));
                any_doubtful |= doubtful[k];
            } else {
                const double fx = double{a[i]} + double{r[i]};
                const double fy = double{a[i + 1]} + double{r[i + 1]};
                const double n2 = fx * fx + fy * fy;
                const double inverse = 1.0 / std::sqrt(n2);  // within the slack too
                const double qx = fx * inverse, qy = fy * inverse;
                const float lx = static_cast<float>(qx * (1.0 - kSlack));
                const float hx = static_cast<float>(qx * (1.0 + kSlack));
                const float ly = static_cast<float>(qy * (1.0 - kSlack));
                const float hy = static_cast<float>(qy * (1.0 + kSlack));
                out[i] = lx;
                out[i + 1] = ly;
                doubtful[k] = static_cast<std::uint8_t>(!(lx == hx) | !(ly == hy) | !(n2 > 1e-280) |
                                                        !(n2 < 1e280));
                any_doubtful |= doubtful[k];
            }
        }
        for (std::size_t k = 0; any_doubtful != 0 && k < count; ++k) {
            if (doubtful[k] == 0) continue;
            const std::size_t i = i0 + 2 * k;
            const double fx = double{a[i]} + double{r[i]};
            const double fy = double{a[i + 1]} + double{r[i + 1]};
            const double norm = std::hypot(fx, fy);
            out[i] = norm > 0.0 ? static_cast<float>(fx / norm) : 0.0f;
            out[i + 1] = norm > 0.0 ? static_cast<float>(fy / norm) : 0.0f;
        }
    }
}

// The repulsion of the map's four sides when its edge is an obstacle (FieldConfig::
// edge_repulsion; not in paper). Each side is a straight obstacle along the pixel centres
// just beyond it, of charge side length x edge_strip / K_Region (eq. 4); the boundary form's
// nearest point on it is the foot of the perpendicular, so pixel (x, y) is pushed along the
// inward normal with eq. 5's magnitude at distance x + 1 (left), W - x (right), y + 1 (top)
// and H - y (bottom), dropped beyond the side's influence radius. Both forms use this
// nearest point (a side's centroid would push along the side near its ends). The profile of
// one side depends only on the distance, so it is tabulated once per column and per row:
// O(W + H) evaluations of eq. 5 and four additions per pixel.
class EdgeRepulsion {
   public:
    EdgeRepulsion(const ObstacleMap& map, const FieldConfig& config) {
        if (!config.edge_repulsion || map.edge() != MapEdge::Obstacle) return;
        const int height = map.height(), width = map.width();
        // Column x's push from the left side minus the right side's, row y's from the top
        // minus the bottom's.
        along_x_ = side_pair(width, height, config);
        along_y_ = side_pair(height, width, config);
    }
    [[nodiscard]] bool active() const { return !along_x_.empty(); }

    //! Adds rows [y0, y1); independent for disjoint bands.
    void add_rows(VectorField& f, int y0, int y1) const {
        if (!active()) return;
        for (int y = y0; y < y1; ++y) {
            const double fy = along_y_[static_cast<std::size_t>(y)];
            for (int x = 0; x < f.width; ++x) {
                add(f, x, y, Vec2(along_x_[static_cast<std::size_t>(x)], fy));
            }
        }
    }

   private:
    // For positions 0 ... n - 1 between two sides of length `length`: the push of the side at
    // -1 (positive) plus that of the side at n (negative).
    static std::vector<double> side_pair(int n, int length, const FieldConfig& config) {
        const double charge = static_cast<double>(length) * config.edge_strip / config.k_region;
        const double radius = influence_radius(charge, config);
        std::vector<double> push(static_cast<std::size_t>(n), 0.0);
        for (int i = 0; i < n; ++i) {
            const double near_side = i + 1.0, far_side = static_cast<double>(n - i);
            double& p = push[static_cast<std::size_t>(i)];
            if (near_side <= radius) p += repulsion(Vec2(near_side, 0.0), charge, config).x();
            if (far_side <= radius) p -= repulsion(Vec2(far_side, 0.0), charge, config).x();
        }
        return push;
    }

    std::vector<double> along_x_, along_y_;
};

// Runs work(y0, y1) on bands of rows, on as many threads as the machine has cores (at most
// 8, and one per 64 Ki pixels); the bands never share a pixel.
// `threads` > 0 fixes the count (the tests use it to show that it does not matter).
int band_count(int height, int width, int threads) {
    if (threads > 0) return threads;
    const double pixels = static_cast<double>(height) * width;
    const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
    return static_cast<int>(std::clamp(std::floor(pixels / 65536.0), 1.0,
                                       static_cast<double>(std::min(cores, 8u))));
}

template <class Work>
void for_row_bands(int height, int width, Work work, int threads = 0) {
    threads = std::min(band_count(height, width, threads), std::max(1, height));
    // Each band runs in pieces of about 64 Ki pixels with an interruption point before each.
    const int piece = std::max(1, 65536 / std::max(1, width));
    auto rows = [&](int y0, int y1) {
        for (int y = y0; y < y1; y += piece) {
            interruption_point();
            work(y, std::min(y1, y + piece));
        }
    };
    if (threads <= 1) {
        rows(0, height);
        return;
    }
    std::vector<std::thread> pool;
    std::exception_ptr failure;
    std::mutex failure_mutex;
    InterruptRelay relay;
    auto band = [&](int t) {
        try {
            rows(static_cast<int>(static_cast<std::int64_t>(height) * t / threads),
                 static_cast<int>(static_cast<std::int64_t>(height) * (t + 1) / threads));
        } catch (...) {
            const std::lock_guard<std::mutex> lock(failure_mutex);
            if (!failure) failure = std::current_exception();
            relay.stop();
        }
    };
    for (int t = 1; t < threads; ++t) {
        try {
            pool.emplace_back([&band, &relay, t] {
                const InterruptRelay::WorkerScope scope(relay);
                band(t);
            });
        } catch (const std::system_error&) {
            band(t);  // no thread to be had: this band here, with the same result
        }
    }
    band(0);
    relay.join(pool);
    if (failure) std::rethrow_exception(failure);
}


// The repulsion as repulsion_field computes it: the exact part (the boundary form's row sweep
// over the obstacles not left to the coarse far field, or the centroid form's per-obstacle
// sum) plus the coarse far field of the small obstacles.
class Repulsion {
   public:
    Repulsion(const ObstacleMap& map, const FieldConfig& config, std::optional<bool> coarse) {
        const auto& all = map.obstacles();
        std::vector<std::uint8_t> small(all.size(), 0);
        if (coarse.value_or(!config.exact && exact_visits(map, config) >
                                                 kExactVisitsPerPixel * map.height() * map.width())) {
            for (std::size_t i = 0; i < all.size(); ++i) {
                small[i] = static_cast<std::uint8_t>(config.repulsion == RepulsionForm::Centroid ||
                                                     (all[i].width <= kSmallSide && all[i].height <= kSmallSide));
            }
            far_.emplace(map, config, small);
            if (far_->empty()) far_.reset();
        }
        if (config.repulsion == RepulsionForm::Boundary) {
            sweep_.emplace(map, config, small);
        } else if (!far_) {
            centroid_ = true;
        }
    }

    //! The part that is not computed by rows: the centroid form's exact sum, or the far
    //! field's grids; then set_rows sets the rest.
    void prepare(VectorField& f, const ObstacleMap& map, const FieldConfig& config, int bands) {
        if (centroid_) {
            FieldConfig obstacles_only = config;
            obstacles_only.edge_repulsion = false;  // EdgeRepulsion adds the sides by rows
            f = detail::repulsion_field_reference(map, obstacles_only);
        }
        if (!far_) return;
        for (int l = 1; l <= kCoarseLevels; ++l) {
            for_row_bands(far_->grid_rows(l), far_->grid_cols(l),
                          [&](int i0, int i1) { far_->accumulate(l, i0, i1); }, bands);
        }
    }

    //! Sets rows [y0, y1) to the sum of prepare()'s part and the rest (the rows' floats
    //! need not be set before unless prepare() set them); independent for disjoint bands.
    void set_rows(VectorField& f, int y0, int y1) const {
        if (!centroid_) {
            const auto row = 2 * static_cast<std::ptrdiff_t>(f.width);
            std::fill(f.data.data() + y0 * row, f.data.data() + y1 * row, 0.0f);
        }
        if (sweep_) {
            BoundarySweep::Scratch scratch;
            sweep_->add_rows(f, y0, y1, scratch);
        }
        if (far_) far_->add_rows(f, y0, y1);
    }

   private:
    // The pixels the exact sum visits: the influence regions, clipped to the map.
    static double exact_visits(const ObstacleMap& map, const FieldConfig& config) {
        double visits = 0.0;
        for (const Obstacle& o : map.obstacles()) {
            const double radius = influence_radius(static_cast<double>(o.area) / config.k_region, config);
            if (radius == 0.0) continue;
            const cv::Rect box = config.repulsion == RepulsionForm::Centroid
                                     ? cv::Rect(static_cast<int>(std::floor(o.centroid.x())),
                                                static_cast<int>(std::floor(o.centroid.y())), 1, 1)
                                     : cv::Rect(o.x, o.y, o.width, o.height);
            visits += static_cast<double>(grown_region(box, radius, map.height(), map.width()).area());
        }
        return visits;
    }

    std::optional<BoundarySweep> sweep_;
    std::optional<CoarseFarField> far_;
    bool centroid_ = false;
};

}  // namespace

VectorField repulsion_field(const ObstacleMap& map, const FieldConfig& config) {
    config.validate();
    VectorField f = unset_field(map.height(), map.width());
    const int bands = band_count(map.height(), map.width(), 0);
    Repulsion repulsion(map, config, std::nullopt);
    const EdgeRepulsion edges(map, config);
    repulsion.prepare(f, map, config, bands);
    for_row_bands(map.height(), map.width(),
                  [&](int y0, int y1) {
                      repulsion.set_rows(f, y0, y1);
                      edges.add_rows(f, y0, y1);
                  }, bands);
    return f;
}

VectorField attraction_field(int height, int width, const Segment& finish,
                             const FieldConfig& config) {
    config.validate();
    require_field_finish(finish);
    if (height < 1 || width < 1) throw InvalidArgument("attraction_field: empty map");
    VectorField f = unset_field(height, width);
    for_row_bands(height, width, [&](int y0, int y1) { fill_attraction<false>(f, finish, config, y0, y1); });
    return f;
}

PotentialField compute_potential_field(const ObstacleMap& map, const Segment& finish,
                                       const FieldConfig& config) {
    return detail::compute_potential_field_on_threads(map, finish, config, 0);
}

namespace detail {

PotentialField compute_potential_field_on_threads(const ObstacleMap& map, const Segment& finish,
                                                  const FieldConfig& config, int threads,
                                                  std::optional<bool> coarse) {
    config.validate();
    require_field_finish(finish);
    const int height = map.height(), width = map.width();
    if (height < 1 || width < 1) throw InvalidArgument("attraction_field: empty map");
    PotentialField field;
    field.attraction = unset_field(height, width);
    field.repulsion = unset_field(height, width);
    field.net = unset_field(height, width);
    const int bands = band_count(height, width, threads);
    Repulsion repulsion(map, config, coarse);
    const EdgeRepulsion edges(map, config);
    repulsion.prepare(field.repulsion, map, config, bands);
    const bool rounded = !config.exact;
    for_row_bands(height, width, [&](int y0, int y1) {
        if (rounded) {
            fill_attraction<true>(field.attraction, finish, config, y0, y1);
            repulsion.set_rows(field.repulsion, y0, y1);
            edges.add_rows(field.repulsion, y0, y1);
            normalise<true>(field.attraction, field.repulsion, field.net, y0, y1);  // eq. 6
        } else {
            fill_attraction<false>(field.attraction, finish, config, y0, y1);
            repulsion.set_rows(field.repulsion, y0, y1);
            edges.add_rows(field.repulsion, y0, y1);
            normalise<false>(field.attraction, field.repulsion, field.net, y0, y1);
        }
    }, bands);
    return field;
}

VectorField repulsion_field_reference(const ObstacleMap& map, const FieldConfig& config) {
    config.validate();
    VectorField f = zero_field(map.height(), map.width());
    FeatureTransform nearest;
    double largest_radius = 0.0;
    for (const Obstacle& o : map.obstacles()) {
        const double charge = static_cast<double>(o.area) / config.k_region;
        largest_radius = std::max(largest_radius, influence_radius(charge, config));
    }
    const DecayTable decay(config, largest_radius, std::hypot(map.width(), map.height()));
    for (const Obstacle& o : map.obstacles()) {
        interruption_point();
        const double charge = static_cast<double>(o.area) / config.k_region;  // eq. 4
        if (config.repulsion == RepulsionForm::Centroid) {
            add_centroid_repulsion(f, o, charge, config);
        } else {
            add_boundary_repulsion(f, map, o, charge, config, nearest, decay);
        }
    }
    const EdgeRepulsion edges(map, config);
    edges.add_rows(f, 0, f.height);
    return f;
}

VectorField attraction_field_reference(int height, int width, const Segment& finish,
                                       const FieldConfig& config) {
    config.validate();
    require_field_finish(finish);
    if (height < 1 || width < 1) throw InvalidArgument("attraction_field: empty map");
    VectorField f = zero_field(height, width);
    const double magnitude = config.q_robot * config.q_line;
    for (int y = 0; y < height; ++y) {
        for (int x = 0; x < width; ++x) {
            add(f, x, y, magnitude * attraction_direction(finish, Vec2(x, y)));
        }
    }
    return f;
}

PotentialField compute_potential_field_reference(const ObstacleMap& map, const Segment& finish,
                                                 const FieldConfig& config) {
    PotentialField field;
    field.attraction = attraction_field_reference(map.height(), map.width(), finish, config);
    field.repulsion = repulsion_field_reference(map, config);
    field.net = zero_field(map.height(), map.width());
    const std::size_t n = field.net.data.size();
    for (std::size_t i = 0; i < n; i += 2) {
        // Eq. 6: the normalised sum of attraction and all repulsions.
        const double fx = double{field.attraction.data[i]} + double{field.repulsion.data[i]};
        const double fy =
            double{field.attraction.data[i + 1]} + double{field.repulsion.data[i + 1]};
        const double norm = std::hypot(fx, fy);
        if (norm > 0.0) {
            field.net.data[i] = static_cast<float>(fx / norm);
            field.net.data[i + 1] = static_cast<float>(fy / norm);
        }
    }
    return field;
}

}  // namespace detail

}  // namespace hpso
