#include <doctest/doctest.h>

#include <cmath>
#include <optional>
#include <vector>

#include "helpers.hpp"
#include "hpso/corridor.hpp"
#include "hpso/optimal.hpp"
#include "hpso/planner.hpp"
#include "hpso/refine.hpp"

using namespace hpso;
using hpso::test::map_with;
using hpso::test::centres_of;
using hpso::test::length_of;
using hpso::test::problem_on;
using hpso::test::Rect;
using hpso::test::Rng;

namespace {

// The outcome's path, its statistics copied to `stats`: for tests that look at both.
std::optional<PathPoints> keep_stats(CorridorStats& stats, CorridorOutcome outcome) {
    stats = outcome.stats;
    return std::move(outcome.path);
}

double optimum_of(const Problem& problem, const std::vector<Rect>& rects) {
    std::vector<std::vector<Vec2>> polygons;
    for (const Rect& r : rects) polygons.push_back(centres_of(r));
    const OptimalPath optimum =
        shortest_path(polygons, problem.start.a, problem.finish, 0.5 * problem.safety_width,
                      problem.map.width(), problem.map.height());
    REQUIRE(optimum.feasible);
    return optimum.length;
}

// `count` blocks at random in rows 20-180 of a 200 x 200 map, at least `min_side` px a side,
// up to `min_side + spread_x` wide and `min_side + spread_y` high.
std::vector<Rect> random_blocks(Rng& rng, int count, int min_side, int spread_x, int spread_y) {
    std::vector<Rect> blocks;
    for (int k = 0; k < count; ++k) {
        const int x = static_cast<int>(rng.uniform() * 170);
        const int y = 20 + static_cast<int>(rng.uniform() * 140);
        const int wx = min_side + static_cast<int>(rng.uniform() * spread_x);
        const int wy = min_side + static_cast<int>(rng.uniform() * spread_y);
        blocks.push_back({x, y, std::min(200, x + wx), std::min(180, y + wy)});
    }
    return blocks;
}

// Two blocks to pass at their open ends on a 200 x 200 map (start at the bottom centre,
// finish along the top row), and a corridor-seeded, refined H-PSO that stalls after 5.
const std::vector<Rect> kTwoBlocks{{40, 120, 130, 135}, {80, 50, 190, 65}};

PlannerConfig seeded_config() {
    PlannerConfig config;
    config.record_history = false;
    config.corridor_seed = true;
    config.refine = true;
    config.stall_iterations = 5;
    return config;
}

}  // namespace

TEST_CASE("corridor search on an empty map: the straight drop to the finish line") {
    const Problem problem = problem_on(map_with(200, 200, {}), 20.0);
    const FitnessEvaluator evaluator(problem.map, problem.safety_width);
    CorridorStats stats;
    const auto path = keep_stats(stats, corridor_path(evaluator, problem, CorridorConfig{}));
    REQUIRE(path);
    CHECK(stats.found);
    CHECK(path->rows() == 2);
    CHECK((*path)(0, 0) == 100.0);
    CHECK((*path)(0, 1) == 199.0);
    CHECK((*path)(1, 1) == 0.0);  // on the finish line
    CHECK(length_of(*path) == doctest::Approx(199.0).epsilon(0.02));
    CHECK(stats.length == doctest::Approx(length_of(*path)));
}

TEST_CASE("corridor search passes a block on its shorter side, near L*, collision free") {
    const std::vector<Rect> blocks{{60, 80, 120, 120}};
    const Problem problem = problem_on(map_with(200, 200, blocks), 30.0);
    const FitnessEvaluator evaluator(problem.map, problem.safety_width);
    FitnessWorkspace ws;
    const double optimum = optimum_of(problem, blocks);
    for (int cell : {1, 2, 4, 6, 10}) {
        CAPTURE(cell);
        const auto path = corridor_path(evaluator, problem, CorridorConfig{cell, 0}).path;
        REQUIRE(path);
        CHECK(evaluator.collision_free(*path, ws));
        for (Eigen::Index k = 0; k < path->rows(); ++k) CHECK((*path)(k, 0) >= 100.0);  // right side
        const double length = length_of(*path);
        CHECK(length >= optimum - 1e-6);
        CHECK(length <= 1.03 * optimum);
        // The refinement stage pulls it the rest of the way.
        const PathPoints refined = refine_path(evaluator, problem, *path, RefineConfig{}, ws).path;
        CHECK(length_of(refined) <= 1.005 * optimum);
    }
}

