#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <thread>
#include <vector>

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

// ---------------------------------------------------------------------------------------------
// The fast field against the reference implementation (detail::*_reference), bit for bit.

namespace {

// Seeded maps of the kinds the planner meets and of the scaling benchmarks: thin walls,
// rectangles of any size, random noise (isolated pixels and small clusters), room walls
// with doors, and single-pixel specks; sizes from a few pixels up.
// Uniform in [lo, hi) from the test generator.
double uniform(hpso::test::Rng& rng, double lo, double hi) { return lo + (hi - lo) * rng.uniform(); }

ObstacleMap seeded_map(std::uint64_t seed) {
    hpso::test::Rng rng{seed};
    const int kind = static_cast<int>(uniform(rng, 0.0, 5.0));
    const int height = 8 + static_cast<int>(uniform(rng, 0.0, 150.0));
    const int width = 8 + static_cast<int>(uniform(rng, 0.0, 150.0));
    std::vector<std::uint8_t> bitmap(static_cast<std::size_t>(height * width), 0);
    auto set = [&](int x, int y) {
        if (x >= 0 && y >= 0 && x < width && y < height) bitmap[static_cast<std::size_t>(y * width + x)] = 1;
    };
    auto pick = [&](int n) { return static_cast<int>(uniform(rng, 0.0, n)); };
    if (kind == 0 || kind == 1) {  // walls (thin) or rectangles (any size)
        const int count = 1 + pick(kind == 0 ? 9 : 4);
        for (int i = 0; i < count; ++i) {
            const int x0 = pick(width), y0 = pick(height);
            const bool horizontal = uniform(rng, 0.0, 1.0) < 0.5;
            const int a = 1 + pick(kind == 0 ? 5 : 40), b = 1 + pick(60);
            const int w = horizontal ? b : a, h = horizontal ? a : b;
            for (int y = y0; y < y0 + h; ++y) for (int x = x0; x < x0 + w; ++x) set(x, y);
        }
    } else if (kind == 2) {  // random noise, 1-20 % of the pixels
        const double p = uniform(rng, 0.01, 0.2);
        for (int y = 0; y < height; ++y) for (int x = 0; x < width; ++x) if (uniform(rng, 0.0, 1.0) < p) set(x, y);
    } else if (kind == 3) {  // rooms: a wall grid with a door per wall
        const int room = 8 + pick(24);
        for (int y = 0; y < height; ++y) for (int x = 0; x < width; ++x) {
            if (x % room == 0 || y % room == 0) set(x, y);
        }
        for (int y = 0; y < height; y += room) for (int x = 0; x < width; x += room) {
            const int door = 1 + pick(room - 2), len = 1 + pick(room / 2);
            for (int d = 0; d < len; ++d) {
                if (x + door + d < width && x + door + d < x + room) bitmap[static_cast<std::size_t>(y * width + x + door + d)] = 0;
                if (y + door + d < height && y + door + d < y + room) bitmap[static_cast<std::size_t>((y + door + d) * width + x)] = 0;
            }
        }
    } else {  // single-pixel specks on a coarse lattice with jitter, and one blob
        for (int y = 1; y < height; y += 3) for (int x = 1; x < width; x += 3) {
            if (uniform(rng, 0.0, 1.0) < 0.5) set(x + pick(2), y + pick(2));
        }
        const int cx = pick(width), cy = pick(height), r = 1 + pick(12);
        for (int y = cy - r; y <= cy + r; ++y) for (int x = cx - r; x <= cx + r; ++x) {
            if ((x - cx) * (x - cx) + (y - cy) * (y - cy) <= r * r) set(x, y);
        }
    }
    return ObstacleMap::from_vector(std::move(bitmap), height, width);
}

FieldConfig seeded_config(std::uint64_t seed) {
    hpso::test::Rng rng{seed ^ 0x9e3779b97f4a7c15ULL};
    FieldConfig c;
    if (seed % 4 == 0) return c;  // the defaults
    c.tau = uniform(rng, 1.0, 40.0);
    c.k_decay = seed % 7 == 1 ? 0.0 : uniform(rng, 0.2, 3.0);
    c.k_region = uniform(rng, 20.0, 3000.0);
    c.q_robot = uniform(rng, 0.5, 2.0);
    c.q_line = uniform(rng, 0.0, 0.5);
    c.cutoff = seed % 5 == 2 ? 0.0 : std::pow(10.0, uniform(rng, -6.0, -1.0));
    return c;
}

Segment seeded_finish(std::uint64_t seed, const ObstacleMap& map) {
    hpso::test::Rng rng{seed + 17};
    const Vec2 a(uniform(rng, 0.0, map.width() - 1.0), uniform(rng, -5.0, 5.0));
    const Vec2 b = seed % 6 == 3 ? a : Vec2(uniform(rng, 0.0, map.width() - 1.0), uniform(rng, 0.0, map.height() - 1.0));
    return {a, b};
}

// Counts the floats of two fields that differ in any bit.
std::size_t differing(const VectorField& a, const VectorField& b) {
    REQUIRE(a.data.size() == b.data.size());
    std::size_t count = 0;
    for (std::size_t i = 0; i < a.data.size(); ++i) {
        if (std::memcmp(&a.data[i], &b.data[i], sizeof(float)) != 0) ++count;
    }
    return count;
}

// The largest differences of a float-arithmetic field from the reference: per component,
// relative to the largest magnitude of the reference's field (repulsion, attraction), and
// per component of the unit net vectors (where the reference's net force is not within
// float rounding of cancelling: |a + r| above 1e-2 (|a| + |r|)).
struct Rounding {
    double repulsion = 0, attraction = 0, net = 0;
};

double largest_magnitude(const VectorField& f) {
    double m = 0;
    for (std::size_t i = 0; i < f.data.size(); i += 2) m = std::max(m, std::hypot(double{f.data[i]}, double{f.data[i + 1]}));
    return m;
}

double largest_difference(const VectorField& a, const VectorField& b) {
    double d = 0;
    for (std::size_t i = 0; i < a.data.size(); ++i) d = std::max(d, std::abs(double{a.data[i]} - b.data[i]));
    return d;
}

Rounding rounding(const PotentialField& f, const PotentialField& ref) {
    Rounding r;
    const double rep = largest_magnitude(ref.repulsion), att = largest_magnitude(ref.attraction);
    r.repulsion = rep > 0 ? largest_difference(f.repulsion, ref.repulsion) / rep : largest_difference(f.repulsion, ref.repulsion);
    r.attraction = att > 0 ? largest_difference(f.attraction, ref.attraction) / att : largest_difference(f.attraction, ref.attraction);
    for (std::size_t i = 0; i < ref.net.data.size(); i += 2) {
        const double ax = ref.attraction.data[i], ay = ref.attraction.data[i + 1];
        const double rx = ref.repulsion.data[i], ry = ref.repulsion.data[i + 1];
        if (std::hypot(ax + rx, ay + ry) <= 1e-2 * (std::hypot(ax, ay) + std::hypot(rx, ry))) continue;
        r.net = std::max({r.net, std::abs(double{f.net.data[i]} - ref.net.data[i]),
                          std::abs(double{f.net.data[i + 1]} - ref.net.data[i + 1])});
    }
    return r;
}

}  // namespace

