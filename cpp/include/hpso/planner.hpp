//! \file planner.hpp
//! The planners of the paper's Table 3 on one shared swarm engine: PSO-Native, PSO-PFN and
//! H-PSO (section 3, eqs. 7-14), GSA-Native, GSA-PFN and H-GSA, and GA-Native.
//!
//! A candidate path has N vertices. Its start vertex slides along the start segment and its
//! end vertex along the finish segment (one arc-length coordinate each, in pixels); the N - 2
//! turning points between them move freely in the map (two coordinates each). So a particle
//! is a vector of D = 2 (N - 2) + 2 coordinates, all in pixels. Eq. 9's spread sigma sums
//! the standard deviations of all D coordinates (the sliding ends included; a start point
//! adds 0).
//!
//! The field variants mix each step with the potential-field adjustment of eqs. 12-13:
//! V(t+1) = W_field alpha_pot + (1 - W_field) alpha_method (eqs. 10, 14), W_field = 0.5 for
//! the PFN variants and the fuzzy controller's output (fuzzy.hpp) for the hybrids.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "hpso/corridor.hpp"
#include "hpso/fitness.hpp"
#include "hpso/fuzzy.hpp"
#include "hpso/potential_field.hpp"
#include "hpso/problem.hpp"
#include "hpso/reachability.hpp"
#include "hpso/refine.hpp"

