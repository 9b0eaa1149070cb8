#include <doctest/doctest.h>

#include <cmath>

#include "helpers.hpp"
#include "hpso/fitness.hpp"

using namespace hpso;
using hpso::test::map_with;
using hpso::test::Rng;

namespace {

PathPoints path_of(std::initializer_list<std::pair<double, double>> points) {
    PathPoints p(static_cast<Eigen::Index>(points.size()), 2);
    Eigen::Index i = 0;
    for (const auto& [x, y] : points) p.row(i++) << x, y;
    return p;
}

// `count` rectangles of 1 to `largest` pixels a side at random corners of an h x w map
// (cut at its edge), drawn corner first.
std::vector<hpso::test::Rect> random_rects(Rng& rng, int h, int w, int count, int largest) {
    std::vector<hpso::test::Rect> rects;
    for (int k = 0; k < count; ++k) {
        const int x0 = static_cast<int>(rng.uniform() * w);
        const int y0 = static_cast<int>(rng.uniform() * h);
        rects.push_back({x0, y0, std::min(w, x0 + 1 + static_cast<int>(rng.uniform() * largest)),
                         std::min(h, y0 + 1 + static_cast<int>(rng.uniform() * largest))});
    }
    return rects;
}

// Brute force over every pixel: the reference the fast scan must match.
double brute_force_touch(const ObstacleMap& map, const PathPoints& path, double w) {
    const double r2 = 0.25 * w * w;
    double touch = 0.0;
    for (int y = 0; y < map.height(); ++y) {
        for (int x = 0; x < map.width(); ++x) {
            const Vec2 q(x, y);
            bool in_region = false;
            for (Eigen::Index j = 0; j + 1 < path.rows(); ++j) {
                const Vec2 p0 = path.row(j).transpose(), d = path.row(j + 1).transpose() - p0;
                const double len2 = d.squaredNorm();
                const double t = len2 > 0 ? std::clamp((q - p0).dot(d) / len2, 0.0, 1.0) : 0.0;
                in_region = in_region || (q - p0 - t * d).squaredNorm() <= r2;
            }
            bool vertex = false;
            for (Eigen::Index i = 0; i < path.rows(); ++i) {
                vertex = vertex || (std::floor(path(i, 0) + 0.5) == x &&
                                    std::floor(path(i, 1) + 0.5) == y);
            }
            if (map.occupied(x, y) && (in_region || vertex)) touch += vertex ? 1000.0 : 1.0;
        }
    }
    return touch;
}

// The map of `rects` (height x width) framed by `frame` pixels of obstacle on every side, in
// the framed pixels: what the brute force counts on when the map's edge is an obstacle.
ObstacleMap framed_reference(int height, int width, const std::vector<hpso::test::Rect>& rects,
                             int frame) {
    std::vector<hpso::test::Rect> framed;
    for (const auto& r : rects) framed.push_back({r.x0 + frame, r.y0 + frame, r.x1 + frame, r.y1 + frame});
    if (frame > 0) {
        framed.push_back({0, 0, width + 2 * frame, frame});
        framed.push_back({0, frame + height, width + 2 * frame, height + 2 * frame});
        framed.push_back({0, 0, frame, height + 2 * frame});
        framed.push_back({frame + width, 0, width + 2 * frame, height + 2 * frame});
    }
    return map_with(height + 2 * frame, width + 2 * frame, framed);
}

}  // namespace

TEST_CASE("a clear straight path: T = 0 and eq. 17's clear branch") {
    const ObstacleMap map = map_with(100, 100, {{70, 0, 80, 100}});
    const FitnessEvaluator eval(map, 10.0);
    const PathPoints path = path_of({{20, 99}, {20, 50}, {20, 0}});
    const FitnessResult r = eval.evaluate(path);
    CHECK(r.collision_free);
    CHECK(r.touch == 0.0);
    CHECK(r.length == doctest::Approx(99.0));
    const double sigma = 800.0 * 2 / 3.0;
    CHECK(r.fitness == doctest::Approx(400.0 + 100.0 * std::exp(-99.0 * 99.0 / (2 * sigma * sigma))));
}

TEST_CASE("safety region counts each obstacle pixel once") {
    // Wall columns 70..79. A vertical path at x = 66 with w = 10 reaches x <= 71: columns
    // 70 and 71 of the 100 rows... of rows 0..99 within the path's rows 0..99.
    const ObstacleMap map = map_with(100, 100, {{70, 0, 80, 100}});
    const FitnessEvaluator eval(map, 10.0);
    const PathPoints path = path_of({{66, 99}, {66, 60}, {66, 60}, {66, 0}});
    const FitnessResult r = eval.evaluate(path);
    CHECK(r.touch == 200.0);
    CHECK_FALSE(r.collision_free);
    const double sigma = 800.0 * 3 / 3.0;
    CHECK(r.fitness == doctest::Approx(100.0 * std::exp(-200.0 * 200.0 / (2 * sigma * sigma))));
}

