// Problem defaults and validation.
#include "hpso/problem.hpp"

#include <string>
#include <utility>

#include "segment_on_map.hpp"

namespace hpso {

Problem Problem::with_default_segments(const ObstacleMap& map, double safety_width) {
    const double right = map.width() - 1.0;
    const double bottom = map.height() - 1.0;
    return Problem{map, Segment{Vec2(0.0, bottom), Vec2(right, bottom)},
                   Segment{Vec2(0.0, 0.0), Vec2(right, 0.0)}, safety_width};
}

void detail::require_on_map(const ObstacleMap& map, const Segment& s, const std::string& name) {
    for (const auto& [p, end] : {std::pair{s.a, "a"}, std::pair{s.b, "b"}}) {
        require_finite(p.x(), name + "." + end + ".x");
        require_finite(p.y(), name + "." + end + ".y");
        if (!map.contains(p)) {
            throw InvalidArgument(name + " endpoint (" + std::to_string(p.x()) + ", " +
                                  std::to_string(p.y()) + ") lies outside the map [0, " +
                                  std::to_string(map.width() - 1) + "] x [0, " +
                                  std::to_string(map.height() - 1) + "]");
        }
    }
}

void Problem::validate() const {
    detail::require_on_map(map, start, "start");
    detail::require_on_map(map, finish, "finish");
    require_non_negative(safety_width, "safety_width");
}

}  // namespace hpso