namespace hpso {

//! The methods of Table 3.
enum class Method { PsoNative, PsoPfn, HPso, GsaNative, GsaPfn, HGsa, GaNative };

//! "h-pso", "pso-pfn", ...: the names the CLI and Python use.
[[nodiscard]] const char* method_name(Method method);
//! The method called `name` (as method_name prints it); throws InvalidArgument otherwise.
[[nodiscard]] Method parse_method(const std::string& name);
//! All methods in Table 3's order.
[[nodiscard]] const std::vector<Method>& all_methods();

//! PSO coefficients, eqs. 7 and 11 (Table 2).
struct PsoParams {
    double inertia = 0.4;    //!< w
    double cognitive = 2.0;  //!< c1
    double social = 2.0;     //!< c2
};

//! GSA (Rashedi, Nezamabadi-pour and Saryazdi, 2009) with G(t) = G0 exp(-alpha t / E).
struct GsaParams {
    double g0 = 400.0;   //!< G0, Table 2
    double alpha = 8.0;  //!< the attenuation alpha, Table 2
    //! not in paper (Rashedi et al.'s choice): only the K heaviest agents attract, K falling
    //! linearly from M to `final_attractors` over the iterations.
    int final_attractors = 1;
    double epsilon = 1e-9;  //!< not in paper: keeps the force finite when agents coincide
};

//! A real-coded GA. The paper gives only the two rates; the operators are our choice.
struct GaParams {
    double mutation_rate = 0.1;   //!< per coordinate, Table 2
    double crossover_rate = 0.3;  //!< per pair of parents, Table 2
    //! not in paper: a mutation adds Gaussian noise of this standard deviation (pixels), a
    //! third of the default field's width, so that a mutated vertex can land beyond an
    //! obstacle; with much smaller steps the GA found a free path in one attempt far less
    //! often (tools/ablate.py compares scales; BENCHMARKS.md has the figures).
    double mutation_scale = 120.0;
    int tournament = 2;  //!< not in paper: parents win a tournament of this many
    int elites = 1;      //!< not in paper: the best paths copied unchanged each generation
};

//! Everything a plan is configured by. Its members are listed once more, by name, in
//! describe.hpp (to_string, equality, the Python class and its dict form): a new member goes
//! there too, which tests/test_configs.py checks.
struct PlannerConfig {
    int particles = 10;    //!< M, Table 4
    int vertices = 8;      //!< N including start and end vertex, Table 4 / PAPER_NOTES.md
    int iterations = 300;  //!< E, section 3
    double velocity_limit = 40.0;  //!< per coordinate, pixels, Table 4
    double fixed_w_field = 0.5;    //!< W_field of PSO-PFN and GSA-PFN, Table 4
    FuzzyConfig fuzzy;             //!< the hybrids' controller; w_big = w_B
    PsoParams pso;
    GsaParams gsa;
    GaParams ga;
    //! not in paper (its flowchart restarts "from the field" without a bound): fresh swarms,
    //! drawn at random like the first (the field steers them from their first step), tried
    //! after the first when no collision-free path was found in E iterations.
    int max_restarts = 3;
    //! not in paper (it says only that the first paths are random): each turning point of a
    //! fresh swarm is drawn uniformly in the box and drawn again, up to 64 times, while it
    //! lies within w/2 of an obstacle. False: one uniform draw, obstacles included. This and
    //! the next two act on the PSO family (PSO-Native, PSO-PFN, H-PSO); GSA and GA keep
    //! uniform draws and walls that stop, which measured better for them (BENCHMARKS.md).
    bool start_off_obstacles = true;
    //! not in paper: the restarts of odd number (the first, the third, ...) also put each
    //! particle's turning points in order along the line from its start vertex to its end
    //! vertex, so that their random paths run from start to finish without doubling back and
    //! consecutive attempts search differently. False: every attempt keeps the order drawn.
    bool ordered_restarts = true;
    //! not in paper: a coordinate that leaves its box is reflected back into it and its
    //! velocity reversed, so that particles do not pile up on the box's walls (the map's
    //! edge, or w/2 inside it). False: it stops at the wall and loses its velocity there.
    bool reflect_at_box = true;
    //! not in paper: each restart's first particle starts on a route through the free space
    //! (free_route.hpp: the descent of the free space's navigation function, through the
    //! middle of narrow corridors, pulled taut and fitted to N vertices), when one exists and
    //! N vertices can follow it without touching; the other particles are drawn as usual.
    //! The first attempt is the paper's. The route's search holds at most kMaxRouteMemory
    //! (256 MiB, limits.hpp); on a map so large that it would need more (its waves on every
    //! pixel centre cost 13 bytes per pixel, beyond about 20 million pixels) there is no
    //! route and the restarts are random, as when this is false.
    //! False: restarts are random like the first swarm.
    bool free_space_restarts = true;
    //! not in paper: end an attempt once the best path is collision free and has not improved
    //! for this many iterations; 0: always run E iterations (the paper's planner).
    int stall_iterations = 0;
    //! not in paper: pull the best path taut with the refinement stage (refine.hpp) when it is
    //! collision free. Off: the paper's planner.
    bool refine = false;
    RefineConfig refinement;
    //! not in paper: how many collision-free paths the refinement stage tries, the best path
    //! first, then the particles' own bests in order of fitness. Each is refined and the
    //! shortest result kept: particles that settled in another corridor get a chance.
    int refine_candidates = 1;
    //! not in paper: before the first swarm, search the corridor globally (corridor.hpp). Its
    //! path replaces the first particle's random start when it fits the N vertices, so the
    //! swarm starts collision free in the corridor the grid ranks shortest, and it is also a
    //! candidate of the refinement stage. When it does not fit (N vertices cannot follow it
    //! without touching an obstacle) no swarm runs: that path, refined with `refine`, is the
    //! plan, with 0 iterations. Without an open corridor the plan goes on as usual.
    bool corridor_seed = false;
    CorridorConfig corridor;
    //! not in paper: with a corridor seed, the other particles of the first swarm start at the
    //! seed plus Gaussian noise of this standard deviation (pixels, per coordinate) instead of
    //! at random, so the swarm searches around the corridor. 0: they start at random.
    double corridor_spread = 0.0;
    //! not in paper: before any search, the reachability check (reachability.hpp) at w / 2,
    //! computed once per planning context. When it proves that no collision-free path joins
    //! start and finish, the plan returns at once with PlanStatus::NoWay. It never changes a
    //! plan that can succeed. False: every method searches its whole budget (the paper's).
    bool check_reachability = true;
    //! Stop after the iteration that exceeds it; 0: none. The first swarm is always scored.
    double time_budget_ms = 0.0;
    std::int64_t max_evaluations = 0;  //!< never exceed this many evaluations; 0: none
    //! not in paper: the threads that move and score one swarm's particles, for the PSO
    //! family (GSA and GA step on one): 1, the calling thread alone; 2, the calling thread
    //! and a helper thread (parked between plans for the next), which claim particles as
    //! they go (the calling thread never waits for a helper that has not begun); 0,
    //! automatic: 2 when a core is idle (on Linux: fewer runnable tasks than cores in one
    //! of the last few looks) and no other plan runs in the process, else 1, with a stall
    //! limit only after the first stall_iterations + 1 iterations (on 1); a plan whose
    //! helper keeps the calling thread waiting twice (descheduled: the cores are busy after
    //! all) goes on with 1. plan_batch with more than one thread keeps each swarm on its
    //! thread. Every count gives the same plan.
    int swarm_threads = 0;
    //! Keep per-iteration statistics (PlanResult::history). Off by default: their mean
    //! fitness needs every path scored exactly, while without them the PSO family scores
    //! exactly only the paths that beat their particle's best (the same plan for about 40 %
    //! of the paper plan's instructions). Convergence curves and tables ask for it.
    bool record_history = false;
    //! Iterations (0 = the initial swarm) at which all particles' paths are kept, in every
    //! attempt. For the convergence pictures of the paper's Fig. 16.
    std::vector<int> snapshot_iterations;

