"""Many closed-loop trials in parallel processes, and the side-by-side with map validation.

:func:`run_vision_batch` runs trial seeds ``first_seed, first_seed + 1, ...`` of
:func:`hpso_cpp.walking.loop.run_loop_trial` in worker processes (one
:class:`~hpso_cpp.walking.trial.WalkingSession` per worker, reused), and summarises them with
the summary of :class:`hpso_cpp.walking.batch.BatchResult` (success rate, failures by
reason, clearance, time to finish) plus the loop's own figures: wall time per trial split into
render, vision, planning and walking, re-plans and the final map IoU.

:func:`compare_validation` runs, on the same trial seeds, the ground-truth-map validation of
:func:`hpso_cpp.walking.batch.validate_plan` (one plan on the whole true map, walked in every
trial) and one closed-loop batch per :class:`~hpso_cpp.walking.loop.LoopConfig` (for example
the oracle and the camera), and prints them side by side (:meth:`SideBySide.table`).

As for :mod:`hpso_cpp.walking.batch`, a script that runs several workers should do so under
``if __name__ == "__main__":``.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from hpso_cpp import _checks, _core
from hpso_cpp._runner import worker_count
from hpso_cpp.fields import Field, field_from_dict
from hpso_cpp.planning import config_from_dict, config_to_dict
from hpso_cpp.walking.batch import BatchResult, Validation, run_trials, validate_plan
from hpso_cpp.walking.gait import GaitPreset, gait_preset
from hpso_cpp.walking.loop import LoopConfig, VisionTrialResult, run_loop_trial
from hpso_cpp.walking.trial import WalkingSession

__all__ = [
    "TIME_PARTS",
    "SideBySide",
    "VisionBatchResult",
    "compare_validation",
    "run_vision_batch",
]

#: The parts of a trial's wall time, in the order of the reports.
TIME_PARTS = ("render", "vision", "planning", "walking")


def _stats(values: npt.NDArray[np.float64]) -> dict[str, float] | None:
    if values.size == 0:
        return None
    return {
        "min": float(values.min()),
        "median": float(np.median(values)),
        "mean": float(values.mean()),
        "p95": float(np.percentile(values, 95)),
        "max": float(values.max()),
    }


@dataclass(frozen=True)
class VisionBatchResult:
    """Closed-loop trials and their summary.

    Attributes
    ----------
    trials : tuple of VisionTrialResult
        In seed order.
    wall_s : float
        Wall time of the batch, seconds.
    workers : int
        Processes used (1: in this process).
    config : LoopConfig
        The loop settings of every trial.
    """

    trials: tuple[VisionTrialResult, ...]
    wall_s: float
    workers: int
    config: LoopConfig

    def batch(self) -> BatchResult:
        """The walking checks as a :class:`BatchResult` (its summary and report)."""
        return BatchResult(tuple(t.trial for t in self.trials), self.wall_s, self.workers)

    @property
    def success_rate(self) -> float:
        """Fraction of successful trials."""
        return self.batch().success_rate

    def reasons(self) -> dict[str, int]:
        """Trials per end reason."""
        return self.batch().reasons()

    def time_ms(self) -> dict[str, dict[str, float] | None]:
        """Per-trial wall time statistics (ms) of each part of :data:`TIME_PARTS` and the total."""
        parts: dict[str, dict[str, float] | None] = {
            part: _stats(np.array([getattr(t, f"{part}_ms") for t in self.trials]))
            for part in TIME_PARTS
        }
        parts["total"] = _stats(np.array([t.total_ms for t in self.trials]))
        return parts

    def summary(self) -> dict[str, Any]:
        """:meth:`BatchResult.summary` plus perception, time split, re-plans and map IoU."""
        record = self.batch().summary()
        plans = [event for t in self.trials for event in t.plans]
        record.update(
            {
                "perception": self.config.perception,
                "localisation": self.config.localisation,
                "replan_every": self.config.replan_every,
                "skip_unchanged": self.config.skip_unchanged,
                "on_change": self.config.on_change,
                "time_ms_per_trial": self.time_ms(),
                "replans": _stats(np.array([float(t.replans) for t in self.trials])),
                "replan_triggers": dict(sorted(_count(event.trigger for event in plans).items())),
                "plans_kept_old_path": sum(not event.adopted for event in plans),
                "plans_not_collision_free": sum(not event.collision_free for event in plans),
                "plans_start_shifted": sum(event.start_shifted for event in plans),
                "planning_ms_per_plan": _stats(np.array([event.planning_ms for event in plans])),
                "frames": _stats(np.array([float(t.frames) for t in self.trials])),
                "map_iou": _stats(np.array([t.map_iou for t in self.trials])),
            }
        )
        return record

    def report(self) -> str:
        """The lines of :meth:`BatchResult.report`, then the loop's figures."""
        s = self.summary()
        lines = [self.batch().report()]
        times = s["time_ms_per_trial"]
        if times["total"] is not None:
            split = ", ".join(
                f"{part} {times[part]['mean']:.0f}" for part in TIME_PARTS if times[part]
            )
            lines.append(f"  time per trial (mean ms): {split}; total {times['total']['mean']:.0f}")
        if s["replans"] is not None:
            lines.append(
                f"  re-plans per trial: median {s['replans']['median']:.0f} "
                f"(max {s['replans']['max']:.0f}); triggers {s['replan_triggers']}; "
                f"kept old path {s['plans_kept_old_path']}, start shifted "
                f"{s['plans_start_shifted']}"
            )
        if s["map_iou"] is not None:
            lines.append(
                f"  final map IoU: median {s['map_iou']['median']:.3f} "
                f"(min {s['map_iou']['min']:.3f})"
            )
        return "\n".join(lines)

    def to_dict(self, include_trials: bool = True) -> dict[str, Any]:
        """JSON-ready summary and (optionally) every trial."""
        record: dict[str, Any] = {"summary": self.summary()}
        if include_trials:
            record["trials"] = [t.to_dict() for t in self.trials]
        return record


