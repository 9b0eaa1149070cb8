"""OMPL peers (hpso_cpp.experiments.peers): paths judged by our own fitness check, not by
OMPL's verdict.

The easy field is a 120 x 160 px map with one block across the straight line from the start
to the finish; runs are bounded by iterations (with a generous time limit) so that they are
reproducible and do not depend on the machine's load.
"""

from __future__ import annotations

import csv
import importlib.util
import json
import math
import subprocess
import sys
import textwrap
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from hpso_cpp import _core, measures, problems
from hpso_cpp.experiments import peers

WIDTH, HEIGHT = 120, 160
SAFETY_WIDTH = 10.0  # r = 5 px
START = (60.0, 150.0)
FINISH = ((0.0, 10.0), (119.0, 10.0))
BLOCK = (30, 70, 89, 79)  # x0, y0, x1, y1 of the obstacle pixels (inclusive)
#: Iteration bounds that let each planner solve the easy field (termination checks).
ITERATIONS = {"rrt-connect": 5000, "rrt-star": 1500, "informed-rrt-star": 1500, "bit-star": 4000}


def easy_bitmap() -> np.ndarray:
    bitmap = np.zeros((HEIGHT, WIDTH), dtype=np.uint8)
    x0, y0, x1, y1 = BLOCK
    bitmap[y0 : y1 + 1, x0 : x1 + 1] = 1
    return bitmap


def easy_problem(bitmap: np.ndarray | None = None) -> _core.Problem:
    return problems.make_problem(
        easy_bitmap() if bitmap is None else bitmap,
        start=START,
        finish=FINISH,
        safety_width=SAFETY_WIDTH,
    )


def block_optimum(margin: float) -> float:
    """L* around the polygon through the block's pixel centres with clearance r + margin."""
    x0, y0, x1, y1 = BLOCK
    polygon = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=np.float64)
    optimum = _core.shortest_path(
        [polygon], START, np.array(FINISH), SAFETY_WIDTH / 2 + margin, WIDTH, HEIGHT
    )
    assert optimum.feasible
    return float(optimum.length)


@pytest.fixture(scope="module")
def ompl() -> Any:
    return pytest.importorskip("ompl")


@pytest.fixture(scope="module")
def runs(ompl: Any) -> dict[str, peers.PeerResult]:
    """One iteration-bounded run per planner on the easy field."""
    problem = easy_problem()
    optimum = block_optimum(0.0)
    return {
        name: peers.plan_ompl(
            problem, name, 20.0, 3, optimum=optimum, max_iterations=ITERATIONS[name]
        )
        for name in peers.PLANNERS
    }


@pytest.mark.parametrize("name", peers.PLANNERS)
def test_each_planner_finds_a_path_that_our_check_accepts(
    runs: dict[str, peers.PeerResult], name: str
) -> None:
    result = runs[name]
    assert result.solved and result.exact and result.success
    assert result.planner == name and result.seed == 3
    problem = easy_problem()
    verdict = problems.path_fitness(problem, result.path)
    assert verdict.collision_free and result.collision_free
    assert result.length == pytest.approx(verdict.length)
    assert result.state_checks + result.motion_checks > 0
    # A raster-free path keeps more than r - 0.71 px from the polygon of pixel centres, so it
    # is never shorter than the optimum at that clearance; and these planners get near L*.
    assert result.length >= block_optimum(-0.7072) - 1e-9
    assert result.ratio == pytest.approx(result.length / block_optimum(0.0))
    assert result.ratio < 1.5


@pytest.mark.parametrize("name", peers.PLANNERS)
def test_paths_start_at_the_start_and_end_on_the_finish_line(
    runs: dict[str, peers.PeerResult], name: str
) -> None:
    path = runs[name].path
    np.testing.assert_allclose(path[0], START, atol=1e-9)
    assert path[-1, 1] == pytest.approx(FINISH[0][1], abs=1e-6)
    assert 0.0 <= path[-1, 0] <= WIDTH - 1
    assert runs[name].on_finish


@pytest.mark.parametrize("name", peers.PLANNERS)
def test_paths_keep_the_clearance_from_every_obstacle_pixel_centre(
    runs: dict[str, peers.PeerResult], name: str
) -> None:
    # Exact distance to the obstacle pixel centres, the fitness's convention: no tolerance.
    clearance = measures.path_clearance(easy_bitmap(), runs[name].path)
    assert clearance > SAFETY_WIDTH / 2


def test_anytime_planners_trace_improving_costs_and_time_to_quality(
    runs: dict[str, peers.PeerResult],
) -> None:
    for name in peers.ANYTIME_PLANNERS:
        trace = runs[name].trace
        assert trace, name
        times = [t for t, _ in trace]
        costs = [c for _, c in trace]
        assert times == sorted(times) and costs == sorted(costs, reverse=True)
        assert costs[-1] == pytest.approx(runs[name].ompl_cost)
        quality = runs[name].time_to_quality()
        assert set(quality) == set(peers.QUALITY_LEVELS)
        reached = [quality[level] for level in peers.QUALITY_LEVELS if quality[level] is not None]
        assert reached == sorted(reached)


