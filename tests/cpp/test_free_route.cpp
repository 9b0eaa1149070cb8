// The free space's route (free_route.hpp): its waves stay within their memory budget, and a
// search whose wave would cross it finds no route.
#include <doctest/doctest.h>

#include <optional>

#include "free_route.hpp"
#include "helpers.hpp"
#include "hpso/planner.hpp"

using namespace hpso;
using hpso::test::map_with;

namespace {

// A 200 x 160 map with a wall across rows 95-104 and a gap of `gap` free columns from x = 68,
// start (80, 195), finish along the top row, w = 24 (a lattice of stride 2, which needs
// w / 2 + 2.12 of clearance: 14.1 px).
PlanningContext gap_context(int gap) {
    const ObstacleMap map = map_with(200, 160, {{0, 95, 68, 105}, {68 + gap, 95, 160, 105}});
    Problem p{map, Segment{Vec2(80, 195), Vec2(80, 195)}, Segment{Vec2(0, 5), Vec2(159, 5)}, 24.0};
    return PlanningContext(p, {}, {}, FieldTiming::Lazy);
}

std::optional<PathPoints> route(const PlanningContext& ctx, std::size_t budget) {
    FitnessWorkspace workspace;
    return detail::free_space_route(ctx.evaluator(), ctx.problem(), workspace, budget);
}

constexpr std::size_t kPixels = 200 * 160;
constexpr std::size_t kLatticePoints = 80 * 100;  // every second pixel centre

}  // namespace

TEST_CASE("a gap only the waves on every pixel centre pass: no route when they cross the budget") {
    // The gap's middle keeps 13 px from the wall's pixel centres: more than w / 2, less than
    // the lattice needs.
    const PlanningContext ctx = gap_context(25);
    const std::optional<PathPoints> found = route(ctx, detail::kRouteMemoryBudget);
    REQUIRE(found);
    FitnessWorkspace workspace;
    CHECK(ctx.evaluator().collision_free(*found, workspace));
    CHECK(*found == *ctx.free_space_route());  // the context's route: the default budget
    // Room for the lattice's wave, not for the pixel arrays of the next one.
    CHECK_FALSE(route(ctx, kPixels * detail::kRouteBytesPerPoint - 1));
    // The pixel arrays and their queue fit a budget of twice the arrays.
    const std::optional<PathPoints> roomy = route(ctx, 2 * kPixels * detail::kRouteBytesPerPoint);
    REQUIRE(roomy);
    CHECK(*roomy == *found);
}

TEST_CASE("a wide gap the lattice passes: its route within a budget too small for the pixels") {
    const PlanningContext ctx = gap_context(60);
    const std::optional<PathPoints> found = route(ctx, detail::kRouteMemoryBudget);
    REQUIRE(found);
    FitnessWorkspace workspace;
    CHECK(ctx.evaluator().collision_free(*found, workspace));
    const std::optional<PathPoints> lattice = route(ctx, kPixels * detail::kRouteBytesPerPoint - 1);
    REQUIRE(lattice);
    CHECK(*lattice == *found);
    // Too little for the lattice's own arrays, or for its queue beyond 64 entries.
    CHECK_FALSE(route(ctx, kLatticePoints * detail::kRouteBytesPerPoint - 1));
    CHECK_FALSE(route(ctx, kLatticePoints * detail::kRouteBytesPerPoint +
                               64 * detail::kRouteBytesPerQueueEntry));
}
