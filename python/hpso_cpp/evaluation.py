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

Metrics per row and map (:class:`Metrics`), as ``PAPER_NOTES.md`` ("Evaluation (Table 5)")
defines the paper's:

- success rate: runs whose final best path is collision free (fitness > K_Bias), percent;
- final averaged fitness: mean over runs of the final best fitness;
- convergence iteration: first iteration t at which the run-averaged best fitness
  reaches 95 % of its final value (:func:`convergence_iteration`);
- fitness > K_Bias iteration: first t at which the run-averaged best fitness exceeds
  K_Bias = 400, None if it never does (:func:`threshold_iteration`);
- run time: sum of the runs' ``wall_ms`` in seconds (the planner only: building the
  potential field, once per map, is not counted), and the median ms per plan;

and ours, over the successful runs: median and maximum length / L*, the clearance of the
best path (:func:`path_clearance`), its number of turns and its total turning angle
(:func:`turning_angles`). Iteration 0 is the initial swarm, t the swarm after t updates;
with restarts the curves run through every attempt's history rows in order (each attempt's
initial swarm is a row) and shorter runs are padded with their final value.

Execution: one task is one row on one map (:class:`Task`, run by :func:`run_task` with
``plan_batch(threads=1)``); tasks go to any :class:`concurrent.futures.Executor` (a local
process pool by default). A task is fully determined by (row, map, seeds, configuration)
and results are sorted by (row, map, seed), so the results do not depend on the executor
(wall times aside). With a Dask cluster::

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
import csv
import functools
import json
import math
import os
import platform
import sys
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple, TypeVar, Union

import numpy as np
import numpy.typing as npt

from hpso_cpp import _core

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from hpso_cpp.fields import Field

