// Potential field navigation, paper section 2.
//
// Repulsion (eqs. 1-5) is accumulated obstacle by obstacle over each obstacle's influence
// region only, so the cost is the sum of the regions' areas (at most pixels x obstacles).
// Attraction (section 2.2) and normalisation (eq. 6) are one pass over the pixels.
#include "hpso/potential_field.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>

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
        const double reach = std::min(radius, diagonal);
        const double size = std::floor(reach * reach) + 1.0;
        if (size > kMaxEntries) return;  // too big: per-pixel arithmetic instead
        per_distance_.resize(static_cast<std::size_t>(size));
        per_distance_[0] = 0.0;
        for (std::size_t d2 = 1; d2 < per_distance_.size(); ++d2) {
            const double d = std::sqrt(static_cast<double>(d2));
            const double decay =
                d > config.tau ? std::exp(-config.k_decay * (d - config.tau) / config.tau) : 1.0;
            per_distance_[d2] = decay / d;
        }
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

    // Inside the obstacle the boundary form has no direction of its own. Not in paper: push
    // towards the nearest pixel outside the obstacle, at full strength (as within tau).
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

}  // namespace

VectorField repulsion_field(const ObstacleMap& map, const FieldConfig& config) {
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
        const double charge = static_cast<double>(o.area) / config.k_region;  // eq. 4
        if (config.repulsion == RepulsionForm::Centroid) {
            add_centroid_repulsion(f, o, charge, config);
        } else {
            add_boundary_repulsion(f, map, o, charge, config, nearest, decay);
        }
    }
    return f;
}

VectorField attraction_field(int height, int width, const Segment& finish,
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

PotentialField compute_potential_field(const ObstacleMap& map, const Segment& finish,
                                       const FieldConfig& config) {
    PotentialField field;
    field.attraction = attraction_field(map.height(), map.width(), finish, config);
    field.repulsion = repulsion_field(map, config);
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

}  // namespace hpso
