"""The field sweep: records, summaries and the table, on a few small fields."""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import pytest

from hpso_cpp import _core, fields, measures
from hpso_cpp.experiments import sweep

QUICK = (
    sweep.Variant("paper", "h-pso", {"iterations": 60}),
    sweep.Variant("refined", "h-pso", {"iterations": 60, "refine": True, "stall_iterations": 5}),
)


@pytest.fixture(scope="module")
def records() -> list[sweep.SweepRecord]:
    return sweep.sweep_fields(4, variants=QUICK, plans_per_field=2, workers=1, progress=False)


def test_records_cover_every_field_variant_and_seed(records: list[sweep.SweepRecord]) -> None:
    assert len(records) == 4 * 2 * 2
    assert [r.preset for r in records[::4]] == ["adult", "kid", "adult", "kid"]
    assert {r.field_seed for r in records} == {1, 2, 3, 4}
    for k in range(0, len(records), 2):  # within a field and variant, seeds in order
        assert [r.plan_seed for r in records[k : k + 2]] == [1, 2]
        assert records[k].variant == records[k + 1].variant
    for r in records:
        assert r.optimum > 0
        if r.collision_free:
            assert r.ratio == pytest.approx(r.length / r.optimum)
            assert r.ratio > 0.98  # raster vs polygons allows a hair below 1
        else:
            assert math.isnan(r.ratio)
    # The refined variant starts from the same swarm and is never longer when both are free.
    paper = {(r.field_seed, r.plan_seed): r for r in records if r.variant == "paper"}
    for r in records:
        if r.variant == "refined" and r.collision_free:
            assert r.refine_ms > 0
            base = paper[(r.field_seed, r.plan_seed)]
            assert r.iterations <= base.iterations


def test_results_do_not_depend_on_the_executor(records: list[sweep.SweepRecord]) -> None:
    with ThreadPoolExecutor(2) as pool:
        again = sweep.sweep_fields(
            4, variants=QUICK, plans_per_field=2, executor=pool, progress=False
        )
    strip = [(r.field_seed, r.variant, r.plan_seed, r.length, r.collision_free) for r in records]
    assert strip == [
        (r.field_seed, r.variant, r.plan_seed, r.length, r.collision_free) for r in again
    ]


def test_summary_and_table(records: list[sweep.SweepRecord], tmp_path: Path) -> None:
    summaries = sweep.summarise(records)
    assert [s.variant for s in summaries] == ["paper", "refined"]
    for s in summaries:
        free = [r for r in records if r.variant == s.variant and r.collision_free]
        assert s.plans == 8 and s.fields == 4
        assert s.success_rate == pytest.approx(len(free) / 8)
        if free:
            assert s.ratio_max == pytest.approx(max(r.ratio for r in free))
            assert s.within[1.02] == pytest.approx(sum(r.ratio <= 1.02 for r in free) / len(free))
    table = sweep.markdown(summaries)
    assert table.count("\n") == 3 and "| refined | 4 | 8 |" in table
    sweep.write_csv(records, tmp_path / "r.csv")
    lines = (tmp_path / "r.csv").read_text().splitlines()
    assert len(lines) == 17 and lines[0].startswith("field_seed,preset,variant")


@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        ({"count": 0}, ValueError),
        ({"count": 1.5}, TypeError),
        ({"count": 1, "presets": ("giant",)}, ValueError),
        ({"count": 1, "presets": "adult"}, ValueError),
        ({"count": 1, "variants": (QUICK[0], QUICK[0])}, ValueError),
        ({"count": 1, "variants": (sweep.Variant("x", "a-star"),)}, ValueError),
        ({"count": 1, "variants": (sweep.Variant("x", "h-pso", {"particles": 0}),)}, ValueError),
        (
            {"count": 1, "variants": (sweep.Variant("x", "h-pso", {"record_history": True}),)},
            ValueError,
        ),
        ({"count": 1, "resolution": -0.01}, ValueError),
        ({"count": 1, "plans_per_field": 0}, ValueError),
    ],
)
def test_bad_arguments_fail_before_any_work(
    kwargs: dict[str, object], error: type[Exception]
) -> None:
    with pytest.raises(error):
        sweep.sweep_fields(progress=False, workers=1, **kwargs)  # type: ignore[arg-type]


