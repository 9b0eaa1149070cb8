// Bindings of the corridor search: CorridorConfig and CorridorStats (before the planner, whose
// config holds one), and corridor_path (after it).
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>

#include "hpso/corridor.hpp"
#include "hpso/planner.hpp"
#include "reflect.hpp"
#include "interruptible.hpp"

namespace py = pybind11;
using namespace py::literals;
using namespace hpso;
using hpso::bindings::interruptible;
using hpso::bindings::Arguments;
using hpso::bindings::bind_config;
using hpso::bindings::bind_result;

void bind_corridor(py::module_& m) {
    bind_config<CorridorConfig>(m,
                                "The corridor search's settings (not in the paper): Lazy Theta*\n"
                                "on a grid of cells that keep the safety radius.",
                                Arguments::KeywordOnly);
    bind_result<CorridorStats>(m, "What one corridor search did.");
}

// After bind_planner: corridor_path takes a PlanningContext.
void bind_corridor_path(py::module_& m) {
    m.def("auto_cell", &auto_cell, "safety_radius"_a,
          "The corridor cell size (pixels) that CorridorConfig(cell=0) stands for:\n"
          "max(1, floor(safety_radius / 3)), at most 64.");
    m.def(
        "corridor_path",
        [](const PlanningContext& context, const CorridorConfig& config) {
            CorridorOutcome outcome = interruptible(
                [&] { return corridor_path(context.evaluator(), context.problem(), config); });
            return py::make_tuple(outcome.path ? py::cast(*outcome.path) : py::none(),
                                  outcome.stats);
        },
        "context"_a, py::arg_v("config", CorridorConfig{}, "CorridorConfig()"),
        "The corridor search on its own: (path (K, 2) in pixels or None, CorridorStats) on the\n"
        "context's problem. A path returned is collision free; None means no corridor is open\n"
        "on the grid, which does not prove that none exists.");
}
