"""The paper's Table 5 reproduced: every planner of Table 3 over many seeded runs per map.

Rows (:data:`TABLE5_ROWS`) are those of the paper's Table 5: H-PSO with w_B = 1.0 ... 0.6,
PSO-PFN, PSO-Native, H-GSA with w_B = 1.0 ... 0.6, GSA-PFN, GSA-Native and GA-Native;
:data:`REFINED_ROWS` adds two that are not in the paper, H-PSO (w_B = 1.0) with the
refinement stage after its E iterations and with the corridor search seeding its swarm as
well, so the faithful planner and ours stand side by side (the paper's columns stay empty
there). Each
row runs ``runs`` seeded plans (seeds ``first_seed, first_seed + 1, ...``, the same for
every row and map) on every map, at the paper's budget (``PlannerConfig()``: M = 10,
N = 8, E = 300) without restarts (the paper's runs do not restart; ``max_restarts`` makes
it an option) and with the per-iteration history recorded.

Maps (:func:`table5_maps`): the built-in default field and generated FIRA fields
(:func:`hpso_cpp.generator.random_field`), rasterised at 0.01 m/px. The paper's maps are
not published, so its numbers and ours come from different maps. The physical limit L* of
each map is the exact shortest path with clearance w / 2 on the obstacle polygons
(``_core.field_shortest_path`` at margin 0).

Metrics per row and map (:class:`~hpso_cpp.experiments.table5_metrics.Metrics`), as
``PAPER_NOTES.md`` ("Evaluation (Table 5)") defines the paper's:

- success rate: runs whose final best path is collision free (fitness > K_Bias), percent;
- final averaged fitness: mean over runs of the final best fitness;
- convergence iteration: first iteration t at which the run-averaged best fitness
  reaches 95 % of its final value (:func:`~.table5_metrics.convergence_iteration`);
- fitness > K_Bias iteration: first t at which the run-averaged best fitness exceeds
  K_Bias = 400, None if it never does (:func:`~.table5_metrics.threshold_iteration`);
- run time: sum of the runs' ``wall_ms`` in seconds (the planner only: building the
  potential field, once per map, is not counted), and the median ms per plan;

and ours, over the successful runs: median and maximum length / L*, the clearance of the
best path (:func:`hpso_cpp.measures.path_clearance`), its number of turns and its total
turning angle (:func:`hpso_cpp.measures.turning_angles`). Iteration 0 is the initial swarm,
t the swarm after t updates; with restarts the curves run through every attempt's history
rows in order (each attempt's initial swarm is a row) and shorter runs are padded with their
final value.

Execution: one task is one row on one map (:class:`Task`, run by :func:`run_task` with
``plan_batch(threads=1)``); tasks go to any :class:`concurrent.futures.Executor` through
:func:`hpso_cpp._runner.execute` (a local process pool by default). A task is fully
determined by (row, map, seeds, configuration) and results are sorted by (row, map, seed), so
the results do not depend on the executor (wall times aside). With a Dask cluster::

    from dask.distributed import Client
    client = Client("tcp://scheduler:8786")          # hpso_cpp installed on every worker
    result = run_table5(table5_maps(4), executor=client.get_executor())

or ``hpso table5 --dask-scheduler tcp://scheduler:8786``. The default process pool forks on
Linux before Python 3.12 and starts its workers from a fork server from 3.12 on (and spawns
them on Windows and macOS): there, a script calling :func:`run_table5` must do so under
``if __name__ == "__main__":``, as for any process pool.
"""

from __future__ import annotations

import concurrent.futures
import functools
import math
import os
import platform
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple, Union

import numpy as np
import numpy.typing as npt

from hpso_cpp import _checks, _core, _runner, measures, planning
from hpso_cpp.experiments import table5_report
from hpso_cpp.experiments.table5_metrics import (
    CONVERGENCE_FRACTION,
    CSV_COLUMNS,
    POOLED,
    Metrics,
    RunRecord,
    convergence_iteration,
    mean_curve,
    summarise,
    threshold_iteration,
)
from hpso_cpp.experiments.table5_rows import (
    ALL_ROWS,
    PAPER_TABLE5,
    REFINED_ROWS,
    TABLE5_ROWS,
    PaperRow,
    Row,
    select_rows,
)
from hpso_cpp.measures import TURN_THRESHOLD_DEG, path_clearance, turning_angles, turning_stats

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from hpso_cpp.fields import Field

