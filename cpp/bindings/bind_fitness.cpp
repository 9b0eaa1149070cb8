// Bindings of the path fitness, single and batched.
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <sstream>

#include "common.hpp"
#include "hpso/limits.hpp"
#include "hpso/fitness.hpp"

namespace py = pybind11;
using namespace pybind11::literals;
using namespace hpso;
using hpso::bindings::as_points;

void bind_fitness(py::module_& m) {
    const FitnessConfig defaults;
    py::class_<FitnessConfig>(m, "FitnessConfig", "Fitness parameters (eqs. 15-17, Table 4).")
        .def(py::init([](double k_touch, double k_clear, double k_bias, double vertex_weight,
                         double sigma_per_segment) {
                 FitnessConfig c{k_touch, k_clear, k_bias, vertex_weight, sigma_per_segment};
                 c.validate();
                 return c;
             }),
             "k_touch"_a = defaults.k_touch, "k_clear"_a = defaults.k_clear,
             "k_bias"_a = defaults.k_bias, "vertex_weight"_a = defaults.vertex_weight,
             "sigma_per_segment"_a = defaults.sigma_per_segment)
        .def_readwrite("k_touch", &FitnessConfig::k_touch)
        .def_readwrite("k_clear", &FitnessConfig::k_clear)
        .def_readwrite("k_bias", &FitnessConfig::k_bias)
        .def_readwrite("vertex_weight", &FitnessConfig::vertex_weight)
        .def_readwrite("sigma_per_segment", &FitnessConfig::sigma_per_segment)
        .def("sigma", &FitnessConfig::sigma, "vertices"_a, "sigma = sigma_per_segment (N - 1).")
        .def("validate", &FitnessConfig::validate);

    py::class_<FitnessResult>(m, "FitnessResult")
        .def_readonly("fitness", &FitnessResult::fitness)
        .def_readonly("touch", &FitnessResult::touch, "T (eq. 15).")
        .def_readonly("length", &FitnessResult::length, "D, pixels.")
        .def_readonly("collision_free", &FitnessResult::collision_free)
        .def("__repr__", [](const FitnessResult& r) {
            std::ostringstream os;
            os << "FitnessResult(fitness=" << r.fitness << ", touch=" << r.touch
               << ", length=" << r.length << ", collision_free=" << (r.collision_free ? "True" : "False")
               << ")";
            return os.str();
        });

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
