// The helper threads of round_helper.hpp and their pool.
#include "round_helper.hpp"

#include <array>
#include <condition_variable>
#include <cstdio>
#include <mutex>
#include <thread>
#include <utility>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif
#if defined(__unix__) || defined(__APPLE__)
#include <pthread.h>
#endif

namespace hpso::detail {

namespace {

using Clock = std::chrono::steady_clock;

inline void cpu_relax() {
#if defined(__SSE2__)
    _mm_pause();
#endif
}

std::atomic<std::int64_t> g_threads_started{0};

}  // namespace

// One thread's rounds are numbered on across its owners: an owner's round r is the thread's
// base + r, base being the thread's last round when the owner took it. The owner opens the
// thread (closed_ false) once work_ and base_ are set and closes it before giving it back;
// the thread enters a round's work only while open, raising inside_ first, and the owner
// waits for inside_ to fall after closing (both sequentially consistent: either the thread
// sees it closed or the owner sees it inside). So a late thread never runs an old round on
// its next owner's work: that round is at most the new base.
class RoundHelper::Thread {
   public:
    Thread() : thread_([this] { loop(); }) {
        g_threads_started.fetch_add(1, std::memory_order_relaxed);
    }
    ~Thread() {
        {
            const std::lock_guard<std::mutex> lock(mutex_);
            stop_.store(true, std::memory_order_seq_cst);
        }
        wake_.notify_one();
        thread_.join();
    }
    Thread(const Thread&) = delete;
    Thread& operator=(const Thread&) = delete;

    // Hands the thread to a new owner; returns its base.
    std::uint64_t open(const std::function<void(std::uint64_t)>* work) {
        const std::uint64_t base = round_.load(std::memory_order_relaxed);
        work_.store(work, std::memory_order_relaxed);
        base_.store(base, std::memory_order_relaxed);
        closed_.store(false, std::memory_order_seq_cst);
        return base;
    }

    // Returns once the thread is outside its owner's work for good.
    void close() {
        closed_.store(true, std::memory_order_seq_cst);
        while (inside_.load(std::memory_order_seq_cst)) std::this_thread::yield();
    }

    void begin(std::uint64_t round) {
        round_.store(round, std::memory_order_seq_cst);
        // The thread raises sleeping_ and then reads round_ (both sequentially consistent),
        // so either it sees this round or this sees it asleep and wakes it.
        if (sleeping_.load(std::memory_order_seq_cst)) {
            const std::lock_guard<std::mutex> lock(mutex_);
            wake_.notify_one();
        }
    }

   private:
    void loop() {
        std::uint64_t seen = 0;
        for (;;) {
            std::uint64_t round = round_.load(std::memory_order_acquire);
            if (round == seen) {
                const Clock::time_point until = Clock::now() + kSpin;
                for (int look = 1; round == seen && !stop_.load(std::memory_order_relaxed);
                     ++look) {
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
            inside_.store(true, std::memory_order_seq_cst);
            if (!closed_.load(std::memory_order_seq_cst)) {
                const std::uint64_t base = base_.load(std::memory_order_relaxed);
                if (round > base) (*work_.load(std::memory_order_relaxed))(round - base);
            }
            inside_.store(false, std::memory_order_seq_cst);
        }
    }

    alignas(64) std::atomic<std::uint64_t> round_{0};
    std::atomic<bool> sleeping_{false};
    std::atomic<bool> inside_{false};
    std::atomic<bool> closed_{true};
    std::atomic<bool> stop_{false};
    std::atomic<const std::function<void(std::uint64_t)>*> work_{nullptr};
    std::atomic<std::uint64_t> base_{0};
    std::mutex mutex_;
    std::condition_variable wake_;
    std::thread thread_;  // last: started once everything above exists
};

namespace {

// The parked threads. Never destroyed: a thread parked at exit ends with the process, and
// nothing that runs at static destruction can find the pool gone.
class Pool {
   public:
    static Pool& get() {
        static Pool* const pool = new Pool;
        return *pool;
    }

    RoundHelper::Thread* take() {
        {
            const std::lock_guard<std::mutex> lock(mutex_);
            if (!parked_.empty()) {
                RoundHelper::Thread* thread = parked_.back();
                parked_.pop_back();
                return thread;
            }
        }
        return new RoundHelper::Thread;
    }

    void give_back(RoundHelper::Thread* thread) {
        {
            const std::lock_guard<std::mutex> lock(mutex_);
            if (static_cast<int>(parked_.size()) < RoundHelper::kMostParked) {
                parked_.push_back(thread);
                return;
            }
        }
        delete thread;
    }

    int parked() {
        const std::lock_guard<std::mutex> lock(mutex_);
        return static_cast<int>(parked_.size());
    }

   private:
    Pool() {
        parked_.reserve(RoundHelper::kMostParked);
#if defined(__unix__) || defined(__APPLE__)
        // A fork() child has only the forking thread: its copies of the parked threads are
        // left alone (still reachable, never run) and its pool starts empty. The lock held
        // across fork() keeps the list whole.
        (void)pthread_atfork([] { get().mutex_.lock(); }, [] { get().mutex_.unlock(); },
                             [] {
                                 Pool& pool = get();
                                 pool.orphans_.insert(pool.orphans_.end(), pool.parked_.begin(),
                                                      pool.parked_.end());
                                 pool.parked_.clear();
                                 pool.mutex_.unlock();
                             });
#endif
    }

    std::mutex mutex_;
    std::vector<RoundHelper::Thread*> parked_;
    std::vector<RoundHelper::Thread*> orphans_;  // a fork() child's copies of its parent's
};

}  // namespace

RoundHelper::RoundHelper(std::function<void(std::uint64_t round)> work)
    : work_(std::move(work)), thread_(Pool::get().take()), base_(thread_->open(&work_)) {}

RoundHelper::~RoundHelper() {
    thread_->close();
    Pool::get().give_back(thread_);
}

void RoundHelper::begin(std::uint64_t round) { thread_->begin(base_ + round); }

std::int64_t helper_threads_started() {
    return g_threads_started.load(std::memory_order_relaxed);
}

int parked_helper_threads() { return Pool::get().parked(); }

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
