"""The core's reachability check (``check_reachability``, ``PlanningContext.reachability``)
and the planners' no-way outcome (``PlanStatus.NO_WAY``).

The check claims a proof: a verdict other than JOINED means that no collision-free path
exists. The tests hold it to that on random maps, on maps whose only way is a gap just wider
than the robot, with finish lines and point goals and both rules for the map's edge: every
collision-free path a brute-force search finds (or the straight line through the gap, when
the fitness calls it free) must come with JOINED. A reference of the same criterion in numpy
(exact distances, no distance map) bounds the check from the other side.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import cv2
import numpy as np
import numpy.typing as npt
import pytest

import hpso_cpp as h
from hpso_cpp import planning

Bitmap = npt.NDArray[np.uint8]
Points = npt.NDArray[np.float64]

#: A lattice edge of the brute-force search is at most sqrt(1/2) / 2 px from one of its ends.
_EDGE_REACH = math.sqrt(0.5) / 2.0 + 1e-9


@dataclass
class Case:
    bitmap: Bitmap
    edge: str
    safety_width: float
    start: tuple[float, float]
    finish: tuple[tuple[float, float], tuple[float, float]]
    #: A path expected to be the way, when the map was built around one (tight gaps).
    through: Points | None = None

    def problem(self) -> h.Problem:
        return h.make_problem(
            self.bitmap,
            start=self.start,
            finish=self.finish,
            safety_width=self.safety_width,
            edge=self.edge,
        )


def _obstacle_centres(bitmap: Bitmap, edge: str) -> Points:
    """Obstacle pixel centres (x, y), with the ring just beyond the edge when it is one."""
    rows, cols = np.nonzero(bitmap)
    centres = [np.column_stack([cols, rows]).astype(np.float64)]
    if edge == "obstacle":
        height, width = bitmap.shape
        xs, ys = np.arange(-1, width + 1, dtype=np.float64), np.arange(height, dtype=np.float64)
        centres += [
            np.column_stack([xs, np.full_like(xs, -1.0)]),
            np.column_stack([xs, np.full_like(xs, float(height))]),
            np.column_stack([np.full_like(ys, -1.0), ys]),
            np.column_stack([np.full_like(ys, float(width)), ys]),
        ]
    return np.concatenate(centres)


def _clearance(points: Points, centres: Points) -> npt.NDArray[np.float64]:
    """Exact distance of each point to the nearest centre (+inf without centres)."""
    out = np.full(len(points), np.inf)
    if len(centres) == 0:
        return out
    for k in range(0, len(points), 512):
        chunk = points[k : k + 512]
        d2 = ((chunk[:, None, :] - centres[None, :, :]) ** 2).sum(axis=2)
        out[k : k + 512] = np.sqrt(d2.min(axis=1))
    return out


def _near_segment(
    a: Points, b: Points, points: Points, reach: float = math.sqrt(0.5)
) -> npt.NDArray[np.bool_]:
    """Which points lie within ``reach`` px of the segment a-b (default: a cell's half
    diagonal)."""
    d = b - a
    length2 = float(d @ d)
    t = np.zeros(len(points)) if length2 == 0 else np.clip((points - a) @ d / length2, 0.0, 1.0)
    gap = points - (a + t[:, None] * d)
    result: npt.NDArray[np.bool_] = np.hypot(gap[:, 0], gap[:, 1]) <= reach
    return result


def reference_joined(case: Case) -> bool:
    """The criterion of reachability.hpp with exact distances: cells whose centre keeps more
    than w / 2 - sqrt(1/2) from every obstacle, 8-connected, near both ends."""
    height, width = case.bitmap.shape
    ys, xs = np.mgrid[0:height, 0:width]
    cells = np.column_stack([xs.ravel(), ys.ravel()]).astype(np.float64)
    clear = _clearance(cells, _obstacle_centres(case.bitmap, case.edge))
    passable = (clear > 0.5 * case.safety_width - math.sqrt(0.5)).reshape(height, width)
    _, labels = cv2.connectedComponents(passable.astype(np.uint8), connectivity=8)
    flat = labels.ravel()
    start = np.asarray(case.start, dtype=np.float64)
    at_start = set(flat[_near_segment(start, start, cells)]) - {0}
    a, b = (np.asarray(p, dtype=np.float64) for p in case.finish)
    return bool(at_start & (set(flat[_near_segment(a, b, cells)]) - {0}))


def brute_force_path(case: Case) -> Points | None:
    """A collision-free path found on the lattice of half-pixel points: breadth first over
    8-neighbours that keep more than w / 2 + sqrt(1/2) / 2 from every obstacle centre (so that
    every point of an edge keeps more than w / 2), from the start to a lattice point of the
    finish. None when that search finds none (which proves nothing)."""
    height, width = case.bitmap.shape
    ys, xs = np.mgrid[0 : 2 * height - 1, 0 : 2 * width - 1]
    nodes = np.column_stack([xs.ravel(), ys.ravel()]).astype(np.float64) / 2.0
    clear = _clearance(nodes, _obstacle_centres(case.bitmap, case.edge))
    safe = (clear > 0.5 * case.safety_width + _EDGE_REACH).reshape(ys.shape)
    sx, sy = (int(round(2 * v)) for v in case.start)
    if not safe[sy, sx]:
        return None
    a, b = (np.asarray(p, dtype=np.float64) for p in case.finish)
    goal = _near_segment(a, b, nodes, 1e-9).reshape(ys.shape)  # on the segment itself
    parent = {(sy, sx): (sy, sx)}
    queue = deque([(sy, sx)])
    while queue:
        y, x = queue.popleft()
        if goal[y, x]:
            path = [(x, y)]
            while parent[(y, x)] != (y, x):
                y, x = parent[(y, x)]
                path.append((x, y))
            return np.asarray(path[::-1], dtype=np.float64) / 2.0
        for dy in (-1, 0, 1):
            for dx in (-1, 0, 1):
                ny, nx = y + dy, x + dx
                if 0 <= ny < safe.shape[0] and 0 <= nx < safe.shape[1] and safe[ny, nx]:
                    if (ny, nx) not in parent:
                        parent[(ny, nx)] = (y, x)
                        queue.append((ny, nx))
    return None


def _ends(
    rng: np.random.Generator, height: int, width: int, inset: float, line: bool
) -> tuple[tuple[float, float], tuple[tuple[float, float], tuple[float, float]]]:
    """A start on the lowest usable row, a finish on the highest, on the half-pixel lattice."""
    bottom, top = height - 1.0 - inset, inset
    start = (float(rng.integers(0, 2 * width - 1)) / 2.0, bottom)
    if line:
        x0 = float(rng.integers(0, width // 2))
        return start, ((x0, top), (float(rng.integers(width // 2, width)), top))
    goal = (float(rng.integers(0, 2 * width - 1)) / 2.0, top)
    return start, (goal, goal)


def random_case(rng: np.random.Generator) -> Case:
    """Noise and blocks on 24-40 px maps, w from 2 to 10 px, either edge, line or point."""
    height, width = (int(v) for v in rng.integers(24, 41, 2))
    bitmap = (rng.random((height, width)) < rng.uniform(0.0, 0.04)).astype(np.uint8)
    for _ in range(int(rng.integers(0, 6))):
        x, y = int(rng.integers(0, width)), int(rng.integers(3, height - 3))
        bitmap[y : y + int(rng.integers(1, 5)), x : x + int(rng.integers(2, 16))] = 1
    edge = "obstacle" if rng.random() < 0.5 else "free"
    w = float(rng.uniform(2.0, 10.0))
    inset = math.ceil(0.5 * w + 1.0) if edge == "obstacle" else 0.0
    bitmap[: int(inset) + 1, :] = 0
    bitmap[height - int(inset) - 1 :, :] = 0
    start, finish = _ends(rng, height, width, inset, bool(rng.random() < 0.5))
    return Case(bitmap, edge, w, start, finish)


def gap_case(rng: np.random.Generator) -> Case:
    """A wall across the map whose one gap is just wider than the robot: its two sides' pixel
    centres lie floor(w) + 1 px apart, w / 2 plus up to half a pixel on each side of the
    middle. The wall is a row or a column (the map transposed), the straight line through the
    gap's middle the expected way."""
    w = float(rng.uniform(2.0, 9.0))
    side = int(rng.integers(30, 41))  # room for the gap and w on both sides
    edge = "obstacle" if rng.random() < 0.5 else "free"
    bitmap = np.zeros((side, side), dtype=np.uint8)
    row, gap = side // 2 + int(rng.integers(-2, 3)), int(math.floor(w))
    x0 = int(rng.integers(int(w) + 2, side - gap - int(w) - 2))
    thickness = int(rng.integers(1, 4))
    bitmap[row : row + thickness, :] = 1
    bitmap[row : row + thickness, x0 : x0 + gap] = 0
    middle = x0 + (gap - 1) / 2.0
    inset = math.ceil(0.5 * w + 1.0) if edge == "obstacle" else 0.0
    top, bottom = inset, side - 1.0 - inset
    line = bool(rng.random() < 0.5)
    finish = ((0.0, top), (side - 1.0, top)) if line else ((middle, top), (middle, top))
    through = np.array([[middle, bottom], [middle, top]])
    case = Case(bitmap, edge, w, (middle, bottom), finish, through)
    if rng.random() < 0.5:  # the same map turned: a wall down a column
        swap = np.array([1, 0])
        case = Case(
            np.ascontiguousarray(bitmap.T),
            edge,
            w,
            (bottom, middle),
            ((top, finish[0][0]), (top, finish[1][0])),
            through[:, swap],
        )
    return case


