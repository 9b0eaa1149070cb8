"""The corridor search through Python: corridor_path, PlannerConfig.corridor_seed, the CLI."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import hpso_cpp as h
from hpso_cpp import _core, generator, planning
from hpso_cpp.cli import main
from hpso_cpp.experiments import sweep


def length(path: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(path, axis=0), axis=1).sum())


@pytest.fixture(scope="module")
def walls_context() -> h.PlanningContext:
    """200 x 200 px, w = 20 px: a wall across with a 24 px gap on the direct line, and a
    wide opening at the far left; start (100, 199), finish the top row."""
    bitmap = np.zeros((200, 200), np.uint8)
    bitmap[95:105, 40:88] = 1
    bitmap[95:105, 112:200] = 1
    problem = h.make_problem(
        bitmap, start=(100, 199), finish=((0, 0), (199, 0)), safety_width=20, edge="free"
    )
    return planning.context(problem)


def test_corridor_path_takes_the_narrow_gap_collision_free(
    walls_context: h.PlanningContext,
) -> None:
    path, stats = h.corridor_path(walls_context)
    assert isinstance(stats, h.CorridorStats) and stats.found
    assert path is not None and path.shape[1] == 2 and path.shape[0] >= 2
    assert walls_context.evaluator.evaluate(path).collision_free
    assert stats.length == pytest.approx(length(path))
    assert stats.length < 205.0  # through the gap, not round by the opening (about 290 px)
    assert path[0].tolist() == [100.0, 199.0] and path[-1, 1] == 0.0
    assert stats.expanded > 0 and stats.sight_checks >= stats.exact_checks >= 0
    assert "CorridorStats(found=True" in repr(stats)


def test_shifted_grids_find_the_same_gap(walls_context: h.PlanningContext) -> None:
    for offset in range(4):
        path, stats = h.corridor_path(walls_context, h.CorridorConfig(cell=4, offset=offset))
        assert path is not None and stats.length < 205.0
        assert walls_context.evaluator.evaluate(path).collision_free


def test_the_automatic_cell_is_a_quarter_of_the_safety_radius(
    walls_context: h.PlanningContext,
) -> None:
    assert h.CorridorConfig().cell == 0
    assert _core.auto_cell(20.0) == 6 and _core.auto_cell(12.5) == 4
    _, stats = h.corridor_path(walls_context)  # w = 20 px: radius 10, cell 3 (rounded 2.5)
    assert stats.cell == _core.auto_cell(10.0) == 3
    with pytest.raises(ValueError, match="offset"):
        h.corridor_path(walls_context, h.CorridorConfig(offset=3))
    with pytest.raises(ValueError):
        _core.auto_cell(-1.0)


def test_corridor_path_on_a_closed_field_returns_none() -> None:
    bitmap = np.zeros((120, 120), np.uint8)
    bitmap[50:60, :] = 1
    problem = h.make_problem(
        bitmap, start=(60, 119), finish=((0, 0), (119, 0)), safety_width=20, edge="free"
    )
    path, stats = h.corridor_path(planning.context(problem), h.CorridorConfig(cell=3))
    assert path is None and not stats.found and stats.length == 0.0


@pytest.mark.parametrize(
    ("settings", "error"),
    [
        ({"cell": -1}, ValueError),
        ({"cell": 65}, ValueError),
        ({"max_expansions": -1}, ValueError),
        ({"cell": 4, "offset": 4}, ValueError),
        ({"offset": -1}, ValueError),
        ({"cell": "6"}, TypeError),
        ({"cell": 2.5}, TypeError),
    ],
)
def test_corridor_config_rejects_bad_values(settings: dict[str, object], error: type) -> None:
    with pytest.raises(error):
        h.CorridorConfig(**settings)  # type: ignore[arg-type]


def test_a_config_changed_after_construction_is_checked_by_the_planner(
    walls_context: h.PlanningContext,
) -> None:
    bad = h.CorridorConfig()
    bad.cell = -1
    with pytest.raises(ValueError, match="corridor.cell"):
        h.corridor_path(walls_context, bad)
    config = h.PlannerConfig(corridor_seed=True)
    config.corridor = bad
    with pytest.raises(ValueError, match="corridor.cell"):
        h.plan(walls_context, config, "h-pso", 1)
    with pytest.raises(TypeError):
        h.corridor_path(walls_context, "cells")  # type: ignore[arg-type]


def test_seeded_plans_start_collision_free_and_record_the_search(
    walls_context: h.PlanningContext,
) -> None:
    config = h.PlannerConfig(
        record_history=False, corridor_seed=True, refine=True, stall_iterations=5
    )
    plain = h.PlannerConfig(record_history=False, refine=True, stall_iterations=5)
    for seed in (1, 2, 3):
        seeded = h.plan(walls_context, config, "h-pso", seed)
        assert seeded.collision_free and seeded.corridor_seeded
        assert (seeded.first_free_restart, seeded.first_free_iteration) == (0, 0)
        assert seeded.wall_ms >= seeded.corridor_ms > 0.0
        assert seeded.length < 205.0
        record = planning.result_to_dict(seeded)
        assert record["corridor"]["found"] and record["corridor"]["seeded"]
        assert record["corridor"]["length"] == pytest.approx(length(seeded.corridor_path))
        json.dumps(record)
        unseeded = h.plan(walls_context, plain, "h-pso", seed)
        assert unseeded.corridor_path.shape == (0, 2)
        assert "corridor" not in planning.result_to_dict(unseeded)
    # The same seed gives the same plan on any thread count.
    one = h.plan_batch(walls_context, [4, 5, 6], config, "h-pso", threads=1)
    two = h.plan_batch(walls_context, [4, 5, 6], config, "h-pso", threads=2)
    for a, b in zip(one, two, strict=True):
        np.testing.assert_array_equal(a.path, b.path)


@pytest.mark.parametrize(
    ("spread", "error"), [(-1.0, ValueError), (math.nan, ValueError), ("wide", TypeError)]
)
def test_corridor_spread_rejects_bad_values(spread: object, error: type) -> None:
    with pytest.raises(error):
        h.PlannerConfig(corridor_spread=spread)  # type: ignore[arg-type]
    config = h.PlannerConfig(corridor_seed=True)
    config.corridor_spread = -2.0
    with pytest.raises(ValueError, match="corridor_spread"):
        config.validate()


def test_a_swarm_spread_around_the_corridor_plans_as_well_and_repeats(
    walls_context: h.PlanningContext,
) -> None:
    settings = {"record_history": False, "corridor_seed": True, "refine": True}
    random_start = h.PlannerConfig(stall_iterations=5, **settings)
    around = h.PlannerConfig(stall_iterations=5, corridor_spread=4.0, **settings)
    around.snapshot_iterations = [0]
    for seed in (1, 2, 3):
        result = h.plan(walls_context, around, "h-pso", seed)
        assert result.collision_free and result.corridor_seeded
        assert result.length <= h.plan(walls_context, random_start, "h-pso", seed).length + 0.5
        start = np.asarray(result.snapshots[0]["paths"])
        assert start.shape == (10, 8, 2)  # M x N x 2, whatever the refined path's length
        assert np.abs(start[1:] - start[0]).max() <= 6 * 4.0
    one = h.plan_batch(walls_context, [4, 5, 6], around, "h-pso", threads=1)
    two = h.plan_batch(walls_context, [4, 5, 6], around, "h-pso", threads=2)
    for a, b in zip(one, two, strict=True):
        np.testing.assert_array_equal(a.path, b.path)


def test_corridor_and_refinement_reach_the_optimum_on_generated_fields() -> None:
    alone = h.PlannerConfig(
        record_history=False,
        corridor_seed=True,
        refine=True,
        particles=1,
        iterations=0,
        max_restarts=0,
    )
    for seed, preset in ((1, "adult"), (2, "kid"), (3, "adult"), (4, "kid")):
        field = generator.random_field(seed, preset=preset)
        ctx = planning.context(h.problem_from_field(field, 0.01))
        spec = _core.parse_field_spec(json.dumps(field.to_dict()))
        optimum = _core.field_shortest_path(spec, 0.01).length
        floor = _core.field_shortest_path(spec, 0.01, -_core.RASTER_COVER_BOUND).length
        result = h.plan(ctx, alone, "h-pso", 1)
        assert result.collision_free and result.evaluations == 1
        assert ctx.evaluator.evaluate(result.path).collision_free
        # Kid field 4: with the map's edge an obstacle the corridor takes a longer way
        # (1.026 L*; 1.007 with the edge free), which refinement cannot pull across.
        bound = 1.03 if (seed, preset) == (4, "kid") else 1.02
        assert floor - 1e-6 <= result.length <= bound * optimum


def test_sweep_variants_take_nested_configs_and_report_corridor_time() -> None:
    variant = sweep.Variant(
        "seeded", "h-pso", {"corridor_seed": True, "refine": True, "corridor": {"cell": 4}}
    )
    assert variant.planner_config().corridor.cell == 4
    with pytest.raises(ValueError):
        sweep.Variant("bad", "h-pso", {"corridor": {"cell": -1}}).planner_config()
    records = sweep.sweep_fields(2, variants=(variant,), workers=1, progress=False)
    assert all(r.collision_free and r.corridor_ms > 0 for r in records)
    table = sweep.markdown(sweep.summarise(records))
    assert "corridor ms" in table.splitlines()[0]


def test_cli_plan_with_the_corridor(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "plan.json"
    status = main(
        ["plan", "--seed", "1", "--corridor", "--refine", "--stall", "5", "--json", str(out)]
    )
    record = json.loads(out.read_text())
    assert status == 0 and record["collision_free"]
    planner_config = record["planner_config"]
    assert planner_config["corridor_seed"] and planner_config["corridor"]["cell"] == 0
    assert record["corridor"]["cell"] == 6  # a third of the adult robot's 20 px, rounded down
    assert record["corridor"]["seeded"]
    assert record["length_over_optimum"] < 1.005
    assert "corridor search (6 px cells)" in capsys.readouterr().out
    assert main(["plan", "--corridor", "--corridor-cell", "-1"]) == 2
    assert "corridor.cell" in capsys.readouterr().err
    assert main(["plan", "--corridor", "--corridor-spread", "-3"]) == 2
    assert "corridor_spread" in capsys.readouterr().err
    spread_out = tmp_path / "spread.json"
    argv = ["plan", "--corridor", "--corridor-spread", "5", "--refine", "--stall", "5"]
    assert main([*argv, "--json", str(spread_out)]) == 0
    spread_record = json.loads(spread_out.read_text())
    assert spread_record["planner_config"]["corridor_spread"] == 5.0
    assert spread_record["collision_free"] and spread_record["length_over_optimum"] < 1.005


@pytest.fixture(scope="module")
def zigzag_context() -> h.PlanningContext:
    """200 x 200 px, w = 10 px: a wall open only at the right, then one open only at the left;
    start (100, 199), finish the top row. Three vertices cannot follow that corridor."""
    bitmap = np.zeros((200, 200), np.uint8)
    bitmap[130:140, 0:165] = 1
    bitmap[60:70, 35:200] = 1
    problem = h.make_problem(
        bitmap, start=(100, 199), finish=((0, 0), (199, 0)), safety_width=10, edge="free"
    )
    return planning.context(problem)


@pytest.mark.parametrize("refine", [True, False])
def test_a_corridor_path_too_long_for_the_swarm_is_the_plan_at_once(
    zigzag_context: h.PlanningContext, refine: bool
) -> None:
    config = h.PlannerConfig(
        vertices=3, record_history=False, corridor_seed=True, refine=refine, stall_iterations=5
    )
    for seed in (1, 2):
        result = h.plan(zigzag_context, config, "h-pso", seed)
        assert result.corridor_path.shape[0] > 3 and not result.corridor_seeded
        assert result.collision_free and result.status == h.PlanStatus.FOUND
        assert (result.iterations, result.evaluations, result.restarts) == (0, 0, 0)
        if refine:
            assert result.unrefined_path.shape == result.corridor_path.shape
            assert result.length <= length(result.corridor_path) + 1e-9
        else:
            np.testing.assert_array_equal(result.path, result.corridor_path)
        assert h.path_fitness(zigzag_context.problem, result.path).collision_free
