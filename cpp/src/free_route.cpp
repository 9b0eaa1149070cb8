// The free space's route for the PSO family's restarts (free_route.hpp).
#include "free_route.hpp"

#include "hpso/interrupt.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <queue>
#include <utility>
#include <vector>

namespace hpso::detail {

namespace {

// Any point of a step between two 8-neighbour pixel centres lies within sqrt(2) / 2 of one of
// them, and the distance map is 1-Lipschitz: a step between centres keeping w / 2 plus this
// from the obstacles keeps w / 2 everywhere.
constexpr double kRoundingMargin = 0.75;
// A step whose end keeps c beyond w / 2 from the obstacles costs max(1, w / (2 c)) times its
// length: the route keeps to the middle of corridors narrower than 2 w and takes the
// shortest way through wider ones.

// Pulls the dense route taut over its own points: from each vertex, the farthest later point
// it sees (found by doubling the reach, then bisecting) is the next vertex.
PathPoints pulled_taut(const std::vector<Vec2>& dense, const FitnessEvaluator& evaluator,
                       FitnessWorkspace& workspace) {
    PathPoints piece(2, 2);
    const auto sees = [&](std::size_t from, std::size_t to) {
        piece << dense[from].x(), dense[from].y(), dense[to].x(), dense[to].y();
        return evaluator.collision_free(piece, workspace);
    };
    const std::size_t last = dense.size() - 1;
    std::vector<std::size_t> kept{0};
    std::size_t at = 0;
    while (at < last) {
        std::size_t seen = at + 1, step = 1;
        while (seen + step <= last && sees(at, seen + step)) {
            seen += step;
            step *= 2;
        }
        std::size_t blind = std::min(seen + step, last + 1);  // first index known not seen
        while (blind - seen > 1) {
            const std::size_t mid = seen + (blind - seen) / 2;
            if (sees(at, mid)) {
                seen = mid;
            } else {
                blind = mid;
            }
        }
        kept.push_back(seen);
        at = seen;
    }
    PathPoints out(static_cast<Eigen::Index>(kept.size()), 2);
    for (std::size_t k = 0; k < kept.size(); ++k) {
        out(static_cast<Eigen::Index>(k), 0) = dense[kept[k]].x();
        out(static_cast<Eigen::Index>(k), 1) = dense[kept[k]].y();
    }
    return out;
}

// The route with `margin` beyond w / 2 required of every pixel inside it.
std::optional<PathPoints> route_with_margin(const FitnessEvaluator& evaluator,
                                            const Problem& problem, FitnessWorkspace& workspace,
                                            double margin) {
    const ObstacleMap& map = problem.map;
    const int width = map.width(), height = map.height();
    const auto pixels = static_cast<std::size_t>(width) * static_cast<std::size_t>(height);
    const std::vector<float>& distance = map.distance();
    const double radius = problem.safety_width / 2.0;
    const auto index = [width](int col, int row) {
        return static_cast<std::size_t>(row) * static_cast<std::size_t>(width) +
               static_cast<std::size_t>(col);
    };
    // Inside the route a pixel needs the rounding margin; its two ends only w / 2 (the
    // exact check of the taut path decides about them).
    const auto passable = [&](std::size_t p) { return distance[p] > radius + margin; };
    const auto clear = [&](std::size_t p) { return distance[p] > radius; };

    constexpr double kInf = std::numeric_limits<double>::infinity();
    std::vector<double> cost(pixels, kInf);
    std::vector<std::int32_t> parent(pixels, -1);
    std::vector<std::uint8_t> target(pixels, 0);
    using Entry = std::pair<double, std::size_t>;
    std::priority_queue<Entry, std::vector<Entry>, std::greater<>> queue;

    const auto pixel_of = [&](const Vec2& q) {
        const int col = std::clamp(static_cast<int>(std::lround(q.x())), 0, width - 1);
        const int row = std::clamp(static_cast<int>(std::lround(q.y())), 0, height - 1);
        return index(col, row);
    };
    const Segment& finish = problem.finish;
    // A*'s heuristic: the straight distance to the finish segment, which no step cost
    // (at least its length) undercuts.
    const auto to_finish = [&](std::size_t p) {
        const Vec2 centre(static_cast<double>(p % static_cast<std::size_t>(width)),
                          static_cast<double>(p / static_cast<std::size_t>(width)));
        return (finish.nearest(centre) - centre).norm();
    };
    const Segment& start = problem.start;
    const int start_samples = 1 + static_cast<int>(std::ceil(2.0 * start.length()));
    for (int k = 0; k < start_samples; ++k) {
        const double t = start_samples > 1 ? static_cast<double>(k) / (start_samples - 1) : 0.0;
        const std::size_t p = pixel_of(start.at(t));
        if (clear(p) && cost[p] > 0.0) {
            cost[p] = 0.0;
            queue.emplace(to_finish(p), p);
        }
    }
    // The finish: pixels whose centre lies within a pixel of the finish segment.
    bool any_target = false;
    {
        const int c0 = std::max(0, static_cast<int>(std::floor(std::min(finish.a.x(), finish.b.x()) - 1.0)));
        const int c1 = std::min(width - 1, static_cast<int>(std::ceil(std::max(finish.a.x(), finish.b.x()) + 1.0)));
        const int r0 = std::max(0, static_cast<int>(std::floor(std::min(finish.a.y(), finish.b.y()) - 1.0)));
        const int r1 = std::min(height - 1, static_cast<int>(std::ceil(std::max(finish.a.y(), finish.b.y()) + 1.0)));
        for (int row = r0; row <= r1; ++row) {
            for (int col = c0; col <= c1; ++col) {
                const Vec2 centre(col, row);
                const std::size_t p = index(col, row);
                if (clear(p) && (finish.nearest(centre) - centre).norm() <= 1.0) {
                    target[p] = 1;
                    any_target = true;
                }
            }
        }
    }
    if (queue.empty() || !any_target) return std::nullopt;

    constexpr int kSteps[8][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1},
                                  {1, 1}, {1, -1}, {-1, 1}, {-1, -1}};
    std::size_t reached = pixels;
    std::size_t pops = 0;
    while (!queue.empty()) {
        if ((++pops & 65535) == 0) interruption_point();  // large maps take a while
        const auto [key, here] = queue.top();
        queue.pop();
        const double here_cost = cost[here];
        if (key > here_cost + to_finish(here)) continue;  // a stale entry
        if (target[here] != 0) {
            reached = here;
            break;
        }
        if (here_cost > 0.0 && !passable(here)) continue;  // only a start pixel may be tight
        const int col = static_cast<int>(here % static_cast<std::size_t>(width));
        const int row = static_cast<int>(here / static_cast<std::size_t>(width));
        for (const auto& step : kSteps) {
            const int c = col + step[0], r = row + step[1];
            if (c < 0 || r < 0 || c >= width || r >= height) continue;
            const std::size_t next = index(c, r);
            if (!(passable(next) || (target[next] != 0 && clear(next)))) continue;
            const double length = (step[0] != 0 && step[1] != 0) ? std::sqrt(2.0) : 1.0;
            const double margin = static_cast<double>(distance[next]) - radius;
            const double next_cost = here_cost + length * std::max(1.0, radius / margin);
            if (next_cost < cost[next]) {
                cost[next] = next_cost;
                parent[next] = static_cast<std::int32_t>(here);
                queue.emplace(next_cost + to_finish(next), next);
            }
        }
    }
    if (reached == pixels) return std::nullopt;