TEST_CASE("a vertex on an obstacle pixel weighs 1000 instead of 1") {
    const ObstacleMap map = map_with(50, 50, {{24, 24, 27, 27}});
    const FitnessEvaluator eval(map, 0.0);  // the region is the centre line only
    const FitnessResult r = eval.evaluate(path_of({{10, 49}, {25.2, 24.9}, {40, 0}}));
    CHECK(r.touch == doctest::Approx(brute_force_touch(map, path_of({{10, 49}, {25.2, 24.9}, {40, 0}}), 0.0)));
    CHECK(r.touch >= 1000.0);
}

TEST_CASE("matches the brute force on seeded random maps and paths") {
    Rng rng{12345};
    int checked = 0;
    for (int m = 0; m < 30; ++m) {
        const int h = 20 + static_cast<int>(rng.uniform() * 60);
        const int w = 20 + static_cast<int>(rng.uniform() * 60);
        std::vector<hpso::test::Rect> rects = random_rects(rng, h, w, 6, 12);
        const ObstacleMap map = map_with(h, w, rects);
        for (int p = 0; p < 10; ++p) {
            const double width = rng.uniform() * 12.0;
            const FitnessEvaluator eval(map, width);
            const int n = 2 + static_cast<int>(rng.uniform() * 7);
            PathPoints path(n, 2);
            for (int i = 0; i < n; ++i) path.row(i) << rng.uniform() * (w - 1), rng.uniform() * (h - 1);
            const FitnessResult r = eval.evaluate(path);
            CHECK(r.touch == brute_force_touch(map, path, width));
            ++checked;
        }
    }
    CHECK(checked == 300);
}

TEST_CASE("batch results equal single results on any thread count") {
    const ObstacleMap map = map_with(80, 80, {{10, 10, 30, 14}, {40, 50, 44, 79}});
    const FitnessEvaluator eval(map, 8.0);
    Rng rng{7};
    const int count = 200, n = 5;
    std::vector<double> paths(static_cast<std::size_t>(count * n * 2));
    for (double& v : paths) v = rng.uniform() * 79.0;
    const auto one = eval.evaluate_batch(paths.data(), count, n, 1);
    const auto two = eval.evaluate_batch(paths.data(), count, n, 2);
    for (int k = 0; k < count; ++k) {
        const Eigen::Map<const PathPoints> path(paths.data() + k * n * 2, n, 2);
        const FitnessResult single = eval.evaluate(path);
        CHECK(one[static_cast<std::size_t>(k)].fitness == single.fitness);
        CHECK(two[static_cast<std::size_t>(k)].fitness == single.fitness);
    }
}

TEST_CASE("bad paths are rejected with the vertex named") {
    const ObstacleMap map = map_with(10, 10, {});
    const FitnessEvaluator eval(map, 2.0);
    CHECK_THROWS_AS((void)eval.evaluate(path_of({{1, 1}})), InvalidArgument);
    CHECK_THROWS_WITH_AS((void)eval.evaluate(path_of({{1, 1}, {10.5, 3}})),
                         doctest::Contains("vertex 1"), InvalidArgument);
    CHECK_THROWS_WITH_AS((void)eval.evaluate(path_of({{NAN, 1}, {1, 3}})),
                         doctest::Contains("vertex 0"), InvalidArgument);
    CHECK_THROWS_AS(FitnessEvaluator(map, -1.0), InvalidArgument);
}

TEST_CASE("fitness config keeps eq. 17's ordering: touching never outscores K_Bias") {
    FitnessConfig c;
    c.k_touch = 500.0;  // above k_bias = 400
    CHECK_THROWS_WITH_AS(c.validate(), doctest::Contains("k_touch"), InvalidArgument);
    c = FitnessConfig{};
    c.vertex_weight = 0.5;
    CHECK_THROWS_WITH_AS(c.validate(), doctest::Contains("vertex_weight"), InvalidArgument);
    c.vertex_weight = 1.0;
    CHECK_NOTHROW(c.validate());
}

namespace {

// Brute force in the division-free form (exact for integer coordinates): the reference for
// the zero and denormal widths, where the form above rounds pixel centres off the path.
double exact_touch(const ObstacleMap& map, const PathPoints& path, double w) {
    const double r2 = 0.25 * w * w;
    double touch = 0.0;
    for (int y = 0; y < map.height(); ++y) {
        for (int x = 0; x < map.width(); ++x) {
            bool in_region = false;
            for (Eigen::Index j = 0; j + 1 < path.rows(); ++j) {
                const double ex = x - path(j, 0), ey = y - path(j, 1);
                const double dx = path(j + 1, 0) - path(j, 0), dy = path(j + 1, 1) - path(j, 1);
                const double dot = ex * dx + ey * dy, len2 = dx * dx + dy * dy;
                const double c = ex * dy - ey * dx;
                in_region = in_region ||
                            (dot <= 0.0   ? ex * ex + ey * ey <= r2
                             : dot >= len2 ? (ex - dx) * (ex - dx) + (ey - dy) * (ey - dy) <= r2
                                           : c * c <= r2 * len2);
            }
            bool vertex = false;
            for (Eigen::Index i = 0; i < path.rows(); ++i) {
                vertex = vertex || (pixel_round(path(i, 0)) == x && pixel_round(path(i, 1)) == y);
            }
            if (map.occupied(x, y) && (in_region || vertex)) touch += vertex ? 1000.0 : 1.0;
        }
    }
    return touch;
}

}  // namespace

