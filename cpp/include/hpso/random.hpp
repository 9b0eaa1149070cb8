//! \file random.hpp
//! A small, portable random number generator: the same seed gives the same numbers with
//! any compiler and standard library (std:: distributions differ between them).
#pragma once

#include <cstdint>

namespace hpso {

//! SplitMix64 (Steele, Lea and Flood, 2014): 64-bit state, passes BigCrush.
struct SplitMix64 {
    std::uint64_t state = 0;

    std::uint64_t next() {
        std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    //! Uniform in [0, 1) with 53 random bits.
    double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
    //! Two uniforms in [0, 1) with 32 random bits each, from one draw.
    void uniform_pair(double& a, double& b) {
        const std::uint64_t z = next();
        a = static_cast<double>(z >> 32) * 0x1.0p-32;
        b = static_cast<double>(z & 0xFFFFFFFFull) * 0x1.0p-32;
    }
};

}  // namespace hpso
