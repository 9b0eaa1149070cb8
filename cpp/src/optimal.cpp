// The exact shortest path with clearance (optimal.hpp): a tangent visibility graph on the
// obstacle polygons grown by a disc of radius r, searched with Dijkstra's algorithm.
//
// Geometry in plain doubles, pixel coordinates. Angles are measured with atan2 in the
// coordinate frame as given (x right, y down), so "increasing angle" is clockwise on screen;
// nothing here depends on which way that looks.
#include "hpso/optimal.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <string>
#include <utility>

#include <opencv2/imgproc.hpp>

#include "hpso/interrupt.hpp"
#include "hpso/reachability.hpp"

namespace hpso {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTwoPi = 2.0 * kPi;
constexpr double kInfinity = std::numeric_limits<double>::infinity();
// Slack (radians) when asking whether a direction lies in a vertex's normal cone: a tangent
// point on the cone's edge (a path along a grown edge) must not be lost to rounding. A
// direction that far outside the cone costs r (1 - cos 1e-9) of clearance, nothing.
constexpr double kAngleTolerance = 1e-9;
// A polygon whose vertices all lie this close (pixels) to one line is that line segment.
constexpr double kCollinearTolerance = 1e-9;

Vec2 unit_at(double angle) { return {std::cos(angle), std::sin(angle)}; }
Vec2 rotated(const Vec2& v, double angle) {
    const double c = std::cos(angle), s = std::sin(angle);
    return {c * v.x() - s * v.y(), s * v.x() + c * v.y()};
}

double point_segment_distance2(const Vec2& p, const Vec2& a, const Vec2& b) {
    const Vec2 d = b - a;
    const double len2 = d.squaredNorm();
    const double t = len2 > 0.0 ? std::clamp((p - a).dot(d) / len2, 0.0, 1.0) : 0.0;
    return (p - (a + t * d)).squaredNorm();
}

// [a, b] and [c, d] cross at a point interior to both. Touching and collinear overlaps are
// left to the endpoint distances, which are then 0 anyway.
bool segments_cross(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
    const double o1 = cross(b - a, c - a), o2 = cross(b - a, d - a);
    const double o3 = cross(d - c, a - c), o4 = cross(d - c, b - c);
    return ((o1 > 0.0 && o2 < 0.0) || (o1 < 0.0 && o2 > 0.0)) &&
           ((o3 > 0.0 && o4 < 0.0) || (o3 < 0.0 && o4 > 0.0));
}

double segment_segment_distance2(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
    if (segments_cross(a, b, c, d)) return 0.0;
    return std::min({point_segment_distance2(a, c, d), point_segment_distance2(b, c, d),
                     point_segment_distance2(c, a, b), point_segment_distance2(d, a, b)});
}

// An axis-aligned box; `grown` widens it by a distance on every side.
struct Box {
    Vec2 lo = Vec2::Constant(kInfinity), hi = Vec2::Constant(-kInfinity);

    void add(const Vec2& p) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
    }
    [[nodiscard]] bool overlaps(const Box& other, double grown) const {
        return lo.x() - grown <= other.hi.x() && other.lo.x() <= hi.x() + grown &&
               lo.y() - grown <= other.hi.y() && other.lo.y() <= hi.y() + grown;
    }
    [[nodiscard]] bool contains(const Vec2& p) const {
        return p.x() >= lo.x() && p.x() <= hi.x() && p.y() >= lo.y() && p.y() <= hi.y();
    }
};

Box box_of(const Vec2& a, const Vec2& b) {
    Box box;
    box.add(a);
    box.add(b);
    return box;
}

// An obstacle outline: repeated vertices dropped; a collinear polygon reduced to the two
// ends of its segment, a point to one vertex.
struct Polygon {
    std::vector<Vec2> vertices;
    Box box;

    [[nodiscard]] std::size_t size() const { return vertices.size(); }
    [[nodiscard]] const Vec2& edge_start(std::size_t k) const { return vertices[k]; }
    [[nodiscard]] const Vec2& edge_end(std::size_t k) const {
        return vertices[k + 1 == vertices.size() ? 0 : k + 1];
    }
};

// Even-odd rule, as the raster's scanline fill: a point on the outline may go either way,
// which the distance checks make irrelevant (its distance is 0 then).
bool inside(const Vec2& p, const Polygon& polygon) {
    if (polygon.size() < 3 || !polygon.box.contains(p)) return false;
    bool in = false;
    for (std::size_t k = 0; k < polygon.size(); ++k) {
        const Vec2& a = polygon.edge_start(k);
        const Vec2& b = polygon.edge_end(k);
        if ((a.y() > p.y()) != (b.y() > p.y())) {
            const double x = a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y());
            if (p.x() < x) in = !in;
        }
    }
    return in;
}

// The circle of radius r around a convex vertex, restricted to the vertex's exterior normal
// cone: the directions u with start_angle + turn * alpha, alpha in [0, span]. Its tangent
// points (graph nodes) sit at cone offsets alpha.
struct Circle {
    Vec2 centre;
    double start_angle = 0.0;  // absolute angle of the cone's first direction
    double turn = 1.0;         // +1: offsets grow with the absolute angle, -1: against it
    double span = 0.0;         // cone width, (0, pi] for a polygon, 2 pi for a point
    std::vector<int> nodes;

    // The cone offset of direction u, or a negative number when u lies outside the cone.
    [[nodiscard]] double offset_of(const Vec2& u) const {
        double alpha = turn * (std::atan2(u.y(), u.x()) - start_angle);
        alpha = std::remainder(alpha, kTwoPi);  // (-pi, pi]
        if (alpha < -kAngleTolerance) alpha += kTwoPi;
        if (alpha > span + kAngleTolerance) return -1.0;
        return std::clamp(alpha, 0.0, span);
    }
    [[nodiscard]] double angle_at(double alpha) const { return start_angle + turn * alpha; }
};

