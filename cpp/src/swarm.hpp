// Internal: the swarm engine every method of Table 3 runs on (planner.hpp has the encoding).
//
// One plan runs attempts of E iterations each. An attempt draws a fresh random swarm (as
// start_off_obstacles and ordered_restarts say), evaluates it (iteration 0) and then steps
// it E times with the method's update rule; after every step all changed particles are
// evaluated and the bests updated. An attempt that ends without a collision-free path is
// followed by another, up to max_restarts. All buffers are sized before the first
// evaluation, so the iteration loop allocates nothing (history and snapshots aside, which are
// reserved up front for the first attempt).
//
// swarm.cpp holds what every method shares: the encoding, the field term and its mixing
// with the method's move (eqs. 10, 12-14), the fuzzy weighting, evaluations and bests,
// restarts, budgets, the corridor seed and the refinement candidates. Each family's update
// rule lives in its own file: pso.cpp (eqs. 7, 11), gsa.cpp, ga.cpp.
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <exception>
#include <memory>
#include <optional>
#include <tuple>
#include <utility>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "hpso/interrupt.hpp"
#include "hpso/planner.hpp"
#include "hpso/random.hpp"
#include "round_helper.hpp"

namespace hpso::detail {

//! The method's update rule.
enum class Family { Pso, Gsa, Ga };
//! How the field term is weighted: not at all (native), W_field fixed (PFN), fuzzy (hybrid).
enum class Weighting { None, Fixed, Fuzzy };

[[nodiscard]] Family family_of(Method m);
[[nodiscard]] Weighting weighting_of(Method m);

using Clock = std::chrono::steady_clock;

inline double elapsed_ms(Clock::time_point since) {
    return std::chrono::duration<double, std::milli>(Clock::now() - since).count();
}

// Eq. 10's velocity from a method's move alpha: (1 - W_field) alpha + W_field alpha_pot
// (without a field term, the first part alone), clamped to [-limit, limit]. Every method's
// move goes through it, one coordinate or two at a time, with the same operations in the same
// order (the same doubles either way).
struct VelocityMix {
    double keep;     // 1 - W_field
    double w_field;  // W_field
    double limit;    // PlannerConfig::velocity_limit

    VelocityMix(double w, double velocity_limit)
        : keep(1.0 - w), w_field(w), limit(velocity_limit) {}
    [[nodiscard]] double operator()(double alpha, const double* field, int k) const {
        double v = keep * alpha;
        if (field) v += w_field * field[k];
        return std::clamp(v, -limit, limit);
    }
#if defined(__SSE2__)
    [[nodiscard]] __m128d operator()(__m128d alpha, const double* field, int k) const {
        __m128d v = _mm_mul_pd(_mm_set1_pd(keep), alpha);
        if (field) v = _mm_add_pd(v, _mm_mul_pd(_mm_set1_pd(w_field), _mm_loadu_pd(field + k)));
        return _mm_min_pd(_mm_set1_pd(limit), _mm_max_pd(_mm_set1_pd(-limit), v));
    }
#endif
};

// Particle coordinates <-> path vertices. Coordinate 0 is the start vertex's arc length along
// the start segment, coordinates 1 ... D - 2 the turning points' (x, y), the last one the end
// vertex's arc length along the finish segment.
class Encoding {
   public:
    Encoding(const Problem& problem, int vertices, bool reflect)
        : start_(problem.start), finish_(problem.finish), vertices_(vertices),
          dims_(2 * (vertices - 2) + 2), reflect_(reflect) {
        start_len_ = start_.length();
        finish_len_ = finish_.length();
        start_dir_ = start_len_ > 0.0 ? Vec2((start_.b - start_.a) / start_len_) : Vec2::Zero();
        finish_dir_ =
            finish_len_ > 0.0 ? Vec2((finish_.b - finish_.a) / finish_len_) : Vec2::Zero();
        max_x_ = problem.map.width() - 1.0;
        max_y_ = problem.map.height() - 1.0;
        // With the edge an obstacle, a robot centre closer than w/2 to the outermost pixel
        // centres touches it, so the turning points live in the map inset by w/2 (its middle
        // line when the map is narrower than the robot). The sliding ends keep the part of
        // their segment inside that box, or the whole segment when none of it is.
        const double inset = problem.map.edge() == MapEdge::Obstacle
                                 ? std::max(0.0, problem.safety_width / 2.0)
                                 : 0.0;
        const Vec2 box_lo(std::min(inset, max_x_ / 2.0), std::min(inset, max_y_ / 2.0));
        const Vec2 box_hi(max_x_ - box_lo.x(), max_y_ - box_lo.y());
        lower_.assign(static_cast<std::size_t>(dims_), 0.0);
        upper_.assign(static_cast<std::size_t>(dims_), 0.0);
        for (int k = 1; k + 1 < dims_; k += 2) {
            lower_[static_cast<std::size_t>(k)] = box_lo.x();
            lower_[static_cast<std::size_t>(k + 1)] = box_lo.y();
            upper_[static_cast<std::size_t>(k)] = box_hi.x();
            upper_[static_cast<std::size_t>(k + 1)] = box_hi.y();
        }
        std::tie(lower_.front(), upper_.front()) =
            inside_box(start_, start_dir_, start_len_, box_lo, box_hi);
        std::tie(lower_.back(), upper_.back()) =
            inside_box(finish_, finish_dir_, finish_len_, box_lo, box_hi);
    }

