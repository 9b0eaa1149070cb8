#include <doctest/doctest.h>

#include <atomic>
#include <cmath>
#include <cstdlib>
#include <new>
#include <limits>
#include <string>
#include <thread>
#include <vector>

#include "helpers.hpp"
#include "hpso/planner.hpp"
#include "hpso/random.hpp"

using namespace hpso;
using hpso::test::map_with;

namespace {

// 200 x 160 map, start point at the bottom centre, finish line along the top, one block in
// the middle of the direct line: easy for every method.
PlanningContext easy_context() {
    const ObstacleMap map = map_with(200, 160, {{60, 90, 100, 110}});
    Problem p{map, Segment{Vec2(80, 195), Vec2(80, 195)}, Segment{Vec2(0, 5), Vec2(159, 5)}, 20.0};
    return PlanningContext(p);
}

// A wall across the whole map between start and finish: no path exists.
PlanningContext blocked_context() {
    const ObstacleMap map = map_with(200, 160, {{0, 95, 160, 105}});
    Problem p{map, Segment{Vec2(80, 195), Vec2(80, 195)}, Segment{Vec2(0, 5), Vec2(159, 5)}, 20.0};
    return PlanningContext(p);
}

double distance_to_segment(const Vec2& q, const Segment& s) {
    const Vec2 d = s.b - s.a;
    const double len2 = d.squaredNorm();
    const double t = len2 > 0 ? std::clamp((q - s.a).dot(d) / len2, 0.0, 1.0) : 0.0;
    return (q - s.at(t)).norm();
}

bool same(const PlanResult& a, const PlanResult& b) {
    if (a.path != b.path || a.best.fitness != b.best.fitness || a.evaluations != b.evaluations ||
        a.iterations != b.iterations || a.restarts != b.restarts || a.status != b.status ||
        a.history.size() != b.history.size() || a.first_free_iteration != b.first_free_iteration) {
        return false;
    }
    for (std::size_t k = 0; k < a.history.size(); ++k) {
        const auto &x = a.history[k], &y = b.history[k];
        if (x.best_fitness != y.best_fitness || x.mean_fitness != y.mean_fitness ||
            x.sigma != y.sigma || x.w_field != y.w_field) {
            return false;
        }
    }
    return true;
}

}  // namespace

TEST_CASE("planner defaults are the paper's Tables 2 and 4") {
    const PlannerConfig c;
    CHECK(c.particles == 10);
    CHECK(c.vertices == 8);
    CHECK(c.iterations == 300);
    CHECK(c.velocity_limit == 40.0);
    CHECK(c.fixed_w_field == 0.5);
    CHECK(c.fuzzy.w_big == 1.0);
    CHECK(c.pso.inertia == 0.4);
    CHECK(c.pso.cognitive == 2.0);
    CHECK(c.pso.social == 2.0);
    CHECK(c.gsa.g0 == 400.0);
    CHECK(c.gsa.alpha == 8.0);
    CHECK(c.ga.mutation_rate == 0.1);
    CHECK(c.ga.crossover_rate == 0.3);
    const PotentialFieldConfig f;
    CHECK(f.k_region == 2500.0);
    CHECK(f.tau == 35.0);
    CHECK_NOTHROW(c.validate());
}

TEST_CASE("method names round-trip and unknown names are rejected") {
    CHECK(all_methods().size() == 7);
    for (const Method m : all_methods()) CHECK(parse_method(method_name(m)) == m);
    CHECK_THROWS_AS((void)parse_method("h-psoo"), InvalidArgument);
}

TEST_CASE("field adjustment puts the next vertex ||L|| along the field (eqs. 12-13)") {
    const Vec2 q(10, 10), next(13, 14);  // ||L|| = 5
    const Vec2 up(0, -1);
    const Vec2 move = field_adjustment(q, next, up);
    CHECK(move.x() == doctest::Approx(-3.0));
    CHECK(move.y() == doctest::Approx(-9.0));  // next + move = (10, 5) = q + 5 up
    CHECK((next + move - (q + 5.0 * up)).norm() == doctest::Approx(0.0));
    // A zero field vector pulls the vertex onto q.
    CHECK((next + field_adjustment(q, next, Vec2::Zero()) - q).norm() == doctest::Approx(0.0));
}

