//! \file types.hpp
//! Value types shared by every part of the planner: points, segments, paths, errors.
//!
//! Coordinates are in pixels: x to the right, y down. Pixel (c, r) is centred at
//! (x = c, y = r), so a map of H rows and W columns spans [-0.5, W - 0.5] x [-0.5, H - 0.5]
//! and every path vertex lies in [0, W - 1] x [0, H - 1].
#pragma once

#include <Eigen/Core>
#include <stdexcept>
#include <string>
#include <string_view>

namespace hpso {

using Vec2 = Eigen::Vector2d;

//! Path vertices, one row (x, y) per vertex; row-major so numpy (N, 2) arrays map directly.
using PathPoints = Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor>;

//! A straight segment from a to b; a point is the degenerate segment a == b.
struct Segment {
    Vec2 a = Vec2::Zero();
    Vec2 b = Vec2::Zero();

    //! The point a + t (b - a) for t in [0, 1].
    [[nodiscard]] Vec2 at(double t) const { return a + t * (b - a); }
    [[nodiscard]] double length() const { return (b - a).norm(); }
    //! The point of the segment nearest q (a for a point segment).
    [[nodiscard]] Vec2 nearest(const Vec2& q) const {
        const Vec2 d = b - a;
        const double len2 = d.squaredNorm();
        if (len2 == 0.0) return a;
        const double t = (q - a).dot(d) / len2;
        return a + (t < 0.0 ? 0.0 : (t > 1.0 ? 1.0 : t)) * d;
    }
    [[nodiscard]] bool is_point() const { return a == b; }
};

//! Thrown on misuse: invalid arguments, shapes or parameters given by the caller.
//! pybind11 turns every std::invalid_argument into Python's ValueError.
class InvalidArgument : public std::invalid_argument {
   public:
    using std::invalid_argument::invalid_argument;
};

//! The z component of the cross product of two plane vectors: positive when b turns left of a.
inline double cross(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

//! The pixel index of a coordinate: std::lround (halves away from zero) for |v| < 2^52,
//! without the library call (which the compiler cannot inline). Truncation is exact and so is
//! the fraction left over, so the two always agree.
inline long pixel_round(double v) {
    const auto r = static_cast<long>(v);
    const double fraction = v - static_cast<double>(r);
    return r + static_cast<long>(fraction >= 0.5) - static_cast<long>(fraction <= -0.5);
}

//! Throws InvalidArgument("<name> must be finite, got <value>") unless value is finite.
void require_finite(double value, std::string_view name);

//! Throws InvalidArgument unless value is finite and >= 0 (or > 0 when strict).
void require_non_negative(double value, std::string_view name, bool strict = false);

}  // namespace hpso
