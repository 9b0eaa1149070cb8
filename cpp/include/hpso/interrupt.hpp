//! \file interrupt.hpp
//! Stopping a long call from outside, and hearing how far a plan got.
//!
//! A caller installs an InterruptScope on its thread; every long loop of the core (the swarm's
//! iterations, the potential field's rows, the corridor and optimum searches, the refinement)
//! passes an interruption_point() at its head. There the scope's poll is called, at most once
//! per `interval_ms`; when it returns true the call unwinds with Interrupted, leaving no
//! partial result. Without a scope an interruption point costs one thread-local load, so the
//! core used from C++ alone behaves as before.
//!
//! Calls that fan out to worker threads (plan_batch, the field's row bands) share the
//! caller's scope through an InterruptRelay: the calling thread alone polls (the Python
//! bindings need that: only the main thread may run signal handlers) and raises a flag
//! that the workers' interruption points read.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <stdexcept>
#include <thread>
#include <vector>

namespace hpso {

//! Thrown out of a long call whose caller's poll asked it to stop.
class Interrupted : public std::runtime_error {
   public:
    Interrupted() : std::runtime_error("interrupted") {}
};

//! How far a plan got, handed to the poll at the swarm's interruption points.
struct PlanProgress {
    int attempt = 0;     //!< 0: the first swarm
    int iteration = 0;   //!< within the attempt, 0: the initial swarm
    int iterations = 0;  //!< E, the iterations of one attempt
    int max_attempts = 1;
    std::int64_t evaluations = 0;
    double best_fitness = 0.0;
    bool collision_free = false;  //!< of the best path so far
};

//! Called at interruption points, at most every interval_ms; `progress` is the plan's when
//! the point is a swarm iteration, else null. Returns true to stop the call.
using InterruptPoll = std::function<bool(const PlanProgress* progress)>;

namespace detail {
struct InterruptState;
//! The calling thread's innermost scope, null without one.
inline InterruptState*& current_interrupt_state() {
    static thread_local InterruptState* state = nullptr;
    return state;
}
//! Throws Interrupted when `state` says stop (polling it when its interval has passed).
void poll_interrupt(InterruptState& state, const PlanProgress* progress);
}  // namespace detail

//! Installs `poll` for the calling thread while the scope lives (an inner scope hides an
//! outer one until it ends).
class InterruptScope {
   public:
    explicit InterruptScope(InterruptPoll poll, double interval_ms = 10.0);
    ~InterruptScope();
    InterruptScope(const InterruptScope&) = delete;
    InterruptScope& operator=(const InterruptScope&) = delete;

   private:
    detail::InterruptState* state_;
    detail::InterruptState* outer_;
};

//! Polls the calling thread's scope, if any, and throws Interrupted when it says stop.
inline void interruption_point(const PlanProgress* progress = nullptr) {
    if (detail::InterruptState* state = detail::current_interrupt_state()) {
        detail::poll_interrupt(*state, progress);
    }
}

//! For a call that runs work on threads of its own. Made on the calling thread; each worker
//! enters it with a WorkerScope; the calling thread then joins them with join(), polling its
//! own scope meanwhile.
class InterruptRelay {
   public:
    InterruptRelay();
    InterruptRelay(const InterruptRelay&) = delete;
    InterruptRelay& operator=(const InterruptRelay&) = delete;

    //! On a worker thread for its whole life: its interruption points stop once the relay
    //! does; it counts as running until the scope ends.
    class WorkerScope {
       public:
        explicit WorkerScope(InterruptRelay& relay);
        ~WorkerScope();
        WorkerScope(const WorkerScope&) = delete;
        WorkerScope& operator=(const WorkerScope&) = delete;

       private:
        InterruptRelay& relay_;
        detail::InterruptState* state_;
        detail::InterruptState* outer_;
    };

    //! Makes every worker's next interruption point throw (a failure elsewhere, say).
    void stop() { stop_.store(true, std::memory_order_relaxed); }
    [[nodiscard]] bool stopped() const { return stop_.load(std::memory_order_relaxed); }

    //! Joins `pool` (whose threads each hold a WorkerScope), polling the calling thread's
    //! scope while they run and stopping them when it says so; then throws Interrupted if it
    //! did. Without a scope on the calling thread: a plain join.
    void join(std::vector<std::thread>& pool);

   private:
    friend struct detail::InterruptState;
    detail::InterruptState* caller_;
    std::atomic<bool> stop_{false};
    std::atomic<long> running_{0};
    std::mutex mutex_;
    std::condition_variable finished_;
};

}  // namespace hpso
