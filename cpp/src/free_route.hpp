// Internal: a route through the free space's middle for the PSO family's restarts (not in
// paper; PlannerConfig::free_space_restarts).
//
// The paper's field is a sum of local repulsions and one attraction: its streamlines stop
// in local minima (behind a wall across the way to the finish) and run along the map's sides,
// which it does not see, so random swarms that follow it settle again and again on the same
// band that grazes an obstacle. This route follows the numerical navigation function of
// the free space instead (Barraquand and Latombe's wavefront potentials, whose descent has no
// local minimum): an A* wave (the straight distance to the finish as heuristic) from the
// start segment to the finish segment over a lattice of pixel centres about w / 12 apart,
// through the points that keep w / 2 plus a margin from every obstacle pixel centre (the
// margin that makes every step between lattice neighbours clear, the distance map being
// 1-Lipschitz). Each step costs its length times max(1, (w / 2) / clearance beyond w / 2),
// so the route keeps to the middle of the free space (its skeleton) where a corridor is
// narrower than 2 w and takes the short way where it is wider. Where the lattice closes a
// gap the wave is run again over every pixel centre, and in a gap barely wider than the
// robot once more without the margin. The route is then pulled taut over its own points
// with the fitness evaluator's exact check, so every path returned is collision free.

#pragma once

#include <cstddef>
#include <optional>

#include "hpso/fitness.hpp"
#include "hpso/limits.hpp"
#include "hpso/planner.hpp"
#include "hpso/problem.hpp"
#include "hpso/types.hpp"

namespace hpso::detail {

//! Bytes a wave holds per lattice point: its cost (8), parent (4) and target flag (1).
inline constexpr std::size_t kRouteBytesPerPoint = 13;
//! Bytes of one queue entry of a wave (its key and lattice point).
inline constexpr std::size_t kRouteBytesPerQueueEntry = 16;

// How free_space_route keeps to kMaxRouteMemory (limits.hpp): it plans its waves from the
// map's size before running any. The last ones it may need run on every pixel centre, so a
// map whose pixels' arrays do not fit the budget ends the search at once, before the
// lattice's wave, with RouteSearch::OverBudget (the restarts are then random, as with
// PlannerConfig::free_space_restarts off). So every wave that runs covers at most
// budget / kRouteBytesPerPoint points (about 20.6 million), settling each once, and a search
// runs at most three waves: that bounds its time on the largest maps. A wave whose queue
// would cross what the arrays leave of the budget stops, also with RouteSearch::OverBudget.

//! What free_space_route found: the route (when `search` is RouteSearch::Found) and how many
//! waves it ran.
struct FreeRoute {
    RouteSearch search = RouteSearch::None;
    std::optional<PathPoints> path;
    int waves = 0;
};

//! A collision-free path from a point of the start segment to a point of the finish segment
//! (any number of vertices >= 2) along the free space's navigation function. RouteSearch::None
//! when no pixel centre near the start segment or none near the finish segment keeps w / 2
//! from the obstacles or the free space does not connect them; RouteSearch::OverBudget when
//! the waves would need more than `memory_budget` bytes (kMaxRouteMemory; tests pass a
//! smaller one). Polls the interrupt scope. Costs kRouteBytesPerPoint bytes per lattice point
//! while it runs (per pixel in the waves on every pixel centre, which run when the lattice
//! finds no collision-free route) plus its queue.
[[nodiscard]] FreeRoute free_space_route(const FitnessEvaluator& evaluator,
                                         const Problem& problem, FitnessWorkspace& workspace,
                                         std::size_t memory_budget = kMaxRouteMemory);

}  // namespace hpso::detail
