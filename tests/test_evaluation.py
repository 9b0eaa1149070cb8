"""The Table 5 evaluation: metric definitions on hand-made data, executor independence,
outputs, the L* bound and the ``hpso table5`` command."""

from __future__ import annotations

import concurrent.futures
import csv
import dataclasses
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import hpso_cpp as h
from hpso_cpp.cli import main
from hpso_cpp.experiments import table5 as ev

# --------------------------------------------------------------------------------------------
# curve metrics


def test_mean_curve_pads_shorter_runs_with_their_final_value() -> None:
    curve = ev.mean_curve([[1.0, 2.0], [1.0, 2.0, 3.0, 4.0]])
    np.testing.assert_array_equal(curve, [1.0, 2.0, 2.5, 3.0])
    with pytest.raises(ValueError):
        ev.mean_curve([])


def test_convergence_and_kbias_iterations_of_a_run_averaged_curve() -> None:
    runs = [
        [100.0, 100.0, 450.0, 480.0, 490.0],
        [90.0, 410.0, 420.0, 470.0, 490.0],
    ]
    curve = ev.mean_curve(runs)  # 95, 255, 435, 475, 490
    np.testing.assert_allclose(curve, [95.0, 255.0, 435.0, 475.0, 490.0])
    assert ev.convergence_iteration(curve) == 3  # 0.95 * 490 = 465.5
    assert ev.threshold_iteration(curve, 400.0) == 2
    # Reaching 95 % counts (>=); exceeding K_Bias must be strict (>).
    assert ev.convergence_iteration([0.0, 95.0, 100.0]) == 1
    assert ev.threshold_iteration([399.0, 400.0, 400.5], 400.0) == 2
    # A row whose average never exceeds K_Bias has no such iteration (blank in the paper).
    assert ev.threshold_iteration([90.0, 200.0, 357.7], 400.0) is None
    assert ev.convergence_iteration([90.0, 200.0, 357.7]) == 2
    assert ev.convergence_iteration([50.0, 50.0]) == 0


def _record(**values: Any) -> ev.RunRecord:
    base: dict[str, Any] = {
        "row": "h-pso w_B=1.0",
        "method": "h-pso",
        "w_big": 1.0,
        "map": "m",
        "seed": 1,
        "status": "found",
        "collision_free": True,
        "fitness": 490.0,
        "touch": 0.0,
        "length": 500.0,
        "ratio": 1.1,
        "clearance": 25.0,
        "turns": 4,
        "turning_angle": 100.0,
        "wall_ms": 10.0,
        "iterations": 300,
        "restarts": 0,
        "evaluations": 3010,
        "first_free_restart": 0,
        "first_free_iteration": 7,
        "path": ((0.0, 0.0), (1.0, 1.0)),
    }
    base.update(values)
    return ev.RunRecord(**base)


def test_summarise_counts_paper_metrics_over_all_runs_and_path_metrics_over_successes() -> None:
    records = [
        _record(seed=1, fitness=480.0, ratio=1.2, clearance=22.0, wall_ms=10.0, turns=6),
        _record(seed=2, fitness=460.0, ratio=1.0, clearance=30.0, wall_ms=30.0, turns=2),
        _record(
            seed=3,
            collision_free=False,
            status="not-found",
            fitness=60.0,
            ratio=0.9,
            clearance=3.0,
            wall_ms=20.0,
            first_free_iteration=-1,
            first_free_restart=-1,
        ),
        _record(seed=4, fitness=500.0, ratio=1.1, clearance=26.0, wall_ms=40.0, turns=4),
    ]
    curve = [100.0, 300.0, 360.0, 370.0, 375.0]  # ends at the final averaged fitness
    m = ev.summarise("h-pso w_B=1.0", "m", records, curve)
    assert m.runs == 4 and m.successes == 3
    assert m.success_rate == 75.0
    assert m.final_fitness == pytest.approx(375.0)
    assert m.convergence_iteration == 2  # 360 >= 0.95 * 375 = 356.25 > 300
    assert m.kbias_iteration is None  # 75 % success: the average stays below 400
    assert m.run_time_s == pytest.approx(0.1)
    assert m.ms_per_plan_median == pytest.approx(25.0)
    assert m.ratio_median == pytest.approx(1.1) and m.ratio_max == pytest.approx(1.2)
    assert m.clearance_min == 22.0  # the failed run's 3 px is not a success
    assert m.turns_mean == pytest.approx(4.0)
    empty = ev.summarise("x", "m", [records[2]], [50.0, 60.0])
    assert empty.success_rate == 0.0 and empty.ratio_median is None
    assert empty.kbias_iteration is None and empty.clearance_min is None