TEST_CASE("a huge safety width covers the whole map instead of wrapping around") {
    const ObstacleMap map = map_with(40, 30, {{0, 20, 30, 21}});  // a full-width wall
    const PathPoints through = path_of({{15.0, 39.0}, {15.0, 0.0}});
    for (const double w : {4.2e9, 4.4e9, 1e12, 1e200, 1.7e308}) {
        const FitnessEvaluator eval(map, w);
        CHECK(eval.evaluate(through).touch == 30.0);
        FitnessWorkspace ws;
        CHECK_FALSE(eval.collision_free(through, ws));
        // Thresholds that leave room for some of the wall's pixels: the count's lower-bound
        // boxes (their bounds clamped to the map before the casts) give the same verdicts.
        const double fitness = eval.evaluate(through).fitness;
        for (int k = 0; k <= 64; ++k) {
            const double threshold = fitness * (0.5 + k / 64.0);
            CHECK(eval.evaluate_if_above(through, threshold, ws).has_value() ==
                  (fitness > threshold));
        }
    }
}

TEST_CASE("at width 0 or denormal, a pixel centre on the path is in the region") {
    const PathPoints diagonal = path_of({{0.0, 30.0}, {30.0, 0.0}});
    for (int k = 1; k < 30; ++k) {
        const ObstacleMap map = map_with(35, 37, {{k, 30 - k, k + 1, 31 - k}});
        for (const double w : {0.0, 5e-324, 1e-310}) {
            const FitnessEvaluator eval(map, w);
            CHECK(eval.evaluate(diagonal).touch == 1.0);
            FitnessWorkspace ws;
            CHECK_FALSE(eval.collision_free(diagonal, ws));
        }
    }
}

TEST_CASE("integer paths at widths 0, denormal and quarter pixels match the exact count") {
    Rng rng{2026};
    for (int m = 0; m < 200; ++m) {
        const int h = 3 + static_cast<int>(rng.uniform() * 25);
        const int w = 3 + static_cast<int>(rng.uniform() * 25);
        std::vector<hpso::test::Rect> pixels;
        for (int k = 0; k < h * w / 4; ++k) {
            const int x = static_cast<int>(rng.uniform() * w), y = static_cast<int>(rng.uniform() * h);
            pixels.push_back({x, y, x + 1, y + 1});
        }
        const ObstacleMap map = map_with(h, w, pixels);
        const double choice = rng.uniform();
        const double width = choice < 0.3   ? 0.0
                             : choice < 0.5 ? 5e-324
                                            : std::floor(rng.uniform() * 24.0) / 4.0;
        const FitnessEvaluator eval(map, width);
        const int n = 2 + static_cast<int>(rng.uniform() * 7);
        PathPoints path(n, 2);
        for (int i = 0; i < n; ++i) {
            path.row(i) << std::floor(rng.uniform() * w), std::floor(rng.uniform() * h);
        }
        CHECK(eval.evaluate(path).touch == exact_touch(map, path, width));
    }
}

TEST_CASE("long sloped segments in every octant match the brute force, spans ending on pixel centres included") {
    // Segments longer than the safety width, so that most rows lie beyond both end discs
    // and take the span's slabs-only path, on maps dense with obstacle pixels so that every
    // row is counted: random ends against the brute force, and integer ends of length 40
    // along (3, 4) or (4, 3) with widths in quarter pixels against the exact count (there
    // the strip's edge, r |d| / |dy| from the segment's trace on a row, is a multiple of
    // 1/32 and passes through pixel centres on many rows).
    Rng rng{4242};
    for (int m = 0; m < 8; ++m) {
        const int h = 48, w = 52;
        std::vector<hpso::test::Rect> pixels;
        for (int k = 0; k < h * w / 3; ++k) {
            const int x = static_cast<int>(rng.uniform() * w), y = static_cast<int>(rng.uniform() * h);
            pixels.push_back({x, y, x + 1, y + 1});
        }
        const ObstacleMap map = map_with(h, w, pixels);
        for (int octant = 0; octant < 8; ++octant) {
            const double angle = (octant + 0.05 + 0.9 * rng.uniform()) * (std::acos(-1.0) / 4.0);
            const double length = 25.0 + rng.uniform() * 15.0;
            const double cx = 0.5 * (w - 1), cy = 0.5 * (h - 1);
            const double half_x = 0.5 * length * std::cos(angle), half_y = 0.5 * length * std::sin(angle);
            const PathPoints random_ends = path_of({{cx - half_x, cy - half_y}, {cx + half_x, cy + half_y}});
            const double random_width = rng.uniform() * 12.0;
            CHECK(FitnessEvaluator(map, random_width).evaluate(random_ends).touch ==
                  brute_force_touch(map, random_ends, random_width));
            const double dx = (octant % 4 == 0 || octant % 4 == 3 ? 32.0 : 24.0) * (octant < 2 || octant > 5 ? 1 : -1);
            const double dy = (octant % 4 == 0 || octant % 4 == 3 ? 24.0 : 32.0) * (octant < 4 ? 1 : -1);
            const double x0 = std::floor(cx - 0.5 * dx), y0 = std::floor(cy - 0.5 * dy);
            const PathPoints integer_ends = path_of({{x0, y0}, {x0 + dx, y0 + dy}});
            const double quarter_width = std::floor(1.0 + rng.uniform() * 40.0) / 4.0;
            CHECK(FitnessEvaluator(map, quarter_width).evaluate(integer_ends).touch ==
                  exact_touch(map, integer_ends, quarter_width));
        }
    }
}

