"""The refinement stage through Python: refine_path, PlannerConfig.refine, the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import hpso_cpp as h
from hpso_cpp import _core, fields, generator, planning
from hpso_cpp.cli import main


@pytest.fixture(scope="module")
def block_context() -> h.PlanningContext:
    """200 x 200 px, one block left of centre, w = 30 px, start (100, 199), finish the top."""
    bitmap = np.zeros((200, 200), np.uint8)
    bitmap[80:120, 60:120] = 1
    problem = h.make_problem(
        bitmap, start=(100, 199), finish=((0, 0), (199, 0)), safety_width=30, edge="free"
    )
    return planning.context(problem)


def length(path: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())


def test_refine_path_wraps_the_block_within_half_a_percent_of_the_optimum(
    block_context: h.PlanningContext,
) -> None:
    rough = np.array([[100, 199], [150, 160], [170, 120], [160, 70], [140, 30], [150, 0]], float)
    before = rough.copy()
    refined, stats = h.refine_path(block_context, rough)
    np.testing.assert_array_equal(rough, before)  # the input is not modified
    assert stats.refined and stats.segment_checks > 0
    assert stats.length_before == pytest.approx(length(rough))
    assert stats.length_after == pytest.approx(length(refined))
    evaluator = block_context.evaluator
    assert evaluator.evaluate(refined).collision_free
    # The optimum around the block's pixel centres [60, 119] x [80, 119] at clearance 15.
    optimum = _core.shortest_path(
        [np.array([[60, 80], [119, 80], [119, 119], [60, 119]], float)],
        (100, 199),
        ((0, 0), (199, 0)),
        15.0,
        200,
        200,
    )
    assert optimum.length - 1e-6 <= stats.length_after <= 1.005 * optimum.length


def test_refine_path_leaves_a_colliding_path_alone(block_context: h.PlanningContext) -> None:
    through = np.array([[100, 199], [90, 100], [100, 0]], float)
    refined, stats = h.refine_path(block_context, through)
    assert not stats.refined
    np.testing.assert_array_equal(refined, through)


@pytest.mark.parametrize(
    ("path", "error"),
    [
        (np.zeros((1, 2)), ValueError),
        (np.zeros((3, 3)), ValueError),
        (np.array([[0.0, 0.0], [np.nan, 1.0]]), ValueError),
        (np.array([[0.0, 0.0], [500.0, 1.0]]), ValueError),
        ("path", TypeError),
    ],
)
def test_refine_path_rejects_bad_paths(
    block_context: h.PlanningContext, path: object, error: type[Exception]
) -> None:
    with pytest.raises(error):
        h.refine_path(block_context, path)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "settings",
    [
        {"sample_spacing": 0.0},
        {"max_rounds": -1},
        {"bisection_steps": 61},
        {"max_vertices": 1},
        {"split_angle": float("nan")},
        {"min_gain": -1.0},
    ],
)
def test_refine_config_rejects_bad_values(settings: dict[str, float]) -> None:
    with pytest.raises(ValueError, match="refine"):
        h.RefineConfig(**settings)  # type: ignore[arg-type]
    # A config changed after construction is checked when the planner validates it.
    config = h.PlannerConfig()
    bad = h.RefineConfig()
    for key, value in settings.items():
        setattr(bad, key, value)
    config.refinement = bad
    with pytest.raises(ValueError, match="refine"):
        config.validate()


def test_planner_refinement_on_generated_fields_is_free_and_never_longer() -> None:
    config = h.PlannerConfig(record_history=False, refine=True, stall_iterations=10)
    faithful = h.PlannerConfig(record_history=False, stall_iterations=10)
    for seed in (1, 2):
        field = generator.random_field(seed, preset="kid")
        ctx = planning.context(h.problem_from_field(field, 0.01))
        spec = _core.parse_field_spec(json.dumps(field.to_dict()))
        floor = _core.field_shortest_path(spec, 0.01, -_core.RASTER_COVER_BOUND).length
        for plan_seed in (1, 2, 3):
            refined = h.plan(ctx, config, "h-pso", plan_seed)
            plain = h.plan(ctx, faithful, "h-pso", plan_seed)
            # The refinement starts from exactly the faithful planner's path.
            np.testing.assert_array_equal(refined.unrefined_path, plain.path)
            assert refined.unrefined_length == plain.length
            assert refined.collision_free == plain.collision_free
            if plain.collision_free:
                assert refined.refine_stats.refined
                assert ctx.evaluator.evaluate(refined.path).collision_free
                assert floor - 1e-6 <= refined.length <= plain.length
                assert refined.wall_ms >= refined.refine_ms >= 0.0
            record = planning.result_to_dict(refined)
            assert record["refinement"]["unrefined_length"] == plain.length
    assert h.plan(ctx, faithful, "h-pso", 1).unrefined_path.shape == (0, 2)


def test_stall_iterations_shortens_a_found_plan(block_context: h.PlanningContext) -> None:
    full = h.plan(block_context, h.PlannerConfig(record_history=False), "h-pso", 4)
    early = h.plan(
        block_context, h.PlannerConfig(record_history=False, stall_iterations=5), "h-pso", 4
    )
    assert full.collision_free and early.collision_free
    assert early.iterations < full.iterations
    with pytest.raises(ValueError, match="stall_iterations"):
        h.PlannerConfig(stall_iterations=-1)


def test_cli_plan_refine_and_optimal(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    summary = tmp_path / "refined.json"
    status = main(["plan", "--seed", "1", "--refine", "--stall", "10", "--json", str(summary)])
    record = json.loads(summary.read_text())
    assert status == 0 and record["collision_free"]
    assert record["planner_config"]["refine"] and record["planner_config"]["stall_iterations"] == 10
    assert record["length"] <= record["refinement"]["unrefined_length"]
    assert "refinement:" in capsys.readouterr().out

    optimal = tmp_path / "optimal.json"
    plot = tmp_path / "optimal.png"
    assert main(["plan", "--method", "optimal", "--json", str(optimal), "--plot", str(plot)]) == 0
    record = json.loads(optimal.read_text())
    assert record["method"] == "optimal" and record["collision_free"]
    # At the raster's safe margin the path is a little longer than L* (margin 0).
    assert 1.0 < record["length_over_optimum"] < 1.02
    assert plot.read_bytes()[:4] == b"\x89PNG"


def test_cli_plan_on_a_field_json_knows_its_optimum(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    field_path = tmp_path / "field.json"
    field_path.write_text(json.dumps(generator.random_field(3, preset="kid").to_dict()))
    summary = tmp_path / "plan.json"
    main(["plan", str(field_path), "--seed", "2", "--iterations", "40", "--json", str(summary)])
    record = json.loads(summary.read_text())
    assert record["optimal_length_px"] > 0
    assert "(field 'fira-kid" in record["source"] or "field '" in record["source"]
    assert main(["plan", "--method", "optimal", str(field_path)]) == 0
    capsys.readouterr()


def test_cli_optimal_on_a_bitmap_map(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bitmap = np.zeros((120, 100), np.uint8)
    bitmap[50:60, 30:100] = 1
    np.save(tmp_path / "map.npy", bitmap)
    out = tmp_path / "optimal.json"
    args = ["plan", str(tmp_path / "map.npy"), "--method", "optimal", "--safety-width", "0.2"]
    args += ["--pixels", "--edge", "free", "--finish", "0", "0", "99", "0"]
    assert main([*args, "--start", "60", "119", "--json", str(out)]) == 0
    record = json.loads(out.read_text())
    assert record["computed_on"] == "bitmap" and record["collision_free"]
    assert record["optimal_length_px"] is None
    # Round the wall's left end: longer than the straight 119 px drop.
    assert 119.0 < record["length"] < 160.0
    assert "the bitmap's obstacle outlines" in capsys.readouterr().out
    # A start segment along the bottom edge: refused with a hint.
    assert main([*args, "--start", "0", "119", "99", "119"]) == 2
    assert "needs a point start" in capsys.readouterr().err
    # A bitmap has no start and goal of its own.
    assert main(args[:6]) == 2
    assert "give --start X Y and --goal X Y" in capsys.readouterr().err
    (tmp_path / "bad.json").write_text("[1, 2]")
    assert main(["plan", str(tmp_path / "bad.json")]) == 2
    assert "field description" in capsys.readouterr().err


def test_default_field_refinement_reaches_the_optimum() -> None:
    """On the built-in field the refined H-PSO plan is within 0.5 % of L* for most seeds."""
    ctx = planning.context(h.default_problem())
    spec = _core.parse_field_spec(json.dumps(fields.default_field().to_dict()))
    optimum = _core.field_shortest_path(spec, 0.01).length
    config = h.PlannerConfig(record_history=False, refine=True, stall_iterations=10)
    ratios = [r.length / optimum for r in h.plan_batch(ctx, list(range(1, 11)), config)]
    assert sum(ratio <= 1.005 for ratio in ratios) >= 8
    assert min(ratios) >= 0.99


def test_refine_candidates_keep_the_shortest(block_context: h.PlanningContext) -> None:
    one = h.PlannerConfig(record_history=False, refine=True, stall_iterations=10)
    many = h.PlannerConfig(
        record_history=False, refine=True, stall_iterations=10, refine_candidates=10
    )
    for seed in (1, 2, 3):
        a, b = h.plan(block_context, one, "h-pso", seed), h.plan(block_context, many, "h-pso", seed)
        np.testing.assert_array_equal(a.unrefined_path, b.unrefined_path)
        assert a.refine_candidates == 1 and 1 <= b.refine_candidates <= 10
        assert b.length <= a.length + 1e-9
    with pytest.raises(ValueError, match="refine_candidates"):
        h.PlannerConfig(refine_candidates=0)


def test_refined_plans_do_not_depend_on_the_thread_count(block_context: h.PlanningContext) -> None:
    config = h.PlannerConfig(
        record_history=False, refine=True, stall_iterations=10, refine_candidates=3
    )
    one = h.plan_batch(block_context, list(range(8)), config, threads=1)
    two = h.plan_batch(block_context, list(range(8)), config, threads=2)
    for a, b in zip(one, two):
        np.testing.assert_array_equal(a.path, b.path)
        assert a.refine_stats.segment_checks == b.refine_stats.segment_checks
