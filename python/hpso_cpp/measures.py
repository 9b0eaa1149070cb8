"""Measures of fields and paths: L* and its raster bracket, clearances, turning, corridors.

Lengths and clearances in pixels work on a problem's raster or on the exact field polygons
the core reads (:class:`~hpso_cpp._core.FieldSpec`); those in metres on the polygons of a
:class:`~hpso_cpp.fields.Field` with shapely.

- L* (:func:`optimum`): the exact shortest path with clearance w / 2 on the polygons
  (``_core.field_shortest_path``, margin 0).
- The raster bracket (:func:`polygon_bracket`): L* at the two margins within which the
  rasteriser is proven to place obstacle pixels (``hpso/optimal.hpp``, "Raster margins"):
  L*floor at clearance w / 2 - ``RASTER_COVER_BOUND``, which no path collision free on the
  raster beats, and L*safe at w / 2 + ``RASTER_SAFE_MARGIN``, whose path is collision free on
  the raster. :func:`plan_references` gives both with a plan's ratios, as ``hpso plan``
  prints them.
- Clearances: :func:`path_clearance` on the raster (to obstacle pixel centres),
  :func:`polygon_clearance` and :func:`polygon_margin` on the polygons.
- Turning: :func:`turning_angles`, :func:`turning_stats`.
- Corridors: :func:`corridor_exists` (a disc of a given diameter from the start to the finish
  line, exact on the polygons) and :func:`direct_line_blocked`.
"""

from __future__ import annotations

import math
from collections.abc import Collection
from dataclasses import replace
from typing import Any

import numpy as np
import numpy.typing as npt
import shapely
from shapely.geometry import LineString, Point, Polygon

from hpso_cpp import _core
from hpso_cpp._checks import polyline, real
from hpso_cpp.fields import CLASS_IDS, Field, FieldObstacle

__all__ = [
    "BUFFER_QUAD_SEGS",
    "OPEN_GAP_MARGIN",
    "TURN_THRESHOLD_DEG",
    "corridor_exists",
    "direct_line_blocked",
    "map_cover_margin",
    "obstacle_centres",
    "optimum",
    "path_clearance",
    "plan_references",
    "polygon_bracket",
    "polygon_clearance",
    "polygon_margin",
    "turning_angles",
    "turning_stats",
    "without_kinds",
]

#: Segments per quarter circle of the round joins when obstacles are grown (shapely
#: ``quad_segs``). At 64 the polygonal arcs deviate from true circles by less than 0.1 mm for
#: the radii used here (0.2 - 0.3 m).
BUFFER_QUAD_SEGS = 64

#: A vertex turns when the heading changes there by more than this many degrees.
TURN_THRESHOLD_DEG = 1.0

#: Pixels above w / 2 at which the raster's optimum through open gaps is computed: enough to
#: close a gap of exactly w between pixel centres, far below any gap a path could use.
OPEN_GAP_MARGIN = 1e-4


# --------------------------------------------------------------------------------------------
# L* and the raster bracket


def optimum(spec: _core.FieldSpec, resolution: float, margin_px: float = 0.0) -> _core.OptimalPath:
    """The exact shortest path on the field's polygons with clearance w / 2 + ``margin_px``
    (pixels of ``resolution`` m/px); L* at the default margin 0."""
    return _core.field_shortest_path(spec, resolution, margin_px)


def feasible_length(path: _core.OptimalPath) -> float | None:
    """The length of an optimal path (pixels), None when it is infeasible."""
    return float(path.length) if path.feasible else None


def polygon_bracket(
    spec: _core.FieldSpec, resolution: float
) -> tuple[_core.OptimalPath, _core.OptimalPath]:
    """L*floor and L*safe of a field (module docstring): the exact optimum on its polygons at
    clearance w / 2 - RASTER_COVER_BOUND, which no plan collision free on its raster beats,
    and at w / 2 + RASTER_SAFE_MARGIN, whose path is collision free on that raster."""
    floor = _core.field_shortest_path(spec, resolution, -_core.RASTER_COVER_BOUND)
    safe = _core.field_shortest_path(spec, resolution, _core.RASTER_SAFE_MARGIN)
    return floor, safe