__all__ = [
    "CSV_COLUMNS",
    "CONVERGENCE_FRACTION",
    "ALL_ROWS",
    "PAPER_TABLE5",
    "REFINED_ROWS",
    "POOLED",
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

#: Fraction of the final run-averaged best fitness that defines the convergence iteration.
CONVERGENCE_FRACTION = 0.95
#: A vertex turns when the heading changes there by more than this many degrees.
TURN_THRESHOLD_DEG = 1.0
#: The map name of the metrics pooled over every map.
POOLED = "all"

#: The compiled functions of optimal.hpp; typed loosely until the stubs list them.
_optimal: Any = _core

Number = Union[int, float]


# --------------------------------------------------------------------------------------------
# rows and the paper's numbers


@dataclass(frozen=True)
class Row:
    """One row of Table 5: a method and, for the hybrids, the fuzzy output w_B.

    Attributes
    ----------
    method : str
        Method label (``'h-pso'``, ``'pso-pfn'``, ...).
    w_big : float or None
        w_B of the fuzzy controller for ``'h-pso'`` and ``'h-gsa'``; None for the others
        (they have no controller).
    refine : bool
        Not in the paper: the refinement stage after the E iterations
        (``PlannerConfig.refine``).
    corridor : bool
        Not in the paper: the corridor search seeds the swarm (``PlannerConfig.corridor_seed``).
    """

    method: str
    w_big: float | None = None
    refine: bool = False
    corridor: bool = False

    @property
    def stages(self) -> str:
        """The stages not in the paper, as a suffix: ``''``, ``'+refine'``,
        ``'+corridor+refine'``."""
        return ("+corridor" if self.corridor else "") + ("+refine" if self.refine else "")

    @property
    def label(self) -> str:
        """The method with its stages: ``'h-pso'``, ``'h-pso+refine'``,
        ``'h-pso+corridor+refine'``."""
        return self.method + self.stages

    @property
    def key(self) -> str:
        """A unique label: ``'h-pso w_B=1.0'``, ``'pso-pfn'``, ``'h-pso+refine w_B=1.0'``."""
        return self.label if self.w_big is None else f"{self.label} w_B={self.w_big:.1f}"

    @property
    def title(self) -> str:
        """The method's name as the paper's table prints it (``'Hybrid PSO'``, ...)."""
        return _TITLES[self.method] + self.stages.replace("+", " + ")


_TITLES: Mapping[str, str] = {
    "h-pso": "Hybrid PSO",
    "pso-pfn": "PSO-PFN",
    "pso-native": "PSO-Native",
    "h-gsa": "Hybrid GSA",
    "gsa-pfn": "GSA-PFN",
    "gsa-native": "GSA-Native",
    "ga-native": "GA-Native",
}
_HYBRIDS = ("h-pso", "h-gsa")
_W_BIG_VALUES = (1.0, 0.9, 0.8, 0.7, 0.6)

#: The rows of the paper's Table 5, in its order.
TABLE5_ROWS: tuple[Row, ...] = (
    *(Row("h-pso", w) for w in _W_BIG_VALUES),
    Row("pso-pfn"),
    Row("pso-native"),
    *(Row("h-gsa", w) for w in _W_BIG_VALUES),
    Row("gsa-pfn"),
    Row("gsa-native"),
    Row("ga-native"),
)

#: Rows that are not in the paper: H-PSO (w_B = 1.0) with the refinement stage, and with the
#: corridor search seeding its swarm as well.
REFINED_ROWS: tuple[Row, ...] = (
    Row("h-pso", 1.0, refine=True),
    Row("h-pso", 1.0, refine=True, corridor=True),
)

#: What ``'all'`` selects: the paper's rows, then ours.
ALL_ROWS: tuple[Row, ...] = TABLE5_ROWS + REFINED_ROWS


class PaperRow(NamedTuple):
    """One row of the paper's Table 5 (100 runs on the paper's own map)."""

    success_rate: float  #: percent
    final_fitness: float
    convergence_iteration: int
    kbias_iteration: int | None  #: blank in the paper (the average never exceeds K_Bias)
    run_time_s: float  #: seconds for the 100 runs


#: The paper's Table 5 ("Analysis of the simulation result", section 4.1 of the H-PSO paper,
#: ``paper/hpso_paper.txt`` in the shared folder), keyed by :attr:`Row.key`. Blank cells of
#: the "Fitness > K_Bias iteration" column are None; they are exactly the rows whose final
#: averaged fitness is below K_Bias = 400.
PAPER_TABLE5: Mapping[str, PaperRow] = {
    "h-pso w_B=1.0": PaperRow(100, 494.468, 8, 7, 21.701),
    "h-pso w_B=0.9": PaperRow(100, 494.497, 10, 7, 21.568),
    "h-pso w_B=0.8": PaperRow(100, 494.471, 12, 8, 21.407),
    "h-pso w_B=0.7": PaperRow(100, 494.369, 13, 9, 21.711),
    "h-pso w_B=0.6": PaperRow(100, 494.297, 14, 10, 21.574),
    "pso-pfn": PaperRow(100, 494.177, 16, 11, 21.762),
    "pso-native": PaperRow(89, 451.097, 37, 32, 20.231),
    "h-gsa w_B=1.0": PaperRow(66, 357.755, 8, None, 32.706),
    "h-gsa w_B=0.9": PaperRow(94, 467.451, 31, 24, 32.872),
    "h-gsa w_B=0.8": PaperRow(89, 447.948, 21, 20, 32.494),
    "h-gsa w_B=0.7": PaperRow(76, 396.968, 20, None, 32.641),
    "h-gsa w_B=0.6": PaperRow(54, 310.965, 17, None, 32.884),
    "gsa-pfn": PaperRow(54, 311.182, 13, None, 31.930),
    "gsa-native": PaperRow(34, 230.226, 59, None, 30.231),
    "ga-native": PaperRow(100, 494.299, 37, 14, 26.567),
}


def select_rows(selection: str | Iterable[str] = "all") -> tuple[Row, ...]:
    """The rows of :data:`ALL_ROWS` named by ``selection``, in the table's order.

    Parameters
    ----------
    selection
        ``'all'`` (the paper's rows and :data:`REFINED_ROWS`), ``'paper'`` (the paper's
        only), or method labels and row keys (``'h-pso'`` selects its five w_B rows,
        ``'h-pso w_B=0.8'`` or ``'h-pso@0.8'`` one of them, ``'h-pso+refine'`` and
        ``'h-pso+corridor+refine'`` the rows with our stages), as an iterable or one
        comma-separated string.

    Raises
    ------
    ValueError
        For an unknown name, or when nothing is selected.
    """
    names = selection.split(",") if isinstance(selection, str) else list(selection)
    wanted = {name.strip().lower().replace("_", "-") for name in names if name.strip()}
    if "all" in wanted:
        return ALL_ROWS
    if "paper" in wanted:
        wanted = (wanted - {"paper"}) | {row.key.replace("_", "-").lower() for row in TABLE5_ROWS}
    chosen: set[Row] = set()
    for name in wanted:
        label, at, w = name.partition("@")
        matches = [
            row
            for row in ALL_ROWS
            if row.label == name
            or row.key.replace("_", "-").lower() == name
            or (at and row.label == label and row.w_big is not None and _same_w(row.w_big, w))
        ]
        if not matches:
            known = ", ".join(dict.fromkeys(row.label for row in ALL_ROWS))
            raise ValueError(f"unknown row {name!r}; use 'all', 'paper' or methods among {known}")
        chosen.update(matches)
    if not chosen:
        raise ValueError("no rows selected")
    return tuple(row for row in ALL_ROWS if row in chosen)


def _same_w(w_big: float, text: str) -> bool:
    try:
        return abs(float(text) - w_big) < 1e-9
    except ValueError:
        return False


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
        return json.dumps(self.field.to_dict(), sort_keys=True)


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
    from hpso_cpp.generator import PRESETS, random_field

    if isinstance(fields, bool) or not isinstance(fields, int) or fields < 0:
        raise ValueError(f"fields must be a non-negative int, got {fields!r}")
    for preset in presets:
        if preset not in PRESETS:
            raise ValueError(f"unknown preset {preset!r}; known: {', '.join(sorted(PRESETS))}")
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


def _field_spec(field_json: str) -> Any:
    return _core.parse_field_spec(field_json)


def map_info(eval_map: EvalMap) -> MapInfo:
    """Rasterises ``eval_map`` and computes its L* (margin 0) and its floor (margin
    -RASTER_COVER_BOUND)."""
    from hpso_cpp.api import problem_from_field

    problem = problem_from_field(eval_map.field, eval_map.resolution)
    spec = _field_spec(eval_map.field_json())
    optimum = _optimal.field_shortest_path(spec, eval_map.resolution, margin_px=0.0)
    floor = _optimal.field_shortest_path(
        spec, eval_map.resolution, margin_px=-_core.RASTER_COVER_BOUND
    )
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
# path measures


def _as_path(path: npt.ArrayLike) -> npt.NDArray[np.float64]:
    points = np.asarray(path, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 2 or len(points) == 0:
        raise ValueError(f"path must be an (N, 2) array with N >= 1, got {points.shape}")
    if not np.all(np.isfinite(points)):
        raise ValueError("path must be finite")
    return points


def obstacle_centres(obstacles: _core.ObstacleMap | npt.ArrayLike) -> npt.NDArray[np.float64]:
    """The centres (x, y) of the obstacle pixels of a map or a bitmap (nonzero: obstacle).

    For an :class:`ObstacleMap` these are the obstacles it derived at construction (its
    ``labels``), which the planner and the fitness use, not the viewed buffer, which the
    caller may have written to since.
    """
    bitmap = np.asarray(obstacles.labels if isinstance(obstacles, _core.ObstacleMap) else obstacles)
    if bitmap.ndim != 2:
        raise ValueError(f"bitmap must be 2-D, got shape {bitmap.shape}")
    rows, cols = np.nonzero(bitmap)
    return np.column_stack([cols, rows]).astype(np.float64)


def path_clearance(obstacles: _core.ObstacleMap | npt.ArrayLike, path: npt.ArrayLike) -> float:
    """The distance (pixels) from a polyline to the nearest obstacle pixel centre.

    Computed exactly: the minimum over the path's segments and the obstacle pixel centres
    (pixel (c, r) is centred at (c, r)) of the point-to-segment distance. This is the
    minimum along the continuous path of the map's Euclidean distance map
    (``ObstacleMap.distance``, defined at pixel centres), with nothing subtracted; the
    fitness counts the obstacle pixels whose centres lie within w / 2 of the path, so a
    path is collision free exactly when its clearance exceeds w / 2 (for w / 2 of at least
    0.71 px; below that a vertex's own obstacle pixel may lie outside the region and still
    count). Pixels outside the map are not obstacles.

    Parameters
    ----------
    obstacles
        An :class:`ObstacleMap`, a 2-D bitmap (nonzero: obstacle), or already an (K, 2)
        array of obstacle pixel centres from :func:`obstacle_centres`.
    path
        Vertices, (N, 2) pixels.

    Returns
    -------
    float
        The clearance; +inf when the map has no obstacle.
    """
    points = _as_path(path)
    if isinstance(obstacles, np.ndarray) and obstacles.ndim == 2 and obstacles.shape[1] == 2:
        if obstacles.dtype != np.float64:
            raise ValueError("obstacle centres must be float64 (use obstacle_centres)")
        centres = obstacles
    else:
        centres = obstacle_centres(obstacles)
    if len(centres) == 0:
        return math.inf
    best = math.inf
    starts = points[:-1] if len(points) > 1 else points
    ends = points[1:] if len(points) > 1 else points
    for p0, p1 in zip(starts, ends):
        direction = p1 - p0
        length2 = float(direction @ direction)
        offsets = centres - p0
        if length2 > 0.0:
            t = np.clip(offsets @ direction / length2, 0.0, 1.0)
            offsets = offsets - t[:, None] * direction
        best = min(best, float(np.min(np.einsum("ij,ij->i", offsets, offsets))))
    return math.sqrt(best)


def turning_angles(path: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """The absolute heading change (degrees, in [0, 180]) at each interior vertex.

    Zero-length segments (repeated vertices) have no heading and are dropped first, so a
    path of N distinct vertices has N - 2 angles.
    """
    points = _as_path(path)
    steps = np.diff(points, axis=0)
    steps = steps[np.hypot(steps[:, 0], steps[:, 1]) > 1e-9]
    if len(steps) < 2:
        return np.zeros(0)
    headings = np.arctan2(steps[:, 1], steps[:, 0])
    change = np.diff(headings)
    change = (change + np.pi) % (2.0 * np.pi) - np.pi  # wrapped to [-pi, pi)
    return np.asarray(np.degrees(np.abs(change)), dtype=np.float64)


def turning_stats(
    path: npt.ArrayLike, threshold_deg: float = TURN_THRESHOLD_DEG
) -> tuple[int, float]:
    """Turns (vertices whose heading changes by more than ``threshold_deg``) and the total
    turning angle in degrees (the sum of all heading changes, small ones included)."""
    angles = turning_angles(path)
    return int(np.count_nonzero(angles > threshold_deg)), float(np.sum(angles))


# --------------------------------------------------------------------------------------------
# curve measures


def mean_curve(curves: Iterable[npt.ArrayLike]) -> npt.NDArray[np.float64]:
    """The mean of best-fitness curves, shorter ones padded with their last value."""
    arrays = [np.asarray(c, dtype=np.float64) for c in curves]
    if not arrays or any(a.ndim != 1 or len(a) == 0 for a in arrays):
        raise ValueError("mean_curve needs at least one non-empty 1-D curve")
    length = max(len(a) for a in arrays)
    padded = np.stack([np.pad(a, (0, length - len(a)), mode="edge") for a in arrays])
    return np.asarray(padded.mean(axis=0), dtype=np.float64)


def convergence_iteration(curve: npt.ArrayLike, fraction: float = CONVERGENCE_FRACTION) -> int:
    """The first index t with ``curve[t] >= fraction * curve[-1]`` (the curve's final value).

    Always defined: the final value reaches itself.
    """
    values = np.asarray(curve, dtype=np.float64)
    if values.ndim != 1 or len(values) == 0:
        raise ValueError("curve must be a non-empty 1-D array")
    return int(np.argmax(values >= fraction * values[-1]))


def threshold_iteration(curve: npt.ArrayLike, threshold: float) -> int | None:
    """The first index t with ``curve[t] > threshold`` (strictly), None if there is none."""
    values = np.asarray(curve, dtype=np.float64)
    if values.ndim != 1 or len(values) == 0:
        raise ValueError("curve must be a non-empty 1-D array")
    above = values > threshold
    return int(np.argmax(above)) if above.any() else None


# --------------------------------------------------------------------------------------------
# tasks


#: Columns of ``results.csv``, in order (the fields of :class:`RunRecord` but the path).
CSV_COLUMNS: tuple[str, ...] = (
    "row",
    "method",
    "w_big",
    "map",
    "seed",
    "status",
    "collision_free",
    "fitness",
    "touch",
    "length",
    "ratio",
    "clearance",
    "turns",
    "turning_angle",
    "wall_ms",
    "iterations",
    "restarts",
    "evaluations",
    "first_free_restart",
    "first_free_iteration",
)

#: PlannerConfig fields the evaluation sets itself, or that would make results timing
#: dependent; config overrides may not name them.
_RESERVED = frozenset(
    {"max_restarts", "record_history", "snapshot_iterations", "time_budget_ms", "fuzzy.w_big"}
)


@dataclass(frozen=True)
class RunRecord:
    """One seeded run of one row on one map (see :data:`CSV_COLUMNS`).

    ``ratio`` is length / L* (margin 0); ``clearance`` (:func:`path_clearance`), ``turns``
    and ``turning_angle`` (degrees, :func:`turning_stats`) describe the best path;
    ``first_free_*`` are -1 when no collision-free path was found.
    """

    row: str
    method: str
    w_big: float | None
    map: str
    seed: int
    status: str
    collision_free: bool
    fitness: float
    touch: float
    length: float
    ratio: float
    clearance: float
    turns: int
    turning_angle: float
    wall_ms: float
    iterations: int
    restarts: int
    evaluations: int
    first_free_restart: int
    first_free_iteration: int
    path: tuple[tuple[float, float], ...]

    def csv_row(self) -> list[Any]:
        """The values of :data:`CSV_COLUMNS` (w_B empty for rows without one)."""
        values = asdict(self)
        values["w_big"] = "" if self.w_big is None else self.w_big
        return [values[column] for column in CSV_COLUMNS]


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
        config = _core.PlannerConfig()
        for name, value in self.overrides:
            _set_config(config, name, value)
        config.max_restarts = self.max_restarts
        config.record_history = True  # the metrics need the per-iteration best fitness
        if self.row.w_big is not None:
            fuzzy = config.fuzzy
            fuzzy.w_big = self.row.w_big
            config.fuzzy = fuzzy
        config.refine = self.row.refine
        config.corridor_seed = self.row.corridor
        config.validate()
        return config


@dataclass(frozen=True)
class TaskResult:
    """What a task returns: its runs in seed order and their mean best-fitness curve."""

    row_index: int
    map_index: int
    records: tuple[RunRecord, ...]
    curve: tuple[float, ...]


def _set_config(config: _core.PlannerConfig, name: str, value: Number) -> None:
    *parents, leaf = name.split(".")
    if name in _RESERVED:
        raise ValueError(f"config override {name!r} is set by the evaluation itself")
    target: Any = config
    chain = []
    for part in parents:
        if part not in ("fuzzy", "pso", "gsa", "ga"):
            raise ValueError(f"unknown config override {name!r}")
        chain.append((target, part))
        target = getattr(target, part)
    current = getattr(target, leaf, None)
    if leaf.startswith("_") or current is None or isinstance(current, (list, bool)):
        raise ValueError(f"unknown config override {name!r}")
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"config override {name!r} must be a number, got {value!r}")
    if isinstance(current, int) and value != int(value):
        raise ValueError(f"config override {name!r} must be a whole number, got {value!r}")
    setattr(target, leaf, type(current)(value))
    for parent, part in reversed(chain):  # write copies of nested structs back
        setattr(parent, part, target)
        target = parent


class _MapContext(NamedTuple):
    problem: _core.Problem
    context: _core.PlanningContext
    optimum: Any
    centres: npt.NDArray[np.float64]


@functools.lru_cache(maxsize=4)
def _map_context(field_json: str, resolution: float) -> _MapContext:
    """Per worker process: a map's problem, planning context, L* and obstacle centres."""
    from hpso_cpp.api import problem_from_field
    from hpso_cpp.fields import field_from_dict
    from hpso_cpp.planning import context

    problem = problem_from_field(field_from_dict(json.loads(field_json)), resolution)
    optimum = _optimal.field_shortest_path(_field_spec(field_json), resolution, margin_px=0.0)
    return _MapContext(problem, context(problem), optimum, obstacle_centres(problem.map))


def run_task(task: Task) -> TaskResult:
    """Runs the task's seeds one after the other (``plan_batch(threads=1)``) and measures
    each run. Deterministic: the same task gives the same result anywhere (wall times
    aside)."""
    from hpso_cpp.planning import plan_batch

    prepared = _map_context(task.field_json, task.resolution)
    results = plan_batch(
        prepared.context, list(task.seeds), task.config(), task.row.method, threads=1
    )
    records = []
    curves = []
    for result in results:
        path = np.asarray(result.path)
        turns, turning = turning_stats(path)
        ratio = (
            float(_optimal.optimality_ratio(result.length, prepared.optimum))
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
# metrics


@dataclass(frozen=True)
class Metrics:
    """The Table 5 measures of one row on one map (or pooled over all maps).

    The first group follows the paper (``PAPER_NOTES.md``); the path measures are over the
    successful runs only and None when there is none. Iterations index the run-averaged
    curve: 0 is the initial swarm.
    """

    row: str
    map: str
    runs: int
    successes: int
    success_rate: float
    final_fitness: float
    convergence_iteration: int | None
    kbias_iteration: int | None
    run_time_s: float
    ms_per_plan_median: float
    ratio_median: float | None
    ratio_max: float | None
    clearance_min: float | None
    clearance_median: float | None
    turns_mean: float | None
    turning_angle_median: float | None
    first_free_iteration_median: float | None


def summarise(
    row: str,
    map_name: str,
    records: Sequence[RunRecord],
    curve: npt.ArrayLike,
    k_bias: float | None = None,
) -> Metrics:
    """The metrics of ``records`` (one row) with their run-averaged best-fitness ``curve``.

    Parameters
    ----------
    k_bias
        The fitness above which a path is collision free; default ``FitnessConfig().k_bias``.
    """
    bias = _core.FitnessConfig().k_bias if k_bias is None else k_bias
    values = np.asarray(curve, dtype=np.float64)
    free = [r for r in records if r.collision_free]

    def median(xs: Sequence[float]) -> float | None:
        return float(np.median(xs)) if xs else None

    runs = len(records)
    return Metrics(
        row=row,
        map=map_name,
        runs=runs,
        successes=len(free),
        success_rate=100.0 * len(free) / runs if runs else math.nan,
        final_fitness=float(np.mean([r.fitness for r in records])) if runs else math.nan,
        convergence_iteration=convergence_iteration(values) if len(values) else None,
        kbias_iteration=threshold_iteration(values, bias) if len(values) else None,
        run_time_s=float(sum(r.wall_ms for r in records)) / 1e3,
        ms_per_plan_median=float(np.median([r.wall_ms for r in records])) if runs else math.nan,
        ratio_median=median([r.ratio for r in free]),
        ratio_max=max((r.ratio for r in free), default=None),
        clearance_min=min((r.clearance for r in free), default=None),
        clearance_median=median([r.clearance for r in free]),
        turns_mean=float(np.mean([r.turns for r in free])) if free else None,
        turning_angle_median=median([r.turning_angle for r in free]),
        first_free_iteration_median=median(
            [float(r.first_free_iteration) for r in free if r.first_free_restart == 0]
        ),
    )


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
        with open(path, "w", newline="") as stream:
            writer = csv.writer(stream)
            writer.writerow(CSV_COLUMNS)
            for record in self.records:
                writer.writerow(record.csv_row())

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready record: settings, maps, the paper's table, metrics, curves, runs
        (with their best paths). Infinite and NaN numbers become None."""
        record: dict[str, Any] = _json_safe(
            {
                "settings": self.settings,
                "maps": [asdict(m) | {"ratio_floor": m.ratio_floor} for m in self.maps],
                "rows": [
                    {
                        "key": r.key,
                        "method": r.method,
                        "w_big": r.w_big,
                        "refine": r.refine,
                        "corridor": r.corridor,
                    }
                    for r in self.rows
                ],
                "paper_table5": {key: value._asdict() for key, value in PAPER_TABLE5.items()},
                "metrics": [asdict(m) for m in self.metrics.values()],
                "curves": [
                    {"row": row, "map": name, "mean_best_fitness": curve.tolist()}
                    for (row, name), curve in self.curves.items()
                ],
                "runs": [asdict(r) for r in self.records],
            }
        )
        return record

    def write_json(self, path: str | os.PathLike[str]) -> None:
        """:meth:`to_dict` as JSON."""
        Path(path).write_text(json.dumps(self.to_dict(), indent=1, allow_nan=False))

    def markdown(self) -> str:
        """Tables laid out like the paper's Table 5, the paper's numbers beside ours: pooled
        over all maps, then one per map. One line per row in each table."""
        runs = self.settings.get("runs", "?")
        config = self.settings.get("config", {})
        lines = [
            "# Table 5 reproduced",
            "",
            f"{len(self.maps)} maps (the paper's map is not published: its numbers come from "
            "another map, so compare tendencies, not values); "
            f"{runs} seeded runs per row and map, M = {config.get('particles', '?')}, "
            f"N = {config.get('vertices', '?')}, E = {config.get('iterations', '?')}, "
            f"{self.settings.get('max_restarts', 0)} restarts. "
            "Cells with two numbers: paper / ours. The paper's run time is for 100 runs of "
            "its implementation on its machine; ours is the planners' wall time summed over "
            "the runs (potential field not included). Iterations: 0 is the initial swarm; "
            "'-' means the run-averaged best fitness never exceeds K_Bias = 400. "
            "L/L*, clearance (px, to the nearest obstacle pixel centre; collision free means "
            "> w/2; pooled over maps of different w it is the smallest of any map), turns "
            "(heading change > 1 deg) and turning angle (deg, sum) are over the successful "
            "runs.",
            "",
        ]
        sections = [(POOLED, "All maps pooled")] + [(m.name, _map_title(m)) for m in self.maps]
        for name, title in sections:
            lines += [f"## {title}", "", *self._table(name), ""]
        return "\n".join(lines)

    def _table(self, map_name: str) -> list[str]:
        runs = self.metrics[(self.rows[0].key, map_name)].runs
        header = [
            "Method",
            "w_B",
            "Success rate (%)",
            "Final averaged fitness",
            "Convergence iteration",
            "Fitness > K_Bias iteration",
            f"Run time (s; paper: 100 runs, ours: {runs})",
            "ms / plan (median)",
            "L/L* median",
            "L/L* max",
            "clearance min (px)",
            "turns (mean)",
            "turning angle (median, deg)",
        ]
        lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
        for row in self.rows:
            m = self.metrics[(row.key, map_name)]
            paper = PAPER_TABLE5.get(row.key)
            cells = [
                row.title,
                "" if row.w_big is None else f"{row.w_big:.1f}",
                _pair(None if paper is None else paper.success_rate, m.success_rate, "{:.0f}"),
                _pair(None if paper is None else paper.final_fitness, m.final_fitness, "{:.3f}"),
                _pair(
                    None if paper is None else paper.convergence_iteration,
                    m.convergence_iteration,
                    "{}",
                ),
                _pair(None if paper is None else paper.kbias_iteration, m.kbias_iteration, "{}"),
                _pair(None if paper is None else paper.run_time_s, m.run_time_s, "{:.3f}"),
                _fmt(m.ms_per_plan_median, "{:.2f}"),
                _fmt(m.ratio_median, "{:.3f}"),
                _fmt(m.ratio_max, "{:.3f}"),
                _fmt(m.clearance_min, "{:.1f}"),
                _fmt(m.turns_mean, "{:.1f}"),
                _fmt(m.turning_angle_median, "{:.0f}"),
            ]
            lines.append("| " + " | ".join(cells) + " |")
        return lines

    def write_all(self, out_dir: str | os.PathLike[str], *, dpi: int = 110) -> dict[str, Path]:
        """Writes results.csv, results.json, table5.md, learning_curves.png and paths.png
        into ``out_dir`` (created); returns their paths by name."""
        out = Path(out_dir)
        out.mkdir(parents=True, exist_ok=True)
        paths = {
            name: out / name
            for name in (
                "results.csv",
                "results.json",
                "table5.md",
                "learning_curves.png",
                "paths.png",
            )
        }
        self.write_csv(paths["results.csv"])
        self.write_json(paths["results.json"])
        paths["table5.md"].write_text(self.markdown() + "\n")
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        for name, figure in (
            ("learning_curves.png", self.learning_curves_figure()),
            ("paths.png", self.paths_figure()),
        ):
            figure.savefig(paths[name], dpi=dpi)
            plt.close(figure)
        return paths

    # figures --------------------------------------------------------------------------------

    def learning_curves_figure(self) -> Figure:
        """The run-averaged best fitness per iteration, one line per row (cf. the paper's
        Fig. 18): one panel pooled over all maps, then one per map."""
        import matplotlib.pyplot as plt

        names = [POOLED] + [m.name for m in self.maps]
        columns = min(3, len(names))
        rows = math.ceil(len(names) / columns)
        fig, axes = plt.subplots(
            rows,
            columns,
            figsize=(5.2 * columns, 3.8 * rows),
            squeeze=False,
            constrained_layout=True,
        )
        bias = _core.FitnessConfig().k_bias
        titles = {POOLED: "all maps pooled"} | {m.name: _map_title(m) for m in self.maps}
        for ax, name in zip(axes.flat, names):
            for row in self.rows:
                curve = self.curves[(row.key, name)]
                colour, style = _row_style(row)
                ax.plot(
                    np.arange(len(curve)),
                    curve,
                    color=colour,
                    linestyle=style,
                    linewidth=1.2,
                    label=row.key,
                )
            ax.axhline(bias, color="0.3", linestyle=":", linewidth=0.8)
            ax.set_xscale("symlog", linthresh=10.0)
            ax.set_xlim(left=0)
            ax.set_ylim(0, 520)
            ax.set_title(titles[name], fontsize=9)
            ax.set_xlabel("iteration (linear to 10, log beyond)", fontsize=8)
            ax.set_ylabel("run-averaged best fitness", fontsize=8)
            ax.tick_params(labelsize=7)
        for ax in list(axes.flat)[len(names) :]:
            ax.set_axis_off()
        handles, labels = axes.flat[0].get_legend_handles_labels()
        axes.flat[0].legend(handles, labels, fontsize=6, ncol=2, loc="lower right")
        fig.suptitle("Learning curves (cf. the paper's Fig. 18); dotted: K_Bias", fontsize=10)
        return fig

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
        import matplotlib.pyplot as plt

        from hpso_cpp.planning import plan
        from hpso_cpp.plot import plot_plan

        info = self.maps[0] if map_name is None else self._map(map_name)
        chosen = self.best_records(info.name)
        field_json = self.settings["map_fields"][info.name]
        prepared = _map_context(field_json, info.resolution)
        columns = min(4, max(len(chosen), 1))
        rows = max(1, math.ceil(len(chosen) / columns))
        aspect = info.height / max(info.width, 1)
        fig, axes = plt.subplots(
            rows,
            columns,
            figsize=(3.4 * columns, 3.4 * aspect * rows + 0.6),
            squeeze=False,
            constrained_layout=True,
        )
        optimum = np.asarray(info.optimum_points)
        for ax, (row, record) in zip(axes.flat, chosen):
            task = self._task_for(row, info)
            result = plan(prepared.context, task.config(), row.method, record.seed)
            if np.asarray(result.path).tolist() != [list(p) for p in record.path]:
                raise RuntimeError(f"replaying {row.key} seed {record.seed} gave another path")
            plot_plan(prepared.problem, result, ax)
            if len(optimum):
                ax.plot(optimum[:, 0], optimum[:, 1], "k--", linewidth=1.0, label="L*")
            ax.set_title(
                f"{row.key}, seed {record.seed}\nfitness {record.fitness:.2f}, "
                f"L/L* {record.ratio:.3f}",
                fontsize=8,
            )
            ax.set_xticks([])
            ax.set_yticks([])
            legend = ax.get_legend()
            if legend is not None:
                legend.remove()
        for ax in list(axes.flat)[len(chosen) :]:
            ax.set_axis_off()
        fig.suptitle(
            f"Best path of each method on {_map_title(info)} (cf. the paper's Fig. 17); dashed: L*",
            fontsize=10,
        )
        return fig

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


def _map_title(info: MapInfo) -> str:
    kind = "the default field" if info.preset is None else f"{info.preset} field, seed {info.seed}"
    return (
        f"{info.name} ({kind}; {info.height} x {info.width} px, w = {info.safety_width_px:g} "
        f"px, L* = {info.optimum_length:.1f} px)"
    )


def _fmt(value: float | int | None, pattern: str) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return pattern.format(value)


def _pair(paper: float | int | None, ours: float | int | None, pattern: str) -> str:
    return f"{_fmt(paper, pattern)} / {_fmt(ours, pattern)}"


def _row_style(row: Row) -> tuple[Any, str]:
    import matplotlib

    if row.refine:
        return "black", "--" if row.corridor else "-"
    if row.w_big is not None:
        cmap = matplotlib.colormaps["Blues" if row.method == "h-pso" else "Reds"]
        return cmap(0.35 + 0.6 * (row.w_big - 0.6) / 0.4), "-"
    styles: dict[str, tuple[Any, str]] = {
        "pso-pfn": ("tab:cyan", "--"),
        "pso-native": ("tab:purple", ":"),
        "gsa-pfn": ("tab:orange", "--"),
        "gsa-native": ("tab:brown", ":"),
        "ga-native": ("tab:green", "-."),
    }
    return styles[row.method]


def _json_safe(value: Any) -> Any:
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    return value


class _Counter:
    """A minimal progress display on stderr when tqdm is not installed."""

    def __init__(self, total: int, label: str) -> None:
        self.total, self.done, self.label = total, 0, label
        self._show()

    def _show(self) -> None:
        end = "\n" if self.done >= self.total else ""
        print(
            f"\r{self.label}: {self.done}/{self.total} tasks", end=end, file=sys.stderr, flush=True
        )

    def update(self, count: int = 1) -> None:
        self.done += count
        self._show()

    def close(self) -> None:
        pass


class _NoProgress:
    def update(self, count: int = 1) -> None:
        pass

    def close(self) -> None:
        pass


def _progress(total: int, enabled: bool, label: str = "table5") -> Any:
    if not enabled:
        return _NoProgress()
    try:
        from tqdm import tqdm
    except ImportError:
        return _Counter(total, label)
    return tqdm(total=total, desc=label, unit="task", file=sys.stderr)


def _check_overrides(overrides: Mapping[str, Number] | None) -> tuple[tuple[str, Number], ...]:
    items = tuple(sorted((overrides or {}).items()))
    config = _core.PlannerConfig()
    for name, value in items:
        _set_config(config, name, value)
    config.validate()
    return items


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
        Show a progress bar on stderr (tqdm when installed, else a counter).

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
    outcomes = execute(run_task, tasks, executor, workers, progress)
    outcomes.sort(key=lambda o: (o.row_index, o.map_index))

    records = [record for outcome in outcomes for record in outcome.records]
    curves: dict[tuple[str, str], npt.NDArray[np.float64]] = {}
    metrics: dict[tuple[str, str], Metrics] = {}
    for outcome in outcomes:
        row, name = chosen_rows[outcome.row_index], eval_maps[outcome.map_index].name
        curves[(row.key, name)] = np.asarray(outcome.curve, dtype=np.float64)
    for row in chosen_rows:
        per_map = [curves[(row.key, m.name)] for m in eval_maps]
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

    settings: dict[str, Any] = {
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
        "executor": type(executor).__name__ if executor is not None else _default_name(workers),
        "machine": {
            "platform": platform.platform(),
            "python": platform.python_version(),
            "cpus": os.cpu_count(),
        },
        "wall_s": time.perf_counter() - started,
        "map_fields": dict(zip(names, field_jsons)),
    }
    return Table5Result(chosen_rows, infos, records, curves, metrics, settings)


def _default_name(workers: int) -> str:
    return "serial" if workers == 1 else f"ProcessPoolExecutor({workers or os.cpu_count()})"


def _process_pool(workers: int) -> concurrent.futures.ProcessPoolExecutor:
    """A local pool of ``workers`` processes (0: one per core). From Python 3.12 on, where
    forking a process that runs threads warns (and may deadlock), it starts them from a
    fork server, as Python 3.14 does by default; before, with the platform's default."""
    import multiprocessing

    context = None
    if sys.version_info >= (3, 12) and "forkserver" in multiprocessing.get_all_start_methods():
        context = multiprocessing.get_context("forkserver")
    return concurrent.futures.ProcessPoolExecutor(workers or None, mp_context=context)


_TaskT = TypeVar("_TaskT")
_ResultT = TypeVar("_ResultT")


def execute(
    function: Callable[[_TaskT], _ResultT],
    tasks: Sequence[_TaskT],
    executor: concurrent.futures.Executor | None,
    workers: int,
    progress: bool,
    label: str = "table5",
) -> list[_ResultT]:
    """``[function(task) for task in tasks]`` on ``executor`` (not shut down), or on a local
    process pool of ``workers`` processes (0: one per core), or serially when ``workers ==
    1``; with a progress bar on stderr. A task's error is raised as soon as it arrives.
    ``function`` must be picklable (a module-level function) for process pools."""
    if executor is None and workers == 1:
        bar = _progress(len(tasks), progress, label)
        try:
            outcomes = []
            for task in tasks:
                outcomes.append(function(task))
                bar.update(1)
        finally:
            bar.close()
        return outcomes
    own = executor is None
    pool = _process_pool(workers) if own else executor
    assert pool is not None
    try:
        # Everything is submitted before the progress bar starts its thread, so a fork-based
        # pool forks before there is one.
        futures = [pool.submit(function, task) for task in tasks]
        bar = _progress(len(tasks), progress, label)
        try:
            for future in concurrent.futures.as_completed(futures):
                future.result()  # re-raises a task's error at once
                bar.update(1)
        finally:
            bar.close()
        return [future.result() for future in futures]
    finally:
        if own:
            pool.shutdown(cancel_futures=True)
