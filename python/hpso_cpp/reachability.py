"""Checks of a planning request before any planning: where the start and the goal lie, how
far they are from obstacles, and whether free space joins them at the robot's clearance.

The checks follow the fitness (:mod:`hpso_cpp._core`): an obstacle pixel, or with the map's
edge an obstacle a pixel centre just beyond it, whose centre lies within w / 2 of the path
touches it. So the start and some point of the finish must lie more than w / 2 from every
obstacle pixel centre (:func:`clearance`), and a collision-free path must exist between them
in the free space eroded by w / 2.

That last check is the core's (:func:`hpso_cpp._core.check_reachability`, the one the
planners run first; cpp/include/hpso/reachability.hpp has the argument): on the grid of cell
centres with half a pixel's diagonal of slack, a point of a collision-free path is more than
w / 2 from every obstacle, so the centre of the cell holding it is more than
w / 2 - sqrt(1/2) px from every obstacle, and the cells a path crosses are 8-connected. When
no 8-connected chain of such cells joins the start to the finish, no collision-free path
exists: :class:`NoWay` is a proof, never a guess. (A request that passes may still fail to
plan; the check only rules out the impossible ones.) It costs one pass over the map and a
union of the passable cells' row runs: well under a millisecond on the default field. Pass
:func:`check_request` the planning context the plans will use, and they reuse its verdict; or,
to refuse a bad start before the context is built, :func:`check_endpoints` on the problem,
then :func:`check_way` on the context.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from hpso_cpp import _core
from hpso_cpp.frames import MapFrame

__all__ = [
    "NoWay",
    "RequestError",
    "check_endpoints",
    "check_on_map",
    "check_request",
    "check_way",
    "clearance",
]


class RequestError(ValueError):
    """A start or goal that no plan can use: off the map, on an obstacle or too close to one.
    The message gives the distances and places in metres."""


class NoWay(Exception):
    """No collision-free path joins the start to the goal at the robot's clearance."""


@dataclass(frozen=True)
class Clearance:
    """How far a point lies from the nearest obstacle pixel centre (or pixel centre beyond
    the edge, when the edge is an obstacle), in pixels, and that centre."""

    distance_px: float
    nearest_px: tuple[float, float]
    beyond_edge: bool


def _fmt(point: npt.ArrayLike) -> str:
    x, y = np.asarray(point, dtype=np.float64).reshape(2)
    return f"({x:.3f}, {y:.3f})"


def clearance(obstacle_map: _core.ObstacleMap, point_px: npt.ArrayLike, reach: float) -> Clearance:
    """The distance from ``point_px`` (pixels, inside the map) to the nearest obstacle pixel
    centre within ``reach`` pixels of it (beyond: ``inf``), counting the pixel centres just
    beyond the edge when the map's edge is an obstacle."""
    x, y = np.asarray(point_px, dtype=np.float64).reshape(2)
    height, width = obstacle_map.height, obstacle_map.width
    span = int(math.ceil(reach)) + 1
    c0, c1 = max(0, int(math.floor(x)) - span), min(width - 1, int(math.ceil(x)) + span)
    r0, r1 = max(0, int(math.floor(y)) - span), min(height - 1, int(math.ceil(y)) + span)
    best = Clearance(math.inf, (math.nan, math.nan), False)
    window = np.asarray(obstacle_map.labels)[r0 : r1 + 1, c0 : c1 + 1]
    rows, cols = np.nonzero(window)
    if rows.size:
        d2 = (cols + c0 - x) ** 2 + (rows + r0 - y) ** 2
        k = int(np.argmin(d2))
        best = Clearance(math.sqrt(float(d2[k])), (float(cols[k] + c0), float(rows[k] + r0)), False)
    if obstacle_map.edge == _core.MapEdge.OBSTACLE:
        # The nearest centre beyond each side: straight across, on the nearest row or column.
        row = float(min(max(round(y), 0), height - 1))
        col = float(min(max(round(x), 0), width - 1))
        for candidate in ((-1.0, row), (float(width), row), (col, -1.0), (col, float(height))):
            d = math.hypot(candidate[0] - x, candidate[1] - y)
            if d < best.distance_px:
                best = Clearance(d, candidate, True)
    return best


