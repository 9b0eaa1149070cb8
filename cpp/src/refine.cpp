// The refinement stage: string pulling, vertex pulling and corner splitting (refine.hpp).
#include "hpso/refine.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "hpso/interrupt.hpp"
#include "hpso/limits.hpp"

namespace hpso {

void RefineConfig::validate() const {
    auto require = [](bool ok, const std::string& message) {
        if (!ok) throw InvalidArgument(message);
    };
    require_non_negative(sample_spacing, "refine.sample_spacing", /*strict=*/true);
    require(max_rounds >= 0, "refine.max_rounds must be >= 0, got " + std::to_string(max_rounds));
    require(bisection_steps >= 0 && bisection_steps <= 60,
            "refine.bisection_steps must be in [0, 60], got " + std::to_string(bisection_steps));
    require(max_vertices >= 2,
            "refine.max_vertices must be >= 2, got " + std::to_string(max_vertices));
    require_non_negative(split_angle, "refine.split_angle", /*strict=*/true);
    require_non_negative(min_gain, "refine.min_gain");
    require_path_vertices(max_vertices, "refine.max_vertices");
}

namespace {

// Pixels above the safety radius within which a segment's nearest obstacle counts as touched.
constexpr double kContactSlack = 2.0;

double polyline_length(const std::vector<Vec2>& points) {
    double length = 0.0;
    for (std::size_t k = 1; k < points.size(); ++k) length += (points[k] - points[k - 1]).norm();
    return length;
}


class Refiner {
   public:
    Refiner(const FitnessEvaluator& evaluator, const Problem& problem, const RefineConfig& config,
            FitnessWorkspace& workspace, RefineStats& stats)
        : evaluator_(evaluator), problem_(problem), cfg_(config), ws_(workspace), stats_(stats),
          radius_(0.5 * evaluator.safety_width()),
          max_x_(evaluator.map().width() - 1.0), max_y_(evaluator.map().height() - 1.0),
          segment_(2, 2) {}

    std::vector<Vec2> run(std::vector<Vec2> points) {
        pull_strings(points);
        double length = polyline_length(points);
        for (int round = 0; round < cfg_.max_rounds; ++round) {
            ++stats_.rounds;
            if (round > 0) pull_strings(points);
            insert_contacts(points);
            split_corners(points);
            pull_vertices(points, /*forward=*/round % 2 == 0);
            const double shorter = polyline_length(points);
            const double gain = length - shorter;
            length = shorter;
            if (gain < cfg_.min_gain) break;
        }
        drop_repeats(points);
        return points;
    }

    bool clear(const Vec2& a, const Vec2& b) {
        if ((++stats_.segment_checks & 255) == 0) interruption_point();
        segment_(0, 0) = a.x();
        segment_(0, 1) = a.y();
        segment_(1, 0) = b.x();
        segment_(1, 1) = b.y();
        return evaluator_.collision_free(segment_, ws_);
    }

   private:
    // Step 1: rebuild the path from its samples, each vertex the farthest visible sample.
    void pull_strings(std::vector<Vec2>& points) {
        std::vector<Vec2> samples;
        for (std::size_t k = 0; k + 1 < points.size(); ++k) {
            const Vec2 d = points[k + 1] - points[k];
            const int pieces = std::max(1, static_cast<int>(std::ceil(d.norm() / cfg_.sample_spacing)));
            for (int s = 0; s < pieces; ++s) samples.push_back(points[k] + (double(s) / pieces) * d);
        }
        samples.push_back(points.back());
        shortcut(samples);
        points = std::move(samples);
    }

    // Replaces `chain` (a clear polyline) by the subsequence in which each point is the
    // farthest one visible from the one before (found by bisection over the indices).
    // Leaves it as it is if a step of the chain itself is found blocked.
    void shortcut(std::vector<Vec2>& samples) {
        const std::size_t last = samples.size() - 1;
        std::vector<Vec2> pulled{samples.front()};
        std::size_t i = 0;
        while (i < last) {
            std::size_t j = last;
            if (!clear(samples[i], samples[last])) {
                // Consecutive samples lie on one segment of the (clear) input, so lo is visible.
                std::size_t lo = i + 1, hi = last;
                while (hi - lo > 1) {
                    const std::size_t mid = lo + (hi - lo) / 2;
                    (clear(samples[i], samples[mid]) ? lo : hi) = mid;
                }
                // A vertex pixel of an obstacle can escape a safety radius under half a pixel;
                // then keep the input as it is.
                if (lo == i + 1 && !clear(samples[i], samples[lo])) return;
                j = lo;
            }
            pulled.push_back(samples[j]);
            i = j;
        }
        samples = std::move(pulled);
    }

