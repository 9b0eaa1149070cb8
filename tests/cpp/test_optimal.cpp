#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "hpso/field_spec.hpp"
#include "hpso/fitness.hpp"
#include "hpso/optimal.hpp"
#include "hpso/random.hpp"

using namespace hpso;

namespace {

using Polygons = std::vector<std::vector<Vec2>>;

constexpr double kPi = 3.14159265358979323846;
constexpr double kExact = 1e-7;  // pixels: what the analytic cases must match

std::vector<Vec2> box(double x0, double y0, double x1, double y1) {
    return {Vec2(x0, y0), Vec2(x1, y0), Vec2(x1, y1), Vec2(x0, y1)};
}

// The full-width finish line y = `y` of a 200 x 200 map.
Segment finish_line(double y) { return {Vec2(0, y), Vec2(199, y)}; }

double point_segment_distance(const Vec2& p, const Vec2& a, const Vec2& b) {
    const Vec2 d = b - a;
    const double len2 = d.squaredNorm();
    const double t = len2 > 0 ? std::clamp((p - a).dot(d) / len2, 0.0, 1.0) : 0.0;
    return (p - (a + t * d)).norm();
}

// Even-odd point in polygon, written independently of the library.
bool inside(const Vec2& p, const std::vector<Vec2>& polygon) {
    bool in = false;
    for (std::size_t i = 0, j = polygon.size() - 1; i < polygon.size(); j = i++) {
        const Vec2 &a = polygon[i], &b = polygon[j];
        if ((a.y() > p.y()) != (b.y() > p.y()) &&
            p.x() < a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y())) {
            in = !in;
        }
    }
    return in;
}

// Smallest distance from the polyline to the filled polygons, by dense sampling of the
// polyline (step 0.01 px): a brute-force reference, slightly optimistic by <= 0.005 px.
double clearance_of(const PathPoints& points, const Polygons& polygons) {
    double nearest = std::numeric_limits<double>::infinity();
    for (Eigen::Index k = 0; k + 1 < points.rows(); ++k) {
        const Vec2 a = points.row(k).transpose(), b = points.row(k + 1).transpose();
        const int steps = std::max(1, static_cast<int>(std::ceil((b - a).norm() / 0.01)));
        for (int s = 0; s <= steps; ++s) {
            const Vec2 p = a + (b - a) * (static_cast<double>(s) / steps);
            for (const auto& polygon : polygons) {
                if (inside(p, polygon)) return 0.0;
                for (std::size_t i = 0; i < polygon.size(); ++i) {
                    const Vec2& next = polygon[(i + 1) % polygon.size()];
                    nearest = std::min(nearest, point_segment_distance(p, polygon[i], next));
                }
            }
        }
    }
    return nearest;
}

double polyline_length(const PathPoints& points) {
    double length = 0.0;
    for (Eigen::Index k = 0; k + 1 < points.rows(); ++k) {
        length += (points.row(k + 1) - points.row(k)).norm();
    }
    return length;
}

Vec2 last(const PathPoints& points) { return points.row(points.rows() - 1).transpose(); }

// Length of the tangent from point p to the circle (c, r) plus the arc from its tangent
// point around to the direction at angle `exit_angle`, turning through increasing (`turn` = 1)
// or decreasing (-1) angles: the start of a wrap around one corner, by hand.
double tangent_then_arc(const Vec2& p, const Vec2& c, double r, double exit_angle, double turn) {
    const Vec2 w = p - c;
    const double tangent_angle = std::atan2(w.y(), w.x()) + turn * std::acos(r / w.norm());
    double arc = turn * (exit_angle - tangent_angle);
    while (arc < 0) arc += 2 * kPi;
    return std::sqrt(w.squaredNorm() - r * r) + r * arc;
}

}  // namespace

TEST_CASE("optimal: no obstacles, a perpendicular drop onto the finish") {
    const OptimalPath p = shortest_path({}, Vec2(50, 150), finish_line(20), 10.0, 200, 200);
    REQUIRE(p.feasible);
    CHECK(p.length == doctest::Approx(130.0).epsilon(1e-12));
    REQUIRE(p.points.rows() == 2);
    CHECK(p.points(0, 0) == 50.0);
    CHECK(p.points(0, 1) == 150.0);
    CHECK(last(p.points).isApprox(Vec2(50, 20)));
}

