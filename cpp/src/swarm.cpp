// The swarm engine's shared part (swarm.hpp): encoding, evaluations and bests, the field
// term and its weighting, restarts, budgets, the corridor seed and the refinement stage.
#include "swarm.hpp"

#include <algorithm>
#include <cmath>
#include <optional>


namespace hpso::detail {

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

namespace {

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

}  // namespace

Swarm::Swarm(const PlanningContext& context, const PlannerConfig& config, Method method,
             std::uint64_t seed)
    : ctx_(context),
      cfg_(config),
      family_(family_of(method)),
      weighting_(weighting_of(method)),
      enc_(context.problem(), config.vertices,
           config.reflect_at_box && family_ == Family::Pso),
      M_(config.particles),
      N_(config.vertices),
      D_(enc_.dims()),
      // GSA's masses and GA's tournaments rank every particle, and the history averages
      // them, so those need every fitness exactly.
      lazy_(family_ == Family::Pso && !config.record_history),
      // GSA and GA step on one thread; so does a swarm of one particle.
      swarm_threads_(family_ == Family::Pso && M_ >= 2 ? config.swarm_threads : 1) {
    if (config.stall_iterations > 0) serial_steps_first_ = config.stall_iterations + 1;
    if (weighting_ == Weighting::Fuzzy) cfg_.fuzzy.validate();  // once, for every iteration's W_field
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
    for (Lane& lane : lanes_) {
        lane.field.assign(static_cast<std::size_t>(D_), 0.0);
        lane.field_offsets.assign(2 * static_cast<std::size_t>(N_ - 1), 0);
    }
    order_.resize(static_cast<std::size_t>(M_));
    turning_points_.resize(static_cast<std::size_t>(N_ - 2));
    mass_.assign(static_cast<std::size_t>(M_), 0.0);
    scratch_.assign(static_cast<std::size_t>(D_), 0.0);
    const auto elites = static_cast<std::size_t>(cfg_.ga.elites);
    elite_fit_.assign(elites, FitnessResult{});
    elite_paths_.assign(elites * 2 * static_cast<std::size_t>(N_), 0.0);
    if (cfg_.record_history) {
        result_.history.reserve(static_cast<std::size_t>(cfg_.iterations) + 1);
    }
    result_.snapshots.reserve(cfg_.snapshot_iterations.size());
}

namespace {

// On a cache line of its own: the automatic swarm-thread rule reads it every step, and it
// must not share a line with anything a helper thread writes.
struct alignas(64) RunningPlans {
    std::atomic<int> count{0};
} g_running_plans;

// Counts a plan as running while it lives.
struct RunningPlan {
    RunningPlan() { g_running_plans.count.fetch_add(1, std::memory_order_relaxed); }
    ~RunningPlan() { g_running_plans.count.fetch_sub(1, std::memory_order_relaxed); }
    RunningPlan(const RunningPlan&) = delete;
    RunningPlan& operator=(const RunningPlan&) = delete;
};

}  // namespace

int running_plans() { return g_running_plans.count.load(std::memory_order_relaxed); }

PlanResult Swarm::run() {
    const RunningPlan running;
    start_time_ = Clock::now();
    if (cfg_.corridor_seed) search_corridor();
    // A corridor path too long for N vertices is collision free, but no particle can hold
    // it: the swarm would start without it and, on maps where N vertices cannot follow the
    // corridor, spend every attempt on touching paths before that path is returned anyway.
    // So it is the plan at once, when it is collision free under the fitness (the grid's
    // guarantee can fail for a robot only a few pixels wide; the swarm then runs as usual).
    const bool corridor_is_plan = result_.corridor_path.rows() >= 2 &&
                                  !result_.corridor_seeded &&
                                  ctx_.evaluator().collision_free(result_.corridor_path, workspace_);
    bool stopped = false;
    for (int attempt = 0; attempt <= cfg_.max_restarts && !corridor_is_plan; ++attempt) {
        stopped = !run_attempt(attempt);
        if (stopped || best_.collision_free) break;
    }
    result_.best = best_;
    result_.path = PathPoints(N_, 2);
    std::copy(best_path_.begin(), best_path_.end(), result_.path.data());
    if (cfg_.refine) {
        refine_best();
    } else if (!best_.collision_free && result_.corridor_path.rows() >= 2) {
        // The corridor search's path has too many vertices to seed the swarm: that path is
        // the plan.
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

void Swarm::search_corridor() {
    const auto corridor_start = Clock::now();
    CorridorOutcome found = corridor_path(ctx_.evaluator(), ctx_.problem(), cfg_.corridor);
    result_.corridor_stats = found.stats;
    if (found.path) {
        result_.corridor_path = std::move(*found.path);
        if (const auto fitted = with_vertex_count(result_.corridor_path, N_,
                                                    ctx_.evaluator(), workspace_)) {
            corridor_seed_.assign(static_cast<std::size_t>(D_), 0.0);
            enc_.encode(*fitted, corridor_seed_.data());
            result_.corridor_seeded = true;
        }
    }
    result_.corridor_ms = elapsed_ms(corridor_start);
}

void Swarm::refine_best() {
    const auto refine_start = Clock::now();
    result_.unrefined_path = result_.path;
    result_.unrefined = result_.best;
    const FitnessEvaluator& evaluator = ctx_.evaluator();
    if (!result_.best.collision_free && result_.corridor_path.rows() >= 2) {
        // The corridor search's path had too many vertices to seed the swarm (which then
        // did not run), or the swarm found nothing: that path is the one to refine.
        result_.unrefined_path = result_.corridor_path;
        result_.unrefined = evaluator.evaluate(result_.unrefined_path, workspace_);
        RefineOutcome refined = refine_path(evaluator, ctx_.problem(), result_.unrefined_path,
                                            cfg_.refinement, workspace_);
        result_.path = std::move(refined.path);
        result_.refine_stats = refined.stats;
        result_.refine_candidates = 1;
        result_.best = evaluator.evaluate(result_.path, workspace_);
    } else if (result_.best.collision_free) {
        RefineOutcome refined = refine_path(evaluator, ctx_.problem(), result_.unrefined_path,
                                            cfg_.refinement, workspace_);
        result_.path = std::move(refined.path);
        result_.refine_stats = refined.stats;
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
void Swarm::refine_candidate(const PathPoints& candidate) {
    RefineOutcome refined =
        refine_path(ctx_.evaluator(), ctx_.problem(), candidate, cfg_.refinement, workspace_);
    const RefineStats& stats = refined.stats;
    result_.refine_stats.segment_checks += stats.segment_checks;
    if (stats.refined && stats.length_after < result_.refine_stats.length_after) {
        const std::int64_t checks = result_.refine_stats.segment_checks;
        result_.refine_stats = stats;
        result_.refine_stats.segment_checks = checks;
        result_.path = std::move(refined.path);
    }
}

// Would the next `count` evaluations break a budget? Checked between iterations.
bool Swarm::budget_left(std::int64_t count) const {
    if (cfg_.max_evaluations > 0 && result_.evaluations + count > cfg_.max_evaluations) {
        return false;
    }
    return !(cfg_.time_budget_ms > 0.0 && elapsed_ms(start_time_) >= cfg_.time_budget_ms);
}

void Swarm::evaluate(int i) {
    Score s;
    score(i, workspace_, s);
    if (take(i, s)) std::copy(x(i), x(i) + D_, swarm_best_.begin());
}

void Swarm::score(int i, FitnessWorkspace& workspace, Score& out) {
    double* p = path(i);
    enc_.decode(x(i), p);
    const Eigen::Map<const PathPoints> view(p, N_, 2);
    if (lazy_) {
        // Only a path that beats the particle's own best changes anything (the particle's
        // best bounds the swarm's and the plan's from below), so other paths need not be
        // scored exactly. The plan stays bit-identical to exact scoring. The encoding keeps
        // the path's vertices in the map, so it needs no check.
        const auto better = ctx_.evaluator().evaluate_if_above_unchecked(
            view, local_best_bound_[static_cast<std::size_t>(i)], workspace);
        out.better = better.has_value();
        if (better) out.result = *better;
    } else {
        out.result = ctx_.evaluator().evaluate(view, workspace);
        out.better = true;
    }
    if (!out.better) return;
    const FitnessResult& f = out.result;
    fit(i) = f;
    if (f.fitness > local_best_fit_[static_cast<std::size_t>(i)]) {
        local_best_fit_[static_cast<std::size_t>(i)] = f.fitness;
        if (lazy_) local_best_bound_[static_cast<std::size_t>(i)] = ctx_.evaluator().threshold(f.fitness, N_);
        std::copy(x(i), x(i) + D_, local_best(i));
    }
}

bool Swarm::take(int i, const Score& s) {
    if ((++result_.evaluations & 4095) == 0) interruption_point();  // for very large swarms
    if (!s.better) return false;
    const FitnessResult& f = s.result;
    if (f.collision_free && result_.first_free_iteration < 0) {
        result_.first_free_restart = attempt_;
        result_.first_free_iteration = iteration_;
        result_.first_free_ms = elapsed_ms(start_time_);
    }
    bool raised = false;
    if (f.fitness > swarm_best_fit_) {
        swarm_best_fit_ = f.fitness;
        raised = true;
    }
    if (!have_best_ || f.fitness > best_.fitness) {
        have_best_ = true;
        best_ = f;
        result_.best_restart = attempt_;
        result_.best_iteration = iteration_;
        const double* p = path(i);
        std::copy(p, p + 2 * N_, best_path_.begin());
    }
    return raised;
}

// A fresh random particle i (not in paper beyond "random": our reading, BENCHMARKS.md "Fresh
// swarms off the obstacles"): every coordinate uniform in its box; for the PSO family, with
// start_off_obstacles, each turning point drawn again while it lies within w/2 of an
// obstacle (at most kRedraws times; the last draw stays), and with ordered_restarts, in the
// restarts of odd number, the turning points sorted by their progress along the line from
// the particle's start vertex to its end vertex.
void Swarm::draw_particle(int i) {
    constexpr int kRedraws = 64;
    double* xi = x(i);
    const auto draw = [&](int k) {
        xi[k] = enc_.lower(k) + rng_.uniform() * (enc_.upper(k) - enc_.lower(k));
    };
    for (int k = 0; k < D_; ++k) draw(k);
    if (family_ != Family::Pso) return;  // GSA and GA keep the uniform draws
    if (cfg_.start_off_obstacles) {
        const ObstacleMap& map = ctx_.problem().map;
        const std::vector<float>& distance = map.distance();
        const double half_width = ctx_.problem().safety_width / 2.0;
        const auto clear = [&](int k) {
            // Coordinates lie in the map (the box is inside it), so the pixel exists.
            const auto col = static_cast<std::size_t>(std::lround(xi[k]));
            const auto row = static_cast<std::size_t>(std::lround(xi[k + 1]));
            return distance[row * static_cast<std::size_t>(map.width()) + col] > half_width;
        };
        for (int k = 1; k + 1 < D_; k += 2) {
            for (int redraw = 0; redraw < kRedraws && !clear(k); ++redraw) {
                draw(k);
                draw(k + 1);
            }
        }
    }
    if (!cfg_.ordered_restarts || attempt_ % 2 == 0) return;
    double* p = path(i);
    enc_.decode(xi, p);
    const Vec2 from(p[0], p[1]);
    const Vec2 way = Vec2(p[2 * N_ - 2], p[2 * N_ - 1]) - from;
    for (int j = 1; j + 1 < N_; ++j) {
        const Vec2 q(p[2 * j], p[2 * j + 1]);
        turning_points_[static_cast<std::size_t>(j - 1)] = {(q - from).dot(way), q};
    }
    // Insertion sort, stable and without a buffer: N is small.
    for (std::size_t j = 1; j < turning_points_.size(); ++j) {
        const auto point = turning_points_[j];
        std::size_t k = j;
        for (; k > 0 && turning_points_[k - 1].first > point.first; --k) {
            turning_points_[k] = turning_points_[k - 1];
        }
        turning_points_[k] = point;
    }
    for (int j = 1; j + 1 < N_; ++j) {
        const Vec2& q = turning_points_[static_cast<std::size_t>(j - 1)].second;
        xi[2 * j - 1] = q.x();
        xi[2 * j] = q.y();
    }
}

void Swarm::initialise() {
    for (int i = 0; i < M_; ++i) {
        draw_particle(i);
        std::fill(v(i), v(i) + D_, 0.0);
        local_best_fit_[static_cast<std::size_t>(i)] = -1.0;
        local_best_bound_[static_cast<std::size_t>(i)] = ctx_.evaluator().threshold(-1.0, N_);
    }
    // Not in paper: a restart's first particle starts on the free space's route.
    if (attempt_ > 0 && family_ == Family::Pso && cfg_.free_space_restarts) {
        if (!route_tried_) {
            route_tried_ = true;
            const std::optional<PathPoints>& route = ctx_.free_space_route();
            result_.free_route = ctx_.free_space_route_search();
            if (route) {
                if (const auto fitted =
                        with_vertex_count(*route, N_, ctx_.evaluator(), workspace_)) {
                    route_seed_.assign(static_cast<std::size_t>(D_), 0.0);
                    enc_.encode(*fitted, route_seed_.data());
                }
            }
        }
        if (!route_seed_.empty()) std::copy(route_seed_.begin(), route_seed_.end(), x(0));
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
    // Scoring reads nothing of the swarm's best, so the swarm's best coordinates can be set
    // once all are taken.
    if (use_helper(/*step=*/false)) {
        Round scores;
        scores.initial = true;
        const int raised = share_round(scores);
        if (raised >= 0) std::copy(x(raised), x(raised) + D_, swarm_best_.begin());
        return;
    }
    for (int i = 0; i < M_; ++i) evaluate(i);
}

// Returns false when a budget stopped the attempt.
bool Swarm::run_attempt(int attempt) {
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
        interruption_point(progress(t - 1));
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
            w_field = fuzzy_w_field_validated(in.sigma_ratio, in.sigma_dot_ratio, cfg_.fuzzy);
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

// Where the plan is, for the interrupt scope's poll (interrupt.hpp).
const PlanProgress* Swarm::progress(int t) {
    progress_.attempt = attempt_;
    progress_.iteration = t;
    progress_.iterations = cfg_.iterations;
    progress_.max_attempts = cfg_.max_restarts + 1;
    progress_.evaluations = result_.evaluations;
    progress_.best_fitness = best_.fitness;
    progress_.collision_free = best_.collision_free;
    return &progress_;
}

void Swarm::record_kept(int attempt, int t, double sigma, double sigma_dot, double w_field) {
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

// alpha_pot of eqs. 12-13 for particle i into `alpha` (D coordinates), from the field's
// vectors at `offsets` (locate_field's). The start vertex gets none; the end vertex keeps
// the component along the finish line.
void Swarm::field_term(int i, const VectorField& net, const std::size_t* offsets, double* alpha) {
    const double* p = path(i);
    alpha[0] = 0.0;
    // Vertex j + 1 is a turning point for j + 2 < N: its two coordinates follow the start's.
    for (int j = 0; j + 2 < N_; ++j) {
        const Vec2 q(p[2 * j], p[2 * j + 1]);
        const Vec2 next(p[2 * j + 2], p[2 * j + 3]);
        const Vec2 move = field_adjustment(q, next, net.value(offsets[j]));
        alpha[2 * j + 1] = move.x();
        alpha[2 * j + 2] = move.y();
    }
    const int j = N_ - 2;
    const Vec2 q(p[2 * j], p[2 * j + 1]);
    const Vec2 next(p[2 * j + 2], p[2 * j + 3]);
    alpha[D_ - 1] = field_adjustment(q, next, net.value(offsets[j])).dot(enc_.finish_direction());
}

// Where net.sample reads the field at particle i's vertices but the last, into `offsets`,
// and asks the cache for those vectors (the field is too large for the core's cache, and
// these lookups are scattered), so that field_term(i) finds them.
void Swarm::locate_field(int i, const VectorField& net, std::size_t* offsets) {
    const double* p = path(i);
#if defined(__SSE2__)
    // VectorField::sample_offset with a vertex's two coordinates at once: clamped (max, then
    // min, the same values as std::clamp for every finite coordinate; NaN to 0) and rounded.
    const __m128d lo = _mm_setzero_pd();
    const __m128d hi = _mm_set_pd(net.height - 1.0, net.width - 1.0);
    const __m128d half = _mm_set1_pd(0.5);
    const auto width = static_cast<std::size_t>(net.width);
    for (int j = 0; j + 1 < N_; ++j) {
        const __m128d q = _mm_min_pd(_mm_max_pd(_mm_loadu_pd(p + 2 * j), lo), hi);
        const __m128i xy = _mm_cvttpd_epi32(_mm_add_pd(q, half));
        const auto x = static_cast<std::size_t>(_mm_cvtsi128_si32(xy));
        const auto y = static_cast<std::size_t>(_mm_cvtsi128_si32(_mm_srli_si128(xy, 4)));
        offsets[j] = 2 * (y * width + x);
        __builtin_prefetch(net.data.data() + offsets[j]);
    }
#else
    for (int j = 0; j + 1 < N_; ++j) {
        offsets[j] = net.sample_offset(Vec2(p[2 * j], p[2 * j + 1]));
        __builtin_prefetch(net.data.data() + offsets[j]);
    }
#endif
}

// V = W_field alpha_pot + (1 - W_field) alpha, clamped; X += V; X kept in its box. Two
// coordinates at a time where SSE2 is there, with the operations of the scalar loop (max
// and min in the operand order that keeps std::clamp's result, NaN included).
// The field's vectors are where locate_field put the lane's offsets when `net` is given,
// else located here in the context's field.
void Swarm::apply(int i, const double* alpha_method, double w_field, Lane& lane,
                  const VectorField* net) {
    double* xi = x(i);
    double* vi = v(i);
    const VelocityMix mix(w_field, cfg_.velocity_limit);
    const double* field = field_of(i, w_field, lane, net);
    int k = 0;
#if defined(__SSE2__)
    for (; k + 2 <= D_; k += 2) {
        const __m128d vk = mix(_mm_loadu_pd(alpha_method + k), field, k);
        _mm_storeu_pd(vi + k, vk);
        _mm_storeu_pd(xi + k, _mm_add_pd(_mm_loadu_pd(xi + k), vk));
    }
#endif
    for (; k < D_; ++k) {
        vi[k] = mix(alpha_method[k], field, k);
        xi[k] += vi[k];
    }
    enc_.confine(xi, vi);
}

}  // namespace hpso::detail
