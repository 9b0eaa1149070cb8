#include <doctest/doctest.h>

#include <cmath>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "hpso/field_spec.hpp"

using namespace hpso;

namespace {

// A valid 0.1 m x 0.1 m field as JSON text, one raw JSON value per key. `changes` replaces
// values (an empty value drops the key, a new key is added).
std::string field_json(const std::map<std::string, std::string>& changes = {}) {
    std::map<std::string, std::string> values = {
        {"name", "\"square\""},
        {"width", "0.1"},
        {"height", "0.1"},
        {"start", "[0.05, 0.1]"},
        {"finish", "[[0.0, 0.0], [0.1, 0.0]]"},
        {"safety_width", "0.02"},
        // Vertices on the centres of pixels 2 and 5 at 1 cm/px.
        {"obstacles",
         "[{\"kind\": \"wall\", \"polygon\": [[0.025, 0.025], [0.055, 0.025], [0.055, 0.055], "
         "[0.025, 0.055]]}]"},
    };
    for (const auto& [key, value] : changes) {
        if (value.empty()) {
            values.erase(key);
        } else {
            values[key] = value;
        }
    }
    std::string text = "{";
    for (const auto& [key, value] : values) {
        text += (text.size() > 1 ? ", \"" : "\"") + key + "\": " + value;
    }
    return text + "}";
}

std::string obstacle_json(const std::string& kind, const std::string& polygon) {
    return "[{\"kind\": \"" + kind + "\", \"polygon\": " + polygon + "}]";
}

}  // namespace

TEST_CASE("field spec: parses the default field shipped with the package") {
    const FieldSpec spec = load_field_spec(HPSO_DEFAULT_FIELD_JSON);
    CHECK(spec.name == "fira-adult-default");
    CHECK(spec.width == 3.5);
    CHECK(spec.height == 4.65);
    CHECK(spec.start == Vec2(1.75, 4.4));
    CHECK(spec.finish.a == Vec2(0.0, 0.4));
    CHECK(spec.finish.b == Vec2(3.5, 0.4));
    CHECK(spec.safety_width == 0.4);
    REQUIRE(spec.obstacles.size() == 8);
    CHECK(spec.obstacles[0].kind == "wall");
    CHECK(spec.obstacles[0].polygon.size() == 6);
    CHECK(spec.obstacles[0].polygon[1] == Vec2(1.75, 3.738));
    CHECK(spec.obstacles[2].kind == "gate");
    CHECK(spec.obstacles[5].kind == "hole");
    CHECK(spec.obstacles[5].polygon.size() == 7);

    const FieldRaster raster = rasterise_classes(spec, 0.01);
    CHECK(raster.height == 465);
    CHECK(raster.width == 350);
    std::int64_t per_class[4] = {0, 0, 0, 0};
    for (std::uint8_t c : raster.classes) {
        REQUIRE(c <= 3);
        ++per_class[c];
    }
    CHECK(per_class[1] > 0);
    CHECK(per_class[2] > 0);
    CHECK(per_class[3] > 0);

    const Problem problem = to_problem(spec, 0.01);
    CHECK(problem.map.height() == 465);
    CHECK(problem.map.width() == 350);
    CHECK(problem.map.obstacle_pixels() == per_class[1] + per_class[2] + per_class[3]);
    CHECK(problem.start.is_point());
    CHECK(problem.start.a.x() == doctest::Approx(174.5));
    CHECK(problem.start.a.y() == doctest::Approx(439.5));
    CHECK(problem.finish.a == Vec2(0.0, problem.finish.a.y()));  // -0.5 clipped to 0
    CHECK(problem.finish.a.y() == doctest::Approx(39.5));
    CHECK(problem.finish.b.x() == 349.0);  // 349.5 clipped to W - 1
    CHECK(problem.safety_width == doctest::Approx(40.0));
}

TEST_CASE("field spec: a hand-made square field rasterises to the expected pixels") {
    const FieldSpec spec = parse_field_spec(field_json());
    const FieldRaster raster = rasterise_classes(spec, 0.01);
    REQUIRE(raster.height == 10);
    REQUIRE(raster.width == 10);
    for (int y = 0; y < 10; ++y) {
        for (int x = 0; x < 10; ++x) {
            const bool inside = x >= 2 && x <= 5 && y >= 2 && y <= 5;
            CAPTURE(x);
            CAPTURE(y);
            CHECK(raster.classes[static_cast<std::size_t>(y * 10 + x)] == (inside ? 1 : 0));
        }
    }
    const ObstacleMap map = rasterise(spec, 0.01);
    CHECK(map.obstacle_pixels() == 16);
    CHECK(map.obstacles().size() == 1);
    CHECK(map.resolution() == 0.01);

    // At 2 cm/px the field is 5 x 5 px and the square's corners fall on pixel corners.
    CHECK(rasterise_classes(spec, 0.02).classes.size() == 25);

    // The start at the bottom edge (pixel y = 9.5) is clipped to the last pixel centre.
    const Problem problem = to_problem(spec, 0.01);
    CHECK(problem.start.a == Vec2(4.5, 9.0));
    CHECK(problem.start.b == problem.start.a);
    CHECK(problem.finish.a == Vec2(0.0, 0.0));
    CHECK(problem.finish.b == Vec2(9.0, 0.0));
    CHECK(problem.safety_width == doctest::Approx(2.0));
}

