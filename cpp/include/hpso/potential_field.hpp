//! \file potential_field.hpp
//! Potential field navigation (paper section 2, eqs. 1-6): obstacles repel the robot, the
//! finish line attracts it, and the normalised sum gives a unit direction per pixel.
#pragma once

#include <algorithm>
#include <cstddef>
#include <optional>
#include <vector>

#include "hpso/map.hpp"
#include "hpso/types.hpp"
#include "hpso/uninitialised.hpp"

namespace hpso {

//! Where the repulsion of an obstacle is measured from.
enum class RepulsionForm {
    Centroid,  //!< eq. 1 literally: distance and direction from the obstacle's centroid
    Boundary,  //!< not in paper: distance and direction from the obstacle's nearest pixel
};

//! The potential field's parameters (named apart from FieldSpec, the FIRA field's layout).
struct PotentialFieldConfig {
    double k_region = 2500.0;  //!< K_Region in px^2, Table 4; q_I = A_I / K_Region (eq. 4)
    double tau = 35.0;         //!< safety distance tau in px, Table 4 (eq. 5)
    double k_decay = 1.0;      //!< K_Decay (eq. 5); not in paper: its value is not given
    double q_robot = 1.0;      //!< q_R, robot charge; not in paper: only ratios matter
    double q_line = 0.1;       //!< q_L, finish line charge; not in paper
    //! not in paper: the boundary form suits long thin walls (see PAPER_NOTES.md)
    RepulsionForm repulsion = RepulsionForm::Boundary;
    //! not in paper: repulsion weaker than cutoff * q_R * q_L is dropped, which bounds each
    //! obstacle's influence region (eq. 5 decays but never reaches 0). 0 keeps all of it.
    double cutoff = 1e-3;
    //! not in paper: false (the default) sums in float arithmetic (within float rounding of
    //! the reference) and lets a map whose exact sum would visit more than 24 times its
    //! pixels (many obstacles) sum the far part of its small obstacles' repulsion on coarser
    //! grids (see repulsion_field); true always sums every obstacle at every pixel of its
    //! influence region with detail::compute_potential_field_reference's floats, bit for bit.
    bool exact = false;
    //! not in paper: when the map's edge is an obstacle (MapEdge::Obstacle), each of the
    //! map's four sides repels as a straight obstacle along the pixel centres just beyond it
    //! (column -1 and W, row -1 and H, where the distance map puts the edge), from its
    //! nearest point (the foot of the perpendicular) with eq. 5's profile and the charge of
    //! eq. 4 for the area side length x edge_strip (see add_edge_repulsion). No effect when
    //! the edge is free.
    bool edge_repulsion = false;
    //! not in paper: the width in px of the strip each side stands for in eq. 4's charge
    //! (1: the one-pixel ring beyond the edge that the distance map and the fitness count).
    double edge_strip = 1.0;

    void validate() const;  //!< throws InvalidArgument naming the bad field
};
//! The former name of PotentialFieldConfig, kept for one release (deprecated).
using FieldConfig = PotentialFieldConfig;

//! Repulsion of one obstacle on a robot at offset r = robot - obstacle point (eqs. 2-5).
//! `charge` is q_I; returns 0 at r = 0.
[[nodiscard]] Vec2 repulsion(const Vec2& r, double charge, const PotentialFieldConfig& config);

//! Unit direction of the finish line's attraction at p (section 2.2): orthogonal to the
//! line between the normals through its endpoints (regions A, B), towards the nearer
//! endpoint outside them (regions C, D). 0 on the line itself.
[[nodiscard]] Vec2 attraction_direction(const Segment& finish, const Vec2& p);

//! The distance beyond which an obstacle of charge q_I exerts less than the cutoff
//! (+inf when config.cutoff == 0 or k_decay == 0; 0 when even its peak q_R q_I is below).
[[nodiscard]] double influence_radius(double charge, const PotentialFieldConfig& config);

//! The floats of a VectorField: a vector whose resize() does not zero them (the field's
//! computation writes every one); assign() and the other constructors set them as usual.
using FieldFloats = std::vector<float, UninitialisedAllocator<float>>;

//! An H x W field of 2-D vectors, row-major, (x, y) interleaved: value(x, y) is at
//! data[2 * (y * W + x)]. Float32 to halve memory; the planner only needs directions.
struct VectorField {
    int height = 0, width = 0;
    FieldFloats data;

