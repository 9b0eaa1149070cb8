// Bindings of the refinement stage: RefineConfig and RefineStats (before the planner, whose
// config holds one), and refine_path (after it).
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>

#include <sstream>

#include "common.hpp"
#include "hpso/planner.hpp"
#include "hpso/refine.hpp"

namespace py = pybind11;
using namespace py::literals;
using namespace hpso;
using hpso::bindings::as_points;

void bind_refine(py::module_& m) {
    const RefineConfig d;
    py::class_<RefineConfig>(m, "RefineConfig",
                             "The refinement stage's settings (not in the paper): string\n"
                             "pulling, vertex pulling and corner splitting.")
        .def(py::init([](double sample_spacing, int max_rounds, int bisection_steps,
                         int max_vertices, double split_angle, double min_gain) {
                 RefineConfig c{sample_spacing, max_rounds,  bisection_steps,
                                max_vertices,   split_angle, min_gain};
                 c.validate();
                 return c;
             }),
             py::kw_only(), "sample_spacing"_a = d.sample_spacing, "max_rounds"_a = d.max_rounds,
             "bisection_steps"_a = d.bisection_steps, "max_vertices"_a = d.max_vertices,
             "split_angle"_a = d.split_angle, "min_gain"_a = d.min_gain)
        .def_readwrite("sample_spacing", &RefineConfig::sample_spacing, "pixels")
        .def_readwrite("max_rounds", &RefineConfig::max_rounds)
        .def_readwrite("bisection_steps", &RefineConfig::bisection_steps)
        .def_readwrite("max_vertices", &RefineConfig::max_vertices)
        .def_readwrite("split_angle", &RefineConfig::split_angle, "radians")
        .def_readwrite("min_gain", &RefineConfig::min_gain, "pixels per round")
        .def("validate", &RefineConfig::validate, "Raises ValueError naming the first bad field.");

    py::class_<RefineStats>(m, "RefineStats", "What one refinement did.")
        .def_readonly("refined", &RefineStats::refined)
        .def_readonly("length_before", &RefineStats::length_before, "pixels")
        .def_readonly("length_after", &RefineStats::length_after, "pixels")
        .def_readonly("vertices_before", &RefineStats::vertices_before)
        .def_readonly("vertices_after", &RefineStats::vertices_after)
        .def_readonly("rounds", &RefineStats::rounds)
        .def_readonly("segment_checks", &RefineStats::segment_checks)
        .def("__repr__", [](const RefineStats& s) {
            std::ostringstream os;
            os << "RefineStats(refined=" << (s.refined ? "True" : "False")
               << ", length_before=" << s.length_before << ", length_after=" << s.length_after
               << ", vertices_after=" << s.vertices_after << ", rounds=" << s.rounds
               << ", segment_checks=" << s.segment_checks << ")";
            return os.str();
        });

}

// After bind_planner: refine_path takes a PlanningContext.
void bind_refine_path(py::module_& m) {
    m.def(
        "refine_path",
        [](const PlanningContext& context, const py::handle& path, const RefineConfig& config) {
            auto points = as_points(path, "path");
            const Eigen::Map<const PathPoints> view(points.data(), points.shape(0), 2);
            RefineOutcome outcome;
            {
                FitnessWorkspace workspace;
                py::gil_scoped_release release;
                outcome = refine_path(context.evaluator(), context.problem(), view, config,
                                      workspace);
            }
            return py::make_tuple(std::move(outcome.path), outcome.stats);
        },
        "context"_a, "path"_a, py::arg_v("config", RefineConfig{}, "RefineConfig()"),
        "The refinement stage on its own: (refined path (K, 2), RefineStats) for a path\n"
        "(N, 2) in pixels on the context's problem. A path that is not collision free comes\n"
        "back unchanged with stats.refined False. The input array is not modified.");
}
