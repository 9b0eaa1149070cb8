// The corridor search: Lazy Theta* on a coarse clearance grid (corridor.hpp).
#include "hpso/corridor.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <functional>
#include <limits>
#include <string>
#include <utility>
#include <vector>

#include "hpso/interrupt.hpp"

namespace hpso {

void CorridorConfig::validate() const {
    if (cell < 0 || cell > 64) {
        throw InvalidArgument("corridor.cell must be in [1, 64] pixels or 0 (auto), got " +
                              std::to_string(cell));
    }
    if (offset < 0 || (cell > 0 && offset >= cell)) {
        throw InvalidArgument("corridor.offset must be in [0, cell), got " + std::to_string(offset));
    }
    if (max_expansions < 0) {
        throw InvalidArgument("corridor.max_expansions must be >= 0, got " +
                              std::to_string(max_expansions));
    }
}

int auto_cell(double safety_radius) {
    require_non_negative(safety_radius, "safety_radius");
    return static_cast<int>(std::clamp(std::floor(safety_radius / 3.0), 1.0, 64.0));
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kSqrt2 = 1.4142135623730951;

// Integer offsets (dx, dy) with dx^2 + dy^2 <= reach^2 at least, by squared length (ties in
// row order). One table per thread, grown when a larger reach is asked for: the table of a
// reach begins with that of every smaller one, and the scans stop by distance.
struct Offset {
    int d2, dx, dy;
};
// retract() needs offsets up to the safety radius plus four cell diagonals; beyond this reach
// (a robot of a few hundred pixels) the table would grow to megabytes, and the vertices stay
// on pixel centres instead.
constexpr int kMaxOffsetReach = 256;

const std::vector<Offset>& offsets_within(int reach) {
    thread_local std::vector<Offset> table;
    thread_local int table_reach = -1;
    if (reach <= table_reach) return table;
    table.clear();
    for (int dy = -reach; dy <= reach; ++dy) {
        for (int dx = -reach; dx <= reach; ++dx) {
            const int d2 = dx * dx + dy * dy;
            if (d2 <= reach * reach) table.push_back({d2, dx, dy});
        }
    }
    std::sort(table.begin(), table.end(), [](const Offset& a, const Offset& b) {
        return a.d2 != b.d2 ? a.d2 < b.d2 : (a.dy != b.dy ? a.dy < b.dy : a.dx < b.dx);
    });
    table_reach = reach;
    return table;
}

// Cells of `cell` x `cell` pixels, cell (ix, iy) holding the pixels [ix cell, (ix + 1) cell) x
// [iy cell, (iy + 1) cell) of the map (shifted by `offset`). Each passable cell has one vertex,
// placed when the search first looks at the cell: its centre pixel when that clears the safety
// radius by more than kNarrow; else the point retract() finds on the medial axis between two
// obstacles when that is clear and clearer than every pixel centre of the cell (in a gap
// barely wider than the robot every pixel centre may miss the narrow band of clear points);
// else its clearest pixel when that one is clear; none otherwise. Segments between vertices
// are checked on the distance map itself (line_of_sight).
class ClearanceGrid {
   public:
    ClearanceGrid(const FitnessEvaluator& evaluator, int cell, int offset)
        : evaluator_(evaluator), cell_(cell), offset_(offset), width_(evaluator.map().width()),
          height_(evaluator.map().height()), radius_(0.5 * evaluator.safety_width()),
          distance_(evaluator.map().distance()), segment_(2, 2) {
        nx_ = (width_ + offset + cell - 1) / cell;
        ny_ = (height_ + offset + cell - 1) / cell;
        const std::size_t n = static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_);
        state_.assign(n, kUnknown);
        vertex_.resize(n);
        // retract() looks for obstacle pixel centres up to radius + kNarrow + 4 cell diagonals
        // away (two moves of at most a diagonal each, and the tie's own distance).
        const double reach = std::ceil(radius_ + kNarrow + 4.0 * kSqrt2 * cell) + 1.0;
        offset_reach_ = reach <= kMaxOffsetReach ? static_cast<int>(reach) : 0;
    }

    [[nodiscard]] int nx() const { return nx_; }
    [[nodiscard]] int ny() const { return ny_; }
    [[nodiscard]] std::size_t size() const { return state_.size(); }
    [[nodiscard]] std::size_t id(int ix, int iy) const {
        return static_cast<std::size_t>(iy) * static_cast<std::size_t>(nx_) +
               static_cast<std::size_t>(ix);
    }
    [[nodiscard]] int ix_of(std::size_t id) const { return static_cast<int>(id % static_cast<std::size_t>(nx_)); }
    [[nodiscard]] int iy_of(std::size_t id) const { return static_cast<int>(id / static_cast<std::size_t>(nx_)); }
    //! Whether the cell has a vertex (found on first call).
    [[nodiscard]] bool passable(int ix, int iy) {
        if (ix < 0 || iy < 0 || ix >= nx_ || iy >= ny_) return false;
        const std::size_t s = id(ix, iy);
        if (state_[s] == kUnknown) place_vertex(s);
        return state_[s] == kPassable;
    }
    //! Cells looked at so far that have a vertex.
    [[nodiscard]] std::int64_t passable_count() const {
        return std::count(state_.begin(), state_.end(), kPassable);
    }
    //! Cells looked at so far.
    [[nodiscard]] std::int64_t examined_count() const {
        return static_cast<std::int64_t>(state_.size()) - std::count(state_.begin(), state_.end(), kUnknown);
    }
    //! The vertex of a passable cell.
    [[nodiscard]] const Vec2& vertex(std::size_t id) const { return vertex_[id]; }
    // The cell holding the pixel nearest p, or -1 outside the map.
    [[nodiscard]] std::ptrdiff_t cell_of(const Vec2& p) const {
        const long x = pixel_round(p.x()), y = pixel_round(p.y());
        if (x < 0 || y < 0 || x >= width_ || y >= height_) return -1;
        return static_cast<std::ptrdiff_t>(id(static_cast<int>((x + offset_) / cell_),
                                              static_cast<int>((y + offset_) / cell_)));
    }

    // Whether the segment [a, b] (inside the map) is collision free under the fitness check:
    // no obstacle pixel centre within the safety radius. Sphere tracing settles most of it:
    // the distance to the nearest obstacle pixel centre is 1-Lipschitz, so from a point whose
    // clearance exceeds the radius by m the next m pixels are clear, and a point whose
    // clearance is at most the radius is blocked. Clearance is bounded through the nearest
    // pixel centre q, d(q) -+ |p - q|. Where the bounds leave it open, within a pixel of the
    // radius, the evaluator checks the rest of the segment exactly.
    [[nodiscard]] bool line_of_sight(const Vec2& a, const Vec2& b) {
        const Vec2 d = b - a;
        const double length = d.norm();
        double t = 0.0;
        while (true) {
            const Vec2 p = t >= length ? b : Vec2(a + (t / length) * d);
            const Bounds c = bounds(p);
            if (c.lower >= kMinStep) {
                if (t >= length) return true;
                t += c.lower;
                continue;
            }
            if (c.upper <= 0.0) return false;
            ++exact_checks_;
            segment_ << p.x(), p.y(), b.x(), b.y();
            return evaluator_.collision_free(segment_, workspace_);
        }
    }
    [[nodiscard]] std::int64_t exact_checks() const { return exact_checks_; }

   private:
    static constexpr double kMinStep = 0.25;  // pixels: shorter steps hand over to the evaluator
    // A cell whose clearest pixel clears the radius by at most this many pixels (or not at
    // all) takes the point retract() finds, when that is clearer: near an obstacle and in a
    // narrow gap, a vertex on the medial axis sees farther along it than a pixel centre.
    static constexpr double kNarrow = 1.0;
    static constexpr double kHalfDiagonal = 0.7071067811865476;
    // A retracted vertex must clear the radius by this much (the fitness check counts an
    // obstacle pixel centre at exactly w / 2).
    static constexpr double kClearEpsilon = 1e-6;
    static constexpr std::int8_t kUnknown = -1, kBlocked = 0, kPassable = 1;

    struct Box {
        double x0, y0, x1, y1;
    };
    struct Retracted {
        Vec2 point;
        double clearance;
    };

    void place_vertex(std::size_t s) {
        state_[s] = kBlocked;
        const int left = ix_of(s) * cell_ - offset_, top = iy_of(s) * cell_ - offset_;
        const int x0 = std::max(left, 0), y0 = std::max(top, 0);
        const int x1 = std::min(left + cell_, width_), y1 = std::min(top + cell_, height_);
        if (x0 >= x1 || y0 >= y1) return;
        const int centre = (cell_ - 1) / 2;
        const int cx = left + centre, cy = top + centre;
        if (cx >= x0 && cy >= y0 && cx < x1 && cy < y1 && clearance(cx, cy) > radius_ + kNarrow) {
            vertex_[s] = Vec2(cx, cy);
            state_[s] = kPassable;
            return;
        }
        float most = -1.0f;
        int bx = x0, by = y0;
        for (int y = y0; y < y1; ++y) {
            for (int x = x0; x < x1; ++x) {
                const float d = distance_[static_cast<std::size_t>(pixel(x, y))];
                if (d > most) {
                    most = d;
                    bx = x;
                    by = y;
                }
            }
        }
        const double excess = static_cast<double>(most) - radius_;
        // Every point of the cell lies within half a diagonal of one of its pixel centres.
        if (excess <= -kHalfDiagonal) return;
        if (excess <= kNarrow) {
            // The cell's square, kept inside the map (path vertices must lie in it).
            const Box box{std::max(x0 - 0.5, 0.0), std::max(y0 - 0.5, 0.0),
                          std::min(x1 - 0.5, width_ - 1.0), std::min(y1 - 0.5, height_ - 1.0)};
            const Retracted r = retract(bx, by, box);
            if (r.clearance > radius_ + kClearEpsilon && r.clearance > static_cast<double>(most)) {
                vertex_[s] = r.point;
                state_[s] = kPassable;
                return;
            }
        }
        if (excess > 0.0) {
            vertex_[s] = Vec2(bx, by);
            state_[s] = kPassable;
        }
    }

    // Moves the pixel centre (px, py) away from its nearest obstacle pixel centre c1, along
    // the clearance's gradient, until a second one c2 is as near (the point is then on the
    // medial axis, in a gap between two obstacles on its centre line) or the ray leaves the
    // box. When c2 is c1's neighbour on the same obstacle's outline, the ray met the bisector
    // of two pixels of one edge; the point then slides along that bisector, away from both,
    // until a third centre is as near. Returns the point and its exact clearance.
    [[nodiscard]] Retracted retract(int px, int py, const Box& box) {
        const Vec2 p0(px, py);
        const double d0 = clearance(px, py);
        if (offset_reach_ == 0 || !(d0 > 0.0)) return {p0, d0};  // no table, or on an obstacle
        if (offsets_ == nullptr) offsets_ = &offsets_within(offset_reach_);
        const int k = static_cast<int>(std::lround(d0 * d0));
        const auto first = std::lower_bound(offsets_->begin(), offsets_->end(), k,
                                            [](const Offset& o, int d2) { return o.d2 < d2; });
        const Offset* nearest = nullptr;
        for (auto it = first; it != offsets_->end() && it->d2 == k; ++it) {
            if (is_obstacle(px + it->dx, py + it->dy)) {
                nearest = &*it;
                break;
            }
        }
        if (nearest == nullptr) return {p0, d0};
        const Vec2 c1(px + nearest->dx, py + nearest->dy);
        const double f0 = std::sqrt(static_cast<double>(k));
        const Vec2 u = (p0 - c1) / f0;
        // Phase 1: p(t) = p0 + t u keeps c1 nearest, f = f0 + t, until t reaches
        // (|p0 - c|^2 - f0^2) / (2 (f0 - u.(p0 - c))) for some other obstacle centre c.
        double t = exit_distance(p0, u, box);
        const Offset* second = nullptr;
        for (auto it = first; it != offsets_->end(); ++it) {
            if (std::sqrt(static_cast<double>(it->d2)) > f0 + 2.0 * t) break;
            if (&*it == nearest || !is_obstacle(px + it->dx, py + it->dy)) continue;
            const Vec2 w(-it->dx, -it->dy);  // p0 - c
            const double denominator = 2.0 * (f0 - u.dot(w));
            if (denominator <= 1e-12) continue;
            const double tc = static_cast<double>(it->d2 - k) / denominator;
            if (tc < t) {
                t = tc;
                second = &*it;
            }
        }
        const Vec2 p1 = inside(p0 + t * u, box);
        const double f1 = (p1 - c1).norm();
        if (second == nullptr) return {p1, f1};
        const Vec2 c2(px + second->dx, py + second->dy);
        if ((c2 - c1).squaredNorm() > 2.0) return {p1, std::min(f1, (p1 - c2).norm())};
        // Phase 2 along the bisector of c1 and c2, away from their midpoint.
        const Vec2 m = 0.5 * (c1 + c2);
        Vec2 e(-(c2 - c1).y(), (c2 - c1).x());
        e.normalize();
        if (e.dot(p1 - m) < 0.0) e = -e;
        double s = exit_distance(p1, e, box);
        const double g1 = (p1 - c1).dot(e);  // f^2 grows as f1^2 + 2 s g1 + s^2
        for (auto it = first; it != offsets_->end(); ++it) {
            const double reach = std::sqrt(f1 * f1 + 2.0 * s * g1 + s * s) + s + (p1 - p0).norm();
            if (std::sqrt(static_cast<double>(it->d2)) > reach) break;
            if (&*it == nearest || &*it == second || !is_obstacle(px + it->dx, py + it->dy)) continue;
            const Vec2 c(px + it->dx, py + it->dy);
            const double denominator = 2.0 * e.dot(c - c1);
            if (denominator <= 1e-12) continue;
            const double sc = ((p1 - c).squaredNorm() - f1 * f1) / denominator;
            if (sc < s) s = std::max(sc, 0.0);
        }
        const Vec2 p2 = inside(p1 + s * e, box);
        return {p2, std::min((p2 - c1).norm(), (p2 - c2).norm())};
    }

    // p moved into the box: a ray's exit point may land a rounding error outside it.
    [[nodiscard]] static Vec2 inside(const Vec2& p, const Box& box) {
        return {std::clamp(p.x(), box.x0, box.x1), std::clamp(p.y(), box.y0, box.y1)};
    }

    // How far the ray p + t u (|u| = 1, p inside the box) runs inside the box.
    [[nodiscard]] static double exit_distance(const Vec2& p, const Vec2& u, const Box& box) {
        double t = kInf;
        if (u.x() > 0.0) t = std::min(t, (box.x1 - p.x()) / u.x());
        if (u.x() < 0.0) t = std::min(t, (box.x0 - p.x()) / u.x());
        if (u.y() > 0.0) t = std::min(t, (box.y1 - p.y()) / u.y());
        if (u.y() < 0.0) t = std::min(t, (box.y0 - p.y()) / u.y());
        return std::max(t == kInf ? 0.0 : t, 0.0);
    }

    [[nodiscard]] bool is_obstacle(int x, int y) const {
        return x >= 0 && y >= 0 && x < width_ && y < height_ &&
               distance_[static_cast<std::size_t>(pixel(x, y))] == 0.0f;
    }

    // Bounds of a point's clearance beyond the safety radius, through its nearest pixel centre.
    struct Bounds {
        double lower, upper;
    };
    [[nodiscard]] Bounds bounds(const Vec2& p) const {
        const long qx = pixel_round(p.x()), qy = pixel_round(p.y());
        const double ox = p.x() - static_cast<double>(qx), oy = p.y() - static_cast<double>(qy);
        const double offset = std::sqrt(ox * ox + oy * oy);  // std::hypot is several times slower
        const double excess = clearance(qx, qy) - radius_;
        return {excess - offset, excess + offset};
    }

    [[nodiscard]] double clearance(long x, long y) const {
        return static_cast<double>(
            distance_[static_cast<std::size_t>(y) * static_cast<std::size_t>(width_) +
                      static_cast<std::size_t>(x)]);
    }

    [[nodiscard]] std::int32_t pixel(int x, int y) const { return y * width_ + x; }

    const FitnessEvaluator& evaluator_;
    int cell_, offset_;
    int width_, height_;
    double radius_;
    const std::vector<float>& distance_;
    FitnessWorkspace workspace_;
    PathPoints segment_;
    std::int64_t exact_checks_ = 0;
    int nx_ = 0, ny_ = 0;
    std::vector<std::int8_t> state_;  // per cell: kUnknown until place_vertex
    std::vector<Vec2> vertex_;        // per passable cell
    int offset_reach_ = 0;  // of the offset table retract() needs; 0: too far, no retraction
    const std::vector<Offset>* offsets_ = nullptr;  // that table, built on first use
};

class LazyThetaStar {
   public:
    LazyThetaStar(ClearanceGrid& grid, const Problem& problem, const CorridorConfig& config,
                  CorridorStats& stats)
        : grid_(grid), problem_(problem), cfg_(config), stats_(stats),
          goal_reach_(kSqrt2 * config.cell) {
        const std::size_t n = grid.size();
        g_.assign(n, kInf);
        h_.assign(n, kInf);
        parent_.assign(n, -1);
        closed_.assign(n, 0);
        pos_.resize(n);
    }

