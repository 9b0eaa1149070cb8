// Shared binding helpers: numpy buffers in without copies, read-only views out.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "hpso/limits.hpp"

namespace hpso::bindings {

namespace py = pybind11;

// A shared handle that keeps a Python object alive from C++ and releases it under the GIL.
inline std::shared_ptr<const void> keep_alive(py::object object) {
    PyObject* raw = object.release().ptr();
    return {raw, [](const void* p) {
                py::gil_scoped_acquire gil;
                Py_DECREF(static_cast<PyObject*>(const_cast<void*>(p)));
            }};
}

// `array` as a C-contiguous array of bytes: the same object when it already is one
// (uint8 or bool), else a contiguous copy. Raises TypeError for other dtypes and
// ValueError for the wrong number of dimensions, for more than `channels` entries along a
// third axis (when channels > 0) or for an image beyond hpso::kMaxMapPixels, naming `name`.
inline py::array as_byte_array(const py::array& array, const std::string& name, int ndim,
                               py::ssize_t channels = 0) {
    const auto kind = array.dtype().kind();
    const bool bytes = (kind == 'u' && array.itemsize() == 1) || kind == 'b';
    if (!bytes) {
        throw py::type_error(name + " must have dtype uint8 (or bool), got " +
                             std::string(py::str(array.dtype())));
    }
    if (array.ndim() != ndim) {
        throw py::value_error(name + " must be " + std::to_string(ndim) + "-D, got " +
                              std::to_string(array.ndim()) + "-D");
    }
    // Sizes are checked here, on the 64-bit shape, before a copy or a cast to int: a view
    // of a tiny buffer (np.broadcast_to) may claim any size.
    if (array.shape(0) > 0 && array.shape(1) > 0) {
        hpso::require_map_size(array.shape(0), array.shape(1), name);
    }
    if (channels > 0 && array.shape(2) != channels) {
        throw py::value_error(name + " must have shape (H, W, " + std::to_string(channels) +
                              "), got " + std::to_string(array.shape(2)) + " channels");
    }
    constexpr int contiguous = py::array::c_style;
    if ((array.flags() & contiguous) && kind == 'u') return array;
    return py::array_t<std::uint8_t, py::array::c_style | py::array::forcecast>::ensure(array);
}

// A read-only numpy view of memory owned by `base` (which the array keeps alive).
template <class T>
py::array readonly_view(const T* data, std::vector<py::ssize_t> shape, py::handle base) {
    py::array_t<T> view(shape, data, base);
    py::detail::array_proxy(view.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
    return std::move(view);
}

// "(2, 3, 3)": the shape of an array as numpy prints it.
inline std::string shape_string(const py::array& array) {
    std::string text = "(";
    for (py::ssize_t i = 0; i < array.ndim(); ++i) {
        text += (i ? ", " : "") + std::to_string(array.shape(i));
    }
    return text + (array.ndim() == 1 ? ",)" : ")");
}

// Throws ValueError "<name> must be finite" unless both coordinates are finite.
inline void require_finite_point(const Eigen::Vector2d& p, const std::string& name) {
    if (!std::isfinite(p.x()) || !std::isfinite(p.y())) {
        throw py::value_error(name + " must be finite, got (" + std::to_string(p.x()) + ", " +
                              std::to_string(p.y()) + ")");
    }
}

// A float64 (N, 2) array of points from any array-like; raises ValueError naming `name`.
inline py::array_t<double, py::array::c_style> as_points(const py::handle& object,
                                                         const std::string& name) {
    auto points = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(object);
    if (!points) throw py::type_error(name + " must be an array of numbers");
    if (points.ndim() != 2 || points.shape(1) != 2) {
        throw py::value_error(name + " must have shape (N, 2), got " + shape_string(points));
    }
    return points;
}

}  // namespace hpso::bindings