__all__ = [
    "ALL_ROWS",
    "CONVERGENCE_FRACTION",
    "CSV_COLUMNS",
    "PAPER_TABLE5",
    "POOLED",
    "REFINED_ROWS",
    "TABLE5_ROWS",
    "TURN_THRESHOLD_DEG",
    "EvalMap",
    "MapInfo",
    "Metrics",
    "PaperRow",
    "Row",
    "RunRecord",
    "Table5Result",
    "Task",
    "TaskResult",
    "convergence_iteration",
    "map_info",
    "mean_curve",
    "path_clearance",
    "run_table5",
    "run_task",
    "select_rows",
    "summarise",
    "table5_maps",
    "threshold_iteration",
    "turning_angles",
    "turning_stats",
]

Number = Union[int, float]


# --------------------------------------------------------------------------------------------
# maps


@dataclass(frozen=True)
class EvalMap:
    """A field to evaluate on, with its name and resolution.

    Attributes
    ----------
    name : str
        Unique label in the results (not :data:`POOLED`).
    field : Field
        The field description in metres.
    resolution : float
        Metres per pixel of its raster.
    preset, seed : str or None, int or None
        How it was generated (None for the default field).
    """

    name: str
    field: Field
    resolution: float = 0.01
    preset: str | None = None
    seed: int | None = None

    def field_json(self) -> str:
        """The field description as JSON, what tasks carry."""
        return self.field.to_json()


def table5_maps(
    fields: int = 4,
    presets: Sequence[str] = ("adult", "kid"),
    *,
    resolution: float = 0.01,
    include_default: bool = True,
    first_seed: int = 1,
) -> list[EvalMap]:
    """The default field followed by ``fields`` generated fields per preset.

    Generated field ``k`` of a preset (k = 0, 1, ...) is ``random_field(first_seed + k,
    preset)``, named ``'<preset>-<seed>'``; the default field is named ``'default'``.

    Raises
    ------
    ValueError
        For a negative count, an unknown preset, or no map at all.
    """
    from hpso_cpp.fields import default_field
    from hpso_cpp.generator import check_presets, random_field

    _checks.count(fields, "fields")
    if presets:
        check_presets(presets)
    maps = [EvalMap("default", default_field(), resolution)] if include_default else []
    for preset in presets:
        for k in range(fields):
            seed = first_seed + k
            maps.append(
                EvalMap(f"{preset}-{seed}", random_field(seed, preset), resolution, preset, seed)
            )
    if not maps:
        raise ValueError("no maps: include the default field or generate at least one field")
    return maps


@dataclass(frozen=True)
class MapInfo:
    """A map as evaluated: its raster and its physical limit L*.

    Attributes
    ----------
    optimum_length : float
        L*, pixels: the shortest path with clearance w / 2 on the polygons (margin 0).
    optimum_floor : float
        The same at margin -RASTER_COVER_BOUND (1.6 px): no path that is collision free on
        the raster is shorter (optimal.hpp, "Raster margins"), so collision-free runs have
        length / L* at least ``optimum_floor / optimum_length``, slightly below 1.
    optimum_points : list
        The L* path, [[x, y], ...] pixels.
    """

    name: str
    preset: str | None
    seed: int | None
    resolution: float
    height: int
    width: int
    safety_width_px: float
    obstacle_pixels: int
    optimum_feasible: bool
    optimum_length: float
    optimum_floor: float
    optimum_points: list[list[float]]

    @property
    def ratio_floor(self) -> float:
        """The smallest length / L* a collision-free path can have on this map."""
        return self.optimum_floor / self.optimum_length


