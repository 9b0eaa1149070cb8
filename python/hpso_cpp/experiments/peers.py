"""Sampling-based peers from OMPL on our problems, judged by our own fitness check and L*.

:func:`plan_ompl` runs one OMPL planner (RRTConnect with path simplification, RRT*, Informed
RRT*, BIT*) on a :class:`~hpso_cpp._core.Problem` in pixels, under a wall-time budget, and
returns a :class:`PeerResult`: the path, OMPL's verdicts (solved, exact), its own cost, and
ours (collision free by the swarm's fitness, length, length / L*), plus the cost over time of
the anytime planners (time-to-quality).

How the problem is put to OMPL
------------------------------
- State space: ``RealVectorStateSpace(2)`` bounded to ``[0, W - 1] x [0, H - 1]``, the range
  in which the fitness accepts path vertices.
- Collision convention: the fitness's own. A point q is valid when no obstacle pixel centre
  lies within r = w / 2 of it, and a motion (a straight segment) is valid when no obstacle
  pixel centre lies within r of the segment: exactly the condition under which the
  two-vertex path has no obstacle term in its fitness (``FitnessResult.collision_free``). A
  polyline is collision free under the fitness exactly when each of its segments is, so a
  path OMPL assembles from valid motions passes our check by construction; the check is
  still run on every returned path (:attr:`PeerResult.collision_free`), and a path is a
  success only when it passes.
- State validity checker: the map's Euclidean distance map D (exact, at pixel centres)
  bounds the clearance of a point q from both sides: with p the pixel nearest q,
  ``D(p) - |q - p| <= clearance(q) <= D(p) + |q - p|``. When the bounds decide (almost
  always) the checker answers from them; in the thin band where they do not, it asks the
  fitness evaluator for the degenerate path ``[q, q]``. So the verdict is exact, not a
  bilinear approximation, and there is no raster tolerance beyond the fitness's own (it
  measures to pixel centres; to the pixel squares the clearance can be up to 0.71 px less).
- Motion validator: a custom :class:`ompl.base.MotionValidator` that scores the segment with
  the fitness evaluator (one exact call per motion, no discretisation).
- Goal: the finish segment as a ``GoalSampleableRegion``: a state satisfies it when it lies
  within ``goal_tolerance`` px of the segment (the distance is exact, so the path's last
  vertex is at most that far from the finish line), and goal samples are evenly spaced valid
  points of the segment, at most ``goal_spacing`` px apart, handed out in a fixed cycle. The
  number of samples is finite on purpose: OMPL's informed sampler (Informed RRT*, BIT*)
  builds one prolate hyperspheroid per goal sample, so the informed set is the union over
  those points rather than over the whole line. When the path ends off the line (within
  the tolerance), its projection onto the line is appended if that last short segment is
  valid, so successful paths end on the finish line.
- Objective: ``PathLengthOptimizationObjective`` (its cost is our length D).
- RRTConnect stops at its first solution; the path is then simplified by OMPL's
  ``PathSimplifier.simplify`` (vertex reduction, shortcutting, B-spline smoothing, moving the
  goal along the finish line) *within the same budget*: it gets the time the search left,
  but always at least one pass, which may run past the budget (the reported wall time
  includes it).

Time-to-quality
---------------
OMPL 2.0.1's Python bindings cannot return a planner's progress properties ("best cost"),
so the termination condition, which the planners evaluate about once per iteration, reads
``bestCost()`` of RRT*, Informed RRT* and BIT* and records each improvement with its time
(:attr:`PeerResult.trace`, :meth:`PeerResult.time_to_quality`). One solve call covers the
whole budget; nothing is restarted. For RRTConnect the trace holds its first solution and
the simplified path.

Determinism
-----------
OMPL draws from one process-wide seed (``ompl.util.RNG.setSeed``), which
:func:`plan_ompl` sets from ``seed`` before it builds anything. A run stopped by an
iteration bound (``max_iterations``, counted in termination checks, with no effective time
limit) is then reproducible: the same seed gives the same path. A run stopped by its time
budget is not guaranteed to be: how far the search gets depends on the machine's speed and
load. In practice RRTConnect repeats itself (it stops at its first solution, whose iteration
count does not depend on time, and the simplifier converges within the budget), and the
anytime planners often do because late improvements are rare; repeating 5 seeds at 0.05 s
on the default field gave identical paths 5/5 times for Informed RRT* and BIT*, 4/5 for RRT*.

Speed
-----
The validity checker and the motion validator are Python callbacks called from OMPL's C++.
On this project's 2-core machine (shared, load 3-4) our checks ran at about 0.6-1 million
point checks and 0.13-0.4 million segment checks per second when called straight from
Python. Inside OMPL, RRTConnect got about 160 000 checks per second and RRT* / Informed RRT*
about 60 000, with 30-50 % of their time inside the checks' Python bodies
(:attr:`PeerResult.check_ms`; the cost of crossing from C++ into Python comes on top). BIT*
made far fewer checks (8 000-40 000 per second, 4-12 % of its time): its own C++ bookkeeping
dominates there. So the time budgets compare our C++ planner with a Python-hosted OMPL;
``tools/bench_peers.py`` prints the rates it measured.

OMPL is an optional dependency (``pip install hpso_cpp[peers]``), imported only when
:func:`plan_ompl` runs. PRM* is left out on purpose: with a Python validity checker it can
deadlock in OMPL 2.0.1. OMPL's state is process-wide (its seed, and its log level, which a
call lowers to errors only and then restores), so do not call :func:`plan_ompl` from two
threads at once. OMPL 2.0.1's bindings print "nanobind: leaked ..." lines when the
interpreter exits; they are harmless.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from types import ModuleType
from typing import Any, SupportsIndex, Union

import numpy as np
import numpy.typing as npt

from hpso_cpp import _checks, _core
from hpso_cpp.experiments.peers_ompl import (
    OMPL_CLASSES,
    _Checks,
    _Counter,
    _Ends,
    _FinishDistance,
    _run_ompl,
    _Search,
    _valid_points,
)

#: The planners :func:`plan_ompl` runs, by the names it takes.
PLANNERS: tuple[str, ...] = ("rrt-connect", "rrt-star", "informed-rrt-star", "bit-star")

#: The planners that keep improving their solution until the budget runs out.
ANYTIME_PLANNERS: tuple[str, ...] = ("rrt-star", "informed-rrt-star", "bit-star")

#: The length / L* levels at which :meth:`PeerResult.time_to_quality` reports a time.
QUALITY_LEVELS: tuple[float, ...] = (1.10, 1.05, 1.02, 1.005)

#: Largest seed :func:`plan_ompl` accepts (OMPL seeds are 32-bit and must not be 0; OMPL
#: gets ``seed + 1``).
MAX_SEED = 2**32 - 2


ProblemLike = Union[_core.Problem, _core.PlanningContext]


@dataclass(frozen=True, eq=False)
class PeerResult:
    """One OMPL run on one problem.

    Attributes
    ----------
    planner : str
        The planner's name (one of :data:`PLANNERS`).
    seed : int
        The seed the run used (OMPL got ``seed + 1``).
    time_budget_s : float
        The wall-time budget of the search (and, for RRTConnect, the simplification).
    path : numpy.ndarray
        The returned path, float64 (N, 2) pixels; (0, 2) when OMPL returned nothing.
    solved : bool
        OMPL returned a path (exact or approximate).
    exact : bool
        OMPL's own verdict: the path reaches the goal region (within ``goal_tolerance`` of
        the finish line).
    collision_free : bool
        Our verdict: the path's fitness has no obstacle term (the swarm's check).
    on_finish : bool
        The last vertex lies on the finish segment (within 1e-6 px).
    length : float
        Path length D in pixels (nan without a path).
    ratio : float
        length / L* (nan without a path or without an optimum).
    ompl_cost : float
        The planner's own cost of its solution, before our finish-line snap and before
        RRTConnect's simplification (inf when unsolved).
    wall_ms : float
        Wall time of the whole call: setting OMPL up, the search, simplification and our
        checks.
    solve_ms : float
        Wall time of the search alone (for RRTConnect: up to its first solution).
    iterations : int
        Termination checks made during the search (about one per planner iteration).
    state_checks, motion_checks : int
        Calls of the validity checker and of the motion validator.
    checks_per_second : float
        (state_checks + motion_checks) per second of search and simplification.
    check_ms : float
        Time spent inside the Python bodies of the two checkers (without the cost of OMPL
        calling into Python), in ms.
    trace : tuple of (float, float)
        (ms since the search started, best cost) at each improvement the search reported;
        for RRTConnect the first solution only. Costs are OMPL's (path length, the path ending
        within ``goal_tolerance`` of the finish line).
    optimum_length : float
        L* used for ``ratio`` (nan when none was given).
    """

    planner: str
    seed: int
    time_budget_s: float
    path: npt.NDArray[np.float64]
    solved: bool
    exact: bool
    collision_free: bool
    on_finish: bool
    length: float
    ratio: float
    ompl_cost: float
    wall_ms: float
    solve_ms: float
    iterations: int
    state_checks: int
    motion_checks: int
    checks_per_second: float
    check_ms: float
    trace: tuple[tuple[float, float], ...] = field(default=())
    optimum_length: float = math.nan

    @property
    def success(self) -> bool:
        """Solved exactly, collision free by our check, and ending on the finish line."""
        return self.solved and self.exact and self.collision_free and self.on_finish

    def time_to_quality(
        self, levels: Sequence[float] = QUALITY_LEVELS
    ) -> dict[float, float | None]:
        """The first time (ms since the search started) at which the best cost over L* was at
        most each level; None when it never was within the run (or no optimum was given).

        Read from :attr:`trace`, so it measures OMPL's own cost of the best path so far.
        """
        result: dict[float, float | None] = {}
        for level in levels:
            hit = None
            if math.isfinite(self.optimum_length) and self.optimum_length > 0:
                for t_ms, cost in self.trace:
                    if cost / self.optimum_length <= level:
                        hit = t_ms
                        break
            result[float(level)] = hit
        return result

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready record (the path as a list, time-to-quality keyed by level)."""
        return {
            "planner": self.planner,
            "seed": self.seed,
            "time_budget_s": self.time_budget_s,
            "success": self.success,
            "solved": self.solved,
            "exact": self.exact,
            "collision_free": self.collision_free,
            "on_finish": self.on_finish,
            "length": self.length,
            "ratio": self.ratio,
            "ompl_cost": self.ompl_cost,
            "wall_ms": self.wall_ms,
            "solve_ms": self.solve_ms,
            "iterations": self.iterations,
            "state_checks": self.state_checks,
            "motion_checks": self.motion_checks,
            "checks_per_second": self.checks_per_second,
            "check_ms": self.check_ms,
            "optimum_length": self.optimum_length,
            "trace": [list(point) for point in self.trace],
            "time_to_quality": {f"{k:g}": v for k, v in self.time_to_quality().items()},
            "path": self.path.tolist(),
        }