// Builds the convex vertex circles of one polygon.
void add_circles(const Polygon& polygon, std::vector<Circle>& circles) {
    const std::size_t n = polygon.size();
    if (n == 1) {
        circles.push_back({polygon.vertices[0], 0.0, 1.0, kTwoPi, {}});
        return;
    }
    if (n == 2) {  // a segment: a half circle at each end
        const Vec2 d = polygon.vertices[1] - polygon.vertices[0];
        const double along = std::atan2(d.y(), d.x());
        circles.push_back({polygon.vertices[1], along - kPi / 2.0, 1.0, kPi, {}});
        circles.push_back({polygon.vertices[0], along + kPi / 2.0, 1.0, kPi, {}});
        return;
    }
    double area2 = 0.0;
    for (std::size_t k = 0; k < n; ++k) area2 += cross(polygon.edge_start(k), polygon.edge_end(k));
    const double orientation = area2 > 0.0 ? 1.0 : -1.0;
    for (std::size_t k = 0; k < n; ++k) {
        const Vec2& previous = polygon.vertices[(k + n - 1) % n];
        const Vec2& vertex = polygon.vertices[k];
        const Vec2& next = polygon.vertices[(k + 1) % n];
        const Vec2 d_in = vertex - previous, d_out = next - vertex;
        const double bend = orientation * cross(d_in, d_out);
        // Convex: turning towards the interior; a spike (a U-turn) counts, with span pi.
        if (!(bend > 0.0 || (bend == 0.0 && d_in.dot(d_out) < 0.0))) continue;
        const Vec2 n_in = orientation * Vec2(d_in.y(), -d_in.x()).normalized();
        const Vec2 n_out = orientation * Vec2(d_out.y(), -d_out.x()).normalized();
        const double span = std::atan2(std::abs(cross(n_in, n_out)), n_in.dot(n_out));
        circles.push_back({vertex, std::atan2(n_in.y(), n_in.x()), orientation, span, {}});
    }
}

Polygon make_polygon(const std::vector<Vec2>& raw) {
    Polygon polygon;
    for (const Vec2& v : raw) {
        if (polygon.vertices.empty() || v != polygon.vertices.back()) polygon.vertices.push_back(v);
    }
    while (polygon.vertices.size() > 1 && polygon.vertices.back() == polygon.vertices.front()) {
        polygon.vertices.pop_back();
    }
    // Collinear (or a single point): keep the two extremes of the segment.
    const Vec2 origin = polygon.vertices[0];
    Vec2 far = origin;
    for (const Vec2& v : polygon.vertices) {
        if ((v - origin).squaredNorm() > (far - origin).squaredNorm()) far = v;
    }
    if (far == origin) {
        polygon.vertices.resize(1);
    } else {
        const Vec2 axis = (far - origin).normalized();
        bool collinear = true;
        double lo = 0.0, hi = 0.0;
        for (const Vec2& v : polygon.vertices) {
            collinear = collinear && std::abs(cross(axis, v - origin)) <= kCollinearTolerance;
            lo = std::min(lo, axis.dot(v - origin));
            hi = std::max(hi, axis.dot(v - origin));
        }
        if (collinear) {
            Vec2 low = origin, high = origin;
            for (const Vec2& v : polygon.vertices) {
                if (axis.dot(v - origin) == lo) low = v;
                if (axis.dot(v - origin) == hi) high = v;
            }
            polygon.vertices = {low, high};
        }
    }
    for (const Vec2& v : polygon.vertices) polygon.box.add(v);
    return polygon;
}

// A directed graph edge: a straight segment (circle < 0) or an arc of a circle from cone
// offset `from_offset` through the signed change `sweep`.
struct Edge {
    int to = 0;
    double length = 0.0;
    int circle = -1;
    double from_offset = 0.0;
    double sweep = 0.0;
};

// The nodes of a path from the start, each with the edge that led to it (none for the start).
using Route = std::vector<std::pair<int, const Edge*>>;

struct Node {
    Vec2 point;
    int circle = -1;  // -1: the start or a finish point
    double offset = 0.0;
    bool target = false;
};

// The scene: polygons, circles, the rectangle, the clearance; checks and the graph.
class TangentGraph {
   public:
    TangentGraph(std::vector<Polygon> polygons, double radius, int width, int height,
                 double inset)
        : polygons_(std::move(polygons)),
          r_(radius),
          left_(inset),
          top_(inset),
          right_(width - 1.0 - inset),
          bottom_(height - 1.0 - inset) {
        const double threshold = r_ - kOptimalTolerance;
        threshold2_ = threshold * threshold;
        threshold_ = threshold;
        for (const Polygon& p : polygons_) add_circles(p, circles_);
        // A circle around a vertex buried in another obstacle has no clear point.
        circles_.erase(std::remove_if(circles_.begin(), circles_.end(),
                                      [&](const Circle& c) { return buried(c.centre); }),
                       circles_.end());
    }

    [[nodiscard]] bool in_rectangle(const Vec2& p) const {
        return p.x() >= left_ - kOptimalTolerance && p.y() >= top_ - kOptimalTolerance &&
               p.x() <= right_ + kOptimalTolerance && p.y() <= bottom_ + kOptimalTolerance;
    }

    // p keeps the clearance from every polygon and lies in the rectangle.
    [[nodiscard]] bool point_clear(const Vec2& p) const { return segment_clear(p, p); }

