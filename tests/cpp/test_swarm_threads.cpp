// One swarm's particles moved and scored on two threads (PlannerConfig::swarm_threads):
// the same plans as on one, whatever the helper thread managed to take.
#include <doctest/doctest.h>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#if defined(__unix__)
#include <sys/wait.h>
#include <unistd.h>
#endif

#include "helpers.hpp"
#include "hpso/interrupt.hpp"
#include "hpso/planner.hpp"
#include "swarm.hpp"

using namespace hpso;
using hpso::test::map_with;

namespace {

// Start at the bottom centre, finish along the top, two blocks in the way.
PlanningContext two_block_context() {
    const ObstacleMap map = map_with(200, 160, {{20, 80, 70, 100}, {90, 120, 150, 130}});
    return PlanningContext(
        Problem{map, Segment{Vec2(80, 195), Vec2(80, 195)}, Segment{Vec2(0, 5), Vec2(159, 5)}, 20.0});
}

// A wall with a gap narrower than the robot: every attempt fails, so every restart runs.
PlanningContext closed_context() {
    const ObstacleMap map = map_with(200, 160, {{0, 95, 76, 105}, {84, 95, 160, 105}});
    return PlanningContext(
        Problem{map, Segment{Vec2(80, 195), Vec2(80, 195)}, Segment{Vec2(0, 5), Vec2(159, 5)}, 20.0});
}

// Everything of a plan but its wall times.
void check_same(const PlanResult& a, const PlanResult& b) {
    CHECK(a.status == b.status);
    CHECK(a.path == b.path);
    CHECK(a.best.fitness == b.best.fitness);
    CHECK(a.best.touch == b.best.touch);
    CHECK(a.best.length == b.best.length);
    CHECK(a.best.collision_free == b.best.collision_free);
    CHECK(a.evaluations == b.evaluations);
    CHECK(a.iterations == b.iterations);
    CHECK(a.restarts == b.restarts);
    CHECK(a.best_restart == b.best_restart);
    CHECK(a.best_iteration == b.best_iteration);
    CHECK(a.first_free_restart == b.first_free_restart);
    CHECK(a.first_free_iteration == b.first_free_iteration);
    REQUIRE(a.history.size() == b.history.size());
    for (std::size_t k = 0; k < a.history.size(); ++k) {
        CHECK(a.history[k].best_fitness == b.history[k].best_fitness);
        CHECK(a.history[k].mean_fitness == b.history[k].mean_fitness);
        CHECK(a.history[k].sigma == b.history[k].sigma);
        CHECK(a.history[k].w_field == b.history[k].w_field);
    }
    REQUIRE(a.snapshots.size() == b.snapshots.size());
    for (std::size_t k = 0; k < a.snapshots.size(); ++k) {
        CHECK(a.snapshots[k].paths == b.snapshots[k].paths);
    }
}

PlannerConfig with_threads(PlannerConfig config, int swarm_threads) {
    config.swarm_threads = swarm_threads;
    return config;
}

const Method kPsoFamily[] = {Method::PsoNative, Method::PsoPfn, Method::HPso};

// The paper's swarm forced onto two threads, with E iterations and M particles.
PlannerConfig forced_two_threads(int iterations, int particles) {
    PlannerConfig config;
    config.iterations = iterations;
    config.particles = particles;
    config.swarm_threads = 2;
    return config;
}

// What a RoundHelper's work saw: the thread it ran on and the last round.
struct Seen {
    std::mutex mutex;
    std::thread::id thread;
    std::uint64_t round = 0;

    void record(std::uint64_t r) {
        const std::lock_guard<std::mutex> lock(mutex);
        thread = std::this_thread::get_id();
        round = r;
    }
    // Waits (up to 10 s) until round r is seen; returns the thread that saw it.
    std::thread::id wait_for(std::uint64_t r) {
        const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
        for (;;) {
            {
                const std::lock_guard<std::mutex> lock(mutex);
                if (round >= r) {
                    CHECK(round == r);
                    return thread;
                }
            }
            if (std::chrono::steady_clock::now() > until) {
                FAIL("the helper never ran round ", r);
                return {};
            }
            std::this_thread::yield();
        }
    }
};

}  // namespace