TEST_CASE("corridor search takes a gap barely wider than the robot, and not one narrower") {
    // A wall across the map with a gap on the direct line and a wide opening far to the left.
    // With 20 free columns the wall's pixel centres lie 21 px apart: every pixel centre in the
    // gap is exactly w / 2 from one side (touching, for the fitness check), and only points
    // half a pixel off the centres are clear.
    const double w = 20.0;
    for (const int gap : {23, 20, 19}) {
        for (const int cell : {3, 6}) {
            for (const int offset : {0, 1, 2}) {
                CAPTURE(gap);
                CAPTURE(cell);
                CAPTURE(offset);
                const int left = 100 - gap / 2, right = left + gap;  // free columns [left, right)
                const std::vector<Rect> wall{{40, 95, left, 105}, {right, 95, 200, 105}};
                const Problem problem = problem_on(map_with(200, 200, wall), w);
                const FitnessEvaluator evaluator(problem.map, w);
                FitnessWorkspace ws;
                CorridorStats stats;
                const auto path =
                    keep_stats(stats, corridor_path(evaluator, problem, CorridorConfig{cell, 0, offset}));
                REQUIRE(path);
                CHECK(evaluator.collision_free(*path, ws));
                // Passable when the pixel centres on the two sides lie more than w apart.
                const bool through_gap = stats.length < 220.0;
                CHECK(through_gap == (gap + 1 > w));
            }
        }
    }
}

TEST_CASE("corridor search reports nothing when the field is closed, and honours its budget") {
    const Problem problem = problem_on(map_with(200, 200, {{0, 95, 200, 105}}), 20.0);
    const FitnessEvaluator evaluator(problem.map, problem.safety_width);
    CorridorStats stats;
    CHECK_FALSE(keep_stats(stats, corridor_path(evaluator, problem, CorridorConfig{})));
    CHECK_FALSE(stats.found);
    CHECK(stats.expanded > 0);
    CHECK(stats.length == 0.0);

    const Problem open = problem_on(map_with(200, 200, {{60, 80, 120, 120}}), 20.0);
    const FitnessEvaluator open_eval(open.map, open.safety_width);
    CHECK_FALSE(keep_stats(stats, corridor_path(open_eval, open, CorridorConfig{2, 5})));
    CHECK(stats.expanded == 5);
}

TEST_CASE("corridor search starts anywhere on a start segment and is deterministic") {
    Problem problem = problem_on(map_with(200, 200, {{20, 60, 180, 80}}), 20.0);
    problem.start = Segment{Vec2(20, 199), Vec2(180, 199)};
    const FitnessEvaluator evaluator(problem.map, problem.safety_width);
    FitnessWorkspace ws;
    const auto path = corridor_path(evaluator, problem).path;
    REQUIRE(path);
    CHECK((*path)(0, 1) == doctest::Approx(199.0));
    CHECK(evaluator.collision_free(*path, ws));
    const auto again = corridor_path(evaluator, problem).path;
    REQUIRE(again);
    CHECK(*again == *path);
}