TEST_CASE("field spec: later obstacles own the class map where they overlap") {
    const std::string two =
        "[{\"kind\": \"wall\", \"polygon\": [[0.025, 0.025], [0.055, 0.025], [0.055, 0.055], "
        "[0.025, 0.055]]}, {\"kind\": \"hole\", \"polygon\": [[0.045, 0.045], [0.085, 0.045], "
        "[0.085, 0.085], [0.045, 0.085]]}]";
    const FieldRaster raster = rasterise_classes(parse_field_spec(field_json({{"obstacles", two}})), 0.01);
    const auto at = [&](int x, int y) { return raster.classes[static_cast<std::size_t>(y * 10 + x)]; };
    CHECK(at(2, 2) == 1);
    CHECK(at(4, 4) == 3);
    CHECK(at(5, 5) == 3);
    CHECK(at(8, 8) == 3);
    CHECK(at(9, 9) == 0);
    CHECK(field_class_id("gate") == 2);
    CHECK_THROWS_AS((void)field_class_id("tree"), InvalidArgument);
}

TEST_CASE("field spec: sloped edges and the map's far border rasterise as OpenCV does") {
    // A gate triangle at the origin and a wall square reaching the right and bottom border
    // (its vertices round to pixel 10, one beyond the map, and are clipped). The expected
    // class map is what Python's Field.rasterise (cv2.fillPoly, OpenCV 5.1) draws.
    const std::string obstacles =
        "[{\"kind\": \"wall\", \"polygon\": [[0.065, 0.065], [0.1, 0.065], [0.1, 0.1], "
        "[0.065, 0.1]]}, {\"kind\": \"gate\", \"polygon\": [[0.0, 0.0], [0.055, 0.015], "
        "[0.012, 0.05]]}]";
    const FieldRaster raster =
        rasterise_classes(parse_field_spec(field_json({{"obstacles", obstacles}})), 0.01);
    const std::vector<std::string> expected = {
        "2220000000", "2222220000", "2222200000", "0222000000", "0220000000",
        "0200000000", "0000001111", "0000001111", "0000001111", "0000001111",
    };
    REQUIRE(raster.height == 10);
    REQUIRE(raster.width == 10);
    for (int y = 0; y < 10; ++y) {
        std::string row;
        for (int x = 0; x < 10; ++x) {
            row += static_cast<char>('0' + raster.classes[static_cast<std::size_t>(y * 10 + x)]);
        }
        CAPTURE(y);
        CHECK(row == expected[static_cast<std::size_t>(y)]);
    }
}