def check_on_map(name: str, points_px: npt.ArrayLike, frame: MapFrame) -> None:
    """RequestError naming the point in metres when a point ``(2,)`` or the ends of a segment
    ``(2, 2)`` (pixels) lie off the map's cell centres, where path vertices live."""
    points = np.asarray(points_px, dtype=np.float64).reshape(-1, 2)
    for point in points:
        x, y = point
        if not (0.0 <= x <= frame.width - 1 and 0.0 <= y <= frame.height - 1):
            xmin, xmax, ymin, ymax = frame.bounds()
            raise RequestError(
                f"{name} {_fmt(frame.to_world(point))} m lies off the map, whose cells span "
                f"x {xmin:.3f} .. {xmax:.3f} m and y {ymin:.3f} .. {ymax:.3f} m"
            )


def _check_point(
    name: str,
    point_px: npt.NDArray[np.float64],
    problem: _core.Problem,
    frame: MapFrame,
    unknown: npt.NDArray[np.bool_] | None,
) -> None:
    """RequestError when the point lies off the map or within w / 2 of an obstacle."""
    m = problem.map
    world = frame.to_world(point_px)
    check_on_map(name, point_px, frame)
    x, y = point_px
    r = 0.5 * problem.safety_width
    s = m.resolution
    near = clearance(m, point_px, r + 1.0)
    if near.distance_px > r:
        return
    col, row = int(round(x)), int(round(y))
    on_unknown = unknown is not None and bool(unknown[row, col])
    if near.distance_px == 0.0 or m.occupied(col, row):
        kind = "an unknown cell (--unknown-free counts them free)" if on_unknown else "an obstacle"
        raise RequestError(
            f"{name} {_fmt(world)} m lies on {kind}: 0.000 m from it, and the robot needs "
            f"{r * s:.3f} m (w/2) clear around it{_nearest_clear(problem, frame, point_px)}"
        )
    where = (
        "the map's edge (an obstacle beyond it; --edge free)"
        if near.beyond_edge
        else (f"an obstacle at {_fmt(frame.to_world(near.nearest_px))} m")
    )
    raise RequestError(
        f"{name} {_fmt(world)} m is {near.distance_px * s:.3f} m from {where}, within the "
        f"robot's w/2 = {r * s:.3f} m{_nearest_clear(problem, frame, point_px)}"
    )


def _clear_cells(problem: _core.Problem) -> npt.NDArray[np.bool_]:
    """Cells whose centres lie more than w / 2 from every obstacle (the distance map counts
    the edge as the map says)."""
    distance = np.asarray(problem.map.distance)
    result: npt.NDArray[np.bool_] = distance > 0.5 * problem.safety_width
    return result


def _nearest_clear(problem: _core.Problem, frame: MapFrame, point_px: npt.ArrayLike) -> str:
    """'; the nearest clear cell is ... m away at (x, y) m', or that there is none."""
    rows, cols = np.nonzero(_clear_cells(problem))
    if rows.size == 0:
        return "; no cell of the map is that clear"
    x, y = np.asarray(point_px, dtype=np.float64).reshape(2)
    d2 = (cols - x) ** 2 + (rows - y) ** 2
    k = int(np.argmin(d2))
    place = frame.to_world([float(cols[k]), float(rows[k])])
    away = math.sqrt(float(d2[k])) * problem.map.resolution
    return f"; the nearest clear cell is {away:.3f} m away at {_fmt(place)} m"


def _problem_of(problem: _core.Problem | _core.PlanningContext) -> _core.Problem:
    """The problem itself, or a planning context's; TypeError for anything else."""
    if isinstance(problem, _core.PlanningContext):
        return problem.problem
    if isinstance(problem, _core.Problem):
        return problem
    raise TypeError(f"problem must be a Problem or a PlanningContext, got {type(problem).__name__}")


