// The swarm engine behind every method of Table 3 (see planner.hpp for the encoding).
//
// One plan runs attempts of E iterations each. An attempt draws a fresh random swarm,
// evaluates it (iteration 0) and then steps it E times with the method's update rule; after
// every step all changed particles are evaluated and the bests updated. An attempt that ends
// without a collision-free path is followed by another, up to max_restarts. All buffers are
// sized before the first evaluation, so the iteration loop allocates nothing (history and
// snapshots aside, which are reserved up front for the first attempt).
#include "hpso/planner.hpp"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <chrono>
#include <cmath>
#include <random>
#include <system_error>
#include <thread>

#include "hpso/limits.hpp"
#include "hpso/random.hpp"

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

enum class Family { Pso, Gsa, Ga };
enum class Weighting { None, Fixed, Fuzzy };

Family family_of(Method m) {
    switch (m) {
        case Method::PsoNative:
        case Method::PsoPfn:
        case Method::HPso: return Family::Pso;
        case Method::GsaNative:
        case Method::GsaPfn:
        case Method::HGsa: return Family::Gsa;
        case Method::GaNative: break;
    }
    return Family::Ga;
}

Weighting weighting_of(Method m) {
    switch (m) {
        case Method::PsoPfn:
        case Method::GsaPfn: return Weighting::Fixed;
        case Method::HPso:
        case Method::HGsa: return Weighting::Fuzzy;
        default: return Weighting::None;
    }
}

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

PlanningContext::PlanningContext(Problem problem, FieldConfig field_config,
                                 FitnessConfig fitness_config, FieldTiming field_timing)
    : problem_((problem.validate(), std::move(problem))),
      field_config_((field_config.validate(), field_config)),
      field_timing_(field_timing),
      field_(std::make_shared<FieldSlot>()),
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

bool PlanningContext::field_computed() const {
    return field_->computed.load(std::memory_order_acquire);
}

Vec2 field_adjustment(const Vec2& q, const Vec2& next, const Vec2& s) {
    const Vec2 segment = next - q;  // L_{i,j}
    return segment.norm() * s - segment;  // ||L|| u_{i,j} = ||L|| s - L (eqs. 12-13)
}

std::uint64_t random_seed() {
    std::random_device device;
    return (static_cast<std::uint64_t>(device()) << 32) ^ static_cast<std::uint64_t>(device());
}

namespace {

using Clock = std::chrono::steady_clock;

double elapsed_ms(Clock::time_point since) {
    return std::chrono::duration<double, std::milli>(Clock::now() - since).count();
}

// Particle coordinates <-> path vertices. Coordinate 0 is the start vertex's arc length along
// the start segment, coordinates 1 ... D - 2 the turning points' (x, y), the last one the end
// vertex's arc length along the finish segment.
class Encoding {
   public:
    Encoding(const Problem& problem, int vertices)
        : start_(problem.start), finish_(problem.finish), vertices_(vertices),
          dims_(2 * (vertices - 2) + 2) {
        start_len_ = start_.length();
        finish_len_ = finish_.length();
        start_dir_ = start_len_ > 0.0 ? Vec2((start_.b - start_.a) / start_len_) : Vec2::Zero();
        finish_dir_ =
            finish_len_ > 0.0 ? Vec2((finish_.b - finish_.a) / finish_len_) : Vec2::Zero();
        lower_.assign(static_cast<std::size_t>(dims_), 0.0);
        upper_.assign(static_cast<std::size_t>(dims_), 0.0);
        for (int k = 1; k + 1 < dims_; k += 2) {
            upper_[static_cast<std::size_t>(k)] = problem.map.width() - 1.0;
            upper_[static_cast<std::size_t>(k + 1)] = problem.map.height() - 1.0;
        }
        upper_.front() = start_len_;
        upper_.back() = finish_len_;
        max_x_ = problem.map.width() - 1.0;
        max_y_ = problem.map.height() - 1.0;
    }

    [[nodiscard]] int dims() const { return dims_; }
    [[nodiscard]] int vertices() const { return vertices_; }
    [[nodiscard]] double lower(int k) const { return lower_[static_cast<std::size_t>(k)]; }
    [[nodiscard]] double upper(int k) const { return upper_[static_cast<std::size_t>(k)]; }
    [[nodiscard]] const Vec2& finish_direction() const { return finish_dir_; }