    // Step 2: one sweep moving every vertex toward where it would shorten the path most.
    void pull_vertices(std::vector<Vec2>& points, bool forward) {
        const std::size_t n = points.size();
        for (std::size_t step = 0; step < n && points.size() >= 2; ++step) {
            const std::size_t count = points.size();
            std::size_t k = forward ? step : n - 1 - step;
            if (k >= count) continue;  // vertices were dropped earlier in this sweep
            if (k == 0) {
                if (problem_.start.is_point()) continue;
                const Vec2 target = problem_.start.nearest(points[1]);
                const Vec2 next = points[1];
                move(points[0], target, [&](const Vec2& v) { return clear(v, next); }, false);
            } else if (k == count - 1) {
                const Vec2 before = points[k - 1];
                const Vec2 target = problem_.finish.nearest(before);
                move(points[k], target, [&](const Vec2& v) { return clear(before, v); }, false);
            } else {
                const Vec2 a = points[k - 1], b = points[k + 1];
                const Vec2 target = Segment{a, b}.nearest(points[k]);
                if (move(points[k], target, [&](const Vec2& v) { return clear(a, v) && clear(v, b); })) {
                    points.erase(points.begin() + static_cast<std::ptrdiff_t>(k));  // on the chord
                }
            }
        }
    }

    // Moves `vertex` toward `target` as far as `ok` allows (bisection); true if it got there.
    // A blocked vertex then slides along the obstacle it met (across the distance map's
    // gradient) by the part of the remaining move that runs that way, again by bisection:
    // without the slide, vertices pinned by one obstacle converge only slowly.
    template <typename Ok>
    bool move(Vec2& vertex, const Vec2& target, Ok ok, bool slide = true) {
        const Vec2 delta = target - vertex;
        const double distance = delta.norm();
        if (distance < 1e-3) return false;
        if (ok(target)) {
            vertex = target;
            return true;
        }
        double lo = 0.0, hi = 1.0;
        for (int s = 0; s < cfg_.bisection_steps && (hi - lo) * distance > 0.02; ++s) {
            const double mid = 0.5 * (lo + hi);
            (ok(vertex + mid * delta) ? lo : hi) = mid;
        }
        if (lo > 0.0) vertex += lo * delta;
        if (!slide) return false;
        const Vec2 normal = clearance_gradient(vertex);
        if (normal.squaredNorm() == 0.0) return false;
        const Vec2 tangent = Vec2(-normal.y(), normal.x()).normalized();
        const Vec2 along = (target - vertex).dot(tangent) * tangent;
        // The slide leaves the neighbours' hull, so it is kept inside the map.
        const Vec2 slid(std::clamp(vertex.x() + along.x(), 0.0, max_x_),
                        std::clamp(vertex.y() + along.y(), 0.0, max_y_));
        if ((slid - vertex).norm() > 0.05) move(vertex, slid, ok, /*slide=*/false);
        return false;
    }

    // The distance map's gradient at the pixel of q (central differences), pointing away
    // from the nearest obstacle; zero at the map's border.
    [[nodiscard]] Vec2 clearance_gradient(const Vec2& q) const {
        const ObstacleMap& map = evaluator_.map();
        const int W = map.width(), H = map.height();
        const auto x = static_cast<int>(q.x() + 0.5), y = static_cast<int>(q.y() + 0.5);
        if (x < 1 || y < 1 || x + 1 >= W || y + 1 >= H) return Vec2::Zero();
        const std::vector<float>& d = map.distance();
        auto at = [&](int cx, int cy) {
            return static_cast<double>(d[static_cast<std::size_t>(cy) * static_cast<std::size_t>(W) +
                                         static_cast<std::size_t>(cx)]);
        };
        return Vec2(at(x + 1, y) - at(x - 1, y), at(x, y + 1) - at(x, y - 1));
    }

    // Step 3a: a segment that grazes an obstacle somewhere in its middle gets a vertex at its
    // point of least clearance (distance map, 1 px samples), so that the path can bend there.
    void insert_contacts(std::vector<Vec2>& points) {
        const std::vector<float>& distance = evaluator_.map().distance();
        const int W = evaluator_.map().width();
        const double margin = cfg_.sample_spacing;  // ignore contacts this close to a vertex
        std::vector<Vec2> out{points.front()};
        for (std::size_t k = 0; k + 1 < points.size(); ++k) {
            const Vec2 a = points[k], d = points[k + 1] - points[k];
            const double len = d.norm();
            if (len > 2.0 * margin && out.size() + (points.size() - k) + 1 <=
                                          static_cast<std::size_t>(cfg_.max_vertices)) {
                const int steps = static_cast<int>(len);
                double least = std::numeric_limits<double>::infinity(), at = 0.0;
                for (int s = 1; s < steps; ++s) {
                    const double along = s * (len / steps);
                    if (along < margin || along > len - margin) continue;
                    const Vec2 q = a + (along / len) * d;
                    const auto x = static_cast<std::ptrdiff_t>(q.x() + 0.5);
                    const auto y = static_cast<std::ptrdiff_t>(q.y() + 0.5);
                    const double c = distance[static_cast<std::size_t>(y * W + x)];
                    if (c < least) {
                        least = c;
                        at = along;
                    }
                }
                if (least < radius_ + kContactSlack) out.push_back(a + (at / len) * d);
            }
            out.push_back(points[k + 1]);
        }
        points = std::move(out);
    }

