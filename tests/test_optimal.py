"""The exact shortest path with clearance (hpso_cpp._core.shortest_path and friends).

Analytic cases through the binding, then fields in metres: the optimum with the raster margin
must be collision free under the swarm's fitness, no collision-free H-PSO plan may beat the
optimum's lower bound, and on small fields the optimum must lie between the shortest paths
around inscribed and circumscribed polygonal versions of the grown obstacles (an independent
visibility graph built with shapely).
"""

from __future__ import annotations

import heapq
import json
import math
from importlib import resources

import numpy as np
import pytest

import hpso_cpp
from hpso_cpp import _core, fields

EXACT = 1e-7  # pixels: what the analytic cases must match


def box(x0: float, y0: float, x1: float, y1: float) -> np.ndarray:
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=np.float64)


FINISH_TOP = np.array([[0.0, 20.0], [199.0, 20.0]])


def spec_of(field: fields.Field) -> _core.FieldSpec:
    return _core.parse_field_spec(json.dumps(field.to_dict()))


def random_field(rng: np.random.Generator, rotated: bool, count: int = 8) -> fields.Field:
    """The default field's frame (3.5 x 4.5 m, start, finish, 0.4 m robot) with `count` random
    walls and blocks in metres centred between y = 0.9 and 3.9 m; axis-parallel unless
    `rotated`. The first one crosses the straight line up from the start."""
    width, height = 3.5, 4.5
    obstacles = []
    for k in range(count):
        # The first one straddles the straight line up from the start, forcing a detour.
        cx = rng.uniform(1.5, 2.0) if k == 0 else rng.uniform(0.3, width - 0.3)
        cy = rng.uniform(0.9, 3.9)
        if rng.uniform() < 0.5:  # a wall
            half_long, half_thin = rng.uniform(0.2, 0.8), rng.uniform(0.02, 0.05)
        else:  # a block
            half_long, half_thin = rng.uniform(0.05, 0.25), rng.uniform(0.05, 0.25)
        corners = np.array(
            [
                [-half_long, -half_thin],
                [half_long, -half_thin],
                [half_long, half_thin],
                [-half_long, half_thin],
            ]
        )
        if rotated:
            a = rng.uniform(0.0, math.pi)
            corners = corners @ np.array([[math.cos(a), math.sin(a)], [-math.sin(a), math.cos(a)]])
        elif k > 0 and rng.uniform() < 0.5:
            corners = corners[:, ::-1].copy()  # vertical
        polygon = np.clip(corners + [cx, cy], 0.0, [width, height])
        obstacles.append(fields.FieldObstacle("wall", polygon))
    return fields.Field(
        "random", width, height, (1.75, 4.4), ((0.0, 0.4), (3.5, 0.4)), 0.4, tuple(obstacles)
    )


# ---- analytic cases -------------------------------------------------------------------------


def test_no_obstacles_drop_and_endpoint() -> None:
    p = _core.shortest_path([], (50, 150), FINISH_TOP, 10.0, 200, 200)
    assert p.feasible
    assert p.length == pytest.approx(130.0, abs=EXACT)
    np.testing.assert_allclose(p.points, [[50, 150], [50, 20]], atol=1e-9)
    q = _core.shortest_path([], (50, 150), [[100, 20], [199, 20]], 10.0, 200, 200)
    assert q.length == pytest.approx(math.hypot(50, 130), abs=EXACT)
    np.testing.assert_allclose(q.points[-1], [100, 20], atol=1e-9)


def test_needle_tip_tangent_arc_drop_and_tangent_arc_tangent() -> None:
    needle = [np.array([[100, 100], [160, 96], [160, 104]], dtype=float)]
    r = 10.0
    p = _core.shortest_path(needle, (100, 180), FINISH_TOP, r, 200, 200)
    assert p.feasible
    assert p.length == pytest.approx(
        math.sqrt(80**2 - r**2) + r * math.asin(r / 80) + 80, abs=EXACT
    )
    np.testing.assert_allclose(p.points[-1], [90, 20], atol=1e-9)
    q = _core.shortest_path(needle, (100, 180), (100, 20), r, 200, 200)  # a point finish
    expected = 2 * math.sqrt(80**2 - r**2) + 2 * r * math.asin(r / 80)
    assert q.length == pytest.approx(expected, abs=EXACT)