    std::optional<std::vector<Vec2>> run() {
        seed_sources();
        std::uint32_t pops = 0;
        while (!open_.empty()) {
            if ((++pops & 1023) == 0) interruption_point();
            std::pop_heap(open_.begin(), open_.end(), std::greater<>());
            const auto [f, sid] = open_.back();
            open_.pop_back();
            const auto s = static_cast<std::size_t>(sid);
            if (closed_[s] != 0 || f != g_[s] + h_[s]) continue;  // stale entry
            set_vertex(s);
            if (g_[s] == kInf) continue;  // no expanded neighbour sees it: wait for another
            closed_[s] = 1;
            ++stats_.expanded;
            if (is_goal(s)) return trace(s);
            if (cfg_.max_expansions > 0 && stats_.expanded >= cfg_.max_expansions) break;
            expand(s);
        }
        return std::nullopt;
    }

   private:
    // A*'s heuristic: the straight distance to the finish segment.
    [[nodiscard]] double heuristic(const Vec2& p) const {
        return (p - problem_.finish.nearest(p)).norm();
    }
    // A cell next to the finish segment that sees its foot on it.
    [[nodiscard]] bool is_goal(std::size_t s) {
        const Vec2 c = grid_.vertex(s);
        const Vec2 foot = problem_.finish.nearest(c);
        if ((c - foot).norm() > goal_reach_) return false;
        ++stats_.sight_checks;
        return grid_.line_of_sight(pos_[s], foot);
    }

