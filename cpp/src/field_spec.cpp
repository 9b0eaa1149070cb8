// Field descriptions: JSON parsing and validation (nlohmann/json), rasterising and the
// planning problem. Mirrors python/hpso_cpp/fields.py and api.problem_from_field; a change to
// either side must be made to both.
//
// The polygon fill is our own, not cv::fillPoly: the Python package draws with the OpenCV of
// its pip wheel and the C++ core links the system's, and the two versions fill the edge
// pixels of a polygon differently. fill_polygon below implements the rule of the wheel's
// OpenCV (LINE_8 outline plus scanline spans inside it), so both sides give the same raster
// whatever OpenCV the core is linked with; tests/test_field_spec.py checks it pixel for pixel
// against cv2.fillPoly on random fields.
#include "hpso/field_spec.hpp"
#include "hpso/limits.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <utility>

namespace hpso {

namespace {

using Json = nlohmann::json;

const std::set<std::string> kFieldKeys = {"name",   "width",        "height",   "start",
                                          "finish", "safety_width", "obstacles"};
const std::set<std::string> kObstacleKeys = {"kind", "polygon"};

[[noreturn]] void fail(const std::string& message) { throw InvalidArgument(message); }

// "['a', 'b']": key names as Python prints a sorted list of them.
std::string key_list(const std::set<std::string>& keys) {
    std::string text = "[";
    for (const auto& key : keys) text += (text.size() > 1 ? ", '" : "'") + key + "'";
    return text + "]";
}

std::string number_text(double value) {
    std::ostringstream os;
    os << value;
    return os.str();
}

// A finite JSON number (not a boolean), else InvalidArgument naming `name`.
double finite_number(const Json& value, const std::string& name) {
    if (!value.is_number()) {
        fail(name + " must be a real number, got " + std::string(value.type_name()));
    }
    const double number = value.get<double>();
    if (!std::isfinite(number)) fail(name + " must be finite, got " + number_text(number));
    return number;
}

void require_positive(double number, const std::string& name) {
    require_finite(number, name);
    if (!(number > 0.0)) fail(name + " must be positive, got " + number_text(number));
}

double positive_number(const Json& value, const std::string& name) {
    const double number = finite_number(value, name);
    require_positive(number, name);
    return number;
}

// A point [x, y] of finite numbers.
Vec2 point(const Json& value, const std::string& name) {
    if (!value.is_array()) {
        fail(name + " must be a pair of numbers [x, y], got " + std::string(value.type_name()));
    }
    if (value.size() != 2) {
        fail(name + " must have exactly 2 coordinates, got " + std::to_string(value.size()));
    }
    return {finite_number(value[0], name + "[0]"), finite_number(value[1], name + "[1]")};
}

FieldObstacle obstacle(const Json& item, const std::string& name) {
    if (!item.is_object()) {
        fail(name + " must be an object, got " + std::string(item.type_name()));
    }
    std::set<std::string> keys;
    for (const auto& entry : item.items()) keys.insert(entry.key());
    if (keys != kObstacleKeys) {
        fail(name + " must have exactly the keys " + key_list(kObstacleKeys) + ", got " +
             key_list(keys));
    }
    FieldObstacle result;
    const Json& kind = item.at("kind");
    if (!kind.is_string()) {
        fail(name + ".kind must be a string, got " + std::string(kind.type_name()));
    }
    result.kind = kind.get<std::string>();
    try {
        (void)field_class_id(result.kind);
    } catch (const InvalidArgument& error) {
        fail(name + ".kind: " + error.what());
    }
    const Json& polygon = item.at("polygon");
    const std::string polygon_name = name + ".polygon";
    if (!polygon.is_array()) {
        fail(polygon_name + " must be a list of points [[x, y], ...], got " +
             std::string(polygon.type_name()));
    }
    result.polygon.reserve(polygon.size());
    for (std::size_t k = 0; k < polygon.size(); ++k) {
        result.polygon.push_back(point(polygon[k], polygon_name + "[" + std::to_string(k) + "]"));
    }
    if (result.polygon.size() < 3) {
        fail(polygon_name + " must have at least 3 vertices, got " +
             std::to_string(result.polygon.size()));
    }
    return result;
}

// Inside the closed rectangle [0, width] x [0, height], as Field.__post_init__ checks.
bool inside(const Vec2& p, double width, double height) {
    return p.x() >= 0.0 && p.x() <= width && p.y() >= 0.0 && p.y() <= height;
}

std::string point_text(const Vec2& p) {
    return "(" + number_text(p.x()) + ", " + number_text(p.y()) + ")";
}

FieldSpec field_from_json(const Json& d) {
    if (!d.is_object()) {
        fail("field description must be a JSON object, got " + std::string(d.type_name()));
    }
    std::set<std::string> keys;
    for (const auto& entry : d.items()) keys.insert(entry.key());
    std::set<std::string> missing, unknown;
    std::set_difference(kFieldKeys.begin(), kFieldKeys.end(), keys.begin(), keys.end(),
                        std::inserter(missing, missing.end()));
    std::set_difference(keys.begin(), keys.end(), kFieldKeys.begin(), kFieldKeys.end(),
                        std::inserter(unknown, unknown.end()));
    if (!missing.empty()) fail("field description lacks the key(s) " + key_list(missing));
    if (!unknown.empty()) fail("field description has unknown key(s) " + key_list(unknown));

    FieldSpec spec;
    const Json& obstacles = d.at("obstacles");
    if (!obstacles.is_array()) {
        fail("obstacles must be a list of {\"kind\": ..., \"polygon\": ...} objects, got " +
             std::string(obstacles.type_name()));
    }
    for (std::size_t i = 0; i < obstacles.size(); ++i) {
        spec.obstacles.push_back(obstacle(obstacles[i], "obstacles[" + std::to_string(i) + "]"));
    }
    const Json& finish = d.at("finish");
    if (!finish.is_array() || finish.size() != 2) {
        fail("finish must be a pair of points [[x0, y0], [x1, y1]]");
    }
    spec.start = point(d.at("start"), "start");
    spec.finish = Segment{point(finish[0], "finish[0]"), point(finish[1], "finish[1]")};
    const Json& name = d.at("name");
    if (!name.is_string()) fail("name must be a string, got " + std::string(name.type_name()));
    spec.name = name.get<std::string>();
    spec.width = positive_number(d.at("width"), "width");
    spec.height = positive_number(d.at("height"), "height");
    if (spec.finish.a == spec.finish.b) fail("finish endpoints must differ");
    spec.safety_width = positive_number(d.at("safety_width"), "safety_width");

    validate_field_spec(spec);  // the rest: points and vertices inside the map
    return spec;
}

// ---- polygon fill ------------------------------------------------------------------------

static_assert((-3 >> 1) == -2, "right shifts of negative integers must round down");

constexpr int kEdgeShift = 16;  // fractional bits of the scanline edges' x
constexpr std::int64_t kEdgeOne = std::int64_t{1} << kEdgeShift;

struct PixelPoint {
    std::int64_t x = 0, y = 0;
};

// An H x W byte raster, row-major.
struct Canvas {
    int height = 0, width = 0;
    std::uint8_t* data = nullptr;