TEST_CASE("every method finds a collision-free path on an easy map; fitness is recomputable") {
    const PlanningContext ctx = easy_context();
    PlannerConfig cfg;
    cfg.iterations = 150;
    for (const Method m : all_methods()) {
        CAPTURE(std::string(method_name(m)));
        const PlanResult r = plan(ctx, cfg, m, 7);
        CHECK(r.status == PlanStatus::Found);
        CHECK(r.best.collision_free);
        CHECK(r.best.fitness > 400.0);
        const FitnessResult again = ctx.evaluator().evaluate(r.path);
        CHECK(again.fitness == r.best.fitness);
        CHECK(again.touch == 0.0);
        CHECK(again.length == r.best.length);
    }
}

TEST_CASE("without the reachability check an unreachable finish gives not-found after every "
          "restart, with an honest path") {
    const PlanningContext ctx = blocked_context();
    PlannerConfig cfg;
    cfg.iterations = 40;
    cfg.max_restarts = 2;
    cfg.check_reachability = false;
    for (const Method m : all_methods()) {
        CAPTURE(std::string(method_name(m)));
        const PlanResult r = plan(ctx, cfg, m, 3);
        CHECK(r.status == PlanStatus::NotFound);
        CHECK_FALSE(r.best.collision_free);
        CHECK(r.best.fitness < 400.0);
        CHECK(r.restarts == 2);
        CHECK(r.iterations == 3 * 40);
        CHECK(r.first_free_iteration == -1);
        CHECK(ctx.evaluator().evaluate(r.path).fitness == r.best.fitness);
    }
}

TEST_CASE("properties over seeded random maps: bounds, sliding ends, monotone best, determinism") {
    hpso::test::Rng rng{2024};
    PlannerConfig cfg;
    cfg.iterations = 60;
    cfg.max_restarts = 0;
    cfg.record_history = true;
    for (int trial = 0; trial < 12; ++trial) {
        std::vector<hpso::test::Rect> rects;
        for (int k = 0; k < 6; ++k) {
            const int x = static_cast<int>(rng.uniform() * 200), y = 30 + static_cast<int>(rng.uniform() * 180);
            rects.push_back({x, y, x + 5 + static_cast<int>(rng.uniform() * 50), y + 5});
        }
        const ObstacleMap map = map_with(240, 220, rects);
        const Segment start{Vec2(20, 235), Vec2(200, 235)};
        const Segment finish{Vec2(0, 3), Vec2(219, 3)};
        const PlanningContext ctx(Problem{map, start, finish, 16.0});
        const Method m = all_methods()[static_cast<std::size_t>(trial) % all_methods().size()];
        CAPTURE(trial);
        CAPTURE(std::string(method_name(m)));
        const PlanResult r = plan(ctx, cfg, m, static_cast<std::uint64_t>(trial));
        REQUIRE(r.path.rows() == cfg.vertices);
        for (Eigen::Index i = 0; i < r.path.rows(); ++i) CHECK(map.contains(r.path.row(i).transpose()));
        CHECK(distance_to_segment(r.path.row(0).transpose(), start) < 1e-9);
        CHECK(distance_to_segment(r.path.row(cfg.vertices - 1).transpose(), finish) < 1e-9);
        REQUIRE(r.history.size() == static_cast<std::size_t>(cfg.iterations) + 1);
        for (std::size_t k = 1; k < r.history.size(); ++k) {
            CHECK(r.history[k].best_fitness >= r.history[k - 1].best_fitness);
        }
        CHECK(r.history.back().best_fitness == r.best.fitness);
        CHECK(same(r, plan(ctx, cfg, m, static_cast<std::uint64_t>(trial))));
        CHECK_FALSE(same(r, plan(ctx, cfg, m, static_cast<std::uint64_t>(trial) + 1000)));
    }
}