TEST_CASE("corridor search opens a slanted gap between two discs when it is wider than w") {
    // A wall across the map, broken only between two discs whose pixel centres come within
    // `gap` of each other along a random slant; the robot is `leeway` narrower than the gap
    // (open: the two sets of discs of radius w / 2 are disjoint) or wider (closed).
    Rng rng{2024};
    FitnessWorkspace ws;
    int opened = 0, trials = 0;
    for (int trial = 0; trial < 30; ++trial) {
        const double ra = 12.0 + 8.0 * rng.uniform(), rb = 12.0 + 8.0 * rng.uniform();
        const double slant = 0.8 * (rng.uniform() - 0.5);  // radians off the horizontal
        const Vec2 mid(100.0 + rng.uniform() - 0.5, 100.0 + rng.uniform() - 0.5);
        const Vec2 axis(std::cos(slant), std::sin(slant));
        const double half = 13.0 + 4.0 * rng.uniform();  // half the centres' gap, roughly
        const Vec2 ca = mid - (ra + half) * axis, cb = mid + (rb + half) * axis;
        std::vector<std::uint8_t> bitmap(200 * 200, 0);
        std::vector<Vec2> left, right;
        for (int y = 0; y < 200; ++y) {
            for (int x = 0; x < 200; ++x) {
                const Vec2 p(x, y);
                const bool in_a = (p - ca).norm() <= ra || (x <= ca.x() && std::abs(y - ca.y()) <= 4);
                const bool in_b = (p - cb).norm() <= rb || (x >= cb.x() && std::abs(y - cb.y()) <= 4);
                if (in_a) left.push_back(p);
                if (in_b) right.push_back(p);
                if (in_a || in_b) bitmap[static_cast<std::size_t>(y * 200 + x)] = 1;
            }
        }
        double gap = 1e9;
        for (const Vec2& a : left) {
            if ((a - cb).norm() > rb + 2.0 * half + 40.0) continue;
            for (const Vec2& b : right) gap = std::min(gap, (a - b).norm());
        }
        for (const double leeway : {0.3, -0.1}) {
            CAPTURE(trial);
            CAPTURE(leeway);
            const double w = gap - leeway;
            const Problem problem =
                problem_on(ObstacleMap::from_vector(bitmap, 200, 200, 0.01, MapEdge::Free), w);
            const FitnessEvaluator evaluator(problem.map, w);
            const auto path = corridor_path(evaluator, problem).path;
            if (leeway < 0) {
                CHECK_FALSE(path);  // the only way is closed
                continue;
            }
            ++trials;
            if (path) {
                ++opened;
                CHECK(evaluator.collision_free(*path, ws));
            }
        }
    }
    // With vertices on pixel centres only, 23 of these 30 opened (27 at 1 px of leeway).
    MESSAGE(opened << " of " << trials << " gaps 0.3 px wider than the robot opened");
    CHECK(opened == trials);
}

TEST_CASE("corridor search copes with a robot a pixel wide and with one wider than the map") {
    const std::vector<Rect> blocks{{40, 95, 88, 105}, {112, 95, 200, 105}, {20, 40, 60, 60}};
    FitnessWorkspace ws;
    for (const double w : {0.5, 1.0, 1.5}) {
        CAPTURE(w);
        const Problem problem = problem_on(map_with(200, 200, blocks), w);
        const FitnessEvaluator evaluator(problem.map, w);
        CorridorStats stats;
        const auto path = keep_stats(stats, corridor_path(evaluator, problem, CorridorConfig{}));
        REQUIRE(path);
        CHECK(stats.cell == 1);
        CHECK(evaluator.collision_free(*path, ws));
        CHECK(stats.length < 205.0);  // through the 24 px gap, nearly straight
    }
    // Wider than the map: every pixel is within w / 2 of an obstacle, and the radius is far
    // beyond the sub-pixel vertices' offset table, which is not built.
    const Problem wide = problem_on(map_with(200, 200, blocks), 2000.0);
    const FitnessEvaluator wide_eval(wide.map, 2000.0);
    CorridorStats stats;
    CHECK_FALSE(keep_stats(stats, corridor_path(wide_eval, wide, CorridorConfig{})));
    CHECK(stats.cell == 64);
    // No obstacle at all: the distance map is +inf and no cell needs a sub-pixel vertex.
    const Problem open = problem_on(map_with(200, 200, {}), 40.0);
    const FitnessEvaluator open_eval(open.map, 40.0);
    const auto straight = keep_stats(stats, corridor_path(open_eval, open, CorridorConfig{}));
    REQUIRE(straight);
    CHECK(stats.length == doctest::Approx(199.0).epsilon(0.01));
}

