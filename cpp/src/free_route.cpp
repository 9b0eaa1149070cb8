// The free space's route for the PSO family's restarts (free_route.hpp).
#include "free_route.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <limits>
#include <utility>
#include <vector>

#include "hpso/interrupt.hpp"

namespace hpso::detail {

namespace {

// Any point of a step between two 8-neighbour pixel centres lies within sqrt(2) / 2 of one of
// them, and the distance map is 1-Lipschitz: a step between centres keeping w / 2 plus this
// from the obstacles keeps w / 2 everywhere; on a lattice of stride s, s sqrt(2) times this.
constexpr double kRoundingMargin = 0.75;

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

// Whether the arrays of a wave over `nodes` lattice points fit `budget` bytes.
bool arrays_fit(std::size_t nodes, std::size_t budget) {
    return nodes <= budget / kRouteBytesPerPoint;
}

// What one wave found: whether it reached the finish, the taut route when that is
// collision free under the exact check, and whether it needed more than its memory budget
// (then it reached nothing).
struct Wave {
    bool reached = false;
    std::optional<PathPoints> route;
    bool over_budget = false;
};

// The wave over the lattice of every `stride`-th pixel centre (both axes), with `margin`
// beyond w / 2 required of every lattice point inside the route, within `budget` bytes.
Wave lattice_route(const FitnessEvaluator& evaluator, const Problem& problem,
                   FitnessWorkspace& workspace, int stride, double margin, std::size_t budget) {
    const ObstacleMap& map = problem.map;
    const int width = map.width();
    const int cols = (map.width() - 1) / stride + 1, rows = (map.height() - 1) / stride + 1;
    const auto nodes = static_cast<std::size_t>(cols) * static_cast<std::size_t>(rows);
    if (!arrays_fit(nodes, budget)) return {false, std::nullopt, true};
    const std::size_t queue_budget = budget - nodes * kRouteBytesPerPoint;
    const std::vector<float>& distance = map.distance();
    const double radius = problem.safety_width / 2.0;
    const auto node = [cols](int i, int j) {
        return static_cast<std::size_t>(j) * static_cast<std::size_t>(cols) +
               static_cast<std::size_t>(i);
    };
    const auto point = [&](std::size_t n) {
        return Vec2(static_cast<double>(n % static_cast<std::size_t>(cols)) * stride,
                    static_cast<double>(n / static_cast<std::size_t>(cols)) * stride);
    };
    const auto clearance = [&](std::size_t n) {
        const Vec2 q = point(n);
        return static_cast<double>(distance[static_cast<std::size_t>(q.y()) *
                                                static_cast<std::size_t>(width) +
                                            static_cast<std::size_t>(q.x())]) -
               radius;
    };
    // Inside the route a point needs the margin; its ends only w / 2 (the exact check of
    // the taut path decides about the legs to the segments).
    const auto passable = [&](std::size_t n) { return clearance(n) > margin; };
    const auto clear = [&](std::size_t n) { return clearance(n) > 0.0; };

    constexpr double kInf = std::numeric_limits<double>::infinity();
    std::vector<double> cost(nodes, kInf);
    std::vector<std::int32_t> parent(nodes, -1);
    std::vector<std::uint8_t> target(nodes, 0);
    // A binary heap of (key, point), smallest key on top, whose storage grows (doubling)
    // only while it stays within the budget left by the arrays.
    using Entry = std::pair<double, std::size_t>;
    static_assert(sizeof(Entry) == kRouteBytesPerQueueEntry);
    std::vector<Entry> queue;
    bool over_budget = false;
    const auto push = [&](double key, std::size_t n) {
        if (queue.size() == queue.capacity()) {
            const std::size_t grown = std::max<std::size_t>(64, 2 * queue.capacity());
            if (grown > queue_budget / kRouteBytesPerQueueEntry) {
                over_budget = true;
                return;
            }
            queue.reserve(grown);
        }
        queue.emplace_back(key, n);
        std::push_heap(queue.begin(), queue.end(), std::greater<>{});
    };

    const Segment& start = problem.start;
    const Segment& finish = problem.finish;
    // A*'s heuristic: the straight distance to the finish segment, which no step cost
    // (at least its length) undercuts.
    const auto to_finish = [&](std::size_t n) {
        const Vec2 q = point(n);
        return (finish.nearest(q) - q).norm();
    };
    // The lattice points round a segment: those within `reach` of it.
    const auto near = [&](const Segment& segment, double reach, auto&& visit) {
        const double x0 = std::min(segment.a.x(), segment.b.x()) - reach;
        const double x1 = std::max(segment.a.x(), segment.b.x()) + reach;
        const double y0 = std::min(segment.a.y(), segment.b.y()) - reach;
        const double y1 = std::max(segment.a.y(), segment.b.y()) + reach;
        const int i0 = std::max(0, static_cast<int>(std::ceil(x0 / stride)));
        const int i1 = std::min(cols - 1, static_cast<int>(std::floor(x1 / stride)));
        const int j0 = std::max(0, static_cast<int>(std::ceil(y0 / stride)));
        const int j1 = std::min(rows - 1, static_cast<int>(std::floor(y1 / stride)));
        for (int j = j0; j <= j1; ++j) {
            for (int i = i0; i <= i1; ++i) {
                const std::size_t n = node(i, j);
                const double gap = (segment.nearest(point(n)) - point(n)).norm();
                if (gap <= reach) visit(n, gap);
            }
        }
    };
    // Every part of a segment lies within stride / sqrt(2) of a lattice point.
    const double reach = std::max(1.0, stride * 0.7072);
    near(start, reach, [&](std::size_t n, double gap) {
        if (clear(n) && gap < cost[n]) {
            cost[n] = gap;
            push(gap + to_finish(n), n);
        }
    });
    bool any_target = false;
    near(finish, reach, [&](std::size_t n, double) {
        if (clear(n)) {
            target[n] = 1;
            any_target = true;
        }
    });
    if (over_budget) return {false, std::nullopt, true};
    if (queue.empty() || !any_target) return {};

    constexpr int kSteps[8][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1},
                                  {1, 1}, {1, -1}, {-1, 1}, {-1, -1}};
    std::size_t reached = nodes;
    std::size_t pops = 0;
    while (!queue.empty()) {
        if ((++pops & 65535) == 0) interruption_point();  // large maps take a while
        std::pop_heap(queue.begin(), queue.end(), std::greater<>{});
        const auto [key, here] = queue.back();
        queue.pop_back();
        const double here_cost = cost[here];
        if (key > here_cost + to_finish(here)) continue;  // a stale entry
        if (target[here] != 0) {
            reached = here;
            break;
        }
        if (parent[here] >= 0 && !passable(here)) continue;  // only a start point may be tight
        const int i = static_cast<int>(here % static_cast<std::size_t>(cols));
        const int j = static_cast<int>(here / static_cast<std::size_t>(cols));
        for (const auto& step : kSteps) {
            const int a = i + step[0], b = j + step[1];
            if (a < 0 || b < 0 || a >= cols || b >= rows) continue;
            const std::size_t next = node(a, b);
            if (!(passable(next) || (target[next] != 0 && clear(next)))) continue;
            const double length =
                stride * ((step[0] != 0 && step[1] != 0) ? std::sqrt(2.0) : 1.0);
            // A step whose end keeps c beyond w / 2 costs max(1, (w / 2) / c) times its
            // length: the middle of corridors narrower than 2 w, the short way elsewhere.
            const double next_cost =
                here_cost + length * std::max(1.0, radius / clearance(next));
            if (next_cost < cost[next]) {
                cost[next] = next_cost;
                parent[next] = static_cast<std::int32_t>(here);
                push(next_cost + to_finish(next), next);
                if (over_budget) return {false, std::nullopt, true};
            }
        }
    }
    if (reached == nodes) return {};

