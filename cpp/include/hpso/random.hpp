//! \file random.hpp
//! A small, portable random number generator: the same seed gives the same numbers with
//! any compiler and standard library (std:: distributions differ between them).
#pragma once

#include <cstdint>
#include <cstring>

namespace hpso {

//! SplitMix64 (Steele, Lea and Flood, 2014): 64-bit state, passes BigCrush.
struct SplitMix64 {
    //! What every draw adds to the state: k draws from state s leave s + k kIncrement.
    static constexpr std::uint64_t kIncrement = 0x9E3779B97F4A7C15ull;
    std::uint64_t state = 0;

    std::uint64_t next() {
        std::uint64_t z = (state += kIncrement);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    //! Uniform in [0, 1) with 53 random bits.
    double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
    //! Two uniforms in [0, 1) with 32 random bits each, from one draw.
    void uniform_pair(double& a, double& b) {
        const std::uint64_t z = next();
        a = high_uniform(z);
        b = low_uniform(z);
    }
    //! The uniforms of uniform_pair() from a draw z of next(): the high and the low 32 bits
    //! times 2^-32. The integer becomes a double exactly by placing it in the mantissa of
    //! 2^52 and subtracting 2^52, the same value as a conversion, in integer and double
    //! operations that vectorise.
    static double high_uniform(std::uint64_t z) { return from_32_bits(z >> 32); }
    static double low_uniform(std::uint64_t z) { return from_32_bits(z & 0xFFFFFFFFull); }

   private:
    static double from_32_bits(std::uint64_t bits) {
        const std::uint64_t shifted = 0x4330000000000000ull | bits;  // 2^52 + bits
        double value = 0.0;
        std::memcpy(&value, &shifted, sizeof value);
        return (value - 0x1.0p52) * 0x1.0p-32;
    }
};

}  // namespace hpso