TEST_CASE("optimal: no obstacles, towards the finish endpoint when the foot misses it") {
    const OptimalPath p =
        shortest_path({}, Vec2(50, 150), Segment{Vec2(100, 20), Vec2(199, 20)}, 10.0, 200, 200);
    REQUIRE(p.feasible);
    CHECK(std::abs(p.length - std::hypot(50.0, 130.0)) < kExact);
    CHECK(last(p.points).isApprox(Vec2(100, 20)));
    // A point finish is reached straight, too; a start on the finish costs nothing.
    const OptimalPath to_point =
        shortest_path({}, Vec2(50, 150), Segment{Vec2(80, 30), Vec2(80, 30)}, 10.0, 200, 200);
    CHECK(std::abs(to_point.length - std::hypot(30.0, 120.0)) < kExact);
    const OptimalPath on_it = shortest_path({}, Vec2(50, 20), finish_line(20), 10.0, 200, 200);
    REQUIRE(on_it.feasible);
    CHECK(on_it.length < 1e-9);
    CHECK(on_it.points.rows() == 2);
}

TEST_CASE("optimal: a needle tip on the direct line, tangent then arc then drop") {
    // A thin spike pointing left, its tip (100, 100) on the line x = 100 from the start up.
    const Polygons needle = {{Vec2(100, 100), Vec2(160, 96), Vec2(160, 104)}};
    const double r = 10.0;
    const OptimalPath p = shortest_path(needle, Vec2(100, 180), finish_line(20), r, 200, 200);
    REQUIRE(p.feasible);
    // Tangent from 80 px below the tip, around its circle to (90, 100), then straight up.
    const double expected = std::sqrt(80.0 * 80.0 - r * r) + r * std::asin(r / 80.0) + 80.0;
    CHECK(std::abs(p.length - expected) < kExact);
    CHECK(last(p.points).isApprox(Vec2(90, 20)));
    CHECK(clearance_of(p.points, needle) >= r - 0.05 - 1e-9);

    // To a point finish mirrored above the tip: tangent, arc, tangent.
    const OptimalPath q =
        shortest_path(needle, Vec2(100, 180), Segment{Vec2(100, 20), Vec2(100, 20)}, r, 200, 200);
    REQUIRE(q.feasible);
    const double mirrored = 2.0 * std::sqrt(80.0 * 80.0 - r * r) + 2.0 * r * std::asin(r / 80.0);
    CHECK(std::abs(q.length - mirrored) < kExact);
    CHECK(last(q.points).isApprox(Vec2(100, 20)));
}

TEST_CASE("optimal: a slalom between two needles takes an inner bitangent") {
    // Needle A from the left edge, tip (100, 140); needle B from the right, tip (60, 80). From
    // (60, 190) the path passes A's tip on its right and B's tip on its left, then goes up.
    const Polygons needles = {{Vec2(-50, 136), Vec2(100, 140), Vec2(-50, 144)},
                              {Vec2(250, 76), Vec2(60, 80), Vec2(250, 84)}};
    const double r = 10.0;
    const Vec2 start(60, 190), a(100, 140), b(60, 80);
    const OptimalPath p = shortest_path(needles, start, finish_line(10), r, 200, 200);
    REQUIRE(p.feasible);
    // Directions (atan2 angles, y down) of the three straight pieces; the arcs turn between.
    const Vec2 sa = a - start, ab = b - a;
    const double first = std::atan2(sa.y(), sa.x()) + std::asin(r / sa.norm());
    const double across = std::atan2(ab.y(), ab.x()) - std::asin(2 * r / ab.norm());
    const double up = -kPi / 2;
    const double expected = std::sqrt(sa.squaredNorm() - r * r) + r * std::abs(across - first) +
                            std::sqrt(ab.squaredNorm() - 4 * r * r) + r * std::abs(up - across) +
                            (80.0 - 10.0);
    CHECK(std::abs(p.length - expected) < kExact);
    CHECK(last(p.points).isApprox(Vec2(50, 10)));
    CHECK(clearance_of(p.points, needles) >= r - 0.05 - 1e-9);
}