def test_time_to_quality_reads_the_first_time_below_each_level() -> None:
    result = peers.PeerResult(
        planner="bit-star",
        seed=0,
        time_budget_s=1.0,
        path=np.zeros((0, 2)),
        solved=True,
        exact=True,
        collision_free=True,
        on_finish=True,
        length=100.4,
        ratio=1.004,
        ompl_cost=100.4,
        wall_ms=1000.0,
        solve_ms=1000.0,
        iterations=1,
        state_checks=0,
        motion_checks=0,
        checks_per_second=0.0,
        check_ms=0.0,
        trace=((1.0, 120.0), (2.0, 109.0), (5.0, 103.0), (9.0, 100.4)),
        optimum_length=100.0,
    )
    assert result.time_to_quality() == {1.10: 2.0, 1.05: 5.0, 1.02: 9.0, 1.005: 9.0}
    assert result.time_to_quality([1.001]) == {1.001: None}
    assert result.to_dict()["time_to_quality"]["1.1"] == 2.0


def test_our_check_rejects_what_ompl_accepts_through_an_obstacle(
    ompl: Any, monkeypatch: pytest.MonkeyPatch
) -> None:
    # OMPL told that everything is free goes straight through the block and calls it exact;
    # the verdict of plan_ompl comes from the fitness and must say no.
    monkeypatch.setattr(peers._Checks, "point_free", lambda self, x, y: True)
    monkeypatch.setattr(peers._Checks, "segment_free", lambda self, *xy: True)
    problem = easy_problem()
    result = peers.plan_ompl(problem, "rrt-connect", 20.0, 1, max_iterations=2000)
    assert result.solved and result.exact
    assert not result.collision_free and not result.success
    assert not problems.path_fitness(problem, result.path).collision_free
    straight = np.array([START, (START[0], FINISH[0][1])])
    assert not problems.path_fitness(problem, straight).collision_free


def test_the_checkers_follow_the_fitness_convention() -> None:
    problem = easy_problem()
    checks = peers._Checks(problem, _core.FitnessEvaluator(problem.map, problem.safety_width))
    rng = np.random.default_rng(7)
    xs = rng.uniform(0, WIDTH - 1, 400)
    ys = rng.uniform(50, 100, 400)  # around the block, many near its boundary
    vectorised = checks.points_free(xs, ys)
    for x, y, free in zip(xs, ys, vectorised):
        point = np.array([[x, y], [x, y]])
        expected = problems.path_fitness(problem, point).collision_free
        assert checks.point_free(float(x), float(y)) == expected == free
    for _ in range(300):
        x0, x1 = rng.uniform(0, WIDTH - 1, 2)
        y0, y1 = rng.uniform(40, 110, 2)
        expected = problems.path_fitness(problem, np.array([[x0, y0], [x1, y1]])).collision_free
        assert checks.segment_free(x0, y0, x1, y1) == expected
    assert not checks.point_free(-0.5, 10.0) and not checks.point_free(10.0, HEIGHT - 0.5)


def test_an_iteration_bounded_run_is_reproducible(ompl: Any) -> None:
    problem = easy_problem()
    first = peers.plan_ompl(problem, "rrt-star", 20.0, 11, max_iterations=600)
    again = peers.plan_ompl(problem, "rrt-star", 20.0, 11, max_iterations=600)
    other = peers.plan_ompl(problem, "rrt-star", 20.0, 12, max_iterations=600)
    assert first.success and again.success and other.success
    np.testing.assert_array_equal(first.path, again.path)
    assert first.iterations == again.iterations == 600
    assert first.path.shape != other.path.shape or not np.array_equal(first.path, other.path)


def test_seed_none_draws_one_and_reports_it(ompl: Any) -> None:
    result = peers.plan_ompl(easy_problem(), "rrt-connect", 20.0, None, max_iterations=2000)
    assert 0 <= result.seed <= peers.MAX_SEED
    again = peers.plan_ompl(easy_problem(), "rrt-connect", 20.0, result.seed, max_iterations=2000)
    np.testing.assert_array_equal(result.path, again.path)


def test_a_blocked_start_or_finish_gives_an_unsolved_result(ompl: Any) -> None:
    bitmap = easy_bitmap()
    bitmap[148:153, 58:63] = 1  # on the start
    result = peers.plan_ompl(easy_problem(bitmap), "bit-star", 1.0, 0)
    assert not result.solved and not result.success and result.path.shape == (0, 2)
    assert math.isnan(result.length) and result.motion_checks == 0
    bitmap = easy_bitmap()
    bitmap[12, :] = 1  # a wall along the whole finish line, 2 px below it
    result = peers.plan_ompl(easy_problem(bitmap), "rrt-star", 1.0, 0)
    assert not result.solved and not result.success


