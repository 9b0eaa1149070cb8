// The planners' public entry points (planner.hpp): method names, config validation, the
// planning context, plan() and plan_batch(). The swarm engine behind them is swarm.hpp.
#include "hpso/planner.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <mutex>
#include <random>
#include <system_error>
#include <thread>

#include "hpso/interrupt.hpp"
#include "hpso/limits.hpp"
#include "hpso/random.hpp"
#include "free_route.hpp"
#include "swarm.hpp"

namespace hpso {

namespace {

struct MethodInfo {
    Method method;
    const char* name;
};
constexpr MethodInfo kMethods[] = {
    {Method::HPso, "h-pso"},         {Method::PsoPfn, "pso-pfn"}, {Method::PsoNative, "pso-native"},
    {Method::HGsa, "h-gsa"},         {Method::GsaPfn, "gsa-pfn"}, {Method::GsaNative, "gsa-native"},
    {Method::GaNative, "ga-native"},
};

}  // namespace

const char* method_name(Method method) {
    for (const auto& info : kMethods) {
        if (info.method == method) return info.name;
    }
    return "unknown";
}

Method parse_method(const std::string& name) {
    std::string known;
    for (const auto& info : kMethods) {
        if (name == info.name) return info.method;
        known += (known.empty() ? "" : ", ") + std::string(info.name);
    }
    throw InvalidArgument("unknown method '" + name + "'; known: " + known);
}

const std::vector<Method>& all_methods() {
    static const std::vector<Method> methods = [] {
        std::vector<Method> out;
        for (const auto& info : kMethods) out.push_back(info.method);
        return out;
    }();
    return methods;
}

const char* status_name(PlanStatus status) {
    switch (status) {
        case PlanStatus::Found: return "found";
        case PlanStatus::NotFound: return "not_found";
        case PlanStatus::Budget: return "budget";
        case PlanStatus::NoWay: return "no_way";
    }
    return "unknown";
}

const char* route_search_name(RouteSearch search) {
    switch (search) {
        case RouteSearch::NotNeeded: return "not_needed";
        case RouteSearch::Found: return "found";
        case RouteSearch::None: return "none";
        case RouteSearch::OverBudget: return "over_budget";
    }
    return "unknown";
}

void PlannerConfig::validate() const {
    auto require = [](bool ok, const std::string& message) {
        if (!ok) throw InvalidArgument(message);
    };
    require(particles >= 1, "particles (M) must be >= 1, got " + std::to_string(particles));
    require(vertices >= 2, "vertices (N) must be >= 2, got " + std::to_string(vertices));
    require(iterations >= 0, "iterations (E) must be >= 0, got " + std::to_string(iterations));
    require_non_negative(velocity_limit, "velocity_limit", /*strict=*/true);
    require_non_negative(fixed_w_field, "fixed_w_field");
    require(fixed_w_field <= 1.0, "fixed_w_field must be in [0, 1]");
    fuzzy.validate();
    require_non_negative(pso.inertia, "pso.inertia");
    require_non_negative(pso.cognitive, "pso.cognitive");
    require_non_negative(pso.social, "pso.social");
    require_non_negative(gsa.g0, "gsa.g0");
    require_non_negative(gsa.alpha, "gsa.alpha");
    require_non_negative(gsa.epsilon, "gsa.epsilon", /*strict=*/true);
    require(gsa.final_attractors >= 1 && gsa.final_attractors <= particles,
            "gsa.final_attractors must be in [1, particles], got " +
                std::to_string(gsa.final_attractors));
    require_non_negative(ga.mutation_rate, "ga.mutation_rate");
    require(ga.mutation_rate <= 1.0, "ga.mutation_rate must be in [0, 1]");
    require_non_negative(ga.crossover_rate, "ga.crossover_rate");
    require(ga.crossover_rate <= 1.0, "ga.crossover_rate must be in [0, 1]");
    require_non_negative(ga.mutation_scale, "ga.mutation_scale");
    require(ga.tournament >= 1, "ga.tournament must be >= 1, got " + std::to_string(ga.tournament));
    require(ga.elites >= 0 && ga.elites <= particles,
            "ga.elites must be in [0, particles], got " + std::to_string(ga.elites));
    require(max_restarts >= 0, "max_restarts must be >= 0, got " + std::to_string(max_restarts));
    require(stall_iterations >= 0,
            "stall_iterations must be >= 0, got " + std::to_string(stall_iterations));
    require(std::isfinite(corridor_spread) && corridor_spread >= 0.0,
            "corridor_spread must be finite and >= 0, got " + std::to_string(corridor_spread));
    refinement.validate();
    corridor.validate();
    require(refine_candidates >= 1,
            "refine_candidates must be >= 1, got " + std::to_string(refine_candidates));
    require(swarm_threads >= 0 && swarm_threads <= 2,
            "swarm_threads must be 0 (automatic), 1 or 2, got " + std::to_string(swarm_threads));
    require_non_negative(time_budget_ms, "time_budget_ms");
    require(max_evaluations == 0 || max_evaluations >= particles,
            "max_evaluations must be 0 (no budget) or at least particles (M), got " +
                std::to_string(max_evaluations));
    for (const int it : snapshot_iterations) {
        require(it >= 0 && it <= iterations, "snapshot iteration " + std::to_string(it) +
                                                 " is outside [0, iterations]");
    }
    require_plan_resources(particles, vertices, iterations, max_restarts, record_history,
                           static_cast<std::int64_t>(snapshot_iterations.size()));
    require_swarm_coefficient(pso.inertia, "pso.inertia");
    require_swarm_coefficient(pso.cognitive, "pso.cognitive");
    require_swarm_coefficient(pso.social, "pso.social");
    require_swarm_coefficient(gsa.g0, "gsa.g0");
}

struct PlanningContext::FieldSlot {
    std::once_flag once;
    std::atomic<bool> computed{false};
    PotentialField field;
};

struct PlanningContext::ReachSlot {
    std::once_flag once;
    Reach reach = Reach::Joined;
};

struct PlanningContext::RouteSlot {
    std::once_flag once;
    detail::FreeRoute found;
};

PlanningContext::PlanningContext(Problem problem, PotentialFieldConfig field_config,
                                 FitnessConfig fitness_config, FieldTiming field_timing)
    : problem_((problem.validate(), std::move(problem))),
      field_config_((field_config.validate(), field_config)),
      field_timing_(field_timing),
      field_(std::make_shared<FieldSlot>()),
      reach_(std::make_shared<ReachSlot>()),
      route_(std::make_shared<RouteSlot>()),
      evaluator_(problem_.map, problem_.safety_width, fitness_config) {
    if (field_timing_ == FieldTiming::Eager) (void)field();
}

const PotentialField& PlanningContext::field() const {
    std::call_once(field_->once, [this] {
        field_->field = compute_potential_field(problem_.map, problem_.finish, field_config_);
        field_->computed.store(true, std::memory_order_release);
    });
    return field_->field;
}

Reach PlanningContext::reachability() const {
    std::call_once(reach_->once, [this] {
        reach_->reach = check_reachability(problem_);
    });
    return reach_->reach;
}

const std::optional<PathPoints>& PlanningContext::free_space_route() const {
    // An interrupted search throws out of call_once, which leaves the route for the next call.
    std::call_once(route_->once, [this] {
        FitnessWorkspace workspace;
        route_->found = detail::free_space_route(evaluator_, problem_, workspace);
    });
    return route_->found.path;
}

RouteSearch PlanningContext::free_space_route_search() const {
    (void)free_space_route();
    return route_->found.search;
}

bool PlanningContext::field_computed() const {
    return field_->computed.load(std::memory_order_acquire);
}

std::uint64_t random_seed() {
    std::random_device device;
    return (static_cast<std::uint64_t>(device()) << 32) ^ static_cast<std::uint64_t>(device());
}


namespace {

// What a plan returns when the reachability check proved it impossible: the straight path of
// N vertices from the start to the nearest point of the finish, scored honestly (it touches,
// as every path must).
PlanResult no_way(const PlanningContext& context, const PlannerConfig& config, Method method,
                  std::uint64_t seed, Reach reach) {
    const Problem& problem = context.problem();
    PlanResult result;
    result.status = PlanStatus::NoWay;
    result.method = method;
    result.seed = seed;
    result.reach = reach;
    const Vec2 from = problem.start.a;
    const Vec2 to = problem.finish.nearest(from);
    const int n = config.vertices;
    result.path = PathPoints(n, 2);
    for (int k = 0; k < n; ++k) {
        const Vec2 q = from + (static_cast<double>(k) / (n - 1)) * (to - from);
        result.path(k, 0) = q.x();
        result.path(k, 1) = q.y();
    }
    result.best = context.evaluator().evaluate(result.path);
    result.evaluations = 1;
    return result;
}

}  // namespace

PlanResult plan(const PlanningContext& context, const PlannerConfig& config, Method method,
                std::uint64_t seed) {
    config.validate();
    const auto check_start = detail::Clock::now();
    std::optional<Reach> reach;
    if (config.check_reachability) reach = context.reachability();
    const double check_ms = detail::elapsed_ms(check_start);
    if (reach && *reach != Reach::Joined) {
        PlanResult result = no_way(context, config, method, seed, *reach);
        result.reachability_ms = check_ms;
        result.wall_ms = detail::elapsed_ms(check_start);
        return result;
    }
    // A lazy context computes its field here, outside the plan's clock and budgets, when
    // this plan will apply it; after the first time this is one atomic load.
    if (config.iterations > 0 && detail::weighting_of(method) != detail::Weighting::None) {
        (void)context.field();
    }
    detail::Swarm swarm(context, config, method, seed);
    PlanResult result = swarm.run();
    result.reach = reach;
    result.reachability_ms = check_ms;
    result.wall_ms += check_ms;
    return result;
}

PlanResult plan(const Problem& problem, const PlannerConfig& config, Method method,
                std::uint64_t seed, const PotentialFieldConfig& field_config,
                const FitnessConfig& fitness_config) {
    config.validate();  // before the field is computed
    return plan(PlanningContext(problem, field_config, fitness_config, FieldTiming::Lazy), config,
                method, seed);
}

std::vector<PlanResult> plan_batch(const std::vector<PlanJob>& jobs, const PlannerConfig& config,
                                   Method method, int threads) {
    config.validate();
    for (std::size_t k = 0; k < jobs.size(); ++k) {
        if (jobs[k].context == nullptr) {
            throw InvalidArgument("jobs[" + std::to_string(k) + "] has no planning context");
        }
    }
    std::vector<PlanResult> results(jobs.size());
    std::size_t workers = threads > 0 ? static_cast<std::size_t>(threads)
                                      : std::max(1u, std::thread::hardware_concurrency());
    workers = std::min(workers, std::max<std::size_t>(1, jobs.size()));
    // The batch's threads are busy with plans of their own: each swarm stays on its thread.
    PlannerConfig job_config = config;
    if (workers > 1) job_config.swarm_threads = 1;
    // Workers take the next job from a shared counter, so long and short plans balance.
    std::atomic<std::size_t> next{0};
    std::exception_ptr failure;
    std::mutex failure_mutex;
    // The calling thread polls its interrupt scope; a failure or an interrupt stops all.
    InterruptRelay relay;
    auto work = [&]() {
        for (std::size_t k = next++; k < jobs.size(); k = next++) {
            try {
                results[k] = plan(*jobs[k].context, job_config, method, jobs[k].seed);
            } catch (...) {  // rethrown on the calling thread once all workers stopped
                const std::lock_guard<std::mutex> lock(failure_mutex);
                if (!failure) failure = std::current_exception();
                next = jobs.size();
                relay.stop();
            }
        }
    };
    std::vector<std::thread> pool;
    pool.reserve(workers - 1);
    try {
        for (std::size_t t = 1; t < workers; ++t) {
            pool.emplace_back([&] {
                const InterruptRelay::WorkerScope scope(relay);
                work();
            });
        }
    } catch (const std::system_error&) {
        // Fewer threads than asked for: the jobs are shared through `next`, so the threads
        // that did start (and this one) still run them all.
    }
    work();
    relay.join(pool);
    if (failure) std::rethrow_exception(failure);
    return results;
}

}  // namespace hpso
