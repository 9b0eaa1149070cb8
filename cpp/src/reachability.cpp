// The reachability check (reachability.hpp): passable cells from the distance map, their
// 8-connected components (cv::connectedComponents), and the components near each segment.
#include "hpso/reachability.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <opencv2/imgproc.hpp>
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
    for (int k = 0; k <= samples; ++k) {
        const Vec2 q = s.at(static_cast<double>(k) / samples);
        const long cx = pixel_round(q.x()), cy = pixel_round(q.y());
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
    const cv::Mat distance(H, W, CV_32F, const_cast<float*>(map.distance().data()));
    cv::Mat passable = distance >= threshold;  // 255 where passable (+inf included)
    cv::Mat labels;
    cv::connectedComponents(passable, labels, 8, CV_32S);

    std::vector<std::int32_t> start_labels;
    cells_near(map, start, [&](int x, int y) {
        const std::int32_t label = labels.at<std::int32_t>(y, x);
        if (label != 0) start_labels.push_back(label);
    });
    std::sort(start_labels.begin(), start_labels.end());
    start_labels.erase(std::unique(start_labels.begin(), start_labels.end()), start_labels.end());

    bool finish_passable = false, joined = false;
    cells_near(map, finish, [&](int x, int y) {
        const std::int32_t label = labels.at<std::int32_t>(y, x);
        if (label == 0) return;
        finish_passable = true;
        joined = joined || std::binary_search(start_labels.begin(), start_labels.end(), label);
    });
    if (joined) return Reach::Joined;
    if (start_labels.empty()) return Reach::StartBlocked;
    return finish_passable ? Reach::Apart : Reach::FinishBlocked;
}

}  // namespace hpso