def _verdict(case: Case) -> h.Reach:
    problem = case.problem()
    reach = h.check_reachability(problem)
    assert planning.context(problem, lazy_field=True).reachability == reach
    return reach


def test_the_check_never_denies_a_path_the_brute_force_finds() -> None:
    rng = np.random.default_rng(16)
    found = denied = agreed = 0
    for k in range(100):
        case = random_case(rng) if k % 2 else gap_case(rng)
        reach = _verdict(case)
        joined = reach == h.Reach.JOINED
        path = brute_force_path(case)
        if path is not None:
            # The brute force's path is free under the fitness too: it is a real witness.
            assert h.path_fitness(case.problem(), path).collision_free, k
            assert joined, (k, case)
            found += 1
        if case.through is not None and h.path_fitness(case.problem(), case.through).collision_free:
            assert joined, (k, case)
        reference = reference_joined(case)
        assert joined or not reference, (k, case)  # the check errs only towards joined
        agreed += joined == reference
        denied += not joined
    # Both verdicts occurred, many ways were witnessed, and the reference agrees almost always.
    assert found >= 30 and denied >= 15 and agreed >= 95, (found, denied, agreed)


def labelled_verdict(problem: h.Problem) -> h.Reach:
    """The check's verdict recomputed from its own definition: the passable cells of the
    float32 distance map (at least w / 2 - sqrt(1/2) - 1e-3 (1 + w / 2)), those within
    sqrt(1/2) px of each end, and OpenCV's labels of their 8-connected components."""
    r = 0.5 * problem.safety_width
    threshold = np.float32(r - math.sqrt(0.5) - 1e-3 * (1.0 + r))
    distance = np.asarray(problem.map.distance)
    passable = distance >= threshold
    height, width = passable.shape
    ys, xs = np.mgrid[0:height, 0:width]
    cells = np.column_stack([xs.ravel(), ys.ravel()]).astype(np.float64)
    reach = math.sqrt(0.5) + 1e-6
    start = np.asarray(problem.start.a), np.asarray(problem.start.b)
    finish = np.asarray(problem.finish.a), np.asarray(problem.finish.b)
    at_start = _near_segment(*start, cells, reach) & passable.ravel()
    at_finish = _near_segment(*finish, cells, reach) & passable.ravel()
    if not at_start.any():
        return h.Reach.START_BLOCKED
    if not at_finish.any():
        return h.Reach.FINISH_BLOCKED
    _, labels = cv2.connectedComponents(passable.astype(np.uint8), connectivity=8)
    flat = labels.ravel()
    joined = set(flat[at_start]) & set(flat[at_finish])
    return h.Reach.JOINED if joined else h.Reach.APART