    [[nodiscard]] bool segment_clear(const Vec2& a, const Vec2& b) const {
        if (!in_rectangle(a) || !in_rectangle(b)) return false;
        const Box box = box_of(a, b);
        for (const Polygon& polygon : polygons_) {
            if (!polygon.box.overlaps(box, r_)) continue;
            if (inside(a, polygon)) return false;
            for (std::size_t k = 0; k < polygon.size(); ++k) {
                const Vec2& c = polygon.edge_start(k);
                const Vec2& d = polygon.edge_end(k);
                if (!box_of(c, d).overlaps(box, r_)) continue;
                if (segment_segment_distance2(a, b, c, d) < threshold2_) return false;
            }
        }
        return true;
    }

    // The arc of `circle` from absolute angle `from` through `sweep` >= 0 (increasing
    // angle) keeps the clearance from every polygon and lies in the rectangle.
    [[nodiscard]] bool arc_clear(const Circle& circle, double from, double sweep) const {
        const Vec2& c = circle.centre;
        Box box;
        box.add(c + r_ * unit_at(from));
        box.add(c + r_ * unit_at(from + sweep));
        for (int quarter = 0; quarter < 4; ++quarter) {
            const Vec2 u = unit_at(quarter * kPi / 2.0);
            if (in_arc(u, from, sweep)) box.add(c + r_ * u);
        }
        if (!in_rectangle(box.lo) || !in_rectangle(box.hi)) return false;
        const Vec2 first = c + r_ * unit_at(from);
        for (const Polygon& polygon : polygons_) {
            if (!polygon.box.overlaps(box, r_)) continue;
            if (inside(first, polygon)) return false;
            for (std::size_t k = 0; k < polygon.size(); ++k) {
                const Vec2& a = polygon.edge_start(k);
                const Vec2& b = polygon.edge_end(k);
                if (!box_of(a, b).overlaps(box, r_)) continue;
                if (!arc_clear_of_segment(c, from, sweep, a, b)) return false;
            }
        }
        return true;
    }

    [[nodiscard]] const std::vector<Circle>& circles() const { return circles_; }
    [[nodiscard]] const std::vector<Polygon>& polygons() const { return polygons_; }
    [[nodiscard]] double radius() const { return r_; }
    [[nodiscard]] double left() const { return left_; }
    [[nodiscard]] double top() const { return top_; }
    [[nodiscard]] double right() const { return right_; }
    [[nodiscard]] double bottom() const { return bottom_; }

    // ---- the graph -----------------------------------------------------------------------

    int add_node(const Vec2& point, int circle, double offset, bool target) {
        nodes_.push_back({point, circle, offset, target});
        adjacency_.emplace_back();
        const int index = static_cast<int>(nodes_.size()) - 1;
        if (circle >= 0) circles_[static_cast<std::size_t>(circle)].nodes.push_back(index);
        return index;
    }

    void add_segment(int from, int to) {
        const double length = (nodes_[static_cast<std::size_t>(to)].point -
                               nodes_[static_cast<std::size_t>(from)].point)
                                  .norm();
        adjacency_[static_cast<std::size_t>(from)].push_back({to, length, -1, 0.0, 0.0});
        adjacency_[static_cast<std::size_t>(to)].push_back({from, length, -1, 0.0, 0.0});
        ++edges_;
    }

    void add_arc(int circle, int from, int to, double sweep) {
        const double from_offset = nodes_[static_cast<std::size_t>(from)].offset;
        const double to_offset = nodes_[static_cast<std::size_t>(to)].offset;
        const double length = r_ * std::abs(sweep);
        adjacency_[static_cast<std::size_t>(from)].push_back(
            {to, length, circle, from_offset, sweep});
        adjacency_[static_cast<std::size_t>(to)].push_back(
            {from, length, circle, to_offset, -sweep});
        ++edges_;
    }

    // Joins a free point (the start or a finish point) to the tangent points of `circle` seen
    // from it, adding those that lie in the cone and whose segment is clear.
    void connect_point_to_circle(int point_node, int circle_index) {
        const Circle& circle = circles_[static_cast<std::size_t>(circle_index)];
        const Vec2 q = nodes_[static_cast<std::size_t>(point_node)].point;
        const Vec2 w = q - circle.centre;
        const double d = w.norm();
        if (d < r_ - kOptimalTolerance) return;
        const Vec2 w_unit = w / d;
        // The point on the circle is its own tangent point; else the two tangents.
        const double beta = d <= r_ + kOptimalTolerance ? 0.0 : std::acos(r_ / d);
        const int count = beta == 0.0 ? 1 : 2;
        for (int side = 0; side < count; ++side) {
            const Vec2 u = rotated(w_unit, side == 0 ? beta : -beta);
            const double offset = circle.offset_of(u);
            if (offset < 0.0) continue;
            const Vec2 p = circle.centre + r_ * u;
            if (!segment_clear(p, q)) continue;
            add_segment(point_node, add_node(p, circle_index, offset, false));
        }
    }

    // The (up to) four bitangents of two circles that are locally tangent in both cones.
    void connect_circles(int i, int j) {
        const Circle& ci = circles_[static_cast<std::size_t>(i)];
        const Circle& cj = circles_[static_cast<std::size_t>(j)];
        const Vec2 w = cj.centre - ci.centre;
        const double d = w.norm();
        if (d <= kOptimalTolerance) return;
        const Vec2 w_unit = w / d;
        Vec2 radial_i[4], radial_j[4];
        int count = 0;
        const Vec2 normal(-w_unit.y(), w_unit.x());
        radial_i[count] = normal;  // outer tangents: both points on the same side
        radial_j[count++] = normal;
        radial_i[count] = -normal;
        radial_j[count++] = -normal;
        if (d >= 2.0 * r_ - kOptimalTolerance) {  // inner tangents cross between the circles
            const double beta = std::acos(std::min(1.0, 2.0 * r_ / d));
            for (const double angle : {beta, -beta}) {
                radial_i[count] = rotated(w_unit, angle);
                radial_j[count] = -radial_i[count];
                ++count;
            }
        }
        for (int k = 0; k < count; ++k) {
            const double offset_i = ci.offset_of(radial_i[k]);
            if (offset_i < 0.0) continue;
            const double offset_j = cj.offset_of(radial_j[k]);
            if (offset_j < 0.0) continue;
            const Vec2 pi = ci.centre + r_ * radial_i[k];
            const Vec2 pj = cj.centre + r_ * radial_j[k];
            if (!segment_clear(pi, pj)) continue;
            const int a = add_node(pi, i, offset_i, false);
            const int b = add_node(pj, j, offset_j, false);
            add_segment(a, b);
        }
    }

