//! \file corridor.hpp
//! The corridor search (not in the paper): a global any-angle path on a coarse clearance grid.
//!
//! The swarm and the refinement stage are local: they improve a path inside the corridor the
//! first collision-free particle happened to find, which is often not the shortest one. This
//! stage picks the corridor globally and fast enough to run before every plan. It reads only what the planner reads, the bitmap's distance map, so
//! it works on a field seen by the robot's camera as well as on a generated one.
//!
//! The map is covered by square cells of `cell` pixels, each with at most one vertex. In open
//! space it is the cell's centre pixel. In a cell near an obstacle or inside a gap barely wider
//! than the robot (no pixel centre keeps more than a pixel beyond w / 2), it is the point found
//! by moving the cell's clearest pixel straight away from its nearest obstacle pixel centre
//! until a second one is as near: a point on the medial axis, at sub-pixel precision, when
//! that keeps more than w / 2 from every obstacle pixel centre (the fitness check's
//! condition); else the clearest pixel when that one does; else none. A gap whose two sides'
//! pixel centres lie 21 px apart for a 20 px robot, with every pixel centre in it exactly
//! w / 2 from one side, opens this way (for a radius plus four cell diagonals beyond 255 px
//! the vertices stay on pixel centres). Vertices are placed when the search first looks at
//! a cell. Whether two vertices see each other is decided on the
//! distance map: sphere tracing (the distance to the nearest obstacle pixel centre is
//! 1-Lipschitz) settles most of a segment, and the fitness evaluator checks exactly the rest
//! that passes within about a pixel of w / 2. Every path returned is therefore collision free
//! under the swarm's own check, and no safety margin beyond w / 2 closes a gap.
//!
//! The search is Lazy Theta* (Nash, Daniel and Koenig, 2010): A* over the 8-connected cells
//! whose parents may be any visible earlier vertex, so its paths bend only where an obstacle
//! forces them to and their lengths rank corridors almost as the true lengths do. It starts
//! from every passable cell on the start segment (the start vertex slides along it), ends at
//! the first cell taken from the queue that sees the finish segment from within a cell
//! diagonal, the heuristic being the straight distance to the finish segment, and the path is
//! pulled taut over its own vertices at the end.
//!
//! One vertex per cell is the limit: through a very narrow gap only a path nearly along its
//! axis passes, and a coarse grid may offer none. The refinement stage afterwards pulls the
//! path taut against the obstacles (BENCHMARKS.md compares the result with the raster's
//! optimum on generated fields).
#pragma once

#include <cstdint>
#include <optional>

#include "hpso/fitness.hpp"
#include "hpso/problem.hpp"
#include "hpso/types.hpp"

namespace hpso {

struct CorridorConfig {
    //! Cell side in pixels; 0 (the default): a third of the safety radius w / 2, rounded down
    //! (6 px for the adult robot's 20 px at 1 cm/px, 4 px for the kid's 12.5 px; see
    //! auto_cell). The grid has H W / cell^2 cells; smaller cells cost more but open more of
    //! the gaps that are barely wider than the robot.
    int cell = 0;
    //! Stop after expanding this many cells without reaching the finish; 0: no limit.
    std::int64_t max_expansions = 0;
    //! Pixels the grid is shifted by along both axes, in [0, cell) of the cell size used:
    //! cell (ix, iy) holds the pixels [ix cell - offset, (ix + 1) cell - offset) x ...
    int offset = 0;
    //! Throws InvalidArgument naming the first bad field.
    void validate() const;
};

//! The cell size CorridorConfig::cell = 0 stands for: max(1, floor(safety_radius / 3)), at
//! most 64.
[[nodiscard]] int auto_cell(double safety_radius);

struct CorridorStats {
    bool found = false;
    int cell = 0;  //!< the cell size used, pixels
    int grid_width = 0, grid_height = 0;  //!< cells
    //! Cells the search looked at (their vertices are placed on demand), and of those the
    //! ones with a vertex.
    std::int64_t examined_cells = 0;
    std::int64_t passable_cells = 0;
    std::int64_t expanded = 0;    //!< cells taken from the queue
    std::int64_t sight_checks = 0;  //!< line-of-sight tests between vertices
    std::int64_t exact_checks = 0;  //!< of those, settled by the fitness evaluator
    double length = 0.0;          //!< of the path returned, pixels; 0 when none
};

//! What corridor_path returns: the path, when one was found, and what the search did.
struct CorridorOutcome {
    //! A collision-free path (first vertex on the start segment, last on the finish segment,
    //! any number of vertices >= 2); nothing when no corridor is open on the grid (which does
    //! not prove that none exists, see above) or the expansion budget ran out.
    std::optional<PathPoints> path;
    CorridorStats stats;
};

//! The grid search for the corridor it finds shortest. `evaluator` gives the map and the
//! safety width; its map must have the problem's size. Deterministic. Throws InvalidArgument
//! for a bad config or problem.
[[nodiscard]] CorridorOutcome corridor_path(const FitnessEvaluator& evaluator,
                                            const Problem& problem,
                                            const CorridorConfig& config = {});

}  // namespace hpso