def test_wall_above_start_wraps_one_corner() -> None:
    r = 10.0
    p = _core.shortest_path([box(80, 95, 120, 105)], (100, 180), [[0, 10], [199, 10]], r, 200, 200)
    # Tangent from the start to the circle at (80, 105), the arc to (70, 105), then straight up.
    w = np.array([100 - 80, 180 - 105], dtype=float)
    tangent_angle = math.atan2(w[1], w[0]) + math.acos(r / np.hypot(*w))
    expected = math.sqrt(w @ w - r * r) + r * (math.pi - tangent_angle) + 95.0
    assert p.length == pytest.approx(expected, abs=EXACT)
    assert abs(abs(p.points[-1, 0] - 100) - 30) < 1e-9  # x = 70 or, mirrored, 130


def test_gap_narrower_than_2r_is_closed() -> None:
    def walls(gap: float) -> list[np.ndarray]:
        return [box(-50, 95, 90, 105), box(90 + gap, 95, 250, 105)]

    finish = [[0, 10], [199, 10]]
    closed = _core.shortest_path(walls(19.9), (99.95, 180), finish, 10.0, 200, 200)
    assert not closed.feasible
    assert closed.length == math.inf
    assert closed.points.shape == (0, 2)
    opened = _core.shortest_path(walls(20.1), (100.05, 180), finish, 10.0, 200, 200)
    assert opened.feasible
    assert opened.length == pytest.approx(170.0, abs=EXACT)


def test_start_inside_grown_obstacle_is_infeasible() -> None:
    square = [box(90, 90, 110, 110)]
    assert not _core.shortest_path(square, (100, 115), FINISH_TOP, 10.0, 200, 200).feasible
    assert not _core.shortest_path(square, (100, 100), FINISH_TOP, 10.0, 200, 200).feasible
    assert _core.shortest_path(square, (100, 121), FINISH_TOP, 10.0, 200, 200).feasible


def test_bad_input_raises() -> None:
    with pytest.raises(ValueError, match="clearance"):
        _core.shortest_path([], (1, 1), FINISH_TOP, -1.0, 200, 200)
    with pytest.raises(ValueError, match="start"):
        _core.shortest_path([], (math.nan, 1), FINISH_TOP, 1.0, 200, 200)
    with pytest.raises(ValueError, match="at least 3 vertices"):
        _core.shortest_path([[[0, 0], [1, 1]]], (1, 1), FINISH_TOP, 1.0, 200, 200)
    with pytest.raises(ValueError, match=r"obstacles\[0\]"):
        _core.shortest_path([[[0, 0], [1, 1], [math.inf, 0]]], (1, 1), FINISH_TOP, 1.0, 200, 200)
    with pytest.raises(ValueError, match="shape"):
        _core.shortest_path([np.zeros((3, 3))], (1, 1), FINISH_TOP, 1.0, 200, 200)
    with pytest.raises(ValueError, match="finish"):
        _core.shortest_path([], (1, 1), np.zeros((3, 2)), 1.0, 200, 200)
    with pytest.raises(ValueError, match="max_chord_error"):
        _core.shortest_path([], (1, 1), FINISH_TOP, 1.0, 200, 200, max_chord_error=0.0)
    with pytest.raises(ValueError, match=r"obstacles\[0\] must have shape"):
        _core.shortest_path(box(0, 0, 1, 1), (1, 1), FINISH_TOP, 1.0, 200, 200)  # not a list
    with pytest.raises(TypeError):
        _core.shortest_path("abc", (1, 1), FINISH_TOP, 1.0, 200, 200)
    with pytest.raises(TypeError):
        _core.shortest_path([], (1, 1), FINISH_TOP, 1.0, 200.5, 200)
    spec = spec_of(fields.default_field())
    with pytest.raises(ValueError, match="clearance"):
        _core.field_shortest_path(spec, 0.01, margin_px=-25.0)
    with pytest.raises(ValueError, match="resolution"):
        _core.field_shortest_path(spec, 0.0)
    infeasible = _core.shortest_path([], (1, 1), [[0, -5], [199, -5]], 1.0, 200, 200)
    assert not infeasible.feasible  # the finish lies off the map
    with pytest.raises(ValueError, match="feasible"):
        _core.optimality_ratio(100.0, infeasible)
    with pytest.raises(ValueError, match="path_length"):
        _core.optimality_ratio(-1.0, _core.shortest_path([], (1, 100), FINISH_TOP, 1.0, 200, 200))


