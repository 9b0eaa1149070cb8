"""How a fresh swarm is drawn (PlannerConfig.start_off_obstacles, ordered_restarts,
free_space_restarts) and how its box's walls act on a particle (reflect_at_box), and the
paper's H-PSO on the drawn PNG (BENCHMARKS.md, "Fresh swarms off the obstacles, ordered
restarts, box walls that reflect" and "Restarts on the free space's route")."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import numpy.typing as npt
import pytest

import hpso_cpp as h
from hpso_cpp import generator, planning
from hpso_cpp.cli import main
from hpso_cpp.experiments import world_maps
from hpso_cpp.problems import problem_from_field

PNG = Path(__file__).resolve().parent / "data" / "walls_to_border.png"


def _swarm(
    problem: h.Problem, config: h.PlannerConfig, iteration: int, seed: int, attempt: int = 0
) -> npt.NDArray[np.float64]:
    """The paths (M, N, 2) at ``iteration`` of ``attempt`` (0: the first swarm); a later
    attempt runs only when the earlier ones found no collision-free path."""
    config.snapshot_iterations = [iteration]
    config.max_restarts = attempt
    result = planning.plan(planning.context(problem), config, "h-pso", seed)
    return np.asarray(result.snapshots[attempt]["paths"], dtype=np.float64)


def _clear(problem: h.Problem, paths: npt.NDArray[np.float64]) -> bool:
    """Whether every turning point lies more than w/2 from every obstacle pixel."""
    distance = np.asarray(problem.map.distance)
    inner = np.rint(paths[:, 1:-1].reshape(-1, 2)).astype(int)
    return bool(np.all(distance[inner[:, 1], inner[:, 0]] > problem.safety_width / 2))


def _in_order(paths: npt.NDArray[np.float64]) -> bool:
    """Whether every path's turning points progress along its start-to-end line."""
    for path in paths:
        progress = (path[1:-1] - path[0]) @ (path[-1] - path[0])
        if np.any(np.diff(progress) < 0):
            return False
    return True


def _walled_in() -> h.Problem:
    """The default field with a wall across it in front of the finish line: no free path."""
    problem = h.default_problem()
    bitmap = np.asarray(problem.map.bitmap).copy()
    bitmap[60:66, :] = 1
    walled = h.ObstacleMap(bitmap, problem.map.resolution, problem.map.edge)
    return h.Problem(walled, problem.start, problem.finish, problem.safety_width)


def test_fresh_turning_points_lie_off_the_obstacles_and_odd_restarts_in_order() -> None:
    problem = _walled_in()
    for attempt in range(4):
        # Every attempt runs only with the reachability check off (it proves no way here).
        paths = _swarm(problem, h.PlannerConfig(check_reachability=False), 0, 1, attempt)
        assert _clear(problem, paths), attempt
        assert _in_order(paths) == (attempt % 2 == 1), attempt
    # One uniform draw per coordinate in the order drawn, the other reading, breaks both.
    literal = h.PlannerConfig(
        start_off_obstacles=False, ordered_restarts=False, check_reachability=False
    )
    paths = _swarm(problem, literal, 0, 1, 1)
    assert not _clear(problem, paths) and not _in_order(paths)


def test_the_box_walls_reflect_particles_instead_of_holding_them() -> None:
    # A kid field whose paper H-PSO swarm used to settle against the right-hand wall.
    problem = problem_from_field(generator.random_field(4, preset="kid"), 0.01)
    low = problem.safety_width / 2
    high = np.array([problem.map.width - 1, problem.map.height - 1]) - low
    on_wall = {}
    for reflect in (True, False):
        config = h.PlannerConfig(reflect_at_box=reflect)
        inner = _swarm(problem, config, 300, 1)[:, 1:-1]
        assert np.all(inner >= low - 1e-9) and np.all(inner <= high + 1e-9)
        on_wall[reflect] = int(np.sum(np.isclose(inner, low) | np.isclose(inner, high)))
    assert on_wall[True] < on_wall[False]