def maze_case(rng: np.random.Generator) -> Case:
    """Noise up to 30 % dense and combs of walls from alternate sides on 20-60 px maps,
    robots 1-5 px wide, ends anywhere: many components, some winding far before they meet."""
    height, width = (int(v) for v in rng.integers(20, 61, 2))
    bitmap = (rng.random((height, width)) < rng.uniform(0.0, 0.3)).astype(np.uint8)
    if rng.random() < 0.5:  # a comb: teeth from alternate sides
        for k, x in enumerate(range(2, width - 2, int(rng.integers(3, 7)))):
            if k % 2:
                bitmap[: height - 3, x] = 1
            else:
                bitmap[3:, x] = 1
    edge = "obstacle" if rng.random() < 0.5 else "free"
    w = float(rng.uniform(1.0, 5.0))

    def point() -> tuple[float, float]:
        return float(rng.uniform(0, width - 1)), float(rng.uniform(0, height - 1))

    start, a = point(), point()
    b = a if rng.random() < 0.3 else point()
    return Case(bitmap, edge, w, start, (a, b))


def test_the_verdict_is_that_of_labelling_the_passable_cells() -> None:
    rng = np.random.default_rng(23)
    verdicts: dict[h.Reach, int] = {}
    for k in range(300):
        case = (maze_case, random_case, gap_case)[k % 3](rng)
        problem = case.problem()
        reach = h.check_reachability(problem)
        assert reach == labelled_verdict(problem), (k, case)
        verdicts[reach] = verdicts.get(reach, 0) + 1
    assert min(verdicts.get(v, 0) for v in h.Reach.__members__.values()) >= 10, verdicts