def _count(items: Iterable[str]) -> dict[str, int]:
    counts: dict[str, int] = {}
    for item in items:
        counts[item] = counts.get(item, 0) + 1
    return counts


# --------------------------------------------------------------------------------------------
# workers

_SESSION: WalkingSession | None = None
_SESSION_KEY: tuple[str, str, bool] | None = None


def _portable(config: LoopConfig) -> tuple[LoopConfig, dict[str, Any] | None]:
    """The config without its PlannerConfig (a bound struct, which does not pickle), and that
    config as a dict (:func:`hpso_cpp.planning.config_to_dict`)."""
    planner = config.planner_config
    if planner is None:
        return config, None
    return dataclasses.replace(config, planner_config=None), config_to_dict(planner)


def _restore(config: LoopConfig, fields: dict[str, Any] | None) -> LoopConfig:
    if fields is None:
        return config
    planner = config_from_dict(_core.PlannerConfig, fields)
    return dataclasses.replace(config, planner_config=planner)


def _session_for(field: Field, preset: GaitPreset, visuals: bool) -> WalkingSession:
    global _SESSION, _SESSION_KEY
    key = (repr(field.to_dict()), repr(preset), visuals)
    if _SESSION is None or _SESSION_KEY != key:
        if _SESSION is not None:
            _SESSION.close()
        _SESSION = WalkingSession(field, preset, visuals=visuals)
        _SESSION_KEY = key
    return _SESSION


def _worker_trials(
    field_dict: dict[str, Any],
    preset: GaitPreset,
    config: LoopConfig,
    planner_fields: dict[str, Any] | None,
    seeds: list[int],
) -> list[VisionTrialResult]:
    """Run some seeds in a worker process, reusing its session across calls."""
    session = _session_for(field_from_dict(field_dict), preset, config.perception == "camera")
    restored = _restore(config, planner_fields)
    return [run_loop_trial(session, restored, seed=seed) for seed in seeds]