    [[nodiscard]] int dims() const { return dims_; }
    [[nodiscard]] int vertices() const { return vertices_; }
    [[nodiscard]] double lower(int k) const { return lower_[static_cast<std::size_t>(k)]; }
    [[nodiscard]] double upper(int k) const { return upper_[static_cast<std::size_t>(k)]; }
    [[nodiscard]] const Vec2& finish_direction() const { return finish_dir_; }
    //! The box's bounds: D coordinates each.
    [[nodiscard]] const double* lower_bounds() const { return lower_.data(); }
    [[nodiscard]] const double* upper_bounds() const { return upper_.data(); }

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
        clamp_to_map(path);
        clamp_to_map(path + 2 * vertices_ - 2);
    }

    // The coordinates of a path of N vertices whose ends lie on the start and finish segments.
    void encode(const Eigen::Ref<const PathPoints>& path, double* x) const {
        const Eigen::Index last = path.rows() - 1;
        x[0] = std::clamp((Vec2(path(0, 0), path(0, 1)) - start_.a).dot(start_dir_), lower_.front(),
                          upper_.front());
        for (Eigen::Index k = 1; k < last; ++k) {
            x[2 * k - 1] = path(k, 0);
            x[2 * k] = path(k, 1);
        }
        x[dims_ - 1] = std::clamp((Vec2(path(last, 0), path(last, 1)) - finish_.a).dot(finish_dir_),
                                  lower_.back(), upper_.back());
    }

    // Moves x into its box. Not in paper: with a velocity v, a coordinate past a wall is
    // reflected off it (by at most the box's width) and its velocity reversed, or, without
    // reflection, stopped at the wall with no velocity; without v it is stopped at the wall.
    void confine(double* x, double* v) const {
        // Most moves stay inside: one pass without branches settles those, two coordinates
        // at a time where SSE2 is there (a NaN coordinate counts as outside, as below).
        const double* lower = lower_.data();
        const double* upper = upper_.data();
        int k0 = 0;
        bool inside = true;
#if defined(__SSE2__)
        __m128d outside = _mm_setzero_pd();
        for (; k0 + 2 <= dims_; k0 += 2) {
            const __m128d xk = _mm_loadu_pd(x + k0);
            outside = _mm_or_pd(outside, _mm_or_pd(_mm_cmpnge_pd(xk, _mm_loadu_pd(lower + k0)),
                                                   _mm_cmpnle_pd(xk, _mm_loadu_pd(upper + k0))));
        }
        inside = _mm_movemask_pd(outside) == 0;
#endif
        for (int k = k0; k < dims_; ++k) inside &= (x[k] >= lower[k]) & (x[k] <= upper[k]);
        if (!inside) confine_outside(x, v);
    }

