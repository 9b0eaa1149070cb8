#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "helpers.hpp"
#include "hpso/optimal.hpp"
#include "hpso/planner.hpp"
#include "hpso/refine.hpp"

using namespace hpso;
using hpso::test::map_with;
using hpso::test::centres_of;
using hpso::test::length_of;
using hpso::test::problem_on;
using hpso::test::Rect;

namespace {

PathPoints points(std::initializer_list<std::pair<double, double>> xy) {
    PathPoints path(static_cast<Eigen::Index>(xy.size()), 2);
    Eigen::Index k = 0;
    for (const auto& [x, y] : xy) {
        path(k, 0) = x;
        path(k, 1) = y;
        ++k;
    }
    return path;
}

}  // namespace

TEST_CASE("refinement straightens a zigzag on an empty map into the perpendicular drop") {
    const Problem problem = problem_on(map_with(200, 200, {}), 20.0);
    const FitnessEvaluator evaluator(problem.map, problem.safety_width);
    FitnessWorkspace ws;
    const PathPoints zigzag = points({{100, 199}, {40, 150}, {160, 100}, {30, 50}, {120, 0}});
    const auto [refined, stats] = refine_path(evaluator, problem, zigzag, RefineConfig{}, ws);
    CHECK(stats.refined);
    CHECK(refined.rows() == 2);
    CHECK(length_of(refined) == doctest::Approx(199.0).epsilon(1e-4));
    CHECK(refined(1, 1) == doctest::Approx(0.0));  // it ends on the finish line
    CHECK(stats.length_before == doctest::Approx(length_of(zigzag)));
    CHECK(stats.length_after == doctest::Approx(length_of(refined)));
    CHECK(stats.segment_checks > 0);
}

TEST_CASE("refinement wraps an obstacle to within 0.5 % of the exact optimum, collision free") {
    // A block left of centre; the path passes it on the right, the shorter side.
    const Rect block{60, 80, 120, 120};
    const double w = 30.0;
    const Problem problem = problem_on(map_with(200, 200, {block}), w);
    const FitnessEvaluator evaluator(problem.map, w);
    FitnessWorkspace ws;
    const PathPoints rough =
        points({{100, 199}, {150, 160}, {170, 120}, {160, 70}, {140, 30}, {150, 0}});
    REQUIRE(evaluator.collision_free(rough, ws));
    const auto [refined, stats] = refine_path(evaluator, problem, rough, RefineConfig{}, ws);
    REQUIRE(stats.refined);
    CHECK(evaluator.collision_free(refined, ws));
    CHECK(evaluator.evaluate(refined, ws).collision_free);
    const double length = length_of(refined);
    CHECK(length < length_of(rough));
    const OptimalPath optimum = shortest_path({centres_of(block)}, Vec2(100, 199),
                                              problem.finish, 0.5 * w, 200, 200);
    REQUIRE(optimum.feasible);
    // Every free path keeps more than w / 2 from the pixel centres, so L* bounds it below.
    CHECK(length >= optimum.length - 1e-6);
    CHECK(length <= 1.005 * optimum.length);
    MESSAGE("refined " << length << " px, L* " << optimum.length << " px, " << stats.vertices_after
                       << " vertices, " << stats.segment_checks << " checks");
}

TEST_CASE("refinement returns a colliding path unchanged and never a longer one") {
    const Problem problem = problem_on(map_with(200, 200, {{90, 90, 110, 110}}), 20.0);
    const FitnessEvaluator evaluator(problem.map, problem.safety_width);
    FitnessWorkspace ws;
    const PathPoints through = points({{100, 199}, {100, 100}, {100, 0}});
    const auto [same, stats] = refine_path(evaluator, problem, through, RefineConfig{}, ws);
    CHECK_FALSE(stats.refined);
    CHECK(same == through);
    CHECK(stats.length_after == stats.length_before);

    // Already taut: nothing to gain, still a valid answer.
    const PathPoints taut = points({{100, 199}, {100, 199}, {150, 0}});
    const Problem open = problem_on(map_with(200, 200, {}), 20.0);
    const FitnessEvaluator free_eval(open.map, 20.0);
    const RefineOutcome out = refine_path(free_eval, open, taut, RefineConfig{}, ws);
    CHECK(length_of(out.path) <= length_of(taut) + 1e-12);
}

TEST_CASE("refinement slides a start segment's vertex too") {
    Problem problem = problem_on(map_with(200, 200, {}), 20.0);
    problem.start = Segment{Vec2(20, 199), Vec2(180, 199)};
    const FitnessEvaluator evaluator(problem.map, 20.0);
    FitnessWorkspace ws;
    const PathPoints slanted = points({{20, 199}, {180, 0}});
    const PathPoints refined = refine_path(evaluator, problem, slanted, RefineConfig{}, ws).path;
    CHECK(length_of(refined) == doctest::Approx(199.0).epsilon(1e-3));
}