    void push(std::size_t s) {
        open_.emplace_back(g_[s] + h_[s], static_cast<std::int64_t>(s));
        std::push_heap(open_.begin(), open_.end(), std::greater<>());
    }

    // Every passable cell the start segment crosses is a source of cost 0; its vertex is the
    // segment's point nearest the cell's vertex (a point start: the start itself).
    void seed_sources() {
        const Segment& start = problem_.start;
        const double spacing = 0.5 * cfg_.cell;
        const int samples = start.is_point() ? 1 : static_cast<int>(std::ceil(start.length() / spacing)) + 1;
        for (int k = 0; k < samples; ++k) {
            const Vec2 p = samples == 1 ? start.a : start.at(static_cast<double>(k) / (samples - 1));
            const std::ptrdiff_t id = grid_.cell_of(p);
            if (id < 0) continue;
            const auto s = static_cast<std::size_t>(id);
            if (!grid_.passable(grid_.ix_of(s), grid_.iy_of(s)) || parent_[s] >= 0) continue;
            pos_[s] = start.is_point() ? start.a : start.nearest(grid_.vertex(s));
            h_[s] = heuristic(pos_[s]);
            g_[s] = 0.0;
            parent_[s] = static_cast<std::int64_t>(s);
            push(s);
        }
    }