# --------------------------------------------------------------------------------------------
# path metrics


def _walk(start: tuple[float, float], headings_deg: list[float], step: float = 10.0) -> list:
    """The polyline from ``start`` taking one ``step`` per heading (degrees, y down)."""
    points = [np.array(start, dtype=np.float64)]
    for heading in headings_deg:
        angle = math.radians(heading)
        points.append(points[-1] + step * np.array([math.cos(angle), math.sin(angle)]))
    return [tuple(p) for p in points]


def test_turns_and_turning_angle_of_a_known_polyline() -> None:
    path = _walk((0.0, 0.0), [0.0, 90.0, 45.0, 45.0, 45.8, 47.3])
    path.insert(3, path[3])  # a repeated vertex has no heading: dropped
    angles = ev.turning_angles(path)
    np.testing.assert_allclose(angles, [90.0, 45.0, 0.0, 0.8, 1.5], atol=1e-9)
    turns, total = ev.turning_stats(path)
    assert turns == 3  # 90, 45 and 1.5; 0 and 0.8 stay below 1 degree
    assert total == pytest.approx(90.0 + 45.0 + 0.8 + 1.5)
    # Headings wrap: from 170 to -170 degrees is a 20 degree turn; a U-turn is 180.
    np.testing.assert_allclose(ev.turning_angles(_walk((0, 0), [170.0, -170.0])), [20.0])
    np.testing.assert_allclose(ev.turning_angles([(0, 0), (5, 0), (1, 0)]), [180.0])
    assert ev.turning_stats([(0.0, 0.0), (3.0, 4.0)]) == (0, 0.0)


def test_clearance_of_a_known_path_on_a_known_map() -> None:
    bitmap = np.zeros((40, 60), np.uint8)
    bitmap[10, 20] = 1  # one obstacle pixel centred at (20, 10)
    bitmap[30:33, 50:53] = 1  # a block with centres x, y in [50, 52] x [30, 32]
    # Horizontal along y = 0 from x = 0 to 40: the single pixel is 10 px away.
    assert ev.path_clearance(bitmap, [(0.0, 0.0), (40.0, 0.0)]) == pytest.approx(10.0)
    # The segment (0, 0) - (40, 20) passes the point (20, 10) exactly: clearance 0.
    assert ev.path_clearance(bitmap, [(0.0, 0.0), (40.0, 20.0)]) == pytest.approx(0.0, abs=1e-12)
    # Ending at (44, 30): the nearest block centre (50, 30) is 6 px off; the single pixel
    # is sqrt(24^2 + 20^2) from the end and farther from the rest of the last segment.
    path = [(0.0, 30.0), (20.0, 30.0), (44.0, 30.0)]
    assert ev.path_clearance(bitmap, path) == pytest.approx(min(6.0, 20.0))
    # One vertex: distance to a point. An empty map: infinite.
    assert ev.path_clearance(bitmap, [(23.0, 14.0)]) == pytest.approx(5.0)
    assert ev.path_clearance(np.zeros((5, 5), np.uint8), [(0.0, 0.0), (4.0, 4.0)]) == math.inf
    obstacle_map = h.ObstacleMap(bitmap, 0.01, edge=h.MapEdge.FREE)
    assert ev.path_clearance(obstacle_map, path) == ev.path_clearance(bitmap, path)


def test_clearance_agrees_with_the_distance_map_and_decides_collision_freedom(
    rng: np.random.Generator,
) -> None:
    from conftest import random_map

    for _ in range(5):
        bitmap = random_map(rng, 90, 70, rects=5)
        problem = h.make_problem(bitmap, safety_width=12.0, edge="free")
        distance = np.asarray(problem.map.distance, dtype=np.float64)
        for _ in range(20):
            path = rng.uniform([0, 0], [69, 89], size=(5, 2))
            clearance = ev.path_clearance(problem.map, path)
            # The distance map sampled densely at the nearest pixel centre differs from the
            # distance at the sample by at most that pixel's offset (<= sqrt(0.5) px).
            samples = np.concatenate(
                [np.linspace(p0, p1, 200) for p0, p1 in zip(path[:-1], path[1:])]
            )
            cols, rows = np.floor(samples + 0.5).astype(int).T
            sampled = float(distance[rows, cols].min())
            assert clearance - 0.71 <= sampled <= clearance + 0.71 + 0.5
            # The fitness counts obstacle pixel centres within w / 2 of the path.
            free = h.path_fitness(problem, path).collision_free
            assert free == (clearance > problem.safety_width / 2)