TEST_CASE("optimal: an arc blocked by a nearby obstacle is not taken") {
    // Around the needle tip (100, 100) between two close points the path would take an arc of
    // 47 degrees through (90, 100); a point obstacle at (81, 100) lies 9 px from that arc but
    // more than 10 px from both tangent segments, and the gap to the tip (19 px) is too narrow.
    const Polygons needle = {{Vec2(100, 100), Vec2(160, 96), Vec2(160, 104)}};
    Polygons both = needle;
    both.push_back({Vec2(81, 100), Vec2(81, 100), Vec2(81, 100)});
    const double r = 10.0;
    const Segment target{Vec2(100, 75), Vec2(100, 75)};
    const OptimalPath free = shortest_path(needle, Vec2(100, 125), target, r, 200, 200);
    REQUIRE(free.feasible);
    const double beta = std::acos(r / 25.0);
    CHECK(std::abs(free.length - (2 * std::sqrt(625 - r * r) + r * (kPi - 2 * beta))) < kExact);
    const OptimalPath p = shortest_path(both, Vec2(100, 125), target, r, 200, 200);
    REQUIRE(p.feasible);
    CHECK(p.length > free.length + 1.0);
    CHECK(clearance_of(p.points, both) >= r - 0.05 - 1e-9);
}

TEST_CASE("optimal: a wall straight above the start, wrapped at one corner") {
    const Polygons wall = {box(80, 95, 120, 105)};
    const double r = 10.0;
    const OptimalPath p = shortest_path(wall, Vec2(100, 180), finish_line(10), r, 200, 200);
    REQUIRE(p.feasible);
    // Around the lower left corner (80, 105) to (70, 105), then up the grown left edge and on
    // to the finish: by symmetry the right side is as long.
    const double expected =
        tangent_then_arc(Vec2(100, 180), Vec2(80, 105), r, kPi, 1.0) + (105.0 - 10.0);
    CHECK(std::abs(p.length - expected) < kExact);
    const double end_x = last(p.points).x();
    CHECK((std::abs(end_x - 70.0) < 1e-9 || std::abs(end_x - 130.0) < 1e-9));
    CHECK(clearance_of(p.points, wall) >= r - 0.05 - 1e-9);
    // The chords are a little shorter than the arcs, never longer.
    CHECK(polyline_length(p.points) <= p.length + 1e-9);
    CHECK(polyline_length(p.points) >= p.length - 0.1);
}

TEST_CASE("optimal: a collinear polygon is its segment, a point polygon its point") {
    const double r = 10.0;
    const Polygons stick = {{Vec2(80, 100), Vec2(120, 100), Vec2(100, 100)}};
    const OptimalPath p = shortest_path(stick, Vec2(100, 180), finish_line(20), r, 200, 200);
    REQUIRE(p.feasible);
    const double expected = tangent_then_arc(Vec2(100, 180), Vec2(80, 100), r, kPi, 1.0) + 80.0;
    CHECK(std::abs(p.length - expected) < kExact);

    const Polygons dot = {{Vec2(100, 100), Vec2(100, 100), Vec2(100, 100)}};
    const OptimalPath q =
        shortest_path(dot, Vec2(100, 180), Segment{Vec2(100, 20), Vec2(100, 20)}, r, 200, 200);
    REQUIRE(q.feasible);
    const double around = 2.0 * std::sqrt(80.0 * 80.0 - r * r) + 2.0 * r * std::asin(r / 80.0);
    CHECK(std::abs(q.length - around) < kExact);
}

TEST_CASE("optimal: a path may end where an obstacle's round corner cuts the finish") {
    // A block over the right part of the finish line y = 20; its grown corner at (100, 15)
    // crosses the line at e = (100 - sqrt(75), 20). From the lower right the path wraps that
    // corner and ends on e (a free end of the finish), not with a perpendicular drop.
    const Polygons block = {box(100, -10, 250, 15)};
    const double r = 10.0;
    const Vec2 start(199, 190), corner(100, 15);
    const OptimalPath p = shortest_path(block, start, finish_line(20), r, 200, 200);
    REQUIRE(p.feasible);
    const double expected = tangent_then_arc(start, corner, r, 5.0 * kPi / 6.0, 1.0);
    CHECK(std::abs(p.length - expected) < kExact);
    CHECK(last(p.points).isApprox(Vec2(100 - std::sqrt(75.0), 20), 1e-9));
}