TEST_CASE("the fast field equals the reference bit for bit on seeded maps") {
    std::size_t pixels = 0, obstacles = 0, exact_by_default = 0;
    Rounding worst;
    for (std::uint64_t seed = 1; seed <= 160; ++seed) {
        const ObstacleMap map = seeded_map(seed);
        FieldConfig config = seeded_config(seed);
        config.exact = true;
        const Segment finish = seeded_finish(seed, map);
        for (const RepulsionForm form : {RepulsionForm::Boundary, RepulsionForm::Centroid}) {
            if (form == RepulsionForm::Centroid && seed % 3 != 0) continue;  // slow reference
            config.repulsion = form;
            CAPTURE(seed);
            CAPTURE(static_cast<int>(form));
            const PotentialField fast = compute_potential_field(map, finish, config);
            const PotentialField ref = detail::compute_potential_field_reference(map, finish, config);
            CHECK(differing(fast.attraction, ref.attraction) == 0);
            CHECK(differing(fast.repulsion, ref.repulsion) == 0);
            CHECK(differing(fast.net, ref.net) == 0);
            // A few obstacles (walls, rectangles): the same sum in float arithmetic without
            // asking for exact, within float rounding of the reference.
            if (map.obstacles().size() <= 10) {
                FieldConfig automatic = config;
                automatic.exact = false;
                const PotentialField rounded = compute_potential_field(map, finish, automatic);
                const Rounding r = rounding(rounded, ref);
                CHECK(r.repulsion <= 1e-5);
                CHECK(r.attraction <= 1e-6);
                CHECK(r.net <= 2e-5);
                worst.repulsion = std::max(worst.repulsion, r.repulsion);
                worst.net = std::max(worst.net, r.net);
                worst.attraction = std::max(worst.attraction, r.attraction);
                ++exact_by_default;
            }
        }
        pixels += static_cast<std::size_t>(map.height() * map.width());
        obstacles += map.obstacles().size();
    }
    MESSAGE("compared " << pixels << " pixels, " << obstacles << " obstacles; float rounding: "
                        << "repulsion " << worst.repulsion << ", attraction " << worst.attraction
                        << ", net " << worst.net);
    CHECK(obstacles > 2000);  // the seeded maps do reach the many-component regime
    CHECK(exact_by_default > 40);
}

