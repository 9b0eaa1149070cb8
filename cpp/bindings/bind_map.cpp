// Bindings of the map, the problem and colour segmentation.
#include <array>

#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "common.hpp"
#include "hpso/describe.hpp"
#include "hpso/limits.hpp"
#include "hpso/map.hpp"
#include "hpso/problem.hpp"
#include "hpso/segmentation.hpp"
#include "reflect.hpp"

namespace py = pybind11;
using namespace pybind11::literals;
using namespace hpso;
using hpso::bindings::Arguments;
using hpso::bindings::as_byte_array;
using hpso::bindings::bind_config;
using hpso::bindings::keep_alive;
using hpso::bindings::readonly_view;

namespace {

ObstacleMap map_from_array(const py::array& bitmap, double resolution, MapEdge edge,
                           const std::array<double, 3>& origin) {
    const MapOrigin placed{origin[0], origin[1], origin[2]};
    py::array bytes = as_byte_array(bitmap, "bitmap", 2);
    const auto height = bytes.shape(0), width = bytes.shape(1);
    if (height < 1 || width < 1) {
        throw py::value_error("bitmap must not be empty, got shape (" + std::to_string(height) +
                              ", " + std::to_string(width) + ")");
    }
    // as_byte_array checked the size against kMaxMapPixels, so the casts below are exact.
    const auto* data = static_cast<const std::uint8_t*>(bytes.data());
    auto owner = keep_alive(bytes);
    py::gil_scoped_release release;
    return ObstacleMap(data, static_cast<int>(height), static_cast<int>(width),
                       static_cast<std::ptrdiff_t>(width), resolution, std::move(owner), edge)
        .with_origin(placed);
}

Segment segment_from(const Vec2& a, const std::optional<Vec2>& b) { return {a, b.value_or(a)}; }

}  // namespace