def map_info(eval_map: EvalMap) -> MapInfo:
    """Rasterises ``eval_map`` and computes its L* (margin 0) and its floor (margin
    -RASTER_COVER_BOUND)."""
    from hpso_cpp.problems import problem_from_field

    problem = problem_from_field(eval_map.field, eval_map.resolution)
    spec = eval_map.field.spec()
    optimum = measures.optimum(spec, eval_map.resolution)
    floor, _ = measures.polygon_bracket(spec, eval_map.resolution)
    return MapInfo(
        name=eval_map.name,
        preset=eval_map.preset,
        seed=eval_map.seed,
        resolution=eval_map.resolution,
        height=problem.map.height,
        width=problem.map.width,
        safety_width_px=problem.safety_width,
        obstacle_pixels=problem.map.obstacle_pixels,
        optimum_feasible=bool(optimum.feasible),
        optimum_length=float(optimum.length),
        optimum_floor=float(floor.length),
        optimum_points=np.asarray(optimum.points).tolist(),
    )


# --------------------------------------------------------------------------------------------
# tasks

#: PlannerConfig fields the evaluation sets itself, or that would make results timing
#: dependent; config overrides may not name them.
_RESERVED = frozenset(
    {"max_restarts", "record_history", "snapshot_iterations", "time_budget_ms", "fuzzy.w_big"}
)


@dataclass(frozen=True)
class Task:
    """One row on one map: everything a worker needs, in plain picklable values.

    Attributes
    ----------
    row_index, map_index : int
        Positions in the evaluation, for sorting.
    overrides : tuple of (str, number)
        ``PlannerConfig`` fields set before the row's own (``'iterations'``,
        ``'pso.inertia'``, ...).
    """

    row_index: int
    row: Row
    map_index: int
    map_name: str
    field_json: str
    resolution: float
    seeds: tuple[int, ...]
    max_restarts: int = 0
    overrides: tuple[tuple[str, Number], ...] = ()

    def config(self) -> _core.PlannerConfig:
        """The planner configuration of this task."""
        values = planning.nested(dict(self.overrides))
        values.update(
            max_restarts=self.max_restarts,
            record_history=True,  # the metrics need the per-iteration best fitness
            refine=self.row.refine,
            corridor_seed=self.row.corridor,
        )
        if self.row.w_big is not None:
            values.setdefault("fuzzy", {})["w_big"] = self.row.w_big
        return planning.config_from_dict(_core.PlannerConfig, values)


@dataclass(frozen=True)
class TaskResult:
    """What a task returns: its runs in seed order and their mean best-fitness curve."""

    row_index: int
    map_index: int
    records: tuple[RunRecord, ...]
    curve: tuple[float, ...]


class _MapContext(NamedTuple):
    problem: _core.Problem
    context: _core.PlanningContext
    optimum: Any
    centres: npt.NDArray[np.float64]


@functools.lru_cache(maxsize=4)
def _map_context(field_json: str, resolution: float) -> _MapContext:
    """Per worker process: a map's problem, planning context, L* and obstacle centres."""
    from hpso_cpp.fields import field_from_json
    from hpso_cpp.problems import problem_from_field

    field_ = field_from_json(field_json)
    problem = problem_from_field(field_, resolution)
    optimum = measures.optimum(field_.spec(), resolution)
    centres = measures.obstacle_centres(problem.map)
    return _MapContext(problem, planning.context(problem), optimum, centres)


def run_task(task: Task) -> TaskResult:
    """Runs the task's seeds one after the other (``plan_batch(threads=1)``) and measures
    each run. Deterministic: the same task gives the same result anywhere (wall times
    aside)."""
    prepared = _map_context(task.field_json, task.resolution)
    results = planning.plan_batch(
        prepared.context, list(task.seeds), task.config(), task.row.method, threads=1
    )
    records = []
    curves = []
    for result in results:
        path = np.asarray(result.path)
        turns, turning = turning_stats(path)
        ratio = (
            float(_core.optimality_ratio(result.length, prepared.optimum))
            if prepared.optimum.feasible
            else math.nan
        )
        records.append(
            RunRecord(
                row=task.row.key,
                method=result.method.label,
                w_big=task.row.w_big,
                map=task.map_name,
                seed=int(result.seed),
                status=result.status.label,
                collision_free=bool(result.collision_free),
                fitness=float(result.fitness),
                touch=float(result.touch),
                length=float(result.length),
                ratio=ratio,
                clearance=path_clearance(prepared.centres, path),
                turns=turns,
                turning_angle=turning,
                wall_ms=float(result.wall_ms),
                iterations=int(result.iterations),
                restarts=int(result.restarts),
                evaluations=int(result.evaluations),
                first_free_restart=int(result.first_free_restart),
                first_free_iteration=int(result.first_free_iteration),
                path=tuple((float(x), float(y)) for x, y in path),
            )
        )
        curves.append(np.asarray(result.history["best_fitness"], dtype=np.float64))
    curve = mean_curve(curves) if curves else np.zeros(0)
    return TaskResult(task.row_index, task.map_index, tuple(records), tuple(curve.tolist()))


