// Colour segmentation: HSV boxes per obstacle class, opening then closing per class, and
// a majority vote of classes per 8-connected obstacle.
#include "hpso/segmentation.hpp"

#include <array>
#include <opencv2/imgproc.hpp>

#include "components.hpp"
#include "hpso/limits.hpp"
#include "hpso/types.hpp"

namespace hpso {

std::vector<ColourClass> SegmentationConfig::fira_colours() {
    // OpenCV hue is degrees / 2. Green carpet sits near hue 60 and is never claimed.
    return {
        {ObstacleClass::Wall, {{100, 130, 120, 255, 60, 255}}},                      // blue
        {ObstacleClass::Gate, {{0, 8, 120, 255, 60, 255}, {170, 179, 120, 255, 60, 255}}},  // red
        {ObstacleClass::Hole, {{18, 35, 120, 255, 80, 255}}},                        // yellow
    };
}

namespace {
// Clean-up radii beyond this are no clean-up but erasure, and cost O(r^2) per pixel.
constexpr int kMaxRadius = 100;
}  // namespace

void SegmentationConfig::validate() const {
    if (open_radius < 0 || open_radius > kMaxRadius) {
        throw InvalidArgument("open_radius must be in [0, " + std::to_string(kMaxRadius) +
                              "], got " + std::to_string(open_radius));
    }
    if (close_radius < 0 || close_radius > kMaxRadius) {
        throw InvalidArgument("close_radius must be in [0, " + std::to_string(kMaxRadius) +
                              "], got " + std::to_string(close_radius));
    }
    if (min_area < 0) throw InvalidArgument("min_area must be >= 0");
    for (const auto& c : classes) {
        if (c.id == ObstacleClass::None) throw InvalidArgument("classes: id None is reserved");
        for (const auto& r : c.ranges) {
            const bool ok = 0 <= r.h_lo && r.h_lo <= r.h_hi && r.h_hi <= 179 && 0 <= r.s_lo &&
                            r.s_lo <= r.s_hi && r.s_hi <= 255 && 0 <= r.v_lo &&
                            r.v_lo <= r.v_hi && r.v_hi <= 255;
            if (!ok) {
                throw InvalidArgument("classes: HSV range of " + to_string(c.id) +
                                      " must have 0 <= lo <= hi <= 179 (H) / 255 (S, V)");
            }
        }
    }
}

std::string to_string(ObstacleClass id) {
    switch (id) {
        case ObstacleClass::None: return "none";
        case ObstacleClass::Wall: return "wall";
        case ObstacleClass::Gate: return "gate";
        case ObstacleClass::Hole: return "hole";
    }
    return "unknown";
}

SegmentationResult segment_colours(const std::uint8_t* bgr, int height, int width,
                                   std::ptrdiff_t row_stride, const SegmentationConfig& config) {
    config.validate();
    if (bgr == nullptr) throw InvalidArgument("image: null buffer");
    if (height < 1 || width < 1) throw InvalidArgument("image must not be empty");
    require_map_size(height, width, "image");
    if (row_stride < 3 * static_cast<std::ptrdiff_t>(width)) {
        throw InvalidArgument("image: row stride shorter than a row");
    }
    const cv::Mat image(height, width, CV_8UC3, const_cast<std::uint8_t*>(bgr),
                        static_cast<std::size_t>(row_stride));
    cv::Mat hsv;
    cv::cvtColor(image, hsv, cv::COLOR_BGR2HSV);

    auto kernel = [](int radius) {
        return cv::getStructuringElement(cv::MORPH_ELLIPSE,
                                         cv::Size(2 * radius + 1, 2 * radius + 1));
    };
    cv::Mat class_map = cv::Mat::zeros(height, width, CV_8U);
    cv::Mat selected, part;
    for (const ColourClass& c : config.classes) {
        selected = cv::Mat::zeros(height, width, CV_8U);
        for (const HsvRange& r : c.ranges) {
            cv::inRange(hsv, cv::Scalar(r.h_lo, r.s_lo, r.v_lo), cv::Scalar(r.h_hi, r.s_hi, r.v_hi),
                        part);
            selected |= part;
        }
        if (config.open_radius > 0) {
            cv::morphologyEx(selected, selected, cv::MORPH_OPEN, kernel(config.open_radius));
        }
        if (config.close_radius > 0) {
            cv::morphologyEx(selected, selected, cv::MORPH_CLOSE, kernel(config.close_radius));
        }
        // Earlier classes keep their pixels.
        selected.setTo(0, class_map != 0);
        class_map.setTo(static_cast<int>(c.id), selected);
    }

    cv::Mat binary = class_map != 0;
    cv::Mat labels;
    std::vector<Obstacle> obstacles = detail::label_components(binary, labels);
    if (config.min_area > 0) {
        bool dropped = false;
        for (const Obstacle& o : obstacles) {
            if (o.area < config.min_area) {
                class_map.setTo(0, labels == o.label);
                dropped = true;
            }
        }
        if (dropped) {
            binary = class_map != 0;
            obstacles = detail::label_components(binary, labels);
        }
    }

    SegmentationResult result;
    result.height = height;
    result.width = width;
    const auto pixels = static_cast<std::size_t>(height) * static_cast<std::size_t>(width);
    result.class_map.assign(class_map.data, class_map.data + pixels);
    result.mask.resize(pixels);
    for (std::size_t i = 0; i < pixels; ++i) result.mask[i] = result.class_map[i] != 0 ? 1 : 0;

    // Majority class per obstacle (ties go to the lower class id).
    std::vector<std::array<std::int64_t, 4>> votes(obstacles.size(), {0, 0, 0, 0});
    const auto* lab = labels.ptr<std::int32_t>();
    for (std::size_t i = 0; i < pixels; ++i) {
        if (lab[i] > 0) ++votes[static_cast<std::size_t>(lab[i] - 1)][result.class_map[i]];
    }
    result.obstacle_classes.reserve(obstacles.size());
    for (const auto& v : votes) {
        std::size_t best = 1;
        for (std::size_t k = 2; k < 4; ++k) {
            if (v[k] > v[best]) best = k;
        }
        result.obstacle_classes.push_back(static_cast<ObstacleClass>(best));
    }
    return result;
}

}  // namespace hpso