    std::vector<Vec2> dense;
    for (auto n = static_cast<std::int64_t>(reached); n >= 0;
         n = parent[static_cast<std::size_t>(n)]) {
        dense.push_back(point(static_cast<std::size_t>(n)));
    }
    std::reverse(dense.begin(), dense.end());
    const Vec2 first = start.nearest(dense.front()), last = finish.nearest(dense.back());
    if (first != dense.front()) dense.insert(dense.begin(), first);
    if (last != dense.back()) dense.push_back(last);
    if (dense.size() == 1) dense.push_back(dense.front());
    PathPoints route = pulled_taut(dense, evaluator, workspace);
    if (!evaluator.collision_free(route, workspace)) return {true, std::nullopt};
    return {true, std::move(route)};
}

}  // namespace

FreeRoute free_space_route(const FitnessEvaluator& evaluator, const Problem& problem,
                           FitnessWorkspace& workspace, std::size_t memory_budget) {
    // First a lattice of pixel centres about w / 12 apart, whose points keep the margin that
    // makes every step between neighbours clear. Where that closes a gap, every pixel centre
    // beyond w / 2, the exact check deciding about the steps; when one of them grazes an
    // obstacle, every pixel centre with the margin of the steps between pixel neighbours.
    // A map whose pixel waves cannot fit gives up before the first wave; a wave over the
    // budget ends the search without a route.
    FreeRoute found;
    const auto pixels = static_cast<std::size_t>(problem.map.width()) *
                        static_cast<std::size_t>(problem.map.height());
    if (!arrays_fit(pixels, memory_budget)) {
        found.search = RouteSearch::OverBudget;
        return found;
    }
    const auto run = [&](int stride, double margin) {
        ++found.waves;
        Wave wave = lattice_route(evaluator, problem, workspace, stride, margin, memory_budget);
        found.path = std::move(wave.route);
        found.search = found.path        ? RouteSearch::Found
                       : wave.over_budget ? RouteSearch::OverBudget
                                          : RouteSearch::None;
        return wave.reached;
    };
    const int stride = std::max(1, static_cast<int>(problem.safety_width / 12.0));
    if (stride > 1) {
        run(stride, stride * kRoundingMargin * std::sqrt(2.0));
        if (found.search != RouteSearch::None) return found;
    }
    if (run(1, 0.0) && found.search == RouteSearch::None) run(1, kRoundingMargin);
    return found;
}

}  // namespace hpso::detail
