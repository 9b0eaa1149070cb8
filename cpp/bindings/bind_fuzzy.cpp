// Bindings of behaviour identification and the fuzzy logic controller.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "common.hpp"
#include "hpso/limits.hpp"
#include "hpso/fuzzy.hpp"
#include "reflect.hpp"

namespace py = pybind11;
using namespace pybind11::literals;
using namespace hpso;
using hpso::bindings::Arguments;
using hpso::bindings::bind_config;
using hpso::bindings::shape_string;

void bind_fuzzy(py::module_& m) {
    bind_config<FuzzyConfig>(m,
                             "Fuzzy controller: output singleton w_B and membership breakpoints\n"
                             "(inputs sigma(t) / sigma(0) and sigma_dot(t) / sigma(t-1)).",
                             Arguments::Positional)
        .def_property_readonly("w_small", &FuzzyConfig::w_small, "w_S = 1 - w_B.")
        .def_property_readonly_static(
            "w_medium", [](py::object) { return FuzzyConfig::w_medium; }, "w_M = 0.5.");

    m.def(
        "fuzzy_memberships",
        [](double sigma_ratio, double sigma_dot_ratio, const FuzzyConfig& config) {
            const FuzzyMemberships mm = fuzzy_memberships(sigma_ratio, sigma_dot_ratio, config);
            return py::make_tuple(py::make_tuple(mm.sigma[0], mm.sigma[1], mm.sigma[2]),
                                  py::make_tuple(mm.sigma_dot[0], mm.sigma_dot[1],
                                                 mm.sigma_dot[2]));
        },
        "sigma_ratio"_a, "sigma_dot_ratio"_a, py::arg_v("config", FuzzyConfig{}, "FuzzyConfig()"),
        "Membership degrees ((S, M, B), (N, Z, P)) of the two inputs; each triple sums to 1.");
    // py::vectorize broadcasts the two float inputs (FuzzyConfig is passed through as is):
    // scalars give a float, arrays an array of W_field.
    m.def("fuzzy_w_field",
          py::vectorize([](double sigma_ratio, double sigma_dot_ratio, FuzzyConfig config) {
              return fuzzy_w_field(sigma_ratio, sigma_dot_ratio, config);
          }),
          "sigma_ratio"_a, "sigma_dot_ratio"_a, py::arg_v("config", FuzzyConfig{}, "FuzzyConfig()"),
          "W_field from Table 1 (min inference, weighted-average defuzzification), in\n"
          "[w_S, w_B]. Broadcasts over array inputs.");
    m.def(
        "swarm_spread",
        [](const py::handle& positions) {
            auto array =
                py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(positions);
            if (!array) throw py::type_error("positions must be an array of numbers");
            if (array.ndim() != 2) {
                throw py::value_error("positions must be 2-D (particles, coordinates), got shape " +
                                      shape_string(array));
            }
            hpso::require_within_limit(static_cast<double>(array.shape(0)), hpso::kMaxSwarmPoints,
                                       "positions' particle count", "kMaxSwarmPoints",
                                       "use fewer particles");
            hpso::require_within_limit(static_cast<double>(array.shape(1)),
                                       2 * hpso::kMaxPathVertices, "positions' coordinate count",
                                       "kMaxPathVertices", "use fewer vertices");
            return swarm_spread(array.data(), static_cast<int>(array.shape(0)),
                                static_cast<int>(array.shape(1)));
        },
        "positions"_a,
        "sigma(t): the sum over columns of the population standard deviation across rows of a\n"
        "float64 (M, K) array (M particles, K coordinates of their turning points).");
    m.def(
        "behaviour_inputs",
        [](double sigma, double sigma_prev, double sigma0) {
            const FuzzyInputs in = behaviour_inputs(sigma, sigma_prev, sigma0);
            return py::make_tuple(in.sigma_ratio, in.sigma_dot_ratio);
        },
        "sigma"_a, "sigma_prev"_a, "sigma0"_a,
        "(sigma / sigma0, (sigma - sigma_prev) / sigma_prev) with eq. 9; each is 0 when its\n"
        "denominator is 0.");
}