def test_the_raster_optimum_is_reachable_and_bounds_the_plans(
    records: list[sweep.SweepRecord],
) -> None:
    floor = 1 - 0.005  # the raster's pixel centres lie up to ~1 px inside the polygons
    for r in records:
        assert r.optimum_map >= floor * r.optimum
        if r.collision_free:
            assert r.ratio_map == pytest.approx(r.length / r.optimum_map)
            # L*map at the cover margin bounds every collision-free path from below.
            assert r.ratio_map >= 1.0 - 1e-9
            assert r.ratio_open == pytest.approx(r.length / r.optimum_open)
        # Closing the gaps of exactly w can only lengthen the raster's optimum.
        assert r.optimum_open >= r.optimum_map - 1e-6
    for s in sweep.summarise(records):
        assert s.ratio_map_max is not None and set(s.within_map) == set(sweep.RATIO_BOUNDS)
        assert s.ratio_open_min is not None and s.ratio_open_max is not None
        assert s.ratio_open_min <= s.ratio_open_max <= s.ratio_map_max + 1e-9


def test_the_polygon_bracket_holds_on_every_plan(records: list[sweep.SweepRecord]) -> None:
    for r in records:
        assert r.optimum_floor < r.optimum < r.optimum_safe
        assert r.optimum_safe_free  # the safe margin's path is collision free on the raster
        if r.collision_free:
            assert r.ratio_floor == pytest.approx(r.length / r.optimum_floor)
            assert r.ratio_floor >= 1.0 - 1e-9
            # Collision free on the raster keeps more than w/2 - RASTER_COVER_BOUND.
            assert r.clearance_margin > -_core.RASTER_COVER_BOUND
            assert r.ratio_safe == pytest.approx(r.length / r.optimum_safe)
        else:
            assert math.isnan(r.ratio_floor) and math.isnan(r.ratio_safe)
    for s in sweep.summarise(records):
        assert s.safe_free_fields == s.fields == 4
        assert s.ratio_floor_min is not None and s.ratio_floor_min >= 1.0 - 1e-9
        assert s.ratio_safe_median is not None and s.ratio_safe_max is not None
        assert s.ratio_safe_median <= s.ratio_safe_max
        assert s.clearance_margin_min is not None and s.clearance_margin_median is not None
        assert -_core.RASTER_COVER_BOUND < s.clearance_margin_min <= s.clearance_margin_median


