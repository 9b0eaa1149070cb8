"""The measures of Table 5: one record per run, the run-averaged curves and the metrics of a
row on a map (``PAPER_TABLE5`` and ``PAPER_NOTES.md``, "Evaluation (Table 5)", define the
paper's; the path measures are ours)."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from hpso_cpp import _core

__all__ = [
    "CONVERGENCE_FRACTION",
    "CSV_COLUMNS",
    "POOLED",
    "Metrics",
    "RunRecord",
    "convergence_iteration",
    "mean_curve",
    "summarise",
    "threshold_iteration",
]

#: Fraction of the final run-averaged best fitness that defines the convergence iteration.
CONVERGENCE_FRACTION = 0.95
#: The map name of the metrics pooled over every map.
POOLED = "all"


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
# runs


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