TEST_CASE("W_field per method: 0 native, 0.5 PFN, fuzzy output within [w_S, w_B] for hybrids") {
    const PlanningContext ctx = easy_context();
    PlannerConfig cfg;
    cfg.iterations = 30;
    cfg.fuzzy.w_big = 0.8;
    cfg.record_history = true;
    for (const Method m : all_methods()) {
        const PlanResult r = plan(ctx, cfg, m, 11);
        const std::string name = method_name(m);
        CAPTURE(name);
        for (std::size_t k = 1; k < r.history.size(); ++k) {
            const double w = r.history[k].w_field;
            if (name.find("native") != std::string::npos) CHECK(w == 0.0);
            if (name.find("pfn") != std::string::npos) CHECK(w == 0.5);
            if (name.rfind("h-", 0) == 0) {
                CHECK(w >= 0.2 - 1e-12);
                CHECK(w <= 0.8 + 1e-12);
            }
        }
        if (name.rfind("h-", 0) == 0) CHECK(r.history[1].w_field == doctest::Approx(0.8));
    }
}

TEST_CASE("batch plans equal single plans on any thread count") {
    const PlanningContext a = easy_context(), b = blocked_context();
    PlannerConfig cfg;
    cfg.iterations = 40;
    cfg.max_restarts = 1;
    std::vector<PlanJob> jobs;
    for (std::uint64_t s = 0; s < 8; ++s) jobs.push_back({s % 2 ? &a : &b, s});
    const auto one = plan_batch(jobs, cfg, Method::HPso, 1);
    const auto two = plan_batch(jobs, cfg, Method::HPso, 2);
    for (std::size_t k = 0; k < jobs.size(); ++k) {
        const PlanResult single = plan(*jobs[k].context, cfg, Method::HPso, jobs[k].seed);
        CHECK(same(one[k], single));
        CHECK(same(two[k], single));
    }
    CHECK_THROWS_AS((void)plan_batch({PlanJob{nullptr, 1}}, cfg, Method::HPso), InvalidArgument);
}

TEST_CASE("budgets stop early and say so; the best path so far is returned") {
    // A closed map keeps every attempt searching, once the reachability check is off.
    const PlanningContext ctx = blocked_context();
    PlannerConfig cfg;
    cfg.check_reachability = false;
    cfg.max_evaluations = 105;
    const PlanResult r = plan(ctx, cfg, Method::HPso, 5);
    CHECK(r.status == PlanStatus::Budget);
    CHECK(r.evaluations <= 105);
    CHECK(r.evaluations == 100);  // initial swarm + 9 iterations of 10
    CHECK(r.iterations == 9);
    CHECK(r.path.rows() == 8);

    PlannerConfig timed;
    timed.check_reachability = false;
    timed.time_budget_ms = 1e-6;
    timed.iterations = 1000;
    const PlanResult t = plan(ctx, timed, Method::HPso, 5);
    CHECK(t.status == PlanStatus::Budget);
    CHECK(t.iterations < 1000);
    // Even a spent budget scores the first swarm: the path is a real one, honestly scored.
    CHECK(t.evaluations >= 10);
    CHECK(t.restarts == 0);
    CHECK(t.path.row(0).transpose() == ctx.problem().start.a);
    CHECK(ctx.evaluator().evaluate(t.path).fitness == t.best.fitness);

    // A budget that refuses the next attempt does not count it as a restart.
    PlannerConfig short_attempts;
    short_attempts.check_reachability = false;
    short_attempts.iterations = 5;
    short_attempts.max_evaluations = 60;  // one attempt of 10 + 5 x 10, then nothing
    const PlanResult s = plan(ctx, short_attempts, Method::HPso, 5);
    CHECK(s.status == PlanStatus::Budget);
    CHECK(s.restarts == 0);
    CHECK(s.evaluations == 60);
}

TEST_CASE("snapshots hold every particle's path at the chosen iterations") {
    const PlanningContext ctx = easy_context();
    PlannerConfig cfg;
    cfg.iterations = 20;
    cfg.snapshot_iterations = {0, 5, 20};
    const PlanResult r = plan(ctx, cfg, Method::HPso, 1);
    REQUIRE(r.snapshots.size() == 3);
    CHECK(r.snapshots[1].iteration == 5);
    CHECK(r.snapshots[1].paths.size() == static_cast<std::size_t>(10 * 8 * 2));
}