def test_variants_take_turns_at_planning_first(monkeypatch: pytest.MonkeyPatch) -> None:
    # Six fields alternate adult, kid; the turns advance once per pair, so each of the three
    # variants goes first on one adult and one kid field. The records keep variant order.
    from hpso_cpp import planning

    three = (*QUICK, sweep.Variant("few", "h-pso", {"iterations": 20}))
    label_of = {(60, False): "paper", (60, True): "refined", (20, False): "few"}
    order: list[str] = []
    real_plan = planning.plan

    def logged(*args: object, **kwargs: object) -> object:
        config = args[1]
        order.append(label_of[(config.iterations, config.refine)])  # type: ignore[attr-defined]
        return real_plan(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(planning, "plan", logged)
    records = sweep.sweep_fields(6, variants=three, workers=1, progress=False)
    firsts = order[::3]
    assert firsts == ["paper", "paper", "refined", "refined", "few", "few"]
    assert [r.variant for r in records] == [v.label for v in three] * 6
    assert sorted(order[3:6]) == sorted(v.label for v in three)
    monkeypatch.undo()
    # On field 1 "few" plans second; alone it plans first, with the same result.
    alone = sweep.sweep_fields(1, first_seed=1, variants=three[2:], workers=1, progress=False)
    assert records[2].variant == "few" and records[2].length == alone[0].length


@pytest.mark.parametrize(
    ("seed", "low", "high"),
    [
        (494, 0.95, 0.97),  # through a gap the raster opens, 0.7 mm narrower than the robot
        (636, 1.05, 1.07),  # round a gap the raster closes, 5 mm wider than the robot
    ],
)
def test_the_raster_decides_gaps_within_a_pixel_of_the_robot_width(
    seed: int, low: float, high: float
) -> None:
    no_swarm = next(v for v in sweep.DEFAULT_VARIANTS if v.label.endswith("no swarm"))
    (record,) = sweep.sweep_fields(
        1, presets=("kid",), first_seed=seed, variants=(no_swarm,), workers=1, progress=False
    )
    assert record.collision_free
    assert low < record.ratio < high  # against L*, the plan is far off either way
    assert record.ratio_floor >= 1.0 and record.ratio_safe < 1.005  # inside the bracket
    assert record.ratio_open < 1.002


def test_map_cover_margin() -> None:
    assert measures.map_cover_margin(12.5) == pytest.approx(12.5 - math.sqrt(12.5**2 - 0.5))
    assert 0.0 < measures.map_cover_margin(20.0) < 0.02
    assert measures.map_cover_margin(0.5) == 0.5  # below 1/sqrt(2) the discs cover no edge


def test_a_gap_of_exactly_w_counts_for_the_bound_but_not_for_the_open_optimum() -> None:
    # Kid field 306: L* and L*map pass between two obstacles whose nearest pixel centres lie
    # exactly 25 px = w apart, a gap the fitness check closes. The planner goes round; the
    # open-gap optimum says that this is the raster's rule, not the planner's excess.
    no_swarm = next(v for v in sweep.DEFAULT_VARIANTS if v.label.endswith("no swarm"))
    (record,) = sweep.sweep_fields(
        1, presets=("kid",), first_seed=306, variants=(no_swarm,), workers=1, progress=False
    )
    assert record.collision_free
    assert record.optimum_open > 1.015 * record.optimum_map
    assert record.ratio_map > 1.015
    assert record.ratio_open < 1.002


def test_polygon_clearance_is_exact_on_a_hand_made_field() -> None:
    # One 0.2 x 0.2 m block on a 3 x 3 m field; w = 0.4 m.
    block = [[1.0, 1.0], [1.2, 1.0], [1.2, 1.2], [1.0, 1.2]]
    field_ = fields.field_from_dict(
        {
            "name": "block",
            "width": 3.0,
            "height": 3.0,
            "start": [0.5, 0.5],
            "finish": [[0.0, 2.8], [3.0, 2.8]],
            "safety_width": 0.4,
            "obstacles": [{"kind": "wall", "polygon": block}],
        }
    )
    clearance = measures.polygon_clearance
    assert clearance(field_, [[0.5, 0.9], [1.5, 0.9]]) == pytest.approx(0.1)
    assert clearance(field_, [[1.3, 1.3], [1.5, 1.5]]) == pytest.approx(math.sqrt(0.02))
    assert clearance(field_, [[0.5, 1.1], [1.5, 1.1]]) == 0.0  # through the block
    assert clearance(field_, [[1.1, 1.1]]) == 0.0  # a point inside
    assert clearance(field_, [[1.1, 1.5]]) == pytest.approx(0.3)
    # In pixels at 1 cm/px: 0.1 m clearance is 10 px short of w/2 = 20 px.
    path_px = field_.to_pixels([[0.5, 0.9], [1.5, 0.9]], 0.01)
    assert measures.polygon_margin(field_, path_px, 0.01) == pytest.approx(-10.0)
    empty = fields.field_from_dict(field_.to_dict() | {"obstacles": []})
    assert clearance(empty, [[0.5, 0.9], [1.5, 0.9]]) == math.inf
    for bad in ([], [1.0, 2.0], [[0.5, math.nan]], [[0.5, 0.9, 1.0]]):
        with pytest.raises(ValueError):
            clearance(field_, bad)
    with pytest.raises(TypeError):
        clearance(field_, [["a", "b"]])


def test_the_literal_draws_variant_turns_off_the_three_swarm_choices() -> None:
    assert sweep.extra_variants() == []
    (literal,) = sweep.extra_variants(literal_draws=True)
    config = literal.planner_config()
    assert not (config.start_off_obstacles or config.ordered_restarts or config.reflect_at_box)
    assert config.particles == 10 and config.max_restarts == 3  # the paper's H-PSO otherwise
    default = _core.PlannerConfig()
    assert default.start_off_obstacles and default.ordered_restarts and default.reflect_at_box


def test_the_random_restarts_variant_turns_off_the_free_space_restarts() -> None:
    (random,) = sweep.extra_variants(random_restarts=True)
    config = random.planner_config()
    assert not config.free_space_restarts and config.max_restarts == 3
    assert config.start_off_obstacles and config.ordered_restarts and config.reflect_at_box
    assert _core.PlannerConfig().free_space_restarts


def test_edge_repulsion_variants_plan_on_a_field_whose_sides_repel(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    from hpso_cpp import planning

    strips = sweep.extra_variants(edge_strips=[1.0, 5.0])
    assert [v.field_config for v in strips] == [
        {"edge_repulsion": True, "edge_strip": 1.0},
        {"edge_repulsion": True, "edge_strip": 5.0},
    ]
    assert strips[0].planner_config().particles == _core.PlannerConfig().particles
    seen: list[tuple[bool, float]] = []
    real_context = planning.context

    def logged(*args: object, **kwargs: object) -> object:
        config = args[1]
        seen.append((config.edge_repulsion, config.edge_strip))  # type: ignore[attr-defined]
        return real_context(*args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(planning, "context", logged)
    quick = [sweep.Variant(QUICK[0].label, "h-pso", {"iterations": 20})] + [
        sweep.Variant(v.label, "h-pso", {"iterations": 20}, v.field_config) for v in strips
    ]
    records = sweep.sweep_fields(1, variants=quick, workers=1, progress=False)
    assert [r.variant for r in records] == [v.label for v in quick]
    assert sorted(seen) == [(False, 1.0), (True, 1.0), (True, 5.0)]  # one context per field
