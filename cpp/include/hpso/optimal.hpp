//! \file optimal.hpp
//! The exact shortest path with clearance: the physical limit for the length of a path.
//!
//! The swarm planners score paths on the raster; this computes, on the obstacle polygons
//! themselves, the shortest curve from the start point to the finish segment that keeps
//! distance >= r from every obstacle polygon (filled) and stays inside the map rectangle
//! [0, W - 1] x [0, H - 1], all in pixels, or a rectangle inset from it: with the map's edge an
//! obstacle (MapEdge::Obstacle) the curve keeps its clearance from the edge too, as the
//! fitness counts the pixels beyond the edge; with MapEdge::Free only the curve is confined,
//! and the robot's disc may leave the map.
//!
//! Method: a tangent visibility graph. Growing a polygon by a disc of radius r rounds each
//! convex vertex v into an arc of the circle of radius r around v, spanning v's exterior
//! normal cone (the directions in which v is the nearest point of the polygon). A shortest
//! path is made of straight segments tangent to such arcs and of pieces of the arcs, and it
//! ends on the finish segment either with a perpendicular drop or at an end of a free stretch
//! of it (an endpoint of the segment, or where the grown obstacles cut it). The graph holds
//! the start, every tangent point of those segments (start to circle, circle to circle, circle
//! to the finish and to its free ends) that lies inside its vertex's cone, and the finish
//! points. A straight edge is kept when its distance to every polygon is >= r and it stays in
//! the rectangle; an arc edge joins consecutive tangent points of one circle (so it stays in
//! the cone) and is kept when it too keeps distance >= r from every polygon and stays in the
//! rectangle. Dijkstra's algorithm then gives the length L* and the path. Only the
//! rectangle's inside is free, and it is convex, so no shortest path bends at its border.
//!
//! Everything is decided on exact geometry with one tolerance, kOptimalTolerance = 1e-7 px:
//! a distance of r - 1e-7 still counts as clearance r, so paths may graze a circle or run
//! along a grown edge. Clearance 0 is computed as kOptimalMinClearance = 1e-6 px, so that a
//! path may touch an obstacle but never enter it.
//!
//! Polygons are taken as simple (not self-intersecting) outlines in either orientation;
//! repeated consecutive vertices are dropped, a polygon whose vertices are all collinear
//! is the segment they span and one whose vertices all coincide is that point. Polygons may
//! overlap one another and reach outside the map. A self-intersecting polygon still yields
//! a collision-free path (every edge is checked against its outline, inside meaning the
//! even-odd rule of the raster), but possibly not the shortest.
//!
//! Raster margins. The raster (field_spec.hpp) snaps every vertex to its nearest pixel
//! centre, up to 0.71 px away (0.5 px and 1/512 px of fixed point per axis), and sets the
//! pixels of the 8-connected outline between the snapped vertices, whose centres lie up to
//! 0.5 px off that outline on sloped edges. So an obstacle pixel's centre lies within
//! kRasterGrowthBound = 1.21 px of its polygon (0.71 px when every edge is axis-parallel; 1.08
//! px measured on the default field's slanted walls). A polyline with clearance r + margin
//! on the polygons therefore counts no obstacle pixel under the fitness (T = 0) once margin
//! exceeds that bound plus the chord error: kRasterSafeMargin = 1.3 px with the default
//! chords, or 0.76 px (1.0 to be round) for axis-parallel polygons. Conversely every point of
//! a polygon's outline lies within kRasterCoverBound = 1.6 px of an obstacle pixel centre
//! (0.71 px to the snapped outline, then at most sqrt(0.5^2 + 0.71^2) = 0.87 px to the
//! nearest pixel of its 8-connected line; 1.13 px measured on random fields), so a path that
//! is collision free under the fitness keeps more than r - 1.6 px from every polygon and is
//! no shorter than L* at margin -kRasterCoverBound.
//!
//! Cost: with n convex vertices and e polygon edges, O(n^2 e) for the graph (each of the
//! 4 bitangents of a pair of circles is tested against the cones first, then against the
//! polygons whose bounding boxes it comes near), O(g log g) for Dijkstra on its g edges.
//! A field of a few walls and blocks gives a graph of a few hundred nodes (BENCHMARKS.md has
//! the times).
#pragma once