def run_vision_batch(
    field: Field,
    trials: int = 20,
    *,
    config: LoopConfig | None = None,
    preset: str | GaitPreset = "adult",
    first_seed: int = 0,
    workers: int = 0,
    progress: bool = True,
    on_result: Callable[[VisionTrialResult], None] | None = None,
) -> VisionBatchResult:
    """Run ``trials`` seeded closed-loop trials on one field.

    Parameters
    ----------
    field : Field
    trials : int, default 20
        Seeds ``first_seed .. first_seed + trials - 1``.
    config : LoopConfig, optional
        Default ``LoopConfig()`` (oracle perception).
    preset : str or GaitPreset, default "adult"
    first_seed : int, default 0
    workers : int, default 0
        Processes; 0: one per CPU core (at most one per trial), 1: in this process.
    progress : bool, default True
        Progress bar on stderr.
    on_result : callable, optional
        Called with each trial as it arrives (in completion order).

    Returns
    -------
    VisionBatchResult

    Raises
    ------
    TypeError, ValueError
        On bad counts, seeds or options (before any process starts).
    """
    if not isinstance(field, Field):
        raise TypeError(f"field must be a Field, got {type(field).__name__}")
    count_trials = _checks.count(trials, "trials", 1)
    start_seed = _checks.count(first_seed, "first_seed")
    count_workers = _checks.count(workers, "workers")
    if config is None:
        config = LoopConfig()
    if not isinstance(config, LoopConfig):
        raise TypeError(f"config must be a LoopConfig, got {type(config).__name__}")
    chosen = gait_preset(preset)
    seeds = list(range(start_seed, start_seed + count_trials))
    count = worker_count(count_workers, count_trials)
    label = f"{config.perception} loop trials"
    started = time.perf_counter()
    if count <= 1:
        with WalkingSession(field, chosen, visuals=config.perception == "camera") as session:
            serial = functools.partial(_session_trials, session, config)
            results = run_trials(serial, seeds, 1, label, progress, on_result)
    else:
        portable, planner_fields = _portable(config)
        task = functools.partial(_worker_trials, field.to_dict(), chosen, portable, planner_fields)
        results = run_trials(task, seeds, count, label, progress, on_result)
    return VisionBatchResult(tuple(results), time.perf_counter() - started, count, config)


def _session_trials(
    session: WalkingSession, config: LoopConfig, seeds: list[int]
) -> list[VisionTrialResult]:
    return [run_loop_trial(session, config, seed=seed) for seed in seeds]


# --------------------------------------------------------------------------------------------
# side by side


