// Bindings of the corridor search: CorridorConfig and CorridorStats (before the planner, whose
// config holds one), and corridor_path (after it).
#include <pybind11/eigen.h>
#include <pybind11/pybind11.h>

#include <sstream>

#include "hpso/corridor.hpp"
#include "hpso/planner.hpp"

namespace py = pybind11;
using namespace py::literals;
using namespace hpso;

void bind_corridor(py::module_& m) {
    const CorridorConfig d;
    py::class_<CorridorConfig>(m, "CorridorConfig",
                               "The corridor search's settings (not in the paper): Lazy Theta*\n"
                               "on a grid of cells that keep the safety radius.")
        .def(py::init([](int cell, std::int64_t max_expansions, int offset) {
                 CorridorConfig c{cell, max_expansions, offset};
                 c.validate();
                 return c;
             }),
             py::kw_only(), "cell"_a = d.cell, "max_expansions"_a = d.max_expansions,
             "offset"_a = d.offset)
        .def_readwrite("cell", &CorridorConfig::cell,
                       "cell side, pixels; 0: a third of the safety radius (auto_cell)")
        .def_readwrite("max_expansions", &CorridorConfig::max_expansions, "0: no limit")
        .def_readwrite("offset", &CorridorConfig::offset, "grid shift, pixels, in [0, cell)")
        .def("validate", &CorridorConfig::validate, "Raises ValueError naming the first bad field.");

    py::class_<CorridorStats>(m, "CorridorStats", "What one corridor search did.")
        .def_readonly("found", &CorridorStats::found)
        .def_readonly("cell", &CorridorStats::cell, "the cell size used, pixels")
        .def_readonly("grid_width", &CorridorStats::grid_width, "cells")
        .def_readonly("grid_height", &CorridorStats::grid_height, "cells")
        .def_readonly("examined_cells", &CorridorStats::examined_cells,
                      "cells the search looked at (vertices are placed on demand)")
        .def_readonly("passable_cells", &CorridorStats::passable_cells,
                      "examined cells that have a vertex")
        .def_readonly("expanded", &CorridorStats::expanded, "cells taken from the queue")
        .def_readonly("sight_checks", &CorridorStats::sight_checks)
        .def_readonly("exact_checks", &CorridorStats::exact_checks,
                      "line-of-sight tests the fitness evaluator settled")
        .def_readonly("length", &CorridorStats::length, "pixels; 0 when nothing was found")
        .def("__repr__", [](const CorridorStats& s) {
            std::ostringstream os;
            os << "CorridorStats(found=" << (s.found ? "True" : "False") << ", cell=" << s.cell
               << ", grid="
               << s.grid_width << "x" << s.grid_height << ", passable_cells=" << s.passable_cells
               << ", expanded=" << s.expanded << ", sight_checks=" << s.sight_checks
               << ", length=" << s.length << ")";
            return os.str();
        });
}

// After bind_planner: corridor_path takes a PlanningContext.
void bind_corridor_path(py::module_& m) {
    m.def("auto_cell", &auto_cell, "safety_radius"_a,
          "The corridor cell size (pixels) that CorridorConfig(cell=0) stands for:\n"
          "max(1, floor(safety_radius / 3)), at most 64.");
    m.def(
        "corridor_path",
        [](const PlanningContext& context, const CorridorConfig& config) {
            CorridorOutcome outcome;
            {
                py::gil_scoped_release release;
                outcome = corridor_path(context.evaluator(), context.problem(), config);
            }
            return py::make_tuple(outcome.path ? py::cast(*outcome.path) : py::none(),
                                  outcome.stats);
        },
        "context"_a, py::arg_v("config", CorridorConfig{}, "CorridorConfig()"),
        "The corridor search on its own: (path (K, 2) in pixels or None, CorridorStats) on the\n"
        "context's problem. A path returned is collision free; None means no corridor is open\n"
        "on the grid, which does not prove that none exists.");
}
