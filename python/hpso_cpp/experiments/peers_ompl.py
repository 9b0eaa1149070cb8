"""The OMPL side of :mod:`.peers`: our collision checks as OMPL's validity checker and motion
validator, the finish line as its goal region, and one seeded search."""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any

import numpy as np
import numpy.typing as npt

from hpso_cpp import _core

#: OMPL's class of each planner name.
OMPL_CLASSES = {
    "rrt-connect": "RRTConnect",
    "rrt-star": "RRTstar",
    "informed-rrt-star": "InformedRRTstar",
    "bit-star": "BITstar",
}


# The distance map is float32: a margin so that its bounds never decide a case wrongly.
_DISTANCE_SLACK = 1e-3


class _Counter:
    """Mutable call counts shared by the callbacks of one run."""

    def __init__(self) -> None:
        self.states = 0
        self.motions = 0
        self.iterations = 0
        self.seconds = 0.0  # spent inside the two checkers' Python bodies
        self.errors: list[BaseException] = []


class _Checks:
    """The collision convention of the fitness, as fast as Python allows.

    Attributes
    ----------
    radius : float
        r = w / 2, pixels.
    """

    def __init__(self, problem: _core.Problem, evaluator: _core.FitnessEvaluator) -> None:
        self.evaluator = evaluator
        self.radius = 0.5 * float(problem.safety_width)
        obstacle_map = problem.map
        self.max_x = float(obstacle_map.width - 1)
        self.max_y = float(obstacle_map.height - 1)
        distance = np.ascontiguousarray(obstacle_map.distance, dtype=np.float64)
        distance[~np.isfinite(distance)] = 1e300  # no obstacle at all
        self.distance_array = distance
        # A memoryview indexes faster from Python than a numpy array and costs nothing to make.
        self.distance: Any = distance.data

    def point_free(self, x: float, y: float) -> bool:
        """True when no obstacle pixel centre lies within r of (x, y) (inside the map)."""
        if not (0.0 <= x <= self.max_x and 0.0 <= y <= self.max_y):
            return False
        px = int(x + 0.5)  # the fitness's pixel_round for non-negative values
        py = int(y + 0.5)
        offset = math.hypot(x - px, y - py) + _DISTANCE_SLACK
        d = self.distance[py, px]
        if d - offset > self.radius:
            return True
        if d + offset <= self.radius:
            return False
        return self.segment_free(x, y, x, y)

    def points_free(
        self, xs: npt.NDArray[np.float64], ys: npt.NDArray[np.float64]
    ) -> npt.NDArray[np.bool_]:
        """:meth:`point_free` of many points at once."""
        inside = (xs >= 0.0) & (xs <= self.max_x) & (ys >= 0.0) & (ys <= self.max_y)
        px = np.floor(np.clip(xs, 0.0, self.max_x) + 0.5).astype(np.intp)
        py = np.floor(np.clip(ys, 0.0, self.max_y) + 0.5).astype(np.intp)
        offset = np.hypot(xs - px, ys - py) + _DISTANCE_SLACK
        d = self.distance_array[py, px]
        free = inside & (d - offset > self.radius)
        for k in np.flatnonzero(inside & ~free & (d + offset > self.radius)):
            free[k] = self.segment_free(xs[k], ys[k], xs[k], ys[k])
        return free

    def segment_free(self, x0: float, y0: float, x1: float, y1: float) -> bool:
        """True when the segment's fitness has no obstacle term (both ends inside the map)."""
        if not (
            0.0 <= x0 <= self.max_x
            and 0.0 <= y0 <= self.max_y
            and 0.0 <= x1 <= self.max_x
            and 0.0 <= y1 <= self.max_y
        ):
            return False
        path = np.array(((x0, y0), (x1, y1)), dtype=np.float64)
        return bool(self.evaluator.evaluate(path).collision_free)


def _segment_distance(
    x: float, y: float, ax: float, ay: float, dx: float, dy: float, len2: float
) -> tuple[float, float, float]:
    """(distance, closest x, closest y) from (x, y) to the segment a + t d, t in [0, 1]."""
    t = 0.0 if len2 <= 0.0 else min(1.0, max(0.0, ((x - ax) * dx + (y - ay) * dy) / len2))
    cx, cy = ax + t * dx, ay + t * dy
    return math.hypot(x - cx, y - cy), cx, cy