TEST_CASE("one swarm on two threads plans as on one: methods, seeds, history, snapshots") {
    const PlanningContext context = two_block_context();
    PlannerConfig config;
    config.iterations = 60;
    PlannerConfig recorded = config;
    recorded.record_history = true;
    recorded.snapshot_iterations = {0, 30, 60};
    PlannerConfig large = config;  // many particles: the helper surely takes some
    large.particles = 48;
    const std::int64_t moves_before = detail::helper_moves();
    for (const Method method : kPsoFamily) {
        CAPTURE(std::string(method_name(method)));
        for (const PlannerConfig* c : {&config, &recorded, &large}) {
            for (std::uint64_t seed = 0; seed < 12; ++seed) {
                CAPTURE(seed);
                const PlanResult one = plan(context, with_threads(*c, 1), method, seed);
                check_same(one, plan(context, with_threads(*c, 2), method, seed));
                check_same(one, plan(context, with_threads(*c, 0), method, seed));
            }
        }
    }
    // The helper moved particles in these plans, so their equality tested something.
    CHECK(detail::helper_moves() > moves_before);
}

TEST_CASE("two swarm threads: restarts, evaluation budgets, stalls, the other families") {
    const PlanningContext closed = closed_context();
    const PlanningContext open = two_block_context();
    PlannerConfig config;
    config.iterations = 40;
    config.check_reachability = false;  // the closed map's swarms run every restart
    PlannerConfig budget = config;
    budget.max_evaluations = 777;  // stops inside the second attempt
    PlannerConfig stall = config;
    stall.stall_iterations = 5;
    stall.refine = true;
    for (const Method method : all_methods()) {
        CAPTURE(std::string(method_name(method)));
        for (std::uint64_t seed = 0; seed < 4; ++seed) {
            CAPTURE(seed);
            const PlanResult restarted = plan(closed, with_threads(config, 1), method, seed);
            CHECK(restarted.restarts == config.max_restarts);
            check_same(restarted, plan(closed, with_threads(config, 2), method, seed));
            const PlanResult stopped = plan(closed, with_threads(budget, 1), method, seed);
            CHECK(stopped.status == PlanStatus::Budget);
            check_same(stopped, plan(closed, with_threads(budget, 2), method, seed));
            check_same(plan(open, with_threads(stall, 1), method, seed),
                       plan(open, with_threads(stall, 2), method, seed));
        }
    }
}

TEST_CASE("two swarm threads share every attempt's first scores: the same plans, restarts too") {
    // Few iterations and many particles on a closed map: the first scores of each of the four
    // attempts are a large part of the plan.
    const PlanningContext closed = closed_context();
    PlannerConfig config;
    config.iterations = 3;
    config.particles = 48;
    config.check_reachability = false;
    PlannerConfig scores_only = config;  // nothing but the first attempt's scores
    scores_only.iterations = 0;
    scores_only.max_restarts = 0;
    const std::int64_t scores_before = detail::helper_initial_scores();
    for (const Method method : kPsoFamily) {
        CAPTURE(std::string(method_name(method)));
        for (const PlannerConfig* c : {&config, &scores_only}) {
            for (std::uint64_t seed = 0; seed < 6; ++seed) {
                CAPTURE(seed);
                const PlanResult one = plan(closed, with_threads(*c, 1), method, seed);
                CHECK(one.restarts == c->max_restarts);
                check_same(one, plan(closed, with_threads(*c, 2), method, seed));
                check_same(one, plan(closed, with_threads(*c, 0), method, seed));
            }
        }
    }
    // The helper scored fresh particles in these plans, so their equality tested something.
    CHECK(detail::helper_initial_scores() > scores_before);
}

