//! \file limits.hpp
//! The resource policy: how large an input may be before anything is allocated for it.
//!
//! Each limit is a compile-time constant checked at a validation entry point (a config's
//! validate(), a constructor, a binding), so that an input too large for the memory it asks
//! for is refused up front with an InvalidArgument naming the argument, its value and the
//! limit, instead of failing later with std::bad_alloc or being killed by the kernel. To
//! raise a limit, change the constant here and rebuild.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <iomanip>
#include <sstream>
#include <string>
#include <string_view>

#include "hpso/types.hpp"

namespace hpso {

//! Pixels of an obstacle map (H x W). A map derives about 16 bytes per pixel (labels,
//! distance map, row counts, summed-area table) and a potential field 24 more, so this
//! bounds a planning context near 2.7 GB. The counts are int32, which caps H x W below
//! 2^31 whatever this constant says.
inline constexpr std::int64_t kMaxMapPixels = std::int64_t{1} << 26;  // 8192 x 8192
// The summed-area table holds (H + 1) x (W + 1) int32 counts (OpenCV indexes with int too).
static_assert(kMaxMapPixels <= (std::int64_t{1} << 30), "map counts must fit in int32");

//! Vertices of one path given to the planner (N), the refinement stage or a batch of paths.
inline constexpr std::int64_t kMaxPathVertices = std::int64_t{1} << 20;

//! Particles x vertices (M x N) of a swarm: the planner keeps about eight arrays of M x N
//! points (16 bytes each), so this bounds a swarm's state near 540 MB.
inline constexpr std::int64_t kMaxSwarmPoints = std::int64_t{1} << 22;

//! Rows of a plan's per-iteration history, (E + 1) x (max_restarts + 1) with
//! record_history (48 bytes each, reserved per attempt): about 200 MB.
inline constexpr std::int64_t kMaxHistoryRows = std::int64_t{1} << 22;

//! Points kept by swarm snapshots, snapshots x (max_restarts + 1) x M x N (16 bytes each).
inline constexpr std::int64_t kMaxSnapshotPoints = std::int64_t{1} << 24;

//! Samples the refinement stage's string pulling places along a path (path length /
//! sample_spacing, per segment rounded up): 16 bytes each.
inline constexpr std::int64_t kMaxRefineSamples = std::int64_t{1} << 22;

//! Bytes the free-space route's search (PlannerConfig::free_space_restarts) may hold: its
//! arrays (13 bytes per lattice point) and its queue. Not a refusal: a map whose search would
//! need more (over about 20 million pixels, 4500 x 4500) gets no route, RouteSearch::
//! OverBudget, and the plan's restarts are random. At kMaxMapPixels the waves on every pixel
//! centre would need 870 MB.
inline constexpr std::size_t kMaxRouteMemory = std::size_t{256} << 20;

//! The largest magnitude a potential field's vector may reach (float32 ends near 3.4e38, and
//! the field sums the attraction and every obstacle's repulsion before normalising).
inline constexpr double kMaxFieldMagnitude = 1e30;

//! The largest |coordinate| (pixels) of a finish line given to the potential field: its
//! squared length must stay finite.
inline constexpr double kMaxFieldCoordinate = 1e12;

//! The largest swarm coefficient (PSO's w, c1, c2 and GSA's G0): a step multiplies positions
//! and velocities by them, and beyond this a few steps overflow to infinity and NaN. Useful
//! values are below 10 (G0: hundreds).
inline constexpr double kMaxSwarmCoefficient = 1e6;

namespace limits_detail {
// An integral value as an integer, anything else in %g style ("1e+300").
inline std::string number(double value) {
    if (value == std::floor(value) && std::abs(value) < 9e15) {
        return std::to_string(static_cast<std::int64_t>(value));
    }
    std::ostringstream os;
    os << std::setprecision(6) << value;
    return os.str();
}
}  // namespace limits_detail

//! Throws InvalidArgument unless `value` <= `limit`: "<what> is <value>, above the limit of
//! <limit> (<limit_name> in hpso/limits.hpp; <advice>, or raise the limit and rebuild)".
//! `value` is a double so that products computed in floating point cannot overflow first.
inline void require_within_limit(double value, std::int64_t limit, std::string_view what,
                                 std::string_view limit_name, std::string_view advice) {
    if (value <= static_cast<double>(limit)) return;
    std::string message(what);
    message += " is " + limits_detail::number(value) + ", above the limit of " +
               std::to_string(limit) + " (" + std::string(limit_name) + " in hpso/limits.hpp; " +
               std::string(advice) + ", or raise the limit and rebuild)";
    throw InvalidArgument(message);
}

//! Throws InvalidArgument unless the finite `value` is at most `limit` (a floating-point
//! limit such as kMaxFieldMagnitude); `what` names the argument or product.
inline void require_at_most(double value, double limit, std::string_view what,
                            std::string_view limit_name, std::string_view advice) {
    if (value <= limit) return;
    std::string message(what);
    message += " is " + limits_detail::number(value) + ", above the limit of " +
               limits_detail::number(limit) + " (" + std::string(limit_name) +
               " in hpso/limits.hpp; " + std::string(advice) + ", or raise the limit and rebuild)";
    throw InvalidArgument(message);
}

//! Refuses a map of `height` x `width` pixels beyond kMaxMapPixels, or beyond what the int32
//! counts hold. Takes 64-bit sizes so that it runs before any narrowing cast.
inline void require_map_size(std::int64_t height, std::int64_t width, std::string_view name) {
    const std::string size = std::to_string(height) + " x " + std::to_string(width);
    if (height < 1 || width < 1) {
        throw InvalidArgument(std::string(name) +
                              " must have at least one row and one column, got " + size);
    }
    require_within_limit(static_cast<double>(height) * static_cast<double>(width), kMaxMapPixels,
                         std::string(name) + " of " + size + " pixels: its pixel count",
                         "kMaxMapPixels", "use a coarser resolution or a smaller map");
}

//! Refuses a path of more than kMaxPathVertices vertices; `name` names the argument.
inline void require_path_vertices(std::int64_t vertices, std::string_view name) {
    require_within_limit(static_cast<double>(vertices), kMaxPathVertices, name,
                         "kMaxPathVertices", "use fewer vertices");
}

//! Refuses a plan whose up-front memory exceeds the limits: N beyond kMaxPathVertices, M x N
//! beyond kMaxSwarmPoints, the history's (E + 1) x (restarts + 1) rows beyond kMaxHistoryRows
//! (with record_history) and the snapshots' points beyond kMaxSnapshotPoints. Called by
//! PlannerConfig::validate() with its fields.
inline void require_plan_resources(std::int64_t particles, std::int64_t vertices,
                                   std::int64_t iterations, std::int64_t max_restarts,
                                   bool record_history, std::int64_t snapshots) {
    require_path_vertices(vertices, "vertices (N)");
    const double points = static_cast<double>(particles) * static_cast<double>(vertices);
    require_within_limit(points, kMaxSwarmPoints,
                         "particles x vertices (M x N = " + std::to_string(particles) + " x " +
                             std::to_string(vertices) + ")",
                         "kMaxSwarmPoints", "use fewer particles or vertices");
    const double attempts = static_cast<double>(max_restarts) + 1.0;
    if (record_history) {
        require_within_limit((static_cast<double>(iterations) + 1.0) * attempts, kMaxHistoryRows,
                             "the history rows (iterations + 1) x (max_restarts + 1) with "
                             "record_history",
                             "kMaxHistoryRows",
                             "use fewer iterations (a time budget ends a plan early anyway) or "
                             "record_history=False");
    }
    require_within_limit(static_cast<double>(snapshots) * attempts * points, kMaxSnapshotPoints,
                         "the snapshot points (snapshots x (max_restarts + 1) x M x N)",
                         "kMaxSnapshotPoints", "keep fewer snapshot_iterations");
}

//! Refuses field charges whose field would overflow float32 (kMaxFieldMagnitude): the
//! attraction q_R q_L, and the repulsion of the largest map's worth of obstacle pixels,
//! q_R kMaxMapPixels / K_Region (eq. 4-5). Called by FieldConfig::validate().
inline void require_field_magnitudes(double q_robot, double q_line, double k_region) {
    require_at_most(q_robot * q_line, kMaxFieldMagnitude, "q_robot x q_line (the attraction)",
                    "kMaxFieldMagnitude", "use smaller charges");
    require_at_most(q_robot * static_cast<double>(kMaxMapPixels) / k_region, kMaxFieldMagnitude,
                    "q_robot x kMaxMapPixels / k_region (the repulsion of the largest map's "
                    "obstacles)",
                    "kMaxFieldMagnitude", "use a smaller q_robot or a larger k_region");
}

//! Refuses a finish line with a coordinate beyond kMaxFieldCoordinate (or not finite).
inline void require_field_finish(const Segment& finish) {
    const char* names[4] = {"finish.a.x", "finish.a.y", "finish.b.x", "finish.b.y"};
    const double values[4] = {finish.a.x(), finish.a.y(), finish.b.x(), finish.b.y()};
    for (int k = 0; k < 4; ++k) {
        require_finite(values[k], names[k]);
        require_at_most(std::abs(values[k]), kMaxFieldCoordinate,
                        std::string("|") + names[k] + "|", "kMaxFieldCoordinate",
                        "give the finish line in map pixels");
    }
}

//! Refuses a swarm coefficient beyond kMaxSwarmCoefficient; `name` names the field.
inline void require_swarm_coefficient(double value, std::string_view name) {
    require_at_most(value, kMaxSwarmCoefficient, name, "kMaxSwarmCoefficient",
                    "use a smaller coefficient");
}

//! Refuses a refinement of a path of `length` pixels over `segments` segments whose string
//! pulling would place more than kMaxRefineSamples samples at `sample_spacing`.
inline void require_refine_samples(double length, std::int64_t segments, double sample_spacing) {
    require_within_limit(length / sample_spacing + static_cast<double>(segments),
                         kMaxRefineSamples,
                         "the refinement's samples (path length " +
                             limits_detail::number(length) + " px / refine.sample_spacing " +
                             limits_detail::number(sample_spacing) + " px, per segment rounded up)",
                         "kMaxRefineSamples", "use a larger refine.sample_spacing");
}

}  // namespace hpso