    // Vertices (x, y) interleaved into `path` (2 N doubles).
    void decode(const double* x, double* path) const {
        const Vec2 s = start_.a + x[0] * start_dir_;
        const Vec2 f = finish_.a + x[dims_ - 1] * finish_dir_;
        path[0] = s.x();
        path[1] = s.y();
        for (int k = 1; k + 1 < dims_; ++k) path[k + 1] = x[k];
        path[2 * vertices_ - 2] = f.x();
        path[2 * vertices_ - 1] = f.y();
        // Rounding may leave a sliding vertex a hair outside the map; pull it back in.
        clamp_to_map(path[0], path[1]);
        clamp_to_map(path[2 * vertices_ - 2], path[2 * vertices_ - 1]);
    }

    // The coordinates of a path of N vertices whose ends lie on the start and finish segments.
    void encode(const Eigen::Ref<const PathPoints>& path, double* x) const {
        const Eigen::Index last = path.rows() - 1;
        x[0] = std::clamp((Vec2(path(0, 0), path(0, 1)) - start_.a).dot(start_dir_), 0.0, start_len_);
        for (Eigen::Index k = 1; k < last; ++k) {
            x[2 * k - 1] = path(k, 0);
            x[2 * k] = path(k, 1);
        }
        x[dims_ - 1] = std::clamp((Vec2(path(last, 0), path(last, 1)) - finish_.a).dot(finish_dir_),
                                  0.0, finish_len_);
    }

    // Moves x into its box; a coordinate stopped by a wall loses its velocity there.
    void confine(double* x, double* v) const {
        for (int k = 0; k < dims_; ++k) {
            const auto i = static_cast<std::size_t>(k);
            if (x[k] < lower_[i]) {
                x[k] = lower_[i];
                if (v) v[k] = 0.0;
            } else if (x[k] > upper_[i]) {
                x[k] = upper_[i];
                if (v) v[k] = 0.0;
            }
        }
    }

   private:
    void clamp_to_map(double& x, double& y) const {
        x = std::clamp(x, 0.0, max_x_);
        y = std::clamp(y, 0.0, max_y_);
    }