    //! Throws InvalidArgument naming the first bad field.
    void validate() const;
};

//! Statistics of one iteration of one attempt.
struct IterationStats {
    int restart = 0;           //!< which attempt (0: the first swarm)
    int iteration = 0;         //!< 0: the initial swarm, then 1 ... E
    double best_fitness = 0.0;  //!< best fitness found so far in the whole plan
    double mean_fitness = 0.0;  //!< mean fitness of the current swarm
    double sigma = 0.0;         //!< eq. 9's spread of the current swarm
    double sigma_dot = 0.0;     //!< sigma(t) - sigma(t - 1); 0 at t = 0
    double w_field = 0.0;       //!< W_field used for the step that produced this swarm
};

//! All paths of the swarm at one iteration: particles x vertices x 2, row-major.
struct SwarmSnapshot {
    int restart = 0;
    int iteration = 0;
    int vertices = 0;  //!< N of each path (PlanResult::path may have other than N)
    std::vector<double> paths;
};

enum class PlanStatus {
    Found,     //!< the search ran to its end and its best path is collision free
    NotFound,  //!< every attempt ran E iterations without a collision-free path
    Budget,    //!< a time or evaluation budget stopped it; the best path so far is returned
    //! not in paper: the reachability check proved that no collision-free path exists
    //! (PlanResult::reach says why); nothing was searched, and the path is the straight one.
    NoWay,
};
[[nodiscard]] const char* status_name(PlanStatus status);

//! Not in paper: what a plan's restarts found of the free space's route
//! (PlannerConfig::free_space_restarts; PlanningContext::free_space_route).
enum class RouteSearch {
    //! the plan did not look for it: no restart ran, the option is off, or the method is not
    //! of the PSO family
    NotNeeded,
    Found,  //!< a collision-free route (the restarts start a particle on it if N vertices fit)
    None,   //!< the route's waves found no way from the start segment to the finish segment
    //! its waves would need more memory than kMaxRouteMemory (limits.hpp; maps over about 20
    //! million pixels): the search gave up, and the restarts were random
    OverBudget,
};
//! "not_needed", "found", "none", "over_budget".
[[nodiscard]] const char* route_search_name(RouteSearch search);

struct PlanResult {
    PlanStatus status = PlanStatus::NotFound;
    Method method = Method::HPso;
    //! The best path found, N x 2 pixels; any count >= 2 when refined, or when it is the
    //! corridor search's path (too many vertices to seed the swarm).
    PathPoints path;
    FitnessResult best;    //!< its fitness, T, D and collision freedom
    int iterations = 0;    //!< iterations run, summed over attempts
    int restarts = 0;      //!< fresh swarms used after the first
    std::int64_t evaluations = 0;
    double wall_ms = 0.0;  //!< the whole plan, refinement and reachability check included
    std::uint64_t seed = 0;
    //! The reachability check's verdict (Reach::Joined unless the status is NoWay); nothing
    //! with PlannerConfig::check_reachability off. reachability_ms: the time this plan spent
    //! on it (computing it, or reading the context's copy).
    std::optional<Reach> reach;
    double reachability_ms = 0.0;
    //! With PlannerConfig::refine: the swarm's best path before refinement and its fitness
    //! (`path` and `best` are then the refined path's), the stage's statistics and time.
    //! Without: unrefined_path is empty.
    PathPoints unrefined_path;
    FitnessResult unrefined;
    RefineStats refine_stats;  //!< of the kept candidate; segment_checks sums all candidates
    int refine_candidates = 0;  //!< collision-free paths refined
    double refine_ms = 0.0;
    //! With PlannerConfig::corridor_seed: the corridor search's path (empty when it found
    //! none), its statistics and time, and whether it seeded the first swarm (it does when
    //! N vertices can follow it; otherwise it is the plan and no swarm ran).
    PathPoints corridor_path;
    CorridorStats corridor_stats;
    double corridor_ms = 0.0;
    bool corridor_seeded = false;
    //! Where the best path was found: attempt and iteration (0: the initial swarm).
    int best_restart = 0, best_iteration = 0;
    //! The first swarm holding a collision-free path: attempt and iteration within it
    //! (0: the initial swarm), both -1 when none was found. Rows of `history` carry the same
    //! (restart, iteration) pairs.
    int first_free_restart = -1, first_free_iteration = -1;
    double first_free_ms = -1.0;  //!< wall time when it was evaluated; -1: never
    RouteSearch free_route = RouteSearch::NotNeeded;  //!< the restarts' free-space route
    std::vector<IterationStats> history;
    std::vector<SwarmSnapshot> snapshots;
};

//! When a PlanningContext computes its potential field.
enum class FieldTiming {
    Eager,  //!< in the constructor: no plan's wall time ever includes it
    //! not in paper: on first use, by the first plan that needs it (a method that applies
    //! the field and runs iterations), before that plan's clock starts, so its wall time
    //! and budgets exclude it as with an eager context; thread safe. Plans that never need
    //! it (the native methods, the corridor search without iterations) skip its tens of
    //! milliseconds.
    Lazy,
};

//! What a plan needs of one problem, computed once: the validated problem, its potential
//! field and a fitness evaluator. Immutable once the field exists, so any number of threads
//! may plan on it; copies share the field.
class PlanningContext {
   public:
    explicit PlanningContext(Problem problem, PotentialFieldConfig field_config = {},
                             FitnessConfig fitness_config = {},
                             FieldTiming field_timing = FieldTiming::Eager);