def test_papers_hpso_plans_the_pngs_pair_past_the_walls_free_ends() -> None:
    # Issue 15's target: at least 95 % of 50 seeds (45 of 50 before these two choices).
    start, goal = world_maps.PNG_PAIRS[1]
    found = world_maps.seed_success(
        PNG, start, goal, h.PlannerConfig(record_history=False), range(1, 51)
    )
    assert found >= 48


def test_papers_hpso_plans_the_pngs_zigzag_pair_with_free_space_restarts() -> None:
    # Issue 15's target on the pair round the walls' tips: at least 95 % of 50 seeds. No
    # first swarm finds it; the first restart starts one particle on the free space's route.
    start, goal = world_maps.PNG_PAIRS[0]
    config = h.PlannerConfig(record_history=False)
    found = world_maps.seed_success(PNG, start, goal, config, range(1, 51))
    assert found >= 48
    config.free_space_restarts = False
    assert world_maps.seed_success(PNG, start, goal, config, range(1, 6)) == 0


def test_gsa_and_ga_keep_uniform_draws_and_walls_that_stop() -> None:
    ctx = planning.context(h.default_problem())
    literal = h.PlannerConfig(
        iterations=30, start_off_obstacles=False, ordered_restarts=False, reflect_at_box=False
    )
    defaults = h.PlannerConfig(iterations=30)
    for method in ("h-gsa", "gsa-native", "ga-native"):
        a, b = planning.plan(ctx, literal, method, 3), planning.plan(ctx, defaults, method, 3)
        assert np.array_equal(a.path, b.path) and a.fitness == b.fitness, method
    a, b = (
        planning.plan(ctx, literal, "pso-native", 3),
        planning.plan(ctx, defaults, "pso-native", 3),
    )
    assert not np.array_equal(a.path, b.path)


def _gap_problem(gap: int) -> h.Problem:
    """200 x 160 px with a wall across rows 95-104 whose gap has ``gap`` free columns from
    x = 68, start (80, 195) below it, finish along the top row, w = 24 px, free beyond the
    edge."""
    bitmap = np.zeros((200, 160), dtype=np.uint8)
    bitmap[95:105, :] = 1
    bitmap[95:105, 68 : 68 + gap] = 0
    return h.make_problem(bitmap, (80, 195), ((0, 5), (159, 5)), safety_width=24.0, edge="free")


def test_a_plan_reports_what_its_restarts_found_of_the_free_space_route() -> None:
    config = h.PlannerConfig(iterations=3, max_restarts=1)
    # A gap whose middle keeps exactly w / 2: the reachability check passes, the route's
    # waves find no way.
    narrow = h.plan(planning.context(_gap_problem(23)), config, "h-pso", 1)
    assert narrow.restarts == 1 and narrow.free_route == h.RouteSearch.NONE
    assert "free_route='none'" in repr(narrow)
    assert planning.result_to_dict(narrow)["free_route"] == "none"
    passable = planning.context(_gap_problem(25))
    seeded = h.plan(passable, config, "h-pso", 1)
    assert seeded.restarts == 1 and seeded.free_route == h.RouteSearch.FOUND
    assert planning.result_to_dict(seeded)["free_route"] == "found"
    config.free_space_restarts = False
    unsought = h.plan(passable, config, "h-pso", 1)
    assert unsought.restarts == 1 and unsought.free_route == h.RouteSearch.NOT_NEEDED
    assert "free_route" not in repr(unsought)
    assert planning.result_to_dict(unsought)["free_route"] == "not_needed"
    assert h.RouteSearch.OVER_BUDGET.label == "over_budget"


def test_hpso_plan_prints_the_restarts_free_space_route(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "plan.json"
    start, goal = world_maps.PNG_PAIRS[0]  # no first swarm finds it
    argv = ["plan", str(PNG), "--start", *map(str, start), "--goal", *map(str, goal)]
    assert main([*argv, "--seed", "1", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["free_route"] == "found"
    assert "restarts' free-space route: found" in capsys.readouterr().out
    assert main([*argv, "--seed", "1", "--restarts", "0"]) == 1  # no path without restarts
    assert "free-space route" not in capsys.readouterr().out
