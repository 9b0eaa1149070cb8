// Bindings of the planners: configuration, planning context, plan() and plan_batch().
#include <pybind11/eigen.h>
#include <pybind11/stl.h>

#include <optional>

#include "common.hpp"
#include "hpso/describe.hpp"
#include "hpso/interrupt.hpp"
#include "hpso/planner.hpp"
#include "reflect.hpp"
#include "interruptible.hpp"

namespace py = pybind11;
using namespace pybind11::literals;
using namespace hpso;
using hpso::bindings::interruptible;
using hpso::bindings::Arguments;
using hpso::bindings::bind_config;

namespace {

// Method from a Method or its name ("h-pso", ...); ValueError for unknown names.
Method to_method(const py::handle& method) {
    if (py::isinstance<py::str>(method)) return parse_method(method.cast<std::string>());
    try {
        return method.cast<Method>();
    } catch (const py::cast_error&) {
        throw py::type_error("method must be a Method or a method name such as 'h-pso'");
    }
}

std::uint64_t to_seed(const std::optional<py::int_>& seed) {
    if (!seed) return random_seed();
    if (*seed < py::int_(0)) throw py::value_error("seed must be a non-negative integer");
    try {
        return seed->cast<std::uint64_t>();
    } catch (const py::cast_error&) {
        throw py::value_error("seed must fit in 64 bits");
    }
}

py::dict history_arrays(const PlanResult& r) {
    const auto n = static_cast<py::ssize_t>(r.history.size());
    py::array_t<int> restart(n), iteration(n);
    py::array_t<double> best(n), mean(n), sigma(n), sigma_dot(n), w_field(n);
    for (py::ssize_t k = 0; k < n; ++k) {
        const IterationStats& s = r.history[static_cast<std::size_t>(k)];
        restart.mutable_at(k) = s.restart;
        iteration.mutable_at(k) = s.iteration;
        best.mutable_at(k) = s.best_fitness;
        mean.mutable_at(k) = s.mean_fitness;
        sigma.mutable_at(k) = s.sigma;
        sigma_dot.mutable_at(k) = s.sigma_dot;
        w_field.mutable_at(k) = s.w_field;
    }
    py::dict out;
    out["restart"] = restart;
    out["iteration"] = iteration;
    out["best_fitness"] = best;
    out["mean_fitness"] = mean;
    out["sigma"] = sigma;
    out["sigma_dot"] = sigma_dot;
    out["w_field"] = w_field;
    return out;
}

py::list snapshot_list(const PlanResult& r) {
    py::list out;
    for (const SwarmSnapshot& s : r.snapshots) {
        const auto vertices = static_cast<py::ssize_t>(s.vertices);
        const auto particles = static_cast<py::ssize_t>(s.paths.size()) / (2 * vertices);
        py::array_t<double> paths({particles, vertices, py::ssize_t{2}});
        std::copy(s.paths.begin(), s.paths.end(), paths.mutable_data());
        py::dict d;
        d["restart"] = s.restart;
        d["iteration"] = s.iteration;
        d["paths"] = paths;
        out.append(d);
    }
    return out;
}

}  // namespace

