// The reachability check (reachability.hpp): the passable cells near each end from the
// distance map, then the 8-connected components of the passable cells (RunComponents).
#include "hpso/reachability.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <utility>
#include <vector>

#include "segment_on_map.hpp"

namespace hpso {

namespace {

constexpr double kHalfDiagonal = 0.70710678118654757;

// Calls visit(x, y) for every pixel centre within sqrt(1/2) px of `s` (some more than once):
// samples every 0.25 px and the 3 x 3 pixels around each sample's pixel, which hold every
// such centre (it lies within sqrt(1/2) + 0.125 of a sample, so within one pixel of its
// rounded position along each axis).
template <class Visit>
void cells_near(const ObstacleMap& map, const Segment& s, Visit&& visit) {
    const double reach2 = (kHalfDiagonal + 1e-6) * (kHalfDiagonal + 1e-6);
    const int samples = 1 + static_cast<int>(std::ceil(s.length() / 0.25));
    long last_x = -2, last_y = -2;
    for (int k = 0; k <= samples; ++k) {
        const Vec2 q = s.at(static_cast<double>(k) / samples);
        const long cx = pixel_round(q.x()), cy = pixel_round(q.y());
        if (cx == last_x && cy == last_y) continue;  // the same 3 x 3 pixels as the last sample
        last_x = cx;
        last_y = cy;
        for (long y = std::max(0L, cy - 1); y <= std::min<long>(map.height() - 1, cy + 1); ++y) {
            for (long x = std::max(0L, cx - 1); x <= std::min<long>(map.width() - 1, cx + 1);
                 ++x) {
                const Vec2 c(static_cast<double>(x), static_cast<double>(y));
                if ((s.nearest(c) - c).squaredNorm() <= reach2) {
                    visit(static_cast<int>(x), static_cast<int>(y));
                }
            }
        }
    }
}

// The 8-connected components of the passable cells, as components of their runs: the maximal
// runs of passable cells of each row, found from one byte per cell (1: passable), joined in
// a union-find forest whenever two runs of adjacent rows touch (they overlap once each is
// widened by a column on either side). The cost grows with the map's area only through the
// scan of the bytes, eight at a time where a row stays passable or blocked; the rest with
// the number of runs.
class RunComponents {
   public:
    RunComponents(const std::uint8_t* passable, int W, int H)
        : row_begin_(static_cast<std::size_t>(H) + 1) {
        for (int y = 0; y < H; ++y) {
            row_begin_[static_cast<std::size_t>(y)] = static_cast<int>(runs_.size());
            const std::uint8_t* row =
                passable + static_cast<std::size_t>(y) * static_cast<std::size_t>(W);
            int x = 0;
            while (true) {
                x = skip(row, x, W, 0);
                if (x == W) break;
                const int first = x;
                x = skip(row, x, W, 1);
                runs_.push_back({first, x - 1});
            }
        }
        row_begin_[static_cast<std::size_t>(H)] = static_cast<int>(runs_.size());
        parent_.resize(runs_.size());
        for (std::size_t k = 0; k < parent_.size(); ++k) parent_[k] = static_cast<int>(k);
        for (int y = 0; y + 1 < H; ++y) {
            const auto row = static_cast<std::size_t>(y);
            int i = row_begin_[row], j = row_begin_[row + 1];
            const int i_end = j, j_end = row_begin_[row + 2];
            while (i < i_end && j < j_end) {
                const Run& a = runs_[static_cast<std::size_t>(i)];
                const Run& b = runs_[static_cast<std::size_t>(j)];
                if (b.first <= a.last + 1 && a.first <= b.last + 1) unite(i, j);
                // The run that ends first touches no later run of the other row.
                if (a.last < b.last) {
                    ++i;
                } else {
                    ++j;
                }
            }
        }
    }