def check_endpoints(
    problem: _core.Problem | _core.PlanningContext,
    frame: MapFrame | None = None,
    *,
    unknown: npt.NDArray[np.bool_] | None = None,
    goal_name: str = "goal",
) -> None:
    """The first part of :func:`check_request`, which needs no planning context: the start
    (a point) and a point goal lie on the map and more than w / 2 from every obstacle.

    Call it before building the context, whose fitness tables cost about a millisecond on
    the default field and more on larger maps, so that a start on an obstacle is refused
    first; then :func:`check_way` on the context. Given a context, it checks the context's
    problem.

    Raises
    ------
    TypeError
        When ``problem`` is neither a Problem nor a PlanningContext.
    RequestError
        As :func:`check_request` for the start and a point goal.
    """
    problem = _problem_of(problem)
    frame = MapFrame.of_map(problem.map) if frame is None else frame
    _check_point("start", np.asarray(problem.start.a, dtype=np.float64), problem, frame, unknown)
    finish = problem.finish
    if _point_goal(finish):
        _check_point(goal_name, np.asarray(finish.a, dtype=np.float64), problem, frame, unknown)


def check_way(
    problem: _core.Problem | _core.PlanningContext,
    frame: MapFrame | None = None,
    *,
    goal_name: str = "goal",
) -> None:
    """The second part of :func:`check_request`: the reachability verdict, the context's own
    when ``problem`` is a :class:`PlanningContext` (computed once and kept, so that the plans
    on it do not compute it again).

    Raises
    ------
    TypeError
        When ``problem`` is neither a Problem nor a PlanningContext.
    RequestError
        When no point of a finish segment lies w / 2 clear of obstacles.
    NoWay
        When no chain of passable cells joins start and goal.
    """
    bare = _problem_of(problem)
    if isinstance(problem, _core.PlanningContext):
        reach = problem.reachability
    else:
        reach = _core.check_reachability(bare)
    problem = bare
    if reach == _core.Reach.JOINED:
        return
    frame = MapFrame.of_map(problem.map) if frame is None else frame
    s = problem.map.resolution
    r = 0.5 * problem.safety_width
    start = np.asarray(problem.start.a, dtype=np.float64)
    a = np.asarray(problem.finish.a, dtype=np.float64)
    b = np.asarray(problem.finish.b, dtype=np.float64)
    point_goal = _point_goal(problem.finish)
    if reach == _core.Reach.FINISH_BLOCKED and not point_goal:
        raise RequestError(
            f"no point of the finish {_fmt(frame.to_world(a))} .. {_fmt(frame.to_world(b))}"
            f" m lies {r * s:.3f} m (w/2) clear of obstacles"
        )
    target = (
        f"the {goal_name} {_fmt(frame.to_world(a))} m"
        if point_goal
        else f"the finish {_fmt(frame.to_world(a))} .. {_fmt(frame.to_world(b))} m"
    )
    raise NoWay(
        f"no collision-free path joins the start {_fmt(frame.to_world(start))} m to "
        f"{target}: free space {2 * r * s:.3f} m wide (the safety width w) does not "
        "connect them"
    )


def _point_goal(finish: _core.Segment) -> bool:
    return bool(np.array_equal(np.asarray(finish.a), np.asarray(finish.b)))


def check_request(
    problem: _core.Problem | _core.PlanningContext,
    frame: MapFrame | None = None,
    *,
    unknown: npt.NDArray[np.bool_] | None = None,
    goal_name: str = "goal",
) -> None:
    """Checks that a plan from the problem's start to its finish can exist:
    :func:`check_endpoints`, then :func:`check_way`.

    ``problem`` may be the :class:`PlanningContext` the plans will use: the check then reads
    the context's reachability verdict (``context.reachability``, computed once and kept), so
    that the plans on it do not compute it again.

    Raises
    ------
    TypeError
        When ``problem`` is neither a Problem nor a PlanningContext.
    RequestError
        When the start (a point) or the goal (its point, or every point of its segment) lies
        off the map, on an obstacle or within w / 2 of one or of an obstacle edge; the message
        names the distance and the place in metres in ``frame`` (default: the map's).
    NoWay
        When :func:`hpso_cpp._core.check_reachability` finds no chain of cells clear by
        w / 2 - sqrt(1/2) px joining start and goal (see the module's notes): no
        collision-free path exists.
    """
    check_endpoints(problem, frame, unknown=unknown, goal_name=goal_name)
    check_way(problem, frame, goal_name=goal_name)
