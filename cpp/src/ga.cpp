// GA-Native's generation: a real-coded GA with tournament selection, one-point crossover
// between vertices, Gaussian mutation and elitism (the paper gives only the two rates).
#include "swarm.hpp"

#include <algorithm>
#include <cmath>

namespace hpso::detail {

int Swarm::tournament() {
    int winner = static_cast<int>(rng_.next() % static_cast<std::uint64_t>(M_));
    for (int r = 1; r < cfg_.ga.tournament; ++r) {
        const int rival = static_cast<int>(rng_.next() % static_cast<std::uint64_t>(M_));
        if (fit(rival).fitness > fit(winner).fitness) winner = rival;
    }
    return winner;
}

// One generation: elites survive unchanged; the rest are children of tournament winners,
// crossed over (one cut between vertices, tails swapped) with probability crossover_rate
// and mutated per coordinate with probability mutation_rate.
void Swarm::step_ga() {
    const GaParams& ga = cfg_.ga;
    sort_order_descending([&](int i) { return fit(i).fitness; });
    for (int e = 0; e < ga.elites; ++e) {
        const int i = order_[static_cast<std::size_t>(e)];
        std::copy(x(i), x(i) + D_, next_.data() + static_cast<std::ptrdiff_t>(e) * D_);
        elite_fit_[static_cast<std::size_t>(e)] = fit(i);
        std::copy(path(i), path(i) + 2 * N_,
                  elite_paths_.data() + static_cast<std::ptrdiff_t>(e) * 2 * N_);
    }
    // Cut points sit between vertices: after coordinate 0, after each (x, y) pair.
    const int genes = N_;
    for (int c = ga.elites; c < M_; c += 2) {
        double* child_a = next_.data() + static_cast<std::ptrdiff_t>(c) * D_;
        double* child_b = c + 1 < M_ ? child_a + D_ : scratch_.data();
        const double* pa = x(tournament());
        const double* pb = x(tournament());
        std::copy(pa, pa + D_, child_a);
        std::copy(pb, pb + D_, child_b);
        if (genes > 1 && rng_.uniform() < ga.crossover_rate) {
            const int cut_gene = 1 + static_cast<int>(rng_.next() % static_cast<std::uint64_t>(genes - 1));
            const int cut = 2 * cut_gene - 1;  // first coordinate of vertex cut_gene
            for (int k = cut; k < D_; ++k) std::swap(child_a[k], child_b[k]);
        }
        for (double* child : {child_a, child_b}) {
            for (int k = 0; k < D_; ++k) {
                if (rng_.uniform() < ga.mutation_rate) child[k] += ga.mutation_scale * gaussian(rng_);
            }
            enc_.confine(child, nullptr);
        }
    }
    std::swap(x_, next_);
    for (int e = 0; e < ga.elites; ++e) {  // known fitness: not evaluated again
        fit(e) = elite_fit_[static_cast<std::size_t>(e)];
        std::copy(elite_paths_.data() + static_cast<std::ptrdiff_t>(e) * 2 * N_,
                  elite_paths_.data() + static_cast<std::ptrdiff_t>(e + 1) * 2 * N_, path(e));
    }
    for (int i = ga.elites; i < M_; ++i) evaluate(i);
}

}  // namespace hpso::detail