TEST_CASE("corridor search rejects bad configs and mismatched maps") {
    const Problem problem = problem_on(map_with(200, 200, {}), 20.0);
    const FitnessEvaluator evaluator(problem.map, problem.safety_width);
    CHECK_THROWS_AS((void)corridor_path(evaluator, problem, CorridorConfig{-1, 0}), InvalidArgument);
    // Cell 0 is the automatic size: a quarter of w / 2 = 10 px, rounded, so an offset of 3 is
    // too large for it.
    CorridorStats stats;
    CHECK(keep_stats(stats, corridor_path(evaluator, problem, CorridorConfig{0, 0})));
    CHECK(stats.cell == 3);
    CHECK(auto_cell(20.0) == 6);
    CHECK(auto_cell(12.5) == 4);
    CHECK(auto_cell(1.0) == 1);
    CHECK(auto_cell(1e6) == 64);
    CHECK_THROWS_AS((void)corridor_path(evaluator, problem, CorridorConfig{0, 0, 3}), InvalidArgument);
    CHECK_THROWS_AS((void)corridor_path(evaluator, problem, CorridorConfig{65, 0}), InvalidArgument);
    CHECK_THROWS_AS((void)corridor_path(evaluator, problem, CorridorConfig{4, -1}), InvalidArgument);
    CHECK_THROWS_AS((void)corridor_path(evaluator, problem, CorridorConfig{4, 0, 4}), InvalidArgument);
    CHECK_THROWS_AS((void)corridor_path(evaluator, problem, CorridorConfig{4, 0, -1}), InvalidArgument);
    const FitnessEvaluator other(map_with(100, 100, {}), 20.0);
    CHECK_THROWS_AS((void)corridor_path(other, problem), InvalidArgument);
    PlannerConfig config;
    config.corridor.cell = -1;
    CHECK_THROWS_AS(config.validate(), InvalidArgument);
}

TEST_CASE("every corridor path on random block fields is collision free and no shorter than L*") {
    Rng rng{7};
    int found = 0;
    for (int field = 0; field < 40; ++field) {
        const std::vector<Rect> blocks = random_blocks(rng, 7, 4, 50, 20);
        const Problem problem = problem_on(map_with(200, 200, blocks), 16.0);
        const FitnessEvaluator evaluator(problem.map, problem.safety_width);
        FitnessWorkspace ws;
        std::vector<std::vector<Vec2>> polygons;
        for (const Rect& r : blocks) polygons.push_back(centres_of(r));
        const OptimalPath optimum =
            shortest_path(polygons, problem.start.a, problem.finish, 8.0, 200, 200);
        for (int cell : {2, 3, 5, 8}) {
            CAPTURE(field);
            CAPTURE(cell);
            const int offset = field % cell;  // shifted grids keep the guarantee too
            const auto path = corridor_path(evaluator, problem, CorridorConfig{cell, 0, offset}).path;
            if (!path) continue;
            ++found;
            CHECK(evaluator.collision_free(*path, ws));
            REQUIRE(optimum.feasible);  // a free path exists, so the polygons' optimum does too
            CHECK(length_of(*path) >= optimum.length - 1e-6);
        }
    }
    MESSAGE(found << " of 160 searches found a corridor");
    CHECK(found > 100);
}

TEST_CASE("a corridor-seeded swarm starts collision free; without a corridor it plans as usual") {
    const PlanningContext context(problem_on(map_with(200, 200, kTwoBlocks), 20.0));
    PlannerConfig config = seeded_config();
    const double optimum = optimum_of(context.problem(), kTwoBlocks);
    FitnessWorkspace ws;
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
        const PlanResult r = plan(context, config, Method::HPso, seed);
        REQUIRE(r.status == PlanStatus::Found);
        CHECK(r.corridor_stats.found);
        CHECK(r.corridor_seeded);
        CHECK(r.corridor_path.rows() >= 2);
        CHECK(r.first_free_restart == 0);
        CHECK(r.first_free_iteration == 0);
        CHECK(r.corridor_ms >= 0.0);
        CHECK(context.evaluator().collision_free(r.path, ws));
        CHECK(r.best.length <= 1.005 * optimum);
        const PlanResult again = plan(context, config, Method::HPso, seed);
        CHECK(again.path == r.path);
    }

    // The corridor alone: one particle, no iterations.
    PlannerConfig alone = config;
    alone.particles = 1;
    alone.iterations = 0;
    alone.max_restarts = 0;
    const PlanResult only = plan(context, alone, Method::HPso, 1);
    CHECK(only.status == PlanStatus::Found);
    CHECK(only.evaluations == 1);
    CHECK(only.best.length <= 1.005 * optimum);

    // A closed field with the reachability check off: no corridor, the swarm runs and fails
    // as it would without the search.
    const PlanningContext closed(problem_on(map_with(200, 200, {{0, 95, 200, 105}}), 20.0));
    PlannerConfig quick = config;
    quick.iterations = 20;
    quick.max_restarts = 0;
    quick.check_reachability = false;
    const PlanResult none = plan(closed, quick, Method::HPso, 1);
    CHECK(none.status == PlanStatus::NotFound);
    CHECK_FALSE(none.corridor_stats.found);
    CHECK_FALSE(none.corridor_seeded);
    CHECK(none.corridor_path.rows() == 0);
}