def map_cover_margin(radius: float) -> float:
    """Pixels by which a path collision free on the raster may come closer than ``radius`` to
    map_shortest_path's outline polygons: their edges join pixel centres up to sqrt 2 apart,
    and between two such centres the discs of ``radius`` leave ``radius - sqrt(radius^2 -
    1/2)`` of the edge's grown band uncovered (0.021 px at 12 px). Used as a negative margin,
    it makes map_shortest_path a lower bound on every collision-free path."""
    if radius * radius <= 0.5:
        return radius
    return radius - math.sqrt(radius * radius - 0.5) + 1e-9


def shortest_path(
    problem: _core.Problem, field: Field | None = None
) -> tuple[_core.OptimalPath, float]:
    """The exact shortest path with clearance and the margin (pixels beyond w / 2) it keeps:
    on the field's polygons at ``RASTER_SAFE_MARGIN`` when ``field`` (the field ``problem``
    was built from) is given, so that the swarm's own check passes it; else on the outlines
    of the bitmap's obstacles at ``MAP_OPTIMUM_MARGIN``, which needs a point start
    (ValueError otherwise)."""
    if field is not None:
        margin = _core.RASTER_SAFE_MARGIN
        return optimum(field.spec(), problem.map.resolution, margin), margin
    if not np.array_equal(problem.start.a, problem.start.b):
        raise ValueError("--method optimal needs a point start (--start X Y) on a bitmap map")
    return _core.map_shortest_path(problem), _core.MAP_OPTIMUM_MARGIN


def plan_references(
    field: Field, spec: _core.FieldSpec, result: _core.PlanResult, resolution: float
) -> dict[str, float | None]:
    """L* and the raster bracket of a field with a plan's ratios and its clearance on the
    polygons beyond w / 2 (pixels): the keys ``optimal_length_px``, ``length_over_optimum``,
    ``optimal_floor_px``, ``optimal_safe_px``, ``length_over_safe`` and
    ``polygon_clearance_margin_px``; None where a reference is infeasible, where the plan is
    not collision free (the ratios), or without a path or an obstacle (the clearance, which
    would be infinite)."""
    star = feasible_length(optimum(spec, resolution))
    floor, safe = (feasible_length(p) for p in polygon_bracket(spec, resolution))
    margin = polygon_margin(field, result.path, resolution) if result.path.shape[0] else None
    free = bool(result.collision_free)
    return {
        "optimal_length_px": star,
        "length_over_optimum": result.length / star if free and star else None,
        "optimal_floor_px": floor,
        "optimal_safe_px": safe,
        "length_over_safe": result.length / safe if free and safe else None,
        "polygon_clearance_margin_px": (
            margin if margin is not None and math.isfinite(margin) else None
        ),
    }


# --------------------------------------------------------------------------------------------
# clearance and turning on the raster