TEST_CASE("the fast field is the same on any number of threads") {
    // Maps big enough for several bands of rows; walls and rooms keep the reference quick.
    for (const std::uint64_t seed : {4ull, 9ull, 23ull}) {
        hpso::test::Rng rng{seed};
        const int height = 300 + static_cast<int>(uniform(rng, 0.0, 200.0));
        const int width = 300 + static_cast<int>(uniform(rng, 0.0, 200.0));
        std::vector<hpso::test::Rect> rects;
        for (int i = 0; i < 12; ++i) {
            const int x0 = static_cast<int>(uniform(rng, 0.0, width - 1.0));
            const int y0 = static_cast<int>(uniform(rng, 0.0, height - 1.0));
            const int w = 1 + static_cast<int>(uniform(rng, 0.0, 80.0));
            const int h = 1 + static_cast<int>(uniform(rng, 0.0, i % 2 == 0 ? 6.0 : 80.0));
            rects.push_back({x0, y0, std::min(width, x0 + w), std::min(height, y0 + h)});
        }
        const ObstacleMap map = map_with(height, width, rects);
        FieldConfig config = seeded_config(seed);
        const Segment finish = seeded_finish(seed, map);
        CAPTURE(seed);
        const PotentialField ref = detail::compute_potential_field_reference(map, finish, config);
        FieldConfig exact = config;
        exact.exact = true;
        const PotentialField one = detail::compute_potential_field_on_threads(map, finish, config, 1);
        CHECK(rounding(one, ref).repulsion <= 1e-5);
        CHECK(rounding(one, ref).net <= 2e-5);
        for (const int threads : {1, 2, 3, 8}) {
            CAPTURE(threads);
            const PotentialField fast =
                detail::compute_potential_field_on_threads(map, finish, exact, threads);
            CHECK(differing(fast.repulsion, ref.repulsion) == 0);
            CHECK(differing(fast.net, ref.net) == 0);
            const PotentialField rounded =
                detail::compute_potential_field_on_threads(map, finish, config, threads);
            CHECK(differing(rounded.repulsion, one.repulsion) == 0);
            CHECK(differing(rounded.net, one.net) == 0);
        }
        CHECK(differing(compute_potential_field(map, finish, exact).net, ref.net) == 0);
        CHECK(differing(compute_potential_field(map, finish, config).net, one.net) == 0);
    }
}

TEST_CASE("the fast field keeps the reference's signed zeros and edge cases") {
    // q_L = 0: no attraction (the reference stores +0, not -0); a point finish; a map full
    // of obstacle; an empty map; a single pixel.
    FieldConfig no_line;
    no_line.q_line = 0.0;
    const Segment point{Vec2(3.0, 2.0), Vec2(3.0, 2.0)};
    const Segment line{Vec2(0.0, 0.0), Vec2(9.0, 0.0)};
    struct Case {
        ObstacleMap map;
        Segment finish;
        FieldConfig config;
    };
    const std::vector<Case> cases = {
        {map_with(40, 30, {{5, 5, 9, 20}}), line, no_line},
        {map_with(40, 30, {{5, 5, 9, 20}}), point, FieldConfig{}},
        {map_with(12, 10, {{0, 0, 10, 12}}), line, FieldConfig{}},
        {map_with(12, 10, {}), line, FieldConfig{}},
        {map_with(1, 1, {{0, 0, 1, 1}}), point, FieldConfig{}},
        {map_with(1, 1, {}), point, no_line},
    };
    for (std::size_t i = 0; i < cases.size(); ++i) {
        CAPTURE(i);
        FieldConfig exact = cases[i].config;
        exact.exact = true;
        const PotentialField fast = compute_potential_field(cases[i].map, cases[i].finish, exact);
        const PotentialField ref =
            detail::compute_potential_field_reference(cases[i].map, cases[i].finish, cases[i].config);
        CHECK(differing(fast.attraction, ref.attraction) == 0);
        CHECK(differing(fast.repulsion, ref.repulsion) == 0);
        CHECK(differing(fast.net, ref.net) == 0);
        // Float arithmetic (the default): within rounding, and no -0 in the attraction.
        const PotentialField rounded = compute_potential_field(cases[i].map, cases[i].finish, cases[i].config);
        const Rounding r = rounding(rounded, ref);
        CHECK(r.attraction <= 1e-6);
        CHECK(r.repulsion <= 1e-5);
        CHECK(r.net <= 2e-5);
        std::size_t negative_zeros = 0;
        for (const float v : rounded.attraction.data) negative_zeros += std::signbit(v) && v == 0.0f ? 1 : 0;
        CHECK(negative_zeros == 0);
    }
}