    std::vector<Vec2> dense;
    for (auto p = static_cast<std::int64_t>(reached); p >= 0; p = parent[static_cast<std::size_t>(p)]) {
        const auto q = static_cast<std::size_t>(p);
        dense.emplace_back(static_cast<double>(q % static_cast<std::size_t>(width)),
                           static_cast<double>(q / static_cast<std::size_t>(width)));
    }
    std::reverse(dense.begin(), dense.end());
    dense.front() = start.nearest(dense.front());
    dense.back() = finish.nearest(dense.back());
    if (dense.size() == 1) dense.push_back(dense.front());
    PathPoints route = pulled_taut(dense, evaluator, workspace);
    if (!evaluator.collision_free(route, workspace)) return std::nullopt;
    return route;
}

}  // namespace

std::optional<PathPoints> free_space_route(const FitnessEvaluator& evaluator,
                                           const Problem& problem, FitnessWorkspace& workspace) {
    // A gap barely wider than the robot has no pixel centre with the rounding margin; there
    // the route passes pixel centres just beyond w / 2 and the exact check decides.
    if (auto route = route_with_margin(evaluator, problem, workspace, kRoundingMargin)) {
        return route;
    }
    return route_with_margin(evaluator, problem, workspace, 0.0);
}

}  // namespace hpso::detail
