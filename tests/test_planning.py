"""The planners through the Python layer: outcomes, replay, threads, properties, bad input."""

from __future__ import annotations

import json
import math
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np
import pytest

import hpso_cpp as h
from conftest import brute_force_touch, random_map, reference_fitness
from hpso_cpp import _core, planning
from hpso_cpp.frames import MapFrame

METHODS = [method.label for method in _core.all_methods()]
K_BIAS = h.FitnessConfig().k_bias


def easy_bitmap() -> np.ndarray:
    """A 120 x 100 map with one block off the centre line: every method gets around it."""
    bitmap = np.zeros((120, 100), dtype=np.uint8)
    bitmap[55:65, 20:60] = 1
    return bitmap


def blocked_bitmap() -> np.ndarray:
    """A wall across the whole width: no path from the bottom edge to the top is free."""
    bitmap = np.zeros((80, 60), dtype=np.uint8)
    bitmap[38:42, :] = 1
    return bitmap


@pytest.fixture(scope="module")
def easy() -> h.PlanningContext:
    return planning.context(h.make_problem(easy_bitmap(), safety_width=8.0, edge="free"))


@pytest.fixture(scope="module")
def blocked() -> h.PlanningContext:
    return planning.context(h.make_problem(blocked_bitmap(), safety_width=4.0, edge="free"))


@pytest.fixture(scope="module")
def default_context() -> h.PlanningContext:
    return planning.context(h.default_problem())


def segment_distance(point: np.ndarray, segment: h.Segment) -> float:
    a, b = np.asarray(segment.a), np.asarray(segment.b)
    d = b - a
    t = 0.0 if not d.any() else float(np.clip((point - a) @ d / (d @ d), 0.0, 1.0))
    return float(np.linalg.norm(point - (a + t * d)))


def assert_endpoints_on_segments(problem: h.Problem, path: np.ndarray) -> None:
    assert segment_distance(path[0], problem.start) < 1e-9
    assert segment_distance(path[-1], problem.finish) < 1e-9


def assert_same_plan(a: h.PlanResult, b: h.PlanResult) -> None:
    """Bit-identical results, wall times aside."""
    np.testing.assert_array_equal(a.path, b.path)
    assert (a.fitness, a.touch, a.length) == (b.fitness, b.touch, b.length)
    assert (a.status, a.method, a.seed) == (b.status, b.method, b.seed)
    assert (a.iterations, a.restarts, a.evaluations) == (b.iterations, b.restarts, b.evaluations)
    assert a.first_free_iteration == b.first_free_iteration
    assert a.history.keys() == b.history.keys()
    for key in a.history:
        np.testing.assert_array_equal(a.history[key], b.history[key])
    assert len(a.snapshots) == len(b.snapshots)
    for snap_a, snap_b in zip(a.snapshots, b.snapshots):
        assert (snap_a["restart"], snap_a["iteration"]) == (snap_b["restart"], snap_b["iteration"])
        np.testing.assert_array_equal(snap_a["paths"], snap_b["paths"])


# --------------------------------------------------------------------------------------------
# Outcomes


@pytest.mark.parametrize("method", METHODS)
def test_every_method_finds_a_free_path_on_an_easy_map(
    easy: h.PlanningContext, method: str
) -> None:
    config = h.PlannerConfig(iterations=80, max_restarts=3)
    result = h.plan(easy, config, method, seed=4)
    problem = easy.problem
    assert result.status == h.PlanStatus.FOUND
    assert result.method == _core.parse_method(method)
    assert result.collision_free and result.fitness > K_BIAS
    assert result.first_free_iteration >= 0 and result.first_free_ms >= 0
    path = result.path
    assert path.shape == (config.vertices, 2)
    assert_endpoints_on_segments(problem, path)

    again = h.path_fitness(problem, path)  # a fresh evaluator, not the planner's
    assert (again.fitness, again.touch, again.length) == (
        result.fitness,
        result.touch,
        result.length,
    )
    touch = brute_force_touch(easy_bitmap(), path, problem.safety_width)
    length = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
    assert touch == result.touch == 0
    assert result.length == pytest.approx(length, rel=1e-12)
    assert result.fitness == pytest.approx(reference_fitness(touch, length, config.vertices))