    // Perpendicular drops from the circle onto the finish segment [fa, fb] (not a point).
    void connect_circle_to_finish(int circle_index, const Segment& finish) {
        const Circle& circle = circles_[static_cast<std::size_t>(circle_index)];
        const Vec2 d = finish.b - finish.a;
        const double length = d.norm();
        const Vec2 along = d / length;
        for (const Vec2& u : {along, Vec2(-along)}) {
            const double offset = circle.offset_of(u);
            if (offset < 0.0) continue;
            const Vec2 p = circle.centre + r_ * u;
            double t = (p - finish.a).dot(along) / length;
            if (t < -kOptimalTolerance / length || t > 1.0 + kOptimalTolerance / length) continue;
            t = std::clamp(t, 0.0, 1.0);
            const Vec2 foot = finish.at(t);
            if (!segment_clear(p, foot)) continue;
            const int a = add_node(p, circle_index, offset, false);
            add_segment(a, add_node(foot, -1, 0.0, true));
        }
    }

    // Arcs between consecutive tangent points of every circle.
    void connect_arcs() {
        for (std::size_t index = 0; index < circles_.size(); ++index) {
            interruption_point();
            Circle& circle = circles_[index];
            std::vector<int>& nodes = circle.nodes;
            std::stable_sort(nodes.begin(), nodes.end(), [&](int a, int b) {
                return nodes_[static_cast<std::size_t>(a)].offset <
                       nodes_[static_cast<std::size_t>(b)].offset;
            });
            const auto circle_id = static_cast<int>(index);
            const std::size_t n = nodes.size();
            const bool full = circle.span >= kTwoPi;
            for (std::size_t k = 0; k + 1 < n || (full && n > 1 && k < n); ++k) {
                const int a = nodes[k];
                const int b = nodes[(k + 1) % n];
                const double alpha_a = nodes_[static_cast<std::size_t>(a)].offset;
                double sweep = nodes_[static_cast<std::size_t>(b)].offset - alpha_a;
                if (k + 1 == n) sweep += kTwoPi;  // the wrap of a full circle
                if (sweep > 0.0) {
                    // In absolute angles the arc runs upwards from its lower end.
                    const double from = circle.turn > 0.0 ? circle.angle_at(alpha_a)
                                                          : circle.angle_at(alpha_a + sweep);
                    if (!arc_clear(circle, from, sweep)) continue;
                }
                add_arc(circle_id, a, b, sweep);
            }
        }
    }

    // Dijkstra from `source` to the nearest target; the nodes on the way, or nothing.
    [[nodiscard]] Route search(int source, double& length) const {
        const std::size_t n = nodes_.size();
        std::vector<double> distance(n, kInfinity);
        std::vector<std::pair<int, const Edge*>> parent(n, {-1, nullptr});
        using Entry = std::pair<double, int>;
        std::priority_queue<Entry, std::vector<Entry>, std::greater<>> queue;
        distance[static_cast<std::size_t>(source)] = 0.0;
        queue.push({0.0, source});
        int reached = -1;
        std::uint32_t pops = 0;
        while (!queue.empty()) {
            if ((++pops & 1023) == 0) interruption_point();
            const auto [d, u] = queue.top();
            queue.pop();
            if (d > distance[static_cast<std::size_t>(u)]) continue;
            if (nodes_[static_cast<std::size_t>(u)].target) {
                reached = u;
                break;
            }
            for (const Edge& e : adjacency_[static_cast<std::size_t>(u)]) {
                const double candidate = d + e.length;
                if (candidate < distance[static_cast<std::size_t>(e.to)]) {
                    distance[static_cast<std::size_t>(e.to)] = candidate;
                    parent[static_cast<std::size_t>(e.to)] = {u, &e};
                    queue.push({candidate, e.to});
                }
            }
        }
        Route route;
        if (reached < 0) return route;
        length = distance[static_cast<std::size_t>(reached)];
        for (int v = reached; v >= 0; v = parent[static_cast<std::size_t>(v)].first) {
            route.push_back({v, parent[static_cast<std::size_t>(v)].second});
        }
        std::reverse(route.begin(), route.end());
        return route;
    }

    [[nodiscard]] const Node& node(int index) const {
        return nodes_[static_cast<std::size_t>(index)];
    }
    [[nodiscard]] int node_count() const { return static_cast<int>(nodes_.size()); }
    [[nodiscard]] int edge_count() const { return edges_; }

   private:
    [[nodiscard]] static bool in_arc(const Vec2& u, double from, double sweep) {
        if (sweep >= kTwoPi - kAngleTolerance) return true;
        double a = std::fmod(std::atan2(u.y(), u.x()) - from, kTwoPi);
        if (a < 0.0) a += kTwoPi;
        return a <= sweep + kAngleTolerance || a >= kTwoPi - kAngleTolerance;
    }