@dataclass(frozen=True)
class SideBySide:
    """Ground-truth-map validation and closed-loop batches on the same trial seeds.

    Attributes
    ----------
    field : Field
    truth : Validation
        One plan on the whole true map (planner seed ``first_seed``), walked in every trial.
    truth_planning_ms : float
        Wall time of that plan (problem, context and plan).
    loops : tuple of (str, VisionBatchResult)
        Labelled closed-loop batches.
    """

    field: Field
    truth: Validation
    truth_planning_ms: float
    loops: tuple[tuple[str, VisionBatchResult], ...]

    def rows(self) -> list[dict[str, Any]]:
        """One row per column of the table: label, success, reasons, time split (mean ms)."""
        truth = self.truth.batch.summary()
        walking = truth["wall_s_per_trial_per_worker"]
        rows: list[dict[str, Any]] = [
            {
                "label": "ground-truth map",
                "trials": truth["trials"],
                "successes": truth["successes"],
                "success_rate": truth["success_rate"],
                "reasons": truth["reasons"],
                "render_ms": 0.0,
                "vision_ms": 0.0,
                "planning_ms": self.truth_planning_ms,
                "walking_ms": None if walking is None else walking * 1e3,
                "replans": 0.0,
                "map_iou": 1.0,
            }
        ]
        for label, batch in self.loops:
            s = batch.summary()
            times = s["time_ms_per_trial"]
            rows.append(
                {
                    "label": label,
                    "trials": s["trials"],
                    "successes": s["successes"],
                    "success_rate": s["success_rate"],
                    "reasons": s["reasons"],
                    **{f"{part}_ms": times[part]["mean"] for part in TIME_PARTS},
                    "replans": s["replans"]["mean"],
                    "map_iou": s["map_iou"]["mean"],
                }
            )
        return rows

    def loop_reports(self) -> str:
        """Each loop's :meth:`VisionBatchResult.report` and its planning time per call."""
        lines = []
        for label, batch in self.loops:
            per_plan = batch.summary()["planning_ms_per_plan"]
            lines.append(f"{label}: {batch.report()}")
            if per_plan is not None:
                lines.append(
                    f"  planning per call: median {per_plan['median']:.0f} ms, "
                    f"p95 {per_plan['p95']:.0f} ms"
                )
        return "\n".join(lines)

    def table(self) -> str:
        """A Markdown table of :meth:`rows`."""
        header = (
            "| validation | success | failures by reason | render ms | vision ms | "
            "planning ms | walking ms | re-plans | map IoU |"
        )
        lines = [header, "|" + "---|" * 9]
        for row in self.rows():
            failures = ", ".join(f"{k} {v}" for k, v in row["reasons"].items() if k != "success")
            walking = "n/a" if row["walking_ms"] is None else f"{row['walking_ms']:.0f}"
            lines.append(
                f"| {row['label']} | {row['successes']}/{row['trials']} "
                f"({row['success_rate']:.0%}) | {failures or '-'} | {row['render_ms']:.0f} | "
                f"{row['vision_ms']:.0f} | {row['planning_ms']:.0f} | {walking} | "
                f"{row['replans']:.1f} | {row['map_iou']:.3f} |"
            )
        return "\n".join(lines)

    def to_dict(self, include_trials: bool = True) -> dict[str, Any]:
        """JSON-ready: the rows, the ground-truth validation and every loop batch."""
        return {
            "field": self.field.name,
            "rows": self.rows(),
            "ground_truth": {
                **self.truth.to_dict(include_trials),
                "planning_ms": self.truth_planning_ms,
            },
            "loops": {label: batch.to_dict(include_trials) for label, batch in self.loops},
        }


def compare_validation(
    field: Field,
    configs: Sequence[tuple[str, LoopConfig]],
    trials: int = 20,
    *,
    preset: str | GaitPreset = "adult",
    first_seed: int = 0,
    planner: str = "h-pso",
    planner_config: _core.PlannerConfig | None = None,
    localisation: str = "truth",
    resolution: float = 0.01,
    workers: int = 0,
    progress: bool = True,
) -> SideBySide:
    """Ground-truth-map validation and closed-loop batches on trial seeds
    ``first_seed .. first_seed + trials - 1``.

    Parameters
    ----------
    field : Field
    configs : sequence of (str, LoopConfig)
        Labelled loop settings, one batch each.
    trials, preset, first_seed, workers, progress
        As in :func:`run_vision_batch`.
    planner, planner_config, localisation, resolution
        Of the ground-truth validation (:func:`validate_plan`).

    Returns
    -------
    SideBySide
    """
    if not isinstance(field, Field):
        raise TypeError(f"field must be a Field, got {type(field).__name__}")
    checked: list[tuple[str, LoopConfig]] = []
    for item in configs:
        if (
            not isinstance(item, tuple)
            or len(item) != 2
            or not isinstance(item[0], str)
            or not isinstance(item[1], LoopConfig)
        ):
            raise TypeError("configs must be a sequence of (label, LoopConfig) pairs")
        checked.append(item)
    if not checked:
        raise ValueError("configs must name at least one loop configuration")
    truth = validate_plan(
        field,
        planner=planner,
        config=planner_config,
        trials=trials,
        preset=preset,
        seed=first_seed,
        localisation=localisation,
        workers=workers,
        resolution=resolution,
        progress=progress,
    )
    loops = tuple(
        (
            label,
            run_vision_batch(
                field,
                trials,
                config=config,
                preset=preset,
                first_seed=first_seed,
                workers=workers,
                progress=progress,
            ),
        )
        for label, config in checked
    )
    return SideBySide(field, truth, truth.planning_ms, loops)
