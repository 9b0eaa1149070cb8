//! \file problem.hpp
//! A planning problem: where the robot starts, where the finish line is, how wide it is.
#pragma once

#include "hpso/map.hpp"
#include "hpso/types.hpp"

namespace hpso {

//! The map, a start segment (a point is a degenerate segment), a finish segment, all in
//! pixels, and the robot's safety width w in pixels (the width of the safety region).
struct Problem {
    ObstacleMap map;
    Segment start;
    Segment finish;
    double safety_width = 40.0;  // not in paper: robot width at 1 cm/px, adult size

    //! Bottom edge to top edge of `map`: the defaults of a robot looking up its field.
    static Problem with_default_segments(const ObstacleMap& map, double safety_width = 40.0);

    //! Throws InvalidArgument naming the bad member: segments outside the map or not finite,
    //! a negative or non-finite safety width.
    void validate() const;
};

}  // namespace hpso