TEST_CASE("two swarm threads: time budgets and interrupts work as on one") {
    const PlanningContext context = closed_context();
    PlannerConfig config;
    config.iterations = 100000;
    config.check_reachability = false;
    config.swarm_threads = 2;
    PlannerConfig timed = config;
    timed.time_budget_ms = 20.0;
    const PlanResult r = plan(context, timed, Method::HPso, 3);
    CHECK(r.status == PlanStatus::Budget);
    CHECK(r.iterations > 0);
    CHECK(r.iterations < config.iterations);
    // A poll that stops the plan after a few calls.
    int polls = 0;
    {
        const InterruptScope scope([&](const PlanProgress*) { return ++polls == 4; }, 0.0);
        CHECK_THROWS_AS((void)plan(context, config, Method::HPso, 3), Interrupted);
    }
    CHECK(polls == 4);
    // A poll that never stops changes nothing.
    PlannerConfig shorter = config;
    shorter.iterations = 80;
    const PlanResult plain = plan(context, with_threads(shorter, 1), Method::HPso, 5);
    const InterruptScope scope([](const PlanProgress*) { return false; }, 0.0);
    check_same(plain, plan(context, shorter, Method::HPso, 5));
}

TEST_CASE("plan_batch with swarm threads equals single plans on any thread count") {
    const PlanningContext context = two_block_context();
    PlannerConfig config;
    config.iterations = 50;
    config.swarm_threads = 2;
    std::vector<PlanJob> jobs;
    for (std::uint64_t seed = 0; seed < 6; ++seed) jobs.push_back({&context, seed});
    for (const int threads : {1, 2, 3}) {
        CAPTURE(threads);
        const std::vector<PlanResult> batch = plan_batch(jobs, config, Method::HPso, threads);
        REQUIRE(batch.size() == jobs.size());
        for (std::size_t k = 0; k < jobs.size(); ++k) {
            check_same(batch[k], plan(context, with_threads(config, 1), Method::HPso, jobs[k].seed));
        }
    }
}

TEST_CASE("swarm_threads must be 0, 1 or 2") {
    for (const int bad : {-1, 3, 64}) {
        PlannerConfig config;
        config.swarm_threads = bad;
        CHECK_THROWS_WITH_AS(config.validate(), doctest::Contains("swarm_threads"), InvalidArgument);
    }
    for (const int good : {0, 1, 2}) {
        PlannerConfig config;
        config.swarm_threads = good;
        CHECK_NOTHROW(config.validate());
    }
}

TEST_CASE("automatic swarm threads keep the steps a stall limit may end on the calling thread") {
    // The helper would be started at the first step of a plan on an idle machine; with a
    // stall limit of 7 the automatic rule tries it only after 8 steps, so these plans never
    // hand it a particle.
    const PlanningContext context = two_block_context();
    PlannerConfig config;
    config.iterations = 8;
    config.stall_iterations = 7;
    config.max_restarts = 0;
    config.particles = 48;
    config.swarm_threads = 0;
    const std::int64_t moves_before = detail::helper_moves();
    const std::int64_t scores_before = detail::helper_initial_scores();
    for (std::uint64_t seed = 0; seed < 4; ++seed) {
        check_same(plan(context, config, Method::HPso, seed),
                   plan(context, with_threads(config, 1), Method::HPso, seed));
    }
    CHECK(detail::helper_moves() == moves_before);
    CHECK(detail::helper_initial_scores() == scores_before);
}

TEST_CASE("helper threads outlive their plans: parked, then taken by the next plan") {
    const PlanningContext context = two_block_context();
    const PlannerConfig config = forced_two_threads(30, 10);
    const PlanResult first = plan(context, config, Method::HPso, 1);  // leaves one parked
    CHECK(detail::parked_helper_threads() >= 1);
    const std::int64_t started = detail::helper_threads_started();
    for (int k = 0; k < 5; ++k) check_same(first, plan(context, config, Method::HPso, 1));
    CHECK(detail::helper_threads_started() == started);
    CHECK(detail::parked_helper_threads() >= 1);
    CHECK(detail::parked_helper_threads() <= detail::RoundHelper::kMostParked);
}