TEST_CASE("optimal: a wall with a gap narrower than 2r is closed, a wider one open") {
    const double r = 10.0;
    const auto walls = [](double gap) {
        return Polygons{box(-50, 95, 90, 105), box(90 + gap, 95, 250, 105)};
    };
    const OptimalPath narrow =
        shortest_path(walls(19.9), Vec2(99.95, 180), finish_line(10), r, 200, 200);
    CHECK_FALSE(narrow.feasible);
    CHECK(narrow.length == std::numeric_limits<double>::infinity());
    CHECK(narrow.points.rows() == 0);

    const OptimalPath wide =
        shortest_path(walls(20.1), Vec2(100.05, 180), finish_line(10), r, 200, 200);
    REQUIRE(wide.feasible);
    CHECK(std::abs(wide.length - 170.0) < kExact);  // straight through the middle

    // From off-centre the path bends through the gap: longer than straight, still clear.
    const OptimalPath bent = shortest_path(walls(30), Vec2(40, 180), finish_line(10), r, 200, 200);
    REQUIRE(bent.feasible);
    CHECK(bent.length > 170.0);
    CHECK(clearance_of(bent.points, walls(30)) >= r - 0.05 - 1e-9);

    // The same wall but the gap is at the map's edge beyond the last pixel: closed.
    const Polygons edge = {box(-50, 95, 190, 105)};
    CHECK_FALSE(shortest_path(edge, Vec2(100, 180), finish_line(10), r, 200, 200).feasible);
    // Margin 0.1 more than the gap allows closes the open one.
    CHECK_FALSE(shortest_path(walls(20.1), Vec2(100.05, 180), finish_line(10), r + 0.1, 200, 200)
                    .feasible);
}

TEST_CASE("optimal: a start inside a grown obstacle or outside the map is infeasible") {
    const Polygons square = {box(90, 90, 110, 110)};
    CHECK_FALSE(shortest_path(square, Vec2(100, 115), finish_line(10), 10.0, 200, 200).feasible);
    CHECK_FALSE(shortest_path(square, Vec2(100, 100), finish_line(10), 10.0, 200, 200).feasible);
    CHECK_FALSE(shortest_path(square, Vec2(100, 200), finish_line(10), 10.0, 200, 200).feasible);
    CHECK(shortest_path(square, Vec2(100, 121), finish_line(10), 10.0, 200, 200).feasible);
    // A finish entirely inside a grown obstacle, or off the map, cannot be reached.
    const Polygons cap = {box(-10, -10, 210, 15)};
    CHECK_FALSE(shortest_path(cap, Vec2(100, 150), finish_line(10), 10.0, 200, 200).feasible);
    CHECK_FALSE(shortest_path({}, Vec2(100, 150), Segment{Vec2(0, -5), Vec2(199, -5)}, 10.0, 200,
                              200)
                    .feasible);
}

TEST_CASE("optimal: bad input throws InvalidArgument") {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    const Segment finish = finish_line(10);
    CHECK_THROWS_AS((void)shortest_path({}, Vec2(nan, 1), finish, 10.0, 200, 200), InvalidArgument);
    CHECK_THROWS_AS((void)shortest_path({}, Vec2(1, 1), Segment{Vec2(0, 0), Vec2(nan, 0)}, 10.0,
                                        200, 200),
                    InvalidArgument);
    CHECK_THROWS_AS((void)shortest_path({}, Vec2(1, 1), finish, -1.0, 200, 200), InvalidArgument);
    CHECK_THROWS_AS((void)shortest_path({}, Vec2(1, 1), finish, nan, 200, 200), InvalidArgument);
    CHECK_THROWS_AS((void)shortest_path({{Vec2(0, 0), Vec2(1, 1)}}, Vec2(1, 1), finish, 1.0, 200,
                                        200),
                    InvalidArgument);
    CHECK_THROWS_AS((void)shortest_path({{Vec2(0, 0), Vec2(1, 1), Vec2(nan, 1)}}, Vec2(1, 1),
                                        finish, 1.0, 200, 200),
                    InvalidArgument);
    CHECK_THROWS_AS((void)shortest_path({}, Vec2(1, 1), finish, 1.0, 0, 200), InvalidArgument);
    OptimalOptions options;
    options.max_chord_error = 0.0;
    CHECK_THROWS_AS((void)shortest_path({}, Vec2(1, 1), finish, 1.0, 200, 200, options),
                    InvalidArgument);
    OptimalPath infeasible;
    CHECK_THROWS_AS((void)optimality_ratio(1.0, infeasible), InvalidArgument);
    const OptimalPath straight = shortest_path({}, Vec2(50, 150), finish_line(20), 10.0, 200, 200);
    CHECK_THROWS_AS((void)optimality_ratio(-1.0, straight), InvalidArgument);
    CHECK(optimality_ratio(260.0, straight) == doctest::Approx(2.0));
}

