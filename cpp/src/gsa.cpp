// The GSA family's iteration (GSA-Native, GSA-PFN, H-GSA): the gravitational search of
// Rashedi, Nezamabadi-pour and Saryazdi (2009), mixed with the field term by Swarm::apply
// (eq. 14).
#include "swarm.hpp"

#include <algorithm>
#include <cmath>

namespace hpso::detail {

// GSA: each agent is pulled by the K heaviest (fittest) agents with G(t) = G0 e^(-alpha t/E);
// v = rand v + a (Rashedi et al. 2009). Updates use the positions before the step.
void Swarm::step_gsa(double w_field, int t) {
    const GsaParams& gsa = cfg_.gsa;
    double best = fit(0).fitness, worst = best;
    for (int i = 1; i < M_; ++i) {
        best = std::max(best, fit(i).fitness);
        worst = std::min(worst, fit(i).fitness);
    }
    double total = 0.0;
    for (int i = 0; i < M_; ++i) {
        const double m = best > worst ? (fit(i).fitness - worst) / (best - worst) : 1.0;
        mass_[static_cast<std::size_t>(i)] = m;
        total += m;
    }
    for (double& m : mass_) m = total > 0.0 ? m / total : 1.0 / M_;
    const double progress = cfg_.iterations > 0 ? static_cast<double>(t) / cfg_.iterations : 1.0;
    const double g = gsa.g0 * std::exp(-gsa.alpha * progress);
    const int final_k = gsa.final_attractors;
    const int k_best = std::clamp(
        static_cast<int>(std::lround(final_k + (1.0 - progress) * (M_ - final_k))), final_k, M_);
    sort_order_descending([&](int i) { return mass_[static_cast<std::size_t>(i)]; });
    std::copy(x_.begin(), x_.end(), next_.begin());  // positions before the step
    std::vector<double>& before = next_;
    for (int i = 0; i < M_; ++i) {
        const double* xi = before.data() + static_cast<std::ptrdiff_t>(i) * D_;
        double* a = scratch_.data();
        std::fill(a, a + D_, 0.0);
        for (int r = 0; r < k_best; ++r) {
            const int j = order_[static_cast<std::size_t>(r)];
            if (j == i) continue;
            const double* xj = before.data() + static_cast<std::ptrdiff_t>(j) * D_;
            double dist2 = 0.0;
            for (int k = 0; k < D_; ++k) dist2 += (xj[k] - xi[k]) * (xj[k] - xi[k]);
            const double pull = rng_.uniform() * g * mass_[static_cast<std::size_t>(j)] /
                                (std::sqrt(dist2) + gsa.epsilon);
            for (int k = 0; k < D_; ++k) a[k] += pull * (xj[k] - xi[k]);
        }
        const double* vi = v(i);
        for (int k = 0; k < D_; ++k) a[k] += rng_.uniform() * vi[k];  // alpha_gsa
        apply(i, a, w_field, lanes_[0]);
    }
    for (int i = 0; i < M_; ++i) evaluate(i);
}

}  // namespace hpso::detail