TEST_CASE("charges and finish lines that would overflow the float32 field are refused") {
    auto refused = [](FieldConfig c, const char* name) {
        CHECK_THROWS_WITH_AS(c.validate(), doctest::Contains(name), InvalidArgument);
    };
    FieldConfig c;
    c.k_region = 1e-300;
    refused(c, "k_region");
    c = FieldConfig{};
    c.q_robot = 1e300;
    refused(c, "q_robot");
    c = FieldConfig{};
    c.q_line = 1e300;
    refused(c, "q_line");
    const ObstacleMap map = map_with(40, 30, {{5, 10, 25, 14}});
    CHECK_THROWS_WITH_AS(
        (void)compute_potential_field(map, Segment{Vec2(0, 0), Vec2(1e200, 0)}),
        doctest::Contains("finish.b.x"), InvalidArgument);
    // Just within the limits, every vector stays finite.
    c = FieldConfig{};
    c.q_robot = 1e20;
    c.k_region = 1.0;
    const PotentialField field = compute_potential_field(map, Segment{Vec2(0, 0), Vec2(1e11, 0)}, c);
    for (const float v : field.net.data) CHECK(std::isfinite(v));
    for (const float v : field.repulsion.data) CHECK(std::isfinite(v));
}

// The coarse far field of many small obstacles (FieldConfig::exact false) against the
// reference: its stated tolerance, on seeded noise, room and speck maps.

namespace {

struct FieldDeviation {
    double repulsion_max = 0, repulsion_p99 = 0;  // |dR| in units of q_R q_L
    double angle_p99 = 0, angle_mean = 0;         // net direction, degrees
};

FieldDeviation deviation(const PotentialField& a, const PotentialField& b, const FieldConfig& c) {
    std::vector<double> dr, angle;
    const std::size_t n = a.net.data.size() / 2;
    for (std::size_t i = 0; i < n; ++i) {
        dr.push_back(std::hypot(double{a.repulsion.data[2 * i]} - b.repulsion.data[2 * i],
                                double{a.repulsion.data[2 * i + 1]} - b.repulsion.data[2 * i + 1]) /
                     (c.q_robot * c.q_line));
        const double cross = double{a.net.data[2 * i]} * b.net.data[2 * i + 1] -
                             double{a.net.data[2 * i + 1]} * b.net.data[2 * i];
        const double dot = double{a.net.data[2 * i]} * b.net.data[2 * i] +
                           double{a.net.data[2 * i + 1]} * b.net.data[2 * i + 1];
        angle.push_back(std::abs(std::atan2(cross, dot)) * 57.29577951308232);
    }
    std::sort(dr.begin(), dr.end());
    std::sort(angle.begin(), angle.end());
    FieldDeviation d;
    d.repulsion_max = dr.back();
    d.repulsion_p99 = dr[n * 99 / 100];
    d.angle_p99 = angle[n * 99 / 100];
    for (const double v : angle) d.angle_mean += v / static_cast<double>(n);
    return d;
}

// Noise of 5-15 %, rooms of 8-16 px with doors, or specks, 100-180 px on a side.
ObstacleMap many_obstacles_map(std::uint64_t seed) {
    hpso::test::Rng rng{seed * 7919};
    const int kind = static_cast<int>(seed % 3);
    const int height = 100 + static_cast<int>(uniform(rng, 0.0, 80.0));
    const int width = 100 + static_cast<int>(uniform(rng, 0.0, 80.0));
    std::vector<std::uint8_t> bitmap(static_cast<std::size_t>(height * width), 0);
    auto at = [&](int x, int y) -> std::uint8_t& { return bitmap[static_cast<std::size_t>(y * width + x)]; };
    if (kind == 0) {
        const double p = uniform(rng, 0.05, 0.15);
        for (auto& v : bitmap) v = uniform(rng, 0.0, 1.0) < p ? 1 : 0;
    } else if (kind == 1) {
        const int room = 8 + static_cast<int>(uniform(rng, 0.0, 9.0));
        for (int y = 0; y < height; ++y) for (int x = 0; x < width; ++x) at(x, y) = (x % room == 0 || y % room == 0) ? 1 : 0;
        for (int y = 0; y < height; y += room) for (int x = 0; x < width; x += room) {
            const int door = 1 + static_cast<int>(uniform(rng, 0.0, room / 2.0));
            for (int d = 0; d < room / 2; ++d) {
                if (x + door + d < width) at(x + door + d, y) = 0;
                if (y + door + d < height) at(x, y + door + d) = 0;
            }
        }
    } else {
        for (int k = 0; k < height * width / 40; ++k) {
            at(static_cast<int>(uniform(rng, 0.0, width)), static_cast<int>(uniform(rng, 0.0, height))) = 1;
        }
    }
    return ObstacleMap::from_vector(std::move(bitmap), height, width);
}

}  // namespace

