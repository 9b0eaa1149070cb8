// Internal: connected components shared by the map and the segmentation, so both number
// obstacles identically. OpenCV stays inside cpp/src.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "hpso/map.hpp"

namespace cv {
class Mat;
}

namespace hpso::detail {

// 8-connected components of the nonzero pixels of `binary` (CV_8U). Fills `labels`
// (CV_32S, 0 background) and returns one Obstacle per component in label order.
std::vector<Obstacle> label_components(const cv::Mat& binary, cv::Mat& labels);

// The same for the height x width bytes at `data` (rows `row_stride` apart), into `labels`
// (height * width, row-major), which must hold zeros: only obstacle pixels are written.
// Numbers the components as cv::connectedComponentsWithStats does (8-connected): in the
// order of each one's first 2 x 2 block, blocks in raster order, with the same statistics
// and the same centroid doubles.
std::vector<Obstacle> label_components(const std::uint8_t* data, int height, int width,
                                       std::ptrdiff_t row_stride, std::int32_t* labels);

// cv::connectedComponentsWithStats's components of the same bytes, the reference of the
// above for the tests (`labels` need not hold zeros).
std::vector<Obstacle> label_components_reference(const std::uint8_t* data, int height, int width,
                                                 std::ptrdiff_t row_stride, std::int32_t* labels);

// The row prefix counts (height x (width + 1)) and the summed-area table ((height + 1) x
// (width + 1)) of ObstacleMap::row_prefix() and integral() for the nonzero bytes at `data`,
// written in full; returns the number of nonzero bytes.
std::int64_t count_tables(const std::uint8_t* data, int height, int width,
                          std::ptrdiff_t row_stride, std::int32_t* row_prefix,
                          std::int32_t* integral);

}  // namespace hpso::detail
