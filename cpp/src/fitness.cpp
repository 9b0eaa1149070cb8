// Path fitness, paper eqs. 15-17 (see fitness.hpp for the reading used).
//
// The safety region of a polyline is a union of capsules (a segment grown by r = w / 2).
// Each capsule meets a pixel row in one interval, found in closed form; per row the
// intervals of all capsules are merged, and the obstacle pixels of each merged interval
// come from the map's per-row prefix counts in O(1). So one evaluation costs
// O(rows spanned x segments) and touches no pixel outside the region's rows.
#include "hpso/fitness.hpp"
#include "hpso/limits.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <system_error>
#include <thread>
#include <utility>

namespace hpso {

void FitnessConfig::validate() const {
    require_non_negative(k_touch, "k_touch");
    require_non_negative(k_clear, "k_clear");
    require_non_negative(k_bias, "k_bias");
    require_non_negative(vertex_weight, "vertex_weight");
    require_non_negative(sigma_per_segment, "sigma_per_segment", /*strict=*/true);
    // Eq. 17's promise that fitness > K_Bias means collision free, which the planners and
    // the lazy scoring rely on, needs touching paths to score at most K_Bias ...
    if (!(k_touch <= k_bias)) {
        throw InvalidArgument("k_touch (" + std::to_string(k_touch) +
                              ") must not exceed k_bias (" + std::to_string(k_bias) + ")");
    }
    // ... and a vertex on an obstacle to weigh at least as much as any obstacle pixel (so
    // that T >= 1 whenever anything touches).
    if (!(vertex_weight >= 1.0)) {
        throw InvalidArgument("vertex_weight must be >= 1, got " + std::to_string(vertex_weight));
    }
}

namespace {

// Half the diagonal of a pixel, plus a margin for the float32 distance map: a point q is
// at least D(round(q)) - kPixelSlack from every obstacle pixel centre.
constexpr double kPixelSlack = 0.70710678118654757 + 1e-3;
// The shortest stretch the sphere tracing certifies clear; nearer to an obstacle the path
// is counted exactly instead.
constexpr double kMinCertifiedStep = 1e-3;

// The pixels whose distance does not certify every point rounding to them clear of the
// safety disc of radius r are those below this threshold: a point q is at least
// D(p) - kPixelSlack from every obstacle pixel centre when it rounds to pixel p, so D(p) >=
// r + kPixelSlack + kMinCertifiedStep (a hair more, for the float comparison) certifies.
float certified_distance(double r) {
    return static_cast<float>((r + kPixelSlack + kMinCertifiedStep) * (1.0 + 1e-6));
}

// The sphere tracing reads the free reach v = D(p) - kPixelSlack - r of a pixel p (how far
// a point rounding to p may move and keep its safety disc off obstacles) from one byte per
// pixel, a lower bound of v: code 0 when v <= -2 kPixelSlack (then the pixel nearest p
// surely lies in the safety region of every point rounding to p), 1 for the other v below
// kMinCertifiedStep, 2 for v in [kMinCertifiedStep, 2^-5), and from 3 on the float v rounded
// down to 4 mantissa bits (steps of at most 1/16 of the value) from 2^-5 up to about 1700 px,
// where the codes end. A byte keeps the lookups of a whole swarm in the core's cache; the
// lower bound only shortens steps, so what is counted stays the same.
constexpr int kReachTouching = 0, kReachUncertified = 1, kReachFirstCertified = 2;
constexpr std::uint32_t kReachBinadeBits = (127u - 5u) << 4;  // 2^-5's exponent, 4 mantissa bits

std::uint8_t reach_code(double v) {
    if (v + 2.0 * kPixelSlack <= 0.0) return kReachTouching;
    if (!(v >= kMinCertifiedStep)) return kReachUncertified;
    const float f = static_cast<float>(v);  // positive: v >= kMinCertifiedStep
    std::uint32_t bits = 0;
    std::memcpy(&bits, &f, sizeof bits);
    bits -= static_cast<double>(f) > v ? 1u : 0u;  // rounded down: the next float toward 0
    const std::uint32_t top = bits >> 19;  // exponent and the 4 leading mantissa bits
    if (top < kReachBinadeBits) return kReachFirstCertified;
    return static_cast<std::uint8_t>(std::min<std::uint32_t>(255, 3 + (top - kReachBinadeBits)));
}

// The lower bound of v that code stands for (codes >= kReachFirstCertified).
std::array<double, 256> reach_levels() {
    std::array<double, 256> levels{};
    levels[kReachTouching] = -std::numeric_limits<double>::infinity();
    levels[kReachUncertified] = -std::numeric_limits<double>::infinity();
    levels[kReachFirstCertified] = kMinCertifiedStep;
    for (std::uint32_t code = 3; code < 256; ++code) {
        const std::uint32_t bits = (kReachBinadeBits + (code - 3)) << 19;
        float f = 0.0f;
        std::memcpy(&f, &bits, sizeof f);
        levels[code] = f;
    }
    return levels;
}

// The reach codes of a run of distances. The code is a non-decreasing function of the
// distance (reach_code of v, v = D - kPixelSlack - r rounded at each step, both monotone), so
// every distance between two that gave code c gives c: the coder remembers the least and the
// greatest distance seen with each code, and a distance inside the range of the last code
// given takes that code without a call (across calls; distance maps change slowly along a
// row). Ranges are kept as float bit patterns, whose order is the values' from +0 to +inf;
// other patterns (negative, NaN) never join one. A distance outside the range is looked up
// in a small table of the codes of recent distances (a distance map holds few distinct
// values, the distances between pixel centres), by its bit pattern, before a call.
class ReachCoder {
   public:
    explicit ReachCoder(double r) : r_(r) {
        // Every slot starts as the pattern kEmpty with its own code, so a lookup is exact
        // from the start.
        recent_bits_.fill(kEmpty);
        recent_codes_.fill(code_of(kEmpty));
    }
    //! Writes the codes of `count` distances to `codes` and, in the same pass, the running
    //! count of the distances below `certified` (positive, or +inf), from `so_far` on, to
    //! `counts`: a distance is below it unless its pattern lies in [the pattern of
    //! `certified`, +inf], which one unsigned comparison tells.
    void code(const float* distance, std::size_t count, std::uint8_t* codes, float certified,
              std::uint16_t so_far, std::uint16_t* counts) {
        std::uint32_t certified_bits = 0;
        std::memcpy(&certified_bits, &certified, sizeof certified_bits);
        const std::uint32_t certified_span = kPositiveInfinityBits - certified_bits;
        // In locals: the stores through `codes` could alias the members.
        std::uint32_t first = first_, size = size_;
        std::uint8_t last_code = last_code_;
        for (std::size_t i = 0; i < count; ++i) {
            std::uint32_t bits = 0;
            std::memcpy(&bits, distance + i, sizeof bits);
            const bool below = bits - certified_bits > certified_span;
            so_far = static_cast<std::uint16_t>(so_far + (below ? 1 : 0));
            counts[i] = so_far;
            if (bits - first >= size) {  // outside the last code's range
                const std::size_t slot = (bits * 2654435761u) >> (32 - kRecentBits);
                if (recent_bits_[slot] == bits) {
                    // Coded before, so already inside its code's range (when it can be).
                    last_code = recent_codes_[slot];
                } else {
                    last_code = code_of(bits);
                    recent_bits_[slot] = bits;
                    recent_codes_[slot] = last_code;
                    if (bits <= kPositiveInfinityBits) seen_[last_code].add(bits);
                }
                first = seen_[last_code].first;
                size = seen_[last_code].size;
            }
            codes[i] = last_code;
        }
        first_ = first;
        size_ = size;
        last_code_ = last_code;
    }