    [[nodiscard]] bool contains(const PixelPoint& p) const {
        return p.x >= 0 && p.y >= 0 && p.x < width && p.y < height;
    }
    void set(std::int64_t x, std::int64_t y, std::uint8_t value) const {
        data[static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
             static_cast<std::size_t>(x)] = value;
    }
};

// Outcode of a point against the raster [0, right] x [0, bottom]: bit 0 left of it, 1 right,
// 2 above, 3 below.
int outcode(const PixelPoint& p, std::int64_t right, std::int64_t bottom) {
    return (p.x < 0 ? 1 : 0) | (p.x > right ? 2 : 0) | (p.y < 0 ? 4 : 0) | (p.y > bottom ? 8 : 0);
}

// Moves the endpoints of segment p-q onto the raster's border where they lie outside it, the
// way OpenCV's clipLine does: first onto the top or bottom row, then onto the left or right
// column, intercepts computed in double precision and truncated towards zero. Returns whether
// the segment meets the raster; p and q may have moved even when it does not.
bool clip_to_raster(const Canvas& canvas, PixelPoint& p, PixelPoint& q) {
    const std::int64_t right = canvas.width - 1, bottom = canvas.height - 1;
    int code_p = outcode(p, right, bottom), code_q = outcode(q, right, bottom);
    const auto intercept = [](std::int64_t to, std::int64_t from, std::int64_t run,
                              std::int64_t rise) {
        return static_cast<std::int64_t>(static_cast<double>(to - from) *
                                         static_cast<double>(run) / static_cast<double>(rise));
    };
    if ((code_p & code_q) == 0 && (code_p | code_q) != 0) {
        if (code_p & 12) {
            const std::int64_t row = code_p < 8 ? 0 : bottom;
            p.x += intercept(row, p.y, q.x - p.x, q.y - p.y);
            p.y = row;
            code_p = outcode(p, right, bottom) & 3;
        }
        if (code_q & 12) {
            const std::int64_t row = code_q < 8 ? 0 : bottom;
            q.x += intercept(row, q.y, q.x - p.x, q.y - p.y);
            q.y = row;
            code_q = outcode(q, right, bottom) & 3;
        }
        if ((code_p & code_q) == 0 && (code_p | code_q) != 0) {
            if (code_p) {
                const std::int64_t column = code_p == 1 ? 0 : right;
                p.y += intercept(column, p.x, q.y - p.y, q.x - p.x);
                p.x = column;
                code_p = 0;
            }
            if (code_q) {
                const std::int64_t column = code_q == 1 ? 0 : right;
                q.y += intercept(column, q.x, q.y - p.y, q.x - p.x);
                q.x = column;
                code_q = 0;
            }
        }
    }
    return (code_p | code_q) == 0;
}

// The 8-connected Bresenham line between pixel centres a and b, clipped to the canvas, walked
// as OpenCV's LineIterator walks it: from the left end (from a when both share a column),
// one pixel per step along the major axis, a minor-axis step whenever the error turns
// negative.
void draw_line(const Canvas& canvas, PixelPoint a, PixelPoint b, std::uint8_t value) {
    if (!canvas.contains(a) || !canvas.contains(b)) {
        if (!clip_to_raster(canvas, a, b)) return;
    }
    if (b.x < a.x) std::swap(a, b);
    const std::int64_t run = b.x - a.x;
    const std::int64_t rise = b.y >= a.y ? b.y - a.y : a.y - b.y;
    const std::int64_t y_step = b.y >= a.y ? 1 : -1;
    const bool steep = rise > run;
    const std::int64_t major = steep ? rise : run, minor = steep ? run : rise;
    std::int64_t error = major - 2 * minor;
    std::int64_t x = a.x, y = a.y;
    for (std::int64_t i = 0; i <= major; ++i) {
        canvas.set(x, y, value);
        const bool minor_step = error < 0;
        error -= 2 * minor;
        if (minor_step) error += 2 * major;
        if (steep) {
            y += y_step;
            if (minor_step) x += 1;
        } else {
            x += 1;
            if (minor_step) y += y_step;
        }
    }
}

// A polygon edge for the scanline fill: rows [y0, y1), x (16.16 fixed point) at row y0 and
// its change per row.
struct ScanEdge {
    std::int64_t y0 = 0, y1 = 0, x = 0, dx = 0;
};

// Fills the polygon with vertices in fixed point (kFieldSubpixelShift fractional bits) as
// OpenCV >= 4.11 fillPoly does with LINE_8: every vertex is rounded to its nearest pixel
// (halves up), the outline between the rounded vertices is drawn as 8-connected lines, and on
// each row the pixels between pairs of edge crossings (sorted by x, even-odd rule) are set,
// from the first pixel at or right of the left crossing to the last at or left of the right
// one. Edges run between the rounded (and, off the canvas, clipped) vertices, over the rows
// [top, bottom) of their rounded ends.
void fill_polygon(const Canvas& canvas, const std::vector<PixelPoint>& fixed_vertices,
                  std::uint8_t value) {
    const std::size_t n = fixed_vertices.size();
    const std::int64_t fraction_one = std::int64_t{1} << kFieldSubpixelShift;
    const auto rounded = [&](const PixelPoint& v) {
        return PixelPoint{(v.x + fraction_one / 2) >> kFieldSubpixelShift,
                          (v.y + fraction_one / 2) >> kFieldSubpixelShift};
    };
    std::vector<ScanEdge> edges;
    edges.reserve(n);
    PixelPoint previous = rounded(fixed_vertices[n - 1]);
    for (std::size_t i = 0; i < n; ++i) {
        const PixelPoint current = rounded(fixed_vertices[i]);
        PixelPoint from = previous, to = current;  // clipped below where off the canvas
        previous = current;
        draw_line(canvas, from, to, value);
        const std::int64_t from_y = from.y, to_y = to.y;  // the edge's rows stay unclipped
        if (from_y == to_y) continue;  // horizontal: the outline covers it
        // Off the canvas the edge follows the clipped outline.
        std::int64_t from_row = from_y, to_row = to_y;
        if (!canvas.contains(from) || !canvas.contains(to)) {
            clip_to_raster(canvas, from, to);
            if (from.y != to.y) {
                from_row = from.y;
                to_row = to.y;
            }
        }
        const std::int64_t from_x = from.x * kEdgeOne, to_x = to.x * kEdgeOne;
        ScanEdge edge;
        edge.dx = (to_x - from_x) / (to_row - from_row);  // truncated towards zero, as OpenCV
        if (from_y < to_y) {
            edge.y0 = from_y;
            edge.y1 = to_y;
            edge.x = from_x + (from_y - from_row) * edge.dx;
        } else {
            edge.y0 = to_y;
            edge.y1 = from_y;
            edge.x = to_x + (to_y - to_row) * edge.dx;
        }
        edges.push_back(edge);
    }
    if (edges.size() < 2) return;

    std::int64_t row_min = edges[0].y0, row_max = edges[0].y1;
    for (const ScanEdge& e : edges) {
        row_min = std::min(row_min, e.y0);
        row_max = std::max(row_max, e.y1);
    }
    std::vector<std::int64_t> crossings;
    for (std::int64_t y = std::max<std::int64_t>(row_min, 0);
         y < std::min<std::int64_t>(row_max, canvas.height); ++y) {
        crossings.clear();
        for (const ScanEdge& e : edges) {
            if (e.y0 <= y && y < e.y1) crossings.push_back(e.x + (y - e.y0) * e.dx);
        }
        std::sort(crossings.begin(), crossings.end());
        for (std::size_t k = 0; k + 1 < crossings.size(); k += 2) {
            const std::int64_t first = (crossings[k] + kEdgeOne - 1) >> kEdgeShift;
            const std::int64_t last = crossings[k + 1] >> kEdgeShift;
            for (std::int64_t x = std::max<std::int64_t>(first, 0);
                 x <= std::min<std::int64_t>(last, canvas.width - 1); ++x) {
                canvas.set(x, y, value);
            }
        }
    }
}

}  // namespace

void validate_field_spec(const FieldSpec& spec) {
    require_positive(spec.width, "width");
    require_positive(spec.height, "height");
    const std::pair<const char*, Vec2> points[] = {
        {"start", spec.start}, {"finish[0]", spec.finish.a}, {"finish[1]", spec.finish.b}};
    for (const auto& [label, p] : points) {
        require_finite(p.x(), std::string(label) + "[0]");
        require_finite(p.y(), std::string(label) + "[1]");
    }
    if (spec.finish.a == spec.finish.b) fail("finish endpoints must differ");
    require_positive(spec.safety_width, "safety_width");
    for (std::size_t i = 0; i < spec.obstacles.size(); ++i) {
        const FieldObstacle& o = spec.obstacles[i];
        const std::string name = "obstacles[" + std::to_string(i) + "]";
        try {
            (void)field_class_id(o.kind);
        } catch (const InvalidArgument& error) {
            fail(name + ".kind: " + error.what());
        }
        if (o.polygon.size() < 3) {
            fail(name + ".polygon must have at least 3 vertices, got " +
                 std::to_string(o.polygon.size()));
        }
        for (std::size_t k = 0; k < o.polygon.size(); ++k) {
            const std::string vertex = name + ".polygon[" + std::to_string(k) + "]";
            require_finite(o.polygon[k].x(), vertex + "[0]");
            require_finite(o.polygon[k].y(), vertex + "[1]");
        }
    }
    const std::string map_text =
        number_text(spec.width) + " x " + number_text(spec.height) + " m map";
    for (const auto& [label, p] : points) {
        if (!inside(p, spec.width, spec.height)) {
            fail(std::string(label) + " " + point_text(p) + " lies outside the " + map_text);
        }
    }
    for (std::size_t i = 0; i < spec.obstacles.size(); ++i) {
        const FieldObstacle& o = spec.obstacles[i];
        for (const Vec2& v : o.polygon) {
            if (!inside(v, spec.width, spec.height)) {
                fail("obstacles[" + std::to_string(i) + "] (" + o.kind +
                     ") has vertices outside the " + map_text + ", e.g. " + point_text(v));
            }
        }
    }
}

std::uint8_t field_class_id(const std::string& kind) {
    if (kind == "wall") return 1;
    if (kind == "gate") return 2;
    if (kind == "hole") return 3;
    fail("kind must be one of ['gate', 'hole', 'wall'], got '" + kind + "'");
}

FieldSpec parse_field_spec(const std::string& json_text) {
    Json document;
    try {
        document = Json::parse(json_text);
    } catch (const Json::exception& error) {
        fail(std::string("field description is not valid JSON: ") + error.what());
    }
    return field_from_json(document);
}

FieldSpec load_field_spec(const std::string& json_path) {
    std::error_code ec;
    if (std::filesystem::is_directory(json_path, ec)) {
        fail(json_path + ": is a directory, not a field JSON file");
    }
    std::ifstream in(json_path, std::ios::binary);
    if (!in) fail(json_path + ": cannot open the field JSON file");
    std::ostringstream text;
    text << in.rdbuf();
    if (in.bad()) fail(json_path + ": cannot read the field JSON file");
    try {
        return parse_field_spec(text.str());
    } catch (const InvalidArgument& error) {
        fail(json_path + ": " + error.what());
    }
}

std::vector<std::uint8_t> FieldRaster::bitmap() const {
    std::vector<std::uint8_t> result(classes.size());
    std::transform(classes.begin(), classes.end(), result.begin(),
                   [](std::uint8_t c) { return static_cast<std::uint8_t>(c != 0); });
    return result;
}

Vec2 field_to_pixels(const Vec2& metres, double resolution) {
    // Two IEEE operations per coordinate, in numpy's order: (m / res) - 0.5.
    return {metres.x() / resolution - 0.5, metres.y() / resolution - 0.5};
}

FieldRaster rasterise_classes(const FieldSpec& spec, double resolution) {
    validate_field_spec(spec);
    require_non_negative(resolution, "resolution", /*strict=*/true);
    const double rows = std::floor(spec.height / resolution + 0.5);
    const double cols = std::floor(spec.width / resolution + 0.5);
    if (!(rows >= 1.0) || !(cols >= 1.0)) {
        fail("resolution " + number_text(resolution) + " m/px is too coarse for the map");
    }
    // The resource policy first, on doubles (rows x cols may exceed any integer type).
    require_within_limit(rows * cols, kMaxMapPixels,
                         "the field raster of " + number_text(rows) + " x " + number_text(cols) +
                             " px at resolution " + number_text(resolution) +
                             " m/px: its pixel count",
                         "kMaxMapPixels", "use a coarser resolution");
    // Vertices lie within the map, so |fixed point| <= (size + 1) * 2^shift; the pixel count
    // must fit an int for ObstacleMap.
    constexpr double kIntMax = static_cast<double>(std::numeric_limits<std::int32_t>::max());
    const double scale = static_cast<double>(1 << kFieldSubpixelShift);
    if (rows * cols > kIntMax || (std::max(rows, cols) + 1.0) * scale > kIntMax) {
        fail("resolution " + number_text(resolution) + " m/px is too fine: the " +
             number_text(rows) + " x " + number_text(cols) + " px raster is too large");
    }
    FieldRaster raster;
    raster.height = static_cast<int>(rows);
    raster.width = static_cast<int>(cols);
    raster.classes.assign(static_cast<std::size_t>(raster.height) *
                              static_cast<std::size_t>(raster.width),
                          0);
    const Canvas canvas{raster.height, raster.width, raster.classes.data()};
    std::vector<PixelPoint> fixed;
    for (const FieldObstacle& o : spec.obstacles) {
        fixed.clear();
        for (const Vec2& v : o.polygon) {
            const Vec2 px = field_to_pixels(v, resolution);
            // numpy's rint rounds halves to even, as nearbyint does in the default mode.
            fixed.push_back({static_cast<std::int64_t>(std::nearbyint(px.x() * scale)),
                             static_cast<std::int64_t>(std::nearbyint(px.y() * scale))});
        }
        fill_polygon(canvas, fixed, field_class_id(o.kind));
    }
    return raster;
}

ObstacleMap rasterise(const FieldSpec& spec, double resolution) {
    const FieldRaster raster = rasterise_classes(spec, resolution);
    return ObstacleMap::from_vector(raster.bitmap(), raster.height, raster.width, resolution);
}

Problem to_problem(const FieldSpec& spec, double resolution) {
    ObstacleMap map = rasterise(spec, resolution);
    const Vec2 upper(map.width() - 1.0, map.height() - 1.0);
    const auto clipped = [&](const Vec2& metres) {
        const Vec2 p = field_to_pixels(metres, resolution);
        return Vec2(std::clamp(p.x(), 0.0, upper.x()), std::clamp(p.y(), 0.0, upper.y()));
    };
    const Vec2 start = clipped(spec.start);
    Problem problem{std::move(map), Segment{start, start},
                    Segment{clipped(spec.finish.a), clipped(spec.finish.b)},
                    spec.safety_width / resolution};
    problem.validate();
    return problem;
}

}  // namespace hpso
