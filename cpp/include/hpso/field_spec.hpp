//! \file field_spec.hpp
//! FIRA field descriptions in metres, read from the package's JSON, and their raster.
//!
//! A field lists its obstacles as polygons in field coordinates: metres, origin at the
//! top-left corner of the map, x to the right and y down, like the pixel grid. A point in
//! metres lies at pixel coordinates `m / resolution - 0.5`, so pixel (c, r) covers
//! [c res, (c + 1) res) x [r res, (r + 1) res). This is the C++ twin of the Python module
//! hpso_cpp.fields: it accepts the same JSON and draws the same pixels, so the benchmark can
//! plan on a field without Python.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "hpso/map.hpp"
#include "hpso/problem.hpp"
#include "hpso/types.hpp"

namespace hpso {

//! Fractional bits of the fixed-point vertices handed to cv::fillPoly (Python's
//! fields.SUBPIXEL_SHIFT).
inline constexpr int kFieldSubpixelShift = 8;

//! One obstacle of a field: its kind ("wall", "gate" or "hole") and its outline in metres,
//! at least 3 vertices (x, y).
struct FieldObstacle {
    std::string kind;
    std::vector<Vec2> polygon;
};

//! A validated field in metres: every size positive, every point and vertex finite and
//! inside [0, width] x [0, height], the finish endpoints distinct.
struct FieldSpec {
    std::string name;             //!< human-readable identifier
    double width = 0.0;           //!< map size along x, metres
    double height = 0.0;          //!< map size along y, metres
    Vec2 start = Vec2::Zero();    //!< start point, metres
    Segment finish;               //!< finish line, metres
    double safety_width = 0.0;    //!< robot width, metres
    std::vector<FieldObstacle> obstacles;  //!< in drawing order: later ones own overlaps
};

//! Class-map value of an obstacle kind: 1 wall, 2 gate, 3 hole (as ObstacleClass and
//! Python's fields.CLASS_IDS). Throws InvalidArgument for any other kind.
[[nodiscard]] std::uint8_t field_class_id(const std::string& kind);

//! Parses and validates a field description, the JSON object that Python's
//! fields.field_from_dict reads: exactly the keys name, width, height, start, finish,
//! safety_width and obstacles (each obstacle exactly kind and polygon).
//!
//! Throws InvalidArgument on malformed JSON and on every check field_from_dict makes: a key
//! missing or unknown, a value of the wrong JSON type, a non-finite number, a size that is
//! not positive, a point or polygon of the wrong length, fewer than 3 vertices, an unknown
//! kind, equal finish endpoints, a point or vertex outside the map. The message names the
//! offending key, e.g. "obstacles[2].polygon[1][0]". Python's fields.field_from_json takes
//! its verdict from this function, and field_from_dict applies the same schema to a parsed
//! object (a coordinate is a number, never a bool or a string). One difference in wording:
//! NaN, Infinity and numbers beyond double range are malformed JSON here (Python's json reads
//! them and field_from_dict then rejects them as not finite), so that message names the
//! position in the text rather than the key.
[[nodiscard]] FieldSpec parse_field_spec(const std::string& json_text);

//! Throws InvalidArgument naming the member unless `spec` holds what parse_field_spec
//! guarantees: positive finite sizes, finite points inside the map, distinct finish endpoints,
//! known kinds and polygons of at least 3 finite vertices inside the map. For specs built in
//! C++; rasterise_classes, rasterise and to_problem call it first.
void validate_field_spec(const FieldSpec& spec);

//! Reads the file at `json_path` and parses it with parse_field_spec. Throws InvalidArgument,
//! its message starting with the path, when the file cannot be read or is not a valid field.
[[nodiscard]] FieldSpec load_field_spec(const std::string& json_path);

//! Raster size of a field at `resolution` metres per pixel: H = floor(height / res + 0.5),
//! W = floor(width / res + 0.5), as Python's Field.shape.
struct FieldRaster {
    int height = 0;
    int width = 0;
    //! H x W row-major class map: 0 free, else field_class_id of the obstacle drawn last there.
    std::vector<std::uint8_t> classes;

    //! The H x W obstacle bitmap: 1 where classes is nonzero, else 0.
    [[nodiscard]] std::vector<std::uint8_t> bitmap() const;
};

//! Draws the obstacles of `spec` in order, pixel for pixel what Python's Field.rasterise draws
//! with the OpenCV of current pip wheels (>= 4.11): vertices converted as Field.to_pixels,
//! rounded half to even (numpy's rint) to kFieldSubpixelShift fractional bits, and filled by
//! the rule of cv::fillPoly with LINE_8 and that shift. Each vertex then snaps to its nearest
//! pixel centre, the outline between them is drawn as 8-connected lines and the rows between
//! are filled, so thin walls never vanish. The fill is implemented here rather than called:
//! the system OpenCV (4.6 on Debian 12) follows an older rule that differs by a few edge pixels.
//!
//! Throws InvalidArgument when `resolution` is not positive and finite, so coarse that the
//! raster would be empty, or so fine that the raster or its fixed-point vertices would
//! overflow 32-bit integers.
[[nodiscard]] FieldRaster rasterise_classes(const FieldSpec& spec, double resolution = 0.01);

//! The obstacle map of `spec` at `resolution` m/px: rasterise_classes(...).bitmap().
[[nodiscard]] ObstacleMap rasterise(const FieldSpec& spec, double resolution = 0.01);

//! Python's fields.Field.to_pixels for one point: p / resolution - 0.5 in both coordinates.
[[nodiscard]] Vec2 field_to_pixels(const Vec2& metres, double resolution);

//! The planning problem of `spec` at `resolution`, as Python's api.problem_from_field: the
//! raster as map, the start point as a degenerate segment and the finish line, both in pixels
//! and clamped to [0, W - 1] x [0, H - 1] (a line drawn to the field's edge ends half a pixel
//! beyond the outermost pixel centre), and safety width safety_width / resolution pixels.
[[nodiscard]] Problem to_problem(const FieldSpec& spec, double resolution = 0.01);

}  // namespace hpso
