//! \file describe.hpp
//! The fields of every config and result struct, listed once by name, and `to_string` for
//! each of those structs.
//!
//! `Describe<T>` holds T's Python-facing name and a tuple of its members (name, member
//! pointer, one-line description). That one list drives to_string and equals here, and in
//! the bindings the attributes, the keyword constructor (its defaults read from a
//! default-constructed T), to_dict / from_dict, equality, pickling and copying
//! (cpp/bindings/reflect.hpp). A member added to a struct must be added to its list too;
//! tests/test_configs.py compares the lists with the headers' declarations.
//!
//! to_string writes a value the way Python writes the same value: `PsoParams(inertia=0.4,
//! cognitive=2.0, social=2.0)`, with doubles in their shortest round-trip form, booleans as
//! True / False and enums as `RepulsionForm.BOUNDARY`.
#pragma once

#include <algorithm>
#include <cstdint>
#include <string>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "hpso/corridor.hpp"
#include "hpso/field_spec.hpp"
#include "hpso/fitness.hpp"
#include "hpso/fuzzy.hpp"
#include "hpso/map.hpp"
#include "hpso/optimal.hpp"
#include "hpso/planner.hpp"
#include "hpso/potential_field.hpp"
#include "hpso/problem.hpp"
#include "hpso/refine.hpp"
#include "hpso/segmentation.hpp"

namespace hpso {

//! One member of a described struct.
template <class T, class M>
struct Member {
    using Owner = T;
    using Type = M;
    const char* name;
    M T::*pointer;
    const char* doc;
};

//! Specialised for each described struct: `name` and `members()`.
template <class T>
struct Describe;

//! Whether T has a Describe specialisation.
template <class T, class = void>
struct is_described : std::false_type {};
template <class T>
struct is_described<T, std::void_t<decltype(Describe<T>::members())>> : std::true_type {};
template <class T>
inline constexpr bool is_described_v = is_described<T>::value;

//! Specialised for each enum a described struct holds: `name` and `values`, pairs of the
//! enumerator and its lower-case label (the label to_dict writes; its upper-case form is
//! the Python enum member's name).
template <class E>
struct EnumLabels;

}  // namespace hpso