TEST_CASE("bad planner config is rejected with a message naming the field") {
    const PlanningContext ctx = easy_context();
    auto rejects = [&](auto edit, const std::string& word) {
        PlannerConfig cfg;
        edit(cfg);
        try {
            (void)plan(ctx, cfg, Method::HPso, 1);
            FAIL("accepted a bad config: " << word);
        } catch (const InvalidArgument& e) {
            CHECK(std::string(e.what()).find(word) != std::string::npos);
        }
    };
    const double nan = std::numeric_limits<double>::quiet_NaN();
    rejects([](PlannerConfig& c) { c.particles = 0; }, "particles");
    rejects([](PlannerConfig& c) { c.vertices = 1; }, "vertices");
    rejects([](PlannerConfig& c) { c.iterations = -1; }, "iterations");
    rejects([&](PlannerConfig& c) { c.pso.inertia = nan; }, "inertia");
    rejects([&](PlannerConfig& c) { c.pso.social = nan; }, "social");
    rejects([](PlannerConfig& c) { c.fuzzy.w_big = 0.4; }, "w_big");
    rejects([](PlannerConfig& c) { c.fuzzy.w_big = 1.1; }, "w_big");
    rejects([](PlannerConfig& c) { c.velocity_limit = 0; }, "velocity_limit");
    rejects([](PlannerConfig& c) { c.max_restarts = -1; }, "max_restarts");
    rejects([](PlannerConfig& c) { c.max_evaluations = 3; }, "max_evaluations");
    rejects([](PlannerConfig& c) { c.snapshot_iterations = {301}; }, "snapshot");
    rejects([](PlannerConfig& c) { c.ga.mutation_rate = 2; }, "mutation_rate");
    rejects([](PlannerConfig& c) { c.gsa.final_attractors = 0; }, "final_attractors");
    rejects([](PlannerConfig& c) { c.corridor_spread = -1; }, "corridor_spread");
    rejects([&](PlannerConfig& c) { c.corridor_spread = nan; }, "corridor_spread");
}

TEST_CASE("without history (the default) the PSO family scores lazily and still plans bit-identically") {
    CHECK_FALSE(PlannerConfig{}.record_history);
    hpso::test::Rng rng{99};
    for (int trial = 0; trial < 6; ++trial) {
        std::vector<hpso::test::Rect> rects;
        for (int k = 0; k < 8; ++k) {
            const int x = static_cast<int>(rng.uniform() * 200), y = 30 + static_cast<int>(rng.uniform() * 180);
            rects.push_back({x, y, x + 10 + static_cast<int>(rng.uniform() * 60), y + 6});
        }
        const PlanningContext ctx(Problem{map_with(240, 220, rects), Segment{Vec2(110, 235), Vec2(110, 235)},
                                          Segment{Vec2(0, 3), Vec2(219, 3)}, 24.0});
        for (const Method m : {Method::HPso, Method::PsoPfn, Method::PsoNative}) {
            PlannerConfig exact;
            exact.iterations = 120;
            exact.max_restarts = 1;
            exact.record_history = true;
            PlannerConfig lazy = exact;
            lazy.record_history = false;
            const PlanResult a = plan(ctx, exact, m, static_cast<std::uint64_t>(trial));
            const PlanResult b = plan(ctx, lazy, m, static_cast<std::uint64_t>(trial));
            CAPTURE(trial);
            CHECK(a.path == b.path);
            CHECK(a.best.fitness == b.best.fitness);
            CHECK(a.best.touch == b.best.touch);
            CHECK(a.restarts == b.restarts);
            CHECK(a.first_free_iteration == b.first_free_iteration);
            CHECK(b.history.empty());
        }
    }
}

TEST_CASE("first-free and best bookkeeping point at rows of the history") {
    const PlanningContext ctx = easy_context();
    PlannerConfig cfg;
    cfg.iterations = 60;
    cfg.record_history = true;
    for (const Method m : all_methods()) {
        CAPTURE(std::string(method_name(m)));
        const PlanResult r = plan(ctx, cfg, m, 21);
        REQUIRE(r.first_free_iteration >= 0);
        std::size_t first_row = r.history.size();
        for (std::size_t k = 0; k < r.history.size(); ++k) {
            if (r.history[k].best_fitness > 400.0) {
                first_row = k;
                break;
            }
        }
        REQUIRE(first_row < r.history.size());
        CHECK(r.history[first_row].restart == r.first_free_restart);
        CHECK(r.history[first_row].iteration == r.first_free_iteration);
        // The best path appears in the history where the best fitness last rose.
        std::size_t best_row = 0;
        for (std::size_t k = 1; k < r.history.size(); ++k) {
            if (r.history[k].best_fitness > r.history[k - 1].best_fitness) best_row = k;
        }
        CHECK(r.history[best_row].restart == r.best_restart);
        CHECK(r.history[best_row].iteration == r.best_iteration);
    }
}