@pytest.mark.parametrize("method", ["h-pso", "gsa-native", "ga-native"])
def test_a_blocked_map_is_not_found_after_every_restart(
    blocked: h.PlanningContext, method: str
) -> None:
    config = h.PlannerConfig(
        iterations=40, max_restarts=2, check_reachability=False, record_history=True
    )
    result = h.plan(blocked, config, method, seed=3)
    assert result.status == h.PlanStatus.NOT_FOUND
    assert not result.collision_free
    assert result.restarts == config.max_restarts
    assert result.iterations == (config.max_restarts + 1) * config.iterations
    assert result.first_free_iteration == -1 and result.first_free_ms == -1
    # The path returned is the best candidate really scored, not a stand-in.
    path = result.path
    assert_endpoints_on_segments(blocked.problem, path)
    touch = brute_force_touch(blocked_bitmap(), path, blocked.problem.safety_width)
    assert result.touch == touch > 0
    assert result.fitness == h.path_fitness(blocked.problem, path).fitness
    assert result.fitness < K_BIAS
    assert result.fitness == result.history["best_fitness"][-1]


def test_an_evaluation_budget_stops_with_status_budget(blocked: h.PlanningContext) -> None:
    config = h.PlannerConfig(
        particles=10, iterations=100, max_evaluations=55, check_reachability=False
    )
    result = h.plan(blocked, config, "pso-native", seed=2)
    assert result.status == h.PlanStatus.BUDGET
    assert result.evaluations <= 55
    assert result.iterations == 4  # 10 initial evaluations, then 10 per iteration


# --------------------------------------------------------------------------------------------
# Seeds, replay and threads


def test_seed_none_draws_one_and_replaying_it_is_bit_identical(easy: h.PlanningContext) -> None:
    config = h.PlannerConfig(iterations=60, snapshot_iterations=[0, 30, 60])
    first = h.plan(easy, config, "h-pso")
    assert isinstance(first.seed, int) and 0 <= first.seed < 2**64
    assert_same_plan(first, h.plan(easy, config, "h-pso", first.seed))
    assert h.plan(easy, config, "h-pso").seed != first.seed  # 2**-64 odds of a clash


def test_a_problem_plans_like_its_context(easy: h.PlanningContext) -> None:
    config = h.PlannerConfig(iterations=50)
    assert_same_plan(h.plan(easy.problem, config, "pso-pfn", 8), h.plan(easy, config, "pso-pfn", 8))


def test_a_lazy_context_computes_its_field_on_first_need(easy: h.PlanningContext) -> None:
    lazy = planning.context(easy.problem, lazy_field=True)
    assert lazy.lazy_field and not lazy.field_computed
    assert not easy.lazy_field and easy.field_computed
    corridor_only = h.PlannerConfig(
        corridor_seed=True, refine=True, particles=1, iterations=0, max_restarts=0
    )
    assert_same_plan(
        h.plan(lazy, corridor_only, "h-pso", 2), h.plan(easy, corridor_only, "h-pso", 2)
    )
    config = h.PlannerConfig(iterations=40)
    assert_same_plan(h.plan(lazy, config, "pso-native", 2), h.plan(easy, config, "pso-native", 2))
    assert not lazy.field_computed  # neither applies the field
    assert_same_plan(h.plan(lazy, config, "h-pso", 2), h.plan(easy, config, "h-pso", 2))
    assert lazy.field_computed
    np.testing.assert_array_equal(lazy.field.net, easy.field.net)
    # Reading the field computes it too.
    other = planning.context(easy.problem, lazy_field=True)
    np.testing.assert_array_equal(other.field.repulsion, easy.field.repulsion)
    assert other.field_computed


def test_method_by_enum_or_by_name(easy: h.PlanningContext) -> None:
    config = h.PlannerConfig(iterations=20)
    expected = h.plan(easy, config, h.Method.H_GSA, 5)
    for name in ("h-gsa", "H-GSA", "h_gsa", " H_GSA "):
        assert_same_plan(h.plan(easy, config, name, 5), expected)


