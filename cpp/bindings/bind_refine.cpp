// Bindings of the refinement stage: RefineConfig and RefineStats (before the planner, whose
// config holds one), and refine_path (after it).
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>

#include "common.hpp"
#include "reflect.hpp"
#include "interruptible.hpp"
#include "hpso/planner.hpp"
#include "hpso/refine.hpp"

namespace py = pybind11;
using namespace py::literals;
using namespace hpso;
using hpso::bindings::interruptible;
using hpso::bindings::Arguments;
using hpso::bindings::as_points;
using hpso::bindings::bind_config;
using hpso::bindings::bind_result;

void bind_refine(py::module_& m) {
    bind_config<RefineConfig>(m,
                              "The refinement stage's settings (not in the paper): string\n"
                              "pulling, vertex pulling and corner splitting.",
                              Arguments::KeywordOnly);
    bind_result<RefineStats>(m, "What one refinement did.");
}

// After bind_planner: refine_path takes a PlanningContext.
void bind_refine_path(py::module_& m) {
    m.def(
        "refine_path",
        [](const PlanningContext& context, const py::handle& path, const RefineConfig& config) {
            auto points = as_points(path, "path");
            const Eigen::Map<const PathPoints> view(points.data(), points.shape(0), 2);
            FitnessWorkspace workspace;
            RefineOutcome outcome = interruptible([&] {
                return refine_path(context.evaluator(), context.problem(), view, config,
                                   workspace);
            });
            return py::make_tuple(std::move(outcome.path), outcome.stats);
        },
        "context"_a, "path"_a, py::arg_v("config", RefineConfig{}, "RefineConfig()"),
        "The refinement stage on its own: (refined path (K, 2), RefineStats) for a path\n"
        "(N, 2) in pixels on the context's problem. A path that is not collision free comes\n"
        "back unchanged with stats.refined False. The input array is not modified.");
}