TEST_CASE("round helpers alive at once have threads of their own; the next takes a parked one") {
    Seen seen_a, seen_b;
    std::thread::id thread_a, thread_b;
    {
        detail::RoundHelper a([&](std::uint64_t round) { seen_a.record(round); });
        detail::RoundHelper b([&](std::uint64_t round) { seen_b.record(round); });
        a.begin(1);
        b.begin(1);
        thread_a = seen_a.wait_for(1);
        thread_b = seen_b.wait_for(1);
        CHECK(thread_a != thread_b);
        CHECK(thread_a != std::this_thread::get_id());
        a.begin(2);
        CHECK(seen_a.wait_for(2) == thread_a);
    }  // b parks its thread, then a
    CHECK(detail::parked_helper_threads() >= 2);
    const std::int64_t started = detail::helper_threads_started();
    Seen seen_c;
    detail::RoundHelper c([&](std::uint64_t round) { seen_c.record(round); });
    c.begin(1);  // its round 1, although its thread ran a's rounds 1 and 2 before
    CHECK(seen_c.wait_for(1) == thread_a);
    c.begin(2);
    CHECK(seen_c.wait_for(2) == thread_a);
    CHECK(detail::helper_threads_started() == started);
}

TEST_CASE("concurrent plans forced onto two swarm threads each plan as on one") {
    const PlanningContext context = two_block_context();
    const PlannerConfig config = forced_two_threads(40, 24);
    constexpr int kPlans = 3;
    std::vector<PlanResult> serial;
    for (int k = 0; k < kPlans; ++k) {
        serial.push_back(plan(context, with_threads(config, 1), Method::HPso, std::uint64_t(k)));
    }
    std::vector<std::vector<PlanResult>> results(kPlans);
    std::vector<std::thread> threads;
    for (int k = 0; k < kPlans; ++k) {
        threads.emplace_back([&, k] {
            for (int repeat = 0; repeat < 4; ++repeat) {
                results[std::size_t(k)].push_back(
                    plan(context, config, Method::HPso, std::uint64_t(k)));
            }
        });
    }
    for (std::thread& thread : threads) thread.join();
    for (int k = 0; k < kPlans; ++k) {
        for (const PlanResult& r : results[std::size_t(k)]) check_same(serial[std::size_t(k)], r);
    }
    CHECK(detail::parked_helper_threads() <= detail::RoundHelper::kMostParked);
}

#if defined(__unix__)
TEST_CASE("a fork() child starts with no parked helpers and plans on two threads as on one") {
    const PlanningContext context = two_block_context();
    const PlannerConfig config = forced_two_threads(40, 48);  // the helper surely takes some
    const PlanResult parent = plan(context, config, Method::HPso, 2);
    REQUIRE(detail::parked_helper_threads() >= 1);
    const pid_t child = fork();
    REQUIRE(child >= 0);
    if (child == 0) {
        // Exit codes: 0 all well; 1 the parent's parked threads seen; 2 no helper moves;
        // 3 another plan.
        if (detail::parked_helper_threads() != 0) _exit(1);
        // Planned until the helper took part (a loaded host may keep it off a core for a
        // whole plan).
        const std::int64_t moves = detail::helper_moves();
        for (int k = 0; k < 50 && detail::helper_moves() == moves; ++k) {
            const PlanResult r = plan(context, config, Method::HPso, 2);
            if (!(r.path == parent.path && r.best.fitness == parent.best.fitness &&
                  r.evaluations == parent.evaluations)) {
                _exit(3);
            }
        }
        _exit(detail::helper_moves() == moves ? 2 : 0);
    }
    int status = 0;
    REQUIRE(waitpid(child, &status, 0) == child);
    REQUIRE(WIFEXITED(status));
    CHECK(WEXITSTATUS(status) == 0);
}
#endif