    // confine's moves for an x found outside its box, coordinate by coordinate (those inside
    // stay as they are).
    void confine_outside(double* x, double* v) const {
        for (int k = 0; k < dims_; ++k) {
            const auto i = static_cast<std::size_t>(k);
            const double lo = lower_[i], hi = upper_[i];
            if (x[k] >= lo && x[k] <= hi) continue;
            const bool below = x[k] < lo;
            if (v && reflect_) {
                const double past = below ? lo - x[k] : x[k] - hi;
                x[k] = below ? lo + std::min(past, hi - lo) : hi - std::min(past, hi - lo);
                v[k] = -v[k];
            } else {
                x[k] = below ? lo : hi;
                if (v) v[k] = 0.0;
            }
        }
    }

   private:
    // The arc-length interval of `segment` (direction `dir`, length `length`) inside the box
    // [lo, hi]; [0, length] when the segment misses the box.
    static std::pair<double, double> inside_box(const Segment& segment, const Vec2& dir,
                                                double length, const Vec2& lo, const Vec2& hi) {
        double t0 = 0.0, t1 = length;
        for (int axis = 0; axis < 2; ++axis) {
            const double a = segment.a[axis], d = dir[axis];
            if (d == 0.0) {
                if (a < lo[axis] || a > hi[axis]) return {0.0, length};
                continue;
            }
            double enter = (lo[axis] - a) / d, leave = (hi[axis] - a) / d;
            if (enter > leave) std::swap(enter, leave);
            t0 = std::max(t0, enter);
            t1 = std::min(t1, leave);
        }
        if (!(t0 <= t1)) return {0.0, length};
        return {t0, t1};
    }

    // The vertex (xy[0], xy[1]) clamped to the map, both coordinates at once where SSE2 is
    // there (max, then min, in the operand order that gives std::clamp's result, NaN
    // included).
    void clamp_to_map(double* xy) const {
#if defined(__SSE2__)
        const __m128d lo = _mm_setzero_pd(), hi = _mm_set_pd(max_y_, max_x_);
        _mm_storeu_pd(xy, _mm_min_pd(hi, _mm_max_pd(lo, _mm_loadu_pd(xy))));
#else
        xy[0] = std::clamp(xy[0], 0.0, max_x_);
        xy[1] = std::clamp(xy[1], 0.0, max_y_);
#endif
    }

    Segment start_, finish_;
    int vertices_, dims_;
    bool reflect_;
    double start_len_ = 0.0, finish_len_ = 0.0;
    double max_x_ = 0.0, max_y_ = 0.0;
    Vec2 start_dir_, finish_dir_;
    std::vector<double> lower_, upper_;
};

// Gaussian N(0, 1) by Box-Muller from the portable generator.
inline double gaussian(SplitMix64& rng) {
    const double u1 = 1.0 - rng.uniform();  // (0, 1]
    const double u2 = rng.uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
}

// One plan: construct, then run() once.
class Swarm {
   public:
    Swarm(const PlanningContext& context, const PlannerConfig& config, Method method,
          std::uint64_t seed);

    PlanResult run();

   private:
    // One thread's scratch for moving and scoring particles: the PSO step runs on up to two
    // threads, each with a lane of its own.
    struct alignas(64) Lane {
        FitnessWorkspace workspace;
        std::vector<double> field;  // D coordinates: alpha_pot
        // Where the field's vectors at a particle's vertices but the last lie, for two
        // particles (i % 2): one thread alone locates the next particle's while one moves.
        std::vector<std::size_t> field_offsets;
        // Particles this lane's thread moved in PSO steps and scored in initial rounds.
        std::int64_t moves = 0, initial_scores = 0;
    };
    // A particle's score, before the bests see it: `better` says whether it beats the
    // particle's own bound (always true when scoring exactly), `result` its fitness then.
    struct Score {
        FitnessResult result;
        bool better = false;
    };