def test_the_tight_gaps_are_open_and_a_robot_2_5_px_wider_is_refused() -> None:
    rng = np.random.default_rng(7)
    for k in range(24):
        case = gap_case(rng)
        assert case.through is not None
        problem = case.problem()
        assert h.path_fitness(problem, case.through).collision_free, k
        assert _verdict(case) == h.Reach.JOINED, k
        # The gap's sides lie at most w + 1 px apart, so no cell in it keeps w / 2 + 1 / 2 px:
        # the check refuses a robot wider by 1 px plus its cell diagonal of slack.
        wider = Case(case.bitmap, case.edge, case.safety_width + 2.5, case.start, case.finish)
        assert _verdict(wider) != h.Reach.JOINED, k
        assert brute_force_path(wider) is None


def closed_problem(edge: str = "free") -> h.Problem:
    bitmap = np.zeros((120, 100), dtype=np.uint8)
    bitmap[58:62, :] = 1
    return h.make_problem(
        bitmap,
        start=(50.0, 110.0),
        finish=((0.0, 10.0), (99.0, 10.0)),
        safety_width=8.0,
        edge=edge,
    )


@pytest.mark.parametrize("method", [m.label for m in h._core.all_methods()])
@pytest.mark.parametrize("headline", [False, True])
def test_every_planner_answers_a_closed_map_with_no_way(method: str, headline: bool) -> None:
    from hpso_cpp.navigation import default_planner_config

    config = default_planner_config() if headline else h.PlannerConfig(iterations=50)
    context = planning.context(closed_problem(), lazy_field=True)
    result = planning.plan(context, config, method, seed=4)
    assert result.status == h.PlanStatus.NO_WAY
    assert result.status.label == "no_way"
    assert result.reach == h.Reach.APART
    assert result.iterations == result.restarts == 0 and result.evaluations == 1
    assert not result.collision_free
    assert result.fitness == h.path_fitness(context.problem, result.path).fitness
    assert result.path.shape == (config.vertices, 2)
    assert 0.0 <= result.reachability_ms <= result.wall_ms
    assert "reach='apart'" in repr(result)
    assert not context.field_computed  # answered before any field was computed


def test_plan_batch_and_the_optimum_answer_a_closed_map_without_searching() -> None:
    closed = closed_problem("obstacle")
    batch = planning.plan_batch([closed, h.default_problem()], [1, 2], h.PlannerConfig(), threads=2)
    assert batch[0].status == h.PlanStatus.NO_WAY and batch[0].reach == h.Reach.APART
    assert batch[1].status != h.PlanStatus.NO_WAY and batch[1].reach == h.Reach.JOINED
    assert not h._core.map_shortest_path(closed).feasible
    # With the check off the swarm searches its whole budget, as the paper's planner does.
    config = h.PlannerConfig(iterations=20, max_restarts=1, check_reachability=False)
    searched = planning.plan(closed, config, "h-pso", seed=1)
    assert searched.status == h.PlanStatus.NOT_FOUND and searched.reach is None
    assert searched.iterations == 40