def test_optimality_ratio_and_determinism() -> None:
    spec = spec_of(fields.default_field())
    a = _core.field_shortest_path(spec, 0.01)
    again = _core.field_shortest_path(spec, 0.01)
    shipped = resources.files("hpso_cpp") / "data" / "default_field.json"
    with resources.as_file(shipped) as path:
        assert _core.field_shortest_path(_core.load_field_spec(path), 0.01).length == a.length
    assert a.length == again.length
    np.testing.assert_array_equal(a.points, again.points)
    assert _core.optimality_ratio(a.length, a) == 1.0
    assert _core.optimality_ratio(1.5 * a.length, a) == pytest.approx(1.5)
    # The field's own pixel frame: start and finish of field_problem, clearance w / 2.
    problem = _core.field_problem(spec, 0.01)
    np.testing.assert_allclose(a.points[0], problem.start.a)
    assert a.clearance == pytest.approx(problem.safety_width / 2)
    end = a.points[-1]
    assert end[1] == pytest.approx(problem.finish.a[1])
    assert a.graph_nodes < 2000


# ---- fields: the raster fitness and the swarm -----------------------------------------------


FIELDS = [("default", fields.default_field())] + [
    (
        f"{'rotated' if k % 2 else 'axis'}-{k}",
        random_field(np.random.default_rng(100 + k), k % 2 == 1),
    )
    for k in range(20)
]


@pytest.mark.parametrize(("name", "field"), FIELDS, ids=[n for n, _ in FIELDS])
def test_optimum_with_margin_is_collision_free_under_the_fitness(
    name: str, field: fields.Field
) -> None:
    # Axis-parallel polygons grow by <= 0.71 px on the raster, any by <= 1.21 px; the chords
    # cut arcs by <= 0.05 px (optimal.hpp). So 1.0 px suffices for the axis-parallel fields
    # and RASTER_SAFE_MARGIN (1.3 px) for the others (the default field's slanted walls grow
    # by 1.08 px, beyond 1.0).
    spec = spec_of(field)
    problem = _core.field_problem(spec, 0.01)
    margin = 1.0 if name.startswith("axis") else _core.RASTER_SAFE_MARGIN
    optimum = _core.field_shortest_path(spec, 0.01, margin)
    exact = _core.field_shortest_path(spec, 0.01)
    if not optimum.feasible:
        assert name != "default"
        return
    assert exact.feasible and exact.length <= optimum.length
    result = hpso_cpp.path_fitness(problem, optimum.points)
    assert result.collision_free, (name, result)
    assert result.length == pytest.approx(optimum.length, rel=1e-3)
    assert result.length <= optimum.length + 1e-9  # chords never longer than arcs


SWARM_FIELDS = FIELDS[:7]


@pytest.mark.parametrize(("name", "field"), SWARM_FIELDS, ids=[n for n, _ in SWARM_FIELDS])
def test_no_collision_free_hpso_plan_is_shorter_than_the_optimum(
    name: str, field: fields.Field
) -> None:
    # A path free under the fitness keeps > r - 1.6 px from the polygons (RASTER_COVER_BOUND,
    # optimal.hpp), so L* at margin -1.6 px bounds its length from below, with no tolerance.
    spec = spec_of(field)
    problem = _core.field_problem(spec, 0.01)
    bound = _core.field_shortest_path(spec, 0.01, -_core.RASTER_COVER_BOUND)
    exact = _core.field_shortest_path(spec, 0.01)
    assert bound.feasible or not exact.feasible
    if bound.feasible and exact.feasible:
        assert bound.length <= exact.length
        assert bound.length >= 0.98 * exact.length
    context = hpso_cpp.PlanningContext(problem)
    config = hpso_cpp.PlannerConfig(iterations=150)
    for seed in (1, 2):
        plan = hpso_cpp.plan(context, config, "h-pso", seed)
        if not plan.collision_free:
            continue
        assert bound.feasible, name  # a free plan exists, so a path with r - 1.6 px does
        assert plan.length >= bound.length - 1e-9, (name, seed, plan.length, bound.length)
        assert _core.optimality_ratio(plan.length, bound) >= 1.0


# ---- an independent check: visibility graphs around polygonal grown obstacles ---------------


