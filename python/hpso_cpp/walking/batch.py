"""Many seeded walking trials of one planned path, in parallel processes, with a summary.

:func:`run_batch` runs trial seeds ``first_seed, first_seed + 1, ...`` of
:func:`hpso_cpp.walking.trial.run_trial` (kinematic: see that module), spread over worker
processes that each build one :class:`~hpso_cpp.walking.trial.WalkingSession` and reuse it,
and reports the success rate, the failure reasons, the distribution of the minimum clearance
and the time to finish, with a progress bar on stderr (:func:`hpso_cpp._runner.progress_bar`).

The trials of a seed do not depend on the number of workers or on their order: every trial
draws its randomness from its own seed only. As for any process pool that may spawn its
workers (Python >= 3.12 uses a fork server here; Windows and macOS spawn), a script that runs
a batch with several workers should do so under ``if __name__ == "__main__":``.
"""

from __future__ import annotations

import functools
import time
from collections import Counter
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np
import numpy.typing as npt

from hpso_cpp import _checks, _core
from hpso_cpp._runner import chunks, execute, worker_count
from hpso_cpp.fields import Field, field_from_dict
from hpso_cpp.walking.gait import GaitPreset, gait_preset
from hpso_cpp.walking.humanoid import BODY_HEIGHTS
from hpso_cpp.walking.trial import (
    MIN_TICK_HZ,
    TIME_LIMIT,
    TrialResult,
    WalkingSession,
    check_tick_rate,
    run_trial,
)

__all__ = ["BatchResult", "Validation", "run_batch", "validate_plan"]


@dataclass(frozen=True)
class BatchResult:
    """Trials of one path and their summary.

    Attributes
    ----------
    trials : tuple of TrialResult
        In seed order.
    wall_s : float
        Wall time of the batch, seconds.
    workers : int
        Processes used (1: in this process).
    """

    trials: tuple[TrialResult, ...]
    wall_s: float
    workers: int

    @property
    def success_rate(self) -> float:
        """Fraction of successful trials (0 for an empty batch)."""
        return sum(t.success for t in self.trials) / len(self.trials) if self.trials else 0.0

    def reasons(self) -> dict[str, int]:
        """Number of trials per end reason (``"success"``, ``"contact"``, ...)."""
        return dict(Counter(t.reason for t in self.trials).most_common())

    def contacts(self) -> dict[str, int]:
        """Contact failures per ``"link -> obstacle"`` pair."""
        pairs = Counter(
            f"{t.contact.link} -> {t.contact.obstacle}" for t in self.trials if t.contact
        )
        return dict(pairs.most_common())

    def clearances(self) -> npt.NDArray[np.float64]:
        """Minimum clearance of each trial that measured one (metres; contacts count 0)."""
        return np.array([t.min_clearance for t in self.trials if t.min_clearance is not None])

    def summary(self) -> dict[str, Any]:
        """Success rate, reasons, clearance and finish-time statistics (JSON-ready)."""

        def stats(values: npt.NDArray[np.float64]) -> dict[str, float] | None:
            if values.size == 0:
                return None
            q = np.percentile(values, [0, 5, 25, 50, 75, 95, 100])
            return {
                "min": float(q[0]),
                "p05": float(q[1]),
                "p25": float(q[2]),
                "median": float(q[3]),
                "p75": float(q[4]),
                "p95": float(q[5]),
                "max": float(q[6]),
                "mean": float(values.mean()),
            }

        finish = np.array([t.time for t in self.trials if t.success])
        cpu = max(self.workers, 1)
        return {
            "trials": len(self.trials),
            "successes": int(sum(t.success for t in self.trials)),
            "success_rate": self.success_rate,
            "reasons": self.reasons(),
            "contacts": self.contacts(),
            "min_clearance_m": stats(self.clearances()),
            "time_to_finish_s": stats(finish),
            "steps": stats(np.array([float(t.steps) for t in self.trials])),
            "wall_s": self.wall_s,
            "workers": self.workers,
            "wall_s_per_trial_per_worker": (
                self.wall_s * cpu / len(self.trials) if self.trials else None
            ),
        }

    def report(self) -> str:
        """A few human-readable lines."""
        s = self.summary()
        lines = [
            f"{s['successes']}/{s['trials']} trials succeeded ({s['success_rate']:.0%}); "
            + ", ".join(f"{k}: {v}" for k, v in s["reasons"].items())
        ]
        for pair, count in s["contacts"].items():
            lines.append(f"  contact {pair}: {count}")
        clearance = s["min_clearance_m"]
        if clearance is not None:
            lines.append(
                "  min clearance per trial: "
                f"min {clearance['min'] * 100:.1f} cm, median {clearance['median'] * 100:.1f} cm, "
                f"max {clearance['max'] * 100:.1f} cm"
            )
        finish = s["time_to_finish_s"]
        if finish is not None:
            lines.append(
                f"  time to finish: median {finish['median']:.1f} s "
                f"(min {finish['min']:.1f}, max {finish['max']:.1f})"
            )
        lines.append(f"  {s['wall_s']:.2f} s wall with {s['workers']} worker(s)")
        return "\n".join(lines)