def import_ompl() -> tuple[ModuleType, ModuleType, ModuleType]:
    """``(ompl.base, ompl.geometric, ompl.util)``.

    Raises
    ------
    ImportError
        When OMPL is not installed, saying how to install it.
    """
    try:
        from ompl import base, geometric, util
    except ImportError as error:
        raise ImportError(
            "hpso_cpp.experiments.peers needs OMPL (the Open Motion Planning Library, PyPI "
            "'ompl' 2.x); install it with `pip install hpso_cpp[peers]` (or `pip install ompl`)"
        ) from error
    return base, geometric, util


def _check_number(value: object, name: str, *, positive: bool = True) -> float:
    return _checks.positive(value, name) if positive else _checks.non_negative(value, name)


def _check_seed(seed: object) -> int:
    return _checks.draw_seed(seed, limit=MAX_SEED + 1)


def _optimum_length(optimum: object) -> float:
    if optimum is None:
        return math.nan
    if isinstance(optimum, _core.OptimalPath):
        return float(optimum.length) if optimum.feasible else math.nan
    value = _check_number(optimum, "optimum")
    return value


def _planner_name(planner: object) -> str:
    if not isinstance(planner, str):
        raise TypeError(
            f"planner must be a string such as 'bit-star', got {type(planner).__name__}"
        )
    name = planner.strip().lower().replace("_", "-")
    if name not in OMPL_CLASSES:
        raise ValueError(f"unknown planner {planner!r}; known: {', '.join(PLANNERS)}")
    return name


