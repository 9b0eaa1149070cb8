// Interruption points (interrupt.hpp): a scope's poll stops each long call with Interrupted,
// worker threads stop with the calling thread, and a poll that never stops changes nothing.
#include <doctest/doctest.h>

#include <atomic>
#include <vector>

#include "helpers.hpp"
#include "hpso/interrupt.hpp"
#include "hpso/corridor.hpp"
#include "hpso/optimal.hpp"
#include "hpso/planner.hpp"
#include "hpso/potential_field.hpp"
#include "hpso/refine.hpp"

using namespace hpso;
using hpso::test::map_with;

namespace {

PlanningContext easy_context(FieldTiming timing = FieldTiming::Eager) {
    const ObstacleMap map = map_with(200, 160, {{60, 90, 100, 110}});
    Problem p{map, Segment{Vec2(80, 195), Vec2(80, 195)}, Segment{Vec2(0, 5), Vec2(159, 5)}, 20.0};
    return PlanningContext(p, {}, {}, timing);
}

PlannerConfig long_config() {
    PlannerConfig config;
    config.iterations = 100000000;  // hours: only an interrupt ends it
    config.max_restarts = 0;
    config.record_history = false;
    return config;
}

// A poll that says stop on its `stop_at`-th call and counts its calls.
struct CountingPoll {
    int stop_at;
    std::atomic<int> calls{0};
    InterruptPoll poll() {
        return [this](const PlanProgress*) { return ++calls >= stop_at; };
    }
};

}  // namespace

TEST_CASE("a plan stops at the poll's request and reports its progress") {
    const PlanningContext context = easy_context();
    std::vector<PlanProgress> seen;
    int polls = 0;
    const InterruptScope scope(
        [&](const PlanProgress* progress) {
            if (progress != nullptr) seen.push_back(*progress);
            return ++polls == 5;
        },
        0.0);
    CHECK_THROWS_AS((void)plan(context, long_config(), Method::HPso, 1), Interrupted);
    CHECK(polls == 5);
    REQUIRE(seen.size() >= 2);
    CHECK(seen.back().iteration > seen.front().iteration);
    CHECK(seen.back().iterations == 100000000);
    CHECK(seen.back().evaluations > 0);
}

TEST_CASE("a poll that never stops leaves the plan bit-identical") {
    const PlanningContext context = easy_context();
    PlannerConfig config;
    config.refine = true;
    config.corridor_seed = true;
    const PlanResult plain = plan(context, config, Method::HPso, 7);
    int polls = 0;
    const InterruptScope scope([&](const PlanProgress*) { return ++polls < 0; }, 0.0);
    const PlanResult polled = plan(context, config, Method::HPso, 7);
    CHECK(polls > 0);
    CHECK(polled.path == plain.path);
    CHECK(polled.evaluations == plain.evaluations);
}

TEST_CASE("plan_batch stops its workers when the calling thread is asked to stop") {
    const PlanningContext context = easy_context();
    const std::vector<PlanJob> jobs = {{&context, 1}, {&context, 2}, {&context, 3}};
    CountingPoll counting{3};
    const InterruptScope scope(counting.poll(), 0.0);
    CHECK_THROWS_AS((void)plan_batch(jobs, long_config(), Method::HPso, 3), Interrupted);
}

TEST_CASE("plan_batch stops when the calling thread's own jobs are done") {
    // With a stall limit the easy plans end at once and the blocked one runs on: whichever
    // thread took it, the calling thread polls (in its plan or while it waits for the
    // worker), and the batch stops. Repeated, both cases occur.
    const PlanningContext easy = easy_context();
    const ObstacleMap walled = map_with(200, 160, {{0, 95, 160, 105}});
    const PlanningContext blocked(
        Problem{walled, Segment{Vec2(80, 195), Vec2(80, 195)}, Segment{Vec2(0, 5), Vec2(159, 5)},
                20.0});
    std::vector<PlanJob> jobs = {{&blocked, 1}};
    for (std::uint64_t seed = 2; seed < 12; ++seed) jobs.push_back({&easy, seed});
    PlannerConfig config = long_config();
    config.stall_iterations = 20;
    config.check_reachability = false;  // else the blocked plan returns at once
    for (int round = 0; round < 4; ++round) {
        CountingPoll counting{30};
        const InterruptScope scope(counting.poll(), 1.0);
        CHECK_THROWS_AS((void)plan_batch(jobs, config, Method::HPso, 2), Interrupted);
        CHECK(counting.calls >= 30);
    }
}