// Counts every allocation of the test binary, so a test can check that planning allocates
// nothing per iteration (the workspace's vectors may still grow a few times when a larger
// path than any before appears).
namespace {
std::atomic<long> g_allocations{0};
// While set, every allocation on a thread other than g_main_thread fails.
std::atomic<bool> g_fail_off_main{false};
std::thread::id g_main_thread;
}  // namespace

// Every unaligned form is replaced, so that no block is allocated by one allocator and
// freed by another (sanitizers check that).
namespace {
[[gnu::noinline]] void fail_off_main() {
    if (std::this_thread::get_id() != g_main_thread) throw std::bad_alloc();
}
}  // namespace

void* operator new(std::size_t size) {
    ++g_allocations;
    if (g_fail_off_main.load(std::memory_order_relaxed)) fail_off_main();
    if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
    throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
    ++g_allocations;
    return std::malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t& tag) noexcept {
    return operator new(size, tag);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }

TEST_CASE("the iteration loop allocates nothing: allocations do not grow with iterations") {
    const PlanningContext ctx = easy_context();
    for (const Method m : all_methods()) {
        CAPTURE(std::string(method_name(m)));
        auto allocations = [&](int iterations, bool history, int swarm_threads) {
            PlannerConfig cfg;
            cfg.iterations = iterations;
            cfg.max_restarts = 0;
            cfg.record_history = history;
            cfg.swarm_threads = swarm_threads;
            const long before = g_allocations.load();
            const PlanResult r = plan(ctx, cfg, m, 17);
            return g_allocations.load() - before;
        };
        for (const bool history : {false, true}) {
            for (const int swarm_threads : {1, 2}) {
                CAPTURE(swarm_threads);
                const long short_run = allocations(100, history, swarm_threads);
                const long long_run = allocations(1000, history, swarm_threads);
                // 9000 more evaluations; only occasional growth of scratch vectors is
                // allowed: of one fitness workspace per swarm thread.
                CHECK(long_run - short_run <= 16 * swarm_threads);
            }
        }
    }
}

TEST_CASE("an allocation failing on the swarm's helper thread is thrown to the caller") {
    const PlanningContext ctx = easy_context();
    PlannerConfig cfg;
    cfg.iterations = 20000;  // long enough for the helper to take particles
    cfg.max_restarts = 0;
    cfg.swarm_threads = 2;
    const PlanResult fine = plan(ctx, cfg, Method::HPso, 3);
    g_main_thread = std::this_thread::get_id();
    g_fail_off_main = true;
    // The helper's workspace grows on its first score: that allocation fails.
    CHECK_THROWS_AS((void)plan(ctx, cfg, Method::HPso, 3), std::bad_alloc);
    g_fail_off_main = false;
    CHECK(plan(ctx, cfg, Method::HPso, 3).path == fine.path);
}

TEST_CASE("an allocation failing on the helper thread while it scores a fresh swarm is thrown") {
    const PlanningContext ctx = easy_context();
    PlannerConfig cfg;
    cfg.iterations = 0;  // only the first attempt's scores, shared with the helper
    cfg.max_restarts = 0;
    cfg.particles = 1000;  // long enough for the helper to wake and take particles
    cfg.swarm_threads = 2;
    const PlanResult fine = plan(ctx, cfg, Method::HPso, 3);
    g_main_thread = std::this_thread::get_id();
    // A plan whose helper scored nothing (still waking) is the plan on one thread; one whose
    // helper scored a particle throws that score's allocation failure.
    int thrown = 0;
    for (int k = 0; k < 100 && thrown == 0; ++k) {
        g_fail_off_main = true;
        try {
            const PlanResult r = plan(ctx, cfg, Method::HPso, 3);
            g_fail_off_main = false;
            CHECK(r.path == fine.path);
        } catch (const std::bad_alloc&) {
            ++thrown;
        }
        g_fail_off_main = false;
    }
    CHECK(thrown == 1);
    CHECK(plan(ctx, cfg, Method::HPso, 3).path == fine.path);
}