def plan_ompl(
    problem: ProblemLike,
    planner: str = "rrt-connect",
    time_budget_s: float = 0.2,
    seed: SupportsIndex | None = 0,
    *,
    optimum: float | _core.OptimalPath | None = None,
    goal_tolerance: float = 0.5,
    goal_spacing: float = 10.0,
    start_spacing: float = 10.0,
    max_iterations: int | None = None,
    simplify: bool = True,
    planner_range: float | None = None,
) -> PeerResult:
    """Plans with an OMPL planner on a problem in pixels and judges the path by our check.

    Parameters
    ----------
    problem
        A :class:`Problem` or a :class:`PlanningContext` (its problem and fitness
        configuration are used; the potential field is not).
    planner
        ``'rrt-connect'`` (first solution, then simplified), ``'rrt-star'``,
        ``'informed-rrt-star'`` or ``'bit-star'`` (anytime: they use the whole budget).
    time_budget_s
        Wall-time budget in seconds of the search (and RRTConnect's simplification).
    seed
        Seed in [0, 2**32 - 2] for OMPL's process-wide random numbers; None draws one
        (returned in the result).
    optimum
        L* in pixels, or an :class:`OptimalPath` (``_core.field_shortest_path``), for
        ``ratio`` and time-to-quality; None leaves them nan / None.
    goal_tolerance
        How far (px) from the finish segment a state still reaches the goal.
    goal_spacing, start_spacing
        Largest spacing (px) of the goal samples along the finish segment, and of the start
        states along a start segment (a start point gives one start state).
    max_iterations
        Also stop the search after this many termination checks (about one per planner
        iteration). With a generous ``time_budget_s`` this makes a run reproducible.
    simplify
        Simplify RRTConnect's path (ignored for the anytime planners).
    planner_range
        The planners' maximum extension length in px; None keeps OMPL's default (a fraction
        of the map's diagonal). Not used by BIT*.

    Returns
    -------
    PeerResult
        The path with OMPL's and our verdicts, timings and call counts. A start or a finish
        line that violates the clearance everywhere gives an unsolved result without
        running OMPL.

    Raises
    ------
    ImportError
        When OMPL is not installed.
    TypeError, ValueError
        For arguments of the wrong type or with bad values.
    """
    started = time.perf_counter()
    name = _planner_name(planner)
    budget = _check_number(time_budget_s, "time_budget_s")
    checked_seed = _check_seed(seed)
    optimum_length = _optimum_length(optimum)
    tolerance = _check_number(goal_tolerance, "goal_tolerance", positive=False)
    spacing = _check_number(goal_spacing, "goal_spacing")
    start_step = _check_number(start_spacing, "start_spacing")
    if max_iterations is not None:
        _checks.count(max_iterations, "max_iterations", 1)
    if not isinstance(simplify, bool):
        raise TypeError(f"simplify must be a bool, got {type(simplify).__name__}")
    extension = None if planner_range is None else _check_number(planner_range, "planner_range")
    plain_problem, evaluator = _problem_and_evaluator(problem)

    ompl = import_ompl()
    checks = _Checks(plain_problem, evaluator)
    counter = _Counter()
    finish = _FinishDistance(plain_problem.finish)
    goal_points = _valid_points(plain_problem.finish, spacing, checks)
    start_points = _valid_points(plain_problem.start, start_step, checks)

    def result(**values: Any) -> PeerResult:
        return _peer_result(name, checked_seed, budget, optimum_length, counter, started, values)

    if not goal_points or not start_points:
        return result()
    search = _Search(name, budget, max_iterations, simplify, extension)
    ends = _Ends(finish, tolerance, start_points, goal_points)
    outcome = _run_ompl(ompl, search, checks, counter, ends, checked_seed)
    if not outcome.solved:
        return result(solve_ms=outcome.solve_ms, checks_per_second=_rate(counter, outcome.solve_ms))
    path = outcome.path
    end_distance, cx, cy = finish(float(path[-1, 0]), float(path[-1, 1]))
    if 1e-9 < end_distance <= tolerance and checks.segment_free(path[-1, 0], path[-1, 1], cx, cy):
        path = np.vstack([path, [[cx, cy]]])
        end_distance = finish(cx, cy)[0]
    if len(path) == 1:
        path = np.vstack([path, path])
    verdict = evaluator.evaluate(path)
    length = float(verdict.length)
    return result(
        path=path,
        solved=True,
        exact=outcome.exact,
        collision_free=bool(verdict.collision_free),
        on_finish=end_distance <= 1e-6,
        length=length,
        ratio=length / optimum_length if math.isfinite(optimum_length) else math.nan,
        ompl_cost=outcome.ompl_cost,
        solve_ms=outcome.solve_ms,
        iterations=counter.iterations,
        state_checks=counter.states,
        motion_checks=counter.motions,
        checks_per_second=_rate(counter, outcome.busy_ms),
        check_ms=counter.seconds * 1e3,
        trace=tuple(outcome.trace),
    )