    [[nodiscard]] const Problem& problem() const { return problem_; }
    [[nodiscard]] const PotentialFieldConfig& field_config() const { return field_config_; }
    //! The potential field; a lazy context computes it here on the first call.
    [[nodiscard]] const PotentialField& field() const;
    //! Whether the field has been computed (always true for an eager context).
    [[nodiscard]] bool field_computed() const;
    [[nodiscard]] FieldTiming field_timing() const { return field_timing_; }
    [[nodiscard]] const FitnessEvaluator& evaluator() const { return evaluator_; }
    //! check_reachability of the problem at w / 2, computed on the first call (thread safe,
    //! shared by copies) and a single atomic load after that.
    [[nodiscard]] Reach reachability() const;
    //! Not in paper: the free space's route from the start to the finish that the PSO
    //! family's restarts start a particle on (PlannerConfig::free_space_restarts); nothing
    //! when there is none. Computed on the first call (thread safe, shared by copies), since
    //! it depends on the problem alone and not on a plan's seed or settings.
    [[nodiscard]] const std::optional<PathPoints>& free_space_route() const;
    //! How the search for free_space_route() came out (Found, None or OverBudget; it runs
    //! the search on the first call, as free_space_route() does).
    [[nodiscard]] RouteSearch free_space_route_search() const;

   private:
    struct FieldSlot;
    struct ReachSlot;
    struct RouteSlot;
    Problem problem_;
    PotentialFieldConfig field_config_;
    FieldTiming field_timing_;
    std::shared_ptr<FieldSlot> field_;
    std::shared_ptr<ReachSlot> reach_;
    std::shared_ptr<RouteSlot> route_;
    FitnessEvaluator evaluator_;
};

//! The move eqs. 12-13 give the vertex after q (alpha_pot = ||L|| s - L, L = next - q):
//! where walking ||L|| from q along the unit field vector s would end, minus where it is.
[[nodiscard]] inline Vec2 field_adjustment(const Vec2& q, const Vec2& next, const Vec2& s) {
    const Vec2 segment = next - q;  // L_{i,j}
    return segment.norm() * s - segment;  // ||L|| u_{i,j} = ||L|| s - L (eqs. 12-13)
}

//! Plans with `method`. Re-entrant: no global state, all randomness from `seed`, so the
//! same inputs give a bit-identical result (wall times aside) on any thread. Only a time
//! budget makes the result depend on the machine. Throws InvalidArgument for a bad config.
//! First, with PlannerConfig::check_reachability, the context's reachability check: a
//! problem it proves impossible gets PlanStatus::NoWay at once (no exception).
[[nodiscard]] PlanResult plan(const PlanningContext& context, const PlannerConfig& config,
                              Method method, std::uint64_t seed);

//! The same on a bare problem: builds a lazy PlanningContext first (its potential field, when
//! the plan needs it, costs tens of milliseconds on a 4.5 m field at 1 cm/px), so prefer a
//! context for repeated plans.
[[nodiscard]] PlanResult plan(const Problem& problem, const PlannerConfig& config, Method method,
                              std::uint64_t seed, const PotentialFieldConfig& field_config = {},
                              const FitnessConfig& fitness_config = {});

//! One plan of a batch.
struct PlanJob {
    const PlanningContext* context = nullptr;
    std::uint64_t seed = 0;
};

//! Runs the jobs on up to `threads` threads (0: one per core); results in job order, each
//! identical to plan() of that job. Throws InvalidArgument (before any work) on a bad config
//! or a null context.
[[nodiscard]] std::vector<PlanResult> plan_batch(const std::vector<PlanJob>& jobs,
                                                 const PlannerConfig& config, Method method,
                                                 int threads = 0);

//! A seed from the operating system's entropy source, for callers who give none.
[[nodiscard]] std::uint64_t random_seed();

}  // namespace hpso