# --------------------------------------------------------------------------------------------
# the evaluation


@dataclass
class Table5Result:
    """Everything one evaluation produced, sorted by (row, map, seed).

    Attributes
    ----------
    rows, maps
        The rows and maps evaluated, in order.
    records
        Every run.
    curves
        The run-averaged best fitness per iteration, keyed by (row key, map name), and by
        (row key, :data:`POOLED`) over all maps.
    metrics
        :class:`Metrics` keyed the same way.
    settings
        Runs, seeds, restarts, configuration, executor, machine and wall time.
    """

    rows: tuple[Row, ...]
    maps: tuple[MapInfo, ...]
    records: list[RunRecord]
    curves: dict[tuple[str, str], npt.NDArray[np.float64]]
    metrics: dict[tuple[str, str], Metrics]
    settings: dict[str, Any] = field(default_factory=dict)

    # outputs ------------------------------------------------------------------------------

    def write_csv(self, path: str | os.PathLike[str]) -> None:
        """One line per run, the columns of :data:`CSV_COLUMNS`."""
        table5_report.write_csv(self, path)

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready record: settings, maps, the paper's table, metrics, curves, runs
        (with their best paths). Infinite and NaN numbers become None."""
        return table5_report.to_dict(self)

    def write_json(self, path: str | os.PathLike[str]) -> None:
        """:meth:`to_dict` as JSON."""
        table5_report.write_json(self, path)

    def markdown(self) -> str:
        """Tables laid out like the paper's Table 5, the paper's numbers beside ours: pooled
        over all maps, then one per map. One line per row in each table."""
        return table5_report.markdown(self)

    def write_all(self, out_dir: str | os.PathLike[str], *, dpi: int = 110) -> dict[str, Path]:
        """Writes results.csv, results.json, table5.md, learning_curves.png and paths.png
        into ``out_dir`` (created); returns their paths by name."""
        return table5_report.write_all(self, out_dir, dpi=dpi)

    # figures --------------------------------------------------------------------------------

    def learning_curves_figure(self) -> Figure:
        """The run-averaged best fitness per iteration, one line per row (cf. the paper's
        Fig. 18): one panel pooled over all maps, then one per map."""
        from hpso_cpp.plot import table5_curves_figure

        return table5_curves_figure(self)

    def best_records(self, map_name: str | None = None) -> list[tuple[Row, RunRecord]]:
        """Per method and stages (:attr:`Row.label`, in row order), its best run on a map
        over all its rows: highest fitness, then shortest, then the earlier row and the
        smaller seed."""
        name = self.maps[0].name if map_name is None else map_name
        order = {row.key: k for k, row in enumerate(self.rows)}
        best: dict[str, tuple[Row, RunRecord]] = {}
        rows_by_key = {row.key: row for row in self.rows}
        for record in self.records:
            if record.map != name:
                continue
            rank = (-record.fitness, record.length, order[record.row], record.seed)
            label = rows_by_key[record.row].label
            current = best.get(label)
            if current is None or rank < (
                -current[1].fitness,
                current[1].length,
                order[current[1].row],
                current[1].seed,
            ):
                best[label] = (rows_by_key[record.row], record)
        labels = list(dict.fromkeys(row.label for row in self.rows))
        return [best[m] for m in labels if m in best]

    def paths_figure(self, map_name: str | None = None) -> Figure:
        """The best path of each method on one map (default: the first, cf. the paper's
        Fig. 17), each replayed from its seed, with the L* path dashed."""
        from hpso_cpp.plot import table5_paths_figure

        info = self.maps[0] if map_name is None else self._map(map_name)
        prepared = _map_context(self.settings["map_fields"][info.name], info.resolution)
        panels = []
        for row, record in self.best_records(info.name):
            config = self._task_for(row, info).config()
            result = planning.plan(prepared.context, config, row.method, record.seed)
            if np.asarray(result.path).tolist() != [list(p) for p in record.path]:
                raise RuntimeError(f"replaying {row.key} seed {record.seed} gave another path")
            panels.append((row, record, result))
        from hpso_cpp.fields import field_from_json
        from hpso_cpp.plot import obstacle_classes

        field = field_from_json(self.settings["map_fields"][info.name])
        classes = obstacle_classes(prepared.problem, field)
        return table5_paths_figure(info, prepared.problem, panels, classes=classes)

    def _map(self, name: str) -> MapInfo:
        for info in self.maps:
            if info.name == name:
                return info
        raise ValueError(f"no map named {name!r}; maps: {', '.join(m.name for m in self.maps)}")

    def _task_for(self, row: Row, info: MapInfo) -> Task:
        return Task(
            0,
            row,
            0,
            info.name,
            self.settings["map_fields"][info.name],
            info.resolution,
            (),
            int(self.settings.get("max_restarts", 0)),
            tuple((k, v) for k, v in self.settings.get("overrides", {}).items()),
        )


def _check_overrides(overrides: Mapping[str, Number] | None) -> tuple[tuple[str, Number], ...]:
    """The overrides as sorted pairs after checking them: numbers only, no field the
    evaluation sets itself, known fields, and a valid configuration."""
    items = tuple(sorted((overrides or {}).items()))
    for name, value in items:
        if name in _RESERVED:
            raise ValueError(f"config override {name!r} is set by the evaluation itself")
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"config override {name!r} must be a number, got {value!r}")
    try:
        planning.config_from_dict(_core.PlannerConfig, planning.nested(dict(items)))
    except TypeError as error:  # a number where the config holds a flag, a list or a struct
        raise ValueError(f"bad config override: {error}") from error
    return items


def _aggregate(
    chosen_rows: Sequence[Row], names: Sequence[str], outcomes: Sequence[TaskResult]
) -> tuple[
    list[RunRecord], dict[tuple[str, str], npt.NDArray[np.float64]], dict[tuple[str, str], Metrics]
]:
    """The run records, the mean curves and the metrics keyed by (row, map) of the tasks'
    outcomes (sorted by row, then map), each map and all maps pooled."""
    records = [record for outcome in outcomes for record in outcome.records]
    curves: dict[tuple[str, str], npt.NDArray[np.float64]] = {}
    metrics: dict[tuple[str, str], Metrics] = {}
    for outcome in outcomes:
        row, name = chosen_rows[outcome.row_index], names[outcome.map_index]
        curves[(row.key, name)] = np.asarray(outcome.curve, dtype=np.float64)
    for row in chosen_rows:
        per_map = [curves[(row.key, name)] for name in names]
        # every map contributes `runs` runs, so the pooled mean is the mean of map means
        curves[(row.key, POOLED)] = mean_curve(per_map)
    by_key: dict[tuple[str, str], list[RunRecord]] = {}
    for record in records:
        by_key.setdefault((record.row, record.map), []).append(record)
        by_key.setdefault((record.row, POOLED), []).append(record)
    for row in chosen_rows:
        for name in [POOLED, *names]:
            key = (row.key, name)
            metrics[key] = summarise(row.key, name, by_key.get(key, []), curves[key])
    return records, curves, metrics


def run_table5(
    maps: Sequence[EvalMap] | None = None,
    rows: Sequence[Row] | str = ALL_ROWS,
    *,
    runs: int = 100,
    first_seed: int = 1,
    max_restarts: int = 0,
    config_overrides: Mapping[str, Number] | None = None,
    executor: concurrent.futures.Executor | None = None,
    workers: int = 0,
    progress: bool = True,
) -> Table5Result:
    """Runs every row on every map and measures it.

    Parameters
    ----------
    maps
        The maps; default :func:`table5_maps` (the default field and 4 generated fields per
        preset).
    rows
        Rows of :data:`ALL_ROWS` (default: all of them), or a selection for
        :func:`select_rows` (``'all'``, ``'paper'``, ``'h-pso,ga-native'``).
    runs
        Seeded runs per row and map; seeds ``first_seed ... first_seed + runs - 1``.
    max_restarts
        Fresh swarms allowed after the first (the paper's runs: 0).
    config_overrides
        ``PlannerConfig`` fields to change from the paper's defaults, e.g.
        ``{"iterations": 40}`` or ``{"pso.inertia": 0.5}``; not the fields the evaluation
        sets (restarts, history, snapshots, w_B) nor the time budget.
    executor
        Where tasks (one row on one map) run: any :class:`concurrent.futures.Executor`,
        e.g. a :class:`~concurrent.futures.ThreadPoolExecutor` (the planners release the
        GIL) or a Dask client's ``client.get_executor()``; it is not shut down. Default: a
        :class:`~concurrent.futures.ProcessPoolExecutor` of ``workers`` processes, or no
        pool at all when ``workers == 1``.
    workers
        Processes of the default pool; 0: one per core.
    progress
        Show a progress bar on stderr (:func:`hpso_cpp._runner.progress_bar`).

    Raises
    ------
    ValueError
        For bad counts, unknown rows, duplicate map names or bad overrides.
    """
    started = time.perf_counter()
    chosen_rows = select_rows(rows) if isinstance(rows, str) else tuple(rows)
    if not chosen_rows:
        raise ValueError("no rows to evaluate")
    eval_maps = list(table5_maps() if maps is None else maps)
    names = [m.name for m in eval_maps]
    if not eval_maps or len(set(names)) != len(names) or POOLED in names:
        raise ValueError(f"maps need unique names other than {POOLED!r}, got {names}")
    for label, value, low in (
        ("runs", runs, 1),
        ("first_seed", first_seed, 0),
        ("max_restarts", max_restarts, 0),
        ("workers", workers, 0),
    ):
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ValueError(f"{label} must be an int >= {low}, got {value!r}")
    overrides = _check_overrides(config_overrides)
    config = Task(0, chosen_rows[0], 0, "", "", 0.01, (), max_restarts, overrides).config()

    infos = tuple(map_info(m) for m in eval_maps)
    seeds = tuple(range(first_seed, first_seed + runs))
    field_jsons = [m.field_json() for m in eval_maps]
    # Map-major submission order: a worker's consecutive tasks tend to share a map, whose
    # potential field it then computes once (see _map_context).
    tasks = [
        Task(r, row, k, m.name, field_jsons[k], m.resolution, seeds, max_restarts, overrides)
        for k, m in enumerate(eval_maps)
        for r, row in enumerate(chosen_rows)
    ]
    outcomes = _runner.execute(run_task, tasks, executor, workers, progress, "table5")
    outcomes.sort(key=lambda o: (o.row_index, o.map_index))

    records, curves, metrics = _aggregate(chosen_rows, names, outcomes)

    from hpso_cpp.planning import config_to_dict
    from hpso_cpp.provenance import provenance

    settings: dict[str, Any] = {
        "provenance": provenance(first_seed),
        "planner_config": config_to_dict(config),
        "fitness_config": config_to_dict(_core.FitnessConfig()),
        "field_config": config_to_dict(_core.FieldConfig()),
        "runs": runs,
        "first_seed": first_seed,
        "max_restarts": max_restarts,
        "overrides": dict(overrides),
        "config": {
            "particles": config.particles,
            "vertices": config.vertices,
            "iterations": config.iterations,
        },
        "convergence_fraction": CONVERGENCE_FRACTION,
        "k_bias": _core.FitnessConfig().k_bias,
        "turn_threshold_deg": TURN_THRESHOLD_DEG,
        "executor": _runner.executor_name(executor, workers),
        "machine": {
            "platform": platform.platform(),
            "python": platform.python_version(),
            "cpus": os.cpu_count(),
        },
        "wall_s": time.perf_counter() - started,
        "map_fields": dict(zip(names, field_jsons)),
    }
    return Table5Result(chosen_rows, infos, records, curves, metrics, settings)