#include <limits>
#include <vector>

#include "hpso/field_spec.hpp"
#include "hpso/map.hpp"
#include "hpso/problem.hpp"
#include "hpso/types.hpp"

namespace hpso {

//! Distances within this many pixels of the required clearance count as clear.
inline constexpr double kOptimalTolerance = 1e-7;
//! Clearances below this (pixels), 0 included, are computed as this.
inline constexpr double kOptimalMinClearance = 1e-6;
//! Obstacle pixel centres of the raster lie within this many pixels of their polygon.
inline constexpr double kRasterGrowthBound = 1.21;
//! Every point of a polygon's outline lies within this many pixels of an obstacle pixel
//! centre of the raster: paths free under the fitness keep r - kRasterCoverBound.
inline constexpr double kRasterCoverBound = 1.6;
//! A margin (pixels) with which the optimal polyline, its arcs cut by chords of the default
//! error, touches no obstacle pixel of the raster whatever the polygons' edge directions:
//! kRasterGrowthBound plus OptimalOptions{}.max_chord_error, rounded up.
inline constexpr double kRasterSafeMargin = 1.3;

struct OptimalOptions {
    //! Largest distance (pixels) between an arc and the chords that replace it in
    //! OptimalPath::points. The chords cut inside the arc, so the polyline's clearance is
    //! at least r - max_chord_error. Must be > 0.
    double max_chord_error = 0.05;
    //! map_shortest_path refuses (InvalidArgument naming the limit) a map with more obstacle
    //! outlines (8-connected components) or more outline vertices than these, before it
    //! builds the tangent graph, whose cost grows with about the square of each: 300 single-
    //! pixel specks take about 0.7 s, 1 000 about 7 s; a generated field's 8 walls of 400-650
    //! vertices 15-60 ms. 0: no limit. A map on which the free pixels alone show that no path
    //! exists is answered (infeasible) whatever its size.
    int max_outlines = 400;
    int max_outline_vertices = 3000;