    double* x(int i) { return x_.data() + static_cast<std::ptrdiff_t>(i) * D_; }
    double* v(int i) { return v_.data() + static_cast<std::ptrdiff_t>(i) * D_; }
    double* path(int i) { return paths_.data() + static_cast<std::ptrdiff_t>(i) * 2 * N_; }
    double* local_best(int i) { return local_best_.data() + static_cast<std::ptrdiff_t>(i) * D_; }
    FitnessResult& fit(int i) { return fitness_[static_cast<std::size_t>(i)]; }

    // swarm.cpp: what every method shares.
    void search_corridor();
    void refine_best();
    void refine_candidate(const PathPoints& candidate);
    [[nodiscard]] bool budget_left(std::int64_t count) const;
    // evaluate(i) = score(i) then take(i). score decodes particle i's path, scores it
    // against the particle's own bound and updates the particle's own best, touching
    // nothing of the other particles (so particles can be scored on any thread in any
    // order); take counts the evaluation and updates the swarm's and the plan's bests, in
    // particle order. take leaves the swarm's best coordinates to its caller: it returns
    // whether particle i raised the swarm's best, whose coordinates are then x(i).
    void evaluate(int i);
    void score(int i, FitnessWorkspace& workspace, Score& score);
    [[nodiscard]] bool take(int i, const Score& score);
    void initialise();
    void draw_particle(int i);
    bool run_attempt(int attempt);
    // The iteration's statistics and snapshot, when the config asks for them (record_kept).
    void record(int attempt, int t, double sigma, double sigma_dot, double w_field) {
        if (cfg_.record_history || !cfg_.snapshot_iterations.empty()) {
            record_kept(attempt, t, sigma, sigma_dot, w_field);
        }
    }
    void record_kept(int attempt, int t, double sigma, double sigma_dot, double w_field);
    const PlanProgress* progress(int t);
    void locate_field(int i, const VectorField& net, std::size_t* offsets);
    void field_term(int i, const VectorField& net, const std::size_t* offsets, double* alpha);
    [[nodiscard]] std::size_t* field_offsets(Lane& lane, int i) const {
        return lane.field_offsets.data() + static_cast<std::ptrdiff_t>(i % 2) * (N_ - 1);
    }
    // Moves particle i by its method's step alpha_method (eqs. 10, 14) with the lane's
    // scratch; `net`: the field whose vectors locate_field put at field_offsets(lane, i)
    // (nothing: the context's, located here).
    void apply(int i, const double* alpha_method, double w_field, Lane& lane,
               const VectorField* net = nullptr);
    // alpha_pot of particle i into the lane when w_field > 0 (`net` as apply says), else
    // nothing.
    const double* field_of(int i, double w_field, Lane& lane, const VectorField* net) {
        if (!(w_field > 0.0)) return nullptr;
        if (net == nullptr) {
            net = &ctx_.field().net;
            locate_field(i, *net, field_offsets(lane, i));
        }
        field_term(i, *net, field_offsets(lane, i), lane.field.data());
        return lane.field.data();
    }

    // One iteration of each family, in pso.cpp, gsa.cpp and ga.cpp. move_pso: particle i's
    // PSO move (its draws from a generator at `rng_state`) and score, on any thread;
    // `located`: whether the field's vectors are located already.
    void step_pso(double w_field);
    void move_pso(int i, double w_field, const VectorField* net, std::uint64_t rng_state,
                  Lane& lane, Score& score, bool located = false);