def polygonal_bound(
    polygons: list[np.ndarray],
    start: np.ndarray,
    finish: np.ndarray,
    r: float,
    width: int,
    height: int,
    outer: bool,
    quad_segs: int = 4,
) -> float:
    """Shortest path length from `start` to the `finish` segment around the obstacles grown by
    shapely's polygonal buffer, inside the map rectangle. With outer=False the buffer (vertices
    on the circles) lies inside the true grown obstacles, so the result is <= L*; with
    outer=True the radius is raised so that its chords clear the circles and the result is
    >= L*. inf when no path exists."""
    shapely = pytest.importorskip("shapely")
    from shapely.geometry import LineString, Point, Polygon

    radius = r / math.cos(math.pi / (4 * quad_segs)) if outer else r
    grown = shapely.union_all([Polygon(p).buffer(radius, quad_segs=quad_segs) for p in polygons])
    free = shapely.box(0.0, 0.0, width - 1.0, height - 1.0).difference(grown)
    shapely.prepare(free)
    if not free.covers(Point(start)):
        return math.inf
    target_line = LineString(finish)
    reachable = free.intersection(target_line)
    nodes = [tuple(start)] + [tuple(p) for p in np.unique(shapely.get_coordinates(free), axis=0)]
    targets = {tuple(p) for p in shapely.get_coordinates(reachable)}  # the free stretches' ends
    a, b = np.asarray(finish[0], float), np.asarray(finish[1], float)
    d = b - a
    feet = []
    for p in nodes:
        t = float(np.dot(np.asarray(p) - a, d) / np.dot(d, d))
        if 0.0 <= t <= 1.0:
            feet.append(tuple(a + t * d))
    targets.update(f for f in feet if reachable.distance(Point(f)) < 1e-9)
    points = nodes + sorted(targets - set(nodes))
    is_target = [p in targets for p in points]
    coords = np.array(points)
    n = len(points)
    i, j = np.triu_indices(n, 1)
    segments = shapely.linestrings(np.stack([coords[i], coords[j]], axis=1))
    visible = shapely.covers(free, segments)
    graph: list[list[tuple[int, float]]] = [[] for _ in range(n)]
    for u, v in zip(i[visible], j[visible]):
        w = float(np.hypot(*(coords[u] - coords[v])))
        graph[u].append((v, w))
        graph[v].append((u, w))
    best = [math.inf] * n
    best[0] = 0.0
    queue = [(0.0, 0)]
    while queue:
        dist, u = heapq.heappop(queue)
        if dist > best[u]:
            continue
        if is_target[u]:
            return dist
        for v, w in graph[u]:
            if dist + w < best[v]:
                best[v] = dist + w
                heapq.heappush(queue, (dist + w, v))
    return math.inf


@pytest.mark.parametrize("seed", range(6))
def test_optimum_lies_between_polygonal_bounds(seed: int) -> None:
    pytest.importorskip("shapely")
    rng = np.random.default_rng(500 + seed)
    width, height = 160, 200
    start = np.array([rng.uniform(30, width - 30), height - 5.0])
    # A wall across the straight line up from the start, then random boxes or rotated walls.
    half = rng.uniform(20, 50)
    polygons = [box(start[0] - half, 120, start[0] + half * rng.uniform(0.5, 1.5), 126)]
    for _ in range(4):
        x, y = rng.uniform(0, width), rng.uniform(30, 150)
        if seed % 2:
            a, half = rng.uniform(0, math.pi), rng.uniform(10, 40)
            axis, across = (
                np.array([math.cos(a), math.sin(a)]),
                np.array([-math.sin(a), math.cos(a)]),
            )
            polygons.append(
                np.array(
                    [
                        [x, y] + s * half * axis + t * 3 * across
                        for s, t in ((-1, -1), (1, -1), (1, 1), (-1, 1))
                    ]
                )
            )
        else:
            polygons.append(box(x, y, x + rng.uniform(5, 40), y + rng.uniform(5, 40)))
    if seed >= 4:  # a triangle and a concave L
        polygons.append(np.array([[30.0, 100.0], [60.0, 80.0], [55.0, 120.0]]))
        polygons.append(
            np.array([[90, 60], [130, 60], [130, 70], [100, 70], [100, 90], [90, 90.0]])
        )
    finish = (
        np.array([[0.0, 10.0], [width - 1.0, 10.0]])
        if seed != 3
        else np.array([[40.0, 10.0], [70.0, 25.0]])
    )
    r = float(rng.uniform(5, 12))
    optimum = _core.shortest_path(polygons, start, finish, r, width, height)
    lower = polygonal_bound(polygons, start, finish, r, width, height, outer=False)
    upper = polygonal_bound(polygons, start, finish, r, width, height, outer=True)
    if not optimum.feasible:
        assert upper == math.inf
        return
    assert lower - 1e-6 <= optimum.length <= upper + 1e-6, (lower, optimum.length, upper)
    assert upper - lower < 1.0  # pixels: the bounds are tight enough to mean much


