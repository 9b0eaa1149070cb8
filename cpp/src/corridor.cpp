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
    return static_cast<int>(std::clamp(std::lround(safety_radius / 4.0), 1L, 64L));
}

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kSqrt2 = 1.4142135623730951;

// Cells of `cell` x `cell` pixels, cell (ix, iy) holding the pixels [ix cell, (ix + 1) cell) x
// [iy cell, (iy + 1) cell) of the map. Each passable cell has one vertex: its centre pixel when
// that keeps the safety radius, else its pixel of most clearance (so that a gap narrower than
// a cell still opens), and none when no pixel of it keeps the radius. Segments between
// vertices are checked on the distance map itself (line_of_sight).
class ClearanceGrid {
   public:
    ClearanceGrid(const FitnessEvaluator& evaluator, int cell, int offset)
        : evaluator_(evaluator), cell_(cell), offset_(offset), width_(evaluator.map().width()),
          height_(evaluator.map().height()), radius_(0.5 * evaluator.safety_width()),
          distance_(evaluator.map().distance()), segment_(2, 2) {
        nx_ = (width_ + offset + cell - 1) / cell;
        ny_ = (height_ + offset + cell - 1) / cell;
        vertex_.assign(static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_), -1);
        const int centre = (cell - 1) / 2;
        for (int iy = 0; iy < ny_; ++iy) {
            for (int ix = 0; ix < nx_; ++ix) {
                const int cx = ix * cell - offset + centre, cy = iy * cell - offset + centre;
                const int x0 = std::max(ix * cell - offset, 0), y0 = std::max(iy * cell - offset, 0);
                const int x1 = std::min(ix * cell - offset + cell, width_);
                const int y1 = std::min(iy * cell - offset + cell, height_);
                std::int32_t best = -1;
                const bool inside = cx >= 0 && cy >= 0 && cx < width_ && cy < height_;
                const double centre_excess = inside ? clearance(cx, cy) - radius_ : 0.0;
                if (inside && centre_excess > 0.0) {
                    best = pixel(cx, cy);
                } else if (!inside || centre_excess + cell > 0.0) {
                    // (No pixel of the cell lies farther than `cell` from its centre.)
                    float most = 0.0f;
                    for (int y = y0; y < y1; ++y) {
                        for (int x = x0; x < x1; ++x) {
                            const float d = distance_[static_cast<std::size_t>(pixel(x, y))];
                            if (d > most) {
                                most = d;
                                best = pixel(x, y);
                            }
                        }
                    }
                    if (best >= 0 && static_cast<double>(most) <= radius_) best = -1;
                }
                vertex_[id(ix, iy)] = best;
            }
        }
    }

    [[nodiscard]] int nx() const { return nx_; }
    [[nodiscard]] int ny() const { return ny_; }
    [[nodiscard]] std::size_t size() const { return vertex_.size(); }
    [[nodiscard]] std::size_t id(int ix, int iy) const {
        return static_cast<std::size_t>(iy) * static_cast<std::size_t>(nx_) +
               static_cast<std::size_t>(ix);
    }
    [[nodiscard]] int ix_of(std::size_t id) const { return static_cast<int>(id % static_cast<std::size_t>(nx_)); }
    [[nodiscard]] int iy_of(std::size_t id) const { return static_cast<int>(id / static_cast<std::size_t>(nx_)); }
    [[nodiscard]] bool passable(int ix, int iy) const {
        return ix >= 0 && iy >= 0 && ix < nx_ && iy < ny_ && vertex_[id(ix, iy)] >= 0;
    }
    [[nodiscard]] std::int64_t passable_count() const {
        return std::count_if(vertex_.begin(), vertex_.end(), [](std::int32_t v) { return v >= 0; });
    }
    //! The vertex of a passable cell.
    [[nodiscard]] Vec2 vertex(std::size_t id) const { return position(vertex_[id]); }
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
    [[nodiscard]] Vec2 position(std::int32_t pixel) const {
        return {static_cast<double>(pixel % width_), static_cast<double>(pixel / width_)};
    }

    const FitnessEvaluator& evaluator_;
    int cell_, offset_;
    int width_, height_;
    double radius_;
    const std::vector<float>& distance_;
    FitnessWorkspace workspace_;
    PathPoints segment_;
    std::int64_t exact_checks_ = 0;
    int nx_ = 0, ny_ = 0;
    std::vector<std::int32_t> vertex_;  // pixel index per cell; -1: not passable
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
        while (!open_.empty()) {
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

std::optional<PathPoints> corridor_path(const FitnessEvaluator& evaluator, const Problem& problem,
                                        const CorridorConfig& config, CorridorStats* stats) {
    config.validate();
    problem.validate();
    const ObstacleMap& map = evaluator.map();
    if (map.width() != problem.map.width() || map.height() != problem.map.height()) {
        throw InvalidArgument("corridor_path: the evaluator's map and the problem's differ in size");
    }
    CorridorStats local;
    CorridorStats& st = stats ? *stats : local;
    st = CorridorStats{};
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
    st.passable_cells = grid.passable_count();
    if (grid.size() == 0) return std::nullopt;
    LazyThetaStar search(grid, problem, resolved, st);
    const std::optional<std::vector<Vec2>> points = search.run();
    st.exact_checks = grid.exact_checks();
    if (!points) return std::nullopt;
    PathPoints out(static_cast<Eigen::Index>(points->size()), 2);
    for (std::size_t k = 0; k < points->size(); ++k) {
        out(static_cast<Eigen::Index>(k), 0) = (*points)[k].x();
        out(static_cast<Eigen::Index>(k), 1) = (*points)[k].y();
        if (k > 0) st.length += ((*points)[k] - (*points)[k - 1]).norm();
    }
    st.found = true;
    return out;
}

}  // namespace hpso