    [[nodiscard]] Vec2 at(int x, int y) const { return value(offset(x, y)); }
    //! The vector of the pixel containing p (p is clamped to the map first). Inline: the
    //! swarm's field term samples every vertex of every particle at each step.
    [[nodiscard]] Vec2 sample(const Vec2& p) const { return value(sample_offset(p)); }
    //! Where in `data` the vector sample(p) reads starts.
    [[nodiscard]] std::size_t sample_offset(const Vec2& p) const {
        // Clamped first, so that far-away or huge coordinates round safely; non-negative
        // then, so truncating x + 0.5 rounds to the nearest pixel centre.
        const auto x = static_cast<int>(std::clamp(p.x(), 0.0, width - 1.0) + 0.5);
        const auto y = static_cast<int>(std::clamp(p.y(), 0.0, height - 1.0) + 0.5);
        return offset(x, y);
    }
    [[nodiscard]] std::size_t offset(int x, int y) const {
        return 2 * (static_cast<std::size_t>(y) * static_cast<std::size_t>(width) +
                    static_cast<std::size_t>(x));
    }
    [[nodiscard]] Vec2 value(std::size_t offset) const {
        return {data[offset], data[offset + 1]};
    }
};

//! The summed repulsion of all obstacles, sum_I R_I (eq. 5), per pixel, on bands of rows on
//! several threads (the same floats for any count).
//!
//! Exact (config.exact, or a map whose influence regions cover it fewer than 24 times): for
//! every obstacle, the pixels within its influence radius (clipped to the map), so at worst
//! pixels x obstacles; the boundary form adds, per row an obstacle reaches, work linear in
//! the obstacle's bounding-box width (its exact nearest pixel). With config.exact the floats
//! are the reference's; without, the boundary form adds eq. 5 in float arithmetic (a few
//! float roundings apart).
//!
//! Otherwise the small obstacles (the centroid form: all; the boundary form: bounding box
//! at most 16 px on each side) are split by the distance d from their box with weights that
//! sum to 1: up to 3 px exactly at the pixels, fading out by 6 px; the rest on grids of 2, 4
//! and 8 px spacing (each obstacle's exact value times the weight at the nodes, the 8 px
//! grid taking all beyond 24 px; there an obstacle whose shape and corner modulo 8 px no
//! other obstacle shares takes its shape's values moved by the corners' offset), read back
//! by bilinear interpolation. The cost is then
//! about 10^3 evaluations per small obstacle plus a few operations per pixel; the values
//! differ from the exact ones by the interpolation error (tests/cpp/test_potential_field.cpp
//! states the tolerance).
[[nodiscard]] VectorField repulsion_field(const ObstacleMap& map, const PotentialFieldConfig& config);

//! q_R q_L times the attraction direction, per pixel.
[[nodiscard]] VectorField attraction_field(int height, int width, const Segment& finish,
                                           const PotentialFieldConfig& config);

//! Attraction, repulsion and their normalised sum F_net (eq. 6).
struct PotentialField {
    VectorField attraction;
    VectorField repulsion;
    VectorField net;  //!< unit vectors (0 where the forces cancel exactly)
};

//! Computes the whole field once per map and finish line.
[[nodiscard]] PotentialField compute_potential_field(const ObstacleMap& map,
                                                     const Segment& finish,
                                                     const PotentialFieldConfig& config = {});

namespace detail {
//! The straightforward implementations the fast ones above must reproduce, kept for the
//! tests and benchmarks: obstacle by obstacle, a feature transform over each whole influence
//! region and eq. 5's decay tabulated per call. Same results, bit for bit.
[[nodiscard]] VectorField repulsion_field_reference(const ObstacleMap& map,
                                                    const FieldConfig& config);
[[nodiscard]] VectorField attraction_field_reference(int height, int width,
                                                     const Segment& finish,
                                                     const FieldConfig& config);
[[nodiscard]] PotentialField compute_potential_field_reference(const ObstacleMap& map,
                                                               const Segment& finish,
                                                               const FieldConfig& config = {});
//! compute_potential_field on `threads` bands of rows (0: as many as it chooses itself); the
//! result is the same for every count. `coarse` forces the coarse-grid far field of the
//! small obstacles on (true) or off (false) whatever the map; unset: as repulsion_field
//! decides.
[[nodiscard]] PotentialField compute_potential_field_on_threads(const ObstacleMap& map,
                                                                const Segment& finish,
                                                                const FieldConfig& config,
                                                                int threads,
                                                                std::optional<bool> coarse = {});
}  // namespace detail

}  // namespace hpso
