//! \file fitness.hpp
//! Path fitness (paper section 3.4, eqs. 15-17, as read in PAPER_NOTES.md).
//!
//! T sums t(x, y) over the safety region: the pixels whose centres lie within w / 2 of the
//! polyline (at exactly w / 2 included, also for w = 0), each counted once, plus the pixels
//! of the vertices. t = 1 for an obstacle
//! pixel, 1000 instead for a vertex's pixel that is an obstacle, 0 otherwise. D is the
//! path length. fitness = K_Touch exp(-T^2 / 2 sigma^2) if T > 0, else
//! K_Bias + K_Clear exp(-D^2 / 2 sigma^2), with sigma = 800 (N - 1) / 3.
//! Pixels of the safety region beyond the map's edge are obstacles when the map's edge is
//! MapEdge::Obstacle (the default), else they are not.
#pragma once

#include <cstdint>
#include <memory>
#include <new>
#include <optional>
#include <utility>
#include <vector>

#include "hpso/map.hpp"
#include "hpso/types.hpp"
#include "hpso/uninitialised.hpp"

namespace hpso {

//! The widest ring (pixels) of obstacles beyond a map's edge that the fitness counts.
inline constexpr int kMaxEdgeFrame = 1024;

struct FitnessConfig {
    double k_touch = 100.0;  //!< K_Touch, Table 4
    double k_clear = 100.0;  //!< K_Clear, Table 4
    double k_bias = 400.0;   //!< K_Bias, Table 4
    double vertex_weight = 1000.0;  //!< t of a vertex pixel on an obstacle, eq. 16
    double sigma_per_segment = 800.0 / 3.0;  //!< sigma = 800 (N - 1) / 3, section 3.4

    //! Throws InvalidArgument naming the bad field: negative or non-finite values,
    //! k_touch > k_bias, vertex_weight < 1.
    void validate() const;
    [[nodiscard]] double sigma(int vertices) const { return sigma_per_segment * (vertices - 1); }
};

struct FitnessResult {
    double fitness = 0.0;
    double touch = 0.0;   //!< T, eq. 15
    double length = 0.0;  //!< D, pixels
    bool collision_free = false;  //!< T == 0, equivalently fitness > K_Bias
};

//! A fitness threshold with the path length and touch count that can still beat it,
//! computed once (FitnessEvaluator::threshold) and reused for many evaluations.
struct FitnessThreshold {
    double fitness = -1.0;        //!< paths must score strictly above this
    double max_free_length2 = 0;  //!< a collision-free path beats it only if D^2 < this
    double max_touch = 0;         //!< a touching path beats it only if T < this
};

//! Reusable scratch memory so that evaluations allocate nothing once warmed up.
//! One per thread; never shared between concurrent evaluations.
class FitnessWorkspace {
   public:
    FitnessWorkspace() = default;

    //! Implementation detail: a path segment grown by the safety radius (p0, p1, d, len2,
    //! len: the whole segment), and the rows and columns of its part left to count.
    struct Capsule {
        Vec2 p0, p1, d;
        double len2 = 0.0, len = 0.0;
        int row_lo = 0, row_hi = -1;
        int col_lo = 0, col_hi = -1;  // the columns that part's bounding box covers
        // The swept strip's trace on row y, as offsets from p0.x, is [t_slope e + t_lo,
        // t_slope e + t_hi] cut by [u_slope e - u_half, u_slope e + u_half], e = y - p0.y.
        double t_slope = 0.0, t_lo = 0.0, t_hi = 0.0, u_slope = 0.0, u_half = 0.0;
        bool sloped = false;  // len2 > 0 and neither axis-parallel: both slabs bound each row
    };
    //! Implementation detail: the columns [first, last] of one capsule on one row.
    struct RowSpan {
        int row, first, last;
    };
    //! Implementation detail: the columns [first, last] that a row's spans cover together.
    struct Hull {
        int first, last;
    };
    //! Implementation detail: the pixel of vertex `index` when it is an obstacle pixel.
    struct VertexPixel {
        long x, y;
        Eigen::Index index;
    };

