// The free space's route (free_route.hpp): its waves stay within their memory budget, a map
// whose pixel waves cannot fit gives up before any wave, and each search says how it ended.
#include <doctest/doctest.h>

#include <string>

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

detail::FreeRoute route(const PlanningContext& ctx, std::size_t budget) {
    FitnessWorkspace workspace;
    return detail::free_space_route(ctx.evaluator(), ctx.problem(), workspace, budget);
}

constexpr std::size_t kPixels = 200 * 160;
constexpr std::size_t kPixelArrays = kPixels * detail::kRouteBytesPerPoint;

// A search that gave up: no route, and `search` and `waves` as given.
void check_gave_up(const detail::FreeRoute& found, RouteSearch search, int waves) {
    CHECK_FALSE(found.path);
    CHECK(found.search == search);
    CHECK(found.waves == waves);
}

}  // namespace

TEST_CASE("a gap only the waves on every pixel centre pass: no route when they cross the budget") {
    // The gap's middle keeps 13 px from the wall's pixel centres: more than w / 2, less than
    // the lattice needs.
    const PlanningContext ctx = gap_context(25);
    const detail::FreeRoute found = route(ctx, kMaxRouteMemory);
    REQUIRE(found.path);
    CHECK(found.search == RouteSearch::Found);
    CHECK(found.waves == 2);  // the lattice's, then the pixels'
    FitnessWorkspace workspace;
    CHECK(ctx.evaluator().collision_free(*found.path, workspace));
    CHECK(*found.path == *ctx.free_space_route());  // the context's route: the default budget
    CHECK(ctx.free_space_route_search() == RouteSearch::Found);
    // No room for the pixel arrays: the map's size says so before the lattice's wave.
    check_gave_up(route(ctx, kPixelArrays - 1), RouteSearch::OverBudget, 0);
    // Room for the pixel arrays but not for their wave's queue beyond 64 entries: the
    // lattice's wave runs, finds nothing, and the pixels' wave stops.
    check_gave_up(route(ctx, kPixelArrays + 64 * detail::kRouteBytesPerQueueEntry),
                  RouteSearch::OverBudget, 2);
    // The pixel arrays and their queue fit a budget of twice the arrays.
    const detail::FreeRoute roomy = route(ctx, 2 * kPixelArrays);
    REQUIRE(roomy.path);
    CHECK(*roomy.path == *found.path);
}

TEST_CASE("a wide gap the lattice passes: one wave, given up at once when the pixels do not fit") {
    const PlanningContext ctx = gap_context(60);
    const detail::FreeRoute found = route(ctx, kMaxRouteMemory);
    REQUIRE(found.path);
    CHECK(found.search == RouteSearch::Found);
    CHECK(found.waves == 1);
    FitnessWorkspace workspace;
    CHECK(ctx.evaluator().collision_free(*found.path, workspace));
    const detail::FreeRoute exact = route(ctx, kPixelArrays);
    REQUIRE(exact.path);
    CHECK(*exact.path == *found.path);
    // The lattice alone would fit, but a wave on every pixel centre would not.
    check_gave_up(route(ctx, kPixelArrays - 1), RouteSearch::OverBudget, 0);
}

TEST_CASE("a gap narrower than the robot, wide enough for the reachability check: no route") {
    // The gap's middle keeps exactly w / 2 = 12 px (23 free columns): no pixel centre in it
    // keeps more, but the reachability check's cells (w / 2 - sqrt(1/2)) pass.
    const PlanningContext ctx = gap_context(23);
    REQUIRE(ctx.reachability() == Reach::Joined);
    check_gave_up(route(ctx, kMaxRouteMemory), RouteSearch::None, 2);
    CHECK_FALSE(ctx.free_space_route());
    CHECK(ctx.free_space_route_search() == RouteSearch::None);
}

TEST_CASE("a plan reports what its restarts found of the free space's route") {
    PlannerConfig config;
    config.iterations = 3;
    config.max_restarts = 1;
    const PlanningContext narrow = gap_context(23);
    CHECK(plan(narrow, config, Method::HPso, 1).free_route == RouteSearch::None);
    const PlanningContext passable = gap_context(25);
    const PlanResult seeded = plan(passable, config, Method::HPso, 1);
    REQUIRE(seeded.restarts == 1);
    CHECK(seeded.free_route == RouteSearch::Found);
    CHECK(std::string(route_search_name(seeded.free_route)) == "found");
    config.free_space_restarts = false;
    CHECK(plan(passable, config, Method::HPso, 1).free_route == RouteSearch::NotNeeded);
    config.free_space_restarts = true;
    config.max_restarts = 0;
    CHECK(plan(passable, config, Method::HPso, 1).free_route == RouteSearch::NotNeeded);
    config.max_restarts = 1;
    CHECK(plan(passable, config, Method::HGsa, 1).free_route == RouteSearch::NotNeeded);
}