    // Lazy Theta*: a vertex was queued assuming its parent sees it; check that now, and when
    // it does not, fall back to the best expanded neighbour that sees it (none: g = inf).
    void set_vertex(std::size_t s) {
        const auto p = static_cast<std::size_t>(parent_[s]);
        if (p == s) return;
        ++stats_.sight_checks;
        if (grid_.line_of_sight(pos_[p], pos_[s])) return;
        g_[s] = kInf;
        const int ix = grid_.ix_of(s), iy = grid_.iy_of(s);
        for (int dy = -1; dy <= 1; ++dy) {
            for (int dx = -1; dx <= 1; ++dx) {
                if ((dx == 0 && dy == 0) || !grid_.passable(ix + dx, iy + dy)) continue;
                const std::size_t q = grid_.id(ix + dx, iy + dy);
                if (closed_[q] == 0) continue;
                const double cost = g_[q] + (pos_[q] - pos_[s]).norm();
                if (cost >= g_[s]) continue;
                ++stats_.sight_checks;
                if (grid_.line_of_sight(pos_[q], pos_[s])) {
                    g_[s] = cost;
                    parent_[s] = static_cast<std::int64_t>(q);
                }
            }
        }
    }

    void expand(std::size_t s) {
        const auto p = static_cast<std::size_t>(parent_[s]);
        const int ix = grid_.ix_of(s), iy = grid_.iy_of(s);
        for (int dy = -1; dy <= 1; ++dy) {
            for (int dx = -1; dx <= 1; ++dx) {
                if ((dx == 0 && dy == 0) || !grid_.passable(ix + dx, iy + dy)) continue;
                const std::size_t q = grid_.id(ix + dx, iy + dy);
                if (closed_[q] != 0) continue;
                if (parent_[q] < 0) {
                    pos_[q] = grid_.vertex(q);
                    h_[q] = heuristic(pos_[q]);
                }
                const double cost = g_[p] + (pos_[p] - pos_[q]).norm();
                if (cost < g_[q]) {
                    g_[q] = cost;
                    parent_[q] = static_cast<std::int64_t>(p);
                    push(q);
                }
            }
        }
    }

