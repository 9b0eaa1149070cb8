#include <doctest/doctest.h>

#include <limits>
#include <string>
#include <thread>
#include <vector>

#include "helpers.hpp"
#include "hpso/optimal.hpp"
#include "hpso/planner.hpp"
#include "hpso/problem.hpp"
#include "hpso/reachability.hpp"

using namespace hpso;
using hpso::test::map_with;

namespace {

// A 1 px wall across a 100 x 100 map at row 50 with a gap of `gap` free pixels from column 40:
// the wall's pixel centres on either side of the gap lie gap + 1 px apart.
ObstacleMap wall_with_gap(int gap, MapEdge edge = MapEdge::Free) {
    return map_with(100, 100, {{0, 50, 40, 51}, {40 + gap, 50, 100, 51}}, edge);
}

Problem across(const ObstacleMap& map, double safety_width, bool finish_line = true) {
    const Segment finish = finish_line ? Segment{Vec2(0, 5), Vec2(99, 5)}
                                       : Segment{Vec2(60, 5), Vec2(60, 5)};
    return Problem{map, Segment{Vec2(45, 94), Vec2(45, 94)}, finish, safety_width};
}

}  // namespace

TEST_CASE("reachability: a wall closes the way, its gap opens it down to a hair above w") {
    const ObstacleMap closed = map_with(100, 100, {{0, 50, 100, 51}});
    CHECK(check_reachability(closed, Segment{Vec2(45, 94), Vec2(45, 94)},
                             Segment{Vec2(0, 5), Vec2(99, 5)}, 5.0) == Reach::Apart);
    // Wall centres at columns 39 and 39 + gap + 1: the gap's middle keeps (gap + 1) / 2.
    for (const double w : {6.0, 9.5, 12.0, 15.9}) {
        for (int gap = 1; gap < 24; ++gap) {
            CAPTURE(w);
            CAPTURE(gap);
            for (const bool line : {true, false}) {
                const Problem p = across(wall_with_gap(gap), w, line);
                const Reach reach =
                    check_reachability(p.map, p.start, p.finish, 0.5 * p.safety_width);
                // The straight path through the gap's middle is free exactly when gap + 1 > w.
                const double middle = 39.0 + 0.5 * (gap + 1);
                PathPoints path(4, 2);
                path << 45, 94, middle, 70, middle, 30, p.finish.nearest(Vec2(middle, 30)).x(), 5;
                const FitnessEvaluator evaluator(p.map, p.safety_width);
                const bool free = evaluator.evaluate(path).collision_free;
                if (free) CHECK(reach == Reach::Joined);
                if (gap + 1 > w) CHECK(free);
            }
        }
    }
}

TEST_CASE("reachability: blocked ends and the map's edge as an obstacle") {
    // A start pixel inside a block: nothing passable near it.
    const ObstacleMap block = map_with(60, 60, {{20, 20, 40, 40}});
    CHECK(check_reachability(block, Segment{Vec2(30, 30), Vec2(30, 30)},
                             Segment{Vec2(0, 0), Vec2(59, 0)}, 4.0) == Reach::StartBlocked);
    CHECK(check_reachability(block, Segment{Vec2(30, 55), Vec2(30, 55)},
                             Segment{Vec2(25, 30), Vec2(35, 30)}, 4.0) == Reach::FinishBlocked);
    // A segment start: joined when any of it is.
    CHECK(check_reachability(block, Segment{Vec2(25, 30), Vec2(55, 30)},
                             Segment{Vec2(0, 0), Vec2(59, 0)}, 4.0) == Reach::Joined);
    // A 30 px wide map: free edge, any w up to 30 passes; obstacle edge, w above 30 does not
    // (the pixel centres beyond the edge lie 31 px apart), and w below it does.
    const ObstacleMap open_free = map_with(80, 30, {});
    const ObstacleMap open_walled = map_with(80, 30, {}, MapEdge::Obstacle);
    const Segment start{Vec2(15, 60), Vec2(15, 60)}, finish{Vec2(0, 20), Vec2(29, 20)};
    CHECK(check_reachability(open_free, start, finish, 40.0) == Reach::Joined);
    CHECK(check_reachability(open_walled, start, finish, 14.0) == Reach::Joined);
    CHECK(check_reachability(open_walled, start, finish, 16.0) != Reach::Joined);
    CHECK_THROWS_AS((void)check_reachability(open_free, start, finish, -1.0), InvalidArgument);
    CHECK(check_reachability(open_walled, Segment{Vec2(15, 79), Vec2(15, 79)}, finish, 2.0) ==
          Reach::StartBlocked);  // the bottom row lies 1 px from the centres beyond the edge
    CHECK_THROWS_AS((void)check_reachability(open_free, Segment{Vec2(15, 80), Vec2(15, 80)},
                                             finish, 1.0),
                    InvalidArgument);
}

