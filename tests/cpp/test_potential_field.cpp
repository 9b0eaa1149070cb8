#include <doctest/doctest.h>

#include <cmath>

#include "helpers.hpp"
#include "hpso/potential_field.hpp"

using namespace hpso;
using hpso::test::map_with;

TEST_CASE("eq. 5: constant inside tau, exponential decay beyond") {
    PotentialFieldConfig c;
    c.tau = 10.0;
    c.k_decay = 2.0;
    c.q_robot = 1.5;
    const double q = 0.4;
    const Vec2 inside = repulsion(Vec2(3.0, 4.0), q, c);  // |r| = 5 <= tau
    CHECK(inside.x() == doctest::Approx(1.5 * 0.4 * 0.6));
    CHECK(inside.y() == doctest::Approx(1.5 * 0.4 * 0.8));
    const Vec2 outside = repulsion(Vec2(0.0, -20.0), q, c);  // |r| = 20: exp(-2 * 10 / 10)
    CHECK(outside.x() == doctest::Approx(0.0));
    CHECK(outside.y() == doctest::Approx(-1.5 * 0.4 * std::exp(-2.0)));
    CHECK(repulsion(Vec2::Zero(), q, c).norm() == 0.0);
}

TEST_CASE("attraction: orthogonal in regions A and B, radial in C and D") {
    const Segment finish{Vec2(10.0, 0.0), Vec2(30.0, 0.0)};
    const Vec2 a = attraction_direction(finish, Vec2(20.0, 15.0));  // region A (below)
    CHECK(a.x() == doctest::Approx(0.0));
    CHECK(a.y() == doctest::Approx(-1.0));
    const Vec2 b = attraction_direction(finish, Vec2(12.0, -7.0));  // region B (beyond)
    CHECK(b.y() == doctest::Approx(1.0));
    const Vec2 c = attraction_direction(finish, Vec2(0.0, 10.0));  // region C: to (10, 0)
    CHECK(c.x() == doctest::Approx(std::sqrt(0.5)));
    CHECK(c.y() == doctest::Approx(-std::sqrt(0.5)));
    const Vec2 d = attraction_direction(finish, Vec2(33.0, 4.0));  // region D: to (30, 0)
    CHECK(d.x() == doctest::Approx(-0.6));
    CHECK(d.y() == doctest::Approx(-0.8));
    CHECK(attraction_direction(finish, Vec2(15.0, 0.0)).norm() == 0.0);
}

TEST_CASE("centroid form sums eq. 5 over a square obstacle's centroid") {
    const ObstacleMap map = map_with(60, 60, {{20, 20, 30, 30}});  // centroid (24.5, 24.5)
    PotentialFieldConfig c;
    c.repulsion = RepulsionForm::Centroid;
    c.cutoff = 0.0;
    const VectorField f = repulsion_field(map, c);
    const double q = 100.0 / c.k_region;
    for (const auto& p : {Vec2(40, 24), Vec2(5, 50), Vec2(26, 26), Vec2(59, 0)}) {
        const Vec2 expected = repulsion(p - Vec2(24.5, 24.5), q, c);
        const Vec2 got = f.at(static_cast<int>(p.x()), static_cast<int>(p.y()));
        CHECK(got.x() == doctest::Approx(expected.x()).epsilon(1e-5));
        CHECK(got.y() == doctest::Approx(expected.y()).epsilon(1e-5));
    }
}

TEST_CASE("boundary form measures from the nearest obstacle pixel") {
    const ObstacleMap map = map_with(80, 80, {{30, 30, 50, 33}});  // a thin wall
    PotentialFieldConfig c;
    c.cutoff = 0.0;
    const VectorField f = repulsion_field(map, c);
    const double q = 60.0 / c.k_region;
    // Straight above the wall's middle, 20 px from its top row (y = 30).
    const Vec2 above = f.at(40, 10);
    CHECK(above.x() == doctest::Approx(0.0));
    CHECK(above.y() == doctest::Approx(-c.q_robot * q));  // 20 <= tau: full strength
    // Beyond tau, off the wall's end: nearest pixel is the corner (49, 32).
    const Vec2 corner = f.at(79, 72);
    const Vec2 expected = repulsion(Vec2(79 - 49, 72 - 32), q, c);
    CHECK(corner.x() == doctest::Approx(expected.x()).epsilon(1e-5));
    CHECK(corner.y() == doctest::Approx(expected.y()).epsilon(1e-5));
    // Inside the wall the push points out through the nearer long side.
    CHECK(f.at(40, 30).y() < 0.0);
    CHECK(f.at(40, 32).y() > 0.0);
}

TEST_CASE("cutoff bounds the influence region") {
    PotentialFieldConfig c;
    const double q = 0.1;
    const double radius = influence_radius(q, c);
    CHECK(repulsion(Vec2(radius, 0.0), q, c).norm() ==
          doctest::Approx(c.cutoff * c.q_robot * c.q_line));
    c.cutoff = 0.0;
    CHECK(std::isinf(influence_radius(q, c)));
}

TEST_CASE("net field is unit length and points to the finish far from obstacles") {
    const ObstacleMap map = map_with(100, 80, {{30, 50, 50, 53}});
    const Segment finish{Vec2(0.0, 0.0), Vec2(79.0, 0.0)};
    const PotentialField field = compute_potential_field(map, finish);
    for (int y = 0; y < 100; y += 7) {
        for (int x = 0; x < 80; x += 5) {
            const double n = field.net.at(x, y).norm();
            CHECK((n == doctest::Approx(1.0).epsilon(1e-5) || n == 0.0));
        }
    }
    const Vec2 far = field.net.at(5, 95);
    CHECK(far.y() < -0.99);
    // Just below the wall the repulsion (q = 0.024 vs q_L = 0.1) bends but does not reverse.
    const Vec2 below = field.net.at(40, 60);
    CHECK(below.y() < 0.0);
}

TEST_CASE("bad field parameters are rejected") {
    const ObstacleMap map = map_with(10, 10, {{2, 2, 4, 4}});
    PotentialFieldConfig c;
    c.tau = -1.0;
    CHECK_THROWS_WITH_AS((void)repulsion_field(map, c), doctest::Contains("tau"), InvalidArgument);
    c = PotentialFieldConfig{};
    c.k_decay = NAN;
    CHECK_THROWS_WITH_AS((void)repulsion_field(map, c), doctest::Contains("k_decay"),
                         InvalidArgument);
}