def _valid_points(
    segment: _core.Segment, spacing: float, checks: _Checks
) -> list[tuple[float, float]]:
    """Valid points of the segment: the ends of each valid stretch (found on a 0.25 px grid)
    and evenly spaced points between them, at most ``spacing`` apart. One point for a
    segment of length 0."""
    a = np.asarray(segment.a, dtype=np.float64).ravel()
    b = np.asarray(segment.b, dtype=np.float64).ravel()
    length = float(np.hypot(*(b - a)))
    fine = max(1, math.ceil(length / min(0.25, spacing)))
    ts = np.linspace(0.0, 1.0, fine + 1) if length > 0 else np.zeros(1)
    valid = checks.points_free(a[0] + (b[0] - a[0]) * ts, a[1] + (b[1] - a[1]) * ts).tolist()
    points: list[tuple[float, float]] = []
    k = 0
    while k < len(ts):
        if not valid[k]:
            k += 1
            continue
        first = k
        while k + 1 < len(ts) and valid[k + 1]:
            k += 1
        t0, t1 = float(ts[first]), float(ts[k])
        pieces = max(1, math.ceil((t1 - t0) * length / spacing))
        for j in range(pieces + 1):
            x, y = a + (b - a) * (t0 + (t1 - t0) * j / pieces)
            if checks.point_free(float(x), float(y)):
                points.append((float(x), float(y)))
        k += 1
    return list(dict.fromkeys(points))


class _FinishDistance:
    """The distance from a point to the finish segment, and the segment's nearest point."""

    def __init__(self, finish: _core.Segment) -> None:
        self.a = np.asarray(finish.a, dtype=np.float64).ravel()
        b = np.asarray(finish.b, dtype=np.float64).ravel()
        self.d = b - self.a
        self.length2 = float(self.d @ self.d)

    def __call__(self, x: float, y: float) -> tuple[float, float, float]:
        a, d = self.a, self.d
        return _segment_distance(x, y, a[0], a[1], d[0], d[1], self.length2)


@dataclass(frozen=True)
class _Search:
    """The checked settings of one OMPL search."""

    planner: str
    budget_s: float
    max_iterations: int | None
    simplify: bool
    extension: float | None


@dataclass
class _Outcome:
    """What one OMPL search returned (path empty when unsolved)."""

    solved: bool
    exact: bool
    solve_ms: float
    busy_ms: float = 0.0
    ompl_cost: float = math.inf
    path: npt.NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 2)))
    trace: list[tuple[float, float]] = field(default_factory=list)


def _space_information(ob: Any, checks: _Checks, counter: _Counter) -> Any:
    """OMPL's space of (x, y) in pixels with our point and segment checks as its validity
    checker and motion validator; an exception in a check is kept in ``counter.errors``
    (never raised into C++) and makes the check fail."""
    space = ob.RealVectorStateSpace(2)
    bounds = ob.RealVectorBounds(2)
    bounds.setLow(0, 0.0)
    bounds.setHigh(0, checks.max_x)
    bounds.setLow(1, 0.0)
    bounds.setHigh(1, checks.max_y)
    space.setBounds(bounds)
    si = ob.SpaceInformation(space)
    clock = time.perf_counter

    def state_valid(state: Any) -> bool:
        entered = clock()
        counter.states += 1
        try:
            return checks.point_free(state[0], state[1])
        except BaseException as error:  # never let an exception cross into C++
            counter.errors.append(error)
            return False
        finally:
            counter.seconds += clock() - entered

    class FitnessMotionValidator(ob.MotionValidator):  # type: ignore[misc]
        def checkMotion(self, s1: Any, s2: Any) -> bool:  # noqa: N802 (OMPL's name)
            entered = clock()
            counter.motions += 1
            try:
                return checks.segment_free(s1[0], s1[1], s2[0], s2[1])
            except BaseException as error:
                counter.errors.append(error)
                return False
            finally:
                counter.seconds += clock() - entered

    si.setStateValidityChecker(state_valid)
    si.validator = FitnessMotionValidator(si)  # kept alive with the space information
    si.setMotionValidator(si.validator)
    si.setup()
    return si


@dataclass(frozen=True)
class _Ends:
    """Where a search starts and what counts as the goal: the start states, the goal samples
    on the finish line, and how far from the line (px) a state still reaches it."""

    finish: _FinishDistance
    tolerance: float
    start_points: Sequence[tuple[float, float]]
    goal_points: Sequence[tuple[float, float]]


