// Bindings of the field descriptions: JSON loading, rasterising and the planning problem,
// so that Python can check the C++ reading of a field against hpso_cpp.fields.
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <algorithm>
#include <filesystem>
#include <sstream>

#include "common.hpp"
#include "hpso/describe.hpp"
#include "hpso/field_spec.hpp"

namespace py = pybind11;
using namespace pybind11::literals;
using namespace hpso;

namespace {

py::tuple point_tuple(const Vec2& p) { return py::make_tuple(p.x(), p.y()); }

// A read-only float64 (K, 2) copy of the polygon's vertices.
py::array polygon_array(const FieldObstacle& o) {
    py::array_t<double> vertices({static_cast<py::ssize_t>(o.polygon.size()), py::ssize_t{2}});
    auto out = vertices.mutable_unchecked<2>();
    for (std::size_t k = 0; k < o.polygon.size(); ++k) {
        out(static_cast<py::ssize_t>(k), 0) = o.polygon[k].x();
        out(static_cast<py::ssize_t>(k), 1) = o.polygon[k].y();
    }
    py::detail::array_proxy(vertices.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
    return std::move(vertices);
}

// An (H, W) uint8 array holding a copy of `pixels`.
py::array image_array(const std::vector<std::uint8_t>& pixels, int height, int width) {
    py::array_t<std::uint8_t> image({static_cast<py::ssize_t>(height), static_cast<py::ssize_t>(width)});
    std::copy(pixels.begin(), pixels.end(), image.mutable_data());
    return std::move(image);
}

FieldRaster raster_of(const FieldSpec& spec, double resolution) {
    py::gil_scoped_release release;
    return rasterise_classes(spec, resolution);
}

}  // namespace

void bind_field_spec(py::module_& m) {
    py::class_<FieldObstacle>(m, "FieldObstacle",
                              "One obstacle of a FieldSpec: its kind and outline in metres.")
        .def_readonly("kind", &FieldObstacle::kind, "'wall', 'gate' or 'hole'.")
        .def_property_readonly("polygon", &polygon_array,
                               "Vertices (x, y) in metres, read-only float64 (K, 2), K >= 3.")
        .def_property_readonly(
            "class_id", [](const FieldObstacle& o) { return field_class_id(o.kind); },
            "Class-map value: 1 wall, 2 gate, 3 hole.")
        .def("__repr__", [](const FieldObstacle& o) { return to_string(o); });

    py::class_<FieldSpec>(m, "FieldSpec",
                          "A field description in metres as the C++ core reads it from JSON\n"
                          "(the twin of hpso_cpp.fields.Field). Read-only.")
        .def_readonly("name", &FieldSpec::name)
        .def_readonly("width", &FieldSpec::width, "Metres along x.")
        .def_readonly("height", &FieldSpec::height, "Metres along y.")
        .def_property_readonly(
            "start", [](const FieldSpec& s) { return point_tuple(s.start); },
            "Start point (x, y) in metres.")
        .def_property_readonly(
            "finish",
            [](const FieldSpec& s) {
                return py::make_tuple(point_tuple(s.finish.a), point_tuple(s.finish.b));
            },
            "Finish line ((x0, y0), (x1, y1)) in metres.")
        .def_readonly("safety_width", &FieldSpec::safety_width, "Robot width in metres.")
        .def_property_readonly(
            "obstacles",
            [](const FieldSpec& s) {
                return py::tuple(py::cast(s.obstacles));
            },
            "Obstacles in drawing order (a tuple of FieldObstacle copies).")
        .def("__repr__", [](const FieldSpec& s) { return to_string(s); });

    m.def(
        "load_field_spec",
        [](const std::filesystem::path& path) { return load_field_spec(path.string()); },
        "path"_a,
        "Reads and validates a field JSON file as hpso_cpp.fields.field_from_dict does.\n"
        "Raises ValueError naming the bad key or the file.");
    m.def("parse_field_spec", &parse_field_spec, "text"_a,
          "Parses and validates field JSON text. Raises ValueError naming the bad key.");
    m.def(
        "rasterise_field",
        [](const FieldSpec& spec, double resolution) {
            const FieldRaster raster = raster_of(spec, resolution);
            return image_array(raster.bitmap(), raster.height, raster.width);
        },
        "spec"_a, "resolution"_a = 0.01,
        "Obstacle bitmap uint8 (H, W), 1 on obstacles: what Field.rasterise draws.");
    m.def(
        "rasterise_field_classes",
        [](const FieldSpec& spec, double resolution) {
            const FieldRaster raster = raster_of(spec, resolution);
            return image_array(raster.classes, raster.height, raster.width);
        },
        "spec"_a, "resolution"_a = 0.01,
        "Class map uint8 (H, W): 0 free, 1 wall, 2 gate, 3 hole (the later obstacle where\n"
        "two overlap).");
    m.def(
        "field_problem",
        [](const FieldSpec& spec, double resolution) {
            py::gil_scoped_release release;
            return to_problem(spec, resolution);
        },
        "spec"_a, "resolution"_a = 0.01,
        "The planning problem of a field in pixels, as hpso_cpp.api.problem_from_field.");
}
