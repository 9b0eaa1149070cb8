// Small fixtures shared by the C++ tests.
#pragma once

#include <cstdint>
#include <vector>

#include "hpso/map.hpp"
#include "hpso/problem.hpp"
#include "hpso/random.hpp"
#include "hpso/types.hpp"

namespace hpso::test {

// A height x width map with the filled rectangles [x0, x1) x [y0, y1) as obstacles; nothing
// beyond its edge unless `edge` says so (the algorithms' tests start and end on the edge).
struct Rect {
    int x0, y0, x1, y1;
};

inline ObstacleMap map_with(int height, int width, const std::vector<Rect>& rects,
                            MapEdge edge = MapEdge::Free) {
    std::vector<std::uint8_t> bitmap(static_cast<std::size_t>(height * width), 0);
    for (const Rect& r : rects) {
        for (int y = r.y0; y < r.y1; ++y) {
            for (int x = r.x0; x < r.x1; ++x) bitmap[static_cast<std::size_t>(y * width + x)] = 1;
        }
    }
    return ObstacleMap::from_vector(std::move(bitmap), height, width, 0.01, edge);
}

using Rng = SplitMix64;  // reproducible uniforms

// Total length of a polyline, pixels.
inline double length_of(const PathPoints& path) {
    double length = 0.0;
    for (Eigen::Index k = 1; k < path.rows(); ++k) length += (path.row(k) - path.row(k - 1)).norm();
    return length;
}

// A problem on a 200 x 200 map: start point (100, 199), finish along the top row.
inline Problem problem_on(const ObstacleMap& map, double safety_width) {
    return Problem{map, Segment{Vec2(100, 199), Vec2(100, 199)}, Segment{Vec2(0, 0), Vec2(199, 0)},
                   safety_width};
}

// The rectangle's pixel centres [x0, x1 - 1] x [y0, y1 - 1] as a polygon: exactly what the
// raster's fitness sees, so L* on it bounds every collision-free path from below.
inline std::vector<Vec2> centres_of(const Rect& r) {
    return {Vec2(r.x0, r.y0), Vec2(r.x1 - 1, r.y0), Vec2(r.x1 - 1, r.y1 - 1), Vec2(r.x0, r.y1 - 1)};
}

}  // namespace hpso::test