    // Step 3b: give sharp turning points two neighbours where a path around a disc of the safety
    // radius would leave it (the tangent length r tan(theta / 2)). The path's shape is unchanged.
    void split_corners(std::vector<Vec2>& points) {
        std::vector<Vec2> split{points.front()};
        std::size_t budget = static_cast<std::size_t>(cfg_.max_vertices);
        for (std::size_t k = 1; k + 1 < points.size(); ++k) {
            const Vec2 in = points[k] - points[k - 1], out = points[k + 1] - points[k];
            const double lin = in.norm(), lout = out.norm();
            const std::size_t remaining = points.size() - k;  // this vertex onward
            if (lin > 0.0 && lout > 0.0 && split.size() + remaining + 2 <= budget) {
                const double turn =
                    std::acos(std::clamp(in.dot(out) / (lin * lout), -1.0, 1.0));
                const double tangent =
                    std::min({radius_ * std::tan(0.5 * std::min(turn, 3.0)), 0.45 * lin, 0.45 * lout});
                if (turn > cfg_.split_angle && tangent >= 0.5) {
                    split.push_back(points[k] - (tangent / lin) * in);
                    split.push_back(points[k]);
                    split.push_back(points[k] + (tangent / lout) * out);
                    continue;
                }
            }
            split.push_back(points[k]);
        }
        split.push_back(points.back());
        points = std::move(split);
    }

    static void drop_repeats(std::vector<Vec2>& points) {
        std::vector<Vec2> kept{points.front()};
        for (std::size_t k = 1; k < points.size(); ++k) {
            if (points[k] != kept.back()) kept.push_back(points[k]);
        }
        if (kept.size() == 1) kept.push_back(points.back());
        points = std::move(kept);
    }

    const FitnessEvaluator& evaluator_;
    const Problem& problem_;
    const RefineConfig& cfg_;
    FitnessWorkspace& ws_;
    RefineStats& stats_;
    double radius_;
    double max_x_, max_y_;  // vertices stay in [0, W - 1] x [0, H - 1]
    PathPoints segment_;
};

}  // namespace

RefineOutcome refine_path(const FitnessEvaluator& evaluator, const Problem& problem,
                          const Eigen::Ref<const PathPoints>& path, const RefineConfig& config,
                          FitnessWorkspace& workspace) {
    config.validate();
    RefineOutcome outcome;
    RefineStats& st = outcome.stats;
    st.vertices_before = static_cast<int>(path.rows());
    // Also rejects paths of fewer than 2 vertices, off the map or not finite.
    const bool free = evaluator.collision_free(path, workspace);
    std::vector<Vec2> points;
    points.reserve(static_cast<std::size_t>(path.rows()));
    for (Eigen::Index k = 0; k < path.rows(); ++k) points.emplace_back(path(k, 0), path(k, 1));
    st.length_before = polyline_length(points);
    if (free) {
        require_refine_samples(st.length_before, path.rows() - 1, config.sample_spacing);
        Refiner refiner(evaluator, problem, config, workspace, st);
        std::vector<Vec2> refined = refiner.run(points);
        PathPoints out(static_cast<Eigen::Index>(refined.size()), 2);
        for (std::size_t k = 0; k < refined.size(); ++k) {
            out(static_cast<Eigen::Index>(k), 0) = refined[k].x();
            out(static_cast<Eigen::Index>(k), 1) = refined[k].y();
        }
        // Every move was checked; the whole path is checked once more so that nothing but a
        // collision-free path that is no longer than the input ever leaves this function.
        ++st.segment_checks;
        const double length = polyline_length(refined);
        if (length <= st.length_before && evaluator.collision_free(out, workspace)) {
            st.refined = true;
            st.length_after = length;
            st.vertices_after = static_cast<int>(out.rows());
            outcome.path = std::move(out);
            return outcome;
        }
    }
    st.length_after = st.length_before;
    st.vertices_after = st.vertices_before;
    outcome.path = PathPoints(path);
    return outcome;
}

}  // namespace hpso
