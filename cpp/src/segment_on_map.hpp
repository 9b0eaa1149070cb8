// Internal: the check that a segment's ends are finite and lie on the map's pixel centres,
// shared by Problem::validate and check_reachability so that both refuse the same ends with
// the same messages.
#pragma once

#include <string>

#include "hpso/map.hpp"
#include "hpso/types.hpp"

namespace hpso::detail {

//! InvalidArgument naming `name` when an end of `s` is not finite ("<name>.a.x must be
//! finite", ...) or lies outside [0, W - 1] x [0, H - 1] ("<name> endpoint (x, y) lies
//! outside the map ...").
void require_on_map(const ObstacleMap& map, const Segment& s, const std::string& name);

}  // namespace hpso::detail