TEST_CASE("field spec: bad descriptions throw InvalidArgument naming the key") {
    struct Case {
        std::string text;
        std::string expected;  // part of the message
    };
    const std::vector<Case> cases = {
        {"{", "not valid JSON"},
        {"", "not valid JSON"},
        {field_json({{"width", "NaN"}}), "not valid JSON"},
        {"[1, 2]", "must be a JSON object"},
        {field_json({{"width", ""}}), "lacks the key(s) ['width']"},
        {field_json({{"colour", "1"}}), "unknown key(s) ['colour']"},
        {field_json({{"width", "\"wide\""}}), "width must be a real number"},
        {field_json({{"width", "true"}}), "width must be a real number"},
        {field_json({{"width", "-1"}}), "width must be positive"},
        // nlohmann/json refuses numbers beyond double (Python's json reads them as inf).
        {field_json({{"height", "1e999"}}), "number overflow parsing '1e999'"},
        {field_json({{"safety_width", "0"}}), "safety_width must be positive"},
        {field_json({{"name", "3"}}), "name must be a string"},
        {field_json({{"start", "[0.05]"}}), "start must have exactly 2 coordinates"},
        {field_json({{"start", "{\"x\": 1}"}}), "start must be a pair"},
        {field_json({{"start", "[0.05, null]"}}), "start[1] must be a real number"},
        {field_json({{"start", "[0.05, 0.2]"}}), "start (0.05, 0.2) lies outside"},
        {field_json({{"finish", "[[0, 0]]"}}), "finish must be a pair of points"},
        {field_json({{"finish", "[[0, 0], [0, \"a\"]]"}}), "finish[1][1] must be a real number"},
        {field_json({{"finish", "[[0, 0], [0, 0]]"}}), "finish endpoints must differ"},
        {field_json({{"finish", "[[0, 0], [0.2, 0]]"}}), "finish[1] (0.2, 0) lies outside"},
        {field_json({{"obstacles", "{}"}}), "obstacles must be a list"},
        {field_json({{"obstacles", "[3]"}}), "obstacles[0] must be an object"},
        {field_json({{"obstacles", "[{\"kind\": \"wall\"}]"}}), "obstacles[0] must have exactly the keys"},
        {field_json({{"obstacles", obstacle_json("tree", "[[0, 0], [0.01, 0], [0, 0.01]]")}}),
         "obstacles[0].kind"},
        {field_json({{"obstacles", "[{\"kind\": 1, \"polygon\": [[0, 0], [0.01, 0], [0, 0.01]]}]"}}),
         "obstacles[0].kind must be a string"},
        {field_json({{"obstacles", obstacle_json("wall", "[[0, 0], [0.01, 0]]")}}),
         "obstacles[0].polygon must have at least 3 vertices"},
        {field_json({{"obstacles", obstacle_json("wall", "\"square\"")}}),
         "obstacles[0].polygon must be a list"},
        {field_json({{"obstacles", obstacle_json("wall", "[[0, 0], [0.01, 0, 1], [0, 0.01]]")}}),
         "obstacles[0].polygon[1] must have exactly 2 coordinates"},
        {field_json({{"obstacles", obstacle_json("gate", "[[0, 0], [0.01, 0], [0, \"x\"]]")}}),
         "obstacles[0].polygon[2][1] must be a real number"},
        {field_json({{"obstacles", obstacle_json("hole", "[[0, 0], [0.01, 0], [0, 0.5]]")}}),
         "obstacles[0] (hole) has vertices outside"},
    };
    for (const Case& c : cases) {
        CAPTURE(c.text);
        CHECK_THROWS_WITH_AS((void)parse_field_spec(c.text), doctest::Contains(c.expected.c_str()),
                             InvalidArgument);
    }
    // A field without obstacles is valid.
    CHECK(parse_field_spec(field_json({{"obstacles", "[]"}})).obstacles.empty());
}

TEST_CASE("field spec: unreadable files and bad resolutions throw InvalidArgument") {
    CHECK_THROWS_WITH_AS((void)load_field_spec("/nonexistent/field.json"),
                         doctest::Contains("/nonexistent/field.json"), InvalidArgument);
    CHECK_THROWS_WITH_AS((void)load_field_spec("/"), doctest::Contains("directory"),
                         InvalidArgument);
    const FieldSpec spec = parse_field_spec(field_json());
    CHECK_THROWS_WITH_AS((void)rasterise_classes(spec, 0.0), doctest::Contains("resolution"),
                         InvalidArgument);
    CHECK_THROWS_WITH_AS((void)rasterise_classes(spec, -0.01), doctest::Contains("resolution"),
                         InvalidArgument);
    CHECK_THROWS_WITH_AS((void)rasterise_classes(spec, 1.0), doctest::Contains("too coarse"),
                         InvalidArgument);
    CHECK_THROWS_WITH_AS((void)rasterise_classes(spec, 1e-9),
                         doctest::Contains("above the limit of 67108864 (kMaxMapPixels"),
                         InvalidArgument);
    CHECK_THROWS_AS((void)to_problem(spec, 0.0), InvalidArgument);
}

TEST_CASE("field spec: specs built in C++ are validated before drawing") {
    FieldSpec spec = parse_field_spec(field_json());
    CHECK_NOTHROW(validate_field_spec(spec));
    FieldSpec empty_polygon = spec;
    empty_polygon.obstacles[0].polygon.clear();
    CHECK_THROWS_WITH_AS((void)rasterise_classes(empty_polygon, 0.01),
                         doctest::Contains("obstacles[0].polygon must have at least 3"),
                         InvalidArgument);
    FieldSpec outside = spec;
    outside.obstacles[0].polygon[2] = Vec2(5.0, 0.05);
    CHECK_THROWS_WITH_AS((void)rasterise(outside, 0.01), doctest::Contains("outside"),
                         InvalidArgument);
    FieldSpec not_finite = spec;
    not_finite.start = Vec2(std::nan(""), 0.0);
    CHECK_THROWS_WITH_AS((void)to_problem(not_finite, 0.01), doctest::Contains("start[0]"),
                         InvalidArgument);
    FieldSpec unknown_kind = spec;
    unknown_kind.obstacles[0].kind = "tree";
    CHECK_THROWS_WITH_AS(validate_field_spec(unknown_kind), doctest::Contains("obstacles[0].kind"),
                         InvalidArgument);
    FieldSpec no_size = spec;
    no_size.width = 0.0;
    CHECK_THROWS_WITH_AS(validate_field_spec(no_size), doctest::Contains("width"),
                         InvalidArgument);
}