    // The centre lies inside another polygon, farther than the tolerance from its outline.
    [[nodiscard]] bool buried(const Vec2& centre) const {
        for (const Polygon& polygon : polygons_) {
            if (!inside(centre, polygon)) continue;
            double nearest2 = kInfinity;
            for (std::size_t k = 0; k < polygon.size(); ++k) {
                nearest2 = std::min(nearest2, point_segment_distance2(
                                                  centre, polygon.edge_start(k),
                                                  polygon.edge_end(k)));
            }
            if (nearest2 > kOptimalTolerance * kOptimalTolerance) return true;
        }
        return false;
    }

    // The arc (centre c, radius r, absolute angles [from, from + sweep]) keeps distance
    // >= r - tolerance from segment [a, b]. The nearest pair of points is an arc end and
    // the segment, a segment end and its radial projection onto the arc, the foot of the
    // centre on the segment and its projection, or a crossing (distance 0).
    [[nodiscard]] bool arc_clear_of_segment(const Vec2& c, double from, double sweep,
                                            const Vec2& a, const Vec2& b) const {
        const double centre_distance = std::sqrt(point_segment_distance2(c, a, b));
        if (centre_distance - r_ >= threshold_) return true;  // every arc point is far enough
        for (const double angle : {from, from + sweep}) {
            if (point_segment_distance2(c + r_ * unit_at(angle), a, b) < threshold2_) {
                return false;
            }
        }
        for (const Vec2& q : {a, b}) {
            const Vec2 v = q - c;
            const double n = v.norm();
            if (n > 0.0 && in_arc(v, from, sweep) && std::abs(n - r_) < threshold_) return false;
        }
        const Vec2 d = b - a;
        const double len2 = d.squaredNorm();
        if (len2 == 0.0) return true;
        const double t_foot = (c - a).dot(d) / len2;
        const Vec2 foot = a + t_foot * d;
        const double line_distance = (foot - c).norm();
        if (line_distance >= r_) {
            if (t_foot > 0.0 && t_foot < 1.0 && in_arc(foot - c, from, sweep) &&
                line_distance - r_ < threshold_) {
                return false;
            }
            return true;
        }
        const double half_chord = std::sqrt(r_ * r_ - line_distance * line_distance);
        const double dt = half_chord / std::sqrt(len2);
        for (const double t : {t_foot - dt, t_foot + dt}) {
            if (t >= 0.0 && t <= 1.0 && in_arc(a + t * d - c, from, sweep)) return false;
        }
        return true;
    }

    std::vector<Polygon> polygons_;
    std::vector<Circle> circles_;
    double r_;
    double left_, top_, right_, bottom_;
    double threshold_ = 0.0, threshold2_ = 0.0;
    std::vector<Node> nodes_;
    std::vector<std::vector<Edge>> adjacency_;
    int edges_ = 0;
};

// The part of `finish` inside the graph's rectangle (Liang-Barsky), or nothing.
bool clip_to_rectangle(Segment& finish, const TangentGraph& graph) {
    double t0 = 0.0, t1 = 1.0;
    const Vec2 d = finish.b - finish.a;
    const double p[4] = {-d.x(), d.x(), -d.y(), d.y()};
    const double q[4] = {finish.a.x() - graph.left(), graph.right() - finish.a.x(),
                         finish.a.y() - graph.top(), graph.bottom() - finish.a.y()};
    for (int k = 0; k < 4; ++k) {
        if (p[k] == 0.0) {
            if (q[k] < 0.0) return false;
        } else {
            const double t = q[k] / p[k];
            if (p[k] < 0.0) {
                t0 = std::max(t0, t);
            } else {
                t1 = std::min(t1, t);
            }
        }
    }
    if (t0 > t1) return false;
    const Segment clipped{finish.at(t0), finish.at(t1)};
    finish = clipped;
    return true;
}

// The parameters t in [0, 1] of finish(t) within distance r of segment [a, b]: one interval
// (the segment's grown capsule is convex), as the union of its two end discs and its strip.
void capsule_interval(const Segment& finish, const Vec2& a, const Vec2& b, double r,
                      std::vector<double>& breakpoints) {
    const Vec2 d = finish.b - finish.a;
    const double dd = d.squaredNorm();
    double lo = kInfinity, hi = -kInfinity;
    for (const Vec2& centre : {a, b}) {  // |finish.a + t d - centre|^2 <= r^2
        const Vec2 e = finish.a - centre;
        const double half_b = e.dot(d), c = e.squaredNorm() - r * r;
        const double disc = half_b * half_b - dd * c;
        if (disc < 0.0) continue;
        const double root = std::sqrt(disc);
        lo = std::min(lo, (-half_b - root) / dd);
        hi = std::max(hi, (-half_b + root) / dd);
    }
    const Vec2 edge = b - a;
    const double len = edge.norm();
    if (len > 0.0) {
        const Vec2 unit = edge / len;
        // along(t) = (finish.a - a) . unit + t d . unit in [0, len];
        // across(t) = cross(unit, finish.a - a) + t cross(unit, d) in [-r, r].
        double t_lo = -kInfinity, t_hi = kInfinity;
        const auto bound = [&](double value0, double slope, double low, double high) {
            if (slope == 0.0) {
                if (value0 < low || value0 > high) t_hi = -kInfinity;
                return;
            }
            double ta = (low - value0) / slope, tb = (high - value0) / slope;
            if (ta > tb) std::swap(ta, tb);
            t_lo = std::max(t_lo, ta);
            t_hi = std::min(t_hi, tb);
        };
        bound((finish.a - a).dot(unit), d.dot(unit), 0.0, len);
        bound(cross(unit, finish.a - a), cross(unit, d), -r, r);
        if (t_lo <= t_hi) {
            lo = std::min(lo, t_lo);
            hi = std::max(hi, t_hi);
        }
    }
    for (const double t : {lo, hi}) {
        if (t > 0.0 && t < 1.0) breakpoints.push_back(t);
    }
}