namespace {
// The message of the InvalidArgument that `check` throws, or empty when it passes.
template <class Check>
std::string refusal(Check&& check) {
    try {
        check();
    } catch (const InvalidArgument& error) {
        return error.what();
    }
    return {};
}
}  // namespace

TEST_CASE("reachability refuses an end off the map or not finite as the problem does") {
    const ObstacleMap map = map_with(80, 30, {});
    const Segment inside{Vec2(15, 60), Vec2(15, 60)}, finish{Vec2(0, 20), Vec2(29, 20)};
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const std::vector<Segment> bad_ends = {
        {Vec2(15, 80), Vec2(15, 80)},   // one row below the last
        {Vec2(-0.5, 10), Vec2(3, 10)},  // a segment with one end left of the map
        {Vec2(4, 4), Vec2(30, 4)},      // and one right of it
        {Vec2(nan, 4), Vec2(4, 4)},
        {Vec2(4, 4), Vec2(4, std::numeric_limits<double>::infinity())},
    };
    for (const Segment& bad : bad_ends) {
        const std::string as_start =
            refusal([&] { (void)check_reachability(map, bad, finish, 2.0); });
        CHECK(as_start == refusal([&] { Problem{map, bad, finish, 4.0}.validate(); }));
        CHECK(as_start.rfind("start", 0) == 0);
        const std::string as_finish =
            refusal([&] { (void)check_reachability(map, inside, bad, 2.0); });
        CHECK(as_finish == refusal([&] { Problem{map, inside, bad, 4.0}.validate(); }));
        CHECK(as_finish.rfind("finish", 0) == 0);
    }
    CHECK(refusal([&] { (void)check_reachability(map, bad_ends[0], finish, 2.0); })
              .find("endpoint (15.000000, 80.000000) lies outside the map [0, 29] x [0, 79]") !=
          std::string::npos);
}

TEST_CASE("every method answers a closed map with no-way at once; with the check off it searches") {
    const ObstacleMap closed = map_with(200, 160, {{0, 95, 160, 105}});
    const Problem p{closed, Segment{Vec2(80, 195), Vec2(80, 195)},
                    Segment{Vec2(0, 5), Vec2(159, 5)}, 20.0};
    const PlanningContext ctx(p, {}, {}, FieldTiming::Lazy);
    PlannerConfig cfg;
    cfg.iterations = 40;
    for (const bool headline : {false, true}) {
        cfg.corridor_seed = cfg.refine = headline;
        for (const Method m : all_methods()) {
            CAPTURE(std::string(method_name(m)));
            const PlanResult r = plan(ctx, cfg, m, 3);
            CHECK(r.status == PlanStatus::NoWay);
            REQUIRE(r.reach.has_value());
            CHECK(*r.reach == Reach::Apart);
            CHECK(r.iterations == 0);
            CHECK(r.evaluations == 1);
            CHECK_FALSE(r.best.collision_free);
            CHECK(r.path.rows() == cfg.vertices);
            CHECK(ctx.evaluator().evaluate(r.path).fitness == r.best.fitness);
            CHECK(r.wall_ms >= r.reachability_ms);
        }
    }
    CHECK_FALSE(ctx.field_computed());  // answered before any field was needed
    std::vector<PlanJob> jobs;
    for (std::uint64_t seed = 1; seed <= 6; ++seed) jobs.push_back({&ctx, seed});
    for (const PlanResult& r : plan_batch(jobs, cfg, Method::HPso, 2)) {
        CHECK(r.status == PlanStatus::NoWay);
    }
    cfg.check_reachability = false;
    const PlanResult searched = plan(ctx, cfg, Method::PsoNative, 3);
    CHECK(searched.status == PlanStatus::NotFound);
    CHECK_FALSE(searched.reach.has_value());
    CHECK(searched.iterations > 0);
    CHECK_FALSE(map_shortest_path(p).feasible);
}

TEST_CASE("the context computes its reachability once, for every thread") {
    const Problem p{map_with(100, 100, {}), Segment{Vec2(50, 99), Vec2(50, 99)},
                    Segment{Vec2(0, 0), Vec2(99, 0)}, 10.0};
    const PlanningContext ctx(p, {}, {}, FieldTiming::Lazy);
    std::vector<Reach> seen(4, Reach::Apart);
    std::vector<std::thread> threads;
    for (std::size_t k = 0; k < seen.size(); ++k) {
        threads.emplace_back([&, k] { seen[k] = ctx.reachability(); });
    }
    for (std::thread& t : threads) t.join();
    for (const Reach r : seen) CHECK(r == Reach::Joined);
    const PlanningContext copy = ctx;
    CHECK(copy.reachability() == Reach::Joined);
    CHECK(std::string(reach_name(Reach::FinishBlocked)) == "finish_blocked");
    CHECK(std::string(status_name(PlanStatus::NoWay)) == "no_way");
}