def test_blocked_ends_are_named() -> None:
    bitmap = np.zeros((60, 60), dtype=np.uint8)
    bitmap[20:40, 20:40] = 1
    inside = h.make_problem(
        bitmap, start=(30.0, 30.0), finish=(30.0, 0.0), safety_width=8.0, edge="free"
    )
    assert h.check_reachability(inside) == h.Reach.START_BLOCKED
    goal_inside = h.make_problem(
        bitmap, start=(30.0, 59.0), finish=(30.0, 30.0), safety_width=8.0, edge="free"
    )
    assert h.check_reachability(goal_inside) == h.Reach.FINISH_BLOCKED
    assert h.Reach.APART.label == "apart"


def test_check_request_on_a_context_reads_its_verdict() -> None:
    from hpso_cpp.reachability import NoWay, check_request

    closed = closed_problem()
    with pytest.raises(NoWay) as on_problem:
        check_request(closed)
    context = planning.context(closed, lazy_field=True)
    with pytest.raises(NoWay) as on_context:
        check_request(context)
    assert str(on_context.value) == str(on_problem.value)
    assert context.reachability == h.Reach.APART
    open_context = planning.context(h.default_problem(), lazy_field=True)
    check_request(open_context)  # passes; the plans read the same verdict
    result = planning.plan(open_context, h.PlannerConfig(iterations=5, max_restarts=0), seed=1)
    assert result.reach == h.Reach.JOINED
    with pytest.raises(TypeError, match="problem must be a Problem or a PlanningContext"):
        check_request(closed.map)  # type: ignore[arg-type]


def test_check_request_is_the_ends_then_the_way() -> None:
    """check_endpoints needs no verdict nor context; check_way reads the verdict, the
    context's when given one."""
    from hpso_cpp.reachability import NoWay, RequestError, check_endpoints, check_way

    closed = closed_problem()
    check_endpoints(closed)  # the ends are clear; the way is closed
    with pytest.raises(NoWay) as whole:
        check_request_of(closed)
    for problem_or_context in (closed, planning.context(closed, lazy_field=True)):
        with pytest.raises(NoWay) as way:
            check_way(problem_or_context)
        assert str(way.value) == str(whole.value)
    on_wall = h.make_problem(closed.map, start=(50.0, 60.0), finish=closed.finish, safety_width=8.0)
    with pytest.raises(RequestError, match="start .* lies on an obstacle"):
        check_endpoints(on_wall)
    blocked = h.make_problem(
        closed.map, start=(50.0, 110.0), finish=((0.0, 60.0), (99.0, 60.0)), safety_width=8.0
    )
    check_endpoints(blocked)  # a finish segment is the verdict's
    with pytest.raises(RequestError, match="no point of the finish"):
        check_way(blocked)
    check_way(h.default_problem())
    for check in (check_endpoints, check_way):
        with pytest.raises(TypeError, match="problem must be a Problem or a PlanningContext"):
            check(closed.map)  # type: ignore[operator]
    with pytest.raises(RequestError, match="start .* lies on an obstacle"):
        check_endpoints(planning.context(on_wall, lazy_field=True))  # the context's problem


def check_request_of(problem: h.Problem) -> None:
    from hpso_cpp.reachability import check_request

    check_request(problem)


def test_plan_pairs_computes_each_pairs_verdict_once(monkeypatch: pytest.MonkeyPatch) -> None:
    """The pair's check reads the planning context's verdict, which its plan reuses: nothing
    computes the verdict on the bare problem."""
    from pathlib import Path

    from hpso_cpp.experiments import world_maps

    calls = []
    check = h._core.check_reachability

    def counted(problem: h.Problem) -> h.Reach:
        calls.append(problem)
        return check(problem)

    monkeypatch.setattr(h._core, "check_reachability", counted)
    png = Path(__file__).resolve().parent / "data" / "walls_to_border.png"
    config = h.PlannerConfig(iterations=5, max_restarts=0)
    results = world_maps.plan_pairs(png, world_maps.PNG_PAIRS, config)
    assert [(r.start, r.goal) for r in results] == world_maps.PNG_PAIRS
    assert all(r.check_ms > 0.0 and r.plan_ms > 0.0 for r in results)
    assert calls == []