TEST_CASE("refinement rejects bad configs and paths") {
    const Problem problem = problem_on(map_with(200, 200, {}), 20.0);
    const FitnessEvaluator evaluator(problem.map, 20.0);
    FitnessWorkspace ws;
    const PathPoints ok = points({{100, 199}, {100, 0}});
    RefineConfig bad;
    bad.sample_spacing = 0.0;
    CHECK_THROWS_AS((void)refine_path(evaluator, problem, ok, bad, ws), InvalidArgument);
    bad = RefineConfig{};
    bad.max_vertices = 1;
    CHECK_THROWS_AS((void)refine_path(evaluator, problem, ok, bad, ws), InvalidArgument);
    bad = RefineConfig{};
    bad.split_angle = std::nan("");
    CHECK_THROWS_AS((void)refine_path(evaluator, problem, ok, bad, ws), InvalidArgument);
    CHECK_THROWS_AS((void)refine_path(evaluator, problem, points({{1, 1}}), RefineConfig{}, ws),
                    InvalidArgument);
    CHECK_THROWS_AS(
        (void)refine_path(evaluator, problem, points({{1, 1}, {500, 1}}), RefineConfig{}, ws),
        InvalidArgument);
}

TEST_CASE("H-PSO with refinement: collision free, no longer than the swarm's path, near L*") {
    // Two staggered blocks; the planner's plan is refined and compared with the exact optimum.
    const std::vector<Rect> blocks{{40, 120, 130, 135}, {80, 50, 190, 65}};
    const double w = 20.0;
    const PlanningContext context(problem_on(map_with(200, 200, blocks), w));
    PlannerConfig config;
    config.record_history = false;
    config.refine = true;
    std::vector<std::vector<Vec2>> polygons;
    for (const Rect& r : blocks) polygons.push_back(centres_of(r));
    const OptimalPath optimum =
        shortest_path(polygons, Vec2(100, 199), context.problem().finish, 0.5 * w, 200, 200);
    REQUIRE(optimum.feasible);
    FitnessWorkspace ws;
    int near_optimal = 0;
    for (std::uint64_t seed = 1; seed <= 10; ++seed) {
        const PlanResult r = plan(context, config, Method::HPso, seed);
        REQUIRE(r.best.collision_free);
        CHECK(r.refine_stats.refined);
        CHECK(r.unrefined_path.rows() == config.vertices);
        CHECK(context.evaluator().collision_free(r.path, ws));
        CHECK(r.best.length <= r.unrefined.length + 1e-9);
        CHECK(r.best.length >= optimum.length - 1e-6);
        CHECK(r.refine_ms >= 0.0);
        near_optimal += r.best.length <= 1.005 * optimum.length;
        // The same seed gives the same refined plan.
        const PlanResult again = plan(context, config, Method::HPso, seed);
        CHECK(again.path == r.path);
    }
    MESSAGE(near_optimal << " of 10 plans within 0.5 % of L* = " << optimum.length);
    CHECK(near_optimal >= 8);
}

TEST_CASE("stall_iterations ends a found attempt early and is validated") {
    const PlanningContext context(problem_on(map_with(200, 200, {{60, 90, 140, 110}}), 20.0));
    PlannerConfig config;
    config.record_history = false;
    const PlanResult full = plan(context, config, Method::HPso, 3);
    config.stall_iterations = 5;
    const PlanResult early = plan(context, config, Method::HPso, 3);
    REQUIRE(full.best.collision_free);
    CHECK(early.best.collision_free);
    CHECK(early.iterations < full.iterations);
    config.stall_iterations = -1;
    CHECK_THROWS_AS(config.validate(), InvalidArgument);
}

TEST_CASE("more refinement candidates never give a longer plan") {
    const std::vector<Rect> blocks{{30, 140, 100, 150}, {110, 90, 190, 100}, {20, 40, 120, 50}};
    const PlanningContext context(problem_on(map_with(200, 200, blocks), 16.0));
    PlannerConfig one;
    one.record_history = false;
    one.refine = true;
    one.stall_iterations = 10;
    PlannerConfig many = one;
    many.refine_candidates = one.particles;
    for (std::uint64_t seed = 1; seed <= 6; ++seed) {
        const PlanResult a = plan(context, one, Method::HPso, seed);
        const PlanResult b = plan(context, many, Method::HPso, seed);
        REQUIRE(a.best.collision_free == b.best.collision_free);
        CHECK(b.unrefined_path == a.unrefined_path);  // the same swarm
        if (!a.best.collision_free) continue;
        CHECK(a.refine_candidates == 1);
        CHECK(b.refine_candidates >= 1);
        CHECK(b.refine_candidates <= many.refine_candidates);
        CHECK(b.best.length <= a.best.length + 1e-9);
        CHECK(b.refine_stats.segment_checks >= a.refine_stats.segment_checks);
    }
    many.refine_candidates = 0;
    CHECK_THROWS_AS(many.validate(), InvalidArgument);
}

TEST_CASE("a sample spacing that would exhaust memory is refused up front") {
    const Problem problem = problem_on(map_with(200, 200, {}), 10.0);
    const FitnessEvaluator evaluator(problem.map, problem.safety_width);
    FitnessWorkspace ws;
    RefineConfig config;
    config.sample_spacing = 1e-6;
    CHECK_THROWS_WITH_AS(
        (void)refine_path(evaluator, problem, points({{100, 199}, {30, 100}, {100, 0}}), config, ws),
        doctest::Contains("kMaxRefineSamples"), InvalidArgument);
    config = RefineConfig{};
    config.max_vertices = (1 << 30);
    CHECK_THROWS_WITH_AS(config.validate(), doctest::Contains("refine.max_vertices"),
                         InvalidArgument);
}
