// Bindings of the path fitness, single and batched.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include "common.hpp"
#include "hpso/limits.hpp"
#include "hpso/fitness.hpp"
#include "reflect.hpp"

namespace py = pybind11;
using namespace pybind11::literals;
using namespace hpso;
using hpso::bindings::Arguments;
using hpso::bindings::as_points;
using hpso::bindings::bind_config;
using hpso::bindings::bind_result;

void bind_fitness(py::module_& m) {
    bind_config<FitnessConfig>(m, "Fitness parameters (eqs. 15-17, Table 4).",
                               Arguments::Positional)
        .def("sigma", &FitnessConfig::sigma, "vertices"_a, "sigma = sigma_per_segment (N - 1).");
    bind_result<FitnessResult>(m, "Fitness, T, D and collision freedom of one path.");

    py::class_<FitnessEvaluator>(m, "FitnessEvaluator",
                                 "Scores paths (N, 2) on one map for one safety width (pixels).")
        .def(py::init<ObstacleMap, double, FitnessConfig>(), "map"_a, "safety_width"_a,
             py::arg_v("config", FitnessConfig{}, "FitnessConfig()"))
        .def_property_readonly("safety_width", &FitnessEvaluator::safety_width)
        .def_property_readonly("config", &FitnessEvaluator::config)
        .def(
            "evaluate",
            [](const FitnessEvaluator& e, const py::handle& path) {
                auto points = as_points(path, "path");
                const Eigen::Map<const PathPoints> view(points.data(), points.shape(0), 2);
                // One workspace per thread, reused: no allocation per call once warm.
                thread_local FitnessWorkspace workspace;
                py::gil_scoped_release release;
                return e.evaluate(view, workspace);
            },
            "path"_a, "Fitness, T, D and collision freedom of one path, float (N, 2).")
        .def(
            "evaluate_batch",
            [](const FitnessEvaluator& e, const py::handle& paths, int threads) {
                auto batch =
                    py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(paths);
                if (!batch) throw py::type_error("paths must be an array of numbers");
                if (batch.ndim() != 3 || batch.shape(2) != 2) {
                    throw py::value_error("paths must have shape (K, N, 2), got " +
                                          hpso::bindings::shape_string(batch));
                }
                if (threads < 0) throw py::value_error("threads must be >= 0");
                const auto count = static_cast<std::size_t>(batch.shape(0));
                hpso::require_path_vertices(batch.shape(1), "paths' vertex count N");
                const auto vertices = static_cast<int>(batch.shape(1));
                std::vector<FitnessResult> results;
                {
                    py::gil_scoped_release release;
                    results = e.evaluate_batch(batch.data(), count, vertices, threads);
                }
                py::array_t<double> fitness(count), touch(count), length(count);
                py::array_t<bool> free(count);
                auto f = fitness.mutable_unchecked<1>(), t = touch.mutable_unchecked<1>(),
                     l = length.mutable_unchecked<1>();
                auto c = free.mutable_unchecked<1>();
                for (std::size_t k = 0; k < count; ++k) {
                    const auto i = static_cast<py::ssize_t>(k);
                    f(i) = results[k].fitness;
                    t(i) = results[k].touch;
                    l(i) = results[k].length;
                    c(i) = results[k].collision_free;
                }
                py::dict out;
                out["fitness"] = fitness;
                out["touch"] = touch;
                out["length"] = length;
                out["collision_free"] = free;
                return out;
            },
            "paths"_a, "threads"_a = 0,
            "Scores K paths (K, N, 2) with the GIL released on up to `threads` threads\n"
            "(0: one per core). Returns a dict of arrays: fitness, touch, length,\n"
            "collision_free.");
}