TEST_CASE("optimal: random rectangles give clear, deterministic paths no shorter than the bound") {
    SplitMix64 rng{20260101};
    int feasible = 0;
    for (int trial = 0; trial < 40; ++trial) {
        Polygons polygons;
        for (int k = 0; k < 6; ++k) {
            const double x = 200 * rng.uniform(), y = 30 + 130 * rng.uniform();
            const double w = 5 + 60 * rng.uniform(), h = 5 + 30 * rng.uniform();
            if (trial % 2 == 0) {
                polygons.push_back(box(x, y, x + w, y + h));
            } else {  // a rotated wall
                const double a = kPi * rng.uniform(), c = std::cos(a), s = std::sin(a);
                const Vec2 centre(x, y);
                std::vector<Vec2> wall;
                for (const Vec2& v : {Vec2(-w, -3), Vec2(w, -3), Vec2(w, 3), Vec2(-w, 3)}) {
                    wall.push_back(centre + Vec2(c * v.x() - s * v.y(), s * v.x() + c * v.y()));
                }
                polygons.push_back(wall);
            }
        }
        const Vec2 start(20 + 160 * rng.uniform(), 195);
        const double r = 3 + 10 * rng.uniform();
        const OptimalPath p = shortest_path(polygons, start, finish_line(5), r, 200, 200);
        const OptimalPath again = shortest_path(polygons, start, finish_line(5), r, 200, 200);
        CHECK(p.feasible == again.feasible);
        CHECK(p.length == again.length);
        CHECK(p.points == again.points);
        if (!p.feasible) continue;
        ++feasible;
        CHECK(p.length >= 190.0 - 1e-9);  // no shorter than the straight drop
        CHECK(p.graph_nodes < 4000);
        CHECK(clearance_of(p.points, polygons) >= r - 0.05 - 1e-6);
        CHECK(polyline_length(p.points) <= p.length + 1e-9);
        CHECK(std::abs(last(p.points).y() - 5.0) < 1e-9);
        for (Eigen::Index k = 0; k < p.points.rows(); ++k) {
            CHECK((p.points(k, 0) >= 0 && p.points(k, 0) <= 199));
            CHECK((p.points(k, 1) >= 0 && p.points(k, 1) <= 199));
        }
        // More clearance never shortens the path.
        const OptimalPath wider = shortest_path(polygons, start, finish_line(5), r + 1, 200, 200);
        if (wider.feasible) CHECK(wider.length >= p.length - 1e-9);
    }
    CHECK(feasible >= 10);
}

TEST_CASE("optimal: the default field") {
    const FieldSpec spec = load_field_spec(HPSO_DEFAULT_FIELD_JSON);
    const OptimalPath p = shortest_path(spec, 0.01);
    REQUIRE(p.feasible);
    CHECK(p.clearance == doctest::Approx(20.0));
    CHECK(p.length >= 400.0);  // start (174.5, 439.5), finish y = 39.5
    CHECK(p.length < 600.0);
    CHECK(p.graph_nodes < 2000);
    CHECK(last(p.points).y() == doctest::Approx(39.5));
    const OptimalPath lower = shortest_path(spec, 0.01, -1.5);
    const OptimalPath safe = shortest_path(spec, 0.01, kRasterSafeMargin);
    REQUIRE(lower.feasible);
    REQUIRE(safe.feasible);
    CHECK(lower.length <= p.length);
    CHECK(p.length <= safe.length);
    CHECK(optimality_ratio(p.length, p) == 1.0);
    CHECK_THROWS_AS((void)shortest_path(spec, 0.01, -30.0), InvalidArgument);
    CHECK_THROWS_AS((void)shortest_path(spec, 0.0), InvalidArgument);
}