    void validate() const;  //!< throws InvalidArgument naming the bad field
};

//! The shortest path with clearance, or the lack of one.
struct OptimalPath {
    bool feasible = false;  //!< a path exists; false too when the start violates the clearance
    //! L*, pixels: the exact length of the curve (segments plus arcs); +inf when infeasible.
    double length = std::numeric_limits<double>::infinity();
    //! The curve as a polyline from the start to its end on the finish, pixels, arcs
    //! replaced by chords (OptimalOptions::max_chord_error); every vertex in
    //! [0, W - 1] x [0, H - 1]. At least 2 rows when feasible (the start twice when it lies
    //! on the finish), 0 rows when not.
    PathPoints points;
    double clearance = 0.0;  //!< r as computed: max(clearance, kOptimalMinClearance)
    int graph_nodes = 0;     //!< nodes of the tangent graph (start, tangent and finish points)
    int graph_edges = 0;     //!< its edges (segments and arcs that passed the checks)
};

//! The shortest path from `start` to `finish` keeping `clearance` r (pixels) from every
//! polygon of `obstacles_px` (pixel coordinates, each >= 3 vertices, closed implicitly) and
//! lying in [inset, width - 1 - inset] x [inset, height - 1 - inset] (infeasible when that
//! rectangle is empty).
//!
//! `finish` may be a point (a == b); the part of it outside the rectangle is cut off. Returns
//! feasible == false, never throws, when the start lies outside the rectangle or closer than
//! r to an obstacle, when no part of the finish is inside the rectangle and clear, and when no
//! path exists. Throws InvalidArgument for bad input only: non-finite coordinates, a negative
//! or non-finite clearance or inset, a polygon of fewer than 3 vertices, width or height < 1,
//! or bad options.
[[nodiscard]] OptimalPath shortest_path(const std::vector<std::vector<Vec2>>& obstacles_px,
                                        const Vec2& start, const Segment& finish,
                                        double clearance, int width, int height,
                                        const OptimalOptions& options = {}, double inset = 0.0);

//! The shortest path on the field `spec` at `resolution` m/px, in the pixels of
//! to_problem(spec, resolution): polygons converted by field_to_pixels (exactly, without the
//! raster's snapping), the map size of rasterise_classes, start and finish clamped to the map
//! as to_problem clamps them, and clearance safety_width / (2 resolution) + `margin_px`.
//! With `edge` MapEdge::Obstacle the robot's disc of that clearance stays inside the map's
//! area (the rectangle's border half a pixel beyond the outermost pixel centres), the rule
//! of the raster's fitness.
//! A negative margin is allowed: -kRasterCoverBound gives a lower bound on the length of
//! every path that is collision free under the raster fitness.
//! Throws InvalidArgument for an invalid spec or resolution (as rasterise_classes does) and
//! when the clearance r + margin_px is negative.
[[nodiscard]] OptimalPath shortest_path(const FieldSpec& spec, double resolution,
                                        double margin_px = 0.0,
                                        const OptimalOptions& options = {},
                                        MapEdge edge = MapEdge::Obstacle);

//! Pixels above w / 2 at which map_shortest_path's polyline, its arcs cut by chords of the
//! default error (0.05 px), stays collision free under the fitness check.
inline constexpr double kMapOptimumMargin = 0.1;
//! The least clearance (pixels) of map_shortest_path with a margin >= 0: half a pixel's
//! diagonal and the distance tolerance, so that no vertex rounds onto an obstacle pixel.
inline constexpr double kMapVertexClearance = 0.70710678118654757 + 1e-6;

//! The shortest path on the bitmap itself, where no polygons are known (a camera's or a ROS
//! map, a generated field's raster): the tangent graph of shortest_path on the outer contours
//! of the map's obstacles (cv::findContours on 8-connected components), polygons through their
//! boundary pixel centres. An obstacle that encloses the start or the finish (the walls around a
//! ROS map's arena) is first cut into overlapping parts that enclose neither, so that its
//! contour does not fill the space the path runs in. Such a polygon holds every pixel centre of its obstacle, so a path
//! with clearance r from the polygons keeps r from every obstacle pixel centre; and its edges
//! run between pixel centres at most sqrt 2 apart (or along straight runs of them), so it
//! covers little more than the pixels' discs: between two diagonal neighbours the region a
//! path must avoid grows by r - sqrt(r^2 - 1/2) pixels, under 0.021 px for r >= 12 px. With the
//! clearance r = safety_width / 2 + `margin_px` and the default margin the result is
//! collision free under the fitness and at most a few hundredths of a pixel of clearance
//! longer than the raster's own optimum: the best any planner on this bitmap can do, where
//! shortest_path on a field's polygons may pass gaps the raster has closed. With a margin
//! >= 0 the clearance is at least kMapVertexClearance (for w / 2 below about 0.6 px), since
//! the fitness counts a vertex's own obstacle pixel whatever w is; a negative margin asks for
//! a bound below w / 2 and gets exactly w / 2 + margin_px.
//!
//! With the map's edge an obstacle the clearance holds from the pixel centres just beyond the
//! edge as well (the curve keeps clearance - 1 px inside the outermost pixel centres).
//! The start must be a point (problem.start.a == problem.start.b). Infeasible, never throwing,
//! as shortest_path is; first, in one pass over the pixels, when check_reachability
//! (reachability.hpp) at clearance r proves that no free curve joins the start to the
//! finish. Cost: the tangent graph over the contours' convex vertices, which staircase edges
//! multiply (hundreds of contour vertices on a generated 1 cm/px field).
//! Throws InvalidArgument for a segment start, an invalid problem, a clearance below 0, bad
//! options, or more outlines or outline vertices than options.max_outlines and
//! options.max_outline_vertices allow.
[[nodiscard]] OptimalPath map_shortest_path(const Problem& problem,
                                            double margin_px = kMapOptimumMargin,
                                            const OptimalOptions& options = {});

//! path_length / L*: how much longer a path is than the optimum (1 = optimal; below 1 only
//! for a path that violates the optimum's clearance). 1 when both are 0 and +inf when only
//! L* is. Throws InvalidArgument when `optimum` is infeasible or `path_length` is negative
//! or not finite.
[[nodiscard]] double optimality_ratio(double path_length, const OptimalPath& optimum);

}  // namespace hpso