def test_map_shortest_path_on_a_generated_field_lies_between_the_polygon_bounds() -> None:
    from hpso_cpp import generator, problems

    for seed, preset in ((3, "adult"), (4, "kid")):
        field = generator.random_field(seed, preset=preset)
        spec = _core.parse_field_spec(json.dumps(field.to_dict()))
        problem = problems.problem_from_field(field, 0.01)
        on_map = _core.map_shortest_path(problem)
        assert on_map.feasible
        assert problems.path_fitness(problem, np.asarray(on_map.points)).collision_free
        low = _core.field_shortest_path(spec, 0.01, -_core.RASTER_COVER_BOUND).length
        safe = _core.field_shortest_path(spec, 0.01, _core.RASTER_SAFE_MARGIN).length
        assert low - 1e-6 <= on_map.length <= safe + 1.0


def test_map_shortest_path_rejects_bad_input() -> None:
    bitmap = np.zeros((60, 60), np.uint8)
    problem = _core.Problem.with_default_segments(_core.ObstacleMap(bitmap), 10.0)
    with pytest.raises(ValueError, match="point start"):
        _core.map_shortest_path(problem)  # the default start is the bottom edge
    with pytest.raises(TypeError):
        _core.map_shortest_path("problem")  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        _core.map_shortest_path(problem, float("nan"))


def _wall_with_gap_problem(width: float) -> _core.Problem:
    """100 x 100 px, a 1 px wall across row 30 whose obstacle pixel centres leave a 20 px gap
    (x = 40 to x = 60); start (50, 99), finish the top row."""
    bitmap = np.zeros((100, 100), np.uint8)
    bitmap[30, :41] = 1
    bitmap[30, 60:] = 1
    return hpso_cpp.make_problem(
        bitmap, start=(50, 99), finish=((0, 0), (99, 0)), safety_width=width, edge="free"
    )


@pytest.mark.parametrize(("width", "feasible"), [(19.0, True), (20.0, True), (20.5, False)])
def test_map_shortest_path_passes_a_gap_exactly_as_wide_as_the_robot(
    width: float, feasible: bool
) -> None:
    # The free-pixel check that answers closed maps at once must not close a gap the exact
    # graph passes, down to a path grazing both sides.
    result = _core.map_shortest_path(_wall_with_gap_problem(width), 0.0)
    assert result.feasible == feasible
    if feasible:
        assert result.length == pytest.approx(99.0, abs=1e-6)


def test_map_shortest_path_answers_a_closed_noise_map_at_once() -> None:
    # 10 % random noise, w = 40 px: no way through. The tangent graph of its 7 000 outlines
    # would take minutes; the free pixels settle it.
    rng = np.random.default_rng(10)
    bitmap = (rng.random((300, 300)) < 0.10).astype(np.uint8)
    problem = hpso_cpp.make_problem(
        bitmap, start=(150, 299), finish=((0, 0), (299, 0)), safety_width=40, edge="free"
    )
    result = _core.map_shortest_path(problem)
    assert not result.feasible and result.points.shape == (0, 2)
    assert result.clearance == pytest.approx(20.1)


def test_map_shortest_path_refuses_outlines_beyond_its_limit() -> None:
    rng = np.random.default_rng(3)
    bitmap = (rng.random((40, 40)) < 0.03).astype(np.uint8)
    problem = hpso_cpp.make_problem(
        bitmap, start=(20, 39), finish=((0, 0), (39, 0)), safety_width=1, edge="free"
    )
    with pytest.raises(ValueError, match=r"max_outline_vertices = 10\b.*raise"):
        _core.map_shortest_path(problem, max_outline_vertices=10)
    outlines = r"40 x 40 px map has \d+ obstacle outlines.*max_outlines = 5\b"
    with pytest.raises(ValueError, match=outlines):
        _core.map_shortest_path(problem, max_outlines=5)
    assert _core.map_shortest_path(problem).feasible  # the default limit is far above
    assert _core.map_shortest_path(problem, max_outlines=0, max_outline_vertices=0).feasible
    for limit in ("max_outlines", "max_outline_vertices"):
        with pytest.raises(ValueError, match=limit):
            _core.map_shortest_path(problem, **{limit: -1})