def _problem_definition(ob: Any, si: Any, ends: _Ends) -> tuple[Any, Any, Any, list[Any]]:
    """OMPL's problem: the start states, the finish line as a sampleable goal region and
    the path length as the objective; also the goal, the objective and the states (which
    must outlive the search)."""

    class FinishLine(ob.GoalSampleableRegion):  # type: ignore[misc]
        def __init__(self, information: Any) -> None:
            super().__init__(information)
            self.setThreshold(ends.tolerance)
            self.next_sample = 0

        def distanceGoal(self, state: Any) -> float:  # noqa: N802
            return ends.finish(state[0], state[1])[0]

        def sampleGoal(self, state: Any) -> None:  # noqa: N802
            x, y = ends.goal_points[self.next_sample % len(ends.goal_points)]
            self.next_sample += 1
            state[0] = x
            state[1] = y

        def maxSampleCount(self) -> int:  # noqa: N802
            return len(ends.goal_points)

    pdef = ob.ProblemDefinition(si)
    start_states = []
    for x, y in ends.start_points:
        state = si.allocState()
        state[0] = x
        state[1] = y
        start_states.append(state)
        pdef.addStartState(state)
    goal = FinishLine(si)
    pdef.setGoal(goal)
    objective = ob.PathLengthOptimizationObjective(si)
    pdef.setOptimizationObjective(objective)
    return pdef, goal, objective, start_states


def _run_ompl(
    ompl: tuple[ModuleType, ModuleType, ModuleType],
    search: _Search,
    checks: _Checks,
    counter: _Counter,
    ends: _Ends,
    seed: int,
) -> _Outcome:
    """Seeds OMPL, builds its problem and searches; RuntimeError when a callback failed."""
    ob, og, ou = ompl
    previous_level = ou.getLogLevel()
    ou.setLogLevel(ou.LOG_NONE)  # setSeed complains when OMPL has drawn seeds before
    try:
        ou.RNG.setSeed(seed + 1)
        ou.setLogLevel(ou.LOG_ERROR)
        si = _space_information(ob, checks, counter)
        pdef, goal, objective, _states = _problem_definition(ob, si, ends)
        outcome = _search(og, ob, si, pdef, goal, objective, search, counter)
    finally:
        ou.setLogLevel(previous_level)
    if counter.errors:
        raise RuntimeError("an OMPL callback failed") from counter.errors[0]
    return outcome


def _search(
    og: Any,
    ob: Any,
    si: Any,
    pdef: Any,
    goal: Any,
    objective: Any,
    search: _Search,
    counter: _Counter,
) -> _Outcome:
    """Runs the planner until the budget, the iteration limit or (RRTConnect) its first
    solution, recording the best cost over time; simplifies RRTConnect's path."""
    ompl_planner = getattr(og, OMPL_CLASSES[search.planner])(si)
    if search.extension is not None and hasattr(ompl_planner, "setRange"):
        ompl_planner.setRange(search.extension)
    ompl_planner.setProblemDefinition(pdef)
    ompl_planner.setup()

    trace: list[tuple[float, float]] = []
    has_best_cost = hasattr(ompl_planner, "bestCost")
    limit = search.max_iterations if search.max_iterations is not None else -1
    solve_started = time.perf_counter()
    deadline = solve_started + search.budget_s

    def stop() -> bool:
        counter.iterations += 1
        now = time.perf_counter()
        if has_best_cost:
            try:
                cost = float(ompl_planner.bestCost().value())
            except BaseException as error:  # never let an exception cross into C++
                counter.errors.append(error)
                return True
            if math.isfinite(cost) and (not trace or cost < trace[-1][1]):
                trace.append(((now - solve_started) * 1e3, cost))
        return now >= deadline or counter.iterations == limit

    ompl_planner.solve(ob.PlannerTerminationCondition(stop))
    solve_ms = (time.perf_counter() - solve_started) * 1e3
    exact = bool(pdef.hasExactSolution())
    if not pdef.hasSolution():
        return _Outcome(False, exact, solve_ms)
    ompl_path = pdef.getSolutionPath()
    ompl_cost = float(ompl_path.length())
    if not has_best_cost:  # RRTConnect: its first (and only) solution
        trace.append((solve_ms, ompl_cost))
    elif exact and (not trace or ompl_cost < trace[-1][1]):
        trace.append((solve_ms, ompl_cost))
    if search.planner == "rrt-connect" and search.simplify:
        simplifier = og.PathSimplifier(si, goal, objective)
        remaining = max(0.0, deadline - time.perf_counter())
        simplifier.simplify(ompl_path, remaining, True)
        trace.append(((time.perf_counter() - solve_started) * 1e3, ompl_path.length()))
    path = np.array([(s[0], s[1]) for s in ompl_path.getStates()], dtype=np.float64)
    busy_ms = (time.perf_counter() - solve_started) * 1e3
    return _Outcome(True, exact, solve_ms, busy_ms, ompl_cost, path, trace)