TEST_CASE("many vertices on obstacle pixels, shared pixels counted once, match the brute force") {
    Rng rng{99};
    for (int m = 0; m < 40; ++m) {
        const ObstacleMap map = map_with(30, 40, {{5, 5, 35, 25}});
        const double width = m % 2 == 0 ? rng.uniform() * 1.4 : rng.uniform() * 10.0;
        const FitnessEvaluator eval(map, width);
        const int n = 50 + static_cast<int>(rng.uniform() * 200);
        PathPoints path(n, 2);
        for (int i = 0; i < n; ++i) {
            // clustered, so that vertices share pixels
            path.row(i) << 5.0 + std::floor(rng.uniform() * 8.0) + 0.3 * rng.uniform(),
                5.0 + std::floor(rng.uniform() * 8.0) + 0.3 * rng.uniform();
        }
        CHECK(eval.evaluate(path).touch == brute_force_touch(map, path, width));
    }
}

TEST_CASE("evaluate_if_above and collision_free agree with evaluate at every threshold") {
    // Paths of few obstacles and short paths: the length bound, the touch bound and the
    // counts that stop early all decide some of these.
    Rng rng{777};
    int decided = 0, scored = 0;
    FitnessWorkspace ws;
    for (int m = 0; m < 20; ++m) {
        const int h = 40 + static_cast<int>(rng.uniform() * 60);
        const int w = 40 + static_cast<int>(rng.uniform() * 60);
        std::vector<hpso::test::Rect> rects = random_rects(rng, h, w, 3, 10);
        const ObstacleMap map = map_with(h, w, rects);
        const FitnessEvaluator eval(map, 1.0 + rng.uniform() * 8.0);
        std::vector<FitnessResult> exact;
        std::vector<PathPoints> paths;
        for (int p = 0; p < 12; ++p) {
            PathPoints path(4, 2);
            for (int i = 0; i < 4; ++i) path.row(i) << rng.uniform() * (w - 1), rng.uniform() * (h - 1);
            paths.push_back(path);
            exact.push_back(eval.evaluate(path));
        }
        // Thresholds: every path's own fitness (just below, at, just above), and -1.
        std::vector<double> thresholds{-1.0};
        for (const FitnessResult& r : exact) {
            for (const double t : {r.fitness - 1e-9, r.fitness, r.fitness + 1e-9}) thresholds.push_back(t);
        }
        for (std::size_t p = 0; p < paths.size(); ++p) {
            CHECK(eval.collision_free(paths[p], ws) == exact[p].collision_free);
            for (const double t : thresholds) {
                const auto lazy = eval.evaluate_if_above(paths[p], eval.threshold(t, 4), ws);
                const auto unchecked = eval.evaluate_if_above_unchecked(paths[p], eval.threshold(t, 4), ws);
                CAPTURE(m);
                CAPTURE(p);
                CAPTURE(t);
                REQUIRE(lazy.has_value() == (exact[p].fitness > t));
                REQUIRE(unchecked.has_value() == lazy.has_value());
                if (lazy) {
                    CHECK(lazy->fitness == exact[p].fitness);
                    CHECK(lazy->touch == exact[p].touch);
                    CHECK(unchecked->fitness == exact[p].fitness);
                    CHECK(unchecked->touch == exact[p].touch);
                    ++scored;
                } else {
                    ++decided;
                }
            }
        }
    }
    CHECK(scored > 100);
    CHECK(decided > 100);
}

