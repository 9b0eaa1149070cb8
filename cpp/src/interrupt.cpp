// Interruption points and their scopes (interrupt.hpp).
#include "hpso/interrupt.hpp"

#include <utility>

namespace hpso {

namespace detail {

using Clock = std::chrono::steady_clock;

struct InterruptState {
    InterruptPoll poll;                  // the caller's; empty on a worker
    Clock::duration interval{};
    Clock::time_point next{};
    const std::atomic<bool>* watch = nullptr;  // a worker's: its relay's stop flag
    bool stopped = false;                // the poll said stop once: every later point throws

    // Whether to stop, polling when the interval has passed; never throws Interrupted.
    bool requested(const PlanProgress* progress) {
        if (watch != nullptr) return watch->load(std::memory_order_relaxed);
        if (stopped) return true;
        const Clock::time_point now = Clock::now();
        if (now < next) return false;
        next = now + interval;
        stopped = poll && poll(progress);
        return stopped;
    }
};

void poll_interrupt(InterruptState& state, const PlanProgress* progress) {
    if (state.requested(progress)) throw Interrupted();
}

}  // namespace detail

InterruptScope::InterruptScope(InterruptPoll poll, double interval_ms)
    : state_(new detail::InterruptState), outer_(detail::current_interrupt_state()) {
    state_->poll = std::move(poll);
    state_->interval = std::chrono::duration_cast<detail::Clock::duration>(
        std::chrono::duration<double, std::milli>(interval_ms > 0.0 ? interval_ms : 0.0));
    detail::current_interrupt_state() = state_;
}

InterruptScope::~InterruptScope() {
    detail::current_interrupt_state() = outer_;
    delete state_;
}

InterruptRelay::InterruptRelay() : caller_(detail::current_interrupt_state()) {}

InterruptRelay::WorkerScope::WorkerScope(InterruptRelay& relay)
    : relay_(relay), state_(new detail::InterruptState),
      outer_(detail::current_interrupt_state()) {
    state_->watch = &relay.stop_;
    detail::current_interrupt_state() = state_;
}

InterruptRelay::WorkerScope::~WorkerScope() {
    detail::current_interrupt_state() = outer_;
    delete state_;
    {
        const std::lock_guard<std::mutex> lock(relay_.mutex_);
        relay_.running_.fetch_sub(1);
    }
    relay_.finished_.notify_all();
}

void InterruptRelay::join(std::vector<std::thread>& pool) {
    bool asked = false;
    if (caller_ != nullptr && !pool.empty()) {
        // Workers count down as they end, possibly before this count up: the sum is what
        // still runs.
        std::unique_lock<std::mutex> lock(mutex_);
        running_.fetch_add(static_cast<long>(pool.size()));
        const auto wait = caller_->interval > detail::Clock::duration::zero()
                              ? caller_->interval
                              : detail::Clock::duration(std::chrono::milliseconds(1));
        while (running_.load() > 0) {
            finished_.wait_for(lock, wait);
            if (asked || stopped()) continue;
            lock.unlock();
            asked = caller_->requested(nullptr);
            lock.lock();
            if (asked) stop();
        }
    }
    for (std::thread& thread : pool) thread.join();
    if (asked) throw Interrupted();
}

}  // namespace hpso