TEST_CASE("map_shortest_path at w <= 1 px: no vertex on an obstacle pixel, collision free") {
    SplitMix64 rng{4};
    int feasible = 0;
    for (int m = 0; m < 120; ++m) {
        const int h = 12 + static_cast<int>(rng.uniform() * 20), w = 12 + static_cast<int>(rng.uniform() * 20);
        std::vector<std::uint8_t> bitmap(static_cast<std::size_t>(h * w), 0);
        for (auto& b : bitmap) b = rng.uniform() < 0.15 ? 1 : 0;
        const int sx = static_cast<int>(rng.uniform() * w);
        bitmap[static_cast<std::size_t>((h - 1) * w + sx)] = 0;
        const double widths[4] = {0.0, 5e-324, 0.6, 1.0};
        const double width = widths[m % 4];
        const ObstacleMap map = ObstacleMap::from_vector(bitmap, h, w, 0.01, MapEdge::Free);
        const Problem problem{map, Segment{Vec2(sx, h - 1), Vec2(sx, h - 1)},
                              Segment{Vec2(0, 0), Vec2(w - 1, 0)}, width};
        const OptimalPath optimum = map_shortest_path(problem);
        if (!optimum.feasible) continue;
        ++feasible;
        CHECK(optimum.clearance >= kMapVertexClearance);
        const FitnessEvaluator evaluator(map, width);
        CHECK(evaluator.evaluate(optimum.points).collision_free);
    }
    CHECK(feasible >= 30);
}

TEST_CASE("with the edge an obstacle the optimum keeps its clearance from the edge") {
    // An empty 100 x 100 map, start near the left edge, finish the top row: the curve stays
    // clearance - 1 px inside the outermost pixel centres and is collision free.
    const ObstacleMap map = ObstacleMap::from_vector(std::vector<std::uint8_t>(100 * 100, 0), 100,
                                                     100, 0.01, MapEdge::Obstacle);
    const Problem problem{map, Segment{Vec2(50, 80), Vec2(50, 80)},
                          Segment{Vec2(0, 0), Vec2(99, 0)}, 20.0};
    const OptimalPath edge = map_shortest_path(problem);
    REQUIRE_FALSE(edge.feasible);  // the finish row lies within w / 2 of the edge
    const Problem inside{map, Segment{Vec2(50, 80), Vec2(50, 80)},
                         Segment{Vec2(0, 20), Vec2(99, 20)}, 20.0};
    const OptimalPath clear = map_shortest_path(inside);
    REQUIRE(clear.feasible);
    CHECK(clear.length == doctest::Approx(60.0));
    const FitnessEvaluator eval(map, 20.0);
    CHECK(eval.evaluate(clear.points).collision_free);
    // A start within w / 2 of the edge has no path; with the edge free it has one.
    const Problem near_edge{map, Segment{Vec2(5, 80), Vec2(5, 80)},
                            Segment{Vec2(0, 20), Vec2(99, 20)}, 20.0};
    CHECK_FALSE(map_shortest_path(near_edge).feasible);
    const Problem open{map.with_edge(MapEdge::Free), near_edge.start, near_edge.finish, 20.0};
    CHECK(map_shortest_path(open).feasible);
    // The polygon form: the inset rectangle confines the curve.
    const OptimalPath boxed = shortest_path({}, Vec2(50, 80), Segment{Vec2(0, 20), Vec2(99, 20)},
                                            5.0, 100, 100, OptimalOptions{}, 15.0);
    REQUIRE(boxed.feasible);
    CHECK(boxed.length == doctest::Approx(60.0));
    CHECK_FALSE(shortest_path({}, Vec2(10, 80), Segment{Vec2(0, 20), Vec2(99, 20)}, 5.0, 100, 100,
                              OptimalOptions{}, 15.0)
                    .feasible);
}
