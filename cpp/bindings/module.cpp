// hpso_cpp._core: the compiled core. Each area binds itself; this file only dispatches.
#include <pybind11/pybind11.h>

#include "hpso/memory.hpp"

namespace py = pybind11;

void bind_map(py::module_& m);
void bind_field(py::module_& m);
void bind_fitness(py::module_& m);
void bind_fuzzy(py::module_& m);
void bind_refine(py::module_& m);
void bind_refine_path(py::module_& m);
void bind_corridor(py::module_& m);
void bind_corridor_path(py::module_& m);
void bind_planner(py::module_& m);
void bind_field_spec(py::module_& m);
void bind_optimal(py::module_& m);

PYBIND11_MODULE(_core, m) {
    m.doc() = "Compiled core of hpso_cpp: obstacle maps, segmentation, potential field, fitness, planners.";
    m.def("keep_freed_memory_for_reuse", &hpso::keep_freed_memory_for_reuse,
          "Let the C library's allocator keep freed buffers (up to 32 MiB each, 64 MiB in all) "
          "for reuse instead of returning them to the system after every plan: plans on fresh "
          "maps then fault no pages in. Process wide, idempotent, opt-in (the hpso command "
          "line calls it); results do not change. Returns False where the C library is not "
          "glibc.");
    bind_map(m);
    bind_field(m);
    bind_fitness(m);
    bind_fuzzy(m);
    bind_refine(m);
    bind_corridor(m);
    bind_planner(m);
    bind_refine_path(m);
    bind_corridor_path(m);
    bind_field_spec(m);
    bind_optimal(m);
}
