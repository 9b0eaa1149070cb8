// The PSO family's iteration (PSO-Native, PSO-PFN, H-PSO): eqs. 7 and 11, mixed with the
// field term by Swarm::apply (eqs. 10, 12-13).
#include "swarm.hpp"

#include <algorithm>
#include <cmath>

namespace hpso::detail {

void Swarm::step_pso(double w_field) {
    const PsoParams& pso = cfg_.pso;
    for (int i = 0; i < M_; ++i) {
        double* xi = x(i);
        const double* vi = v(i);
        const double* li = local_best(i);
        double* a = next_.data();  // alpha_pso, eq. 11
        for (int k = 0; k < D_; ++k) {
            double phi1 = 0.0, phi2 = 0.0;  // 32 bits each are plenty for eq. 7
            rng_.uniform_pair(phi1, phi2);
            a[k] = pso.inertia * vi[k] + pso.cognitive * phi1 * (li[k] - xi[k]) +
                   pso.social * phi2 * (swarm_best_[static_cast<std::size_t>(k)] - xi[k]);
        }
        apply(i, a, w_field);
    }
    for (int i = 0; i < M_; ++i) evaluate(i);
}

}  // namespace hpso::detail
