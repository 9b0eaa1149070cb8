// Small fixtures shared by the C++ tests.
#pragma once

#include <cstdint>
#include <vector>

#include "hpso/map.hpp"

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

// A reproducible uniform double in [0, 1) (splitmix64).
struct Rng {
    std::uint64_t state;
    std::uint64_t next() {
        std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
};

}  // namespace hpso::test