    //! The component of passable cell (x, y).
    [[nodiscard]] int component(int x, int y) {
        const auto first = runs_.begin() + row_begin_[static_cast<std::size_t>(y)];
        const auto last = runs_.begin() + row_begin_[static_cast<std::size_t>(y) + 1];
        const auto run =
            std::lower_bound(first, last, x, [](const Run& r, int c) { return r.last < c; });
        return find(static_cast<int>(run - runs_.begin()));
    }

   private:
    struct Run {
        int first, last;  // columns
    };

    // The first column from x on whose byte differs from `value` (W when none): whole words
    // of eight equal bytes are skipped at once.
    static int skip(const std::uint8_t* row, int x, int W, std::uint8_t value) {
        const std::uint64_t same = value == 0 ? 0 : 0x0101010101010101ull;
        while (x + 8 <= W) {
            std::uint64_t word = 0;
            std::memcpy(&word, row + x, sizeof word);
            if (word != same) break;
            x += 8;
        }
        while (x < W && row[x] == value) ++x;
        return x;
    }

    int find(int k) {
        while (parent_[static_cast<std::size_t>(k)] != k) {
            int& up = parent_[static_cast<std::size_t>(k)];
            up = parent_[static_cast<std::size_t>(up)];  // path halving
            k = up;
        }
        return k;
    }
    void unite(int a, int b) {
        a = find(a);
        b = find(b);
        if (a != b) parent_[static_cast<std::size_t>(std::max(a, b))] = std::min(a, b);
    }

    std::vector<Run> runs_;
    std::vector<int> row_begin_;  // the runs of row y: [row_begin_[y], row_begin_[y + 1])
    std::vector<int> parent_;
};

}  // namespace

const char* reach_name(Reach reach) {
    switch (reach) {
        case Reach::Joined: return "joined";
        case Reach::StartBlocked: return "start_blocked";
        case Reach::FinishBlocked: return "finish_blocked";
        case Reach::Apart: return "apart";
    }
    return "unknown";
}

Reach check_reachability(const ObstacleMap& map, const Segment& start, const Segment& finish,
                         double radius) {
    require_non_negative(radius, "radius");
    detail::require_on_map(map, start, "start");
    detail::require_on_map(map, finish, "finish");
    const int W = map.width(), H = map.height();
    const auto threshold =
        static_cast<float>(radius - kHalfDiagonal - 1e-3 * (1.0 + radius));
    const float* distance = map.distance().data();
    const auto index = [W](int x, int y) {
        return static_cast<std::size_t>(y) * static_cast<std::size_t>(W) +
               static_cast<std::size_t>(x);
    };
    const auto passable = [&](int x, int y) { return distance[index(x, y)] >= threshold; };

    std::vector<std::pair<int, int>> seeds;
    cells_near(map, start, [&](int x, int y) {
        if (passable(x, y)) seeds.emplace_back(x, y);
    });
    if (seeds.empty()) return Reach::StartBlocked;
    std::vector<std::pair<int, int>> targets;
    cells_near(map, finish, [&](int x, int y) {
        if (passable(x, y)) targets.emplace_back(x, y);
    });
    if (targets.empty()) return Reach::FinishBlocked;

    // Whether a cell near the finish shares a component with one near the start.
    std::vector<std::uint8_t> cells(static_cast<std::size_t>(W) * static_cast<std::size_t>(H));
    for (std::size_t i = 0; i < cells.size(); ++i) cells[i] = distance[i] >= threshold ? 1 : 0;
    RunComponents components(cells.data(), W, H);
    std::vector<int> start_components;
    for (const auto& [x, y] : seeds) start_components.push_back(components.component(x, y));
    std::sort(start_components.begin(), start_components.end());
    for (const auto& [x, y] : targets) {
        if (std::binary_search(start_components.begin(), start_components.end(),
                               components.component(x, y))) {
            return Reach::Joined;
        }
    }
    return Reach::Apart;
}

Reach check_reachability(const Problem& problem) {
    return check_reachability(problem.map, problem.start, problem.finish,
                              0.5 * problem.safety_width);
}

}  // namespace hpso
