//! \file refine.hpp
//! The refinement stage (not in the paper): pulls a collision-free path taut.
//!
//! The swarm finds a path in the right corridor, but with E = 300 iterations and 8 vertices its
//! turning points settle a few pixels off the obstacles and its segments zigzag, so it runs
//! longer than the shortest path with clearance. This stage shortens it locally,
//! keeping it collision free under the same fitness check the swarm uses
//! (FitnessEvaluator::collision_free), in three steps:
//!
//! 1. String pulling: the path is sampled every `sample_spacing` pixels and rebuilt greedily,
//!    each new vertex the farthest sample still visible (a clear segment) from the last one.
//! 2. Vertex pulling: each turning point moves toward the nearest point of the chord between
//!    its neighbours, as far as both its segments stay clear (bisection); a vertex that reaches
//!    the chord is dropped. The end vertex slides along the finish segment toward the foot of
//!    the perpendicular from its neighbour, the start vertex likewise along a start segment.
//! 3. Corner splitting: a turning point that bends by more than `split_angle` gets two new
//!    neighbours on its segments, at the distance where a path wrapping a disc of the safety
//!    radius would leave it; pulling them too lets the polyline follow the disc's arc.
//!
//! Steps 2 and 3 repeat until a round shortens the path by less than `min_gain` pixels or
//! `max_rounds` is reached. Every accepted move is checked, so the result is collision free
//! whenever the input is, and it is never longer than the input. It stays in the input's
//! homotopy class up to what string pulling shortcuts: a locally shortest path, not
//! necessarily the globally shortest one (optimal.hpp computes that).
#pragma once
#include <cstdint>

#include "hpso/fitness.hpp"
#include "hpso/problem.hpp"
#include "hpso/types.hpp"

namespace hpso {

struct RefineConfig {
    double sample_spacing = 4.0;  //!< pixels between the samples string pulling may keep
    int max_rounds = 12;          //!< rounds of vertex pulling and corner splitting
    int bisection_steps = 10;     //!< halvings of a blocked move; the last step is kept
    int max_vertices = 32;        //!< corner splitting stops at this many vertices
    double split_angle = 0.10;    //!< radians; sharper turning points are split
    double min_gain = 0.05;       //!< pixels; a round gaining less ends the refinement
    //! Throws InvalidArgument naming the first bad field.
    void validate() const;
};

struct RefineStats {
    //! false when the input comes back as it is: it is not collision free, or (a safeguard)
    //! the refined path fails the final check.
    bool refined = false;
    double length_before = 0.0, length_after = 0.0;  //!< pixels
    int vertices_before = 0, vertices_after = 0;
    int rounds = 0;                 //!< rounds of vertex pulling run
    std::int64_t segment_checks = 0;  //!< collision checks made
};

//! What refine_path returns: the path and what the refinement did.
struct RefineOutcome {
    //! The refined path (any number of vertices >= 2, first on the start segment, last on the
    //! finish segment), or the input unchanged when stats.refined is false.
    PathPoints path;
    RefineStats stats;
};

//! Refines `path` on `problem`, checked with `evaluator` (built for that problem's map and
//! safety width). A path that is not collision free comes back unchanged with
//! stats.refined == false. Throws InvalidArgument for a bad config, or for a path of fewer
//! than 2 vertices or with vertices off the map or not finite.
[[nodiscard]] RefineOutcome refine_path(const FitnessEvaluator& evaluator, const Problem& problem,
                                        const Eigen::Ref<const PathPoints>& path,
                                        const RefineConfig& config, FitnessWorkspace& workspace);

}  // namespace hpso
