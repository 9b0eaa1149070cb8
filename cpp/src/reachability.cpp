// The reachability check (reachability.hpp): the passable cells near each end from the
// distance map, then their 8-connected components (cv::connectedComponents).
#include "hpso/reachability.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/imgproc.hpp>
#include <utility>
#include <vector>

namespace hpso {

namespace {

constexpr double kHalfDiagonal = 0.70710678118654757;

void require_on_map(const ObstacleMap& map, const Segment& s, const char* name) {
    for (const Vec2& p : {s.a, s.b}) {
        if (!std::isfinite(p.x()) || !std::isfinite(p.y()) || !map.contains(p)) {
            throw InvalidArgument(std::string(name) +
                                  " must have finite ends inside the map's pixel centres");
        }
    }
}

// Calls visit(x, y) for every pixel centre within sqrt(1/2) px of `s` (some more than once):
// samples every 0.25 px and the 3 x 3 pixels around each sample's pixel, which hold every
// such centre (it lies within sqrt(1/2) + 0.125 of a sample, so within one pixel of its
// rounded position along each axis).
template <class Visit>
void cells_near(const ObstacleMap& map, const Segment& s, Visit&& visit) {
    const double reach2 = (kHalfDiagonal + 1e-6) * (kHalfDiagonal + 1e-6);
    const int samples = 1 + static_cast<int>(std::ceil(s.length() / 0.25));
    long last_x = -2, last_y = -2;
    for (int k = 0; k <= samples; ++k) {
        const Vec2 q = s.at(static_cast<double>(k) / samples);
        const long cx = pixel_round(q.x()), cy = pixel_round(q.y());
        if (cx == last_x && cy == last_y) continue;  // the same 3 x 3 pixels as the last sample
        last_x = cx;
        last_y = cy;
        for (long y = std::max(0L, cy - 1); y <= std::min<long>(map.height() - 1, cy + 1); ++y) {
            for (long x = std::max(0L, cx - 1); x <= std::min<long>(map.width() - 1, cx + 1);
                 ++x) {
                const Vec2 c(static_cast<double>(x), static_cast<double>(y));
                if ((s.nearest(c) - c).squaredNorm() <= reach2) {
                    visit(static_cast<int>(x), static_cast<int>(y));
                }
            }
        }
    }
}

}  // namespace

const char* reach_name(Reach reach) {
    switch (reach) {
        case Reach::Joined: return "joined";
        case Reach::StartBlocked: return "start_blocked";
        case Reach::FinishBlocked: return "finish_blocked";
        case Reach::Apart: return "apart";
    }
    return "unknown";
}

Reach check_reachability(const ObstacleMap& map, const Segment& start, const Segment& finish,
                         double radius) {
    require_non_negative(radius, "radius");
    require_on_map(map, start, "start");
    require_on_map(map, finish, "finish");
    const int W = map.width(), H = map.height();
    const auto threshold =
        static_cast<float>(radius - kHalfDiagonal - 1e-3 * (1.0 + radius));
    const float* distance = map.distance().data();
    const auto index = [W](int x, int y) {
        return static_cast<std::size_t>(y) * static_cast<std::size_t>(W) +
               static_cast<std::size_t>(x);
    };
    const auto passable = [&](int x, int y) { return distance[index(x, y)] >= threshold; };

    std::vector<std::pair<int, int>> seeds;
    cells_near(map, start, [&](int x, int y) {
        if (passable(x, y)) seeds.emplace_back(x, y);
    });
    if (seeds.empty()) return Reach::StartBlocked;
    bool finish_passable = false;
    cells_near(map, finish,
               [&](int x, int y) { finish_passable = finish_passable || passable(x, y); });
    if (!finish_passable) return Reach::FinishBlocked;

    // 8-connected components of the passable cells (one pass over the map), then whether a
    // cell near the finish shares a component with one near the start.
    const cv::Mat distances(H, W, CV_32F, const_cast<float*>(distance));
    const cv::Mat passable_cells = distances >= threshold;  // 255 where passable (+inf too)
    cv::Mat labels;
    cv::connectedComponents(passable_cells, labels, 8, CV_32S);
    std::vector<std::int32_t> start_labels;
    for (const auto& [x, y] : seeds) start_labels.push_back(labels.at<std::int32_t>(y, x));
    std::sort(start_labels.begin(), start_labels.end());
    bool joined = false;
    cells_near(map, finish, [&](int x, int y) {
        joined = joined || std::binary_search(start_labels.begin(), start_labels.end(),
                                              labels.at<std::int32_t>(y, x));
    });
    return joined ? Reach::Joined : Reach::Apart;
}

}  // namespace hpso