TEST_CASE("with the edge an obstacle T counts the pixels beyond the edge as a brute force does") {
    // The brute force on the map framed by obstacles, path shifted by the frame: the same T.
    Rng rng{99};
    for (int trial = 0; trial < 40; ++trial) {
        const int h = 30 + static_cast<int>(rng.uniform() * 20), w = 30 + static_cast<int>(rng.uniform() * 20);
        const double safety = 1.0 + rng.uniform() * 12.0;
        const int frame = static_cast<int>(std::ceil(safety / 2.0)) + 1;
        const ObstacleMap map = map_with(h, w, {{w / 3, h / 3, w / 3 + 4, h / 3 + 3}}, MapEdge::Obstacle);
        std::vector<hpso::test::Rect> rects = {{frame + w / 3, frame + h / 3, frame + w / 3 + 4, frame + h / 3 + 3},
                                   {0, 0, w + 2 * frame, frame},
                                   {0, frame + h, w + 2 * frame, h + 2 * frame},
                                   {0, 0, frame, h + 2 * frame},
                                   {frame + w, 0, w + 2 * frame, h + 2 * frame}};
        const ObstacleMap reference = map_with(h + 2 * frame, w + 2 * frame, rects);
        PathPoints path(4, 2);
        for (int i = 0; i < 4; ++i) {
            path(i, 0) = rng.uniform() * (w - 1);
            path(i, 1) = rng.uniform() * (h - 1);
        }
        const PathPoints shifted = path.array() + frame;
        const FitnessEvaluator eval(map, safety);
        CHECK(eval.evaluate(path).touch == brute_force_touch(reference, shifted, safety));
    }
    // A path along the middle of an empty map is clear; one within w / 2 of the edge is not.
    const ObstacleMap empty = map_with(40, 40, {}, MapEdge::Obstacle);
    const FitnessEvaluator eval(empty, 10.0);
    CHECK(eval.evaluate(path_of({{20, 39}, {20, 0}})).touch > 0.0);
    CHECK(eval.evaluate(path_of({{20, 34}, {20, 5}})).collision_free);
    CHECK_FALSE(eval.evaluate(path_of({{20, 34}, {3, 5}})).collision_free);
    CHECK(FitnessEvaluator(empty.with_edge(MapEdge::Free), 10.0)
              .evaluate(path_of({{20, 39}, {20, 0}}))
              .collision_free);
}

TEST_CASE("paths grazing a wall or the edge at sub-pixel margins match the brute force") {
    // Beside an obstacle the clear stretches are certified by boxes of pixels rather than by
    // single distance lookups; the count must stay exact at every margin around w / 2.
    const int h = 70, w = 60;
    const std::vector<hpso::test::Rect> wall = {{30, 20, 34, 50}};
    const ObstacleMap map = map_with(h, w, wall);
    const ObstacleMap edged = map_with(h, w, wall, MapEdge::Obstacle);
    const int frame = 8;
    const std::vector<hpso::test::Rect> framed_rects = {
        {frame + 30, frame + 20, frame + 34, frame + 50}, {0, 0, w + 2 * frame, frame},
        {0, frame + h, w + 2 * frame, h + 2 * frame},     {0, 0, frame, h + 2 * frame},
        {frame + w, 0, w + 2 * frame, h + 2 * frame}};
    const ObstacleMap reference = map_with(h + 2 * frame, w + 2 * frame, framed_rects);
    int touching = 0, clear = 0;
    for (const double safety : {6.0, 9.5, 10.0}) {
        const FitnessEvaluator free_edge(map, safety), obstacle_edge(edged, safety);
        const double r = safety / 2.0;
        for (double margin = -1.0; margin <= 2.0; margin += 0.125) {
            for (const double tilt : {0.0, 0.3, -1.7}) {
                // Along the wall's left side (pixel centres at x = 30) and along the map's
                // left edge (the ring beyond it at x = -1).
                const double beside_wall = 30.0 - r - margin, beside_edge = r - 1.0 + margin;
                for (const double x : {beside_wall, beside_edge}) {
                    if (x < 0.0 || x + tilt < 0.0) continue;
                    const PathPoints path = path_of({{x, 65.0}, {x + tilt, 35.0}, {x, 5.0}});
                    const double free_touch = free_edge.evaluate(path).touch;
                    CHECK(free_touch == brute_force_touch(map, path, safety));
                    const PathPoints shifted = path.array() + frame;
                    const double edge_touch = obstacle_edge.evaluate(path).touch;
                    CHECK(edge_touch == brute_force_touch(reference, shifted, safety));
                    (edge_touch > 0.0 ? touching : clear) += 1;
                }
            }
        }
    }
    CHECK(touching > 50);
    CHECK(clear > 50);
}