   private:
    friend class FitnessEvaluator;
    std::vector<RowSpan> row_spans_, merge_buffer_;
    std::vector<std::size_t> run_ends_;  // the end of each capsule's spans in row_spans_
    // Per grid row, the hull of its spans in the current count, valid while the row's mark
    // equals `mark_` (a new mark per count, so that nothing is cleared between counts).
    std::vector<Hull> row_hull_;
    std::vector<std::uint32_t> row_mark_;
    std::uint32_t mark_ = 0;
    std::vector<VertexPixel> vertex_pixels_;  // the vertices on obstacle pixels
};

//! Scores paths on one map for one safety width. Holds references to the map's shared
//! data only; const and thread-safe, each thread bringing its own workspace.
class FitnessEvaluator {
   public:
    FitnessEvaluator(ObstacleMap map, double safety_width, FitnessConfig config = {});

    //! Scores one path of N >= 2 vertices. Throws InvalidArgument for N < 2, non-finite
    //! or out-of-map vertices. Cost grows with the path's length (distance map lookups
    //! along it) plus the rows spanned near obstacles, never with the map's area.
    [[nodiscard]] FitnessResult evaluate(const Eigen::Ref<const PathPoints>& path,
                                         FitnessWorkspace& workspace) const;
    [[nodiscard]] FitnessResult evaluate(const Eigen::Ref<const PathPoints>& path) const;

    //! Scores `count` paths of `vertices` vertices stored contiguously as (x, y) pairs,
    //! on up to `threads` threads (0: one per core). Results are in input order and do not
    //! depend on the thread count.
    [[nodiscard]] std::vector<FitnessResult> evaluate_batch(const double* paths,
                                                            std::size_t count, int vertices,
                                                            int threads = 0) const;

    //! The result of evaluate() when its fitness is above `threshold`, else nothing. Gives
    //! the same answer as comparing evaluate()'s fitness, but stops as soon as the answer is
    //! known: without counting when the length alone rules the path out, and at the first
    //! obstacle pixels past the count that would still beat the threshold. A swarm needs
    //! exact values only for paths that improve on a particle's best.
    [[nodiscard]] std::optional<FitnessResult> evaluate_if_above(
        const Eigen::Ref<const PathPoints>& path, double threshold,
        FitnessWorkspace& workspace) const;
    //! The same with the threshold prepared by threshold(), which saves a logarithm or two
    //! per call when one threshold serves many evaluations.
    [[nodiscard]] std::optional<FitnessResult> evaluate_if_above(
        const Eigen::Ref<const PathPoints>& path, const FitnessThreshold& threshold,
        FitnessWorkspace& workspace) const;
    //! The same without checking the path: for callers whose paths have N >= 2 finite
    //! vertices inside the map by construction (the swarm's encoding keeps every particle's
    //! path there). Any other path is undefined behaviour; everything a user passes goes
    //! through the checked forms.
    [[nodiscard]] std::optional<FitnessResult> evaluate_if_above_unchecked(
        const Eigen::Ref<const PathPoints>& path, const FitnessThreshold& threshold,
        FitnessWorkspace& workspace) const;
    //! Whether the path is collision free (T == 0): the same verdict as evaluate(), without
    //! scoring, stopping at the first obstacle pixel. Throws as evaluate() does.
    [[nodiscard]] bool collision_free(const Eigen::Ref<const PathPoints>& path,
                                      FitnessWorkspace& workspace) const;
    //! The bounds of `fitness` for paths of `vertices` vertices.
    [[nodiscard]] FitnessThreshold threshold(double fitness, int vertices) const;

    //! The obstacle-pixel count part of T: obstacle pixels of the safety region, each once.
    //! Parts of the path that the distance map certifies clear are skipped; the rest is
    //! counted exactly, row by row.
    [[nodiscard]] std::int64_t count_region_obstacles(const Eigen::Ref<const PathPoints>& path,
                                                      FitnessWorkspace& workspace) const;