TEST_CASE("the coarse far field stays within its stated tolerance of the reference") {
    // Tolerance (BENCHMARKS.md, "Potential field"), at the default cutoff 1e-3: the repulsion
    // within 0.06 q_R q_L of the reference at every pixel and 0.035 at 99 % of them, the net
    // direction within 3 degrees at 99 % of the pixels and 0.4 degrees on average. Most of it
    // is the cutoff's step (cutoff q_R q_L per obstacle) smoothed by the coarsest grid, so
    // at cutoff 1e-2 the bounds are 0.12, 0.07, 10 and 1.2 degrees.
    for (std::uint64_t seed = 1; seed <= 9; ++seed) {
        const ObstacleMap map = many_obstacles_map(seed);
        FieldConfig config;
        if (seed % 3 == 1) config.cutoff = 1e-2;
        if (seed % 4 == 2) {
            config.tau = 20.0;
            config.k_decay = 2.0;
        }
        config.repulsion = seed == 5 ? RepulsionForm::Centroid : RepulsionForm::Boundary;
        const Segment finish{Vec2(0.0, 0.0), Vec2(map.width() - 1.0, 0.0)};
        CAPTURE(seed);
        const PotentialField coarse = detail::compute_potential_field_on_threads(map, finish, config, 0, true);
        const PotentialField ref = detail::compute_potential_field_reference(map, finish, config);
        CHECK(rounding(coarse, ref).attraction <= 1e-6);
        const FieldDeviation d = deviation(coarse, ref, config);
        MESSAGE("seed " << seed << ": " << map.obstacles().size() << " obstacles, |dR| max "
                        << d.repulsion_max << " p99 " << d.repulsion_p99 << ", angle p99 "
                        << d.angle_p99 << " mean " << d.angle_mean);
        const bool coarse_cutoff = config.cutoff > 1e-3;
        CHECK(d.repulsion_max <= (coarse_cutoff ? 0.12 : 0.06));
        CHECK(d.repulsion_p99 <= (coarse_cutoff ? 0.07 : 0.035));
        CHECK(d.angle_p99 <= (coarse_cutoff ? 10.0 : 3.0));
        CHECK(d.angle_mean <= (coarse_cutoff ? 1.2 : 0.4));
        CHECK(d.repulsion_p99 > 0.0);  // the comparison does see the approximation
    }
}