# --------------------------------------------------------------------------------------------
# rows, paper numbers, configuration


def test_rows_follow_the_paper_and_every_row_has_its_paper_numbers() -> None:
    keys = [row.key for row in ev.TABLE5_ROWS]
    assert len(keys) == 15 and keys[0] == "h-pso w_B=1.0" and keys[-1] == "ga-native"
    assert keys[5:7] == ["pso-pfn", "pso-native"] and keys[12:14] == ["gsa-pfn", "gsa-native"]
    assert set(keys) == set(ev.PAPER_TABLE5)
    for paper in ev.PAPER_TABLE5.values():
        # The blank K_Bias cells are exactly the rows whose average stays below 400.
        assert (paper.kbias_iteration is None) == (paper.final_fitness < 400.0)
    assert ev.select_rows("paper") == ev.TABLE5_ROWS
    assert ev.select_rows("all") == ev.TABLE5_ROWS + ev.REFINED_ROWS
    (refined,) = ev.select_rows("h-pso+refine")
    assert refined.refine and refined.key == "h-pso+refine w_B=1.0"
    assert refined.title == "Hybrid PSO + refine" and refined.key not in ev.PAPER_TABLE5
    (seeded,) = ev.select_rows("h-pso+corridor+refine")
    assert seeded.corridor and seeded.refine and seeded.key == "h-pso+corridor+refine w_B=1.0"
    assert seeded.title == "Hybrid PSO + corridor + refine"
    assert seeded in ev.select_rows("all") and seeded not in ev.select_rows("paper")
    assert [r.key for r in ev.select_rows("ga-native, h-gsa@0.8")] == [
        "h-gsa w_B=0.8",
        "ga-native",
    ]
    assert len(ev.select_rows(["h-pso"])) == 5
    with pytest.raises(ValueError, match="unknown row"):
        ev.select_rows("h-pso,nonsense")


def test_task_config_sets_restarts_history_w_big_and_overrides() -> None:
    task = ev.Task(
        0,
        ev.Row("h-gsa", 0.7),
        0,
        "m",
        "",
        0.01,
        (1,),
        max_restarts=2,
        overrides=(("iterations", 40), ("pso.inertia", 0.5)),
    )
    config = task.config()
    assert config.max_restarts == 2 and config.record_history
    assert config.fuzzy.w_big == pytest.approx(0.7)
    assert config.iterations == 40 and config.pso.inertia == pytest.approx(0.5)
    assert config.particles == h.PlannerConfig().particles
    for bad in (
        {"time_budget_ms": 5.0},
        {"fuzzy.w_big": 0.8},
        {"nonsense": 1},
        {"iterations": 2.5},
    ):
        with pytest.raises(ValueError):
            ev.run_table5([], runs=1, config_overrides=bad)


# --------------------------------------------------------------------------------------------
# end to end

ROWS = "h-pso@1.0,gsa-pfn"
OVERRIDES = {"iterations": 40}


@pytest.fixture(scope="module")
def small_maps() -> list[ev.EvalMap]:
    return ev.table5_maps(1, ["kid"])  # the default field and kid-1


@pytest.fixture(scope="module")
def pooled(small_maps: list[ev.EvalMap]) -> ev.Table5Result:
    """The tiny evaluation on the default executor: a local process pool."""
    return ev.run_table5(
        small_maps, ROWS, runs=3, config_overrides=OVERRIDES, workers=2, progress=False
    )


def _comparable(result: ev.Table5Result) -> list[list[Any]]:
    """The CSV rows without the wall time, which no executor can repeat."""
    skip = ev.CSV_COLUMNS.index("wall_ms")
    return [[v for k, v in enumerate(r.csv_row()) if k != skip] for r in result.records]


def test_the_process_pool_gives_sorted_complete_results(pooled: ev.Table5Result) -> None:
    keys = [(r.row, r.map, r.seed) for r in pooled.records]
    assert keys == [
        (row, name, seed)
        for row in ("h-pso w_B=1.0", "gsa-pfn")
        for name in ("default", "kid-1")
        for seed in (1, 2, 3)
    ]
    assert all(r.iterations == 40 and r.restarts == 0 for r in pooled.records)
    # A record replays: the same seed gives the same plan.
    context = h.planning.context(h.default_problem())
    first = pooled.records[0]
    replay = h.plan(context, _task_config(), "h-pso", first.seed)
    assert replay.fitness == first.fitness
    assert [tuple(p) for p in np.asarray(replay.path).tolist()] == list(first.path)
    curve = pooled.curves[("h-pso w_B=1.0", "default")]
    assert len(curve) == 41
    assert curve[-1] == pytest.approx(np.mean([r.fitness for r in pooled.records[:3]]))