def _peer_result(
    planner: str,
    seed: int,
    budget: float,
    optimum_length: float,
    counter: _Counter,
    started: float,
    values: dict[str, Any],
) -> PeerResult:
    """A PeerResult of ``values``, unsolved where they say nothing, with the run's counts and
    its wall time since ``started``."""
    defaults: dict[str, Any] = {
        "planner": planner,
        "seed": seed,
        "time_budget_s": budget,
        "path": np.zeros((0, 2)),
        "solved": False,
        "exact": False,
        "collision_free": False,
        "on_finish": False,
        "length": math.nan,
        "ratio": math.nan,
        "ompl_cost": math.inf,
        "solve_ms": 0.0,
        "iterations": counter.iterations,
        "state_checks": counter.states,
        "motion_checks": counter.motions,
        "checks_per_second": 0.0,
        "check_ms": counter.seconds * 1e3,
        "optimum_length": optimum_length,
    }
    defaults.update(values)
    defaults["wall_ms"] = (time.perf_counter() - started) * 1e3
    return PeerResult(**defaults)


def _problem_and_evaluator(problem: object) -> tuple[_core.Problem, _core.FitnessEvaluator]:
    if isinstance(problem, _core.PlanningContext):
        return problem.problem, problem.evaluator
    if isinstance(problem, _core.Problem):
        return problem, _core.FitnessEvaluator(problem.map, problem.safety_width)
    raise TypeError(f"problem must be a Problem or a PlanningContext, got {type(problem).__name__}")


def _rate(counter: _Counter, ms: float) -> float:
    return (counter.states + counter.motions) / (ms * 1e-3) if ms > 0 else 0.0