TEST_CASE("the coarse far field stays within its tolerance on a room map of many door-split walls") {
    // 10 px rooms on 256 x 256 px (1 px walls, each with a door of 5 px: 676 obstacles of
    // 1-9 px, most shapes in few positions), as hpso_bench field --map rooms --room 10 builds
    // them. Their far fields overlap more than on the smaller maps above, so the net direction's
    // error is larger here; the default cutoff's tolerance still holds.
    constexpr int side = 256, room = 10, door = room / 2;
    std::vector<std::uint8_t> bitmap(static_cast<std::size_t>(side * side), 0);
    auto at = [&](int x, int y) -> std::uint8_t& { return bitmap[static_cast<std::size_t>(y * side + x)]; };
    for (int y = 0; y < side; ++y) for (int x = 0; x < side; ++x) at(x, y) = (x % room == 0 || y % room == 0) ? 1 : 0;
    hpso::test::Rng rng{16};
    for (int y = 0; y < side; y += room) for (int x = 0; x < side; x += room) {
        const int along = 1 + static_cast<int>(uniform(rng, 0.0, room - door));
        for (int d = 0; d < door && x + along + d < side; ++d) at(x + along + d, y) = 0;
        const int down = 1 + static_cast<int>(uniform(rng, 0.0, room - door));
        for (int d = 0; d < door && y + down + d < side; ++d) at(x, y + down + d) = 0;
    }
    const ObstacleMap map = ObstacleMap::from_vector(std::move(bitmap), side, side);
    const FieldConfig config;
    const Segment finish{Vec2(0.0, 0.0), Vec2(side - 1.0, 0.0)};
    const PotentialField coarse = compute_potential_field(map, finish, config);
    const PotentialField ref = detail::compute_potential_field_reference(map, finish, config);
    const FieldDeviation d = deviation(coarse, ref, config);
    MESSAGE(map.obstacles().size() << " obstacles, |dR| max " << d.repulsion_max << " p99 "
                                   << d.repulsion_p99 << ", angle p99 " << d.angle_p99 << " mean "
                                   << d.angle_mean);
    CHECK(map.obstacles().size() > 600);
    CHECK(d.repulsion_p99 > 0.0);  // the coarse far field, not the exact sum
    CHECK(d.repulsion_max <= 0.06);
    CHECK(d.repulsion_p99 <= 0.035);
    CHECK(d.angle_p99 <= 3.0);
    CHECK(d.angle_mean <= 0.4);
}

TEST_CASE("the coarse far field is the same on any number of threads, and only on many obstacles") {
    for (const std::uint64_t seed : {1ull, 2ull, 3ull}) {
        const ObstacleMap map = many_obstacles_map(seed);
        FieldConfig config;
        const Segment finish{Vec2(0.0, 0.0), Vec2(map.width() - 1.0, 0.0)};
        CAPTURE(seed);
        const PotentialField one = detail::compute_potential_field_on_threads(map, finish, config, 1, true);
        for (const int threads : {2, 3, 8}) {
            CAPTURE(threads);
            const PotentialField more =
                detail::compute_potential_field_on_threads(map, finish, config, threads, true);
            CHECK(differing(one.repulsion, more.repulsion) == 0);
            CHECK(differing(one.net, more.net) == 0);
        }
        // These maps' exact sum visits their pixels more than 24 times: coarse by default,
        // unless exact is asked for.
        CHECK(differing(compute_potential_field(map, finish, config).net, one.net) == 0);
        config.exact = true;
        const PotentialField exact = compute_potential_field(map, finish, config);
        CHECK(differing(exact.net, detail::compute_potential_field_reference(map, finish, config).net) == 0);
        CHECK(differing(exact.net, one.net) > 0);
        CHECK(differing(repulsion_field(map, config), exact.repulsion) == 0);
    }
}

TEST_CASE("the decay tables each thread keeps give the same field as fresh ones") {
    // Flat walls and an L (rows that are not flat), big enough to reach across the map.
    const ObstacleMap small = map_with(120, 90, {{10, 20, 70, 26}, {40, 60, 46, 100}, {46, 94, 80, 100}});
    const ObstacleMap large = map_with(300, 260, {{20, 40, 240, 52}, {100, 150, 112, 280}});
    const Segment finish{Vec2(0.0, 0.0), Vec2(80.0, 0.0)};
    FieldConfig rounded;
    FieldConfig exact;
    exact.exact = true;
    // On a new thread, whose first field builds its tables.
    auto fresh = [&](const ObstacleMap& map, const FieldConfig& config) {
        PotentialField field;
        std::thread([&] { field = compute_potential_field(map, finish, config); }).join();
        return field;
    };
    const PotentialField fresh_rounded = fresh(small, rounded), fresh_exact = fresh(small, exact);
    // Here the kept tables alternate between the kinds and the two maps' reaches.
    for (const ObstacleMap* map : {&small, &large, &small}) {
        for (const FieldConfig* config : {&rounded, &exact, &rounded}) {
            const PotentialField field = compute_potential_field(*map, finish, *config);
            if (map != &small) continue;
            const PotentialField& expected = config->exact ? fresh_exact : fresh_rounded;
            CHECK(differing(field.repulsion, expected.repulsion) == 0);
            CHECK(differing(field.net, expected.net) == 0);
        }
    }
    CHECK(differing(fresh_exact.repulsion, detail::compute_potential_field_reference(small, finish, exact).repulsion) == 0);
    CHECK(differing(fresh_rounded.repulsion, fresh_exact.repulsion) > 0);  // the float sweep ran
}