// The ends of the clear stretches of the finish: where a path may end other than by a
// perpendicular drop. The clear set changes only at the ends of the edges' capsules (an
// obstacle's inside is bounded by its outline, which lies within its capsules).
std::vector<Vec2> finish_corners(const TangentGraph& graph, const Segment& finish) {
    if (finish.is_point()) {
        if (graph.point_clear(finish.a)) return {finish.a};
        return {};
    }
    std::vector<double> breakpoints = {0.0, 1.0};
    for (const Polygon& polygon : graph.polygons()) {
        for (std::size_t k = 0; k < polygon.size(); ++k) {
            capsule_interval(finish, polygon.edge_start(k), polygon.edge_end(k), graph.radius(),
                             breakpoints);
        }
    }
    std::sort(breakpoints.begin(), breakpoints.end());
    breakpoints.erase(std::unique(breakpoints.begin(), breakpoints.end()), breakpoints.end());
    const std::size_t m = breakpoints.size();
    std::vector<bool> point_free(m), gap_free(m, false);  // gap k: between breakpoints k, k+1
    for (std::size_t k = 0; k < m; ++k) {
        point_free[k] = graph.point_clear(finish.at(breakpoints[k]));
        if (k + 1 < m) {
            gap_free[k] = graph.point_clear(finish.at(0.5 * (breakpoints[k] + breakpoints[k + 1])));
        }
    }
    std::vector<Vec2> corners;
    for (std::size_t k = 0; k < m; ++k) {
        if (!point_free[k]) continue;
        const bool left_blocked = k == 0 || !gap_free[k - 1];
        const bool right_blocked = k + 1 == m || !gap_free[k];
        if (left_blocked || right_blocked) corners.push_back(finish.at(breakpoints[k]));
    }
    return corners;
}

void check_point(const Vec2& p, const std::string& name) {
    require_finite(p.x(), name + ".x");
    require_finite(p.y(), name + ".y");
}

// The polyline of the route: arcs sampled so that no chord strays farther than
// `chord_error` from its arc.
PathPoints polyline(const TangentGraph& graph, const Route& route, double chord_error) {
    const double r = graph.radius();
    // A chord through angle `step` lies r (1 - cos(step / 2)) inside its arc.
    const double step =
        chord_error >= r ? kPi / 2.0 : std::min(kPi / 2.0, 2.0 * std::acos(1.0 - chord_error / r));
    std::vector<Vec2> points;
    const auto append = [&](const Vec2& p) {
        const Vec2 q(std::clamp(p.x(), graph.left(), graph.right()),
                     std::clamp(p.y(), graph.top(), graph.bottom()));
        if (points.empty() || (q - points.back()).norm() > 1e-9) points.push_back(q);
    };
    for (const auto& [index, edge] : route) {
        if (edge != nullptr && edge->circle >= 0) {
            const Circle& circle = graph.circles()[static_cast<std::size_t>(edge->circle)];
            const int pieces =
                std::max(1, static_cast<int>(std::ceil(std::abs(edge->sweep) / step)));
            for (int k = 1; k < pieces; ++k) {
                const double alpha = edge->from_offset + edge->sweep * k / pieces;
                append(circle.centre + r * unit_at(circle.angle_at(alpha)));
            }
        }
        append(graph.node(index).point);
    }
    if (points.size() == 1) points.push_back(points.front());
    PathPoints out(static_cast<Eigen::Index>(points.size()), 2);
    for (std::size_t k = 0; k < points.size(); ++k) {
        out.row(static_cast<Eigen::Index>(k)) = points[k].transpose();
    }
    return out;
}

// Whether the pixel nearest `p` is set in `image` (CV_8U); false outside it.
bool pixel_set(const cv::Mat& image, const Vec2& p) {
    const int x = static_cast<int>(std::lround(p.x())), y = static_cast<int>(std::lround(p.y()));
    return x >= 0 && y >= 0 && x < image.cols && y < image.rows && image.at<std::uint8_t>(y, x) != 0;
}

// The outer contours of an obstacle mask (0/1, CV_8U), split so that none encloses the start
// or a point of the finish: the contour around a hole fills it, so a start inside (a ROS map's
// walled arena, a frame around the field) would have no way out. Holes that hold neither stay
// filled: no path from the start enters them. A part that encloses such a hole is cut in two
// at the column c of one of the hole's free pixels, the left part keeping the columns <= c and
// the right part the columns >= c: both keep column c, so the pieces overlap and open no gap,
// and in each the hole's pixel at c borders a column the part has emptied, so the hole is
// open. Each cut narrows both parts strictly (c lies inside the part's columns), so it ends.
std::vector<std::vector<cv::Point>> outlines_around(const cv::Mat& mask, const Vec2& start,
                                                   const Segment& finish) {
    const double finish_length = (finish.b - finish.a).norm();
    const int finish_samples = std::max(1, static_cast<int>(std::ceil(2.0 * finish_length)));
    const auto holds_an_end = [&](const cv::Mat& hole) {
        if (pixel_set(hole, start)) return true;
        for (int k = 0; k <= finish_samples; ++k) {
            if (pixel_set(hole, finish.at(static_cast<double>(k) / finish_samples))) return true;
        }
        return false;
    };
    std::vector<std::vector<cv::Point>> outlines;
    std::vector<cv::Mat> parts{mask.clone()};
    while (!parts.empty()) {
        cv::Mat part = std::move(parts.back());
        parts.pop_back();
        std::vector<std::vector<cv::Point>> contours;
        std::vector<cv::Vec4i> hierarchy;
        cv::findContours(part, contours, hierarchy, cv::RETR_CCOMP, cv::CHAIN_APPROX_SIMPLE);
        int cut = -1;
        for (std::size_t i = 0; i < contours.size() && cut < 0; ++i) {
            if (hierarchy[i][3] < 0) continue;  // an outer contour, not a hole's
            cv::Mat hole = cv::Mat::zeros(part.size(), CV_8U);
            cv::drawContours(hole, contours, static_cast<int>(i), cv::Scalar(1), cv::FILLED);
            hole.setTo(0, part);  // the hole's free pixels
            if (!holds_an_end(hole)) continue;
            std::vector<cv::Point> free;
            cv::findNonZero(hole, free);
            cut = free.front().x;
        }
        if (cut < 0) {
            for (std::size_t i = 0; i < contours.size(); ++i) {
                if (hierarchy[i][3] < 0) outlines.push_back(std::move(contours[i]));
            }
            continue;
        }
        cv::Mat left = part.clone(), right = part;
        left.colRange(cut + 1, left.cols).setTo(0);
        right.colRange(0, cut).setTo(0);
        parts.push_back(std::move(left));
        parts.push_back(std::move(right));
    }
    return outlines;
}

}  // namespace

