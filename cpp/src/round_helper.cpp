// The helper thread of round_helper.hpp.
#include "round_helper.hpp"

#include <array>
#include <cstdio>
#include <utility>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace hpso::detail {

namespace {

using Clock = std::chrono::steady_clock;

inline void cpu_relax() {
#if defined(__SSE2__)
    _mm_pause();
#endif
}

}  // namespace

RoundHelper::RoundHelper(std::function<void(std::uint64_t round)> work)
    : work_(std::move(work)), thread_([this] { loop(); }) {}

RoundHelper::~RoundHelper() {
    {
        const std::lock_guard<std::mutex> lock(mutex_);
        stop_.store(true, std::memory_order_seq_cst);
    }
    wake_.notify_one();
    thread_.join();
}

void RoundHelper::begin(std::uint64_t round) {
    round_.store(round, std::memory_order_seq_cst);
    // The helper raises sleeping_ and then reads round_ (both sequentially consistent), so
    // either it sees this round or this sees it asleep and wakes it.
    if (sleeping_.load(std::memory_order_seq_cst)) {
        const std::lock_guard<std::mutex> lock(mutex_);
        wake_.notify_one();
    }
}

void RoundHelper::loop() {
    std::uint64_t seen = 0;
    for (;;) {
        std::uint64_t round = round_.load(std::memory_order_acquire);
        if (round == seen) {
            const Clock::time_point until = Clock::now() + kSpin;
            for (int look = 1; round == seen && !stop_.load(std::memory_order_relaxed); ++look) {
                cpu_relax();
                round = round_.load(std::memory_order_acquire);
                if (look % 64 == 0 && Clock::now() >= until) break;
            }
        }
        if (round == seen) {
            std::unique_lock<std::mutex> lock(mutex_);
            sleeping_.store(true, std::memory_order_seq_cst);
            while ((round = round_.load(std::memory_order_seq_cst)) == seen &&
                   !stop_.load(std::memory_order_seq_cst)) {
                wake_.wait(lock);
            }
            sleeping_.store(false, std::memory_order_relaxed);
        }
        if (stop_.load(std::memory_order_acquire)) return;
        seen = round;
        work_(round);
    }
}

bool idle_core() {
    static const unsigned cores = std::thread::hardware_concurrency();
    if (cores < 2) return false;
#if defined(__linux__)
    // The fourth field of /proc/loadavg: runnable tasks (this thread among them) / all tasks,
    // at the moment of reading. One reading catches short kernel work as often as a busy
    // core, so the last kSamples readings, at least 10 ms apart, are kept and a core counts
    // as idle when any of them saw fewer runnable tasks than cores.
    constexpr int kSamples = 4;
    static std::atomic<std::int64_t> checked_at{-1};
    static std::array<std::atomic<int>, kSamples> runnable{};
    static std::atomic<unsigned> next{0};
    const std::int64_t now = Clock::now().time_since_epoch().count();
    const std::int64_t last = checked_at.load(std::memory_order_relaxed);
    constexpr auto kInterval = std::chrono::duration_cast<Clock::duration>(
        std::chrono::milliseconds(10));
    if (last < 0 || now - last >= kInterval.count()) {
        int running = 0;
        if (std::FILE* file = std::fopen("/proc/loadavg", "r")) {
            if (std::fscanf(file, "%*f %*f %*f %d", &running) != 1) running = 0;
            std::fclose(file);
        }
        if (last < 0) {
            for (auto& sample : runnable) sample.store(running, std::memory_order_relaxed);
        }
        runnable[next.fetch_add(1, std::memory_order_relaxed) % kSamples].store(
            running, std::memory_order_relaxed);
        checked_at.store(now, std::memory_order_relaxed);
    }
    for (const auto& sample : runnable) {
        const int running = sample.load(std::memory_order_relaxed);
        if (running <= 0 || static_cast<unsigned>(running) < cores) return true;
    }
    return false;
#else
    return true;
#endif
}

bool wait_for_value(const std::atomic<std::uint64_t>& flag, std::uint64_t value) {
    if (flag.load(std::memory_order_acquire) == value) return false;
    const Clock::time_point until = Clock::now() + kSpinFirst;
    bool yielded = false;
    for (int look = 1; flag.load(std::memory_order_acquire) != value; ++look) {
        if (look < 64 || (!yielded && Clock::now() < until)) {
            cpu_relax();
        } else {
            std::this_thread::yield();
            yielded = true;
        }
    }
    return yielded;
}

}  // namespace hpso::detail