TEST_CASE("the potential field stops on every thread count") {
    const ObstacleMap map = map_with(600, 600, {{100, 100, 140, 300}, {300, 350, 500, 380}});
    const Segment finish{Vec2(0, 5), Vec2(599, 5)};
    for (const int threads : {1, 2, 4}) {
        CountingPoll counting{1};
        const InterruptScope scope(counting.poll(), 0.0);
        CHECK_THROWS_AS((void)detail::compute_potential_field_on_threads(map, finish, {}, threads),
                        Interrupted);
    }
    // The same field, bit for bit, under a scope that never stops.
    const PotentialField plain = compute_potential_field(map, finish, {});
    const InterruptScope scope([](const PlanProgress*) { return false; }, 0.0);
    for (const int threads : {1, 3}) {
        const PotentialField polled =
            detail::compute_potential_field_on_threads(map, finish, {}, threads);
        CHECK(polled.net.data == plain.net.data);
        CHECK(polled.repulsion.data == plain.repulsion.data);
    }
}

TEST_CASE("a lazy context whose field build was interrupted computes it on the next plan") {
    const PlanningContext context = easy_context(FieldTiming::Lazy);
    {
        CountingPoll counting{1};
        const InterruptScope scope(counting.poll(), 0.0);
        CHECK_THROWS_AS((void)context.field(), Interrupted);
    }
    CHECK_FALSE(context.field_computed());
    const PlanResult result = plan(context, PlannerConfig{}, Method::HPso, 1);
    CHECK(context.field_computed());
    CHECK(result.iterations > 0);
}

TEST_CASE("the optimum's graph search stops") {
    std::vector<std::vector<Vec2>> squares;
    for (int y = 20; y < 980; y += 40) {
        for (int x = 20; x < 980; x += 40) {
            const double a = x, b = y;
            squares.push_back({Vec2(a, b), Vec2(a + 4, b), Vec2(a + 4, b + 4), Vec2(a, b + 4)});
        }
    }
    CountingPoll counting{2};
    const InterruptScope scope(counting.poll(), 0.0);
    CHECK_THROWS_AS((void)shortest_path(squares, Vec2(0, 500), Segment{Vec2(999, 0), Vec2(999, 999)},
                                        2.0, 1000, 1000),
                    Interrupted);
}

TEST_CASE("without a scope an interruption point does nothing; scopes nest") {
    interruption_point();  // no scope: returns
    {
        const InterruptScope outer([](const PlanProgress*) { return true; }, 0.0);
        {
            const InterruptScope inner([](const PlanProgress*) { return false; }, 0.0);
            interruption_point();  // the inner scope hides the outer one
        }
        CHECK_THROWS_AS(interruption_point(), Interrupted);
    }
    interruption_point();
}

TEST_CASE("the corridor search and the refinement stop") {
    // Two walls from alternate sides: the way between them is an S.
    const ObstacleMap map = map_with(600, 600, {{100, 200, 600, 220}, {0, 380, 500, 400}});
    const Problem problem{map, Segment{Vec2(300, 599), Vec2(300, 599)},
                          Segment{Vec2(0, 0), Vec2(599, 0)}, 10.0};
    const PlanningContext context(problem);
    CorridorConfig corridor;
    corridor.cell = 1;  // every pixel a cell: thousands of expansions
    const auto found = corridor_path(context.evaluator(), problem, corridor);
    REQUIRE(found.path.has_value());
    const RefineConfig refinement;  // about a thousand collision checks on this path
    {
        CountingPoll counting{1};
        const InterruptScope scope(counting.poll(), 0.0);
        CHECK_THROWS_AS((void)corridor_path(context.evaluator(), problem, corridor), Interrupted);
        FitnessWorkspace workspace;
        CHECK_THROWS_AS(
            (void)refine_path(context.evaluator(), problem, *found.path, refinement, workspace),
            Interrupted);
    }
    FitnessWorkspace workspace;  // without a scope it runs to its end
    CHECK(refine_path(context.evaluator(), problem, *found.path, refinement, workspace)
              .stats.segment_checks > 256);
}
