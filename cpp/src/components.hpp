// Internal: connected components shared by the map and the segmentation, so both number
// obstacles identically. OpenCV stays inside cpp/src.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "hpso/map.hpp"

namespace hpso::detail {

// 8-connected components of the nonzero pixels of `binary` (CV_8U). Fills `labels`
// (CV_32S, 0 background) and returns one Obstacle per component in label order.
std::vector<Obstacle> label_components(const cv::Mat& binary, cv::Mat& labels);

}  // namespace hpso::detail