    Segment start_, finish_;
    int vertices_, dims_;
    double start_len_ = 0.0, finish_len_ = 0.0;
    double max_x_ = 0.0, max_y_ = 0.0;
    Vec2 start_dir_, finish_dir_;
    std::vector<double> lower_, upper_;
};

// Where the line through a and b, continued past b, meets the line through d and c, continued
// past c; nothing when they are parallel or meet before b or c.
std::optional<Vec2> corner_of(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
    const Vec2 u = b - a, v = c - d, w = d - a;
    const double turn = cross(u, v);
    if (!(std::abs(turn) > 1e-12 * u.norm() * v.norm())) return std::nullopt;  // also u or v 0
    const double s = cross(w, v) / turn;  // a + s u = d + t v
    const double t = cross(w, u) / turn;
    if (s < 1.0 || t < 1.0) return std::nullopt;
    return Vec2(a + s * u);
}

// The path with exactly `vertices` vertices and about the same shape, collision free when
// the path is. A shorter path gets its longest segments halved. A longer one (the corridor
// search wraps an obstacle's corner in several short segments) loses vertices in pairs: two
// neighbouring turning points b, c become the point where the segments before and after them
// meet when continued, which lies outside the corner, if the new path stays collision free;
// the pair that lengthens the path least goes first. Nothing when no such merge is left.
std::optional<PathPoints> with_vertex_count(const PathPoints& path, int vertices,
                                            const FitnessEvaluator& evaluator,
                                            FitnessWorkspace& workspace) {
    std::vector<Vec2> points;
    for (Eigen::Index k = 0; k < path.rows(); ++k) points.emplace_back(path(k, 0), path(k, 1));
    PathPoints piece(3, 2);
    while (static_cast<int>(points.size()) > vertices) {
        struct Merge {
            double added;
            std::size_t first;
            Vec2 corner;
        };
        std::vector<Merge> merges;
        for (std::size_t i = 1; i + 2 < points.size(); ++i) {
            const Vec2 &a = points[i - 1], &b = points[i], &c = points[i + 1], &d = points[i + 2];
            const std::optional<Vec2> x = corner_of(a, b, c, d);
            if (!x || !evaluator.map().contains(*x)) continue;
            const double added = (*x - a).norm() + (d - *x).norm() -
                                 ((b - a).norm() + (c - b).norm() + (d - c).norm());
            merges.push_back({added, i, *x});
        }
        std::sort(merges.begin(), merges.end(), [](const Merge& l, const Merge& r) {
            return l.added != r.added ? l.added < r.added : l.first < r.first;
        });
        bool merged = false;
        for (const Merge& m : merges) {
            const Vec2 &a = points[m.first - 1], &d = points[m.first + 2];
            piece << a.x(), a.y(), m.corner.x(), m.corner.y(), d.x(), d.y();
            if (!evaluator.collision_free(piece, workspace)) continue;
            points[m.first] = m.corner;
            points.erase(points.begin() + static_cast<std::ptrdiff_t>(m.first) + 1);
            merged = true;
            break;
        }
        if (!merged) return std::nullopt;
    }
    while (static_cast<int>(points.size()) < vertices) {
        std::size_t longest = 1;
        for (std::size_t k = 2; k < points.size(); ++k) {
            if ((points[k] - points[k - 1]).squaredNorm() >
                (points[longest] - points[longest - 1]).squaredNorm()) {
                longest = k;
            }
        }
        const Vec2 middle = 0.5 * (points[longest] + points[longest - 1]);
        points.insert(points.begin() + static_cast<std::ptrdiff_t>(longest), middle);
    }
    PathPoints out(vertices, 2);
    for (int k = 0; k < vertices; ++k) {
        out(k, 0) = points[static_cast<std::size_t>(k)].x();
        out(k, 1) = points[static_cast<std::size_t>(k)].y();
    }
    return out;
}

// Gaussian N(0, 1) by Box-Muller from the portable generator.
double gaussian(SplitMix64& rng) {
    const double u1 = 1.0 - rng.uniform();  // (0, 1]
    const double u2 = rng.uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

class Engine {
   public:
    Engine(const PlanningContext& context, const PlannerConfig& config, Method method,
           std::uint64_t seed)
        : ctx_(context),
          cfg_(config),
          family_(family_of(method)),
          weighting_(weighting_of(method)),
          enc_(context.problem(), config.vertices),
          M_(config.particles),
          N_(config.vertices),
          D_(enc_.dims()),
          // GSA's masses and GA's tournaments rank every particle, and the history averages
          // them, so those need every fitness exactly.
          lazy_(family_ == Family::Pso && !config.record_history) {
        rng_.state = seed;
        result_.seed = seed;
        result_.method = method;
        const auto md = static_cast<std::size_t>(M_) * static_cast<std::size_t>(D_);
        x_.assign(md, 0.0);
        v_.assign(md, 0.0);
        next_.assign(md, 0.0);
        local_best_.assign(md, 0.0);
        paths_.assign(static_cast<std::size_t>(M_) * static_cast<std::size_t>(2 * N_), 0.0);
        fitness_.assign(static_cast<std::size_t>(M_), FitnessResult{});
        local_best_fit_.assign(static_cast<std::size_t>(M_), -1.0);
        local_best_bound_.assign(static_cast<std::size_t>(M_), FitnessThreshold{});
        swarm_best_.assign(static_cast<std::size_t>(D_), 0.0);
        best_path_.assign(static_cast<std::size_t>(2 * N_), 0.0);
        alpha_.assign(static_cast<std::size_t>(D_), 0.0);
        order_.resize(static_cast<std::size_t>(M_));
        mass_.assign(static_cast<std::size_t>(M_), 0.0);
        gsa_accel_.assign(static_cast<std::size_t>(D_), 0.0);
        const auto elites = static_cast<std::size_t>(cfg_.ga.elites);
        elite_fit_.assign(elites, FitnessResult{});
        elite_paths_.assign(elites * 2 * static_cast<std::size_t>(N_), 0.0);
        if (cfg_.record_history) {
            result_.history.reserve(static_cast<std::size_t>(cfg_.iterations) + 1);
        }
        result_.snapshots.reserve(cfg_.snapshot_iterations.size());
    }

    PlanResult run() {
        start_time_ = Clock::now();
        if (cfg_.corridor_seed) search_corridor();
        bool stopped = false;
        for (int attempt = 0; attempt <= cfg_.max_restarts; ++attempt) {
            stopped = !run_attempt(attempt);
            if (stopped || best_.collision_free) break;
        }
        result_.best = best_;
        result_.path = PathPoints(N_, 2);
        std::copy(best_path_.begin(), best_path_.end(), result_.path.data());
        if (cfg_.refine) {
            refine_best();
        } else if (!best_.collision_free && result_.corridor_path.rows() >= 2) {
            // The corridor search's path was too long to seed the swarm, which found nothing.
            result_.path = result_.corridor_path;
            result_.best = ctx_.evaluator().evaluate(result_.path, workspace_);
        }
        result_.wall_ms = elapsed_ms(start_time_);
        if (stopped) {
            result_.status = PlanStatus::Budget;
        } else {
            result_.status = result_.best.collision_free ? PlanStatus::Found : PlanStatus::NotFound;
        }
        return std::move(result_);
    }

   private:
    double* x(int i) { return x_.data() + static_cast<std::ptrdiff_t>(i) * D_; }
    double* v(int i) { return v_.data() + static_cast<std::ptrdiff_t>(i) * D_; }
    double* path(int i) { return paths_.data() + static_cast<std::ptrdiff_t>(i) * 2 * N_; }
    double* local_best(int i) { return local_best_.data() + static_cast<std::ptrdiff_t>(i) * D_; }
    FitnessResult& fit(int i) { return fitness_[static_cast<std::size_t>(i)]; }

    void search_corridor() {
        const auto corridor_start = Clock::now();
        std::optional<PathPoints> found = corridor_path(ctx_.evaluator(), ctx_.problem(),
                                                        cfg_.corridor, &result_.corridor_stats);
        if (found) {
            result_.corridor_path = std::move(*found);
            if (const auto fitted = with_vertex_count(result_.corridor_path, N_,
                                                        ctx_.evaluator(), workspace_)) {
                corridor_seed_.assign(static_cast<std::size_t>(D_), 0.0);
                enc_.encode(*fitted, corridor_seed_.data());
                result_.corridor_seeded = true;
            }
        }
        result_.corridor_ms = elapsed_ms(corridor_start);
    }

    void refine_best() {
        const auto refine_start = Clock::now();
        result_.unrefined_path = result_.path;
        result_.unrefined = result_.best;
        const FitnessEvaluator& evaluator = ctx_.evaluator();
        if (!result_.best.collision_free && result_.corridor_path.rows() >= 2) {
            // The swarm found nothing but the corridor search did (its path had too many
            // vertices to seed the swarm): that path is the one to refine.
            result_.unrefined_path = result_.corridor_path;
            result_.unrefined = evaluator.evaluate(result_.unrefined_path, workspace_);
            result_.path = refine_path(evaluator, ctx_.problem(), result_.unrefined_path,
                                       cfg_.refinement, workspace_, &result_.refine_stats);
            result_.refine_candidates = 1;
            result_.best = evaluator.evaluate(result_.path, workspace_);
        } else if (result_.best.collision_free) {
            result_.path = refine_path(evaluator, ctx_.problem(), result_.unrefined_path,
                                       cfg_.refinement, workspace_, &result_.refine_stats);
            int tried = 1;
            // Other corridors: the particles' collision-free bests, best first.
            const double k_bias = evaluator.config().k_bias;
            sort_order_descending(
                [&](int i) { return local_best_fit_[static_cast<std::size_t>(i)]; });
            PathPoints candidate(N_, 2);
            for (int rank = 0; rank < M_ && tried < cfg_.refine_candidates; ++rank) {
                const int i = order_[static_cast<std::size_t>(rank)];
                if (local_best_fit_[static_cast<std::size_t>(i)] <= k_bias) break;
                enc_.decode(local_best(i), candidate.data());
                if (candidate == result_.unrefined_path) continue;
                ++tried;
                refine_candidate(candidate);
            }
            // The corridor search's own path, unless the swarm's best is still its seed.
            if (result_.corridor_path.rows() >= 2) {
                bool seed_is_best = false;
                if (result_.corridor_seeded) {
                    enc_.decode(corridor_seed_.data(), candidate.data());
                    seed_is_best = candidate == result_.unrefined_path;
                }
                if (!seed_is_best) {
                    ++tried;
                    refine_candidate(result_.corridor_path);
                }
            }
            result_.refine_candidates = tried;
            result_.best = evaluator.evaluate(result_.path, workspace_);
        }
        result_.refine_ms = elapsed_ms(refine_start);
    }

    // Refines one more collision-free path and keeps it when it ends up shorter.
    void refine_candidate(const PathPoints& candidate) {
        RefineStats stats;
        PathPoints refined = refine_path(ctx_.evaluator(), ctx_.problem(), candidate,
                                         cfg_.refinement, workspace_, &stats);
        result_.refine_stats.segment_checks += stats.segment_checks;
        if (stats.refined && stats.length_after < result_.refine_stats.length_after) {
            const std::int64_t checks = result_.refine_stats.segment_checks;
            result_.refine_stats = stats;
            result_.refine_stats.segment_checks = checks;
            result_.path = std::move(refined);
        }
    }

    // Would the next `count` evaluations break a budget? Checked between iterations.
    bool budget_left(std::int64_t count) const {
        if (cfg_.max_evaluations > 0 && result_.evaluations + count > cfg_.max_evaluations) {
            return false;
        }
        return !(cfg_.time_budget_ms > 0.0 && elapsed_ms(start_time_) >= cfg_.time_budget_ms);
    }

    // Scores particle i (decoding its path first) and updates the bests.
    void evaluate(int i) {
        double* p = path(i);
        enc_.decode(x(i), p);
        const Eigen::Map<const PathPoints> view(p, N_, 2);
        ++result_.evaluations;
        if (lazy_) {
            // Only a path that beats the particle's own best changes anything (the particle's
            // best bounds the swarm's and the plan's from below), so other paths need not be
            // scored exactly. The plan stays bit-identical to exact scoring.
            const auto better = ctx_.evaluator().evaluate_if_above(
                view, local_best_bound_[static_cast<std::size_t>(i)], workspace_);
            if (!better) return;
            fit(i) = *better;
        } else {
            fit(i) = ctx_.evaluator().evaluate(view, workspace_);
        }
        const FitnessResult& f = fit(i);
        if (f.collision_free && result_.first_free_iteration < 0) {
            result_.first_free_restart = attempt_;
            result_.first_free_iteration = iteration_;
            result_.first_free_ms = elapsed_ms(start_time_);
        }
        if (f.fitness > local_best_fit_[static_cast<std::size_t>(i)]) {
            local_best_fit_[static_cast<std::size_t>(i)] = f.fitness;
            if (lazy_) local_best_bound_[static_cast<std::size_t>(i)] = ctx_.evaluator().threshold(f.fitness, N_);
            std::copy(x(i), x(i) + D_, local_best(i));
        }
        if (f.fitness > swarm_best_fit_) {
            swarm_best_fit_ = f.fitness;
            std::copy(x(i), x(i) + D_, swarm_best_.begin());
        }
        if (!have_best_ || f.fitness > best_.fitness) {
            have_best_ = true;
            best_ = f;
            result_.best_restart = attempt_;
            result_.best_iteration = iteration_;
            std::copy(p, p + 2 * N_, best_path_.begin());
        }
    }

    void initialise() {
        for (int i = 0; i < M_; ++i) {
            double* xi = x(i);
            for (int k = 0; k < D_; ++k) {
                xi[k] = enc_.lower(k) + rng_.uniform() * (enc_.upper(k) - enc_.lower(k));
            }
            std::fill(v(i), v(i) + D_, 0.0);
            local_best_fit_[static_cast<std::size_t>(i)] = -1.0;
            local_best_bound_[static_cast<std::size_t>(i)] = ctx_.evaluator().threshold(-1.0, N_);
        }
        // Without a spread the other particles start as they would without the seed.
        if (attempt_ == 0 && !corridor_seed_.empty()) {
            std::copy(corridor_seed_.begin(), corridor_seed_.end(), x(0));
            if (cfg_.corridor_spread > 0.0) {
                for (int i = 1; i < M_; ++i) {
                    double* xi = x(i);
                    for (int k = 0; k < D_; ++k) {
                        xi[k] = corridor_seed_[static_cast<std::size_t>(k)] +
                                cfg_.corridor_spread * gaussian(rng_);
                    }
                    enc_.confine(xi, nullptr);
                }
            }
        }
        swarm_best_fit_ = -1.0;
        for (int i = 0; i < M_; ++i) evaluate(i);
    }

    // Returns false when a budget stopped the attempt.
    bool run_attempt(int attempt) {
        // The first swarm is always scored, so that even a spent budget returns a real path.
        if (attempt > 0 && !budget_left(M_)) return false;
        attempt_ = attempt;
        iteration_ = 0;
        result_.restarts = attempt;
        initialise();
        const double sigma0 = swarm_spread(x_.data(), M_, D_);
        double sigma = sigma0, sigma_prev = sigma0;
        record(attempt, 0, sigma0, 0.0, 0.0);
        const std::int64_t per_iteration = family_ == Family::Ga ? M_ - cfg_.ga.elites : M_;
        double last_best = best_.fitness;
        int since_improvement = 0;
        for (int t = 1; t <= cfg_.iterations; ++t) {
            if (!budget_left(per_iteration)) return false;
            if (cfg_.stall_iterations > 0 && best_.collision_free) {
                since_improvement = best_.fitness > last_best ? 0 : since_improvement + 1;
                last_best = best_.fitness;
                if (since_improvement > cfg_.stall_iterations) break;
            }
            iteration_ = t;
            double w_field = 0.0;
            if (weighting_ == Weighting::Fixed) {
                w_field = cfg_.fixed_w_field;
            } else if (weighting_ == Weighting::Fuzzy) {
                const FuzzyInputs in = behaviour_inputs(sigma, sigma_prev, sigma0);
                w_field = fuzzy_w_field(in.sigma_ratio, in.sigma_dot_ratio, cfg_.fuzzy);
            }
            switch (family_) {
                case Family::Pso: step_pso(w_field); break;
                case Family::Gsa: step_gsa(w_field, t); break;
                case Family::Ga: step_ga(); break;
            }
            ++result_.iterations;
            sigma_prev = sigma;
            sigma = swarm_spread(x_.data(), M_, D_);
            record(attempt, t, sigma, sigma - sigma_prev, w_field);
        }
        return true;
    }

    void record(int attempt, int t, double sigma, double sigma_dot, double w_field) {
        if (cfg_.record_history) {
            double mean = 0.0;
            for (int i = 0; i < M_; ++i) mean += fit(i).fitness;
            IterationStats s;
            s.restart = attempt;
            s.iteration = t;
            s.best_fitness = best_.fitness;
            s.mean_fitness = mean / M_;
            s.sigma = sigma;
            s.sigma_dot = sigma_dot;
            s.w_field = w_field;
            result_.history.push_back(s);
        }
        const auto& wanted = cfg_.snapshot_iterations;
        if (std::find(wanted.begin(), wanted.end(), t) != wanted.end()) {
            result_.snapshots.push_back(SwarmSnapshot{attempt, t, N_, paths_});
        }
    }

    // alpha_pot of eqs. 12-13 for particle i into alpha_ (coordinates of its D-vector). The
    // start vertex gets none; the end vertex keeps the component along the finish line.
    void field_term(int i) {
        const double* p = path(i);
        const VectorField& net = ctx_.field().net;
        std::fill(alpha_.begin(), alpha_.end(), 0.0);
        for (int j = 0; j + 1 < N_; ++j) {
            const Vec2 q(p[2 * j], p[2 * j + 1]);
            const Vec2 next(p[2 * j + 2], p[2 * j + 3]);
            const Vec2 move = field_adjustment(q, next, net.sample(q));
            if (j + 2 < N_) {  // vertex j + 1 is a turning point
                alpha_[static_cast<std::size_t>(2 * j + 1)] = move.x();
                alpha_[static_cast<std::size_t>(2 * j + 2)] = move.y();
            } else {
                alpha_.back() = move.dot(enc_.finish_direction());
            }
        }
    }

    // V = W_field alpha_pot + (1 - W_field) alpha, clamped; X += V; X kept in its box.
    void apply(int i, const double* alpha_method, double w_field) {
        if (w_field > 0.0) field_term(i);
        double* xi = x(i);
        double* vi = v(i);
        const double limit = cfg_.velocity_limit;
        for (int k = 0; k < D_; ++k) {
            double vk = (1.0 - w_field) * alpha_method[k];
            if (w_field > 0.0) vk += w_field * alpha_[static_cast<std::size_t>(k)];
            vi[k] = std::clamp(vk, -limit, limit);
            xi[k] += vi[k];
        }
        enc_.confine(xi, vi);
    }

    void step_pso(double w_field) {
        const PsoParams& pso = cfg_.pso;
        for (int i = 0; i < M_; ++i) {
            double* xi = x(i);
            const double* vi = v(i);
            const double* li = local_best(i);
            double* a = next_.data();  // alpha_pso, eq. 11
            for (int k = 0; k < D_; ++k) {
                double phi1 = 0.0, phi2 = 0.0;  // 32 bits each are plenty for eq. 7
                rng_.uniform_pair(phi1, phi2);
                a[k] = pso.inertia * vi[k] + pso.cognitive * phi1 * (li[k] - xi[k]) +
                       pso.social * phi2 * (swarm_best_[static_cast<std::size_t>(k)] - xi[k]);
            }
            apply(i, a, w_field);
        }
        for (int i = 0; i < M_; ++i) evaluate(i);
    }

    // GSA: each agent is pulled by the K heaviest (fittest) agents with G(t) = G0 e^(-alpha t/E);
    // v = rand v + a (Rashedi et al. 2009). Updates use the positions before the step.
    void step_gsa(double w_field, int t) {
        const GsaParams& gsa = cfg_.gsa;
        double best = fit(0).fitness, worst = best;
        for (int i = 1; i < M_; ++i) {
            best = std::max(best, fit(i).fitness);
            worst = std::min(worst, fit(i).fitness);
        }
        double total = 0.0;
        for (int i = 0; i < M_; ++i) {
            const double m = best > worst ? (fit(i).fitness - worst) / (best - worst) : 1.0;
            mass_[static_cast<std::size_t>(i)] = m;
            total += m;
        }
        for (double& m : mass_) m = total > 0.0 ? m / total : 1.0 / M_;
        const double progress = cfg_.iterations > 0 ? static_cast<double>(t) / cfg_.iterations : 1.0;
        const double g = gsa.g0 * std::exp(-gsa.alpha * progress);
        const int final_k = gsa.final_attractors;
        const int k_best = std::clamp(
            static_cast<int>(std::lround(final_k + (1.0 - progress) * (M_ - final_k))), final_k, M_);
        sort_order_descending([&](int i) { return mass_[static_cast<std::size_t>(i)]; });
        std::copy(x_.begin(), x_.end(), next_.begin());  // positions before the step
        std::vector<double>& before = next_;
        for (int i = 0; i < M_; ++i) {
            const double* xi = before.data() + static_cast<std::ptrdiff_t>(i) * D_;
            double* a = gsa_accel_.data();
            std::fill(a, a + D_, 0.0);
            for (int r = 0; r < k_best; ++r) {
                const int j = order_[static_cast<std::size_t>(r)];
                if (j == i) continue;
                const double* xj = before.data() + static_cast<std::ptrdiff_t>(j) * D_;
                double dist2 = 0.0;
                for (int k = 0; k < D_; ++k) dist2 += (xj[k] - xi[k]) * (xj[k] - xi[k]);
                const double pull = rng_.uniform() * g * mass_[static_cast<std::size_t>(j)] /
                                    (std::sqrt(dist2) + gsa.epsilon);
                for (int k = 0; k < D_; ++k) a[k] += pull * (xj[k] - xi[k]);
            }
            const double* vi = v(i);
            for (int k = 0; k < D_; ++k) a[k] += rng_.uniform() * vi[k];  // alpha_gsa
            apply(i, a, w_field);
        }
        for (int i = 0; i < M_; ++i) evaluate(i);
    }

    // order_ = particle indices by falling key, ties in index order. An insertion sort: M is
    // small, and std::stable_sort would allocate a buffer every iteration.
    template <class Key>
    void sort_order_descending(Key key) {
        for (int i = 0; i < M_; ++i) {
            const double k = key(i);
            int j = i;
            for (; j > 0 && key(order_[static_cast<std::size_t>(j - 1)]) < k; --j) {
                order_[static_cast<std::size_t>(j)] = order_[static_cast<std::size_t>(j - 1)];
            }
            order_[static_cast<std::size_t>(j)] = i;
        }
    }

    int tournament() {
        int winner = static_cast<int>(rng_.next() % static_cast<std::uint64_t>(M_));
        for (int r = 1; r < cfg_.ga.tournament; ++r) {
            const int rival = static_cast<int>(rng_.next() % static_cast<std::uint64_t>(M_));
            if (fit(rival).fitness > fit(winner).fitness) winner = rival;
        }
        return winner;
    }

    // One generation: elites survive unchanged; the rest are children of tournament winners,
    // crossed over (one cut between vertices, tails swapped) with probability crossover_rate
    // and mutated per coordinate with probability mutation_rate.
    void step_ga() {
        const GaParams& ga = cfg_.ga;
        sort_order_descending([&](int i) { return fit(i).fitness; });
        for (int e = 0; e < ga.elites; ++e) {
            const int i = order_[static_cast<std::size_t>(e)];
            std::copy(x(i), x(i) + D_, next_.data() + static_cast<std::ptrdiff_t>(e) * D_);
            elite_fit_[static_cast<std::size_t>(e)] = fit(i);
            std::copy(path(i), path(i) + 2 * N_,
                      elite_paths_.data() + static_cast<std::ptrdiff_t>(e) * 2 * N_);
        }
        // Cut points sit between vertices: after coordinate 0, after each (x, y) pair.
        const int genes = N_;
        for (int c = ga.elites; c < M_; c += 2) {
            double* child_a = next_.data() + static_cast<std::ptrdiff_t>(c) * D_;
            double* child_b = c + 1 < M_ ? child_a + D_ : gsa_accel_.data();
            const double* pa = x(tournament());
            const double* pb = x(tournament());
            std::copy(pa, pa + D_, child_a);
            std::copy(pb, pb + D_, child_b);
            if (genes > 1 && rng_.uniform() < ga.crossover_rate) {
                const int cut_gene = 1 + static_cast<int>(rng_.next() % static_cast<std::uint64_t>(genes - 1));
                const int cut = 2 * cut_gene - 1;  // first coordinate of vertex cut_gene
                for (int k = cut; k < D_; ++k) std::swap(child_a[k], child_b[k]);
            }
            for (double* child : {child_a, child_b}) {
                for (int k = 0; k < D_; ++k) {
                    if (rng_.uniform() < ga.mutation_rate) child[k] += ga.mutation_scale * gaussian(rng_);
                }
                enc_.confine(child, nullptr);
            }
        }
        std::swap(x_, next_);
        for (int e = 0; e < ga.elites; ++e) {  // known fitness: not evaluated again
            fit(e) = elite_fit_[static_cast<std::size_t>(e)];
            std::copy(elite_paths_.data() + static_cast<std::ptrdiff_t>(e) * 2 * N_,
                      elite_paths_.data() + static_cast<std::ptrdiff_t>(e + 1) * 2 * N_, path(e));
        }
        for (int i = ga.elites; i < M_; ++i) evaluate(i);
    }

    const PlanningContext& ctx_;
    const PlannerConfig& cfg_;
    Family family_;
    Weighting weighting_;
    Encoding enc_;
    int M_, N_, D_;
    bool lazy_;
    SplitMix64 rng_;
    FitnessWorkspace workspace_;
    std::vector<double> x_, v_, next_, local_best_, paths_, swarm_best_, best_path_, alpha_;
    std::vector<double> mass_, gsa_accel_, elite_paths_;
    std::vector<double> corridor_seed_;  // D coordinates; empty: no seed
    std::vector<FitnessResult> fitness_, elite_fit_;
    std::vector<double> local_best_fit_;
    std::vector<FitnessThreshold> local_best_bound_;
    std::vector<int> order_;
    double swarm_best_fit_ = -1.0;
    FitnessResult best_;
    bool have_best_ = false;
    int attempt_ = 0, iteration_ = 0;  // where the evaluations being made belong
    Clock::time_point start_time_;
    PlanResult result_;
};

}  // namespace

PlanResult plan(const PlanningContext& context, const PlannerConfig& config, Method method,
                std::uint64_t seed) {
    config.validate();
    // A lazy context computes its field here, outside the plan's clock and budgets, when
    // this plan will apply it; after the first time this is one atomic load.
    if (config.iterations > 0 && weighting_of(method) != Weighting::None) (void)context.field();
    Engine engine(context, config, method, seed);
    return engine.run();
}

PlanResult plan(const Problem& problem, const PlannerConfig& config, Method method,
                std::uint64_t seed, const FieldConfig& field_config,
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
    // Workers take the next job from a shared counter, so long and short plans balance.
    std::atomic<std::size_t> next{0};
    std::exception_ptr failure;
    std::mutex failure_mutex;
    auto work = [&]() {
        for (std::size_t k = next++; k < jobs.size(); k = next++) {
            try {
                results[k] = plan(*jobs[k].context, config, method, jobs[k].seed);
            } catch (...) {  // rethrown on the calling thread once all workers stopped
                const std::lock_guard<std::mutex> lock(failure_mutex);
                if (!failure) failure = std::current_exception();
                next = jobs.size();
            }
        }
    };
    std::vector<std::thread> pool;
    pool.reserve(workers - 1);
    try {
        for (std::size_t t = 1; t < workers; ++t) pool.emplace_back(work);
    } catch (const std::system_error&) {
        // Fewer threads than asked for: the jobs are shared through `next`, so the threads
        // that did start (and this one) still run them all.
    }
    work();
    for (auto& thread : pool) thread.join();
    if (failure) std::rethrow_exception(failure);
    return results;
}

}  // namespace hpso