    // The path to `goal`, pulled taut: each vertex joined to the farthest later one it sees.
    std::vector<Vec2> trace(std::size_t goal) {
        std::vector<Vec2> raw = chain(goal);
        std::vector<Vec2> points{raw.front()};
        std::size_t from = 0;
        while (from + 1 < raw.size()) {
            std::size_t to = raw.size() - 1;
            for (; to > from + 1; --to) {
                ++stats_.sight_checks;
                if (grid_.line_of_sight(raw[from], raw[to])) break;
            }
            points.push_back(raw[to]);
            from = to;
        }
        return points;
    }

    std::vector<Vec2> chain(std::size_t goal) const {
        std::vector<Vec2> points;
        std::size_t s = goal;
        while (true) {
            points.push_back(pos_[s]);
            const auto p = static_cast<std::size_t>(parent_[s]);
            if (p == s) break;
            s = p;
        }
        std::reverse(points.begin(), points.end());
        const Vec2 end = problem_.finish.nearest(grid_.vertex(goal));
        // is_goal checked the segment from the goal cell's vertex to this foot.
        if (end != points.back()) points.push_back(end);
        if (points.size() == 1) points.push_back(points.back());
        return points;
    }

    ClearanceGrid& grid_;
    const Problem& problem_;
    const CorridorConfig& cfg_;
    CorridorStats& stats_;
    double goal_reach_;
    std::vector<double> g_, h_;  // cost so far, heuristic (set when a cell is first reached)
    std::vector<std::int64_t> parent_;  // -1: not reached; a source is its own parent
    std::vector<std::uint8_t> closed_;
    std::vector<Vec2> pos_;
    std::vector<std::pair<double, std::int64_t>> open_;  // min-heap on (f, cell)
};

}  // namespace