def _task_config() -> h.PlannerConfig:
    config = h.PlannerConfig(iterations=40, max_restarts=0)
    config.fuzzy = h.FuzzyConfig(w_big=1.0)
    return config


def test_a_thread_pool_and_no_pool_give_identical_results(
    pooled: ev.Table5Result, small_maps: list[ev.EvalMap]
) -> None:
    with concurrent.futures.ThreadPoolExecutor(2) as executor:
        threaded = ev.run_table5(
            small_maps,
            ROWS,
            runs=3,
            config_overrides=OVERRIDES,
            executor=executor,
            progress=False,
        )
    serial = ev.run_table5(
        small_maps, ROWS, runs=3, config_overrides=OVERRIDES, workers=1, progress=False
    )
    for other in (threaded, serial):
        assert _comparable(other) == _comparable(pooled)
        assert other.curves.keys() == pooled.curves.keys()
        for key, curve in pooled.curves.items():
            np.testing.assert_array_equal(other.curves[key], curve)


def test_a_local_dask_cluster_gives_identical_results(
    pooled: ev.Table5Result, small_maps: list[ev.EvalMap]
) -> None:
    distributed = pytest.importorskip("dask.distributed")
    with (
        distributed.LocalCluster(
            processes=False, n_workers=1, threads_per_worker=1, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        result = ev.run_table5(
            small_maps,
            ROWS,
            runs=3,
            config_overrides=OVERRIDES,
            executor=client.get_executor(),
            progress=False,
        )
    assert _comparable(result) == _comparable(pooled)


def test_collision_free_runs_respect_the_optimum_and_the_clearance(
    pooled: ev.Table5Result,
) -> None:
    infos = {info.name: info for info in pooled.maps}
    for info in infos.values():
        assert info.optimum_feasible
        # L* at margin -RASTER_COVER_BOUND bounds every raster-feasible path from below; it
        # is a little shorter than L* at margin 0 (the polygons reach up to 1.6 px beyond the
        # pixel centres the fitness tests), so collision-free ratios may dip just below 1.
        assert 0.9 < info.ratio_floor <= 1.0
    free = [r for r in pooled.records if r.collision_free]
    assert free, "the tiny evaluation should find some collision-free paths"
    for r in pooled.records:
        info = infos[r.map]
        assert r.ratio == pytest.approx(r.length / info.optimum_length, rel=1e-12)
        assert (r.clearance > info.safety_width_px / 2) == r.collision_free
        assert (r.fitness > 400.0) == r.collision_free
        if r.collision_free:
            assert r.ratio >= info.ratio_floor - 1e-9


def test_full_budget_h_pso_paths_are_never_shorter_than_the_raster_bound() -> None:
    maps = ev.table5_maps(0)
    info = ev.map_info(maps[0])
    context = h.planning.context(h.default_problem())
    results = h.plan_batch(context, range(20), h.PlannerConfig(max_restarts=0), "h-pso")
    free = [r for r in results if r.collision_free]
    assert len(free) >= 5
    for r in free:
        assert r.length >= info.optimum_floor - 1e-9
        assert r.length / info.optimum_length >= info.ratio_floor - 1e-9


def test_outputs_are_written_and_parse(pooled: ev.Table5Result, tmp_path: Path) -> None:
    written = pooled.write_all(tmp_path, dpi=40)
    assert sorted(p.name for p in written.values()) == sorted(
        ["results.csv", "results.json", "table5.md", "learning_curves.png", "paths.png"]
    )
    with open(written["results.csv"], newline="") as stream:
        rows = list(csv.reader(stream))
    assert tuple(rows[0]) == ev.CSV_COLUMNS
    assert len(rows) == 1 + len(pooled.records)
    assert rows[1][:5] == ["h-pso w_B=1.0", "h-pso", "1.0", "default", "1"]
    assert rows[-1][ev.CSV_COLUMNS.index("w_big")] == ""  # gsa-pfn has no w_B

    data = json.loads(written["results.json"].read_text())
    assert len(data["runs"]) == len(pooled.records)
    assert {"row", "map", "seed", "status", "ratio", "clearance", "path"} <= set(data["runs"][0])
    assert data["settings"]["config"]["iterations"] == 40
    assert [m["name"] for m in data["maps"]] == ["default", "kid-1"]
    assert len(data["metrics"]) == 2 * 3  # two rows on two maps and pooled

    markdown = written["table5.md"].read_text()
    sections = markdown.split("\n## ")[1:]
    assert len(sections) == 3  # pooled, default, kid-1
    for section in sections:
        table = [line for line in section.splitlines() if line.startswith("| ")]
        assert len(table) == 1 + 2  # the header and one line per row
        assert table[1].startswith("| Hybrid PSO | 1.0 | 100 / ")
        assert table[2].startswith("| GSA-PFN |  | 54 / ")
    for name in ("learning_curves.png", "paths.png"):
        assert written[name].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert written[name].stat().st_size > 5_000


def test_metrics_match_the_records(pooled: ev.Table5Result) -> None:
    m = pooled.metrics[("gsa-pfn", "kid-1")]
    runs = [r for r in pooled.records if r.row == "gsa-pfn" and r.map == "kid-1"]
    assert m.runs == 3
    assert m.success_rate == pytest.approx(100 * sum(r.collision_free for r in runs) / 3)
    assert m.final_fitness == pytest.approx(np.mean([r.fitness for r in runs]))
    everything = pooled.metrics[("gsa-pfn", ev.POOLED)]
    assert everything.runs == 6
    assert everything.run_time_s == pytest.approx(
        sum(r.wall_ms for r in pooled.records if r.row == "gsa-pfn") / 1e3
    )
    changed = dataclasses.replace(runs[0], fitness=0.0)
    assert ev.summarise("x", "y", [changed, *runs[1:]], [0.0]).final_fitness != m.final_fitness


# --------------------------------------------------------------------------------------------
# command line


def test_cli_table5_writes_everything_and_prints_the_table(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "t5"
    argv = ["table5", "--runs", "2", "--fields", "1", "--presets", "kid", "--rows", "pso-native"]
    argv += ["--iterations", "20", "--workers", "1", "--out", str(out), "--no-progress"]
    assert main([*argv, "--dpi", "40"]) == 0
    printed = capsys.readouterr().out
    assert "| PSO-Native |  | 89 / " in printed
    assert "8 runs" not in printed and "4 runs (1 rows x 2 maps x 2 seeds)" in printed
    for name in ("results.csv", "results.json", "table5.md", "learning_curves.png", "paths.png"):
        assert (out / name).stat().st_size > 0
    settings = json.loads((out / "results.json").read_text())["settings"]
    assert settings["provenance"]["command_line"] == ["hpso", *argv, "--dpi", "40"]
    assert settings["provenance"]["seed"] == 1 and settings["planner_config"]["iterations"] == 20
    assert main(["table5", "--rows", "nonsense", "--out", str(out)]) == 2
    assert "unknown row" in capsys.readouterr().err


def _quick_default_field_run(rows: str) -> ev.Table5Result:
    """Three seeds of the rows on the default field, 40 iterations, in this process."""
    return ev.run_table5(
        ev.table5_maps(0, [], include_default=True),
        ev.select_rows(rows),
        runs=3,
        config_overrides={"iterations": 40},
        workers=1,
        progress=False,
    )


def test_the_refined_row_starts_from_the_faithful_runs() -> None:
    """Same seeds, same map: the refined row's paths are the faithful row's, pulled taut."""
    result = _quick_default_field_run("h-pso@1.0,h-pso+refine")
    faithful = {r.seed: r for r in result.records if r.row == "h-pso w_B=1.0"}
    refined = {r.seed: r for r in result.records if r.row == "h-pso+refine w_B=1.0"}
    assert faithful.keys() == refined.keys() == {1, 2, 3}
    for seed, record in refined.items():
        assert record.collision_free == faithful[seed].collision_free
        if record.collision_free:
            assert record.length <= faithful[seed].length
    table = result.markdown()
    assert "Hybrid PSO + refine" in table
    labels = [row.label for row, _ in result.best_records()]
    assert labels == ["h-pso", "h-pso+refine"]


def test_the_corridor_row_starts_collision_free_and_ends_near_the_optimum() -> None:
    result = _quick_default_field_run("h-pso+corridor+refine")
    assert len(result.records) == 3
    for record in result.records:
        assert record.row == "h-pso+corridor+refine w_B=1.0"
        assert record.collision_free and record.first_free_iteration == 0
        assert record.ratio <= 1.005
    assert "Hybrid PSO + corridor + refine" in result.markdown()