TEST_CASE("a corridor path with more vertices than N still seeds the swarm, collision free") {
    const PlanningContext context(problem_on(map_with(200, 200, kTwoBlocks), 20.0));
    FitnessWorkspace ws;
    {
        const int vertices = 3;
        PlannerConfig config;
        config.record_history = false;
        config.corridor_seed = true;
        config.vertices = vertices;
        config.iterations = 0;
        config.snapshot_iterations = {0};
        const PlanResult r = plan(context, config, Method::HPso, 1);
        REQUIRE(r.corridor_path.rows() > vertices);  // the search wraps each block's corner
        CHECK(r.corridor_seeded);
        CHECK(r.first_free_iteration == 0);
        // Particle 0 of the first swarm: the corridor path with its corners merged.
        REQUIRE(r.snapshots.size() == 1);
        const Eigen::Map<const PathPoints> seed(r.snapshots[0].paths.data(), vertices, 2);
        CHECK(context.evaluator().collision_free(seed, ws));
        CHECK(length_of(seed) >= r.corridor_stats.length - 1e-9);
        CHECK(length_of(seed) <= 1.1 * r.corridor_stats.length);
    }
}

TEST_CASE("a spread swarm starts around the corridor seed and plans as well, deterministically") {
    const PlanningContext context(problem_on(map_with(200, 200, kTwoBlocks), 20.0));
    PlannerConfig config = seeded_config();
    config.snapshot_iterations = {0};
    const double optimum = optimum_of(context.problem(), kTwoBlocks);
    PlannerConfig spread = config;
    spread.corridor_spread = 3.0;
    FitnessWorkspace ws;
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
        const PlanResult random_start = plan(context, config, Method::HPso, seed);
        const PlanResult r = plan(context, spread, Method::HPso, seed);
        REQUIRE(r.status == PlanStatus::Found);
        REQUIRE(r.corridor_seeded);
        CHECK(context.evaluator().collision_free(r.path, ws));
        CHECK(r.best.length <= 1.005 * optimum);
        CHECK(plan(context, spread, Method::HPso, seed).path == r.path);
        // Iteration 0: particle 0 is the seed; the others lie within a few sigma of it
        // (the box may clamp them closer), while without a spread they lie anywhere.
        REQUIRE(r.snapshots.size() == 1);
        CHECK(r.snapshots[0].vertices == config.vertices);
        REQUIRE(random_start.snapshots.size() == 1);
        const std::vector<double>& near = r.snapshots[0].paths;
        const std::vector<double>& anywhere = random_start.snapshots[0].paths;
        const std::size_t per_path = static_cast<std::size_t>(2 * config.vertices);
        double farthest_spread = 0.0, farthest_random = 0.0;
        for (std::size_t i = 1; i < static_cast<std::size_t>(config.particles); ++i) {
            for (std::size_t k = 0; k < per_path; ++k) {
                farthest_spread = std::max(farthest_spread, std::abs(near[i * per_path + k] - near[k]));
                farthest_random = std::max(farthest_random, std::abs(anywhere[i * per_path + k] - anywhere[k]));
            }
        }
        CHECK(farthest_spread > 0.0);
        CHECK(farthest_spread <= 6.0 * spread.corridor_spread);
        CHECK(farthest_random > 50.0);
    }
}