# --------------------------------------------------------------------------------------------
# workers

_SESSION: WalkingSession | None = None
_SESSION_KEY: tuple[str, str] | None = None


def _worker_trials(
    field_dict: dict[str, Any],
    preset: GaitPreset,
    path: npt.NDArray[np.float64],
    seeds: list[int],
    options: dict[str, Any],
) -> list[TrialResult]:
    """Run some seeds in a worker process, reusing its session across calls."""
    global _SESSION, _SESSION_KEY
    key = (repr(field_dict), repr(preset))
    if _SESSION is None or _SESSION_KEY != key:
        if _SESSION is not None:
            _SESSION.close()
        _SESSION = WalkingSession(field_from_dict(field_dict), preset)
        _SESSION_KEY = key
    return [run_trial(_SESSION, path, seed=seed, **options) for seed in seeds]


def run_batch(
    field: Field,
    path_m: npt.ArrayLike,
    trials: int = 100,
    *,
    preset: str | GaitPreset = "adult",
    first_seed: int = 0,
    localisation: str = "truth",
    workers: int = 0,
    tick_hz: float = MIN_TICK_HZ,
    clearance_hz: float = 10.0,
    progress: bool = True,
    on_result: Callable[[TrialResult], None] | None = None,
) -> BatchResult:
    """Run ``trials`` seeded walking trials of one path.

    Parameters
    ----------
    field : Field
        The field (metres).
    path_m : array_like
        ``(K, 2)`` planned path in field metres.
    trials : int, default 100
        Number of trials; seeds ``first_seed .. first_seed + trials - 1``.
    preset : str or GaitPreset, default "adult"
    first_seed : int, default 0
    localisation : {"truth", "odometry"}
    workers : int, default 0
        Processes; 0 uses one per CPU core (at most one per trial), 1 runs in this process.
    tick_hz, clearance_hz : float
        Passed to :func:`run_trial`.
    progress : bool, default True
        Draw a progress bar on stderr.
    on_result : callable, optional
        Called with each trial as it arrives (in completion order).

    Returns
    -------
    BatchResult
        Trials in seed order, wall time and workers.

    Raises
    ------
    TypeError, ValueError
        On bad counts, seeds or options (checked before any process starts).
    """
    if not isinstance(field, Field):
        raise TypeError(f"field must be a Field, got {type(field).__name__}")
    count_trials = _checks.count(trials, "trials", 1)
    start_seed = _checks.count(first_seed, "first_seed")
    count_workers = _checks.count(workers, "workers")
    chosen = gait_preset(preset)
    path = np.array(path_m, dtype=np.float64)
    options: dict[str, Any] = {
        "localisation": localisation,
        "tick_hz": tick_hz,
        "clearance_hz": clearance_hz,
    }
    run_trial_checks(path, options)
    seeds = list(range(start_seed, start_seed + count_trials))
    count = worker_count(count_workers, count_trials)
    started = time.perf_counter()
    label = "walking trials"
    if count <= 1:
        with WalkingSession(field, chosen) as session:
            serial = functools.partial(_session_trials, session, path, options)
            results = run_trials(serial, seeds, 1, label, progress, on_result)
    else:
        task = functools.partial(_worker_trials, field.to_dict(), chosen, path, options=options)
        results = run_trials(task, seeds, count, label, progress, on_result)
    return BatchResult(tuple(results), time.perf_counter() - started, count)


_TrialT = TypeVar("_TrialT")


def run_trials(
    task: Callable[[list[int]], list[_TrialT]],
    seeds: list[int],
    workers: int,
    label: str,
    progress: bool,
    on_result: Callable[[_TrialT], None] | None,
) -> list[_TrialT]:
    """``task`` on chunks of ``seeds`` (about four per worker) on ``workers`` processes (in
    this process for 1), with a progress bar counting trials and successes; the trials (with
    ``seed`` and ``success`` attributes) in seed order. ``on_result`` sees each trial as it
    arrives."""
    done: list[Any] = []

    def collect(batch: list[_TrialT]) -> str:
        for result in batch:
            done.append(result)
            if on_result is not None:
                on_result(result)
        return f"{sum(bool(r.success) for r in done)} ok"

    parts = chunks(seeds, workers * 4) if workers > 1 else [[seed] for seed in seeds]
    execute(task, parts, None, workers, progress, label, size=len, on_done=collect)
    return sorted(done, key=lambda r: int(r.seed))