TEST_CASE("wide safety regions on both edge rules: counts, lazy scores and verdicts match the brute force") {
    // Safety widths up to 48 px on maps of thin walls and specks, paths of 8 vertices that
    // cross walls inside their segments or pass them at small margins, the edge an obstacle
    // (the brute force on the framed map) and free: the one-byte free reach, the 16-bit box
    // certificates and the scan for a sure touch must leave T and every verdict exact.
    Rng rng{4242};
    int touching = 0, clear = 0;
    FitnessWorkspace ws;
    for (int m = 0; m < 24; ++m) {
        const int h = 60 + static_cast<int>(rng.uniform() * 70);
        const int w = 60 + static_cast<int>(rng.uniform() * 70);
        std::vector<hpso::test::Rect> rects;
        for (int k = 0; k < 4; ++k) {
            const int x0 = static_cast<int>(rng.uniform() * w), y0 = static_cast<int>(rng.uniform() * h);
            const bool tall = rng.uniform() < 0.5;
            const int long_side = 1 + static_cast<int>(rng.uniform() * 40);
            const int short_side = 1 + static_cast<int>(rng.uniform() * 3);
            rects.push_back({x0, y0, std::min(w, x0 + (tall ? short_side : long_side)),
                             std::min(h, y0 + (tall ? long_side : short_side))});
        }
        const double safety = m < 4 ? 0.5 + rng.uniform() * 2.0 : 2.0 + rng.uniform() * 46.0;
        const MapEdge edge = m % 2 == 0 ? MapEdge::Obstacle : MapEdge::Free;
        const ObstacleMap map = map_with(h, w, rects, edge);
        const int frame = edge == MapEdge::Obstacle ? static_cast<int>(std::ceil(safety / 2.0)) + 1 : 0;
        const ObstacleMap reference = framed_reference(h, w, rects, frame);
        const FitnessEvaluator eval(map, safety);
        for (int p = 0; p < 10; ++p) {
            PathPoints path(8, 2);
            for (int i = 0; i < 8; ++i) path.row(i) << rng.uniform() * (w - 1), rng.uniform() * (h - 1);
            if (p % 3 == 0) {  // along a wall's side at a margin near w / 2
                const auto& r = rects[static_cast<std::size_t>(p) % rects.size()];
                const double x = std::clamp(r.x0 - safety / 2.0 + (rng.uniform() - 0.5) * 3.0, 0.0, w - 1.5);
                for (int i = 0; i < 8; ++i) path.row(i) << x + (i % 2) * rng.uniform() * 0.5, (h - 1) * i / 7.0;
            }
            const PathPoints shifted = path.array() + frame;
            const double expected = brute_force_touch(reference, shifted, safety);
            CAPTURE(m);
            CAPTURE(p);
            CAPTURE(safety);
            const FitnessResult exact = eval.evaluate(path, ws);
            REQUIRE(exact.touch == expected);
            CHECK(eval.collision_free(path, ws) == (expected == 0.0));
            (expected > 0.0 ? touching : clear) += 1;
            for (const double t : {-1.0, exact.fitness - 1e-9, exact.fitness, 100.0 * std::exp(-0.5), 400.0}) {
                const auto lazy = eval.evaluate_if_above(path, eval.threshold(t, 8), ws);
                const auto unchecked = eval.evaluate_if_above_unchecked(path, eval.threshold(t, 8), ws);
                REQUIRE(lazy.has_value() == (exact.fitness > t));
                REQUIRE(unchecked.has_value() == lazy.has_value());
                if (lazy) CHECK(lazy->touch == expected);
                if (unchecked) CHECK(unchecked->touch == expected);
            }
        }
    }
    CHECK(touching > 60);
    CHECK(clear > 20);
}

TEST_CASE("the count up to a limit passes the limit exactly when the full count does") {
    // Blocky maps and paths of every direction (axis-parallel, diagonal, short, long) at
    // safety widths from 2 to 60 px: a count that stops early (below the limit's rows or at
    // the boxes inside the region) must never claim more than the region holds.
    Rng rng{4242};
    int stopped = 0, counted = 0;
    FitnessWorkspace ws;
    for (int m = 0; m < 16; ++m) {
        const int h = 60 + static_cast<int>(rng.uniform() * 80);
        const int w = 60 + static_cast<int>(rng.uniform() * 80);
        std::vector<hpso::test::Rect> rects = random_rects(rng, h, w, 5, 30);
        const MapEdge edge = m % 2 == 0 ? MapEdge::Obstacle : MapEdge::Free;
        const ObstacleMap map = map_with(h, w, rects, edge);
        const FitnessEvaluator eval(map, 2.0 + rng.uniform() * 58.0);
        for (int p = 0; p < 12; ++p) {
            const int n = 2 + p % 7;
            PathPoints path(n, 2);
            for (int i = 0; i < n; ++i) path.row(i) << rng.uniform() * (w - 1), rng.uniform() * (h - 1);
            if (p % 4 == 1) {  // axis-parallel segments
                for (int i = 1; i < n; ++i) path(i, i % 2) = path(i - 1, i % 2);
            } else if (p % 4 == 2) {  // diagonal ones, kept in the map
                for (int i = 1; i < n; ++i) {
                    const double px = path(i - 1, 0), py = path(i - 1, 1);
                    const double step = std::clamp((rng.uniform() - 0.5) * 40.0, std::max(-px, -py),
                                                   std::min(w - 1.0 - px, h - 1.0 - py));
                    path.row(i) << std::clamp(px + step, 0.0, w - 1.0), std::clamp(py + step, 0.0, h - 1.0);
                }
            }
            // Thresholds at the fitness of touches about the path's own: the count's limit
            // then falls just above, at and below the path's obstacle pixels.
            const FitnessResult exact = eval.evaluate(path, ws);
            const double sigma = eval.config().sigma(n);
            CAPTURE(m);
            CAPTURE(p);
            for (const double touch : {exact.touch + 2.0, exact.touch + 0.5, exact.touch,
                                       exact.touch - 0.5, exact.touch / 2.0, 1.0}) {
                if (!(touch >= 1.0)) continue;
                CAPTURE(touch);
                const double t = eval.config().k_touch * std::exp(-touch * touch / (2.0 * sigma * sigma));
                const auto lazy = eval.evaluate_if_above_unchecked(path, eval.threshold(t, n), ws);
                REQUIRE(lazy.has_value() == (exact.fitness > t));
                if (lazy) REQUIRE(lazy->touch == exact.touch);
                (lazy ? counted : stopped) += 1;
            }
        }
    }
    CHECK(stopped > 150);
    CHECK(counted > 150);
}

