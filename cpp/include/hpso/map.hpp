//! \file map.hpp
//! The obstacle map: a bitmap of the field with its connected obstacles and distance map.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "hpso/types.hpp"

namespace hpso {

//! One obstacle: an 8-connected component of obstacle pixels.
struct Obstacle {
    int label = 0;                   //!< label in ObstacleMap::labels(), 1-based
    std::int64_t area = 0;           //!< A_I, pixel count (eq. 4)
    Vec2 centroid = Vec2::Zero();    //!< (x_I, y_I), mean pixel centre (eq. 1)
    int x = 0, y = 0;                //!< bounding box top-left pixel
    int width = 0, height = 0;       //!< bounding box size in pixels
};

//! What lies beyond the map's edge. Obstacle: a ring of obstacle pixels surrounds the map, so
//! that a robot's safety region may not reach past the edge (a FIRA robot that leaves the
//! field fails its run); the distance map measures to it and the fitness counts its pixels.
//! Free: nothing lies beyond the edge (only the path's vertices are confined to the map).
enum class MapEdge { Obstacle, Free };

//! Where a map lies in its world frame (the ROS map_server convention): the pose of the
//! lower-left corner of the lower-left cell, metres and radians, x right and y up. The core
//! computes in pixels and only carries it, for the conversions of frames.py.
struct MapOrigin {
    double x = 0.0, y = 0.0, yaw = 0.0;
};

//! An immutable H x W obstacle bitmap (0 free, nonzero obstacle) with what the planner
//! derives from it once: connected components, a distance map and per-row obstacle counts.
//!
//! The bitmap is viewed, not copied: the caller's buffer must outlive the map, which holds
//! `owner` (any shared handle) to keep it alive. Copies of an ObstacleMap share all data.
//! Everything the planner uses is derived once, at construction: changing the buffer later
//! changes only what data() shows, never the map's obstacles (build a new map for that).
class ObstacleMap {
   public:
    //! Views `height` x `width` bytes at `data` (rows contiguous, `row_stride` bytes apart).
    //! Throws InvalidArgument on an empty map, a null buffer or a non-positive resolution.
    ObstacleMap(const std::uint8_t* data, int height, int width, std::ptrdiff_t row_stride,
                double resolution, std::shared_ptr<const void> owner = nullptr,
                MapEdge edge = MapEdge::Obstacle);

    //! A map that owns a copy of `bitmap` (row-major, height * width bytes).
    static ObstacleMap from_vector(std::vector<std::uint8_t> bitmap, int height, int width,
                                   double resolution = 0.01, MapEdge edge = MapEdge::Obstacle);

    //! A map of the same obstacles with another rule beyond the edge.
    [[nodiscard]] ObstacleMap with_edge(MapEdge edge) const;
    //! The same map (data shared) placed at `origin`; throws InvalidArgument if not finite.
    [[nodiscard]] ObstacleMap with_origin(const MapOrigin& origin) const;
    [[nodiscard]] const MapOrigin& origin() const { return origin_; }

    [[nodiscard]] int height() const { return d_->height; }
    [[nodiscard]] int width() const { return d_->width; }
    [[nodiscard]] double resolution() const { return d_->resolution; }  //!< metres per pixel
    [[nodiscard]] MapEdge edge() const { return d_->edge; }  //!< what lies beyond the edge

    [[nodiscard]] const std::uint8_t* data() const { return d_->data; }
    [[nodiscard]] std::ptrdiff_t row_stride() const { return d_->row_stride; }

    //! True when pixel (x, y) is inside the map and was an obstacle pixel when the map was
    //! built (read from the labels, like everything derived, so that later writes to the
    //! viewed buffer cannot make the map disagree with itself).
    [[nodiscard]] bool occupied(int x, int y) const {
        return x >= 0 && y >= 0 && x < d_->width && y < d_->height &&
               d_->labels[static_cast<std::size_t>(y) * static_cast<std::size_t>(d_->width) +
                          static_cast<std::size_t>(x)] != 0;
    }
    [[nodiscard]] bool contains(const Vec2& p) const {
        return p.x() >= 0.0 && p.y() >= 0.0 && p.x() <= d_->width - 1.0 &&
               p.y() <= d_->height - 1.0;
    }

