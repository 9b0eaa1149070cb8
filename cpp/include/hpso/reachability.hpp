//! \file reachability.hpp
//! A proof that no collision-free path exists, settled on the distance map in one pass.
//!
//! A path is collision free when no obstacle pixel centre (nor, with MapEdge::Obstacle, a
//! pixel centre just beyond the edge) lies within r of it (fitness.hpp, r = w / 2). Every
//! path vertex lies in [0, W - 1] x [0, H - 1], so every point q of a path lies in the cell
//! of some pixel centre c = round(q) of the map, at most sqrt(1/2) px from q; if q keeps more
//! than r from every obstacle, c keeps more than r - sqrt(1/2). Call such cells passable. The
//! cells a continuous curve crosses are 8-connected, its first cell lies within sqrt(1/2) of
//! the start segment and its last within sqrt(1/2) of the finish segment. So when no
//! 8-connected chain of passable cells joins a passable cell near the start to one near the
//! finish, no collision-free path exists: a proof, never a guess. A request that passes may
//! still have no path (the check only rules out the impossible ones).
//!
//! The distance map is float32: a cell counts as passable when its distance is at least
//! r - sqrt(1/2) - 1e-3 (1 + r), a margin far wider than its rounding error, so that the check
//! errs only towards "joined". Cost: microseconds when no cell near an end is passable, else
//! one pass over the map's cells and the union of their passable row runs into 8-connected
//! components (under a millisecond on 512 x 512 px).
#pragma once

#include "hpso/map.hpp"
#include "hpso/problem.hpp"
#include "hpso/types.hpp"

namespace hpso {

//! The verdict of check_reachability.
enum class Reach {
    Joined,         //!< a chain of passable cells joins start and finish: a path may exist
    StartBlocked,   //!< no passable cell lies within sqrt(1/2) px of the start segment
    FinishBlocked,  //!< no passable cell lies within sqrt(1/2) px of the finish segment
    Apart,          //!< both have passable cells, but no chain of them joins the two
};

//! "joined", "start_blocked", "finish_blocked", "apart".
[[nodiscard]] const char* reach_name(Reach reach);

//! Whether free space at clearance `radius` (pixels; the robot's w / 2) can join the start
//! segment to the finish segment on `map` (see the file's notes). Any verdict but
//! Reach::Joined proves that no path from start to finish keeps more than `radius` from every
//! obstacle pixel centre. Deterministic, no state, safe to call from any thread. Throws
//! InvalidArgument for a non-finite or negative radius or a segment with an end outside
//! [0, W - 1] x [0, H - 1] or not finite.
[[nodiscard]] Reach check_reachability(const ObstacleMap& map, const Segment& start,
                                       const Segment& finish, double radius);
//! The check for a problem's start and finish at radius w / 2.
[[nodiscard]] Reach check_reachability(const Problem& problem);

}  // namespace hpso