    [[nodiscard]] const ObstacleMap& map() const { return map_; }
    [[nodiscard]] double safety_width() const { return 2.0 * radius_; }
    [[nodiscard]] const FitnessConfig& config() const { return config_; }

   private:
    //! Tables that the set-up writes in full: resize() costs no pass over them.
    template <class T>
    using Table = std::vector<T, UninitialisedAllocator<T>>;

    //! What the obstacle count reads, in the pixels it counts on: the map itself, or with
    //! MapEdge::Obstacle the map framed by a ring of obstacle pixels frame_ wide (which
    //! holds every pixel beyond the edge that a safety region can reach, frame_ > r, so that
    //! they are counted as any obstacle pixel). Shared by copies of the evaluator.
    struct CountGrid {
        int height = 0, width = 0;
        const std::int32_t* row_prefix = nullptr;  //!< as ObstacleMap::row_prefix()
        const std::int32_t* integral = nullptr;    //!< as ObstacleMap::integral()
        //! Summed-area table, as integral(), of the pixels whose distance does not certify
        //! the safety disc of every point rounding to them clear (see fitness.cpp), modulo
        //! 2^16 (exact for boxes of fewer than 2^16 pixels).
        Table<std::uint16_t> uncertified;
        //! Per pixel, one byte coding a lower bound of the free reach D - sqrt(1/2) - r of
        //! the points rounding to it (fitness.cpp's reach_code).
        Table<std::uint8_t> reach;
        //! The map's obstacle pixels (not framed) as bits, row-major, `obstacle_words` 64-bit
        //! words per row: the vertices' lookups of eq. 16 from a few kilobytes.
        std::vector<std::uint64_t> obstacle_bits;
        std::size_t obstacle_words = 0;
        //! The storage behind row_prefix and integral when framed.
        Table<std::int32_t> framed_row_prefix, framed_integral;
    };

    //! count_region_obstacles, stopping once the count exceeds `limit` (returns > limit).
    [[nodiscard]] std::int64_t count_region_obstacles_up_to(
        const Eigen::Ref<const PathPoints>& path, FitnessWorkspace& workspace,
        std::int64_t limit) const;
    //! T's extra weight of the vertices on obstacle pixels (eq. 16). Near-linear in the
    //! vertices: the pixels are deduplicated by sorting, and the segments at a pixel's own
    //! vertices settle whether it lies in the safety region (always when w / 2 >= sqrt(1/2));
    //! the pixels they leave undecided are found by one pass of every segment over the rows
    //! of its capsule.
    [[nodiscard]] double vertex_extra(const Eigen::Ref<const PathPoints>& path,
                                      FitnessWorkspace& workspace) const;
    //! Whether map pixel (x, y), inside the map, is an obstacle pixel (ObstacleMap::occupied).
    [[nodiscard]] bool obstacle_at(long x, long y) const {
        const auto bit = static_cast<std::size_t>(x);
        return (grid_->obstacle_bits[static_cast<std::size_t>(y) * grid_->obstacle_words + bit / 64] >>
                (bit % 64)) & 1u;
    }
    //! Whether any vertex lies on an obstacle pixel (vertex_extra() > 0 or T counts it).
    [[nodiscard]] bool any_vertex_on_obstacle(const Eigen::Ref<const PathPoints>& path) const;
    //! collision_free() without the path's check (vertices finite and in the map).
    [[nodiscard]] bool collision_free_unchecked(const Eigen::Ref<const PathPoints>& path,
                                                FitnessWorkspace& workspace) const;
    //! Eq. 17 from T and D.
    [[nodiscard]] FitnessResult score(double touch, double length, int vertices) const;
    void check_path(const Eigen::Ref<const PathPoints>& path) const;
    [[nodiscard]] FitnessResult evaluate_unchecked(const Eigen::Ref<const PathPoints>& path,
                                                   FitnessWorkspace& workspace) const;
    ObstacleMap map_;
    double radius_;
    FitnessConfig config_;
    //! The width of the frame of grid_ (0 with MapEdge::Free: grid_ reads map_).
    int frame_ = 0;
    std::shared_ptr<const CountGrid> grid_;
};

}  // namespace hpso
