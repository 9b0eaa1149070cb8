// Bindings of the exact shortest path with clearance (the physical limit for path length).
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <string>
#include <vector>

#include "common.hpp"
#include "interruptible.hpp"
#include "hpso/describe.hpp"
#include "hpso/optimal.hpp"

namespace py = pybind11;
using namespace pybind11::literals;
using namespace hpso;
using hpso::bindings::interruptible;
using hpso::bindings::as_points;

namespace {

// A point (2,) from any array-like of numbers; TypeError or ValueError naming `name`.
Vec2 as_point(const py::handle& object, const std::string& name) {
    auto array = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(object);
    if (!array) throw py::type_error(name + " must be a point (x, y) of numbers");
    if (array.ndim() != 1 || array.shape(0) != 2) {
        throw py::value_error(name + " must have shape (2,), got " +
                              hpso::bindings::shape_string(array));
    }
    return {array.at(0), array.at(1)};
}

// A finish from a Segment, a point (2,) or a segment (2, 2).
Segment as_finish(const py::handle& object) {
    if (py::isinstance<Segment>(object)) return object.cast<Segment>();
    auto array = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(object);
    if (!array) throw py::type_error("finish must be a Segment, a point (2,) or a segment (2, 2)");
    if (array.ndim() == 1 && array.shape(0) == 2) {
        const Vec2 p(array.at(0), array.at(1));
        return {p, p};
    }
    if (array.ndim() != 2 || array.shape(0) != 2 || array.shape(1) != 2) {
        throw py::value_error("finish must be a point (2,) or a segment (2, 2), got " +
                              hpso::bindings::shape_string(array));
    }
    return {Vec2(array.at(0, 0), array.at(0, 1)), Vec2(array.at(1, 0), array.at(1, 1))};
}

std::vector<std::vector<Vec2>> as_polygons(const py::handle& object) {
    if (py::isinstance<py::str>(object) || !py::isinstance<py::sequence>(object)) {
        throw py::type_error("obstacles must be a sequence of (K, 2) vertex arrays");
    }
    std::vector<std::vector<Vec2>> polygons;
    const auto sequence = py::reinterpret_borrow<py::sequence>(object);
    for (std::size_t i = 0; i < sequence.size(); ++i) {
        const auto points = as_points(sequence[i], "obstacles[" + std::to_string(i) + "]");
        const auto view = points.unchecked<2>();
        std::vector<Vec2>& polygon = polygons.emplace_back();
        for (py::ssize_t k = 0; k < view.shape(0); ++k) {
            polygon.emplace_back(view(k, 0), view(k, 1));
        }
    }
    return polygons;
}

OptimalOptions options_with(double max_chord_error) {
    OptimalOptions options;
    options.max_chord_error = max_chord_error;
    options.validate();
    return options;
}

}  // namespace

