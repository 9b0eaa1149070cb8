// The PSO family's iteration (PSO-Native, PSO-PFN, H-PSO): eqs. 7 and 11, mixed with the
// field term by Swarm::apply (eqs. 10, 12-13).
#include "swarm.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <exception>
#include <system_error>

namespace hpso::detail {

namespace {

// What a PSO move reads besides the particle: its own best, the swarm's best, the field term
// (nothing without one) and the constants of eqs. 10-11.
struct PsoMove {
    const PsoParams& pso;
    const double* own_best;
    const double* swarm_best;
    const double* field;  // alpha_pot, D coordinates; nullptr: none
    VelocityMix mix;      // eq. 10
};

// Particle (x, v)'s move over D coordinates, phi1 and phi2 of coordinate k from the
// generator's kth draw (SplitMix64::high_uniform and low_uniform of it): alpha_pso of eq. 11,
// inertia v + c1 phi1 (l - x) + c2 phi2 (g - x); then eq. 10 (VelocityMix), X += V. All
// in one pass, two coordinates at a time where SSE2 is there, with the scalar loop's
// operations in its order (the same doubles). Returns whether X stayed inside [lower,
// upper] (the fast test of Encoding::confine).
bool pso_move(const PsoMove& m, SplitMix64 rng, double* x, double* v, const double* lower,
              const double* upper, int D) {
    const double* l = m.own_best;
    const double* g = m.swarm_best;
    const double* field = m.field;
    int k = 0;
    bool inside = true;
#if defined(__SSE2__)
    const __m128d inertia = _mm_set1_pd(m.pso.inertia);
    const __m128d cognitive = _mm_set1_pd(m.pso.cognitive);
    const __m128d social = _mm_set1_pd(m.pso.social);
    const __m128i exponent = _mm_set1_epi64x(0x4330000000000000LL);  // 2^52's bits
    const __m128i low_bits = _mm_set1_epi64x(0xFFFFFFFFLL);
    const __m128d two52 = _mm_set1_pd(0x1.0p52), scale = _mm_set1_pd(0x1.0p-32);
    auto uniform = [&](__m128i bits) {  // SplitMix64::from_32_bits
        return _mm_mul_pd(_mm_sub_pd(_mm_castsi128_pd(_mm_or_si128(bits, exponent)), two52), scale);
    };
    __m128d outside = _mm_setzero_pd();
    for (; k + 2 <= D; k += 2) {
        const auto z0 = static_cast<long long>(rng.next());
        const auto z1 = static_cast<long long>(rng.next());
        const __m128i z = _mm_set_epi64x(z1, z0);
        const __m128d phi1 = uniform(_mm_srli_epi64(z, 32));
        const __m128d phi2 = uniform(_mm_and_si128(z, low_bits));
        const __m128d xk = _mm_loadu_pd(x + k);
        const __m128d own = _mm_mul_pd(_mm_mul_pd(cognitive, phi1), _mm_sub_pd(_mm_loadu_pd(l + k), xk));
        const __m128d swarm = _mm_mul_pd(_mm_mul_pd(social, phi2), _mm_sub_pd(_mm_loadu_pd(g + k), xk));
        const __m128d alpha = _mm_add_pd(_mm_add_pd(_mm_mul_pd(inertia, _mm_loadu_pd(v + k)), own), swarm);
        const __m128d vk = m.mix(alpha, field, k);
        _mm_storeu_pd(v + k, vk);
        const __m128d moved = _mm_add_pd(xk, vk);
        _mm_storeu_pd(x + k, moved);
        outside = _mm_or_pd(outside, _mm_or_pd(_mm_cmpnge_pd(moved, _mm_loadu_pd(lower + k)),
                                               _mm_cmpnle_pd(moved, _mm_loadu_pd(upper + k))));
    }
    inside = _mm_movemask_pd(outside) == 0;
#endif
    for (; k < D; ++k) {
        const std::uint64_t z = rng.next();
        const double phi1 = SplitMix64::high_uniform(z);
        const double phi2 = SplitMix64::low_uniform(z);
        const double alpha = m.pso.inertia * v[k] + m.pso.cognitive * phi1 * (l[k] - x[k]) +
                             m.pso.social * phi2 * (g[k] - x[k]);
        v[k] = m.mix(alpha, field, k);
        x[k] += v[k];
        inside &= (x[k] >= lower[k]) & (x[k] <= upper[k]);
    }
    return inside;
}

}  // namespace

// Every particle's move reads only its own state, its own best and the swarm's best as it
// was before the step, and its score only its own path and bound: so particles move and are
// scored one after the other (or on two threads), while take() sees the scores in particle
// order and the swarm's best coordinates change once all moves are made. Particle i's draws
// are the generator's D i + 1st to D (i + 1)th of the step (SplitMix64 adds a constant per
// draw), the same stream as drawing them all in turn.
void Swarm::step_pso(double w_field) {
    const VectorField* net = w_field > 0.0 ? &ctx_.field().net : nullptr;
    if (use_helper(/*step=*/true)) {
        step_pso_shared(w_field, net);
        return;
    }
    const std::uint64_t rng_state = rng_.state;
    int raised = -1;  // the last particle that raised the swarm's best
    Score s;
    // The field's vectors at the next particle's vertices are located (and asked of the
    // cache) while the current one moves.
    Lane& lane = lanes_[0];
    if (net) locate_field(0, *net, field_offsets(lane, 0));
    for (int i = 0; i < M_; ++i) {
        if (net && i + 1 < M_) locate_field(i + 1, *net, field_offsets(lane, i + 1));
        move_pso(i, w_field, net, rng_state, lane, s, /*located=*/true);
        if (take(i, s)) raised = i;
    }
    rng_.state = rng_state + SplitMix64::kIncrement * static_cast<std::uint64_t>(M_) *
                                 static_cast<std::uint64_t>(D_);
    if (raised >= 0) std::copy(x(raised), x(raised) + D_, swarm_best_.begin());
}

// Whether this round runs on two threads, starting the helper the first time (no thread:
// one). Automatic: while no other plan runs in the process, after serial_steps_first_ steps,
// when a core is idle then, and until the helper has kept the calling thread waiting
// kMostLongWaits times. An attempt's initial scores follow the same rule as the step after
// them, so without a stall limit the helper starts with the first attempt's scores.
bool Swarm::use_helper(bool step) {
    if (swarm_threads_ == 1 || (swarm_threads_ == 0 && running_plans() > 1)) return false;
    // Automatic: with a stall limit, the steps that the limit lets a swarm stop within run on
    // one thread, since starting the helper costs more than it saves in a swarm that stops
    // then (a seeded swarm whose seed is already collision free).
    if (swarm_threads_ == 0 && serial_steps_ < serial_steps_first_) {
        if (step) ++serial_steps_;
        return false;
    }
    if (!helper_tried_) {
        helper_tried_ = true;
        if (swarm_threads_ == 0 && !idle_core()) {
            swarm_threads_ = 1;
            return false;
        }
        slots_ = std::make_unique<Slot[]>(static_cast<std::size_t>(M_));
        try {
            helper_ = std::make_unique<RoundHelper>([this](std::uint64_t round) { help(round); });
        } catch (const std::system_error&) {
            helper_.reset();  // the calling thread does it all
        }
    }
    return helper_ != nullptr;
}

void Swarm::step_pso_shared(double w_field, const VectorField* net) {
    const int raised = share_round(Round{w_field, net, rng_.state, /*initial=*/false});
    rng_.state += SplitMix64::kIncrement * static_cast<std::uint64_t>(M_) *
                  static_cast<std::uint64_t>(D_);
    if (raised >= 0) std::copy(x(raised), x(raised) + D_, swarm_best_.begin());
}

int Swarm::share_round(const Round& work) {
    const std::uint64_t round = ++rounds_;
    round_ = work;
    helper_->begin(round);
    (void)share(round, 0, caller_half(), caller_half(), M_, lanes_[0]);
    // The helper has claimed the rest: each is taken once it is done, in particle order
    // (the helper's half in the order it moves them, so the takes overlap its moves).
    int raised = -1;
    for (int i = 0; i < M_; ++i) {
        Slot& slot = slots_[static_cast<std::size_t>(i)];
        // Automatic: a helper that keeps the calling thread waiting (descheduled while it
        // holds a particle: the cores are busy after all) is left alone for the rest of the
        // plan.
        if (wait_for_value(slot.done, round) && swarm_threads_ == 0 &&
            ++long_waits_ >= kMostLongWaits) {
            swarm_threads_ = 1;
        }
        if (slot.error) std::rethrow_exception(slot.error);
        if (take(i, slot.score)) raised = i;
    }
    return raised;
}

bool Swarm::claim(int i, std::uint64_t round) {
    std::uint64_t unclaimed = round - 1;
    return slots_[static_cast<std::size_t>(i)].claimed.compare_exchange_strong(
        unclaimed, round, std::memory_order_acquire, std::memory_order_relaxed);
}

void Swarm::move_claimed(int i, std::uint64_t round, Lane& lane) {
    Slot& slot = slots_[static_cast<std::size_t>(i)];
    try {
        if (round_.initial) {
            ++lane.initial_scores;
            score(i, lane.workspace, slot.score);
        } else {
            ++lane.moves;
            move_pso(i, round_.w_field, round_.net, round_.rng_state, lane, slot.score);
        }
    } catch (...) {  // rethrown by the calling thread when it takes particle i
        slot.error = std::current_exception();
    }
    slot.done.store(round, std::memory_order_release);
}

namespace {
// On a cache line of its own: helpers add to it every round, and a line shared with what the
// calling thread reads every step (the running-plan count) would cross cores each round.
struct alignas(64) HelperWork {
    std::atomic<std::int64_t> moves{0}, initial_scores{0};
} g_helper_work;
}  // namespace

std::int64_t helper_moves() { return g_helper_work.moves.load(std::memory_order_relaxed); }
std::int64_t helper_initial_scores() {
    return g_helper_work.initial_scores.load(std::memory_order_relaxed);
}

// A thread's share of a round: its own half [begin, end) upwards, then the other half's
// particles [other_begin, other_end) downwards from its end, each run while the claims
// succeed. The other thread does the same with the halves swapped, so the first particle a
// thread fails to claim in a run shows that the rest of that run is claimed too. Returns
// how many particles it moved.
int Swarm::share(std::uint64_t round, int begin, int end, int other_begin, int other_end,
                 Lane& lane) {
    int moved = 0;
    for (int i = begin; i < end && claim(i, round); ++i, ++moved) move_claimed(i, round, lane);
    for (int i = other_end - 1; i >= other_begin && claim(i, round); --i, ++moved) {
        move_claimed(i, round, lane);
    }
    return moved;
}

void Swarm::help(std::uint64_t round) {
    Lane& lane = lanes_[1];
    const std::int64_t moves = lane.moves, initial_scores = lane.initial_scores;
    if (share(round, caller_half(), M_, 0, caller_half(), lane) == 0) return;
    if (lane.moves > moves) {
        g_helper_work.moves.fetch_add(lane.moves - moves, std::memory_order_relaxed);
    }
    if (lane.initial_scores > initial_scores) {
        g_helper_work.initial_scores.fetch_add(lane.initial_scores - initial_scores,
                                               std::memory_order_relaxed);
    }
}

void Swarm::move_pso(int i, double w_field, const VectorField* net, std::uint64_t rng_state,
                     Lane& lane, Score& out, bool located) {
    // Unless `located`, the field's vectors at the particle's vertices are located here (and
    // asked of the cache) before the draws, which do not need them.
    if (net && !located) locate_field(i, *net, field_offsets(lane, i));
    // phi1 and phi2 of each coordinate from one draw, 32 bits each (plenty for eq. 7).
    SplitMix64 rng;
    rng.state = rng_state + SplitMix64::kIncrement * static_cast<std::uint64_t>(i) *
                                static_cast<std::uint64_t>(D_);
    const PsoMove move{cfg_.pso, local_best(i), swarm_best_.data(), field_of(i, w_field, lane, net),
                       VelocityMix(w_field, cfg_.velocity_limit)};
    if (!pso_move(move, rng, x(i), v(i), enc_.lower_bounds(), enc_.upper_bounds(), D_)) {
        enc_.confine_outside(x(i), v(i));
    }
    score(i, lane.workspace, out);
}

}  // namespace hpso::detail