def _as_path(path: npt.ArrayLike) -> npt.NDArray[np.float64]:
    points = np.asarray(path, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 2 or len(points) == 0:
        raise ValueError(f"path must be an (N, 2) array with N >= 1, got {points.shape}")
    if not np.all(np.isfinite(points)):
        raise ValueError("path must be finite")
    return points


def obstacle_centres(obstacles: _core.ObstacleMap | npt.ArrayLike) -> npt.NDArray[np.float64]:
    """The centres (x, y) of the obstacle pixels of a map or a bitmap (nonzero: obstacle).

    For an :class:`ObstacleMap` these are the obstacles it derived at construction (its
    ``labels``), which the planner and the fitness use, not the viewed buffer, which the
    caller may have written to since; when its edge is an obstacle, also the ring of pixel
    centres just beyond the edge (columns -1 and W, rows -1 and H), the nearest of the
    obstacles beyond it to any point of the map.
    """
    bitmap = np.asarray(obstacles.labels if isinstance(obstacles, _core.ObstacleMap) else obstacles)
    if bitmap.ndim != 2:
        raise ValueError(f"bitmap must be 2-D, got shape {bitmap.shape}")
    rows, cols = np.nonzero(bitmap)
    centres = np.column_stack([cols, rows]).astype(np.float64)
    if isinstance(obstacles, _core.ObstacleMap) and obstacles.edge == _core.MapEdge.OBSTACLE:
        height, width = bitmap.shape
        across = np.arange(-1.0, width + 1.0)
        down = np.arange(0.0, height)
        ring = np.concatenate(
            [
                np.column_stack([across, np.full_like(across, -1.0)]),
                np.column_stack([across, np.full_like(across, float(height))]),
                np.column_stack([np.full_like(down, -1.0), down]),
                np.column_stack([np.full_like(down, float(width)), down]),
            ]
        )
        centres = np.concatenate([centres, ring])
    return centres


def path_clearance(obstacles: _core.ObstacleMap | npt.ArrayLike, path: npt.ArrayLike) -> float:
    """The distance (pixels) from a polyline to the nearest obstacle pixel centre.

    Computed exactly: the minimum over the path's segments and the obstacle pixel centres
    (pixel (c, r) is centred at (c, r)) of the point-to-segment distance. This is the
    minimum along the continuous path of the map's Euclidean distance map
    (``ObstacleMap.distance``, defined at pixel centres), with nothing subtracted; the
    fitness counts the obstacle pixels whose centres lie within w / 2 of the path, so a
    path is collision free exactly when its clearance exceeds w / 2 (for w / 2 of at least
    0.71 px; below that a vertex's own obstacle pixel may lie outside the region and still
    count). Pixels beyond the map's edge count as the map's edge rule says
    (:func:`obstacle_centres`).

    Parameters
    ----------
    obstacles
        An :class:`ObstacleMap`, a 2-D bitmap (nonzero: obstacle), or already an (K, 2)
        array of obstacle pixel centres from :func:`obstacle_centres`.
    path
        Vertices, (N, 2) pixels.

    Returns
    -------
    float
        The clearance; +inf when the map has no obstacle.
    """
    points = _as_path(path)
    if isinstance(obstacles, np.ndarray) and obstacles.ndim == 2 and obstacles.shape[1] == 2:
        if obstacles.dtype != np.float64:
            raise ValueError("obstacle centres must be float64 (use obstacle_centres)")
        centres = obstacles
    else:
        centres = obstacle_centres(obstacles)
    if len(centres) == 0:
        return math.inf
    best = math.inf
    starts = points[:-1] if len(points) > 1 else points
    ends = points[1:] if len(points) > 1 else points
    for p0, p1 in zip(starts, ends):
        direction = p1 - p0
        length2 = float(direction @ direction)
        offsets = centres - p0
        if length2 > 0.0:
            t = np.clip(offsets @ direction / length2, 0.0, 1.0)
            offsets = offsets - t[:, None] * direction
        best = min(best, float(np.min(np.einsum("ij,ij->i", offsets, offsets))))
    return math.sqrt(best)


def turning_angles(path: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """The absolute heading change (degrees, in [0, 180]) at each interior vertex.

    Zero-length segments (repeated vertices) have no heading and are dropped first, so a
    path of N distinct vertices has N - 2 angles.
    """
    points = _as_path(path)
    steps = np.diff(points, axis=0)
    steps = steps[np.hypot(steps[:, 0], steps[:, 1]) > 1e-9]
    if len(steps) < 2:
        return np.zeros(0)
    headings = np.arctan2(steps[:, 1], steps[:, 0])
    change = np.diff(headings)
    change = (change + np.pi) % (2.0 * np.pi) - np.pi  # wrapped to [-pi, pi)
    return np.asarray(np.degrees(np.abs(change)), dtype=np.float64)


def turning_stats(
    path: npt.ArrayLike, threshold_deg: float = TURN_THRESHOLD_DEG
) -> tuple[int, float]:
    """Turns (vertices whose heading changes by more than ``threshold_deg``) and the total
    turning angle in degrees (the sum of all heading changes, small ones included)."""
    angles = turning_angles(path)
    return int(np.count_nonzero(angles > threshold_deg)), float(np.sum(angles))


# --------------------------------------------------------------------------------------------
# exact geometry on the polygons (metres)


def _obstacle_geometry(obstacle: FieldObstacle) -> Any:
    """The obstacle as a shapely geometry; degenerate outlines keep their edges."""
    polygon = Polygon(obstacle.polygon)
    if polygon.is_valid and polygon.area > 0.0:
        return polygon
    ring = LineString(np.vstack([obstacle.polygon, obstacle.polygon[:1]]))
    return shapely.union(shapely.make_valid(polygon), ring)


def _grow(geometry: Any, radius: float) -> Any:
    """Grow ``geometry`` by a polygonal disc that contains the true disc of ``radius``.

    shapely (GEOS) approximates a round join by a chain whose vertices lie on the circle. It
    splits an arc into ``round(angle / q)`` steps, ``q = pi / (2 * quad_segs)``, or keeps
    only its chord when the arc is shorter than ``q / 2``, so no step exceeds ``1.5 q`` and
    every chord stays at least ``radius * cos(0.75 q)`` from the centre. Buffering by
    ``radius / cos(0.75 q)`` therefore yields a region that contains every point within
    ``radius`` of the geometry: at most 0.1 mm more, at ``quad_segs = 64`` and radii up to
    0.3 m.
    """
    inflated = radius / math.cos(0.75 * math.pi / (2 * BUFFER_QUAD_SEGS))
    return shapely.buffer(geometry, inflated, quad_segs=BUFFER_QUAD_SEGS)


def polygon_clearance(field: Field, path_m: npt.ArrayLike) -> float:
    """The smallest distance in metres from a polyline to the field's obstacle polygons.

    Exact on the polygons (GEOS), not on a raster: the physical clearance of a planned path,
    to compare with ``field.safety_width_m / 2``. 0 when the path touches or enters an
    obstacle; infinity on a field without obstacles.

    Parameters
    ----------
    path_m : array_like
        Shape ``(K, 2)``, ``K >= 1``, the path's vertices ``(x, y)`` in metres (pixel
        coordinates ``p`` convert as ``(p + 0.5) * resolution``, :meth:`Field.to_pixels`
        inverted).

    Raises
    ------
    TypeError
        If ``path_m`` holds no numbers.
    ValueError
        If it is not a non-empty ``(K, 2)`` array of finite values.
    """
    points = polyline(path_m, "path_m", 1)
    if not field.obstacles:
        return math.inf
    path = Point(points[0]) if points.shape[0] == 1 else LineString(points)
    obstacles = shapely.union_all([_obstacle_geometry(o) for o in field.obstacles])
    return float(shapely.distance(path, obstacles))


def polygon_margin(field: Field, path_px: npt.ArrayLike, resolution: float) -> float:
    """Pixels by which a path in pixel coordinates clears the field's polygons beyond w / 2:
    :func:`polygon_clearance` less half the safety width, in pixels of ``resolution`` m/px.
    A path that is collision free on the raster keeps this above ``-RASTER_COVER_BOUND``
    (``hpso/optimal.hpp``, "Raster margins"). Infinity on a field without obstacles."""
    res = real(resolution, "resolution")
    if res <= 0.0:
        raise ValueError(f"resolution must be positive, got {res!r}")
    path_m = (polyline(path_px, "path_px", 1) + 0.5) * res
    return (polygon_clearance(field, path_m) - 0.5 * field.safety_width_m) / res


def without_kinds(field: Field, kinds: Collection[str]) -> Field:
    """Return a copy of ``field`` without the obstacles of the given kinds.

    Parameters
    ----------
    field : Field
        The field to copy.
    kinds : collection of str
        Obstacle kinds (keys of :data:`~hpso_cpp.fields.CLASS_IDS`) to leave out, e.g.
        ``("gate",)`` for a robot that crawls under the gate.

    Returns
    -------
    Field
        Same name, size, start, finish and safety width; the remaining obstacles keep their
        order.

    Raises
    ------
    TypeError
        If ``field`` is not a Field or ``kinds`` is a bare string.
    ValueError
        If a kind is unknown.
    """
    if not isinstance(field, Field):
        raise TypeError(f"field must be a Field, got {type(field).__name__}")
    dropped = _check_kinds(kinds)
    return replace(field, obstacles=tuple(o for o in field.obstacles if o.kind not in dropped))


def _check_kinds(kinds: object) -> frozenset[str]:
    if isinstance(kinds, (str, bytes)) or not isinstance(kinds, Collection):
        raise TypeError("kinds must be a collection of obstacle kinds such as ('gate',)")
    result = frozenset(kinds)
    unknown = sorted(str(k) for k in result - set(CLASS_IDS))
    if unknown:
        raise ValueError(f"unknown obstacle kind(s) {unknown}; known: {sorted(CLASS_IDS)}")
    return result


def corridor_exists(
    field: Field,
    width: float,
    *,
    side_clearance: float | None = None,
    ignore_kinds: Collection[str] = (),
) -> bool:
    """Whether a disc of diameter ``width`` can travel from the start to the finish line.

    The check is exact on the polygons up to the arc approximation below, not on a raster.
    The disc's centre starts at the start point, may move anywhere inside the map whose
    distance from the map's edges (the side lines ``x = 0`` and ``x = field.width``, and
    ``y = 0`` and ``y = field.height``) is at least ``side_clearance``, must keep a distance
    of at least ``width / 2`` from every obstacle, and must reach a point of the finish line.
    In shapely terms: every obstacle is grown by ``width / 2``, the union is subtracted from
    the rectangle ``side_clearance <= x <= field.width - side_clearance``, ``side_clearance
    <= y <= field.height - side_clearance``,
    and the start point and the part of the finish line inside that strip must lie in the
    same connected component of what is left. Discs touching an obstacle exactly count as
    free (a measure-zero case).

    The grown obstacles are polygons with :data:`BUFFER_QUAD_SEGS` segments per quarter
    circle, enlarged so that they contain the exact grown obstacles (see the notes). A gap
    that is wider than ``width`` by less than about 0.1 mm may therefore be judged closed,
    never the other way round: the check is conservative, a ``True`` is always right.

    Parameters
    ----------
    field : Field
        The field; its obstacles are taken as polygons in metres.
    width : float
        Disc diameter in metres, e.g. the rules' S or the robot's safety width.
    side_clearance : float or None, default None
        Distance the disc's centre keeps from the map's edges. ``None`` means ``width / 2``:
        the whole disc stays on the map, as the rules demand of the side lines and as a
        planner that treats the map's edge as an obstacle demands of all four. 0 lets the
        centre run along the edges (nothing beyond them).
    ignore_kinds : collection of str, default ()
        Obstacle kinds to leave out, e.g. ``("gate",)`` for a robot that crawls under it.

    Returns
    -------
    bool

    Raises
    ------
    TypeError
        If an argument has the wrong type.
    ValueError
        If ``width`` is not positive and finite, ``side_clearance`` is negative or not
        finite, or a kind is unknown.

    Notes
    -----
    Direction of the approximation: a polygon that contains the true disc makes the grown
    obstacles larger, the free space smaller, and hence the answer conservative (a corridor
    found exists; a corridor missed is narrower than ``width`` + 0.1 mm). The opposite choice,
    shapely's default of vertices on the circle, would be optimistic by the same amount.
    """
    if not isinstance(field, Field):
        raise TypeError(f"field must be a Field, got {type(field).__name__}")
    diameter = real(width, "width")
    if diameter <= 0.0:
        raise ValueError(f"width must be positive, got {diameter!r}")
    if side_clearance is None:
        side = diameter / 2.0
    else:
        side = real(side_clearance, "side_clearance")
        if side < 0.0:
            raise ValueError(f"side_clearance must be non-negative, got {side!r}")
    ignored = _check_kinds(ignore_kinds)

    x_lo, x_hi = side, field.width - side
    if x_lo >= x_hi:
        return False
    # The map's top and bottom edges bound the disc as the side lines do: beyond them lies
    # no field, and a planner treats the map's edge as an obstacle.
    y_lo, y_hi = side, field.height - side
    if y_lo >= y_hi:
        return False
    region = shapely.box(x_lo, y_lo, x_hi, y_hi)
    start = Point(field.start)
    if not region.covers(start):
        return False
    finish = LineString(field.finish).intersection(region)
    if finish.is_empty:
        return False
    obstacles = [_obstacle_geometry(o) for o in field.obstacles if o.kind not in ignored]
    if not obstacles:
        return True  # the strip is convex and holds both the start and part of the line
    blocked = shapely.union_all([_grow(g, diameter / 2.0) for g in obstacles])
    free = region.difference(blocked)
    for part in shapely.get_parts(free):
        if part.intersects(start):
            return bool(part.intersects(finish))
    return False


def _direct_line(field: Field) -> Any:
    """The segment from the start point to the nearest point of the finish line."""
    start = np.asarray(field.start, dtype=np.float64)
    a, b = (np.asarray(p, dtype=np.float64) for p in field.finish)
    d = b - a
    t = min(1.0, max(0.0, float((start - a) @ d) / float(d @ d)))
    foot = a + t * d
    return LineString([start, foot])


def direct_line_blocked(field: Field) -> bool:
    """Whether an obstacle touches the direct line from the start point to the finish line.

    The direct line runs from the start point to the nearest point of the finish line (for
    the FIRA layout, straight up). Any obstacle kind counts, the gate included; touching the
    line counts.

    Parameters
    ----------
    field : Field

    Returns
    -------
    bool

    Raises
    ------
    TypeError
        If ``field`` is not a Field.
    """
    if not isinstance(field, Field):
        raise TypeError(f"field must be a Field, got {type(field).__name__}")
    line = _direct_line(field)
    return any(bool(line.intersects(_obstacle_geometry(o))) for o in field.obstacles)