//! Member(Type, field, "doc"): the entry of `field` in Describe<Type>::members().
#define HPSO_MEMBER(type, field, doc) \
    ::hpso::Member<type, decltype(type::field)> { #field, &type::field, doc }

namespace hpso {

template <>
struct EnumLabels<RepulsionForm> {
    static constexpr const char* name = "RepulsionForm";
    static constexpr std::pair<RepulsionForm, const char*> values[] = {
        {RepulsionForm::Centroid, "centroid"},
        {RepulsionForm::Boundary, "boundary"},
    };
};

template <>
struct EnumLabels<ObstacleClass> {
    static constexpr const char* name = "ObstacleClass";
    static constexpr std::pair<ObstacleClass, const char*> values[] = {
        {ObstacleClass::None, "none"},
        {ObstacleClass::Wall, "wall"},
        {ObstacleClass::Gate, "gate"},
        {ObstacleClass::Hole, "hole"},
    };
};

// ---- configs -----------------------------------------------------------------------------

template <>
struct Describe<HsvRange> {
    static constexpr const char* name = "HsvRange";
    static constexpr auto members() {
        return std::make_tuple(HPSO_MEMBER(HsvRange, h_lo, "hue, 0-179"),
                               HPSO_MEMBER(HsvRange, h_hi, "hue, 0-179"),
                               HPSO_MEMBER(HsvRange, s_lo, "saturation, 0-255"),
                               HPSO_MEMBER(HsvRange, s_hi, "saturation, 0-255"),
                               HPSO_MEMBER(HsvRange, v_lo, "value, 0-255"),
                               HPSO_MEMBER(HsvRange, v_hi, "value, 0-255"));
    }
};

template <>
struct Describe<ColourClass> {
    static constexpr const char* name = "ColourClass";
    static constexpr auto members() {
        return std::make_tuple(HPSO_MEMBER(ColourClass, id, "the obstacle class"),
                               HPSO_MEMBER(ColourClass, ranges, "HSV boxes, any one selects"));
    }
};

template <>
struct Describe<SegmentationConfig> {
    static constexpr const char* name = "SegmentationConfig";
    static constexpr auto members() {
        using C = SegmentationConfig;
        return std::make_tuple(
            HPSO_MEMBER(C, classes, "colour classes, checked in order"),
            HPSO_MEMBER(C, open_radius, "opening radius, pixels, 0-100; 0: none"),
            HPSO_MEMBER(C, close_radius, "closing radius, pixels, 0-100; 0: none"),
            HPSO_MEMBER(C, min_area, "smaller components are dropped, pixels; 0 keeps all"));
    }
};

template <>
struct Describe<PsoParams> {
    static constexpr const char* name = "PsoParams";
    static constexpr auto members() {
        return std::make_tuple(HPSO_MEMBER(PsoParams, inertia, "w"),
                               HPSO_MEMBER(PsoParams, cognitive, "c1"),
                               HPSO_MEMBER(PsoParams, social, "c2"));
    }
};

template <>
struct Describe<GsaParams> {
    static constexpr const char* name = "GsaParams";
    static constexpr auto members() {
        return std::make_tuple(
            HPSO_MEMBER(GsaParams, g0, "G0 (Table 2)"),
            HPSO_MEMBER(GsaParams, alpha, "the attenuation alpha (Table 2)"),
            HPSO_MEMBER(GsaParams, final_attractors,
                        "the K heaviest agents attract, K falling from M to this"),
            HPSO_MEMBER(GsaParams, epsilon, "keeps the force finite when agents coincide"));
    }
};

template <>
struct Describe<GaParams> {
    static constexpr const char* name = "GaParams";
    static constexpr auto members() {
        return std::make_tuple(
            HPSO_MEMBER(GaParams, mutation_rate, "per coordinate (Table 2)"),
            HPSO_MEMBER(GaParams, crossover_rate, "per pair of parents (Table 2)"),
            HPSO_MEMBER(GaParams, mutation_scale, "standard deviation of a mutation, pixels"),
            HPSO_MEMBER(GaParams, tournament, "parents win a tournament of this many"),
            HPSO_MEMBER(GaParams, elites, "best paths copied unchanged each generation"));
    }
};

template <>
struct Describe<FuzzyConfig> {
    static constexpr const char* name = "FuzzyConfig";
    static constexpr auto members() {
        return std::make_tuple(
            HPSO_MEMBER(FuzzyConfig, w_big, "w_B in [0.5, 1] (Table 4; 1.0 recommended)"),
            HPSO_MEMBER(FuzzyConfig, sigma_small, "sigma ratio where S ends being 1"),
            HPSO_MEMBER(FuzzyConfig, sigma_medium, "sigma ratio where M peaks"),
            HPSO_MEMBER(FuzzyConfig, sigma_big, "sigma ratio where B becomes 1"),
            HPSO_MEMBER(FuzzyConfig, sigma_dot_negative, "sigma_dot ratio where N ends being 1"),
            HPSO_MEMBER(FuzzyConfig, sigma_dot_zero, "sigma_dot ratio where Z peaks"),
            HPSO_MEMBER(FuzzyConfig, sigma_dot_positive, "sigma_dot ratio where P becomes 1"));
    }
};

template <>
struct Describe<RefineConfig> {
    static constexpr const char* name = "RefineConfig";
    static constexpr auto members() {
        return std::make_tuple(
            HPSO_MEMBER(RefineConfig, sample_spacing, "pixels between string pulling's samples"),
            HPSO_MEMBER(RefineConfig, max_rounds, "rounds of vertex pulling and corner splitting"),
            HPSO_MEMBER(RefineConfig, bisection_steps, "halvings of a blocked move"),
            HPSO_MEMBER(RefineConfig, max_vertices, "corner splitting stops at this many"),
            HPSO_MEMBER(RefineConfig, split_angle, "radians; sharper turning points are split"),
            HPSO_MEMBER(RefineConfig, min_gain, "pixels; a round gaining less ends it"));
    }
};

template <>
struct Describe<CorridorConfig> {
    static constexpr const char* name = "CorridorConfig";
    static constexpr auto members() {
        return std::make_tuple(
            HPSO_MEMBER(CorridorConfig, cell,
                        "cell side, pixels; 0: a third of the safety radius (auto_cell)"),
            HPSO_MEMBER(CorridorConfig, max_expansions, "0: no limit"),
            HPSO_MEMBER(CorridorConfig, offset, "grid shift, pixels, in [0, cell)"));
    }
};

template <>
struct Describe<PotentialFieldConfig> {
    static constexpr const char* name = "PotentialFieldConfig";
    static constexpr auto members() {
        return std::make_tuple(
            HPSO_MEMBER(PotentialFieldConfig, k_region, "K_Region, px^2 (Table 4)"),
            HPSO_MEMBER(PotentialFieldConfig, tau, "safety distance tau, px (Table 4)"),
            HPSO_MEMBER(PotentialFieldConfig, k_decay, "K_Decay (eq. 5)"),
            HPSO_MEMBER(PotentialFieldConfig, q_robot, "robot charge q_R"),
            HPSO_MEMBER(PotentialFieldConfig, q_line, "finish line charge q_L"),
            HPSO_MEMBER(PotentialFieldConfig, repulsion, "where repulsion is measured from"),
            HPSO_MEMBER(PotentialFieldConfig, cutoff,
                        "repulsion below cutoff * q_R * q_L is dropped (0 keeps all)"),
            HPSO_MEMBER(PotentialFieldConfig, exact,
                        "true: the reference's floats (no float arithmetic, no coarse-grid far field)"),
            HPSO_MEMBER(PotentialFieldConfig, edge_repulsion,
                        "the map's sides repel when its edge is an obstacle"),
            HPSO_MEMBER(PotentialFieldConfig, edge_strip,
                        "px; a side's charge is side length x edge_strip / k_region"));
    }
};

template <>
struct Describe<FitnessConfig> {
    static constexpr const char* name = "FitnessConfig";
    static constexpr auto members() {
        return std::make_tuple(
            HPSO_MEMBER(FitnessConfig, k_touch, "K_Touch (Table 4)"),
            HPSO_MEMBER(FitnessConfig, k_clear, "K_Clear (Table 4)"),
            HPSO_MEMBER(FitnessConfig, k_bias, "K_Bias (Table 4)"),
            HPSO_MEMBER(FitnessConfig, vertex_weight, "t of a vertex pixel on an obstacle (eq. 16)"),
            HPSO_MEMBER(FitnessConfig, sigma_per_segment, "sigma = sigma_per_segment (N - 1)"));
    }
};

template <>
struct Describe<OptimalOptions> {
    static constexpr const char* name = "OptimalOptions";
    static constexpr auto members() {
        return std::make_tuple(HPSO_MEMBER(OptimalOptions, max_chord_error,
                                           "largest arc-to-chord distance, pixels"),
                               HPSO_MEMBER(OptimalOptions, max_outlines,
                                           "map_shortest_path's outline limit; 0: none"),
                               HPSO_MEMBER(OptimalOptions, max_outline_vertices,
                                           "map_shortest_path's vertex limit; 0: none"));
    }
};

template <>
struct Describe<PlannerConfig> {
    static constexpr const char* name = "PlannerConfig";
    static constexpr auto members() {
        using C = PlannerConfig;
        return std::make_tuple(
            HPSO_MEMBER(C, particles, "M"),
            HPSO_MEMBER(C, vertices, "N, start and end vertex included"),
            HPSO_MEMBER(C, iterations, "E per attempt"),
            HPSO_MEMBER(C, velocity_limit, "pixels per coordinate"),
            HPSO_MEMBER(C, fixed_w_field, "W_field of the PFN methods"),
            HPSO_MEMBER(C, fuzzy, "the hybrids' fuzzy controller"),
            HPSO_MEMBER(C, pso, "PSO coefficients"),
            HPSO_MEMBER(C, gsa, "GSA parameters"),
            HPSO_MEMBER(C, ga, "GA parameters"),
            HPSO_MEMBER(C, max_restarts, "fresh swarms after a first attempt without a free path"),
            HPSO_MEMBER(C, start_off_obstacles,
                        "not in paper: fresh turning points are drawn again while within w/2\n"
                        "of an obstacle (up to 64 times); this and the next two: PSO family"),
            HPSO_MEMBER(C, ordered_restarts,
                        "not in paper: odd restarts put each fresh particle's turning points in\n"
                        "order from its start to its end vertex"),
            HPSO_MEMBER(C, reflect_at_box,
                        "not in paper: a coordinate leaving its box is reflected back and its\n"
                        "velocity reversed; False: it stops at the wall with no velocity"),
            HPSO_MEMBER(C, free_space_restarts,
                        "not in paper: each restart's first particle starts on the free\n"
                        "space's route (navigation function), fitted to N vertices"),
            HPSO_MEMBER(C, stall_iterations,
                        "not in paper: end an attempt once its collision-free best has not\n"
                        "improved for this many iterations; 0: run all E"),
            HPSO_MEMBER(C, refine, "not in paper: apply the refinement stage to the best path"),
            HPSO_MEMBER(C, refinement, "the refinement stage's settings"),
            HPSO_MEMBER(C, refine_candidates,
                        "not in paper: collision-free paths refined (the best, then particles'\n"
                        "bests); the shortest result is kept"),
            HPSO_MEMBER(C, corridor_seed,
                        "not in paper: seed the first swarm with the corridor search's path\n"
                        "and refine that path too"),
            HPSO_MEMBER(C, corridor, "the corridor search's settings"),
            HPSO_MEMBER(C, corridor_spread,
                        "not in paper: the other particles of the first swarm start this many\n"
                        "pixels (standard deviation) around the corridor seed; 0: at random"),
            HPSO_MEMBER(C, check_reachability,
                        "not in paper: answer at once (status NO_WAY) a problem the\n"
                        "reachability check proves impossible; False: search the whole budget"),
            HPSO_MEMBER(C, time_budget_ms, "0: no time budget"),
            HPSO_MEMBER(C, max_evaluations, "0: no budget"),
            HPSO_MEMBER(C, swarm_threads,
                        "not in paper: threads moving one PSO-family swarm's particles: 1, 2,\n"
                        "or 0 (automatic: 2 while a core is idle and no other plan runs)"),
            HPSO_MEMBER(C, record_history,
                        "keep per-iteration statistics (off: the PSO family scores exactly "
                        "only the paths that beat their particle's best; the same plan, faster)"),
            HPSO_MEMBER(C, snapshot_iterations, "iterations at which every path is kept"));
    }
};

// ---- results -----------------------------------------------------------------------------

template <>
struct Describe<FitnessResult> {
    static constexpr const char* name = "FitnessResult";
    static constexpr auto members() {
        return std::make_tuple(HPSO_MEMBER(FitnessResult, fitness, "eq. 17"),
                               HPSO_MEMBER(FitnessResult, touch, "T (eq. 15)"),
                               HPSO_MEMBER(FitnessResult, length, "D, pixels"),
                               HPSO_MEMBER(FitnessResult, collision_free, "T == 0"));
    }
};

template <>
struct Describe<RefineStats> {
    static constexpr const char* name = "RefineStats";
    static constexpr auto members() {
        return std::make_tuple(
            HPSO_MEMBER(RefineStats, refined, "False when the input came back as it was"),
            HPSO_MEMBER(RefineStats, length_before, "pixels"),
            HPSO_MEMBER(RefineStats, length_after, "pixels"),
            HPSO_MEMBER(RefineStats, vertices_before, ""),
            HPSO_MEMBER(RefineStats, vertices_after, ""),
            HPSO_MEMBER(RefineStats, rounds, "rounds of vertex pulling run"),
            HPSO_MEMBER(RefineStats, segment_checks, "collision checks made"));
    }
};

template <>
struct Describe<CorridorStats> {
    static constexpr const char* name = "CorridorStats";
    static constexpr auto members() {
        return std::make_tuple(
            HPSO_MEMBER(CorridorStats, found, ""),
            HPSO_MEMBER(CorridorStats, cell, "the cell size used, pixels"),
            HPSO_MEMBER(CorridorStats, grid_width, "cells"),
            HPSO_MEMBER(CorridorStats, grid_height, "cells"),
            HPSO_MEMBER(CorridorStats, examined_cells,
                        "cells the search looked at (vertices are placed on demand)"),
            HPSO_MEMBER(CorridorStats, passable_cells, "examined cells that have a vertex"),
            HPSO_MEMBER(CorridorStats, expanded, "cells taken from the queue"),
            HPSO_MEMBER(CorridorStats, sight_checks, "line-of-sight tests between vertices"),
            HPSO_MEMBER(CorridorStats, exact_checks,
                        "line-of-sight tests the fitness evaluator settled"),
            HPSO_MEMBER(CorridorStats, length, "pixels; 0 when nothing was found"));
    }
};

template <>
struct Describe<IterationStats> {
    static constexpr const char* name = "IterationStats";
    static constexpr auto members() {
        return std::make_tuple(HPSO_MEMBER(IterationStats, restart, "the attempt"),
                               HPSO_MEMBER(IterationStats, iteration, "0: the initial swarm"),
                               HPSO_MEMBER(IterationStats, best_fitness, "best so far"),
                               HPSO_MEMBER(IterationStats, mean_fitness, "of the swarm"),
                               HPSO_MEMBER(IterationStats, sigma, "eq. 9's spread"),
                               HPSO_MEMBER(IterationStats, sigma_dot, "sigma(t) - sigma(t - 1)"),
                               HPSO_MEMBER(IterationStats, w_field, "W_field of the step"));
    }
};

// ---- generic helpers ---------------------------------------------------------------------

//! Calls f(member) for every member of T's list, in order.
template <class T, class F>
constexpr void for_each_member(F&& f) {
    std::apply([&](const auto&... member) { (f(member), ...); }, Describe<T>::members());
}

//! Whether M is a std::vector of described structs (a list of configs).
template <class M>
struct is_described_list : std::false_type {};
template <class E>
struct is_described_list<std::vector<E>> : std::bool_constant<is_described_v<E>> {};
template <class M>
inline constexpr bool is_described_list_v = is_described_list<M>::value;

//! Whether every listed member of a and b compares equal (described members recursively).
template <class T>
[[nodiscard]] bool members_equal(const T& a, const T& b) {
    bool equal = true;
    for_each_member<T>([&](const auto& member) {
        using M = typename std::decay_t<decltype(member)>::Type;
        const M &x = a.*member.pointer, &y = b.*member.pointer;
        if constexpr (is_described_v<M>) {
            equal = equal && members_equal(x, y);
        } else if constexpr (is_described_list_v<M>) {
            equal = equal && x.size() == y.size() &&
                    std::equal(x.begin(), x.end(), y.begin(),
                               [](const auto& l, const auto& r) { return members_equal(l, r); });
        } else {
            equal = equal && x == y;
        }
    });
    return equal;
}

//! The lower-case label of an enumerator ("boundary"); "unknown" for a value not listed.
template <class E>
[[nodiscard]] const char* enum_label(E value) {
    for (const auto& [v, label] : EnumLabels<E>::values) {
        if (v == value) return label;
    }
    return "unknown";
}

//! The enumerator labelled `label` (either case); throws InvalidArgument naming the labels.
template <class E>
[[nodiscard]] E parse_enum_label(const std::string& label) {
    std::string lower = label, known;
    for (char& c : lower) c = static_cast<char>(c >= 'A' && c <= 'Z' ? c - 'A' + 'a' : c);
    for (const auto& [v, name] : EnumLabels<E>::values) {
        if (lower == name) return v;
        known += (known.empty() ? "" : ", ") + std::string(name);
    }
    throw InvalidArgument(std::string("unknown ") + EnumLabels<E>::name + " '" + label +
                          "'; known: " + known);
}

//! Python-style text of single values: shortest round-trip doubles ("0.4", "2.0", "inf",
//! "nan"), True / False, [1, 2], 'text'.
[[nodiscard]] std::string value_text(double value);
[[nodiscard]] std::string value_text(bool value);
[[nodiscard]] std::string value_text(int value);
[[nodiscard]] std::string value_text(std::int64_t value);
[[nodiscard]] std::string value_text(std::uint64_t value);
[[nodiscard]] std::string value_text(const std::vector<int>& values);
[[nodiscard]] std::string value_text(const std::string& text);
[[nodiscard]] std::string value_text(const Vec2& point);  //!< "(x, y)"

//! "Name(a=..., b=...)" from T's member list.
template <class T>
[[nodiscard]] std::string describe(const T& value) {
    std::string out = std::string(Describe<T>::name) + "(";
    bool first = true;
    for_each_member<T>([&](const auto& member) {
        using M = typename std::decay_t<decltype(member)>::Type;
        out += (first ? "" : ", ") + std::string(member.name) + "=";
        first = false;
        const M& field = value.*member.pointer;
        if constexpr (is_described_v<M>) {
            out += describe(field);
        } else if constexpr (is_described_list_v<M>) {
            out += "[";
            for (std::size_t k = 0; k < field.size(); ++k) out += (k ? ", " : "") + describe(field[k]);
            out += "]";
        } else if constexpr (std::is_enum_v<M>) {
            std::string label = enum_label(field);
            for (char& c : label) c = static_cast<char>(c >= 'a' && c <= 'z' ? c - 'a' + 'A' : c);
            out += std::string(EnumLabels<M>::name) + "." + label;
        } else {
            out += value_text(field);
        }
    });
    return out + ")";
}

// ---- to_string ---------------------------------------------------------------------------

[[nodiscard]] std::string to_string(const PsoParams& value);
[[nodiscard]] std::string to_string(const GsaParams& value);
[[nodiscard]] std::string to_string(const GaParams& value);
[[nodiscard]] std::string to_string(const FuzzyConfig& value);
[[nodiscard]] std::string to_string(const RefineConfig& value);
[[nodiscard]] std::string to_string(const CorridorConfig& value);
[[nodiscard]] std::string to_string(const PotentialFieldConfig& value);
[[nodiscard]] std::string to_string(const FitnessConfig& value);
[[nodiscard]] std::string to_string(const OptimalOptions& value);
[[nodiscard]] std::string to_string(const PlannerConfig& value);
[[nodiscard]] std::string to_string(const FitnessResult& value);
[[nodiscard]] std::string to_string(const RefineStats& value);
[[nodiscard]] std::string to_string(const CorridorStats& value);
[[nodiscard]] std::string to_string(const IterationStats& value);
//! A summary: method, status, fitness, length, counters, times and the seed; no arrays.
[[nodiscard]] std::string to_string(const PlanResult& value);
//! Feasibility, L*, the number of points, the clearance and the graph's size.
[[nodiscard]] std::string to_string(const OptimalPath& value);
[[nodiscard]] std::string to_string(const Segment& value);
//! The map's size, the segments and the safety width.
[[nodiscard]] std::string to_string(const Problem& value);
[[nodiscard]] std::string to_string(const ObstacleMap& value);
[[nodiscard]] std::string to_string(const Obstacle& value);
[[nodiscard]] std::string to_string(const HsvRange& value);
[[nodiscard]] std::string to_string(const ColourClass& value);
[[nodiscard]] std::string to_string(const SegmentationConfig& value);
[[nodiscard]] std::string to_string(const FieldObstacle& value);
[[nodiscard]] std::string to_string(const FieldSpec& value);

}  // namespace hpso