    //! The obstacles in label order (obstacles()[i].label == i + 1).
    [[nodiscard]] const std::vector<Obstacle>& obstacles() const { return d_->obstacles; }
    //! H x W labels, row-major: 0 free, k for pixels of obstacles()[k - 1].
    [[nodiscard]] const std::vector<std::int32_t>& labels() const { return d_->labels; }
    //! H x W Euclidean distance (pixels) from each pixel centre to the nearest obstacle pixel
    //! centre: 0 on obstacles. With MapEdge::Obstacle the pixel centres just beyond the edge
    //! (column -1 and W, row -1 and H) count as obstacles; with MapEdge::Free a map without
    //! obstacles is +inf everywhere.
    [[nodiscard]] const std::vector<float>& distance() const { return d_->distance; }
    //! H x (W + 1) prefix counts: row_prefix()[r * (W + 1) + c] = obstacle pixels of row r
    //! in columns [0, c). Lets the fitness count a row interval in O(1).
    [[nodiscard]] const std::vector<std::int32_t>& row_prefix() const { return d_->row_prefix; }
    //! (H + 1) x (W + 1) summed-area table: integral()[r * (W + 1) + c] = obstacle pixels in
    //! rows [0, r) and columns [0, c). Counts any rectangle in O(1).
    [[nodiscard]] const std::vector<std::int32_t>& integral() const { return d_->integral; }
    //! Obstacle pixels in rows [y0, y1] and columns [x0, x1] (inclusive, inside the map).
    [[nodiscard]] std::int32_t count_in(int y0, int y1, int x0, int x1) const {
        const auto stride = static_cast<std::ptrdiff_t>(d_->width + 1);
        const std::int32_t* top = d_->integral.data() + y0 * stride;
        const std::int32_t* bottom = d_->integral.data() + (y1 + 1) * stride;
        return bottom[x1 + 1] - bottom[x0] - top[x1 + 1] + top[x0];
    }

    [[nodiscard]] std::int64_t obstacle_pixels() const { return d_->obstacle_pixels; }

   private:
    struct Data {
        const std::uint8_t* data = nullptr;
        int height = 0, width = 0;
        std::ptrdiff_t row_stride = 0;
        double resolution = 0.01;
        MapEdge edge = MapEdge::Obstacle;
        std::shared_ptr<const void> owner;
        std::vector<Obstacle> obstacles;
        std::vector<std::int32_t> labels;
        std::vector<float> distance;
        std::vector<std::int32_t> row_prefix;
        std::vector<std::int32_t> integral;
        std::int64_t obstacle_pixels = 0;
    };
    // Labels, obstacles, row counts and summed-area table of d's bitmap.
    static void analyse_components(Data& d);

    std::shared_ptr<const Data> d_;
    MapOrigin origin_;
};

namespace detail {
//! The distance map of ObstacleMap::distance() for the `height` x `width` bytes at `data`
//! (nonzero: obstacle), written to `out` (height * width floats, row-major). An exact integer transform (a pass along the columns, then the lower
//! envelope of parabolas along each row) whose floats are the square roots of the exact
//! squared distances; on maps too large for float to hold those exactly, it is
//! distance_map_reference.
void distance_map(const std::uint8_t* data, int height, int width, std::ptrdiff_t row_stride,
                  MapEdge edge, float* out);
//! The same by OpenCV's exact transform (cv::distanceTransform, DIST_MASK_PRECISE), which
//! distance_map reproduces bit for bit; kept for the tests and for the largest maps.
void distance_map_reference(const std::uint8_t* data, int height, int width,
                            std::ptrdiff_t row_stride, MapEdge edge, float* out);
//! True when every squared distance of a `height` x `width` map is exact in float: the
//! maps distance_map transforms itself.
[[nodiscard]] bool distance_map_exact_in_float(int height, int width);
//! Whether distance_map transforms this map itself, row by row: every squared distance is
//! exact in float and an obstacle pixel or the edge (MapEdge::Obstacle) gives distances.
[[nodiscard]] bool distance_map_by_rows(const std::uint8_t* data, int height, int width,
                                        std::ptrdiff_t row_stride, MapEdge edge);
//! Rows [first, last) of distance_map's floats, written to those rows of `out`, for a map of
//! distance_map_by_rows. Each band costs its rows' transform plus a pass over the other
//! rows' columns, and writes only its own rows, so bands may be transformed at once.
void distance_map_rows(const std::uint8_t* data, int height, int width,
                       std::ptrdiff_t row_stride, MapEdge edge, float* out, int first, int last);
}  // namespace detail

}  // namespace hpso