void OptimalOptions::validate() const {
    require_non_negative(max_chord_error, "max_chord_error", /*strict=*/true);
    if (max_outlines < 0) {
        throw InvalidArgument("max_outlines must be >= 0, got " + std::to_string(max_outlines));
    }
    if (max_outline_vertices < 0) {
        throw InvalidArgument("max_outline_vertices must be >= 0, got " +
                              std::to_string(max_outline_vertices));
    }
}

OptimalPath shortest_path(const std::vector<std::vector<Vec2>>& obstacles_px, const Vec2& start,
                          const Segment& finish, double clearance, int width, int height,
                          const OptimalOptions& options, double inset) {
    options.validate();
    require_non_negative(clearance, "clearance");
    require_non_negative(inset, "inset");
    if (width < 1 || height < 1) {
        throw InvalidArgument("map size must be at least 1 x 1 pixels, got " +
                              std::to_string(width) + " x " + std::to_string(height));
    }
    check_point(start, "start");
    check_point(finish.a, "finish.a");
    check_point(finish.b, "finish.b");
    std::vector<Polygon> polygons;
    polygons.reserve(obstacles_px.size());
    for (std::size_t i = 0; i < obstacles_px.size(); ++i) {
        const std::string name = "obstacles[" + std::to_string(i) + "]";
        if (obstacles_px[i].size() < 3) {
            throw InvalidArgument(name + " must have at least 3 vertices, got " +
                                  std::to_string(obstacles_px[i].size()));
        }
        for (std::size_t k = 0; k < obstacles_px[i].size(); ++k) {
            check_point(obstacles_px[i][k], name + "[" + std::to_string(k) + "]");
        }
        polygons.push_back(make_polygon(obstacles_px[i]));
    }

    OptimalPath result;
    result.length = kInfinity;
    result.points.resize(0, 2);
    const double r = std::max(clearance, kOptimalMinClearance);
    result.clearance = r;
    TangentGraph graph(std::move(polygons), r, width, height, inset);
    Segment target = finish;
    if (!(2.0 * inset <= width - 1.0 && 2.0 * inset <= height - 1.0)) return result;
    if (!graph.point_clear(start) || !clip_to_rectangle(target, graph)) return result;

    const int source = graph.add_node(start, -1, 0.0, false);
    const int circle_count = static_cast<int>(graph.circles().size());
    // The start straight to the finish: its perpendicular foot.
    if (!target.is_point()) {
        const Vec2 d = target.b - target.a;
        const double t = (start - target.a).dot(d) / d.squaredNorm();
        if (t >= 0.0 && t <= 1.0 && graph.segment_clear(start, target.at(t))) {
            graph.add_segment(source, graph.add_node(target.at(t), -1, 0.0, true));
        }
    }
    // ... and to the ends of the finish's clear stretches; those ends seen from the circles.
    for (const Vec2& corner : finish_corners(graph, target)) {
        const int node = graph.add_node(corner, -1, 0.0, true);
        if (graph.segment_clear(start, corner)) graph.add_segment(source, node);
        for (int c = 0; c < circle_count; ++c) graph.connect_point_to_circle(node, c);
    }
    for (int c = 0; c < circle_count; ++c) {
        graph.connect_point_to_circle(source, c);
        if (!target.is_point()) graph.connect_circle_to_finish(c, target);
        for (int other = c + 1; other < circle_count; ++other) {
            if ((other & 63) == 0) interruption_point();
            graph.connect_circles(c, other);
        }
    }
    graph.connect_arcs();

    result.graph_nodes = graph.node_count();
    result.graph_edges = graph.edge_count();
    double length = kInfinity;
    const auto route = graph.search(source, length);
    if (route.empty()) return result;
    result.feasible = true;
    result.length = length;
    result.points = polyline(graph, route, options.max_chord_error);
    return result;
}