def test_one_seed_on_four_python_threads_equals_a_sequential_run(
    default_context: h.PlanningContext,
) -> None:
    config = h.PlannerConfig(iterations=100, max_restarts=1, snapshot_iterations=[0, 100])
    expected = h.plan(default_context, config, "h-pso", 11)
    with ThreadPoolExecutor(max_workers=4) as pool:
        futures = [pool.submit(h.plan, default_context, config, "h-pso", 11) for _ in range(8)]
        results = [future.result() for future in futures]
    for result in results:
        assert_same_plan(result, expected)


@pytest.mark.parametrize("threads", [1, 2])
def test_plan_batch_equals_single_plans(
    easy: h.PlanningContext, default_context: h.PlanningContext, threads: int
) -> None:
    config = h.PlannerConfig(iterations=60, max_restarts=1)
    problems = [easy, default_context, easy.problem, default_context, easy, easy]
    seeds = [1, 2, 3, 4, 5, 6]
    results = h.plan_batch(problems, seeds, config, "h-pso", threads=threads)
    assert len(results) == len(seeds)
    for problem, seed, result in zip(problems, seeds, results):
        assert_same_plan(result, h.plan(problem, config, "h-pso", seed))


def test_plan_batch_reuses_one_problem_for_every_seed(easy: h.PlanningContext) -> None:
    config = h.PlannerConfig(iterations=40)
    seeds = np.arange(3, dtype=np.int64)  # numpy integers are fine
    results = h.plan_batch(easy, seeds, config, "ga-native", threads=2)
    assert [r.seed for r in results] == [0, 1, 2]
    for seed, result in zip(seeds, results):
        assert_same_plan(result, h.plan(easy, config, "ga-native", int(seed)))
    drawn = h.plan_batch(easy, [None, None], config, "ga-native")
    assert drawn[0].seed != drawn[1].seed


