// Potential field navigation, paper section 2.
//
// Repulsion (eqs. 1-5) is summed over each obstacle's influence region only, so the cost is
// the sum of the regions' areas (at most pixels x obstacles). The boundary form sweeps the
// map row by row (BoundarySweep); the centroid form and the reference implementation of
// both (detail::*_reference) go obstacle by obstacle. Attraction (section 2.2) and
// normalisation (eq. 6) are one pass over the pixels. The fast paths reproduce the
// reference's floats bit for bit, on any number of threads.
#include "hpso/potential_field.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <memory>
#include <mutex>
#include <system_error>
#include <thread>
#include <optional>
#include <iterator>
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

Vec2 VectorField::sample(const Vec2& p) const {
    // Clamped first, so that far-away or huge coordinates round safely; non-negative then,
    // so truncating x + 0.5 rounds to the nearest pixel centre.
    const auto x = static_cast<int>(std::clamp(p.x(), 0.0, width - 1.0) + 0.5);
    const auto y = static_cast<int>(std::clamp(p.y(), 0.0, height - 1.0) + 0.5);
    return at(x, y);
}

namespace {

VectorField zero_field(int height, int width) {
    VectorField f;
    f.height = height;
    f.width = width;
    f.data.assign(2 * static_cast<std::size_t>(height) * static_cast<std::size_t>(width), 0.0f);
    return f;
}

void add(VectorField& f, int x, int y, const Vec2& v) {
    const std::size_t i = 2 * (static_cast<std::size_t>(y) * static_cast<std::size_t>(f.width) +
                               static_cast<std::size_t>(x));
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

// Eq. 5's h(d) / d for the boundary form by offset (|dx|, |dy|): the same doubles as
// DecayTable's entries for d^2 = dx^2 + dy^2, laid out so that a run of pixels in one row reads
// one row of this table in order; entries beyond `limit2` are never read and left 0. The
// entries depend only on tau and K_Decay, so each thread keeps its last table (up to 16 MiB)
// for the next field with the same parameters.
class OffsetDecayTable {
   public:
    static std::shared_ptr<const OffsetDecayTable> get(const FieldConfig& config, int rows,
                                                       int cols, double limit2) {
        thread_local std::shared_ptr<const OffsetDecayTable> kept;
        if (kept && kept->tau_ == config.tau && kept->k_decay_ == config.k_decay &&
            kept->rows_ >= rows && kept->cols_ >= static_cast<std::size_t>(cols) &&
            kept->limit2_ >= limit2) {
            return kept;
        }
        auto table = std::make_shared<const OffsetDecayTable>(config, rows, cols, limit2);
        if (static_cast<double>(rows) * cols <= static_cast<double>(1 << 21)) kept = table;
        return table;
    }

    OffsetDecayTable(const FieldConfig& config, int rows, int cols, double limit2)
        : tau_(config.tau), k_decay_(config.k_decay), limit2_(limit2), rows_(rows),
          cols_(static_cast<std::size_t>(cols)) {
        table_.assign(static_cast<std::size_t>(rows) * cols_, 0.0);
        const int n = std::max(rows, cols);
        for (int a = 0; a < n; ++a) {
            for (int b = a; b < n; ++b) {  // symmetric: (a, b) and (b, a)
                const double d2 = static_cast<double>(a) * a + static_cast<double>(b) * b;
                if (d2 > limit2) break;
                double v = 0.0;
                if (d2 > 0.0) {  // as in DecayTable
                    const double d = std::sqrt(d2);
                    const double decay = d > tau_ ? std::exp(-k_decay_ * (d - tau_) / tau_) : 1.0;
                    v = decay / d;
                }
                if (a < rows && b < cols) table_[static_cast<std::size_t>(a) * cols_ + static_cast<std::size_t>(b)] = v;
                if (b < rows && a < cols) table_[static_cast<std::size_t>(b) * cols_ + static_cast<std::size_t>(a)] = v;
            }
        }
    }
    //! h(d) / d for offsets (dx, |dy|), indexed by |dx|.
    [[nodiscard]] const double* row(int dy) const {
        return table_.data() + static_cast<std::size_t>(std::abs(dy)) * cols_;
    }

   private:
    double tau_, k_decay_, limit2_;
    int rows_;
    std::size_t cols_;
    std::vector<double> table_;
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
        std::vector<std::int64_t> num, den;
        std::vector<double> bound;
        std::vector<std::size_t> active, merged;
    };

    BoundarySweep(const ObstacleMap& map, const FieldConfig& config) : map_(map), config_(config) {
        double largest_radius = 0.0;
        for (const Obstacle& o : map.obstacles()) {
            interruption_point();
            const double charge = static_cast<double>(o.area) / config.k_region;  // eq. 4
            largest_radius = std::max(largest_radius, influence_radius(charge, config));
            prepare(o, charge);
        }
        const double size =
            DecayTable::size_for(largest_radius, std::hypot(map.width(), map.height()));
        if (size > 0.0) {
            const double reach = std::floor(std::min(largest_radius, 1e9));
            const int rows = static_cast<int>(std::min(reach, map.height() - 1.0)) + 1;
            const int cols = static_cast<int>(std::min(reach, map.width() - 1.0)) + 1;
            decay_ = OffsetDecayTable::get(config, rows, cols, size - 1.0);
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
        // trivial envelope: each box column is nearest to itself.
        b.flat = flat_.size();
        for (int yy = 0; yy < b.bh; ++yy) {
            const int* row = block + static_cast<std::ptrdiff_t>(yy) * b.bw;
            flat_.push_back(static_cast<std::uint8_t>(
                row[0] >= 0 && std::all_of(row, row + b.bw, [&](int r) { return r == row[0]; })));
        }
        // The push inside the obstacle, as add_inside_push adds it.
        b.push = pushes_.size();
        pushes_.resize(b.push + 2 * nb * static_cast<std::size_t>(b.bh),
                       std::numeric_limits<float>::quiet_NaN());
        const cv::Rect inner = grown_region(box, 1.0, map_.height(), map_.width());
        bool any_free = false;
        inner_.compute(inner.width, inner.height, [&](int x, int y) {
            const bool free = label_at(inner.x + x, inner.y + y) != o.label;
            any_free = any_free || free;
            return free;
        });
        if (any_free) {
            float* push = pushes_.data() + b.push;
            for (int y = 0; y < inner.height; ++y) {
                for (int x = 0; x < inner.width; ++x) {
                    if (label_at(inner.x + x, inner.y + y) != o.label) continue;
                    const Vec2 out(inner_.nearest_x(x, y) - x, inner_.nearest_y(x, y) - y);
                    const double n = out.norm();
                    if (!(n > 0.0)) continue;
                    const Vec2 v = (config_.q_robot * charge / n) * out;
                    const std::size_t at = 2 * (static_cast<std::size_t>(inner.y + y - o.y) * nb +
                                                static_cast<std::size_t>(inner.x + x - o.x));
                    push[at] = static_cast<float>(v.x());
                    push[at + 1] = static_cast<float>(v.y());
                }
            }
        }
        obstacles_.push_back(b);
    }

    // The lower envelope of the parabolas (u - x)^2 + g(x)^2, g(x) = rows[x] - y, over the
    // box's columns (region coordinates): vertex_[j] is the nearest obstacle column of the
    // region's columns up to end_[j]. Returns the last index, -1 if no column has an obstacle.
    //
    // The reference compares the parabolas' intersections as rounded doubles; within 4096 px
    // two distinct intersections differ by at least 1 / (2 W)^2, far more than their rounding
    // errors, so exact integer comparisons (no division) decide the same. Larger regions use
    // the reference's arithmetic.
    static int envelope(const BoundaryObstacle& b, const int* rows, bool flat, int y, Scratch& s) {
        const auto n = static_cast<std::size_t>(b.bw);
        auto& vertex_ = s.vertex;
        auto& end_ = s.end;
        vertex_.resize(n);
        end_.resize(n);
        int k = -1;
        if (flat) {  // parabolas of one height meet half-way between their columns
            for (int xx = 0; xx < b.bw; ++xx) {
                vertex_[static_cast<std::size_t>(xx)] = b.bx + xx;
                end_[static_cast<std::size_t>(xx)] = b.bx + xx;
            }
            k = b.bw - 1;
        } else if (b.region.width <= 4096 && b.region.height <= 4096) {
            auto& num_ = s.num;
            auto& den_ = s.den;
            num_.resize(n + 1);
            den_.resize(n + 1);
            auto height2 = [&](int xx) {
                const std::int64_t g = rows[xx] - y;
                return g * g;
            };
            for (int xx = 0; xx < b.bw; ++xx) {
                if (rows[xx] < 0) continue;
                const int x = b.bx + xx;
                const std::int64_t fx = height2(xx) + std::int64_t{x} * x;
                std::int64_t num = 0, den = 1;
                while (k >= 0) {
                    const int v = vertex_[static_cast<std::size_t>(k)];
                    num = fx - (height2(v - b.bx) + std::int64_t{v} * v);
                    den = 2 * std::int64_t{x - v};  // parabolas v and x meet at num / den
                    if (k == 0 || num * den_[static_cast<std::size_t>(k)] >
                                      num_[static_cast<std::size_t>(k)] * den) {
                        break;
                    }
                    --k;
                }
                ++k;
                vertex_[static_cast<std::size_t>(k)] = x;
                num_[static_cast<std::size_t>(k)] = num;
                den_[static_cast<std::size_t>(k)] = den;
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
            auto& bound_ = s.bound;
            bound_.resize(n + 1);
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
        const int k = envelope(b, rows, flat_[b.flat + static_cast<std::size_t>(clamped)] != 0, y, scratch);
        const auto& vertex_ = scratch.vertex;
        const auto& end_ = scratch.end;
        if (k < 0) return;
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
                while (j_end < k && vertex_[static_cast<std::size_t>(j_end) + 1] == vertex_[static_cast<std::size_t>(j_end)] + 1 &&
                       end_[static_cast<std::size_t>(j_end) + 1] == vertex_[static_cast<std::size_t>(j_end)] + 1 &&
                       rows[vertex_[static_cast<std::size_t>(j_end)] + 1 - b.bx] == rows[v - b.bx]) {
                    ++j_end;
                }
                const double factor = b.strength * decay_->row(dy)[0];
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
    std::vector<float> pushes_;
    FeatureTransform inner_;
    std::shared_ptr<const OffsetDecayTable> decay_;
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
HPSO_SELECTS_DO_NOT_TRAP void fill_attraction(VectorField& f, const Segment& finish,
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
            const double n = std::sqrt(vx * vx + vy * vy);
            const double qx = vx / n, qy = vy / n;  // selected away where n == 0
            const double ux = n == 0.0 ? 0.0 : qx, uy = n == 0.0 ? 0.0 : qy;
            // 0 + float(...) as the reference adds to a zero field (turns -0 into +0).
            out[2 * x] = 0.0f + static_cast<float>(magnitude * ux);
            out[2 * x + 1] = 0.0f + static_cast<float>(magnitude * uy);
        }
    }
}

// Eq. 6's normalisation, float(f / hypot(f)) per component, bit for bit. f / sqrt(fx^2 + fy^2),
// computed with one reciprocal, is within a few units in the last place of f / hypot(f), so
// where the float of every double in a relative band much wider than that is the same float,
// it is the reference's float; elsewhere (and where the squares could under- or overflow, or
// f is 0) hypot decides.
void normalise(const VectorField& attraction, const VectorField& repulsion, VectorField& net,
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
        for (std::size_t k = 0; k < count; ++k) {
            const std::size_t i = i0 + 2 * k;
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
        }
        for (std::size_t k = 0; k < count; ++k) {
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

// Runs work(y0, y1) on bands of rows, on as many threads as the machine has cores (at most
// 8, and one per 64 Ki pixels); the bands never share a pixel.
// `threads` > 0 fixes the count (the tests use it to show that it does not matter).
template <class Work>
void for_row_bands(int height, int width, Work work, int threads = 0) {
    const double pixels = static_cast<double>(height) * width;
    const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
    if (threads <= 0) {
        threads = static_cast<int>(std::clamp(std::floor(pixels / 65536.0), 1.0,
                                              static_cast<double>(std::min(cores, 8u))));
    }
    threads = std::min(threads, std::max(1, height));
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

}  // namespace

VectorField repulsion_field(const ObstacleMap& map, const FieldConfig& config) {
    config.validate();
    if (config.repulsion == RepulsionForm::Centroid) return detail::repulsion_field_reference(map, config);
    VectorField f = zero_field(map.height(), map.width());
    const BoundarySweep sweep(map, config);
    for_row_bands(map.height(), map.width(), [&](int y0, int y1) {
        BoundarySweep::Scratch scratch;
        sweep.add_rows(f, y0, y1, scratch);
    });
    return f;
}

VectorField attraction_field(int height, int width, const Segment& finish,
                             const FieldConfig& config) {
    config.validate();
    require_field_finish(finish);
    if (height < 1 || width < 1) throw InvalidArgument("attraction_field: empty map");
    VectorField f = zero_field(height, width);
    for_row_bands(height, width, [&](int y0, int y1) { fill_attraction(f, finish, config, y0, y1); });
    return f;
}

PotentialField compute_potential_field(const ObstacleMap& map, const Segment& finish,
                                       const FieldConfig& config) {
    return detail::compute_potential_field_on_threads(map, finish, config, 0);
}

namespace detail {

PotentialField compute_potential_field_on_threads(const ObstacleMap& map, const Segment& finish,
                                                  const FieldConfig& config, int threads) {
    config.validate();
    require_field_finish(finish);
    const int height = map.height(), width = map.width();
    if (height < 1 || width < 1) throw InvalidArgument("attraction_field: empty map");
    PotentialField field;
    field.attraction = zero_field(height, width);
    field.net = zero_field(height, width);
    std::optional<BoundarySweep> sweep;
    if (config.repulsion == RepulsionForm::Centroid) {
        field.repulsion = detail::repulsion_field_reference(map, config);
    } else {
        field.repulsion = zero_field(height, width);
        sweep.emplace(map, config);
    }
    for_row_bands(height, width, [&](int y0, int y1) {
        fill_attraction(field.attraction, finish, config, y0, y1);
        if (sweep) {
            BoundarySweep::Scratch scratch;
            sweep->add_rows(field.repulsion, y0, y1, scratch);
        }
        normalise(field.attraction, field.repulsion, field.net, y0, y1);  // eq. 6
    }, threads);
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
