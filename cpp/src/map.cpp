// The obstacle map: components (cv::connectedComponentsWithStats, 8-connected), the
// Euclidean distance map (cv::distanceTransform, exact) and per-row prefix counts.
#include "hpso/map.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "components.hpp"
#include "hpso/limits.hpp"

namespace hpso {

void require_finite(double value, std::string_view name) {
    if (!std::isfinite(value)) {
        std::ostringstream os;
        os << name << " must be finite, got " << value;
        throw InvalidArgument(os.str());
    }
}

void require_non_negative(double value, std::string_view name, bool strict) {
    require_finite(value, name);
    if (strict ? !(value > 0.0) : !(value >= 0.0)) {
        std::ostringstream os;
        os << name << " must be " << (strict ? "> 0" : ">= 0") << ", got " << value;
        throw InvalidArgument(os.str());
    }
}

namespace detail {

std::vector<Obstacle> label_components(const cv::Mat& binary, cv::Mat& labels) {
    cv::Mat stats, centroids;
    const int count =
        cv::connectedComponentsWithStats(binary, labels, stats, centroids, 8, CV_32S);
    std::vector<Obstacle> obstacles;
    obstacles.reserve(static_cast<std::size_t>(count > 0 ? count - 1 : 0));
    for (int k = 1; k < count; ++k) {
        Obstacle o;
        o.label = k;
        o.area = stats.at<int>(k, cv::CC_STAT_AREA);
        o.centroid = Vec2(centroids.at<double>(k, 0), centroids.at<double>(k, 1));
        o.x = stats.at<int>(k, cv::CC_STAT_LEFT);
        o.y = stats.at<int>(k, cv::CC_STAT_TOP);
        o.width = stats.at<int>(k, cv::CC_STAT_WIDTH);
        o.height = stats.at<int>(k, cv::CC_STAT_HEIGHT);
        obstacles.push_back(o);
    }
    return obstacles;
}

}  // namespace detail

ObstacleMap::ObstacleMap(const std::uint8_t* data, int height, int width,
                         std::ptrdiff_t row_stride, double resolution,
                         std::shared_ptr<const void> owner, MapEdge edge) {
    if (data == nullptr) throw InvalidArgument("bitmap: null buffer");
    require_map_size(height, width, "bitmap");
    if (row_stride < width) throw InvalidArgument("bitmap: row stride shorter than a row");
    require_non_negative(resolution, "resolution", /*strict=*/true);

    auto d = std::make_shared<Data>();
    d->data = data;
    d->height = height;
    d->width = width;
    d->row_stride = row_stride;
    d->resolution = resolution;
    d->edge = edge;
    d->owner = std::move(owner);

    const std::size_t pixels = static_cast<std::size_t>(height) * static_cast<std::size_t>(width);
    // A read-only header over the caller's bytes; the binary copy is ours to hand to OpenCV.
    const cv::Mat view(height, width, CV_8U, const_cast<std::uint8_t*>(data),
                       static_cast<std::size_t>(row_stride));
    cv::Mat binary;
    cv::compare(view, 0, binary, cv::CMP_NE);  // 255 on obstacles

    // OpenCV labels straight into our buffer (a Mat of the output's size and type is kept).
    d->labels.resize(pixels);
    cv::Mat labels(height, width, CV_32S, d->labels.data());
    d->obstacles = detail::label_components(binary, labels);
    if (labels.ptr<std::int32_t>() != d->labels.data()) {
        d->labels.assign(labels.ptr<std::int32_t>(), labels.ptr<std::int32_t>() + pixels);
    }

    d->distance.resize(pixels);
    if (edge == MapEdge::Obstacle) {
        // The nearest pixel centre beyond the edge always lies in the ring one pixel wide
        // around the map, so the transform of the map framed by that ring is exact.
        cv::Mat framed;
        cv::copyMakeBorder(binary, framed, 1, 1, 1, 1, cv::BORDER_CONSTANT, cv::Scalar(255));
        cv::bitwise_not(framed, framed);
        cv::Mat dist;
        cv::distanceTransform(framed, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
        cv::Mat inner(height, width, CV_32F, d->distance.data());
        dist(cv::Rect(1, 1, width, height)).copyTo(inner);
    } else if (d->obstacles.empty()) {
        std::fill(d->distance.begin(), d->distance.end(), std::numeric_limits<float>::infinity());
    } else {
        cv::Mat free_pixels;
        cv::bitwise_not(binary, free_pixels);  // distanceTransform measures to zero pixels
        cv::Mat dist(height, width, CV_32F, d->distance.data());
        cv::distanceTransform(free_pixels, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
    }

    d->row_prefix.resize(static_cast<std::size_t>(height) * static_cast<std::size_t>(width + 1));
    std::int64_t total = 0;
    for (int r = 0; r < height; ++r) {
        const std::uint8_t* row = data + r * row_stride;
        std::int32_t* prefix = d->row_prefix.data() + static_cast<std::ptrdiff_t>(r) * (width + 1);
        prefix[0] = 0;
        for (int c = 0; c < width; ++c) prefix[c + 1] = prefix[c] + (row[c] != 0 ? 1 : 0);
        total += prefix[width];
    }
    d->obstacle_pixels = total;

    // Summed-area table over the prefix counts; int32 holds it since the map was checked
    // to have at most kMaxMapPixels pixels (static_assert in limits.hpp).
    const auto stride = static_cast<std::size_t>(width + 1);
    d->integral.assign(static_cast<std::size_t>(height + 1) * stride, 0);
    for (int r = 0; r < height; ++r) {
        const std::int32_t* prefix = d->row_prefix.data() + static_cast<std::ptrdiff_t>(r) * (width + 1);
        const std::int32_t* above = d->integral.data() + static_cast<std::size_t>(r) * stride;
        std::int32_t* below = d->integral.data() + static_cast<std::size_t>(r + 1) * stride;
        for (std::size_t c = 0; c < stride; ++c) below[c] = above[c] + prefix[c];
    }
    d_ = std::move(d);
}

ObstacleMap ObstacleMap::with_edge(MapEdge edge) const {
    if (edge == d_->edge) return *this;
    // From the labels, not the viewed buffer, which the caller may have written to since.
    std::vector<std::uint8_t> bitmap(d_->labels.size());
    std::transform(d_->labels.begin(), d_->labels.end(), bitmap.begin(),
                   [](std::int32_t label) { return static_cast<std::uint8_t>(label != 0); });
    return from_vector(std::move(bitmap), d_->height, d_->width, d_->resolution, edge)
        .with_origin(origin_);
}

ObstacleMap ObstacleMap::with_origin(const MapOrigin& origin) const {
    require_finite(origin.x, "origin x");
    require_finite(origin.y, "origin y");
    require_finite(origin.yaw, "origin yaw");
    ObstacleMap placed = *this;
    placed.origin_ = origin;
    return placed;
}

ObstacleMap ObstacleMap::from_vector(std::vector<std::uint8_t> bitmap, int height, int width,
                                     double resolution, MapEdge edge) {
    if (height < 1 || width < 1 ||
        bitmap.size() != static_cast<std::size_t>(height) * static_cast<std::size_t>(width)) {
        throw InvalidArgument("bitmap size does not match height x width");
    }
    auto owned = std::make_shared<std::vector<std::uint8_t>>(std::move(bitmap));
    const std::uint8_t* data = owned->data();
    return ObstacleMap(data, height, width, width, resolution, std::move(owned), edge);
}

}  // namespace hpso