TEST_CASE("the map's own optimum equals the pixel-centre polygons' and is collision free") {
    const std::vector<Rect> blocks{{40, 120, 130, 135}, {80, 50, 190, 65}, {10, 20, 30, 24}};
    const Problem problem = problem_on(map_with(200, 200, blocks), 20.0);
    const FitnessEvaluator evaluator(problem.map, problem.safety_width);
    FitnessWorkspace ws;
    const OptimalPath on_map = map_shortest_path(problem, 0.0);
    REQUIRE(on_map.feasible);
    // Rectangles' outer contours are their corner pixel centres: the same polygons exactly.
    CHECK(on_map.length == doctest::Approx(optimum_of(problem, blocks)).epsilon(1e-12));
    const OptimalPath safe = map_shortest_path(problem);  // the default margin
    REQUIRE(safe.feasible);
    CHECK(evaluator.collision_free(safe.points, ws));
    CHECK(safe.length >= on_map.length);
    CHECK(safe.length <= on_map.length + 1.0);

    // A segment start is refused; a closed map is infeasible, not an error.
    Problem segment_start = problem;
    segment_start.start = Segment{Vec2(50, 199), Vec2(150, 199)};
    CHECK_THROWS_AS((void)map_shortest_path(segment_start), InvalidArgument);
    CHECK_THROWS_AS((void)map_shortest_path(problem, -100.0), InvalidArgument);
    const Problem closed = problem_on(map_with(200, 200, {{0, 95, 200, 105}}), 20.0);
    CHECK_FALSE(map_shortest_path(closed).feasible);
}

TEST_CASE("map_shortest_path finds its way out of an obstacle that encloses the start") {
    // Walls 8 px thick all round (one obstacle around the free space, as a ROS map's arena
    // is) and a block; the same walls with their corners cut away enclose nothing, and the
    // corners lie far from the way round the block, so the two optima are the same path.
    const std::vector<Rect> block{{60, 95, 140, 110}};
    std::vector<Rect> framed = block, bars = block;
    for (const Rect& r : {Rect{0, 0, 200, 8}, Rect{0, 192, 200, 200}, Rect{0, 0, 8, 200},
                          Rect{192, 0, 200, 200}}) {
        framed.push_back(r);
    }
    for (const Rect& r : {Rect{20, 0, 180, 8}, Rect{20, 192, 180, 200}, Rect{0, 20, 8, 180},
                          Rect{192, 20, 200, 180}}) {
        bars.push_back(r);
    }
    const auto problem = [](const std::vector<Rect>& rects) {
        return Problem{map_with(200, 200, rects), Segment{Vec2(100, 170), Vec2(100, 170)},
                       Segment{Vec2(30, 30), Vec2(170, 30)}, 20.0};
    };
    const OptimalPath open = map_shortest_path(problem(bars));
    const OptimalPath closed = map_shortest_path(problem(framed));
    REQUIRE(open.feasible);
    REQUIRE(closed.feasible);
    CHECK(closed.length == doctest::Approx(open.length).epsilon(1e-9));
    const Problem inside = problem(framed);
    const FitnessEvaluator evaluator(inside.map, inside.safety_width);
    FitnessWorkspace ws;
    CHECK(evaluator.collision_free(closed.points, ws));

    // A ring inside the frame around the start, with no way out: still infeasible.
    std::vector<Rect> ringed = framed;
    for (const Rect& r : {Rect{70, 140, 130, 146}, Rect{70, 186, 130, 192},
                          Rect{70, 140, 76, 192}, Rect{124, 140, 130, 192}}) {
        ringed.push_back(r);
    }
    CHECK_FALSE(map_shortest_path(problem(ringed)).feasible);
}

TEST_CASE("no corridor path or refined plan beats the map's own optimum") {
    Rng rng{11};
    for (int field = 0; field < 20; ++field) {
        const std::vector<Rect> blocks = random_blocks(rng, 6, 3, 60, 12);
        const PlanningContext context(problem_on(map_with(200, 200, blocks), 16.0));
        const OptimalPath bound = map_shortest_path(context.problem(), 0.0);
        PlannerConfig config;
        config.record_history = false;
        config.corridor_seed = true;
        config.refine = true;
        config.particles = 1;
        config.iterations = 0;
        config.max_restarts = 0;
        const PlanResult r = plan(context, config, Method::HPso, 1);
        CAPTURE(field);
        CHECK(r.best.collision_free == bound.feasible);
        if (!bound.feasible) continue;
        FitnessWorkspace ws;
        CHECK(context.evaluator().collision_free(map_shortest_path(context.problem()).points, ws));
        CHECK(r.best.length >= bound.length - 0.05);  // the discs dip between pixel centres
        CHECK(length_of(r.corridor_path) >= bound.length - 0.05);
        CHECK(r.best.length <= 1.02 * bound.length);
    }
}