   private:
    static constexpr std::uint32_t kPositiveInfinityBits = 0x7f800000u;
    static constexpr std::uint32_t kEmpty = 0xffffffffu;  // a NaN pattern
    static constexpr int kRecentBits = 12;
    struct Range {  // bit patterns [first, first + size); empty until one is added
        std::uint32_t first = 0, size = 0;
        void add(std::uint32_t bits) {
            if (size == 0) {
                first = bits;
                size = 1;
            } else if (bits < first) {
                size += first - bits;
                first = bits;
            } else if (bits - first >= size) {
                size = bits - first + 1;
            }
        }
    };
    [[nodiscard]] std::uint8_t code_of(std::uint32_t bits) const {
        float d = 0.0f;
        std::memcpy(&d, &bits, sizeof d);
        return reach_code(static_cast<double>(d) - kPixelSlack - r_);
    }
    double r_;
    std::array<Range, 256> seen_{};
    std::array<std::uint32_t, std::size_t{1} << kRecentBits> recent_bits_;
    std::array<std::uint8_t, std::size_t{1} << kRecentBits> recent_codes_;
    std::uint32_t first_ = 0, size_ = 0;  // the last code's range: [first_, first_ + size_)
    std::uint8_t last_code_ = 0;
};

// The `count` bytes at `flags` (each 0 or 1) as bits, flag k at bit k % 64 of word k / 64;
// the bytes after the last are read as 0 up to the next multiple of 64 (the caller keeps
// them so). Eight flags at a time: read as a little-endian word, flag j at bit 8 j, one
// multiplication moves flag j to bit 56 + j without carries (the products' bits are
// distinct), so the top byte holds the eight.
void pack_bits(const std::uint8_t* flags, std::int64_t count, std::uint64_t* words) {
    for (std::int64_t base = 0; base < count; base += 64) {
        std::uint64_t word = 0;
        for (int byte = 0; byte < 8; ++byte) {
            const std::uint8_t* f = flags + base + 8 * byte;
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
            std::uint64_t eight = 0;
            std::memcpy(&eight, f, sizeof eight);
            const std::uint64_t bits = (eight * 0x0102040810204080ull) >> 56;
#else
            const auto bits = static_cast<std::uint64_t>(
                f[0] | (f[1] << 1) | (f[2] << 2) | (f[3] << 3) | (f[4] << 4) | (f[5] << 5) |
                (f[6] << 6) | (f[7] << 7));
#endif
            word |= bits << (8 * byte);
        }
        words[base / 64] = word;
    }
}

}  // namespace

FitnessEvaluator::FitnessEvaluator(ObstacleMap map, double safety_width, FitnessConfig config)
    : map_(std::move(map)), radius_(0.5 * safety_width), config_(config) {
    require_non_negative(safety_width, "safety_width");
    config_.validate();
    const std::int64_t h = map_.height(), w = map_.width();
    if (map_.edge() == MapEdge::Obstacle) {
        // Two pixels beyond r, so that the slack of the counting's bounding boxes stays
        // inside; at most kMaxEdgeFrame (a region reaching farther touches anyway, and T
        // then counts the pixels beyond the edge that far out).
        frame_ = static_cast<int>(std::min(std::ceil(radius_) + 2.0, double{kMaxEdgeFrame}));
        require_map_size(h + 2 * frame_, w + 2 * frame_,
                         "the map framed by the safety radius beyond its edge");
    }
    const std::int64_t f = frame_, height = h + 2 * f, width = w + 2 * f;
    const auto stride = static_cast<std::size_t>(width) + 1;
    auto grid = std::make_shared<CountGrid>();
    grid->height = static_cast<int>(height);
    grid->width = static_cast<int>(width);
    if (f > 0) {
        grid->framed_row_prefix.resize(static_cast<std::size_t>(height) * stride);
        grid->framed_integral.resize(static_cast<std::size_t>(height + 1) * stride);
        std::fill_n(grid->framed_integral.begin(), stride, 0);
        grid->row_prefix = grid->framed_row_prefix.data();
        grid->integral = grid->framed_integral.data();
    } else {
        grid->row_prefix = map_.row_prefix().data();
        grid->integral = map_.integral().data();
    }
    grid->uncertified.resize(static_cast<std::size_t>(height + 1) * stride);
    std::fill_n(grid->uncertified.begin(), stride, std::uint16_t{0});
    grid->reach.resize(static_cast<std::size_t>(height) * static_cast<std::size_t>(width));
    grid->obstacle_words = (static_cast<std::size_t>(w) + 63) / 64;
    grid->obstacle_bits.assign(grid->obstacle_words * static_cast<std::size_t>(h), 0);

    // One pass over the rows of the grid the count reads, each row's tables from the map's
    // distances and prefix counts. The map's distances already measure to the ring just
    // beyond its edge, which holds the nearest frame pixel of every map pixel: inside the
    // frame the grid's distances are the map's, on the frame (obstacle pixels) 0. So the
    // frame's pixels are counted, never certified, and have one reach code.
    const float certified = certified_distance(radius_);
    ReachCoder coder(radius_);
    const std::uint8_t frame_code = reach_code(0.0 - kPixelSlack - radius_);
    const float* distance = map_.distance().data();
    const std::int32_t* map_prefix = map_.row_prefix().data();
    std::vector<std::uint16_t> run(stride, 0);  // the row's uncertified pixels, prefix counts
    std::vector<std::uint8_t> obstacle(static_cast<std::size_t>(w) + 64, 0);  // the row's, 0 or 1
    for (std::int64_t y = 0; y < height; ++y) {
        const std::int64_t my = y - f;
        const bool inside = my >= 0 && my < h;
        std::uint8_t* codes = grid->reach.data() + static_cast<std::size_t>(y * width);
        if (!inside) {
            for (std::size_t x = 0; x < stride; ++x) run[x] = static_cast<std::uint16_t>(x);
            std::fill_n(codes, width, frame_code);
        } else {
            const float* row = distance + my * w;
            for (std::int64_t x = 1; x <= f; ++x) run[static_cast<std::size_t>(x)] = static_cast<std::uint16_t>(x);
            std::fill_n(codes, f, frame_code);
            coder.code(row, static_cast<std::size_t>(w), codes + f, certified,
                       static_cast<std::uint16_t>(f), run.data() + f + 1);
            std::fill_n(codes + f + w, f, frame_code);
            for (std::size_t x = static_cast<std::size_t>(f + w) + 1; x < stride; ++x) {
                run[x] = static_cast<std::uint16_t>(run[x - 1] + 1);
            }
            const std::int32_t* source = map_prefix + my * (w + 1);
            for (std::int64_t x = 0; x < w; ++x) {
                obstacle[static_cast<std::size_t>(x)] = source[x + 1] != source[x] ? 1 : 0;
            }
            pack_bits(obstacle.data(), w,
                      grid->obstacle_bits.data() +
                          static_cast<std::size_t>(my) * grid->obstacle_words);
        }
        const std::uint16_t* unc_above = grid->uncertified.data() + static_cast<std::size_t>(y) * stride;
        std::uint16_t* unc_below = grid->uncertified.data() + static_cast<std::size_t>(y + 1) * stride;
        for (std::size_t x = 0; x < stride; ++x) unc_below[x] = static_cast<std::uint16_t>(unc_above[x] + run[x]);
        if (f == 0) continue;
        // The framed rows' prefix counts are the map's, shifted by the frame's pixels on
        // their left; the frame's rows are all obstacle.
        std::int32_t* prefix = grid->framed_row_prefix.data() + static_cast<std::size_t>(y) * stride;
        if (!inside) {
            for (std::int64_t x = 0; x <= width; ++x) prefix[x] = static_cast<std::int32_t>(x);
        } else {
            const std::int32_t* source = map_prefix + my * (w + 1);
            for (std::int64_t x = 0; x < f; ++x) prefix[x] = static_cast<std::int32_t>(x);
            const auto left = static_cast<std::int32_t>(f);
            for (std::int64_t x = 0; x <= w; ++x) prefix[f + x] = left + source[x];
            const std::int32_t inner = prefix[f + w];
            for (std::int64_t x = 1; x <= f; ++x) prefix[f + w + x] = inner + static_cast<std::int32_t>(x);
        }
        const std::int32_t* above = grid->framed_integral.data() + static_cast<std::size_t>(y) * stride;
        std::int32_t* below = grid->framed_integral.data() + static_cast<std::size_t>(y + 1) * stride;
        for (std::size_t x = 0; x < stride; ++x) below[x] = above[x] + prefix[x];
    }
    grid_ = std::move(grid);
}

void FitnessEvaluator::check_path(const Eigen::Ref<const PathPoints>& path) const {
    if (path.rows() < 2) {
        throw InvalidArgument("path must have at least 2 vertices, got " +
                              std::to_string(path.rows()));
    }
    // Fast pass: every comparison fails on NaN, so this accepts finite in-map vertices only.
    const double max_x = map_.width() - 1.0, max_y = map_.height() - 1.0;
    bool inside = true;
    for (Eigen::Index i = 0; i < path.rows(); ++i) {
        const double x = path(i, 0), y = path(i, 1);
        inside &= x >= 0.0 && x <= max_x && y >= 0.0 && y <= max_y;
    }
    if (inside) return;
    for (Eigen::Index i = 0; i < path.rows(); ++i) {
        const Vec2 p = path.row(i).transpose();
        if (!std::isfinite(p.x()) || !std::isfinite(p.y())) {
            throw InvalidArgument("path vertex " + std::to_string(i) + " is not finite");
        }
        if (!map_.contains(p)) {
            throw InvalidArgument("path vertex " + std::to_string(i) + " (" +
                                  std::to_string(p.x()) + ", " + std::to_string(p.y()) +
                                  ") lies outside the map [0, " +
                                  std::to_string(map_.width() - 1) + "] x [0, " +
                                  std::to_string(map_.height() - 1) + "]");
        }
    }
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Grows [lo, hi] by the chord of the disc of radius^2 r2 at c on the row y.
inline void add_disc(const Vec2& c, double r2, double y, double& lo, double& hi) {
    const double dy = y - c.y();
    const double h2 = r2 - dy * dy;
    if (h2 >= 0.0) {
        const double h = std::sqrt(h2);
        lo = std::min(lo, c.x() - h);
        hi = std::max(hi, c.x() + h);
    }
}

// Whether q lies within r (r2 = r^2) of the segment p0 + t d, t in [0, 1], len2 = |d|^2,
// boundary included: the test that defines the safety region. Written without a division
// (the sign of the projection, then the squared cross product against r^2 |d|^2), so that it
// is exact whenever the products are, as with small integer or dyadic coordinates: a pixel
// centre on a segment is then found even at r = 0.
inline bool within_segment(const Vec2& q, const Vec2& p0, const Vec2& d, double len2,
                           double r2) {
    const double ex = q.x() - p0.x(), ey = q.y() - p0.y();
    const double dot = ex * d.x() + ey * d.y();
    if (dot <= 0.0) return ex * ex + ey * ey <= r2;
    if (dot >= len2) {
        const double fx = ex - d.x(), fy = ey - d.y();
        return fx * fx + fy * fy <= r2;
    }
    // Along an axis the distance is a coordinate difference, exact for any coordinates, so
    // that the parts of an axis-parallel segment (such as a map edge) agree with it exactly.
    if (d.x() == 0.0) return ex * ex <= r2;
    if (d.y() == 0.0) return ey * ey <= r2;
    const double c = ex * d.y() - ey * d.x();
    return c * c <= r2 * len2;
}

// An index bound computed in floating point, clamped to [lo, hi] before the cast, so that a
// huge safety radius or an infinite chord cannot overflow the int. Two selects, no branch.
inline int clamped_index(double v, int lo, int hi) {
    const double clamped = std::min(std::max(v, static_cast<double>(lo)), static_cast<double>(hi));
    return static_cast<int>(clamped);
}

}  // namespace

namespace {

// Pixels added to each side of a counted part's bounding box, so that rounding in the part's
// end points cannot drop a row or column that holds a pixel of the region.
constexpr double kBoxSlack = 1e-6;
// A row span's end this close to a pixel centre (relative to the coordinates' size) is
// settled by within_segment instead of by the rounded end.
constexpr double kSpanSlack = 1e-9;
// The shortest stretch (pixels) the box test beside an obstacle keeps trying after failures.
constexpr double kLeastProbe = 1.0;
// The most points per segment that the search for a sure touch looks up.
constexpr double kMostScanPoints = 32.0;

using Capsule = FitnessWorkspace::Capsule;
using RowSpan = FitnessWorkspace::RowSpan;

// The capsule of the segment p0 -> p1 that counts the part a -> b of it: rows and columns
// come from the part, the geometry of each row's span from the whole segment (its pixels
// within r are all in the region, so counting them there is exact whichever part covers them).
Capsule make_capsule(const Vec2& p0, const Vec2& p1, const Vec2& a, const Vec2& b, double r,
                     int height, int width) {
    Capsule c;
    c.p0 = p0;
    c.p1 = p1;
    c.d = p1 - p0;
    c.len2 = c.d.squaredNorm();
    c.len = std::sqrt(c.len2);
    const double dx = c.d.x(), dy = c.d.y();
    if (dx != 0.0) {
        // 0 <= d.(p - p0) <= |d|^2 on the row: e_x between -dy e / dx and (|d|^2 - dy e) / dx.
        c.t_slope = -dy / dx;
        const double across = c.len2 / dx;
        c.t_lo = std::min(0.0, across);
        c.t_hi = std::max(0.0, across);
        if (dy != 0.0) {
            // |d x (p - p0)| <= r |d|: e_x within r |d| / |dy| of dx e / dy.
            c.u_slope = dx / dy;
            c.u_half = std::abs(r * c.len / dy);
            c.sloped = c.len2 > 0.0;
        }
    }
    const double reach = r + kBoxSlack;
    c.row_lo = clamped_index(std::ceil(std::min(a.y(), b.y()) - reach), 0, height);
    c.row_hi = clamped_index(std::floor(std::max(a.y(), b.y()) + reach), -1, height - 1);
    c.col_lo = clamped_index(std::ceil(std::min(a.x(), b.x()) - reach), 0, width);
    c.col_hi = clamped_index(std::floor(std::max(a.x(), b.x()) + reach), -1, width - 1);
    return c;
}

// The first pixel column at or right of the span's left end `lo` (rounded, so within
// kSpanSlack of a pixel centre that centre is tested exactly), and likewise the last one at
// or left of `hi`. One ceil or floor each, as a plain rounding would take.
inline long span_first(const Capsule& c, double r2, double y, double lo) {
    const double up = std::ceil(lo);
    const double gap = up - lo, slack = kSpanSlack * (1.0 + std::abs(lo));
    if (gap > slack && gap < 1.0 - slack) return static_cast<long>(up);
    const double k = gap <= slack ? up : up - 1.0;  // the pixel centre within the slack
    return static_cast<long>(k) + (within_segment(Vec2(k, y), c.p0, c.d, c.len2, r2) ? 0 : 1);
}
inline long span_last(const Capsule& c, double r2, double y, double hi) {
    const double down = std::floor(hi);
    const double gap = hi - down, slack = kSpanSlack * (1.0 + std::abs(hi));
    if (gap > slack && gap < 1.0 - slack) return static_cast<long>(down);
    const double k = gap <= slack ? down : down + 1.0;
    return static_cast<long>(k) - (within_segment(Vec2(k, y), c.p0, c.d, c.len2, r2) ? 0 : 1);
}

// The columns [c0, c1] of row y inside the capsule; false when the row misses it. Inlined
// into the rows' loops, which call it once a row.
[[gnu::always_inline]] inline bool capsule_row_span(const Capsule& c, double r, double y,
                                                    int width, int& c0, int& c1) {
    const double r2 = r * r;
    if (c.sloped) {
        // Most rows of a sloped capsule lie beyond both end discs' reach, inside the map,
        // and meet both slabs: their span is the slabs' intersection alone. Computed with the
        // same operations as the general case below, so with the same bits; any other row
        // takes the general case.
        const double e0 = y - c.p0.y(), e1 = y - c.p1.y();
        if (!(r2 - e0 * e0 >= 0.0) && !(r2 - e1 * e1 >= 0.0)) {
            const double base = c.t_slope * e0, middle = c.u_slope * e0;
            const double a_lo = std::max(base + c.t_lo, middle - c.u_half);
            const double a_hi = std::min(base + c.t_hi, middle + c.u_half);
            if (a_lo <= a_hi) {
                const double lo = c.p0.x() + a_lo, hi = c.p0.x() + a_hi;
                if (lo >= -1.0 && hi <= width) {
                    // |lo|, |hi| <= width + 1 here, so a slack for that size is at least theirs
                    // (each rounding is monotone): an end that clears it rounds as the general
                    // case would, already inside [0, width - 1] (an end at -1 or at width does
                    // not clear it); any other end goes to the exact tests.
                    const double slack = kSpanSlack * (2.0 + width);
                    const double up = std::ceil(lo), lo_gap = up - lo;
                    const double down = std::floor(hi), hi_gap = hi - down;
                    const long first = lo_gap > slack && lo_gap < 1.0 - slack
                                           ? static_cast<long>(up)
                                           : std::max(0L, span_first(c, r2, y, lo));
                    const long last = hi_gap > slack && hi_gap < 1.0 - slack
                                          ? static_cast<long>(down)
                                          : std::min(width - 1L, span_last(c, r2, y, hi));
                    if (first > last) return false;
                    c0 = static_cast<int>(first);
                    c1 = static_cast<int>(last);
                    return true;
                }
            }
        }
    }
    double lo = kInf, hi = -kInf;
    add_disc(c.p0, r2, y, lo, hi);
    add_disc(c.p1, r2, y, lo, hi);
    if (c.len2 > 0.0) {
        // The swept strip: 0 <= d.(p - p0) <= |d|^2 and |d x (p - p0)| <= r |d|, each a
        // slab whose trace on the row is an interval of e_x = x - p0.x.
        const double ey = y - c.p0.y(), dx = c.d.x(), dy = c.d.y();
        double a_lo = -kInf, a_hi = kInf;
        bool hit = true;
        if (dx != 0.0) {
            const double base = c.t_slope * ey;
            a_lo = base + c.t_lo;
            a_hi = base + c.t_hi;
        } else {
            hit = dy * ey >= 0.0 && dy * ey <= c.len2;
        }
        if (dx == 0.0) {  // |dy e_x| <= r |dy|, without the rounding of |d| / dy
            a_lo = std::max(a_lo, -r);
            a_hi = std::min(a_hi, r);
        } else if (dy != 0.0) {
            const double middle = c.u_slope * ey;
            a_lo = std::max(a_lo, middle - c.u_half);
            a_hi = std::min(a_hi, middle + c.u_half);
        } else {
            hit = hit && std::abs(ey) <= r;  // |dx e_y| <= r |dx|, exactly
        }
        // An interval empty only by rounding (a_lo a hair above a_hi, as at r = 0) is kept
        // as a point, which span_first and span_last then test exactly.
        if (hit && a_lo > a_hi && a_lo - a_hi <= kSpanSlack * (1.0 + std::abs(a_lo))) {
            a_lo = a_hi = 0.5 * (a_lo + a_hi);
        }
        if (hit && a_lo <= a_hi) {
            lo = std::min(lo, c.p0.x() + a_lo);
            hi = std::max(hi, c.p0.x() + a_hi);
        }
    }
    if (!(lo <= hi)) return false;
    if (hi < -1.0 || lo > width) return false;  // off the map (and safe to round below)
    const long first = lo < -1.0 ? 0 : std::max(0L, span_first(c, r2, y, lo));
    const long last = hi > width ? width - 1L : std::min(width - 1L, span_last(c, r2, y, hi));
    if (first > last) return false;
    c0 = static_cast<int>(first);
    c1 = static_cast<int>(last);
    return true;
}

}  // namespace

std::int64_t FitnessEvaluator::count_region_obstacles(const Eigen::Ref<const PathPoints>& path,
                                                      FitnessWorkspace& ws) const {
    return count_region_obstacles_up_to(path, ws, std::numeric_limits<std::int64_t>::max());
}

std::int64_t FitnessEvaluator::count_region_obstacles_up_to(
    const Eigen::Ref<const PathPoints>& path, FitnessWorkspace& ws, std::int64_t limit) const {
    // Vertex j in the grid's pixels: the map's moved by the frame, when there is one.
    const double frame = static_cast<double>(frame_);
    auto vertex = [&path, frame, framed = frame_ > 0](Eigen::Index j) {
        return framed ? Vec2(path(j, 0) + frame, path(j, 1) + frame) : Vec2(path(j, 0), path(j, 1));
    };
    const CountGrid& grid = *grid_;
    const int H = grid.height, W = grid.width;
    const double r = radius_;
    const std::int32_t* integral = grid.integral;
    const std::uint16_t* uncertified = grid.uncertified.data();
    const auto stride = static_cast<std::ptrdiff_t>(W) + 1;
    auto box_count = [stride](const std::int32_t* table, int y0, int y1, int x0, int x1) {
        const std::int32_t* top = table + y0 * stride;
        const std::int32_t* bottom = table + (y1 + 1) * stride;
        return bottom[x1 + 1] - bottom[x0] - top[x1 + 1] + top[x0];
    };
    // Whether every point between a and b rounds to a pixel that certifies its safety disc
    // clear: the pixels any of them can round to lie in the box of their rounded ends (grown
    // by a hair, so that a point on a pixel border counts both neighbours).
    auto stretch_certified = [&](const Vec2& a, const Vec2& b) {
        constexpr double kHair = 1e-6;
        // The points lie in the grid, so truncation is floor; the hair keeps a box inside.
        const int x0 = std::max(0, static_cast<int>(std::min(a.x(), b.x()) + (0.5 - kHair)));
        const int x1 = std::min(W - 1, static_cast<int>(std::max(a.x(), b.x()) + (0.5 + kHair)));
        const int y0 = std::max(0, static_cast<int>(std::min(a.y(), b.y()) + (0.5 - kHair)));
        const int y1 = std::min(H - 1, static_cast<int>(std::max(a.y(), b.y()) + (0.5 + kHair)));
        // The table's sums are modulo 2^16: larger boxes are left to shorter probes.
        if (static_cast<std::int64_t>(x1 - x0 + 1) * (y1 - y0 + 1) >= 65536) return false;
        const std::uint16_t* top = uncertified + y0 * stride;
        const std::uint16_t* bottom = uncertified + (y1 + 1) * stride;
        return static_cast<std::uint16_t>(bottom[x1 + 1] - bottom[x0] - top[x1 + 1] + top[x0]) == 0;
    };
    // Any pixel within half a pixel per axis of q gives a valid bound, so q is rounded the
    // cheap way (q lies in the map, so q + 0.5 > 0 and truncation is floor).
    static const std::array<double, 256> levels = reach_levels();
    const std::uint8_t* reach = grid.reach.data();
    auto reach_at = [&](const Vec2& q) {
        const auto x = static_cast<std::ptrdiff_t>(q.x() + 0.5);
        const auto y = static_cast<std::ptrdiff_t>(q.y() + 0.5);
        return reach[y * W + x];
    };
    // With no obstacle pixel allowed, one whose centre is surely within r of a point on the
    // path settles it: D(round(q)) + kPixelSlack <= r puts that pixel in the region.
    const bool any_touch_decides = limit == 0;
    // Most paths that may touch nothing do touch, somewhere inside a segment (a particle
    // whose best is collision free, moved into an obstacle's reach). Points every r pixels
    // along the path (at most kMostScanPoints per segment) find most such sure touches with
    // lookups independent of each other, before the sphere tracing's chain of dependent ones.
    if (any_touch_decides) {
        const Eigen::Index n = path.rows();
        // A segment's points are looked up together; a touch found ends the scan.
        if (reach_at(vertex(n - 1)) == kReachTouching) return 1;
        for (Eigen::Index j = 0; j + 1 < n; ++j) {
            const Vec2 p0 = vertex(j);
            const Vec2 d = vertex(j + 1) - p0;
            const double len = d.norm();
            const double points = std::min(kMostScanPoints, std::ceil(len / std::max(1.0, r)));
            const int count = std::max(1, static_cast<int>(points));
            // The points stepped by one addition each: a few ulps off the segment, far inside
            // the 1e-3 px margin of kPixelSlack that a touching reach code keeps.
            const Vec2 delta = (1.0 / count) * d;
            Vec2 q = p0;
            bool touches = false;
            for (int k = 0; k < count; ++k, q += delta) touches |= reach_at(q) == kReachTouching;
            if (touches) return 1;
        }
    }
    // With room for some obstacle pixels (a particle whose best touches), a region past
    // `limit` is usually far past it, which boxes of pixels inside the region often show
    // before any row is visited; each box's obstacle pixels come from the summed-area table.
    // Along a segment of direction (c, s) (c for its leading axis, c >= |s|), a box of
    // half-widths a (leading axis) and b centred on it holds points at most a |s| + b c
    // across it and a c + b |s| along it, so with b = (r - a |s|) / c and the box's reach
    // along the segment inside it, the box lies within r of the segment. Such boxes,
    // centred more than 2 a apart in the leading axis, tile each segment; then squares of
    // half-width r / sqrt(2) around the vertices follow. A box holding obstacle pixels
    // counts only when it shares no pixel with an earlier such box (kept in `kept`), so the
    // sum is a lower bound on the region's count.
    if (limit > 0 && limit < std::numeric_limits<std::int64_t>::max() && r >= 1.0) {
        constexpr std::size_t kMostKept = 32;
        constexpr double kMargin = 1e-6;  // covers rounding in the boxes' centres
        struct Box {
            int x0, x1, y0, y1;
        };
        std::array<Box, kMostKept> kept;
        std::size_t kept_count = 0;
        std::int64_t floor = 0;
        // The grid's pixels whose centres lie in [x_lo, x_hi] x [y_lo, y_hi] (x0 > x1 or
        // y0 > y1: none), the bounds clamped before the casts, since a huge r makes them huge.
        auto pixel_box = [W, H](double x_lo, double x_hi, double y_lo, double y_hi) {
            return Box{clamped_index(std::ceil(x_lo), 0, W),
                       clamped_index(std::floor(x_hi), -1, W - 1),
                       clamped_index(std::ceil(y_lo), 0, H),
                       clamped_index(std::floor(y_hi), -1, H - 1)};
        };
        // Adds the box of half-widths hx, hy around q when it holds obstacle pixels and
        // shares none with a kept box; true when the sum passes the limit.
        auto add_box = [&](const Vec2& q, double hx, double hy) {
            const auto [x0, x1, y0, y1] =
                pixel_box(q.x() - hx, q.x() + hx, q.y() - hy, q.y() + hy);
            if (x0 > x1 || y0 > y1) return false;
            const std::int32_t inside = box_count(integral, y0, y1, x0, x1);
            if (inside == 0) return false;
            bool disjoint = true;
            for (std::size_t m = 0; m < kept_count; ++m) {
                const Box& o = kept[m];
                disjoint &= x1 < o.x0 || o.x1 < x0 || y1 < o.y0 || o.y1 < y0;
            }
            if (!disjoint) return false;
            kept[kept_count++] = {x0, x1, y0, y1};
            floor += inside;
            return floor > limit;
        };
        const Eigen::Index n = path.rows();
        for (Eigen::Index j = 0; j + 1 < n && kept_count < kMostKept; ++j) {
            const Vec2 p0 = vertex(j), p1 = vertex(j + 1);
            // The segment's boxes lie in its bounding box grown by r (never empty: the
            // vertices lie in the grid and r >= 1): with no obstacle pixel there, none of them
            // would be kept.
            const Box around =
                pixel_box(std::min(p0.x(), p1.x()) - r, std::max(p0.x(), p1.x()) + r,
                          std::min(p0.y(), p1.y()) - r, std::max(p0.y(), p1.y()) + r);
            if (box_count(integral, around.y0, around.y1, around.x0, around.x1) == 0) continue;
            const Vec2 d = p1 - p0;
            const double len = d.norm();
            if (!(len > 0.0)) continue;
            const bool x_leads = std::abs(d.x()) >= std::abs(d.y());
            const double c = std::abs(x_leads ? d.x() : d.y()) / len;
            const double s = std::abs(x_leads ? d.y() : d.x()) / len;
            // a |s| <= r / 6 keeps b at least 5/6 of the strip's half-height r / c (the
            // boxes, more of them, cover more of the strip's edges, where a path grazing an
            // obstacle meets it); and the box's reach along the segment, a c + b s, at most
            // half the segment.
            double a = s > 0.0 ? r / (6.0 * s) : kInf;
            const double b_of_a0 = r / c;  // b at a = 0
            const double reach_at_a0 = b_of_a0 * s;
            const double reach_per_a = c - s * s / c;  // d(a c + b s) / da
            const double most_reach = 0.5 * len - kMargin;
            if (reach_at_a0 >= most_reach || reach_per_a <= 0.0) continue;
            a = std::min(a, (most_reach - reach_at_a0) / reach_per_a);
            const double b = (r - a * s) / c - kMargin;
            if (!(a > 0.0) || !(b > 0.0)) continue;
            const double reach = a * c + b * s + kMargin;
            const double dt = (2.0 * a + 1e-3) / c;  // centres more than 2 a apart
            const double hx = x_leads ? a : b, hy = x_leads ? b : a;
            const Vec2 u = d / len;
            for (double t = reach; t <= len - reach && kept_count < kMostKept; t += dt) {
                if (add_box(p0 + t * u, hx, hy)) return floor;
            }
        }
        const double h = r * 0.70710678118654752 - kMargin;
        for (Eigen::Index j = 0; j < n && kept_count < kMostKept; ++j) {
            if (add_box(vertex(j), h, h)) return floor;
        }
    }

    // Each part of the path that is counted exactly: the rows on which its bounding box
    // holds obstacle pixels (blocks of rows holding none are skipped with the map's
    // summed-area table, single rows with the row's prefix counts), and on those the
    // capsule's span, kept for the merge below. Returns the capsule's own count, or `found`
    // (below) once that passes `limit`: either settles the answer as soon as it passes
    // `limit` (the region holds at least those pixels).
    constexpr int kBlock = 8;
    auto& spans = ws.row_spans_;
    spans.clear();
    auto& run_ends = ws.run_ends_;  // where each capsule's spans end
    run_ends.clear();
    const std::int32_t* prefix = grid.row_prefix;
    // The union's count as the spans come: per row the hull of its spans so far (valid while
    // the row's mark is this count's), and `found`, the obstacle pixels of each new span that
    // lie outside its row's hull. Every pixel counted lies in the region and in its row's
    // hull, so is counted once: `found` never exceeds the union's count and settles a limit
    // as soon as it passes it. When no span left a gap beside its row's hull, each hull is
    // its row's union and `found` the exact count, without the merge below.
    if (ws.row_mark_.size() < static_cast<std::size_t>(H)) {
        ws.row_mark_.assign(static_cast<std::size_t>(H), 0);
        ws.row_hull_.resize(static_cast<std::size_t>(H));
        ws.mark_ = 0;
    }
    if (++ws.mark_ == 0) {  // the marks wrapped: clear them so that none equals the new one
        std::fill(ws.row_mark_.begin(), ws.row_mark_.end(), 0u);
        ws.mark_ = 1;
    }
    const std::uint32_t mark = ws.mark_;
    std::uint32_t* row_mark = ws.row_mark_.data();
    FitnessWorkspace::Hull* row_hull = ws.row_hull_.data();
    std::int64_t found = 0;
    bool gapped = false;
    auto count_capsule = [&](const Capsule& c) -> std::int64_t {
        if (c.row_lo > c.row_hi || c.col_lo > c.col_hi) return 0;
        std::int64_t own = 0;
        for (int y0 = c.row_lo; y0 <= c.row_hi; y0 += kBlock) {
            const int y1 = std::min(c.row_hi, y0 + kBlock - 1);
            if (box_count(integral, y0, y1, c.col_lo, c.col_hi) == 0) continue;
            for (int y = y0; y <= y1; ++y) {
                const std::int32_t* row = prefix + static_cast<std::ptrdiff_t>(y) * (W + 1);
                if (row[c.col_hi + 1] == row[c.col_lo]) continue;
                int c0 = 0, c1 = 0;
                if (capsule_row_span(c, r, static_cast<double>(y), W, c0, c1)) {
                    const std::int32_t obstacles = row[c1 + 1] - row[c0];
                    if (obstacles == 0) continue;  // adds no pixel to the union below
                    own += obstacles;
                    if (own > limit) return own;  // the rest can only add to it
                    spans.push_back({y, c0, c1});
                    const auto at = static_cast<std::size_t>(y);
                    FitnessWorkspace::Hull& hull = row_hull[at];
                    if (row_mark[at] != mark) {
                        row_mark[at] = mark;
                        hull = {c0, c1};
                        found += obstacles;
                    } else {
                        const int lo = hull.first, hi = hull.last;
                        if (c0 < lo) found += row[std::min(c1, lo - 1) + 1] - row[c0];
                        if (c1 > hi) found += row[c1 + 1] - row[std::max(c0, hi + 1)];
                        gapped |= c0 > hi + 1 || c1 < lo - 1;
                        hull = {std::min(lo, c0), std::max(hi, c1)};
                    }
                    if (found > limit) return found;
                }
            }
        }
        run_ends.push_back(spans.size());
        return own;
    };

    // 1. Walk each segment over the distance map (sphere tracing). Around a point q every
    //    point closer than the free reach D(round(q)) - kPixelSlack - r (its lower bound in
    //    grid.reach) keeps its safety disc off obstacles, so
    //    that stretch is certified clear and skipped. Runs that cannot be certified become
    //    capsules, counted exactly as soon as they close (so that a capsule past the limit
    //    ends the walk). Obstacle pixels of the region all lie in those.
    const double min_step = std::max(0.5, r);  // stride through uncertified runs
    for (Eigen::Index j = 0; j + 1 < path.rows(); ++j) {
        const Vec2 p0 = vertex(j), p1 = vertex(j + 1);
        const Vec2 d = p1 - p0;
        const double len = d.norm();
        if (len == 0.0) {
            if (reach_at(p0) < kReachFirstCertified) {
                const std::int64_t own = count_capsule(make_capsule(p0, p0, p0, p0, r, H, W));
                if (own > limit) return own;
            }
            continue;
        }
        // An uncertified run stays open across certified gaps shorter than 2 r: the gap's
        // part of the capsule holds no obstacle pixel, so one longer capsule counts the same
        // pixels as two overlapping ones, with fewer rows to visit.
        const double max_gap = 2.0 * r;
        // Beside an obstacle the sphere's steps get short (a path along a wall at a pixel's
        // margin moves a fraction of a pixel per lookup); there a stretch of `probe` pixels
        // is certified at once when no pixel of its box fails to certify. The first probe is
        // the whole segment; it halves after each failure and doubles after each success.
        double probe = len;
        double t = 0.0, run_start = -1.0, run_end = -1.0;
        // The walk's points p0 + t u (within a few ulps of the segment's, which the margin
        // in kPixelSlack and the boxes' hair cover): no division on the chain of lookups.
        const Vec2 u = d / len;
        auto close_run = [&](double end) {
            const Capsule c = make_capsule(p0, p1, p0 + (run_start / len) * d,
                                           p0 + (end / len) * d, r, H, W);
            run_start = run_end = -1.0;
            return count_capsule(c);
        };
        while (t < len) {
            const Vec2 q = p0 + t * u;
            const std::uint8_t code = reach_at(q);
            if (code >= kReachFirstCertified) {
                const double free_reach = levels[code];
                if (run_start >= 0.0 && run_end < 0.0) run_end = t;
                if (free_reach < probe) {
                    const double to = std::min(len, t + probe);
                    if (stretch_certified(q, p0 + to * u)) {
                        t = to;
                        probe *= 2.0;
                        continue;
                    }
                    probe = std::max(kLeastProbe, 0.5 * probe);
                }
                t += free_reach;
            } else {
                if (any_touch_decides && code == kReachTouching) return 1;
                if (run_start >= 0.0 && run_end >= 0.0) {
                    if (t - run_end < max_gap) {
                        run_end = -1.0;  // bridge the gap
                    } else if (const std::int64_t own = close_run(run_end); own > limit) {
                        return own;
                    }
                }
                if (run_start < 0.0) run_start = t;
                t += min_step;
            }
        }
        if (run_start >= 0.0) {
            if (const std::int64_t own = close_run(run_end >= 0.0 ? run_end : len); own > limit) {
                return own;
            }
        }
    }
    if (spans.empty()) return 0;
    if (!gapped) return found;

    // 2. When some span left a gap beside its row's hull: per row, the spans merged so that
    //    no pixel counts twice, each counted in O(1). Each
    //    capsule's spans come in row order, so the capsules' runs are merged, not sorted.
    auto before = [](const RowSpan& p, const RowSpan& q) {
        return p.row != q.row ? p.row < q.row : p.first < q.first;
    };
    // A run out of order costs a merge of all before it; past a few of those (paths of many
    //    vertices) one sort is cheaper.
    constexpr int kMostMerges = 8;
    int merges = 0;
    for (std::size_t k = 1; k < run_ends.size() && merges <= kMostMerges; ++k) {
        const std::size_t begin = run_ends[k - 1];
        if (begin > 0 && run_ends[k] > begin && before(spans[begin], spans[begin - 1])) ++merges;
    }
    if (merges > kMostMerges) {
        std::sort(spans.begin(), spans.end(), before);
        run_ends.clear();
    }
    std::size_t merged = 0;  // spans[0, merged) are in order
    auto& buffer = ws.merge_buffer_;
    for (std::size_t k = 0; k < run_ends.size(); ++k) {
        const std::size_t end = run_ends[k];
        if (merged > 0 && end > merged && before(spans[merged], spans[merged - 1])) {
            buffer.resize(end);
            std::merge(spans.begin(), spans.begin() + static_cast<std::ptrdiff_t>(merged),
                       spans.begin() + static_cast<std::ptrdiff_t>(merged),
                       spans.begin() + static_cast<std::ptrdiff_t>(end), buffer.begin(), before);
            std::copy(buffer.begin(), buffer.begin() + static_cast<std::ptrdiff_t>(end), spans.begin());
        }
        merged = end;
    }
    std::int64_t count = 0;
    std::size_t i = 0;
    while (i < spans.size()) {
        const int y = spans[i].row;
        const std::int32_t* row = prefix + static_cast<std::ptrdiff_t>(y) * (W + 1);
        int open_lo = spans[i].first, open_hi = spans[i].last;
        for (++i; i < spans.size() && spans[i].row == y; ++i) {
            if (spans[i].first > open_hi + 1) {
                count += row[open_hi + 1] - row[open_lo];
                open_lo = spans[i].first;
                open_hi = spans[i].last;
            } else {
                open_hi = std::max(open_hi, spans[i].last);
            }
        }
        count += row[open_hi + 1] - row[open_lo];
    }
    return count;
}

bool FitnessEvaluator::any_vertex_on_obstacle(const Eigen::Ref<const PathPoints>& path) const {
    for (Eigen::Index i = 0; i < path.rows(); ++i) {
        if (obstacle_at(pixel_round(path(i, 0)), pixel_round(path(i, 1)))) {
            return true;
        }
    }
    return false;
}

double FitnessEvaluator::vertex_extra(const Eigen::Ref<const PathPoints>& path,
                                      FitnessWorkspace& ws) const {
    // Eq. 16: a vertex whose pixel is an obstacle weighs vertex_weight instead of 1. Each
    // pixel counts once, so vertices sharing a pixel count once too.
    using VertexPixel = FitnessWorkspace::VertexPixel;
    auto& pixels = ws.vertex_pixels_;
    pixels.clear();
    const Eigen::Index n = path.rows();
    for (Eigen::Index i = 0; i < n; ++i) {
        const long px = pixel_round(path(i, 0)), py = pixel_round(path(i, 1));
        if (obstacle_at(px, py)) {
            pixels.push_back({px, py, i});
        }
    }
    if (pixels.empty()) return 0.0;
    // Vertices sharing a pixel become neighbours, in path order.
    std::sort(pixels.begin(), pixels.end(), [](const VertexPixel& p, const VertexPixel& q) {
        return p.y != q.y ? p.y < q.y : p.x != q.x ? p.x < q.x : p.index < q.index;
    });
    const double r2 = radius_ * radius_;
    auto near_segment = [&](const Vec2& centre, Eigen::Index j) {  // segment j -> j + 1
        const Vec2 p0 = path.row(j).transpose();
        const Vec2 d = path.row(j + 1).transpose() - p0;
        return within_segment(centre, p0, d, d.squaredNorm(), r2);
    };
    // Pass 1: each distinct pixel, settled by the segments at its own vertices where they
    // reach it. `undecided` keeps the others (row-major keys, ascending).
    const std::int64_t W = map_.width();
    std::vector<std::int64_t> undecided;
    double extra = 0.0;
    std::size_t k = 0;
    while (k < pixels.size()) {
        const long px = pixels[k].x, py = pixels[k].y;
        const Vec2 centre(static_cast<double>(px), static_cast<double>(py));
        // Usually the pixel is in the region already (counted 1 there): always when
        // w / 2 >= sqrt(1/2), since the pixel's centre is that close to its vertex. With w / 2
        // below that it may not be.
        bool in_region = false;
        std::size_t next = k;
        for (; next < pixels.size() && pixels[next].x == px && pixels[next].y == py; ++next) {
            const Eigen::Index i = pixels[next].index;
            in_region = in_region || (i > 0 && near_segment(centre, i - 1)) ||
                        (i + 1 < n && near_segment(centre, i));
        }
        extra += config_.vertex_weight;
        if (in_region) {
            extra -= 1.0;
        } else {
            undecided.push_back(static_cast<std::int64_t>(py) * W + px);
        }
        k = next;
    }
    if (undecided.empty()) return extra;
    // Pass 2: the other segments. Few pixels or segments: each pixel against each segment.
    const auto segments = static_cast<std::size_t>(n - 1);
    if (undecided.size() * segments <= 4096) {
        for (const std::int64_t key : undecided) {
            const Vec2 centre(static_cast<double>(key % W), static_cast<double>(key / W));
            for (Eigen::Index j = 0; j + 1 < n; ++j) {
                if (near_segment(centre, j)) {
                    extra -= 1.0;
                    break;
                }
            }
        }
        return extra;
    }
    // Many: each segment visits the rows of its capsule and marks the undecided pixels of
    // its span on each (found by binary search, marked ones skipped through `skip`, a
    // disjoint-set forest), so the cost is the rows the path spans plus a logarithm per row.
    std::vector<std::size_t> skip(undecided.size() + 1);
    for (std::size_t i = 0; i < skip.size(); ++i) skip[i] = i;
    auto first_unmarked = [&](std::size_t i) {
        std::size_t root = i;
        while (skip[root] != root) root = skip[root];
        while (skip[i] != root) i = std::exchange(skip[i], root);
        return root;
    };
    const int H = map_.height();
    for (Eigen::Index j = 0; j + 1 < n; ++j) {
        const Vec2 p0 = path.row(j).transpose(), p1 = path.row(j + 1).transpose();
        const Capsule c = make_capsule(p0, p1, p0, p1, radius_, H, map_.width());
        for (int y = c.row_lo; y <= c.row_hi; ++y) {
            int c0 = 0, c1 = 0;
            if (!capsule_row_span(c, radius_, static_cast<double>(y), map_.width(), c0, c1)) {
                continue;
            }
            const std::int64_t lo = y * W + c0, hi = y * W + c1;
            auto i = static_cast<std::size_t>(
                std::lower_bound(undecided.begin(), undecided.end(), lo) - undecided.begin());
            for (i = first_unmarked(i); i < undecided.size() && undecided[i] <= hi;
                 i = first_unmarked(i)) {
                extra -= 1.0;
                skip[i] = i + 1;
            }
        }
    }
    return extra;
}

FitnessResult FitnessEvaluator::score(double touch, double length, int vertices) const {
    FitnessResult result;
    result.touch = touch;
    result.length = length;
    const double sigma = config_.sigma(vertices);
    const double two_sigma2 = 2.0 * sigma * sigma;
    result.collision_free = touch == 0.0;
    if (result.collision_free) {  // eq. 17
        result.fitness = config_.k_bias + config_.k_clear * std::exp(-length * length / two_sigma2);
    } else {
        result.fitness = config_.k_touch * std::exp(-touch * touch / two_sigma2);
    }
    return result;
}

namespace {
double path_length(const Eigen::Ref<const PathPoints>& path) {
    double length = 0.0;
    for (Eigen::Index j = 0; j + 1 < path.rows(); ++j) length += (path.row(j + 1) - path.row(j)).norm();
    return length;
}
}  // namespace

FitnessResult FitnessEvaluator::evaluate_unchecked(const Eigen::Ref<const PathPoints>& path,
                                                   FitnessWorkspace& ws) const {
    const double touch =
        static_cast<double>(count_region_obstacles(path, ws)) + vertex_extra(path, ws);
    return score(touch, path_length(path), static_cast<int>(path.rows()));  // eq. 15
}

FitnessThreshold FitnessEvaluator::threshold(double fitness, int vertices) const {
    constexpr double inf = std::numeric_limits<double>::infinity();
    FitnessThreshold t;
    t.fitness = fitness;
    const double sigma = config_.sigma(vertices);
    const double two_sigma2 = 2.0 * sigma * sigma;
    // Collision free: K_Bias + K_Clear exp(-D^2 / 2 sigma^2) > fitness.
    if (config_.k_clear == 0.0) {
        t.max_free_length2 = config_.k_bias > fitness ? inf : -inf;
    } else {
        const double ratio = (fitness - config_.k_bias) / config_.k_clear;
        t.max_free_length2 = ratio < 0.0 ? inf : ratio >= 1.0 ? -inf : -two_sigma2 * std::log(ratio);
    }
    // Touching: K_Touch exp(-T^2 / 2 sigma^2) > fitness.
    if (fitness < 0.0) {
        t.max_touch = inf;
    } else if (config_.k_touch == 0.0 || fitness >= config_.k_touch) {
        t.max_touch = -inf;
    } else {
        t.max_touch = std::sqrt(-two_sigma2 * std::log(fitness / config_.k_touch));
    }
    return t;
}

std::optional<FitnessResult> FitnessEvaluator::evaluate_if_above(
    const Eigen::Ref<const PathPoints>& path, double threshold, FitnessWorkspace& ws) const {
    return evaluate_if_above(path, this->threshold(threshold, static_cast<int>(path.rows())), ws);
}

std::optional<FitnessResult> FitnessEvaluator::evaluate_if_above(
    const Eigen::Ref<const PathPoints>& path, const FitnessThreshold& bound,
    FitnessWorkspace& ws) const {
    check_path(path);
    return evaluate_if_above_unchecked(path, bound, ws);
}

std::optional<FitnessResult> FitnessEvaluator::evaluate_if_above_unchecked(
    const Eigen::Ref<const PathPoints>& path, const FitnessThreshold& bound,
    FitnessWorkspace& ws) const {
    const int n = static_cast<int>(path.rows());
    const double length = path_length(path);
    // The bounds are compared with a margin, so rounding in them can only cost an exact
    // evaluation, never change the answer: the final comparison is on the exact fitness.
    constexpr double kMargin = 1e-9;
    const bool short_enough =
        length * length <= bound.max_free_length2 * (1.0 + kMargin) + kMargin;
    // A touching path has T >= 1: when that cannot beat the threshold either, the length
    // alone rules the path out, before any lookup.
    const bool any_touch_may_beat = 1.0 <= bound.max_touch * (1.0 + kMargin) + kMargin;
    if (!short_enough && !any_touch_may_beat) return std::nullopt;
    if (!any_touch_may_beat) {
        // Only a collision-free path can beat it.
        if (!collision_free_unchecked(path, ws)) return std::nullopt;
        FitnessResult result = score(0.0, length, n);
        if (!(result.fitness > bound.fitness)) return std::nullopt;
        return result;
    }
    const double extra = vertex_extra(path, ws);
    const bool may_be_free = extra == 0.0 && short_enough;
    const double least_touch = std::max(extra, 1.0);
    const bool touch_may_beat = least_touch <= bound.max_touch * (1.0 + kMargin) + kMargin;
    if (!may_be_free && !touch_may_beat) return std::nullopt;
    // The obstacle count beyond which no touching path beats the threshold; 0 when none can
    // (then finding one obstacle pixel settles it).
    std::int64_t limit = 0;
    if (touch_may_beat) {
        const double room = bound.max_touch * (1.0 + kMargin) + 1.0 - extra;
        limit = room >= 9.0e18 ? std::numeric_limits<std::int64_t>::max()
                               : static_cast<std::int64_t>(std::max(0.0, std::ceil(room)));
    }
    const std::int64_t count = count_region_obstacles_up_to(path, ws, limit);
    if (count > limit) return std::nullopt;
    FitnessResult result = score(static_cast<double>(count) + extra, length, n);
    if (!(result.fitness > bound.fitness)) return std::nullopt;
    return result;
}

bool FitnessEvaluator::collision_free(const Eigen::Ref<const PathPoints>& path,
                                      FitnessWorkspace& ws) const {
    check_path(path);
    return collision_free_unchecked(path, ws);
}

bool FitnessEvaluator::collision_free_unchecked(const Eigen::Ref<const PathPoints>& path,
                                                FitnessWorkspace& ws) const {
    // T = 0 needs both no obstacle pixel in the region and no vertex on one. The count, which
    // stops at the first obstacle pixel, goes first: most paths that fail touch somewhere.
    return count_region_obstacles_up_to(path, ws, 0) == 0 && !any_vertex_on_obstacle(path);
}

FitnessResult FitnessEvaluator::evaluate(const Eigen::Ref<const PathPoints>& path,
                                         FitnessWorkspace& workspace) const {
    check_path(path);
    return evaluate_unchecked(path, workspace);
}

FitnessResult FitnessEvaluator::evaluate(const Eigen::Ref<const PathPoints>& path) const {
    FitnessWorkspace workspace;
    return evaluate(path, workspace);
}

std::vector<FitnessResult> FitnessEvaluator::evaluate_batch(const double* paths,
                                                            std::size_t count, int vertices,
                                                            int threads) const {
    if (vertices < 2) {
        throw InvalidArgument("paths must have at least 2 vertices, got " +
                              std::to_string(vertices));
    }
    if (count > 0 && paths == nullptr) throw InvalidArgument("paths: null buffer");
    using PathMap = Eigen::Map<const PathPoints>;
    const auto stride = static_cast<std::size_t>(2 * vertices);
    for (std::size_t k = 0; k < count; ++k) {  // validate all before any thread starts
        try {
            check_path(PathMap(paths + k * stride, vertices, 2));
        } catch (const InvalidArgument& e) {
            throw InvalidArgument("paths[" + std::to_string(k) + "]: " + e.what());
        }
    }
    std::vector<FitnessResult> results(count);
    auto work = [&](std::size_t begin, std::size_t end) {
        FitnessWorkspace workspace;
        for (std::size_t k = begin; k < end; ++k) {
            results[k] = evaluate_unchecked(PathMap(paths + k * stride, vertices, 2), workspace);
        }
    };
    std::size_t workers = threads > 0 ? static_cast<std::size_t>(threads)
                                      : std::max(1u, std::thread::hardware_concurrency());
    workers = std::min(workers, std::max<std::size_t>(1, count / 16));
    if (workers <= 1) {
        work(0, count);
        return results;
    }
    std::vector<std::thread> pool;
    pool.reserve(workers - 1);
    std::size_t started = 1;  // chunk 0 is this thread's
    try {
        for (; started < workers; ++started) {
            pool.emplace_back(work, started * count / workers, (started + 1) * count / workers);
        }
    } catch (const std::system_error&) {
        // Fewer threads than asked for: the chunks that got none are done here below.
    }
    work(0, count / workers);
    if (started < workers) work(started * count / workers, count);
    for (auto& thread : pool) thread.join();
    return results;
}

}  // namespace hpso