TEST_CASE("a map whose uncertified pixels pass 2^16: the 16-bit box sums still certify exactly") {
    // The box certificates' summed-area table wraps modulo 2^16 on this map (most of its
    // 360 x 300 pixels, framed, lie within w / 2 of an obstacle or the edge); paths through the
    // gaps between the blocks and across them must still be counted as the brute force does.
    const int h = 300, w = 360;
    std::vector<hpso::test::Rect> blocks;
    for (int by = 0; by < 3; ++by) {
        for (int bx = 0; bx < 4; ++bx) {
            blocks.push_back({20 + 90 * bx, 25 + 95 * by, 55 + 90 * bx, 60 + 95 * by});
        }
    }
    const double safety = 40.0;
    const int frame = static_cast<int>(std::ceil(safety / 2.0)) + 1;
    const ObstacleMap map = map_with(h, w, blocks, MapEdge::Obstacle);
    const ObstacleMap reference = framed_reference(h, w, blocks, frame);
    const FitnessEvaluator eval(map, safety);
    FitnessWorkspace ws;
    Rng rng{65536};
    int clear = 0, touching = 0;
    for (int p = 0; p < 8; ++p) {
        PathPoints path(8, 2);
        if (p < 3) {  // down a gap between two columns of blocks, wobbling by a few pixels
            const double x = 82.0 + 90.0 * p;
            for (int i = 0; i < 8; ++i) path.row(i) << x + (rng.uniform() - 0.5) * 6.0, 22.0 + 256.0 * i / 7.0;
        } else {
            for (int i = 0; i < 8; ++i) path.row(i) << rng.uniform() * (w - 1), rng.uniform() * (h - 1);
        }
        const double expected = brute_force_touch(reference, PathPoints(path.array() + frame), safety);
        CAPTURE(p);
        CHECK(eval.evaluate(path, ws).touch == expected);
        CHECK(eval.collision_free(path, ws) == (expected == 0.0));
        (expected == 0.0 ? clear : touching) += 1;
    }
    CHECK(clear >= 2);
    CHECK(touching >= 4);
}

TEST_CASE("8 rows holding exactly 2^16 obstacle pixels: the count's blocks of rows count them all") {
    // The count skips blocks of 8 rows whose box holds no obstacle pixel; here one block's
    // box holds 8 x 8192 = 2^16 of them, which a box sum modulo 2^16 would read as none.
    const int h = 8, w = 9000;
    const std::vector<hpso::test::Rect> wall = {{500, 0, 500 + 8192, h}};
    const ObstacleMap map = map_with(h, w, wall);
    const FitnessEvaluator eval(map, 10.0);
    FitnessWorkspace ws;
    const PathPoints path = path_of({{100.0, 3.5}, {8900.0, 3.5}});
    const double expected = brute_force_touch(map, path, 10.0);
    REQUIRE(expected == 65536.0);
    CHECK(eval.count_region_obstacles(path, ws) == 65536);
    CHECK(eval.evaluate(path, ws).touch == expected);
    CHECK_FALSE(eval.collision_free(path, ws));
}

TEST_CASE("a map 2^16 pixels wide or wider: row spans of 2^16 obstacle pixels are counted in full") {
    // A span of 2^16 obstacle pixels in one row, which a row prefix count modulo 2^16 would
    // read as none.
    const int h = 3, w = 70000;
    const std::vector<hpso::test::Rect> wall = {{1000, 1, 1000 + 65536, 2}};
    for (const MapEdge edge : {MapEdge::Free, MapEdge::Obstacle}) {
        CAPTURE(edge == MapEdge::Obstacle);
        const ObstacleMap map = map_with(h, w, wall, edge);
        const FitnessEvaluator eval(map, 1.0);
        FitnessWorkspace ws;
        const PathPoints path = path_of({{10.0, 1.0}, {69990.0, 1.0}});
        // r = 0.5 holds row 1 alone, and the frame (rows -1 and 3) lies beyond it.
        CHECK(eval.count_region_obstacles(path, ws) == 65536);
        CHECK(eval.evaluate(path, ws).touch == 65536.0);
    }
    const ObstacleMap map = map_with(h, w, wall);
    const PathPoints path = path_of({{10.0, 1.0}, {69990.0, 1.0}});
    CHECK(brute_force_touch(map, path, 1.0) == 65536.0);
}

