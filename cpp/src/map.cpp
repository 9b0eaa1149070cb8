// The obstacle map: components (8-connected, by runs, numbered as OpenCV does), the exact
// Euclidean distance map (an integer transform; cv::distanceTransform for the largest maps
// and as the reference), the per-row prefix counts and the summed-area table.
#include "hpso/map.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "components.hpp"
#include "distance_map.hpp"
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

std::vector<Obstacle> label_components_reference(const std::uint8_t* data, int height, int width,
                                                 std::ptrdiff_t row_stride, std::int32_t* labels) {
    const cv::Mat binary(height, width, CV_8U, const_cast<std::uint8_t*>(data),
                         static_cast<std::size_t>(row_stride));
    cv::Mat labelled(height, width, CV_32S, labels), stats, centroids;
    const int count =
        cv::connectedComponentsWithStats(binary, labelled, stats, centroids, 8, CV_32S);
    if (labelled.ptr<std::int32_t>() != labels) {
        labelled.copyTo(cv::Mat(height, width, CV_32S, labels));
    }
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

namespace {

// A run of obstacle pixels in one row: columns [begin, end).
struct PixelRun {
    int row = 0, begin = 0, end = 0;
};

// The runs of nonzero bytes of `row`, appended to `runs`; eight free bytes (one zero word)
// are skipped at once.
void find_runs(const std::uint8_t* row, int r, int width, std::vector<PixelRun>& runs) {
    int c = 0;
    while (c < width) {
        if (c + 8 <= width) {
            std::uint64_t word;
            std::memcpy(&word, row + c, sizeof word);
            if (word == 0) {
                c += 8;
                continue;
            }
        }
        if (row[c] == 0) {
            ++c;
            continue;
        }
        const int begin = c;
        while (c < width && row[c] != 0) ++c;
        runs.push_back({r, begin, c});
    }
}

// The root of run i's set, halving the path on the way.
std::int32_t find_root(std::vector<std::int32_t>& parent, std::int32_t i) {
    while (parent[static_cast<std::size_t>(i)] != i) {
        auto& up = parent[static_cast<std::size_t>(i)];
        up = parent[static_cast<std::size_t>(up)];
        i = up;
    }
    return i;
}

}  // namespace

std::vector<Obstacle> label_components(const std::uint8_t* data, int height, int width,
                                       std::ptrdiff_t row_stride, std::int32_t* labels) {
    // Runs joined to the touching runs of the row above (8-connected: overlapping or
    // meeting at a corner) in a union-find whose root is a set's first run.
    std::vector<PixelRun> runs;
    std::vector<std::int32_t> parent;
    std::vector<std::size_t> row_runs(static_cast<std::size_t>(height) + 1, 0);  // row r: from row_runs[r]
    std::size_t above = 0;  // the runs of the row above: [above, row_runs[r])
    for (int r = 0; r < height; ++r) {
        const std::size_t row_begin = runs.size();
        row_runs[static_cast<std::size_t>(r)] = row_begin;
        find_runs(data + r * row_stride, r, width, runs);
        std::size_t j = above;
        for (std::size_t i = row_begin; i < runs.size(); ++i) {
            const auto self = static_cast<std::int32_t>(i);
            parent.push_back(self);
            const PixelRun& run = runs[i];
            while (j < row_begin && runs[j].end < run.begin) ++j;
            for (std::size_t k = j; k < row_begin && runs[k].begin <= run.end; ++k) {
                const std::int32_t x = find_root(parent, self);
                const std::int32_t y = find_root(parent, static_cast<std::int32_t>(k));
                parent[static_cast<std::size_t>(std::max(x, y))] = std::min(x, y);
            }
        }
        above = row_begin;
    }
    row_runs[static_cast<std::size_t>(height)] = runs.size();
    // OpenCV's order: by each component's first 2 x 2 block, blocks in raster order. The
    // runs of each pair of rows, merged by their first pixels' blocks, visit the components'
    // first blocks in that order.
    std::vector<std::int32_t> label_of_run(runs.size(), 0);  // by root first, then by run
    std::int32_t count = 0;
    for (int r = 0; r < height; r += 2) {
        std::size_t i = row_runs[static_cast<std::size_t>(r)];
        const std::size_t i_end = row_runs[static_cast<std::size_t>(r) + 1];
        std::size_t j = i_end;
        const std::size_t j_end = row_runs[static_cast<std::size_t>(std::min(r + 2, height))];
        while (i < i_end || j < j_end) {
            const bool upper = j == j_end || (i < i_end && runs[i].begin / 2 <= runs[j].begin / 2);
            const std::size_t run = upper ? i++ : j++;
            auto& label = label_of_run[static_cast<std::size_t>(find_root(parent, static_cast<std::int32_t>(run)))];
            if (label == 0) label = ++count;
        }
    }
    for (std::size_t i = 0; i < runs.size(); ++i) {
        label_of_run[i] = label_of_run[static_cast<std::size_t>(find_root(parent, static_cast<std::int32_t>(i)))];
    }
    const auto components = static_cast<std::size_t>(count);
    // Labels and statistics; the centroid is each coordinate's integer sum over the area,
    // as OpenCV divides them.
    std::vector<Obstacle> obstacles(components);
    std::vector<std::uint64_t> sum_x(components, 0), sum_y(components, 0);
    std::vector<int> right(components, 0), bottom(components, 0);
    for (std::size_t k = 0; k < obstacles.size(); ++k) {
        obstacles[k].label = static_cast<int>(k + 1);
        obstacles[k].x = width;
        obstacles[k].y = height;
    }
    const auto w = static_cast<std::size_t>(width);
    for (std::size_t i = 0; i < runs.size(); ++i) {
        const PixelRun& run = runs[i];
        const std::int32_t label = label_of_run[i];
        std::fill(labels + static_cast<std::size_t>(run.row) * w + static_cast<std::size_t>(run.begin),
                  labels + static_cast<std::size_t>(run.row) * w + static_cast<std::size_t>(run.end),
                  label);
        const auto k = static_cast<std::size_t>(label - 1);
        Obstacle& o = obstacles[k];
        const auto length = static_cast<std::uint64_t>(run.end - run.begin);
        o.area += static_cast<std::int64_t>(length);
        o.x = std::min(o.x, run.begin);
        o.y = std::min(o.y, run.row);
        right[k] = std::max(right[k], run.end - 1);
        bottom[k] = std::max(bottom[k], run.row);
        sum_x[k] += length * static_cast<std::uint64_t>(run.begin + run.end - 1) / 2;
        sum_y[k] += length * static_cast<std::uint64_t>(run.row);
    }
    for (std::size_t k = 0; k < obstacles.size(); ++k) {
        Obstacle& o = obstacles[k];
        o.width = right[k] - o.x + 1;
        o.height = bottom[k] - o.y + 1;
        const auto area = static_cast<double>(o.area);
        o.centroid = Vec2(static_cast<double>(sum_x[k]) / area, static_cast<double>(sum_y[k]) / area);
    }
    return obstacles;
}

std::vector<Obstacle> label_components(const cv::Mat& binary, cv::Mat& labels) {
    labels.create(binary.rows, binary.cols, CV_32S);
    labels.setTo(0);
    return label_components(binary.ptr<std::uint8_t>(), binary.rows, binary.cols,
                            static_cast<std::ptrdiff_t>(binary.step[0]), labels.ptr<std::int32_t>());
}


std::int64_t count_tables(const std::uint8_t* data, int height, int width,
                          std::ptrdiff_t row_stride, std::int32_t* row_prefix,
                          std::int32_t* integral) {
    // One pass: each row's prefix counts, then that row of the summed-area table from the
    // row above. Runs of eight free bytes (one zero word) copy the running count. The
    // counts fit int32 since the map was checked to have at most kMaxMapPixels pixels
    // (static_assert in limits.hpp).
    const auto stride = static_cast<std::size_t>(width) + 1;
    const auto w = static_cast<std::size_t>(width);
    std::fill(integral, integral + stride, 0);
    std::int64_t total = 0;
    for (int r = 0; r < height; ++r) {
        const std::uint8_t* row = data + r * row_stride;
        std::int32_t* prefix = row_prefix + static_cast<std::size_t>(r) * stride;
        std::int32_t count = 0;
        prefix[0] = 0;
        std::size_t c = 0;
        for (; c + 8 <= w; c += 8) {
            std::uint64_t word;
            std::memcpy(&word, row + c, sizeof word);
            if (word == 0) {
                for (std::size_t i = 1; i <= 8; ++i) prefix[c + i] = count;
            } else {
                for (std::size_t i = 0; i < 8; ++i) {
                    count += row[c + i] != 0 ? 1 : 0;
                    prefix[c + i + 1] = count;
                }
            }
        }
        for (; c < w; ++c) {
            count += row[c] != 0 ? 1 : 0;
            prefix[c + 1] = count;
        }
        total += count;
        const std::int32_t* above = integral + static_cast<std::size_t>(r) * stride;
        std::int32_t* below = integral + static_cast<std::size_t>(r + 1) * stride;
        for (std::size_t i = 0; i < stride; ++i) below[i] = above[i] + prefix[i];
    }
    return total;
}


void distance_map_reference(const std::uint8_t* data, int height, int width,
                            std::ptrdiff_t row_stride, MapEdge edge, float* out) {
    const cv::Mat view(height, width, CV_8U, const_cast<std::uint8_t*>(data),
                       static_cast<std::size_t>(row_stride));
    cv::Mat result(height, width, CV_32F, out);
    if (edge == MapEdge::Obstacle) {
        // The nearest pixel centre beyond the edge always lies in the ring one pixel wide
        // around the map, so the transform of the map framed by that ring is exact.
        cv::Mat framed(height + 2, width + 2, CV_8U, cv::Scalar(0));
        cv::Mat interior = framed(cv::Rect(1, 1, width, height));
        cv::compare(view, 0, interior, cv::CMP_EQ);  // 255 on free pixels, written in place
        cv::Mat dist;
        cv::distanceTransform(framed, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
        dist(cv::Rect(1, 1, width, height)).copyTo(result);
    } else if (cv::countNonZero(view) == 0) {
        result.setTo(std::numeric_limits<float>::infinity());
    } else {
        cv::Mat free_pixels;
        cv::compare(view, 0, free_pixels, cv::CMP_EQ);  // the transform measures to zeros
        cv::distanceTransform(free_pixels, result, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
    }
}

namespace {

// A column distance meaning "no obstacle in this column", above any distance of a map
// distance_map transforms itself (those have fewer than 4096 rows).
constexpr std::uint16_t kNoObstacle = 0x7FFF;

// The distance transform along one row: out[x] = sqrt(min over sites i of (x - i)^2 + f[i])
// for x in [0, n), with a site at each column (f: its squared column distance) and, when
// framed, sites of f = 0 at columns -1 and n. The lower envelope of the parabolas
// (x - i)^2 + f[i] over the integer points, left to right (Meijster, Roerdink and
// Hesselink): hull entry k is the lowest parabola from column start[k] on. Every value is
// an integer below 2^31 (f < 2^30, n < 2^12), compared exactly.
class RowEnvelope {
   public:
    explicit RowEnvelope(int n)
        : column_(slots(n)), value_(slots(n)), start_(slots(n)), at_start_(slots(n)),
          owner_(slots(n)), reciprocal_(slots(n)) {
        for (std::size_t d = 1; d < reciprocal_.size(); ++d) {
            reciprocal_[d] = 1.0 / (2.0 * static_cast<double>(d));
        }
    }

    // `squared`: n ints of scratch.
    void transform(const std::int32_t* f, int n, bool framed, std::int32_t* squared, float* out) {
        top_ = 0;
        int u = 0;
        if (framed) {
            set(0, -1, 0, 0);
        } else {
            set(0, 0, f[0], 0);
            u = 1;
        }
        for (; u < n; ++u) add(u, f[u], n);
        if (framed) add(n, 0, n);
        // Each column's hull entry, the last k with start_[k] <= x (the starts increase): a
        // running maximum over the entries marked at their starts, with no branch per entry,
        // whose spans are only a few columns long on maps of many small obstacles.
        std::fill(owner_.begin(), owner_.begin() + n, 0);
        for (int k = 1; k <= top_; ++k) owner_[static_cast<std::size_t>(start_[k])] = k;
        std::int32_t k = 0;
        for (int x = 0; x < n; ++x) {
            k = std::max(k, owner_[static_cast<std::size_t>(x)]);
            const std::int32_t d = x - column_[k];
            squared[x] = d * d + value_[k];
        }
        for (int x = 0; x < n; ++x) out[x] = std::sqrt(static_cast<float>(squared[x]));
    }

   private:
    static std::size_t slots(int n) { return static_cast<std::size_t>(n) + 2; }

    void set(int k, std::int32_t column, std::int32_t value, std::int32_t start) {
        column_[k] = column;
        value_[k] = value;
        start_[k] = start;
        at_start_[k] = (start - column) * (start - column) + value;
    }

    // Adds the site at column u (value fu) to the hull.
    void add(std::int32_t u, std::int32_t fu, int n) {
        int top = top_;
        // Drop the sites that u beats where they begin: u beats them from there on.
        while (at_start_[top] > (start_[top] - u) * (start_[top] - u) + fu) {
            if (--top < 0) {
                set(0, u, fu, 0);
                top_ = 0;
                return;
            }
        }
        // u is lower than site i exactly for x > num / den, den = 2 (u - i): from
        // floor(num / den) + 1 on. (num + 1/2) / den lies at least 1 / (2 den) inside the
        // integers around it, far beyond the rounding of the double product, so its floor
        // is exact.
        const std::int32_t i = column_[top];
        const std::int32_t num = (u - i) * (u + i) + fu - value_[top];
        const double quotient = (static_cast<double>(num) + 0.5) * reciprocal_[u - i];
        const auto start = static_cast<std::int32_t>(std::floor(quotient)) + 1;
        if (start < n) set(++top, u, fu, start);
        top_ = top;
    }

    std::vector<std::int32_t> column_, value_, start_, at_start_;  // per hull entry
    std::vector<std::int32_t> owner_;  // per column: the entry that starts there, else 0
    std::vector<double> reciprocal_;                             // 1 / (2 d)
    int top_ = 0;
};

bool any_nonzero(const std::uint8_t* data, int height, int width, std::ptrdiff_t row_stride) {
    for (int r = 0; r < height; ++r) {
        const std::uint8_t* row = data + r * row_stride;
        if (std::any_of(row, row + width, [](std::uint8_t v) { return v != 0; })) return true;
    }
    return false;
}

}  // namespace

bool distance_map_exact_in_float(int height, int width) {
    // Every squared distance is below (H + 1)^2 + (W + 1)^2; below 2^24 float holds each
    // exactly, and there OpenCV's float transform gives the exact distances too.
    const std::int64_t h = std::int64_t{height} + 1, w = std::int64_t{width} + 1;
    return h * h + w * w < (std::int64_t{1} << 24);
}

bool distance_map_by_rows(const std::uint8_t* data, int height, int width,
                          std::ptrdiff_t row_stride, MapEdge edge) {
    return distance_map_exact_in_float(height, width) &&
           (edge == MapEdge::Obstacle || any_nonzero(data, height, width, row_stride));
}

void distance_map_rows(const std::uint8_t* data, int height, int width,
                       std::ptrdiff_t row_stride, MapEdge edge, float* out, int first, int last) {
    const bool framed = edge == MapEdge::Obstacle;
    const std::uint16_t beyond = framed ? 1 : kNoObstacle;  // from the rows beyond the edge
    const auto w = static_cast<std::size_t>(width);
    // Downwards to the band's last row: the distance to the nearest obstacle above (or at)
    // each pixel in its column, kept for the band's rows. Each running distance starts one
    // step short of `beyond`, so that the first row sees `beyond`.
    std::vector<std::uint16_t> running(w, static_cast<std::uint16_t>(beyond - 1));
    // Moves the running distances on to row r: 0 on its obstacle pixels, one more elsewhere.
    auto advance = [&running, data, row_stride, w](int r) {
        const std::uint8_t* row = data + r * row_stride;
        for (std::size_t c = 0; c < w; ++c) {
            const std::uint16_t next = std::min<std::uint16_t>(running[c] + 1, kNoObstacle);
            running[c] = row[c] != 0 ? 0 : next;
        }
    };
    for (int r = 0; r < first; ++r) advance(r);
    const auto band = static_cast<std::size_t>(last - first);
    std::unique_ptr<std::uint16_t[]> above(new std::uint16_t[band * w]);
    for (int r = first; r < last; ++r) {
        const std::uint8_t* row = data + r * row_stride;
        std::uint16_t* up = above.get() + static_cast<std::size_t>(r - first) * w;
        const std::uint16_t* prev = r > first ? up - w : running.data();
        for (std::size_t c = 0; c < w; ++c) {
            const std::uint16_t next = std::min<std::uint16_t>(prev[c] + 1, kNoObstacle);
            up[c] = row[c] != 0 ? 0 : next;
        }
    }
    // Upwards from the map's last row: the nearest obstacle below, then on the band's rows
    // the squared column distance and the row pass.
    std::fill(running.begin(), running.end(), static_cast<std::uint16_t>(beyond - 1));
    for (int r = height - 1; r >= last; --r) advance(r);
    std::vector<std::int32_t> column(w), squared(w);
    RowEnvelope envelope(width);
    for (int r = last - 1; r >= first; --r) {
        const std::uint8_t* row = data + r * row_stride;
        const std::uint16_t* up = above.get() + static_cast<std::size_t>(r - first) * w;
        std::uint16_t* down = running.data();
        std::int32_t* f = column.data();
        for (std::size_t c = 0; c < w; ++c) {
            const std::uint16_t next = std::min<std::uint16_t>(down[c] + 1, kNoObstacle);
            down[c] = row[c] != 0 ? 0 : next;
            const std::int32_t g = std::min(up[c], down[c]);
            f[c] = g * g;
        }
        envelope.transform(f, width, framed, squared.data(), out + static_cast<std::size_t>(r) * w);
    }
}

namespace {

// distance_map for a map that distance_map_by_rows turned down: one without any obstacle
// (MapEdge::Free) when its distances are exact in float, else OpenCV's transform.
void distance_map_not_by_rows(const std::uint8_t* data, int height, int width,
                              std::ptrdiff_t row_stride, MapEdge edge, float* out) {
    if (edge == MapEdge::Free && distance_map_exact_in_float(height, width)) {
        const auto pixels = static_cast<std::size_t>(height) * static_cast<std::size_t>(width);
        std::fill(out, out + pixels, std::numeric_limits<float>::infinity());
    } else {
        distance_map_reference(data, height, width, row_stride, edge, out);
    }
}

}  // namespace

void distance_map(const std::uint8_t* data, int height, int width, std::ptrdiff_t row_stride,
                  MapEdge edge, float* out) {
    if (distance_map_by_rows(data, height, width, row_stride, edge)) {
        distance_map_rows(data, height, width, row_stride, edge, out, 0, height);
    } else {
        distance_map_not_by_rows(data, height, width, row_stride, edge, out);
    }
}

}  // namespace detail

void ObstacleMap::analyse_components(Data& d) {
    const std::size_t pixels = static_cast<std::size_t>(d.height) * static_cast<std::size_t>(d.width);
    d.labels.resize(pixels);  // zeros: the labelling writes the obstacle pixels only
    d.obstacles = detail::label_components(d.data, d.height, d.width, d.row_stride, d.labels.data());
    const auto stride = static_cast<std::size_t>(d.width) + 1;
    d.row_prefix.resize(static_cast<std::size_t>(d.height) * stride);
    d.integral.resize((static_cast<std::size_t>(d.height) + 1) * stride);
    d.obstacle_pixels = detail::count_tables(d.data, d.height, d.width, d.row_stride,
                                             d.row_prefix.data(), d.integral.data());
}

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
    // The components with the count tables, and the distance map, are independent: two tasks
    // that OpenCV's thread pool may run at once, each writing only its own members and rows,
    // so the results never depend on it. The components and tables (by runs) cost 30-75 % of
    // the transform's instructions (callgrind, per map: 3.0 M with the zeroed labels and
    // tables against 10.6 M on the default field, 25.3 M against 34.5 M on 512 x 512 noise),
    // so the first task also transforms the top fifth of the rows (a third would make the
    // noise map's first task the longer by 14 %); on maps of 2^21 pixels or more, where both
    // tasks wait on memory, a split made the 2000 x 2000 walls map's analysis slower (39.5
    // against 36.5 ms, with OpenCV's labelling), so there the transform stays whole.
    const bool by_rows = detail::distance_map_by_rows(data, height, width, row_stride, edge);
    const int split = by_rows && pixels < (std::size_t{1} << 21) ? height / 5 : 0;
    // Both tasks write the distance map's rows when it is split; else the second task
    // allocates it, beside the components.
    if (split > 0) d->distance.resize(pixels);
    cv::parallel_for_(
        cv::Range(0, 2),
        [&](const cv::Range& tasks) {
            for (int task = tasks.start; task < tasks.end; ++task) {
                if (task == 0) {
                    analyse_components(*d);
                    if (split > 0) {
                        detail::distance_map_rows(data, height, width, row_stride, edge,
                                                  d->distance.data(), 0, split);
                    }
                } else {
                    if (split == 0) d->distance.resize(pixels);
                    if (by_rows) {
                        detail::distance_map_rows(data, height, width, row_stride, edge,
                                                  d->distance.data(), split, height);
                    } else {
                        detail::distance_map_not_by_rows(data, height, width, row_stride,
                                                         edge, d->distance.data());
                    }
                }
            }
        },
        2);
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