TEST_CASE("plan on a bare problem equals plan on its context") {
    const ObstacleMap map = map_with(200, 160, {{60, 90, 100, 110}});
    const Problem p{map, Segment{Vec2(80, 195), Vec2(80, 195)}, Segment{Vec2(0, 5), Vec2(159, 5)}, 20.0};
    PlannerConfig cfg;
    cfg.iterations = 50;
    CHECK(same(plan(p, cfg, Method::HPso, 4), plan(PlanningContext(p), cfg, Method::HPso, 4)));
    PlannerConfig bad;
    bad.particles = 0;
    CHECK_THROWS_AS((void)plan(p, bad, Method::HPso, 4), InvalidArgument);
}

TEST_CASE("a lazy context computes its field only when a plan needs it, with the same results") {
    const ObstacleMap map = map_with(200, 160, {{60, 90, 100, 110}});
    const Problem p{map, Segment{Vec2(80, 195), Vec2(80, 195)}, Segment{Vec2(0, 5), Vec2(159, 5)}, 20.0};
    const PlanningContext eager(p);
    const PlanningContext lazy(p, {}, {}, FieldTiming::Lazy);
    CHECK(eager.field_computed());
    CHECK_FALSE(lazy.field_computed());
    CHECK(lazy.field_timing() == FieldTiming::Lazy);

    PlannerConfig corridor_only;  // the corridor search and the refinement, no iterations
    corridor_only.corridor_seed = true;
    corridor_only.refine = true;
    corridor_only.particles = 1;
    corridor_only.iterations = 0;
    corridor_only.max_restarts = 0;
    CHECK(same(plan(lazy, corridor_only, Method::HPso, 3), plan(eager, corridor_only, Method::HPso, 3)));
    PlannerConfig native;
    native.iterations = 40;
    CHECK(same(plan(lazy, native, Method::PsoNative, 3), plan(eager, native, Method::PsoNative, 3)));
    CHECK_FALSE(lazy.field_computed());  // neither applies the field

    // Plans that need it on two threads at once: one computes it, both see the same field.
    PlannerConfig cfg;
    cfg.iterations = 40;
    const PlanningContext shared(p, {}, {}, FieldTiming::Lazy);
    const std::vector<PlanJob> jobs{{&shared, 1}, {&shared, 2}, {&shared, 3}, {&shared, 4}};
    const auto on_lazy = plan_batch(jobs, cfg, Method::HPso, 2);
    CHECK(shared.field_computed());
    for (std::size_t k = 0; k < jobs.size(); ++k) {
        CHECK(same(on_lazy[k], plan(eager, cfg, Method::HPso, jobs[k].seed)));
    }
    CHECK(shared.field().net.data == eager.field().net.data);
    const PlanningContext copy = shared;  // copies share the computed field
    CHECK(copy.field_computed());
    CHECK(&copy.field() == &shared.field());

    PotentialFieldConfig bad;
    bad.tau = -1.0;  // validated at construction even when the field is not computed yet
    CHECK_THROWS_AS(PlanningContext(p, bad, {}, FieldTiming::Lazy), InvalidArgument);
}

TEST_CASE("configs whose memory or arithmetic would blow up are refused by validate()") {
    auto refused = [](const PlannerConfig& c, const char* text) {
        CHECK_THROWS_WITH_AS(c.validate(), doctest::Contains(text), InvalidArgument);
    };
    PlannerConfig c;
    c.vertices = (1 << 30) + 1;
    refused(c, "vertices (N) is 1073741825, above the limit of 1048576 (kMaxPathVertices");
    c = PlannerConfig{};
    c.particles = 43'920'703;
    c.record_history = false;
    refused(c, "kMaxSwarmPoints");
    c = PlannerConfig{};
    c.iterations = 1'000'000'000;
    c.record_history = true;
    refused(c, "kMaxHistoryRows");
    c.record_history = false;
    CHECK_NOTHROW(c.validate());
    c = PlannerConfig{};
    c.pso = PsoParams{1e307, 1e307, 1e307};
    refused(c, "pso.inertia is 1e+307");
    c = PlannerConfig{};
    c.gsa.g0 = 1e300;
    refused(c, "gsa.g0");
}

