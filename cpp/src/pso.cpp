// The PSO family's iteration (PSO-Native, PSO-PFN, H-PSO): eqs. 7 and 11, mixed with the
// field term by Swarm::apply (eqs. 10, 12-13).
#include "swarm.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace hpso::detail {

void Swarm::step_pso(double w_field) {
    const PsoParams& pso = cfg_.pso;
    // The field's vectors at the next particle's vertices are located (and asked of the
    // cache) while the current one moves.
    const VectorField* net = w_field > 0.0 ? &ctx_.field().net : nullptr;
    if (net) locate_field(0, *net, field_offsets(0));
    for (int i = 0; i < M_; ++i) {
        if (net && i + 1 < M_) locate_field(i + 1, *net, field_offsets(i + 1));
        const double* xi = x(i);
        const double* vi = v(i);
        const double* li = local_best(i);
        // phi1 and phi2 of each coordinate from one draw, 32 bits each (plenty for eq. 7);
        // the draws first, so that the arithmetic of the move runs on whole vectors.
        std::uint64_t* draws = draws_.data();
        for (int k = 0; k < D_; ++k) draws[k] = rng_.next();
        const double* g = swarm_best_.data();
        const auto alpha_pso = [&](int k) {  // eq. 11
            const double phi1 = SplitMix64::high_uniform(draws[k]);
            const double phi2 = SplitMix64::low_uniform(draws[k]);
            return pso.inertia * vi[k] + pso.cognitive * phi1 * (li[k] - xi[k]) +
                   pso.social * phi2 * (g[k] - xi[k]);
        };
        move(i, alpha_pso, w_field, net ? field_offsets(i) : nullptr);
    }
    for (int i = 0; i < M_; ++i) evaluate(i);
}

}  // namespace hpso::detail
