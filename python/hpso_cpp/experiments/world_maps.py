"""Plans on maps that are not FIRA fields: ROS ``map_server`` maps and images, start and goal
given in metres in the map's world frame (:mod:`hpso_cpp.frames`).

:func:`plan_pairs` plans every start/goal pair of a map with one planner and seed;
:func:`seed_success` counts the seeds out of many that find a collision-free path on one
pair; :func:`refusal_ms` times the checks that refuse a request before any planning.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass
from os import PathLike

from hpso_cpp import _core
from hpso_cpp.planning import context, plan
from hpso_cpp.problems import MapProblem, load_map_problem, with_endpoints
from hpso_cpp.reachability import NoWay, RequestError, check_endpoints, check_request, check_way

__all__ = [
    "PNG_PAIRS",
    "ROS_PAIRS",
    "PairResult",
    "plan_pairs",
    "refusal_ms",
    "request",
    "seed_success",
]

Point = tuple[float, float]

#: Start and goal pairs in metres in the world frames of the ROS maps of the project's shared
#: data (``data/ros_maps/...``, keyed by their path there), chosen in free space: in the
#: largest part of the free space eroded by w/2 + 2 px, spread far apart.
ROS_PAIRS: dict[str, list[tuple[Point, Point]]] = {
    "turtlebot3/map.yaml": [((2.28, 0.53), (-2.42, 0.03)), ((-0.62, -1.67), (2.03, -0.82)),
                            ((-1.92, 0.98), (-1.53, -1.38))],
    "nav2/tb3_sandbox.yaml": [((-2.32, 0.28), (2.23, -0.62)), ((-1.78, 1.28), (-0.62, -1.78)),
                              ((-1.57, 1.08), (-1.22, -1.53))],
    "nav2/depot.yaml": [((29.68, 1.62), (0.82, 12.52)), ((29.48, 12.12), (13.28, 7.43)),
                        ((4.62, 4.38), (20.42, 13.73))],
}  # fmt: skip

#: Pairs on the drawn map ``tests/data/walls_to_border.png`` (4 x 3 m at 1 cm/px, walls from
#: every border): a zigzag round three walls, and a way past the walls' free ends.
PNG_PAIRS: list[tuple[Point, Point]] = [((3.5, 0.4), (0.5, 2.6)), ((1.3, 0.3), (3.7, 2.7))]


@dataclass(frozen=True)
class PairResult:
    """One plan of one start/goal pair: verdict, length in metres and the wall times."""

    start: Point
    goal: Point
    collision_free: bool
    length_m: float
    plan_ms: float
    check_ms: float


def request(
    map_path: str | PathLike[str], start: Point, goal: Point, *, edge: str = "obstacle"
) -> MapProblem:
    """The map's problem with ``start`` and ``goal`` (metres, the map's frame)."""
    loaded = load_map_problem(map_path, edge=edge)
    frame = loaded.frame
    problem = with_endpoints(loaded.problem, frame.to_pixels(start), frame.to_pixels(goal))
    return loaded._replace(problem=problem)


def plan_pairs(
    map_path: str | PathLike[str],
    pairs: Sequence[tuple[Point, Point]],
    config: _core.PlannerConfig,
    method: str = "h-pso",
    seed: int = 1,
) -> list[PairResult]:
    """Checks and plans each pair with ``config``. The check is :func:`check_request`'s in
    two parts: the start and goal (:func:`check_endpoints`), then, on the planning context
    built in between, the reachability verdict (:func:`check_way`), which the plan reuses.
    The plan's time includes its context (the evaluator, and the potential field, which the
    lazy context computes in the plan); the check's is the two parts'."""
    results = []
    for start, goal in pairs:
        loaded = request(map_path, start, goal)
        started = time.perf_counter()
        check_endpoints(loaded.problem, loaded.frame, unknown=loaded.unknown)
        check_ms = _ms_since(started)
        started = time.perf_counter()
        planning_context = context(loaded.problem, lazy_field=True)
        plan_ms = _ms_since(started)
        started = time.perf_counter()
        check_way(planning_context, loaded.frame)
        check_ms += _ms_since(started)
        started = time.perf_counter()
        result = plan(planning_context, config, method, seed)
        plan_ms += _ms_since(started)
        length_m = result.length * loaded.problem.map.resolution
        results.append(PairResult(start, goal, result.collision_free, length_m, plan_ms, check_ms))
    return results


def _ms_since(started: float) -> float:
    return (time.perf_counter() - started) * 1e3


def seed_success(
    map_path: str | PathLike[str],
    start: Point,
    goal: Point,
    config: _core.PlannerConfig,
    seeds: Sequence[int],
    *,
    method: str = "h-pso",
    edge: str = "obstacle",
) -> int:
    """How many of ``seeds`` plan a collision-free path for the pair (one context)."""
    loaded = request(map_path, start, goal, edge=edge)
    planning_context = context(loaded.problem)
    return sum(plan(planning_context, config, method, seed).collision_free for seed in seeds)


def refusal_ms(map_path: str | PathLike[str], start: Point, goal: Point) -> tuple[float, str]:
    """The wall time (ms) from reading the map to refusing the request, and the message;
    ValueError when the request is not refused."""
    started = time.perf_counter()
    try:
        loaded = request(map_path, start, goal)
        check_request(loaded.problem, loaded.frame, unknown=loaded.unknown)
    except (RequestError, NoWay) as error:
        return (time.perf_counter() - started) * 1e3, str(error)
    raise ValueError(f"the request {start} -> {goal} on {map_path} passes the checks")