    // The PSO step on two threads (pso.cpp). Particle i's score goes to slots_[i], a cache
    // line of its own: the thread that moves it in round r first claims it (claimed goes
    // from r - 1 to r; every round claims every particle) and marks it done (done = r) once
    // scored. The calling thread's half is the first (M - 1) / 2 particles (caller_half), the
    // helper's the rest; each thread moves its own half and then what is left of the other's
    // (share).
    struct alignas(64) Slot {
        std::atomic<std::uint64_t> claimed{0}, done{0};
        Score score;
        std::exception_ptr error;  // what moving or scoring the particle threw
    };
    // What a round's moves read besides the particles, set before it begins. An initial
    // round scores the attempt's fresh particles where they are (initialise) instead.
    struct Round {
        double w_field = 0.0;
        const VectorField* net = nullptr;
        std::uint64_t rng_state = 0;
        bool initial = false;
    };
    // Whether the next round runs on two threads (use_helper(true): a PSO step's, which
    // counts towards the automatic rule's serial steps; false: initialise's scores).
    [[nodiscard]] bool use_helper(bool step);
    // The calling thread's own particles are [0, caller_half()), a particle fewer than half
    // for even M: it also starts each round and takes every score.
    [[nodiscard]] int caller_half() const { return (M_ - 1) / 2; }
    void step_pso_shared(double w_field, const VectorField* net);
    // Runs `work` as the next round on both threads and takes every score in particle order;
    // returns the last particle that raised the swarm's best (-1: none).
    int share_round(const Round& work);
    [[nodiscard]] bool claim(int i, std::uint64_t round);
    void move_claimed(int i, std::uint64_t round, Lane& lane);
    int share(std::uint64_t round, int begin, int end, int other_begin, int other_end,
              Lane& lane);
    void help(std::uint64_t round);  // the helper's share of a round
    void step_gsa(double w_field, int t);
    void step_ga();
    int tournament();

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

    const PlanningContext& ctx_;
    const PlannerConfig& cfg_;
    Family family_;
    Weighting weighting_;
    Encoding enc_;
    int M_, N_, D_;
    bool lazy_;
    SplitMix64 rng_;
    std::array<Lane, 2> lanes_;  // the calling thread's, a helper thread's
    FitnessWorkspace& workspace_ = lanes_[0].workspace;
    std::vector<double> x_, v_, next_, local_best_, paths_, swarm_best_, best_path_;
    // GSA's masses; D scratch coordinates (GSA's acceleration, GA's spare child); GA's elites.
    std::vector<double> mass_, scratch_, elite_paths_;
    std::vector<double> corridor_seed_;  // D coordinates; empty: no seed
    std::vector<double> route_seed_;     // D coordinates of the free space's route; empty: none
    bool route_tried_ = false;           // whether the route was looked for
    std::vector<FitnessResult> fitness_, elite_fit_;
    std::vector<double> local_best_fit_;
    std::vector<FitnessThreshold> local_best_bound_;
    std::vector<int> order_;
    std::vector<std::pair<double, Vec2>> turning_points_;  // N - 2, for ordered_restarts
    double swarm_best_fit_ = -1.0;
    FitnessResult best_;
    bool have_best_ = false;
    int attempt_ = 0, iteration_ = 0;  // where the evaluations being made belong
    Clock::time_point start_time_;
    PlanProgress progress_;
    PlanResult result_;
    int swarm_threads_ = 1;  // PlannerConfig::swarm_threads for this plan: 0, 1 or 2
    std::unique_ptr<Slot[]> slots_;
    Round round_;
    std::uint64_t rounds_ = 0;
    int long_waits_ = 0;  // rounds in which the calling thread waited past kSpinFirst
    // Automatic swarm threads: after this many such rounds the plan goes on on one thread.
    static constexpr int kMostLongWaits = 2;
    bool helper_tried_ = false;
    // Automatic swarm threads: the PSO steps that run on one thread before the helper is
    // tried (stall_iterations + 1 with a stall limit, else none), and those run so far.
    int serial_steps_first_ = 0;
    int serial_steps_ = 0;
    std::unique_ptr<RoundHelper> helper_;  // last: stopped before anything it uses goes
};

//! Plans running in this process now (Swarm::run counts them): automatic swarm threads use a
//! helper only while a plan runs alone.
[[nodiscard]] int running_plans();
//! Particles moved by helper threads in this process so far (for tests: that one took part).
[[nodiscard]] std::int64_t helper_moves();
//! Fresh particles (an attempt's first evaluations) scored by helper threads so far.
[[nodiscard]] std::int64_t helper_initial_scores();

}  // namespace hpso::detail