TEST_CASE("the swarm's uniforms from one draw equal the integer conversion of its halves") {
    SplitMix64 rng{7};
    for (int k = 0; k < 20000; ++k) {
        const std::uint64_t z = rng.next();
        CHECK(SplitMix64::high_uniform(z) == static_cast<double>(z >> 32) * 0x1.0p-32);
        CHECK(SplitMix64::low_uniform(z) == static_cast<double>(z & 0xFFFFFFFFull) * 0x1.0p-32);
    }
    for (const std::uint64_t z : {0ull, ~0ull, 0xFFFFFFFF00000000ull, 0x00000000FFFFFFFFull}) {
        CHECK(SplitMix64::high_uniform(z) == static_cast<double>(z >> 32) * 0x1.0p-32);
        CHECK(SplitMix64::low_uniform(z) == static_cast<double>(z & 0xFFFFFFFFull) * 0x1.0p-32);
        CHECK(SplitMix64::high_uniform(z) < 1.0);
    }
}

namespace {

// Two walls from the sides overlap across the way, so that a path must zigzag between them:
// the swarm's first random paths all cross a wall.
PlanningContext zigzag_context() {
    const ObstacleMap map = map_with(200, 160, {{0, 60, 115, 70}, {45, 125, 160, 135}});
    Problem p{map, Segment{Vec2(120, 190), Vec2(120, 190)}, Segment{Vec2(0, 5), Vec2(159, 5)},
              16.0};
    return PlanningContext(p);
}

}  // namespace

TEST_CASE("restarts start one particle on the free space's route; off, restarts are random") {
    const PlanningContext ctx = zigzag_context();
    PlannerConfig cfg;
    cfg.iterations = 0;  // each attempt is its fresh swarm alone
    cfg.max_restarts = 1;
    cfg.snapshot_iterations = {0};
    for (std::uint64_t seed = 1; seed <= 5; ++seed) {
        CAPTURE(seed);
        cfg.free_space_restarts = false;
        const PlanResult random = plan(ctx, cfg, Method::HPso, seed);
        CHECK_FALSE(random.best.collision_free);
        cfg.free_space_restarts = true;
        const PlanResult routed = plan(ctx, cfg, Method::HPso, seed);
        REQUIRE(routed.best.collision_free);
        CHECK(routed.first_free_restart == 1);
        CHECK(routed.first_free_iteration == 0);
        // The first attempt is the same swarm either way; in the restart only particle 0
        // differs, and it holds the best path: the route, fitted to N vertices.
        REQUIRE(routed.snapshots.size() == 2);
        CHECK(routed.snapshots[0].paths == random.snapshots[0].paths);
        const std::vector<double>& a = routed.snapshots[1].paths;
        const std::vector<double>& b = random.snapshots[1].paths;
        const auto per_path = static_cast<std::ptrdiff_t>(2 * cfg.vertices);
        CHECK(std::equal(a.begin() + per_path, a.end(), b.begin() + per_path));
        PathPoints first(cfg.vertices, 2);
        std::copy(a.begin(), a.begin() + per_path, first.data());
        CHECK(first == routed.path);
        CHECK(first(0, 0) == doctest::Approx(120.0));
        CHECK(first(0, 1) == doctest::Approx(190.0));
        CHECK(first(cfg.vertices - 1, 1) == doctest::Approx(5.0));
    }
    // The GSA and GA families keep random restarts.
    for (const Method m : {Method::HGsa, Method::GaNative}) {
        cfg.free_space_restarts = true;
        const PlanResult on = plan(ctx, cfg, m, 2);
        cfg.free_space_restarts = false;
        CHECK(same(on, plan(ctx, cfg, m, 2)));
    }
}

TEST_CASE("without a way through the free space restarts are random, as with the option off") {
    const PlanningContext ctx = blocked_context();
    PlannerConfig cfg;
    cfg.iterations = 30;
    cfg.max_restarts = 2;
    PlannerConfig off = cfg;
    off.free_space_restarts = false;
    for (const Method m : {Method::HPso, Method::PsoNative}) {
        CHECK(same(plan(ctx, cfg, m, 4), plan(ctx, off, m, 4)));
    }
}
