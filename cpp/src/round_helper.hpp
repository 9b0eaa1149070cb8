// Internal: a second thread that joins in rounds of work the calling thread starts (the PSO
// step's particles, pso.cpp).
//
// The calling thread numbers its rounds 1, 2, ... and starts each with begin(). The helper
// calls work(round) for every round it sees; the work claims its share of the round itself,
// so a helper that is late (descheduled, or still asleep) simply finds nothing left and the
// calling thread never waits for it to start. Between rounds the helper spins for a bounded
// time (kSpin), since the next round usually follows within microseconds, then sleeps on a
// condition variable until the next begin().
//
// The threads outlive their RoundHelper: a process-wide pool keeps up to kMostParked of them
// parked (asleep once their spin ends), a RoundHelper takes one of those or starts a new one,
// and gives it back when destroyed, so back-to-back plans do not pay for starting and joining
// a thread each. Each RoundHelper has a thread of its own while it lives. The pool is never
// destroyed (parked threads end with the process), and a child made by fork() starts with an
// empty one: the parent's threads do not exist there.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>

namespace hpso::detail {

class RoundHelper {
   public:
    //! How long the helper spins for the next round before it sleeps.
    static constexpr std::chrono::microseconds kSpin{50};
    //! How many idle helper threads the process keeps for the next RoundHelper.
    static constexpr int kMostParked = 4;

    //! Takes a parked thread or starts one, which then runs `work` (which must not throw) for
    //! every round it sees. Throws std::system_error when no thread can be started.
    explicit RoundHelper(std::function<void(std::uint64_t round)> work);
    //! Waits until the thread has left `work` for good and parks it.
    ~RoundHelper();
    RoundHelper(const RoundHelper&) = delete;
    RoundHelper& operator=(const RoundHelper&) = delete;

    //! Starts round `round` (one more than the last). Everything the calling thread wrote
    //! before is visible to the helper's work on it.
    void begin(std::uint64_t round);

    class Thread;  // a pooled thread (round_helper.cpp)

   private:
    std::function<void(std::uint64_t)> work_;
    Thread* thread_;
    std::uint64_t base_;  // the thread's round before this helper's round 1
};

//! Helper threads started in this process so far, and those parked now (for tests: that
//! plans reuse them).
[[nodiscard]] std::int64_t helper_threads_started();
[[nodiscard]] int parked_helper_threads();

//! Whether a core looks idle now: never with one core; fewer tasks runnable than there are
//! cores in one of the last four looks at Linux's /proc/loadavg (at least 10 ms apart);
//! elsewhere always.
[[nodiscard]] bool idle_core();

//! Waits for `flag` to hold `value`: spinning for a few microseconds (kSpinFirst), then
//! yielding the core between looks (the thread it waits for may be waiting for this core).
//! Returns whether it had to yield.
constexpr std::chrono::microseconds kSpinFirst{20};
bool wait_for_value(const std::atomic<std::uint64_t>& flag, std::uint64_t value);

}  // namespace hpso::detail