def _session_trials(
    session: WalkingSession,
    path: npt.NDArray[np.float64],
    options: dict[str, Any],
    seeds: list[int],
) -> list[TrialResult]:
    return [run_trial(session, path, seed=seed, **options) for seed in seeds]


def run_trial_checks(path: npt.NDArray[np.float64], options: dict[str, Any]) -> None:
    """Raise the errors :func:`run_trial` would raise for these arguments, without a world."""
    if path.ndim != 2 or path.shape[1] != 2 or path.shape[0] < 2 or not np.isfinite(path).all():
        raise ValueError(f"path_m must be a finite (K, 2) array with K >= 2, got {path.shape}")
    from hpso_cpp.walking.follower import LOCALISATION_MODES

    if options["localisation"] not in LOCALISATION_MODES:
        raise ValueError(
            f"localisation must be one of {LOCALISATION_MODES}, got {options['localisation']!r}"
        )
    check_tick_rate(options["tick_hz"], TIME_LIMIT)


@dataclass(frozen=True)
class Validation:
    """A plan on a field and the walking trials of its path.

    Attributes
    ----------
    field : Field
    plan : object
        The planner's ``PlanResult`` (path in pixels).
    path_m : numpy.ndarray
        ``(K, 2)`` planned path in field metres.
    resolution : float
        Metres per pixel of the planning raster.
    batch : BatchResult
    preset : str
    localisation : str
    planning_ms : float
        Wall time of rasterising the field, building its planning context and planning.
    """

    field: Field
    plan: Any
    path_m: npt.NDArray[np.float64]
    resolution: float
    batch: BatchResult
    preset: str
    localisation: str
    planning_ms: float = 0.0

    def to_dict(self, include_trials: bool = True) -> dict[str, Any]:
        """JSON-ready record: plan, walking summary and (optionally) every trial. The plan is
        :func:`~hpso_cpp.planning.result_to_dict`'s record, whose ``history`` is null unless
        the plan's config set ``record_history``."""
        from hpso_cpp.frames import MapFrame
        from hpso_cpp.planning import result_to_dict

        frame = MapFrame.of_field(self.field, self.resolution)
        record: dict[str, Any] = {
            "field": self.field.name,
            "preset": self.preset,
            "localisation": self.localisation,
            "validator": "kinematic (posed humanoid, contact queries; no balance simulation)",
            "body_height_m": BODY_HEIGHTS.get(self.preset),
            "plan": result_to_dict(self.plan, frame),
            "path_m": frame.field_to_world(self.path_m).tolist(),
            "path_field_m": self.path_m.tolist(),
            "frame": frame.to_dict(),
            "walking": self.batch.summary(),
        }
        if include_trials:
            record["trials"] = [t.to_dict() for t in self.batch.trials]
        return record


def validate_plan(
    field: Field,
    *,
    planner: str = "h-pso",
    config: _core.PlannerConfig | None = None,
    trials: int = 100,
    preset: str | GaitPreset = "adult",
    seed: int = 0,
    localisation: str = "truth",
    workers: int = 0,
    resolution: float = 0.01,
    progress: bool = True,
) -> Validation:
    """Plan a path on ``field`` and walk it in ``trials`` seeded trials.

    The planner runs on the field rasterised at ``resolution`` with the field's safety width,
    ``config`` (default: the paper's settings) and seed ``seed``; the trials use seeds
    ``seed .. seed + trials - 1``.

    Raises
    ------
    TypeError, ValueError
        On a bad field, planner name, count or option.
    """
    from hpso_cpp.planning import as_method, plan
    from hpso_cpp.problems import problem_from_field
    from hpso_cpp.walking.trial import paths_to_field

    if not isinstance(field, Field):
        raise TypeError(f"field must be a Field, got {type(field).__name__}")
    method = as_method(planner)
    chosen = gait_preset(preset)
    started = time.perf_counter()
    problem = problem_from_field(field, resolution)
    result = plan(problem, config, method, seed)
    planning_ms = (time.perf_counter() - started) * 1e3
    path_m = paths_to_field(np.asarray(result.path), resolution)
    batch = run_batch(
        field,
        path_m,
        trials,
        preset=chosen,
        first_seed=seed,
        localisation=localisation,
        workers=workers,
        progress=progress,
    )
    return Validation(
        field, result, path_m, resolution, batch, chosen.name, localisation, planning_ms
    )