CorridorOutcome corridor_path(const FitnessEvaluator& evaluator, const Problem& problem,
                              const CorridorConfig& config) {
    config.validate();
    problem.validate();
    const ObstacleMap& map = evaluator.map();
    if (map.width() != problem.map.width() || map.height() != problem.map.height()) {
        throw InvalidArgument("corridor_path: the evaluator's map and the problem's differ in size");
    }
    CorridorOutcome outcome;
    CorridorStats& st = outcome.stats;
    CorridorConfig resolved = config;
    if (resolved.cell == 0) resolved.cell = auto_cell(0.5 * evaluator.safety_width());
    if (resolved.offset >= resolved.cell) {
        throw InvalidArgument("corridor.offset must be in [0, cell), got " +
                              std::to_string(resolved.offset) + " for a cell of " +
                              std::to_string(resolved.cell) + " px");
    }
    st.cell = resolved.cell;
    ClearanceGrid grid(evaluator, resolved.cell, resolved.offset);
    st.grid_width = grid.nx();
    st.grid_height = grid.ny();
    if (grid.size() == 0) return outcome;
    LazyThetaStar search(grid, problem, resolved, st);
    const std::optional<std::vector<Vec2>> points = search.run();
    st.passable_cells = grid.passable_count();
    st.examined_cells = grid.examined_count();
    st.exact_checks = grid.exact_checks();
    if (!points) return outcome;
    PathPoints out(static_cast<Eigen::Index>(points->size()), 2);
    for (std::size_t k = 0; k < points->size(); ++k) {
        out(static_cast<Eigen::Index>(k), 0) = (*points)[k].x();
        out(static_cast<Eigen::Index>(k), 1) = (*points)[k].y();
        if (k > 0) st.length += ((*points)[k] - (*points)[k - 1]).norm();
    }
    st.found = true;
    outcome.path = std::move(out);
    return outcome;
}

}  // namespace hpso