void bind_optimal(py::module_& m) {
    py::class_<OptimalPath>(m, "OptimalPath",
                            "The shortest path with clearance r on the obstacle polygons\n"
                            "(optimal.hpp): the physical limit for path length. Read-only.")
        .def_readonly("feasible", &OptimalPath::feasible,
                      "A path exists (False too when the start violates the clearance).")
        .def_readonly("length", &OptimalPath::length,
                      "L*, pixels: exact length of segments and arcs; inf when infeasible.")
        .def_property_readonly(
            "points", [](const OptimalPath& p) { return PathPoints(p.points); },
            "The path as float64 (N, 2) pixels, arcs replaced by chords; (0, 2) when\n"
            "infeasible.")
        .def_readonly("clearance", &OptimalPath::clearance, "r as computed, pixels.")
        .def_readonly("graph_nodes", &OptimalPath::graph_nodes)
        .def_readonly("graph_edges", &OptimalPath::graph_edges)
        .def("__repr__", [](const OptimalPath& p) { return to_string(p); });

    // The raster margins of optimal.hpp, pixels.
    m.attr("RASTER_GROWTH_BOUND") = kRasterGrowthBound;
    m.attr("RASTER_COVER_BOUND") = kRasterCoverBound;
    m.attr("RASTER_SAFE_MARGIN") = kRasterSafeMargin;

    m.def(
        "shortest_path",
        [](const py::handle& obstacles, const py::handle& start, const py::handle& finish,
           double clearance, int width, int height, double max_chord_error, double inset) {
            const auto polygons = as_polygons(obstacles);
            const Vec2 start_point = as_point(start, "start");
            const Segment finish_segment = as_finish(finish);
            const OptimalOptions options = options_with(max_chord_error);
            return interruptible([&] {
                return shortest_path(polygons, start_point, finish_segment, clearance, width,
                                     height, options, inset);
            });
        },
        "obstacles"_a, "start"_a, "finish"_a, "clearance"_a, "width"_a, "height"_a,
        py::kw_only(), "max_chord_error"_a = OptimalOptions{}.max_chord_error, "inset"_a = 0.0,
        "The shortest path from `start` (x, y) to `finish` (a point or a segment (2, 2)) that\n"
        "keeps `clearance` pixels from every polygon of `obstacles` (a sequence of (K, 2)\n"
        "arrays, K >= 3, pixels) and stays in [inset, width - 1 - inset] x [inset,\n"
        "height - 1 - inset]. Computed\n"
        "exactly on the polygons with the GIL released. Infeasible (never raises) when no\n"
        "path exists; ValueError or TypeError for bad input.");
    m.def(
        "field_shortest_path",
        [](const FieldSpec& spec, double resolution, double margin_px, double max_chord_error,
           MapEdge edge) {
            const OptimalOptions options = options_with(max_chord_error);
            return interruptible(
                [&] { return shortest_path(spec, resolution, margin_px, options, edge); });
        },
        "spec"_a, "resolution"_a = 0.01, "margin_px"_a = 0.0, py::kw_only(),
        "max_chord_error"_a = OptimalOptions{}.max_chord_error, py::arg_v("edge", MapEdge::Obstacle, "MapEdge.OBSTACLE"),
        "The shortest path on a FieldSpec in the pixels of field_problem(spec, resolution),\n"
        "with clearance safety_width / 2 + margin_px on the exact polygons. margin_px =\n"
        "RASTER_SAFE_MARGIN makes its polyline collision free under the raster fitness;\n"
        "margin_px = -RASTER_COVER_BOUND gives a lower bound on the length of every path\n"
        "that is collision free under it. edge: with MapEdge.OBSTACLE (the default) the\n"
        "robot's disc stays inside the map's area, as the raster's fitness demands.");
    m.attr("MAP_OPTIMUM_MARGIN") = kMapOptimumMargin;
    m.def(
        "map_shortest_path",
        [](const Problem& problem, double margin_px, double max_chord_error, int max_outlines,
           int max_outline_vertices) {
            OptimalOptions options = options_with(max_chord_error);
            options.max_outlines = max_outlines;
            options.max_outline_vertices = max_outline_vertices;
            options.validate();
            return interruptible([&] { return map_shortest_path(problem, margin_px, options); });
        },
        "problem"_a, "margin_px"_a = kMapOptimumMargin, py::kw_only(),
        "max_chord_error"_a = OptimalOptions{}.max_chord_error,
        "max_outlines"_a = OptimalOptions{}.max_outlines,
        "max_outline_vertices"_a = OptimalOptions{}.max_outline_vertices,
        "The shortest path on the problem's bitmap itself: the tangent graph on the outer\n"
        "contours of its obstacles (polygons through their boundary pixel centres), clearance\n"
        "safety_width / 2 + margin_px. With the default margin its polyline is collision free\n"
        "under the fitness and within a few hundredths of a pixel of clearance of the raster's\n"
        "own optimum. The start must be a point (ValueError otherwise). Infeasible at once\n"
        "when the free pixels do not connect start and finish; ValueError naming the limit\n"
        "when the map has more obstacle outlines than max_outlines or more outline vertices\n"
        "than max_outline_vertices (0: no limit; see OptimalOptions for the times).");
    m.def(
        "optimality_ratio",
        [](double length, const OptimalPath& optimum) { return optimality_ratio(length, optimum); },
        "length"_a, "optimum"_a,
        "length / L*: 1 for an optimal path. ValueError when the optimum is infeasible or the\n"
        "length negative or not finite.");
}
