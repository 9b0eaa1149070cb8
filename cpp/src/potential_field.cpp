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

namespace hpso {

void FieldConfig::validate() const {
    require_non_negative(k_region, "k_region", /*strict=*/true);
    require_non_negative(tau, "tau", /*strict=*/true);
    require_non_negative(k_decay, "k_decay");
    require_non_negative(q_robot, "q_robot");
    require_non_negative(q_line, "q_line");
    require_non_negative(cutoff, "cutoff");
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

// For every pixel of `zeros_elsewhere` (CV_8U, 0 = source pixels), the source pixel nearest
// to it, as an index into `sources` (x, y pairs). Uses the Voronoi labelling of
// cv::distanceTransform; the table is built from the labels of the sources themselves.
void nearest_sources(const cv::Mat& zeros_elsewhere, cv::Mat& labels,
                     std::vector<cv::Point>& sources) {
    cv::Mat dist;
    cv::distanceTransform(zeros_elsewhere, dist, labels, cv::DIST_L2, cv::DIST_MASK_5,
                          cv::DIST_LABEL_PIXEL);
    double max_label = 0.0;
    cv::minMaxLoc(labels, nullptr, &max_label);
    sources.assign(static_cast<std::size_t>(max_label) + 1, cv::Point(-1, -1));
    for (int y = 0; y < zeros_elsewhere.rows; ++y) {
        const auto* src = zeros_elsewhere.ptr<std::uint8_t>(y);
        const auto* lab = labels.ptr<std::int32_t>(y);
        for (int x = 0; x < zeros_elsewhere.cols; ++x) {
            if (src[x] == 0) sources[static_cast<std::size_t>(lab[x])] = cv::Point(x, y);
        }
    }
}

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
                            double charge, const FieldConfig& config) {
    const double radius = influence_radius(charge, config);
    if (radius == 0.0) return;  // weaker than the cutoff everywhere, inside too
    const cv::Rect box(o.x, o.y, o.width, o.height);
    const cv::Rect region = grown_region(box, radius, f.height, f.width);
    const int W = map.width();
    const auto& labels = map.labels();

    // 0 on this obstacle's pixels, 255 elsewhere in the region.
    cv::Mat outside(region.height, region.width, CV_8U);
    for (int y = 0; y < region.height; ++y) {
        auto* row = outside.ptr<std::uint8_t>(y);
        const std::int32_t* lab =
            labels.data() + static_cast<std::ptrdiff_t>(region.y + y) * W + region.x;
        for (int x = 0; x < region.width; ++x) row[x] = lab[x] == o.label ? 0 : 255;
    }
    cv::Mat nearest;
    std::vector<cv::Point> sources;
    nearest_sources(outside, nearest, sources);

    for (int y = 0; y < region.height; ++y) {
        const auto* src = outside.ptr<std::uint8_t>(y);
        const auto* lab = nearest.ptr<std::int32_t>(y);
        for (int x = 0; x < region.width; ++x) {
            if (src[x] == 0) continue;  // the obstacle's own pixels: handled below
            const cv::Point q = sources[static_cast<std::size_t>(lab[x])];
            const Vec2 r(x - q.x, y - q.y);  // not in paper: from the nearest obstacle pixel
            if (r.norm() <= radius) add(f, region.x + x, region.y + y, repulsion(r, charge, config));
        }
    }

    // Inside the obstacle the boundary form has no direction of its own. Not in paper: push
    // towards the nearest pixel outside the obstacle, at full strength (as within tau).
    const cv::Rect inner = grown_region(box, 1.0, f.height, f.width);
    cv::Mat inside(inner.height, inner.width, CV_8U);
    for (int y = 0; y < inner.height; ++y) {
        auto* row = inside.ptr<std::uint8_t>(y);
        const std::int32_t* lab =
            labels.data() + static_cast<std::ptrdiff_t>(inner.y + y) * W + inner.x;
        for (int x = 0; x < inner.width; ++x) row[x] = lab[x] == o.label ? 255 : 0;
    }
    const bool fills_map = inner.width == f.width && inner.height == f.height &&
                           cv::countNonZero(inside) == inner.area();
    if (fills_map) return;  // no free pixel anywhere: nothing to push towards
    nearest_sources(inside, nearest, sources);
    for (int y = 0; y < inner.height; ++y) {
        const auto* src = inside.ptr<std::uint8_t>(y);
        const auto* lab = nearest.ptr<std::int32_t>(y);
        for (int x = 0; x < inner.width; ++x) {
            if (src[x] == 0) continue;
            const cv::Point q = sources[static_cast<std::size_t>(lab[x])];
            const Vec2 out(q.x - x, q.y - y);
            const double n = out.norm();
            if (n > 0.0) add(f, inner.x + x, inner.y + y, (config.q_robot * charge / n) * out);
        }
    }
}

}  // namespace

VectorField repulsion_field(const ObstacleMap& map, const FieldConfig& config) {
    config.validate();
    VectorField f = zero_field(map.height(), map.width());
    for (const Obstacle& o : map.obstacles()) {
        const double charge = static_cast<double>(o.area) / config.k_region;  // eq. 4
        if (config.repulsion == RepulsionForm::Centroid) {
            add_centroid_repulsion(f, o, charge, config);
        } else {
            add_boundary_repulsion(f, map, o, charge, config);
        }
    }
    return f;
}

VectorField attraction_field(int height, int width, const Segment& finish,
                             const FieldConfig& config) {
    config.validate();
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
