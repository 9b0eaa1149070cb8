// Internal: the obstacle map's Euclidean distance transform and OpenCV's reference for it,
// shared by map.cpp and the C++ tests.
#pragma once

#include <cstddef>
#include <cstdint>

#include "hpso/map.hpp"

namespace hpso::detail {

//! The distance map of ObstacleMap::distance() for the `height` x `width` bytes at `data`
//! (nonzero: obstacle), written to `out` (height * width floats, row-major). An exact integer
//! transform (a pass along the columns, then the lower envelope of parabolas along each row)
//! whose floats are the square roots of the exact squared distances; on maps too large for
//! float to hold those exactly, it is distance_map_reference.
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

}  // namespace hpso::detail
