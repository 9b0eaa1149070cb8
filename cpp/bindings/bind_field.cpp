// Bindings of potential field navigation.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "common.hpp"
#include "hpso/potential_field.hpp"
#include "reflect.hpp"
#include "interruptible.hpp"

namespace py = pybind11;
using namespace pybind11::literals;
using namespace hpso;
using hpso::bindings::interruptible;
using hpso::bindings::Arguments;
using hpso::bindings::bind_config;
using hpso::bindings::readonly_view;
using hpso::bindings::require_finite_point;

namespace {

py::array field_view(py::object self, VectorField PotentialField::*member) {
    const auto& f = self.cast<const PotentialField&>().*member;
    return readonly_view(f.data.data(), {f.height, f.width, 2}, self);
}

}  // namespace

void bind_field(py::module_& m) {
    py::enum_<RepulsionForm>(m, "RepulsionForm", "Where obstacle repulsion is measured from.")
        .value("CENTROID", RepulsionForm::Centroid, "Eq. 1: from the obstacle's centroid.")
        .value("BOUNDARY", RepulsionForm::Boundary, "From the obstacle's nearest pixel.");

    bind_config<PotentialFieldConfig>(m, "Potential field parameters (pixels).",
                                      Arguments::Positional);
    // The former name, kept for one release (deprecated): the same class.
    m.attr("FieldConfig") = m.attr("PotentialFieldConfig");

    py::class_<PotentialField>(m, "PotentialField",
                               "Attraction, repulsion and net unit field, each float32 (H, W, 2)\n"
                               "holding (x, y) components per pixel (read-only views).")
        .def_property_readonly(
            "attraction", [](py::object self) { return field_view(self, &PotentialField::attraction); })
        .def_property_readonly(
            "repulsion", [](py::object self) { return field_view(self, &PotentialField::repulsion); })
        .def_property_readonly(
            "net", [](py::object self) { return field_view(self, &PotentialField::net); },
            "F_net (eq. 6): unit vectors, 0 where the forces cancel.")
        .def(
            "sample",
            [](const PotentialField& f, const Vec2& p) {
                require_finite_point(p, "point");
                return f.net.sample(p);
            },
            "point"_a,
            "F_net at the pixel containing point (clamped to the map).");

    m.def(
        "compute_potential_field",
        [](const ObstacleMap& map, const Segment& finish, const PotentialFieldConfig& config) {
            require_finite_point(finish.a, "finish.a");
            require_finite_point(finish.b, "finish.b");
            return interruptible([&] { return compute_potential_field(map, finish, config); });
        },
        "map"_a, "finish"_a, py::arg_v("config", PotentialFieldConfig{}, "PotentialFieldConfig()"),
        "The potential field of `map` with the finish segment `finish` (pixels).");
    m.def(
        "compute_potential_field_reference",
        [](const ObstacleMap& map, const Segment& finish, const FieldConfig& config) {
            require_finite_point(finish.a, "finish.a");
            require_finite_point(finish.b, "finish.b");
            return interruptible(
                [&] { return detail::compute_potential_field_reference(map, finish, config); });
        },
        "map"_a, "finish"_a, py::arg_v("config", FieldConfig{}, "FieldConfig()"),
        "The same field from the straightforward per-obstacle implementation (a feature\n"
        "transform over each whole influence region), kept as the tests' and benchmarks'\n"
        "reference: equal bit for bit, many times slower.");
    m.def(
        "repulsion",
        [](const Vec2& r, double charge, const PotentialFieldConfig& config) {
            require_finite_point(r, "offset");
            require_non_negative(charge, "charge");
            config.validate();
            return repulsion(r, charge, config);
        },
        "offset"_a, "charge"_a, py::arg_v("config", PotentialFieldConfig{}, "PotentialFieldConfig()"),
        "Eq. 5: repulsion of an obstacle of charge q_I at offset robot - obstacle.");
    m.def(
        "attraction_direction",
        [](const Segment& finish, const Vec2& p) {
            require_finite_point(finish.a, "finish.a");
            require_finite_point(finish.b, "finish.b");
            require_finite_point(p, "point");
            return attraction_direction(finish, p);
        },
        "finish"_a, "point"_a,
        "Unit direction of the finish line's attraction at point (regions A-D).");
    m.def(
        "influence_radius",
        [](double charge, const PotentialFieldConfig& config) {
            require_non_negative(charge, "charge");
            config.validate();
            return influence_radius(charge, config);
        },
        "charge"_a, py::arg_v("config", PotentialFieldConfig{}, "PotentialFieldConfig()"),
        "Distance (px) beyond which an obstacle of charge q_I is below the cutoff.");
}