OptimalPath shortest_path(const FieldSpec& spec, double resolution, double margin_px,
                          const OptimalOptions& options, MapEdge edge) {
    validate_field_spec(spec);
    require_non_negative(resolution, "resolution", /*strict=*/true);
    require_finite(margin_px, "margin_px");
    // The raster's size, as rasterise_classes computes it.
    const double rows = std::floor(spec.height / resolution + 0.5);
    const double cols = std::floor(spec.width / resolution + 0.5);
    if (!(rows >= 1.0) || !(cols >= 1.0)) {
        throw InvalidArgument("resolution " + std::to_string(resolution) +
                              " m/px is too coarse for the map");
    }
    constexpr double kIntMax = static_cast<double>(std::numeric_limits<int>::max());
    if (rows * cols > kIntMax) {
        throw InvalidArgument("resolution " + std::to_string(resolution) +
                              " m/px is too fine: the raster would be too large");
    }
    const int height = static_cast<int>(rows), width = static_cast<int>(cols);
    const double clearance = spec.safety_width / resolution / 2.0 + margin_px;
    if (!(clearance >= 0.0)) {
        throw InvalidArgument("clearance safety_width / 2 + margin_px must be >= 0, got " +
                              std::to_string(clearance) + " px");
    }
    std::vector<std::vector<Vec2>> polygons;
    polygons.reserve(spec.obstacles.size());
    for (const FieldObstacle& o : spec.obstacles) {
        std::vector<Vec2>& polygon = polygons.emplace_back();
        for (const Vec2& v : o.polygon) polygon.push_back(field_to_pixels(v, resolution));
    }
    // Start and finish clamped to the map exactly as to_problem clamps them.
    const Vec2 upper(width - 1.0, height - 1.0);
    const auto clamped = [&](const Vec2& metres) {
        const Vec2 p = field_to_pixels(metres, resolution);
        return Vec2(std::clamp(p.x(), 0.0, upper.x()), std::clamp(p.y(), 0.0, upper.y()));
    };
    // Beyond the edge an obstacle: the robot's disc stays inside the map's area, whose
    // border runs half a pixel outside the outermost pixel centres.
    const double inset = edge == MapEdge::Obstacle ? std::max(0.0, clearance - 0.5) : 0.0;
    return shortest_path(polygons, clamped(spec.start),
                         Segment{clamped(spec.finish.a), clamped(spec.finish.b)}, clearance, width,
                         height, options, inset);
}

OptimalPath map_shortest_path(const Problem& problem, double margin_px,
                              const OptimalOptions& options) {
    problem.validate();
    require_finite(margin_px, "margin_px");
    if (!problem.start.is_point()) {
        throw InvalidArgument("map_shortest_path needs a point start (start.a == start.b)");
    }
    double clearance = 0.5 * problem.safety_width + margin_px;
    if (!(clearance >= 0.0)) {
        throw InvalidArgument("clearance safety_width / 2 + margin_px must be >= 0, got " +
                              std::to_string(clearance) + " px");
    }
    // A vertex within sqrt(1/2) of an obstacle pixel centre may round onto that pixel, which
    // the fitness counts whatever w is; so a path meant to be collision free keeps that far.
    if (margin_px >= 0.0) clearance = std::max(clearance, kMapVertexClearance);
    const ObstacleMap& map = problem.map;
    OptimalPath infeasible;
    infeasible.points.resize(0, 2);
    infeasible.clearance = std::max(clearance, kOptimalMinClearance);
    // The outline polygons hold every obstacle pixel centre, so a curve with clearance r from
    // them (up to kOptimalTolerance) keeps that from the pixel centres too: when the
    // reachability check proves that no such curve exists, no graph is needed.
    if (check_reachability(map, problem.start, problem.finish,
                           std::max(0.0, infeasible.clearance - kOptimalTolerance)) !=
        Reach::Joined) {
        return infeasible;
    }
    const std::vector<std::int32_t>& labels = map.labels();
    cv::Mat mask(map.height(), map.width(), CV_8U);
    for (int y = 0; y < map.height(); ++y) {
        auto* row = mask.ptr<std::uint8_t>(y);
        const std::size_t offset = static_cast<std::size_t>(y) * static_cast<std::size_t>(map.width());
        for (int x = 0; x < map.width(); ++x) {
            row[x] = labels[offset + static_cast<std::size_t>(x)] != 0 ? 1 : 0;
        }
    }
    const std::vector<std::vector<cv::Point>> contours =
        outlines_around(mask, problem.start.a, problem.finish);
    std::vector<std::vector<Vec2>> polygons;
    polygons.reserve(contours.size());
    std::size_t outline_vertices = 0;
    for (const std::vector<cv::Point>& contour : contours) {
        std::vector<Vec2>& polygon = polygons.emplace_back();
        for (const cv::Point& p : contour) polygon.emplace_back(p.x, p.y);
        // One or two pixels: a point or a segment, which shortest_path takes as 3 vertices.
        while (polygon.size() < 3) polygon.push_back(polygon.back());
        outline_vertices += contour.size();
    }
    const std::string size = "map_shortest_path: this " + std::to_string(map.height()) + " x " +
                             std::to_string(map.width()) + " px map has " +
                             std::to_string(contours.size()) + " obstacle outlines with " +
                             std::to_string(outline_vertices) + " vertices, above the limit ";
    const std::string raise =
        " (the tangent graph's cost grows with about the square of each); raise it, or pass 0 "
        "for no limit, to compute it anyway";
    if (options.max_outlines > 0 &&
        contours.size() > static_cast<std::size_t>(options.max_outlines)) {
        throw InvalidArgument(size + "max_outlines = " + std::to_string(options.max_outlines) +
                              raise);
    }
    if (options.max_outline_vertices > 0 &&
        outline_vertices > static_cast<std::size_t>(options.max_outline_vertices)) {
        throw InvalidArgument(size + "max_outline_vertices = " +
                              std::to_string(options.max_outline_vertices) + raise);
    }
    // Beyond the edge an obstacle: the clearance holds from the pixel centres just beyond it.
    const double inset =
        map.edge() == MapEdge::Obstacle ? std::max(0.0, clearance - 1.0) : 0.0;
    return shortest_path(polygons, problem.start.a, problem.finish, clearance, map.width(),
                         map.height(), options, inset);
}

double optimality_ratio(double path_length, const OptimalPath& optimum) {
    require_non_negative(path_length, "path_length");
    if (!optimum.feasible) {
        throw InvalidArgument("optimality_ratio needs a feasible optimum (no path exists)");
    }
    if (optimum.length == 0.0) return path_length == 0.0 ? 1.0 : kInfinity;
    return path_length / optimum.length;
}

}  // namespace hpso