void bind_map(py::module_& m) {
    // The resource policy's limits (hpso/limits.hpp), so that Python checks and messages
    // quote the same figures.
    m.attr("MAX_MAP_PIXELS") = kMaxMapPixels;
    m.attr("MAX_PATH_VERTICES") = kMaxPathVertices;
    m.attr("MAX_SWARM_POINTS") = kMaxSwarmPoints;
    m.attr("MAX_HISTORY_ROWS") = kMaxHistoryRows;
    m.attr("MAX_SNAPSHOT_POINTS") = kMaxSnapshotPoints;
    m.attr("MAX_REFINE_SAMPLES") = kMaxRefineSamples;
    py::class_<Obstacle>(m, "Obstacle", "One 8-connected obstacle of an ObstacleMap.")
        .def_readonly("label", &Obstacle::label, "Label in ObstacleMap.labels (1-based).")
        .def_readonly("area", &Obstacle::area, "A_I: pixel count (eq. 4).")
        .def_property_readonly(
            "centroid", [](const Obstacle& o) { return o.centroid; },
            "(x_I, y_I): mean pixel centre (eq. 1).")
        .def_property_readonly(
            "bbox", [](const Obstacle& o) { return py::make_tuple(o.x, o.y, o.width, o.height); },
            "Bounding box (x, y, width, height) in pixels.")
        .def("__repr__", [](const Obstacle& value) { return to_string(value); });

    py::enum_<MapEdge>(m, "MapEdge", "What lies beyond a map's edge.")
        .value("OBSTACLE", MapEdge::Obstacle,
               "A ring of obstacles: safety regions may not reach past the edge.")
        .value("FREE", MapEdge::Free, "Nothing: only a path's vertices stay in the map.");

    py::class_<ObstacleMap>(m, "ObstacleMap",
                            "An obstacle bitmap (0 free, nonzero obstacle) with its connected\n"
                            "components (8-connected) and Euclidean distance map.\n\n"
                            "A C-contiguous uint8 array is viewed without copying and kept\n"
                            "alive by the map; do not modify it afterwards (the derived data\n"
                            "would go stale). Other layouts and bool arrays are copied.")
        .def(py::init(&map_from_array), "bitmap"_a, "resolution"_a = 0.01,
             py::arg_v("edge", MapEdge::Obstacle, "MapEdge.OBSTACLE"), "origin"_a = std::array<double, 3>{0.0, 0.0, 0.0},
             "bitmap: uint8 or bool array (H, W); resolution: metres per pixel; edge: what\n"
             "lies beyond the map's edge (an obstacle unless MapEdge.FREE); origin: (x, y,\n"
             "yaw) of the lower-left corner of the lower-left cell in the world frame (ROS\n"
             "map_server), carried for hpso_cpp.frames.")
        .def_property_readonly("height", &ObstacleMap::height)
        .def_property_readonly("width", &ObstacleMap::width)
        .def_property_readonly("shape", [](const ObstacleMap& map) {
            return py::make_tuple(map.height(), map.width());
        })
        .def_property_readonly("resolution", &ObstacleMap::resolution, "Metres per pixel.")
        .def_property_readonly("edge", &ObstacleMap::edge, "What lies beyond the map's edge.")
        .def("with_edge", &ObstacleMap::with_edge, "edge"_a,
             "A map of the same obstacles with another rule beyond the edge.",
             py::call_guard<py::gil_scoped_release>())
        .def_property_readonly(
            "origin",
            [](const ObstacleMap& map) {
                const MapOrigin& o = map.origin();
                return py::make_tuple(o.x, o.y, o.yaw);
            },
            "(x, y, yaw): the world pose of the lower-left corner of the lower-left cell.")
        .def(
            "with_origin",
            [](const ObstacleMap& map, const std::array<double, 3>& origin) {
                return map.with_origin({origin[0], origin[1], origin[2]});
            },
            "origin"_a, "The same map (data shared) placed at origin (x, y, yaw).")
        .def_property_readonly("obstacles", &ObstacleMap::obstacles,
                               "Obstacles in label order.")
        .def_property_readonly("obstacle_pixels", &ObstacleMap::obstacle_pixels)
        .def_property_readonly(
            "bitmap",
            [](py::object self) {
                const auto& map = self.cast<const ObstacleMap&>();
                return readonly_view(map.data(), {map.height(), map.width()}, self);
            },
            "The bitmap (read-only view, uint8 (H, W)).")
        .def_property_readonly(
            "labels",
            [](py::object self) {
                const auto& map = self.cast<const ObstacleMap&>();
                return readonly_view(map.labels().data(), {map.height(), map.width()}, self);
            },
            "Component labels, int32 (H, W): 0 free, k for obstacles[k - 1].")
        .def_property_readonly(
            "distance",
            [](py::object self) {
                const auto& map = self.cast<const ObstacleMap&>();
                return readonly_view(map.distance().data(), {map.height(), map.width()}, self);
            },
            "Euclidean distance in pixels to the nearest obstacle pixel, float32 (H, W);\n"
            "0 on obstacles. With edge OBSTACLE the pixel centres just beyond the edge count\n"
            "as obstacles; with FREE a map without obstacles is inf everywhere.")
        .def("occupied", &ObstacleMap::occupied, "x"_a, "y"_a,
             "True when pixel (x, y) is inside the map and an obstacle.")
        .def("__repr__", [](const ObstacleMap& value) { return to_string(value); });

    py::class_<Segment>(m, "Segment", "A straight segment from a to b in pixels; b = a is a point.")
        .def(py::init(&segment_from), "a"_a, "b"_a = py::none())
        .def_readwrite("a", &Segment::a)
        .def_readwrite("b", &Segment::b)
        .def_property_readonly("length", &Segment::length)
        .def("at", &Segment::at, "t"_a, "The point a + t (b - a).")
        .def("__repr__", [](const Segment& value) { return to_string(value); });

    py::class_<Problem>(m, "Problem",
                        "A planning problem in pixels: map, start segment, finish segment and\n"
                        "the robot's safety width w. Validated on construction.")
        .def(py::init([](const ObstacleMap& map, const Segment& start, const Segment& finish,
                         double safety_width) {
                 Problem p{map, start, finish, safety_width};
                 p.validate();
                 return p;
             }),
             "map"_a, "start"_a, "finish"_a, "safety_width"_a)
        .def_static(
            "with_default_segments",
            [](const ObstacleMap& map, double safety_width) {
                Problem p = Problem::with_default_segments(map, safety_width);
                p.validate();
                return p;
            },
            "map"_a, "safety_width"_a, "Start on the bottom edge, finish on the top edge.")
        .def_readonly("map", &Problem::map)
        .def_readonly("start", &Problem::start)
        .def_readonly("finish", &Problem::finish)
        .def_readonly("safety_width_px", &Problem::safety_width,
                      "The robot's safety width w, pixels.")
        .def_readonly("safety_width", &Problem::safety_width,
                      "The same as safety_width_px (the name it had first).")
        .def("__repr__", [](const Problem& value) { return to_string(value); });

    py::enum_<ObstacleClass>(m, "ObstacleClass", "FIRA obstacle classes.")
        .value("NONE", ObstacleClass::None)
        .value("WALL", ObstacleClass::Wall)
        .value("GATE", ObstacleClass::Gate)
        .value("HOLE", ObstacleClass::Hole);

    bind_config<HsvRange>(m, "An inclusive box in OpenCV HSV (H 0-179, S, V 0-255).",
                          Arguments::Positional);
    bind_config<ColourClass>(m, "An obstacle class and the HSV boxes selecting it.",
                             Arguments::Positional);
    bind_config<SegmentationConfig>(m, "Colour classes (checked in order) and clean-up radii.",
                                    Arguments::KeywordOnly)
        .def_static("fira_colours", &SegmentationConfig::fira_colours,
                    "The default classes: blue walls, red gate, yellow hole.");

    py::class_<SegmentationResult>(m, "SegmentationResult")
        .def_property_readonly(
            "mask",
            [](py::object self) {
                const auto& r = self.cast<const SegmentationResult&>();
                return readonly_view(r.mask.data(), {r.height, r.width}, self);
            },
            "uint8 (H, W): 1 obstacle, 0 free.")
        .def_property_readonly(
            "class_map",
            [](py::object self) {
                const auto& r = self.cast<const SegmentationResult&>();
                return readonly_view(r.class_map.data(), {r.height, r.width}, self);
            },
            "uint8 (H, W) ObstacleClass ids.")
        .def_readonly("obstacle_classes", &SegmentationResult::obstacle_classes,
                      "Class of each obstacle, in ObstacleMap(mask).obstacles order.");

    m.def(
        "segment_colours",
        [](const py::array& image, const SegmentationConfig& config) {
            py::array bytes = as_byte_array(image, "image", 3, /*channels=*/3);
            if (bytes.shape(0) < 1 || bytes.shape(1) < 1) {
                throw py::value_error("image must not be empty");
            }
            // as_byte_array checked the size against kMaxMapPixels, so the casts are exact.
            const auto h = static_cast<int>(bytes.shape(0)), w = static_cast<int>(bytes.shape(1));
            const auto* data = static_cast<const std::uint8_t*>(bytes.data());
            py::gil_scoped_release release;
            return segment_colours(data, h, w, 3 * static_cast<std::ptrdiff_t>(w), config);
        },
        "image"_a, py::arg_v("config", SegmentationConfig{}, "SegmentationConfig()"),
        "Segments a BGR image (uint8 (H, W, 3)) into obstacle classes by HSV ranges.");
}