def test_plan_batch_builds_one_context_per_distinct_problem(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    built: list[h.Problem] = []
    build = planning.context

    def counting(problem: h.Problem, *args: Any, **kwargs: Any) -> h.PlanningContext:
        built.append(problem)
        assert kwargs == {"lazy_field": True}
        return build(problem, *args, **kwargs)

    monkeypatch.setattr(planning, "context", counting)
    one = h.make_problem(easy_bitmap(), safety_width=8.0, edge="free")
    other = h.make_problem(easy_bitmap(), safety_width=6.0, edge="free")
    config = h.PlannerConfig(iterations=5)
    h.plan_batch([one, other, one, one, other], range(5), config)
    assert built == [one, other]
    built.clear()
    h.plan_batch(one, range(4), config)
    assert built == [one]


# --------------------------------------------------------------------------------------------
# Properties over random maps


def test_properties_on_random_maps() -> None:
    methods = _core.all_methods()
    found = no_way = 0
    for case in range(30):
        rng = np.random.default_rng(7000 + case)
        height, width = int(rng.integers(30, 90)), int(rng.integers(30, 90))
        bitmap = random_map(rng, height, width, rects=int(rng.integers(0, 8)))
        corner = np.array([width - 1.0, height - 1.0])
        start = rng.uniform(0, 1, (2, 2)) * corner
        finish = rng.uniform(0, 1, (2, 2)) * corner
        if case % 5 == 0:
            start = start[0]  # a point start, as on the FIRA field
        problem = h.make_problem(
            bitmap, start, finish, safety_width=float(rng.uniform(0.0, 10.0)), edge="free"
        )
        iterations = int(rng.integers(5, 40))
        snapshot_iterations = [0, iterations // 2, iterations]
        config = h.PlannerConfig(
            particles=int(rng.integers(2, 12)),
            vertices=int(rng.integers(2, 9)),
            iterations=iterations,
            max_restarts=int(rng.integers(0, 3)),
            snapshot_iterations=snapshot_iterations,
            record_history=True,
        )
        result = h.plan(problem, config, methods[case % len(methods)], seed=case)
        message = f"case {case}: {result!r}"

        path = result.path
        assert path.shape == (config.vertices, 2), message
        assert np.all((path >= 0) & (path <= corner)), message
        assert_endpoints_on_segments(problem, path)
        assert result.fitness == h.path_fitness(problem, path).fitness, message
        assert result.collision_free == (result.fitness > K_BIAS), message
        assert (result.reach == h.Reach.JOINED) == (result.status != h.PlanStatus.NO_WAY)
        if result.status == h.PlanStatus.NO_WAY:  # proved impossible: nothing searched
            assert not result.collision_free and result.iterations == 0, message
            assert len(result.history["best_fitness"]) == len(result.snapshots) == 0, message
            no_way += 1
            continue
        assert (result.first_free_iteration >= 0) == result.collision_free, message
        assert 0 <= result.restarts <= config.max_restarts, message
        if result.status == h.PlanStatus.NOT_FOUND:
            assert result.restarts == config.max_restarts, message
        else:
            assert result.status == h.PlanStatus.FOUND, message
            found += 1

        attempts = result.restarts + 1
        history = result.history
        assert len(history["best_fitness"]) == attempts * (iterations + 1), message
        np.testing.assert_array_equal(
            history["restart"], np.repeat(range(attempts), iterations + 1)
        )
        np.testing.assert_array_equal(
            history["iteration"], np.tile(range(iterations + 1), attempts)
        )
        assert np.all(np.diff(history["best_fitness"]) >= 0), message
        assert history["best_fitness"][-1] == result.fitness, message
        assert np.all(history["mean_fitness"] <= history["best_fitness"]), message

        assert len(result.snapshots) == attempts * len(snapshot_iterations), message
        for snapshot in result.snapshots:
            paths = snapshot["paths"]
            assert paths.shape == (config.particles, config.vertices, 2), message
            assert np.all((paths >= 0) & (paths <= corner)), message
            for swarm_path in paths:
                assert_endpoints_on_segments(problem, swarm_path)
        assert [s["iteration"] for s in result.snapshots] == snapshot_iterations * attempts
    assert 5 <= found < 30 and no_way > 0  # every outcome was exercised


# --------------------------------------------------------------------------------------------
# Bad input


@pytest.mark.parametrize(
    ("settings", "message"),
    [
        ({"particles": 0}, "particles"),
        ({"vertices": 1}, "vertices"),
        ({"iterations": -1}, "iterations"),
        ({"velocity_limit": 0.0}, "velocity_limit"),
        ({"pso": h.PsoParams(inertia=math.nan)}, "inertia"),
        ({"pso": h.PsoParams(cognitive=math.nan)}, "cognitive"),
        ({"pso": h.PsoParams(social=math.nan)}, "social"),
    ],
)
def test_bad_config_raises_value_error(
    easy: h.PlanningContext, settings: dict[str, Any], message: str
) -> None:
    with pytest.raises(ValueError, match=message):
        h.PlannerConfig(**settings)
    config = h.PlannerConfig(iterations=5)  # valid, then broken field by field
    for name, value in settings.items():
        setattr(config, name, value)
    with pytest.raises(ValueError, match=message):
        h.plan(easy, config)
    with pytest.raises(ValueError, match=message):
        h.plan_batch(easy, [1], config)


@pytest.mark.parametrize("w_big", [0.4, 1.1])
def test_fuzzy_w_big_outside_its_range_raises(easy: h.PlanningContext, w_big: float) -> None:
    with pytest.raises(ValueError, match="w_big"):
        h.FuzzyConfig(w_big=w_big)
    fuzzy = h.FuzzyConfig()
    fuzzy.w_big = w_big
    config = h.PlannerConfig(iterations=5)
    config.fuzzy = fuzzy
    with pytest.raises(ValueError, match="w_big"):
        h.plan(easy, config, "h-pso", 1)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda c: h.plan(c, method="h-psoo"), "unknown method 'h-psoo'"),
        (lambda c: h.plan(c, seed=-1), r"seed must be in \[0, 2\*\*64\)"),
        (lambda c: h.plan(c, seed=2**64), r"seed must be in"),
        (lambda c: h.plan(c, field_config=h.FieldConfig()), "already holds"),
        (lambda c: h.plan_batch(c, [1, -2]), r"seeds\[1\] must be in"),
        (lambda c: h.plan_batch([c, c], [1, 2, 3]), "same length, got 2 and 3"),
        (lambda c: h.plan_batch(c, [1], threads=-1), "threads must be >= 0"),
        (
            lambda c: h.plan_batch([c.problem, c], [1, 2], fitness_config=h.FitnessConfig()),
            r"problems\[1\] is a PlanningContext",
        ),
    ],
)
def test_bad_values_raise_value_error(easy: h.PlanningContext, call: Any, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        call(easy)


@pytest.mark.parametrize(
    ("call", "message"),
    [
        (lambda c: h.plan("map.png"), "problem must be a Problem or a PlanningContext, got str"),
        (lambda c: h.plan(c.problem.map), "got ObstacleMap"),
        (lambda c: h.plan(c, config={"iterations": 5}), "config must be a PlannerConfig"),
        (lambda c: h.plan(c, method=3), "method must be a Method or a method name"),
        (lambda c: h.plan(c, method=None), "method must be"),
        (lambda c: h.plan(c, seed=1.5), "seed must be an integer or None, got float"),
        (lambda c: h.plan(c, seed="7"), "got str"),
        (lambda c: h.plan(c, seed=True), "got bool"),
        (lambda c: h.plan(c.problem, field_config="boundary"), "field_config must be"),
        (lambda c: h.plan(c.problem, fitness_config=1), "fitness_config must be"),
        (lambda c: h.plan_batch(c, 5), "seeds must be a sequence"),
        (lambda c: h.plan_batch(c, "12"), "seeds must be a sequence"),
        (lambda c: h.plan_batch([c, "x"], [1, 2]), r"problems\[1\] must be a Problem"),
        (lambda c: h.plan_batch({c}, [1]), "problems must be a Problem, a PlanningContext"),
        (lambda c: h.plan_batch(c, [1], threads=1.0), "threads must be an int"),
        (lambda c: planning.context(c), "problem must be a Problem, got PlanningContext"),
        (lambda c: planning.context(c.problem, lazy_field=1), "lazy_field must be a bool"),
        (lambda c: planning.result_to_dict(c), "result must be a PlanResult"),
    ],
)
def test_wrong_types_raise_type_error(easy: h.PlanningContext, call: Any, message: str) -> None:
    with pytest.raises(TypeError, match=message):
        call(easy)


# --------------------------------------------------------------------------------------------
# Records and figures


def test_result_to_dict_is_json_ready(easy: h.PlanningContext) -> None:
    result = h.plan(easy, h.PlannerConfig(iterations=30, record_history=True), "h-pso", 9)
    frame = MapFrame.of_map(easy.problem.map)
    resolution = frame.resolution
    record = planning.result_to_dict(result, frame)
    text = json.dumps(record, allow_nan=False)
    back = json.loads(text)
    assert back["method"] == "h-pso" and back["status"] == "found"
    assert back["seed"] == 9 and back["restarts"] == result.restarts
    assert back["fitness"] == result.fitness and back["collision_free"] is True
    np.testing.assert_array_equal(back["path"], result.path)
    np.testing.assert_array_equal(back["path_m"], frame.to_world(result.path))
    assert back["length_m"] == result.length * resolution
    assert back["frame"]["origin"] == [0.0, 0.0, 0.0] and back["frame"]["frame_id"] == "map"
    with pytest.raises(TypeError, match="frame must be a MapFrame"):
        planning.result_to_dict(result, resolution)  # type: ignore[arg-type]
    assert set(back["history"]) == set(result.history)
    assert len(back["history"]["best_fitness"]) == (result.restarts + 1) * 31
    for key, values in result.history.items():
        np.testing.assert_array_equal(back["history"][key], values)
    assert "path_m" not in planning.result_to_dict(result)
    # Without record_history (the default) the plan holds no history: JSON's null.
    untraced = h.plan(easy, h.PlannerConfig(iterations=30), "h-pso", 9)
    assert untraced.path.tolist() == back["path"]
    assert json.loads(json.dumps(planning.result_to_dict(untraced)))["history"] is None


def test_safety_band_holds_exactly_the_points_within_half_the_width() -> None:
    pytest.importorskip("matplotlib")
    from hpso_cpp.plot import safety_band

    rng = np.random.default_rng(3)
    path = np.array([[10.0, 90.0], [30.0, 50.0], [30.0, 50.0], [80.0, 60.0], [40.0, 10.0]])
    width = 12.0
    band = safety_band(path, width)
    points = rng.uniform(-10, 110, (4000, 2))
    distance = np.full(len(points), np.inf)
    for a, b in zip(path[:-1], path[1:]):
        d = b - a
        t = np.clip((points - a) @ d / (d @ d), 0, 1) if d.any() else np.zeros(len(points))
        distance = np.minimum(distance, np.linalg.norm(points - (a + t[:, None] * d), axis=1))
    inside = band.contains_points(points)
    radius = width / 2
    clear = np.abs(distance - radius) > 0.01 * radius  # the disc polygons are inscribed
    np.testing.assert_array_equal(inside[clear], distance[clear] < radius)
    assert inside.any() and not inside.all()


def test_figures_draw_from_a_plan(default_context: h.PlanningContext) -> None:
    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hpso_cpp import plot

    problem = default_context.problem
    config = h.PlannerConfig(
        iterations=40, max_restarts=1, snapshot_iterations=[0, 5, 20, 40], record_history=True
    )
    result = h.plan(default_context, config, "h-pso", 1)
    try:
        ax = plot.plot_plan(problem, result)
        width_m = problem.map.width * problem.map.resolution
        assert len(ax.patches) == 1 and ax.get_xlim() == (0.0, width_m)
        assert ax.get_xlabel() == "x (m)" and ax.get_ylabel() == "y (m)"
        assert ax.get_ylim()[1] > ax.get_ylim()[0]  # y up in metres
        pixels = plot.plot_plan(problem, result, units="px")
        assert pixels.get_xlim() == (-0.5, problem.map.width - 0.5)
        assert pixels.get_ylim()[0] > pixels.get_ylim()[1]  # y down in pixels
        assert ax.get_title().startswith("h-pso: ")
        fast = h.PlannerConfig(corridor_seed=True, refine=True, particles=1, iterations=0)
        staged = plot.plot_plan(problem, h.plan(default_context, fast, "h-pso", 1))
        assert staged.get_title().startswith("h-pso+corridor+refine: found")
        row = plot.plot_convergence(problem, result)
        assert [a.get_title().split(":")[0] for a in row] == [
            "iteration 0",
            "iteration 5",
            "iteration 20",
            "iteration 40",
        ]
        assert all(len(a.lines) >= config.particles for a in row)
        fitness_ax, weight_ax = plot.plot_learning_curve(result)
        assert "K_Bias = 400" in [t.get_text() for t in fitness_ax.get_legend().get_texts()]
        assert len(plot.plan_figure(problem, result).axes) == 3
        with pytest.raises(ValueError, match="no snapshots"):
            plot.plot_convergence(problem, h.plan(default_context, h.PlannerConfig(iterations=1)))
        with pytest.raises(ValueError, match="needs 4 Axes"):
            plot.plot_convergence(problem, result, [ax])
    finally:
        plt.close("all")


def test_defaults_are_the_papers_tables_2_and_4() -> None:
    config = h.PlannerConfig()
    assert (config.particles, config.vertices, config.iterations) == (10, 8, 300)
    assert config.velocity_limit == 40.0 and config.fixed_w_field == 0.5
    assert (config.pso.inertia, config.pso.cognitive, config.pso.social) == (0.4, 2.0, 2.0)
    assert (config.gsa.g0, config.gsa.alpha) == (400.0, 8.0)
    assert (config.ga.mutation_rate, config.ga.crossover_rate) == (0.1, 0.3)
    assert config.fuzzy.w_big == 1.0 and config.fuzzy.w_small == 0.0
    field = h.FieldConfig()
    assert (field.k_region, field.tau) == (2500.0, 35.0)
    fitness = h.FitnessConfig()
    assert (fitness.k_touch, fitness.k_clear, fitness.k_bias) == (100.0, 100.0, 400.0)


def test_history_off_gives_the_same_plan(easy: h.PlanningContext) -> None:
    assert not h.PlannerConfig().record_history  # off by default: the faster, same plan
    exact = h.PlannerConfig(iterations=80, record_history=True)
    lazy = h.PlannerConfig(iterations=80)
    for method in ("h-pso", "pso-native", "h-gsa", "ga-native"):
        a, b = h.plan(easy, exact, method, 5), h.plan(easy, lazy, method, 5)
        assert np.array_equal(a.path, b.path), method
        assert (a.fitness, a.evaluations, a.restarts) == (b.fitness, b.evaluations, b.restarts)
        assert len(a.history["iteration"]) == (a.restarts + 1) * 81, method
        assert len(b.history["iteration"]) == 0
