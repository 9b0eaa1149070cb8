// Small fixtures shared by the C++ tests.
#pragma once

#include <cstdint>
#include <vector>

#include "hpso/map.hpp"
#include "hpso/random.hpp"

namespace hpso::test {

// A height x width map with the filled rectangles [x0, x1) x [y0, y1) as obstacles.
struct Rect {
    int x0, y0, x1, y1;
};

inline ObstacleMap map_with(int height, int width, const std::vector<Rect>& rects) {
    std::vector<std::uint8_t> bitmap(static_cast<std::size_t>(height * width), 0);
    for (const Rect& r : rects) {
        for (int y = r.y0; y < r.y1; ++y) {
            for (int x = r.x0; x < r.x1; ++x) bitmap[static_cast<std::size_t>(y * width + x)] = 1;
        }
    }
    return ObstacleMap::from_vector(std::move(bitmap), height, width);
}

using Rng = SplitMix64;  // reproducible uniforms

}  // namespace hpso::test
