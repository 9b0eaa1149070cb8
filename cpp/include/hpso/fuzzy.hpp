//! \file fuzzy.hpp
//! Behaviour identification (paper section 3.2, eq. 9) and the fuzzy logic controller
//! (section 3.3, Table 1) that turns the swarm's spread into the weight W_field of the
//! potential field term (eq. 10 uses W_pso = 1 - W_field).
//!
//! Both inputs are normalised so that one set of breakpoints suits any map and path size:
//! sigma_ratio = sigma(t) / sigma(0) and sigma_dot_ratio = (sigma(t) - sigma(t-1)) / sigma(t-1)
//! (see PAPER_NOTES.md). Each input has three terms that form a partition of unity (left
//! shoulder, triangle, right shoulder), rules fire with the min of their two memberships and
//! the output is the weighted average of singleton outputs. Everything here is pure: no state
//! is kept between calls.
#pragma once

#include <array>

#include "hpso/types.hpp"

namespace hpso {

//! Output singletons and membership breakpoints of the fuzzy controller. The paper's
//! membership figures (Figs. 10-12) carry no numbers, so all breakpoints are our choice.
struct FuzzyConfig {
    //! w_B, the "big" output singleton, Table 4 (0.6 ... 1.0; the results recommend 1.0).
    //! Must lie in [0.5, 1] so that w_S <= w_M <= w_B.
    double w_big = 1.0;

    // not in paper (Fig. 10 has no numbers): sigma_ratio starts at 1 for the initial random
    // swarm and shrinks as it converges. Below 0.1 (a tenth of the initial spread) the swarm
    // has converged and is fully "small"; from 0.7 up it still explores the whole field and
    // is fully "big"; 0.4, midway, is where "medium" peaks. S + M + B = 1 everywhere.
    double sigma_small = 0.1;   //!< S is 1 at and below this; M starts rising here
    double sigma_medium = 0.4;  //!< M peaks (is 1) here; S and B are 0
    double sigma_big = 0.7;     //!< B is 1 at and above this; M reaches 0 here

    // not in paper (Fig. 11 has no numbers): sigma_dot_ratio is the relative change of the
    // spread per iteration. A swarm that halves its spread in one iteration is fully
    // contracting (N), one that grows it by half fully expanding (P); a steady spread is Z.
    // N + Z + P = 1. A converged swarm's spread jitters by a sizeable fraction per
    // iteration, so narrower terms would make W_field flip between its extremes from one
    // iteration to the next; terms this wide let it follow the swarm's trend (tools/ablate.py
    // compares widths; BENCHMARKS.md has its figures).
    double sigma_dot_negative = -0.5;  //!< N is 1 at and below this
    double sigma_dot_zero = 0.0;       //!< Z peaks here
    double sigma_dot_positive = 0.5;   //!< P is 1 at and above this

    //! w_S, the "small" output singleton: 1 - w_B, Table 4.
    [[nodiscard]] double w_small() const { return 1.0 - w_big; }
    //! w_M, the "medium" output singleton, 0.5, Table 4: neither method dominates.
    static constexpr double w_medium = 0.5;

    //! Throws InvalidArgument naming the bad field: breakpoints must be finite and strictly
    //! increasing within each input, w_big finite and in [0.5, 1].
    void validate() const;
};

//! Membership degrees of the two inputs, each summing to 1.
struct FuzzyMemberships {
    std::array<double, 3> sigma{};      //!< S, M, B
    std::array<double, 3> sigma_dot{};  //!< N, Z, P
};

//! The two normalised controller inputs.
struct FuzzyInputs {
    double sigma_ratio = 0.0;      //!< sigma(t) / sigma(0)
    double sigma_dot_ratio = 0.0;  //!< sigma_dot(t) / sigma(t-1), sigma_dot of eq. 9
};

//! Membership degrees of both inputs. Values outside the breakpoints saturate (a ratio above
//! sigma_big is fully B). Throws InvalidArgument on non-finite inputs or an invalid config.
[[nodiscard]] FuzzyMemberships fuzzy_memberships(double sigma_ratio, double sigma_dot_ratio,
                                                 const FuzzyConfig& config = {});

//! W_field from Table 1 (rows sigma S, M, B; columns sigma_dot N, Z, P): min inference and
//! weighted-average defuzzification of the singletons w_S, w_M, w_B. The result lies in
//! [w_S, w_B]. Throws InvalidArgument on non-finite inputs or an invalid config.
[[nodiscard]] double fuzzy_w_field(double sigma_ratio, double sigma_dot_ratio,
                                   const FuzzyConfig& config = {});

//! fuzzy_w_field for a config already validated (as a plan's is, once, before its first
//! iteration): the same result, without the config's checks on every call. Non-finite
//! inputs still throw as in fuzzy_w_field.
[[nodiscard]] double fuzzy_w_field_validated(double sigma_ratio, double sigma_dot_ratio,
                                             const FuzzyConfig& config);

//! sigma(t) of section 3.2: the sum over coordinates of the population standard deviation
//! across particles. `positions` is row-major, `particles` rows by `coordinates` columns
//! (one row per particle: all its turning points' coordinates). Throws InvalidArgument when
//! particles < 1, coordinates < 0, positions is null (with coordinates > 0) or holds a
//! non-finite value.
[[nodiscard]] double swarm_spread(const double* positions, int particles, int coordinates);

//! The controller inputs from the spreads at t, t-1 and 0. sigma_ratio is 0 when sigma0 is 0
//! (the swarm started collapsed) and sigma_dot_ratio is 0 when sigma_prev is 0 (no relative
//! change is defined). Throws InvalidArgument unless all three are finite and >= 0.
[[nodiscard]] FuzzyInputs behaviour_inputs(double sigma, double sigma_prev, double sigma0);

}  // namespace hpso
