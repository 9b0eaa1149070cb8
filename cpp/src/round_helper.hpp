// Internal: a second thread that joins in rounds of work the calling thread starts (the PSO
// step's particles, pso.cpp).
//
// The calling thread numbers its rounds 1, 2, ... and starts each with begin(). The helper
// calls work(round) for every round it sees; the work claims its share of the round itself,
// so a helper that is late (descheduled, or still asleep) simply finds nothing left and the
// calling thread never waits for it to start. Between rounds the helper spins for a bounded
// time (kSpin), since the next round usually follows within microseconds, then sleeps on a
// condition variable until begin() or the end. The destructor stops and joins it.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <mutex>
#include <thread>

namespace hpso::detail {

class RoundHelper {
   public:
    //! How long the helper spins for the next round before it sleeps.
    static constexpr std::chrono::microseconds kSpin{50};

    //! Starts the thread, which runs `work` (which must not throw) for every round it sees.
    //! Throws std::system_error when no thread can be started.
    explicit RoundHelper(std::function<void(std::uint64_t round)> work);
    ~RoundHelper();
    RoundHelper(const RoundHelper&) = delete;
    RoundHelper& operator=(const RoundHelper&) = delete;

    //! Starts round `round` (one more than the last). Everything the calling thread wrote
    //! before is visible to the helper's work on it.
    void begin(std::uint64_t round);

   private:
    void loop();

    std::function<void(std::uint64_t)> work_;
    alignas(64) std::atomic<std::uint64_t> round_{0};
    std::atomic<bool> sleeping_{false};
    std::atomic<bool> stop_{false};
    std::mutex mutex_;
    std::condition_variable wake_;
    std::thread thread_;  // last: started once everything above exists
};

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