TEST_CASE("folded, crossing and V-shaped paths, whose spans share rows, count as the brute "
          "force and settle limits about the count") {
    // Spans of several segments on one row: overlapping (a path folded back on itself),
    // crossing, or apart with a gap between them (the two arms of a V). The count adds each
    // span's pixels outside its row's hull and merges the rows when a gap appeared; both must
    // give the brute force's T, and a limit just below, at or above the count must be
    // settled as the full count settles it. Widths from below sqrt(2) to far wider than the
    // map, both edge rules, segments in every octant.
    Rng rng{16016};
    FitnessWorkspace ws;
    int lazy_calls = 0;
    for (int m = 0; m < 28; ++m) {
        const int h = 40 + static_cast<int>(rng.uniform() * 40);
        const int w = 40 + static_cast<int>(rng.uniform() * 40);
        std::vector<hpso::test::Rect> rects = random_rects(rng, h, w, 6, 14);
        const double widths[] = {0.5, 1.0, 1.3, 2.0, 3.7, 9.0, 17.5, 31.0, 160.0};
        const double safety = widths[m % 9];
        const bool framed = m % 2 == 0;
        const int frame = framed ? static_cast<int>(std::ceil(safety / 2.0)) + 1 : 0;
        const ObstacleMap map = map_with(h, w, rects, framed ? MapEdge::Obstacle : MapEdge::Free);
        const ObstacleMap reference = framed_reference(h, w, rects, frame);
        const FitnessEvaluator eval(map, safety);
        auto inside = [&](double x, double y) {
            return std::pair{std::clamp(x, 0.0, w - 1.0), std::clamp(y, 0.0, h - 1.0)};
        };
        for (int p = 0; p < 8; ++p) {
            std::vector<std::pair<double, double>> points;
            const double x0 = rng.uniform() * (w - 1), y0 = rng.uniform() * (h - 1);
            const double x1 = rng.uniform() * (w - 1), y1 = rng.uniform() * (h - 1);
            switch (p % 4) {
                case 0: {  // folded back along itself, a fraction of a pixel to a few pixels off
                    const double dx = (rng.uniform() - 0.5) * 6.0, dy = (rng.uniform() - 0.5) * 6.0;
                    points = {{x0, y0}, {x1, y1}, inside(x0 + dx, y0 + dy)};
                    break;
                }
                case 1:  // a V: two arms on the same rows, apart between them
                    points = {{x0, 0.0}, {0.5 * (x0 + x1), h - 1.0}, {x1, rng.uniform() * 3.0}};
                    break;
                case 2:  // a bow tie: crossing segments
                    points = {{x0, y0}, {x1, y1}, {x0, y1}, {x1, y0}, {x0, y0}};
                    break;
                default: {  // a walk of segments in every octant
                    points = {{x0, y0}};
                    for (int k = 0; k < 8; ++k) {
                        constexpr double kOctant = 3.14159265358979323846 / 4.0;
                        const double angle = (k + 0.5 + (rng.uniform() - 0.5) * 0.8) * kOctant;
                        const double length = 3.0 + rng.uniform() * 30.0;
                        const auto [px, py] = points.back();
                        points.push_back(
                            inside(px + length * std::cos(angle), py + length * std::sin(angle)));
                    }
                }
            }
            PathPoints path(static_cast<Eigen::Index>(points.size()), 2);
            for (std::size_t i = 0; i < points.size(); ++i) {
                path.row(static_cast<Eigen::Index>(i)) << points[i].first, points[i].second;
            }
            CAPTURE(m);
            CAPTURE(p);
            const FitnessResult exact = eval.evaluate(path, ws);
            const PathPoints shifted = path.array() + frame;
            REQUIRE(exact.touch == brute_force_touch(reference, shifted, safety));
            const int n = static_cast<int>(path.rows());
            const double sigma = eval.config().sigma(n);
            for (const double delta : {-2.5, -1.5, -1.0, -0.5, 0.0, 0.5, 1.5}) {
                const double touch = exact.touch + delta;
                if (!(touch >= 1.0)) continue;
                CAPTURE(touch);
                const double t =
                    eval.config().k_touch * std::exp(-touch * touch / (2.0 * sigma * sigma));
                const auto lazy = eval.evaluate_if_above_unchecked(path, eval.threshold(t, n), ws);
                REQUIRE(lazy.has_value() == (exact.fitness > t));
                if (lazy) REQUIRE(lazy->touch == exact.touch);
                ++lazy_calls;
            }
        }
    }
    CHECK(lazy_calls > 600);
}