def test_a_context_is_accepted_and_nothing_passed_is_mutated(ompl: Any) -> None:
    bitmap = easy_bitmap()
    problem = easy_problem(bitmap)
    before = np.array(problem.map.bitmap, copy=True)
    ctx = _core.PlanningContext(problem)
    result = peers.plan_ompl(ctx, "informed-rrt-star", 20.0, 2, max_iterations=1500)
    assert result.success
    np.testing.assert_array_equal(problem.map.bitmap, before)
    np.testing.assert_array_equal(bitmap, easy_bitmap())
    assert problem.start.a.tolist() == list(START)


@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        ({"planner": "prm-star"}, ValueError),
        ({"planner": 3}, TypeError),
        ({"time_budget_s": 0.0}, ValueError),
        ({"time_budget_s": -1.0}, ValueError),
        ({"time_budget_s": math.nan}, ValueError),
        ({"time_budget_s": "1"}, TypeError),
        ({"seed": -1}, ValueError),
        ({"seed": 2**32}, ValueError),
        ({"seed": 1.5}, TypeError),
        ({"seed": True}, TypeError),
        ({"goal_tolerance": -0.1}, ValueError),
        ({"goal_spacing": 0.0}, ValueError),
        ({"max_iterations": 0}, ValueError),
        ({"max_iterations": 2.0}, TypeError),
        ({"optimum": -5.0}, ValueError),
        ({"optimum": "long"}, TypeError),
        ({"simplify": 1}, TypeError),
        ({"planner_range": math.inf}, ValueError),
    ],
)
def test_bad_arguments_raise_before_any_planning(kwargs: dict[str, Any], error: type) -> None:
    arguments: dict[str, Any] = {"planner": "rrt-connect", "time_budget_s": 0.1, "seed": 0}
    arguments.update(kwargs)
    with pytest.raises(error):
        peers.plan_ompl(easy_problem(), **arguments)


def test_a_bad_problem_raises_type_error() -> None:
    with pytest.raises(TypeError, match="Problem or a PlanningContext"):
        peers.plan_ompl(easy_bitmap(), "rrt-connect", 0.1, 0)  # type: ignore[arg-type]


def test_hpso_cpp_imports_without_ompl() -> None:
    # A fresh interpreter in which `import ompl` fails, as when the extra is not installed.
    script = textwrap.dedent(
        """
        import sys
        sys.modules["ompl"] = None  # makes `import ompl` raise ImportError
        import hpso_cpp
        import numpy as np
        from hpso_cpp import problems
        from hpso_cpp.experiments import peers
        assert "rrt-connect" in peers.PLANNERS
        problem = problems.make_problem(np.zeros((20, 20), np.uint8), start=(10, 18),
                                   finish=(10, 1), safety_width=2.0)
        try:
            peers.plan_ompl(problem, "bit-star", 0.1, 0)
        except ImportError as error:
            print(error)
        else:
            raise SystemExit("no ImportError")
        """
    )
    done = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=60, check=False
    )
    assert done.returncode == 0, done.stderr
    assert "pip install hpso_cpp[peers]" in done.stdout


def test_a_start_segment_gives_a_path_from_a_point_on_it(ompl: Any) -> None:
    problem = problems.make_problem(
        easy_bitmap(), start=((20.0, 150.0), (100.0, 150.0)), finish=FINISH, safety_width=10.0
    )
    result = peers.plan_ompl(problem, "rrt-connect", 20.0, 4, max_iterations=5000)
    assert result.success
    assert result.path[0, 1] == pytest.approx(150.0) and 20.0 <= result.path[0, 0] <= 100.0


def test_the_benchmark_tool_runs_and_writes_its_tables(
    ompl: Any, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    spec = importlib.util.spec_from_file_location(
        "bench_peers", Path(__file__).resolve().parents[1] / "tools" / "bench_peers.py"
    )
    assert spec is not None and spec.loader is not None
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    argv = ["--fields", "0", "--seeds", "1", "--budgets", "0.01", "--planners", "rrt-connect"]
    assert bench.main([*argv, "--out", str(tmp_path)]) == 0
    printed = capsys.readouterr().out
    assert "| rrt-connect | 0.01 | 1 |" in printed and "| h-pso | E = 300 | 1 |" in printed
    report = json.loads((tmp_path / "peers.json").read_text())
    assert report["maps"] == ["default"] and len(report["runs"]) >= 2
    with open(tmp_path / "peers_runs.csv") as handle:
        rows = list(csv.DictReader(handle))
    assert {row["planner"] for row in rows} >= {"h-pso", "rrt-connect"}