void bind_planner(py::module_& m) {
    py::enum_<Method>(m, "Method", "The planners of the paper's Table 3.")
        .value("H_PSO", Method::HPso)
        .value("PSO_PFN", Method::PsoPfn)
        .value("PSO_NATIVE", Method::PsoNative)
        .value("H_GSA", Method::HGsa)
        .value("GSA_PFN", Method::GsaPfn)
        .value("GSA_NATIVE", Method::GsaNative)
        .value("GA_NATIVE", Method::GaNative)
        .def_property_readonly("label", [](Method method) { return method_name(method); },
                               "The method's name: 'h-pso', 'pso-pfn', ...");
    m.def("parse_method", &parse_method, "name"_a, "The Method called 'h-pso', 'pso-pfn', ...");
    m.def("all_methods", &all_methods, "All methods in Table 3's order.");

    py::enum_<Reach>(m, "Reach",
                     "The reachability check's verdict: JOINED, or a proof that no\n"
                     "collision-free path exists (START_BLOCKED, FINISH_BLOCKED, APART).")
        .value("JOINED", Reach::Joined, "Passable cells join start and finish: a path may exist.")
        .value("START_BLOCKED", Reach::StartBlocked,
               "No passable cell lies within sqrt(1/2) px of the start.")
        .value("FINISH_BLOCKED", Reach::FinishBlocked,
               "No passable cell lies within sqrt(1/2) px of the finish.")
        .value("APART", Reach::Apart, "No chain of passable cells joins start and finish.")
        .def_property_readonly("label", [](Reach r) { return reach_name(r); });
    m.def(
        "check_reachability",
        [](const Problem& problem) {
            problem.validate();
            return check_reachability(problem);
        },
        "problem"_a,
        "Whether free space at w / 2 can join the problem's start to its finish: any verdict\n"
        "but Reach.JOINED proves that no collision-free path exists (8-connected cells whose\n"
        "centres keep w / 2 - sqrt(1/2) px from obstacles, on the map's distance map).");

    py::enum_<PlanStatus>(m, "PlanStatus")
        .value("FOUND", PlanStatus::Found, "Ran to the end; the best path is collision free.")
        .value("NOT_FOUND", PlanStatus::NotFound, "Every attempt ended without a free path.")
        .value("BUDGET", PlanStatus::Budget, "A time or evaluation budget stopped the search.")
        .value("NO_WAY", PlanStatus::NoWay,
               "The reachability check proved that no free path exists; nothing was searched.")
        .def_property_readonly("label", [](PlanStatus s) { return status_name(s); });
    py::enum_<RouteSearch>(m, "RouteSearch",
                           "What a plan's restarts found of the free space's route (not in\n"
                           "paper; PlannerConfig.free_space_restarts).")
        .value("NOT_NEEDED", RouteSearch::NotNeeded,
               "Not looked for: no restart ran, the option is off, or the method is not of "
               "the PSO family.")
        .value("FOUND", RouteSearch::Found,
               "A collision-free route (a restart starts a particle on it if N vertices fit).")
        .value("NONE", RouteSearch::None, "The route's waves found no way to the finish.")
        .value("OVER_BUDGET", RouteSearch::OverBudget,
               "Its waves would cross their memory budget (maps over about 20 M px); "
               "random restarts.")
        .def_property_readonly("label", [](RouteSearch s) { return route_search_name(s); });

    bind_config<PsoParams>(m, "PSO coefficients (eqs. 7, 11; Table 2).", Arguments::Positional);
    bind_config<GsaParams>(m, "GSA parameters: G(t) = G0 exp(-alpha t / E).",
                           Arguments::Positional);
    bind_config<GaParams>(m, "Real-coded GA parameters (rates from Table 2).",
                          Arguments::Positional);
    bind_config<PlannerConfig>(m,
                               "Swarm size, path size, iterations, coefficients, restarts and\n"
                               "budgets. Defaults are the paper's Tables 2 and 4.",
                               Arguments::KeywordOnly);

    py::class_<PlanningContext>(m, "PlanningContext",
                                "A problem with its potential field and fitness evaluator,\n"
                                "computed once and shared by any number of plans. With\n"
                                "lazy_field=True the field is computed by the first plan\n"
                                "that needs it (or by reading `field`), not here.")
        .def(py::init([](const Problem& problem, const PotentialFieldConfig& field_config,
                         const FitnessConfig& fitness_config, bool lazy_field) {
                 return interruptible([&] {
                     return std::make_unique<PlanningContext>(
                         problem, field_config, fitness_config,
                         lazy_field ? FieldTiming::Lazy : FieldTiming::Eager);
                 });
             }),
             "problem"_a,
             py::arg_v("field_config", PotentialFieldConfig{}, "PotentialFieldConfig()"),
             py::arg_v("fitness_config", FitnessConfig{}, "FitnessConfig()"), py::kw_only(),
             "lazy_field"_a = false)
        .def_property_readonly("problem", &PlanningContext::problem,
                               py::return_value_policy::reference_internal)
        .def_property_readonly(
            "field",
            [](const PlanningContext& c) -> const PotentialField& {
                return *interruptible([&] { return &c.field(); });
            },
            py::return_value_policy::reference_internal,
            "The potential field; a lazy context computes it on first access.")
        .def_property_readonly("field_computed", &PlanningContext::field_computed,
                               "Whether the potential field has been computed.")
        .def_property_readonly(
            "lazy_field",
            [](const PlanningContext& c) { return c.field_timing() == FieldTiming::Lazy; })
        .def_property_readonly("reachability", &PlanningContext::reachability,
                               "check_reachability of the problem, computed once on first use.")
        .def_property_readonly("field_config", &PlanningContext::field_config)
        .def_property_readonly("fitness_config",
                               [](const PlanningContext& c) { return c.evaluator().config(); })
        .def_property_readonly("evaluator", &PlanningContext::evaluator,
                               py::return_value_policy::reference_internal);

    py::class_<PlanProgress>(m, "PlanProgress",
                             "How far a plan got, as plan(progress=...) hears it.")
        .def_readonly("attempt", &PlanProgress::attempt, "0: the first swarm")
        .def_readonly("iteration", &PlanProgress::iteration,
                      "Iterations done in this attempt (0: the initial swarm).")
        .def_readonly("iterations", &PlanProgress::iterations, "E, per attempt")
        .def_readonly("max_attempts", &PlanProgress::max_attempts, "max_restarts + 1")
        .def_readonly("evaluations", &PlanProgress::evaluations)
        .def_readonly("best_fitness", &PlanProgress::best_fitness)
        .def_readonly("collision_free", &PlanProgress::collision_free,
                      "Whether the best path so far is collision free.")
        .def("__repr__", [](const PlanProgress& p) {
            return "PlanProgress(attempt=" + std::to_string(p.attempt) +
                   ", iteration=" + std::to_string(p.iteration) + " of " +
                   std::to_string(p.iterations) + ", evaluations=" +
                   std::to_string(p.evaluations) + ")";
        });

    py::class_<PlanResult>(m, "PlanResult", "The outcome of one plan.")
        .def_readonly("status", &PlanResult::status)
        .def_readonly("method", &PlanResult::method)
        .def_property_readonly("path", [](const PlanResult& r) { return PathPoints(r.path); },
                               "The best path, float (N, 2) pixels (a copy).")
        .def_property_readonly("fitness", [](const PlanResult& r) { return r.best.fitness; })
        .def_property_readonly("touch", [](const PlanResult& r) { return r.best.touch; }, "T")
        .def_property_readonly("length", [](const PlanResult& r) { return r.best.length; },
                               "D, pixels")
        .def_property_readonly("collision_free",
                               [](const PlanResult& r) { return r.best.collision_free; })
        .def_readonly("iterations", &PlanResult::iterations, "Iterations run, all attempts.")
        .def_readonly("restarts", &PlanResult::restarts)
        .def_readonly("evaluations", &PlanResult::evaluations)
        .def_readonly("wall_ms", &PlanResult::wall_ms)
        .def_readonly("reach", &PlanResult::reach,
                      "The reachability check's verdict; None when the config turned it off.")
        .def_readonly("reachability_ms", &PlanResult::reachability_ms,
                      "Time this plan spent on the reachability check (in wall_ms).")
        .def_readonly("seed", &PlanResult::seed)
        .def_readonly("best_restart", &PlanResult::best_restart, "Attempt of the best path.")
        .def_readonly("best_iteration", &PlanResult::best_iteration,
                      "Iteration of the best path within its attempt (0: initial swarm).")
        .def_readonly("first_free_restart", &PlanResult::first_free_restart, "-1: never")
        .def_readonly("first_free_iteration", &PlanResult::first_free_iteration,
                      "Iteration within first_free_restart's attempt; -1: never")
        .def_readonly("first_free_ms", &PlanResult::first_free_ms, "-1: never")
        .def_readonly("free_route", &PlanResult::free_route,
                      "What the restarts found of the free space's route.")
        .def_property_readonly(
            "unrefined_path", [](const PlanResult& r) { return PathPoints(r.unrefined_path); },
            "The swarm's best path before refinement, (N, 2); (0, 2) without refinement.")
        .def_property_readonly("unrefined_length",
                               [](const PlanResult& r) { return r.unrefined.length; },
                               "Its length D, pixels (0 without refinement).")
        .def_readonly("refine_stats", &PlanResult::refine_stats)
        .def_readonly("refine_ms", &PlanResult::refine_ms, "Time in the refinement stage.")
        .def_readonly("refine_candidates", &PlanResult::refine_candidates,
                      "Collision-free paths the refinement stage refined.")
        .def_property_readonly(
            "corridor_path", [](const PlanResult& r) { return PathPoints(r.corridor_path); },
            "The corridor search's path, (K, 2); (0, 2) without the search or when it found none.")
        .def_readonly("corridor_stats", &PlanResult::corridor_stats)
        .def_readonly("corridor_ms", &PlanResult::corridor_ms, "Time in the corridor search.")
        .def_readonly("corridor_seeded", &PlanResult::corridor_seeded,
                      "Whether the corridor's path seeded the first swarm.")
        .def_property_readonly("history", &history_arrays,
                               "Per iteration: dict of arrays restart, iteration, best_fitness,\n"
                               "mean_fitness, sigma, sigma_dot, w_field.")
        .def_property_readonly("snapshots", &snapshot_list,
                               "List of dicts restart, iteration, paths (M, N, 2).")
        .def("__repr__", [](const PlanResult& r) { return to_string(r); });

    m.def(
        "plan",
        [](const PlanningContext& context, const PlannerConfig& config, const py::handle& method,
           std::optional<py::int_> seed, const py::object& progress) {
            const Method which = to_method(method);
            const std::uint64_t s = to_seed(seed);
            return interruptible([&] { return plan(context, config, which, s); }, progress);
        },
        "context"_a, "config"_a, "method"_a, "seed"_a = py::none(), py::kw_only(),
        "progress"_a = py::none(),
        "Plans on the context with the GIL released. seed=None draws one (see result.seed).\n"
        "progress: None, or called with a PlanProgress about every 10 ms while the swarm\n"
        "iterates (under the GIL; an exception it raises stops the plan and is raised).\n"
        "Ctrl-C raises KeyboardInterrupt within milliseconds.");

    m.def(
        "plan_batch",
        [](const std::vector<const PlanningContext*>& contexts,
           const std::vector<std::optional<py::int_>>& seeds, const PlannerConfig& config,
           const py::handle& method, int threads) {
            if (contexts.size() != seeds.size()) {
                throw py::value_error("contexts and seeds must have the same length, got " +
                                      std::to_string(contexts.size()) + " and " +
                                      std::to_string(seeds.size()));
            }
            if (threads < 0) throw py::value_error("threads must be >= 0");
            const Method which = to_method(method);
            std::vector<PlanJob> jobs;
            jobs.reserve(contexts.size());
            for (std::size_t k = 0; k < contexts.size(); ++k) {
                if (contexts[k] == nullptr) throw py::type_error("contexts must not hold None");
                jobs.push_back({contexts[k], to_seed(seeds[k])});
            }
            return interruptible([&] { return plan_batch(jobs, config, which, threads); });
        },
        "contexts"_a, "seeds"_a, "config"_a, "method"_a, "threads"_a = 0,
        "Runs plans (contexts[k], seeds[k]) on up to `threads` threads inside C++\n"
        "(0: one per core). Results in input order, each equal to plan() of its job.");

    m.def("field_adjustment", &field_adjustment, "q"_a, "next"_a, "s"_a,
          "alpha_pot of eqs. 12-13 for the vertex after q: ||L|| s - L with L = next - q.");
    m.def("random_seed", &random_seed, "A seed from the operating system's entropy source.");
}
