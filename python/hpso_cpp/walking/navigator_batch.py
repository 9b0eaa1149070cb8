"""Navigator trials over many fields, next to the global-map loop, in worker processes.

:func:`run_field_batch` runs one trial per field (trial seed = the field's index in the list)
for each mode:

``"navigator"``
    :func:`hpso_cpp.walking.navigator_loop.run_navigator_trial`: image, IMU and odometry in,
    commands out.
``"global-odometry"``, ``"global-truth"``
    :func:`hpso_cpp.walking.loop.run_loop_trial` with the camera perception and a global
    ground map, localised by dead reckoning or told the true pose.

On gate-only fields (``expect_no_way``) a navigator trial succeeds when the navigator stops
with ``"no_way"`` and the body touched nothing.

As for :mod:`hpso_cpp.walking.batch`, a script that runs several workers should do so under
``if __name__ == "__main__":``.
"""

from __future__ import annotations

import dataclasses
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np

from hpso_cpp._runner import execute, worker_count
from hpso_cpp.fields import Field, field_from_dict
from hpso_cpp.walking.loop import LoopConfig, run_loop_trial
from hpso_cpp.walking.navigator_loop import NavigatorTrialConfig, run_navigator_trial
from hpso_cpp.walking.trial import WalkingSession

__all__ = ["BATCH_MODES", "FieldTrial", "ModeResult", "rule_fields", "run_field_batch"]

#: Modes of :func:`run_field_batch`.
BATCH_MODES = ("navigator", "global-odometry", "global-truth")


@dataclass(frozen=True)
class FieldTrial:
    """One trial of one mode on one field."""

    field_name: str
    preset: str
    seed: int
    success: bool
    reason: str
    status: str
    detail: str
    wall_s: float
    tick_ms: tuple[float, ...] = field(repr=False, default=())

    def to_dict(self) -> dict[str, Any]:
        record = dataclasses.asdict(self)
        record.pop("tick_ms")
        return record


@dataclass(frozen=True)
class ModeResult:
    """All trials of one mode."""

    mode: str
    trials: tuple[FieldTrial, ...]
    wall_s: float
    workers: int

    @property
    def succeeded(self) -> int:
        return sum(t.success for t in self.trials)

    def reasons(self) -> dict[str, int]:
        counts: dict[str, int] = {}
        for t in self.trials:
            if not t.success:
                key = t.reason if t.status in ("", t.reason) else f"{t.reason} ({t.status})"
                counts[key] = counts.get(key, 0) + 1
        return dict(sorted(counts.items()))

    def line(self) -> str:
        """``<mode>: K/N trials succeeded`` with the failures by reason and the wall time."""
        reasons = ", ".join(f"{k} {v}" for k, v in self.reasons().items()) or "none"
        return (
            f"{self.mode}: {self.succeeded}/{len(self.trials)} trials succeeded "
            f"(failures: {reasons}; {self.wall_s:.0f} s on {self.workers} workers)"
        )

    def tick_ms(self) -> np.ndarray:
        """Every navigator tick's compute time of the batch, ms."""
        parts = [np.asarray(t.tick_ms) for t in self.trials if t.tick_ms]
        return np.concatenate(parts) if parts else np.zeros(0)

    def to_dict(self) -> dict[str, Any]:
        ticks = self.tick_ms()
        return {
            "mode": self.mode,
            "succeeded": self.succeeded,
            "trials": [t.to_dict() for t in self.trials],
            "reasons": self.reasons(),
            "wall_s": self.wall_s,
            "workers": self.workers,
            "tick_ms_median": float(np.median(ticks)) if len(ticks) else None,
            "tick_ms_p99": float(np.percentile(ticks, 99)) if len(ticks) else None,
        }


def rule_fields(
    count_per_preset: int, *, gate_only: bool = False, first_seed: int = 1
) -> list[tuple[Field, str]]:
    """Generated rule fields: ``count_per_preset`` kid then adult fields of seeds
    ``first_seed ..``, each with its preset name."""
    from hpso_cpp.generator import random_field

    fields: list[tuple[Field, str]] = []
    for preset in ("kid", "adult"):
        for seed in range(first_seed, first_seed + count_per_preset):
            fields.append((random_field(seed, preset, gate_only=gate_only), preset))
    return fields


@dataclass(frozen=True)
class _Job:
    mode: str
    field: dict[str, Any]
    preset: str
    seed: int
    expect_no_way: bool
    noise_sigma: float
    lighting_gain: float
    pitch_error_deg: float
    imu: bool


def mode_config(
    mode: str, noise_sigma: float, lighting_gain: float, pitch_error_deg: float, imu: bool
) -> NavigatorTrialConfig | LoopConfig:
    """The trial config a mode of :func:`run_field_batch` runs with (for its results too)."""
    from hpso_cpp.navigation import default_planner_config
    from hpso_cpp.walking.imu import ImuConfig

    if mode.startswith("navigator"):
        return NavigatorTrialConfig(
            noise_sigma=noise_sigma,
            lighting_gain=lighting_gain,
            pitch_error_deg=pitch_error_deg,
            imu=ImuConfig() if imu else None,
        )
    return LoopConfig(
        perception="camera",
        planner_config=default_planner_config(),
        localisation="odometry" if mode == "global-odometry" else "truth",
        noise_sigma=noise_sigma,
        lighting_gain=lighting_gain,
        pitch_error_deg=pitch_error_deg,
    )


def _run_job(job: _Job) -> FieldTrial:
    started = time.perf_counter()
    the_field = field_from_dict(job.field)
    config = mode_config(job.mode, job.noise_sigma, job.lighting_gain, job.pitch_error_deg, job.imu)
    with WalkingSession(the_field, job.preset, visuals=True) as session:
        if isinstance(config, NavigatorTrialConfig):
            result = run_navigator_trial(session, config, seed=job.seed)
            trial = result.trial
            status = result.status
            ticks = tuple(float(v) for v in result.tick_ms)
            if job.expect_no_way:
                success = status == "no_way" and trial.contact is None and trial.reason != "contact"
            else:
                success = trial.success
        else:
            trial = run_loop_trial(session, config, seed=job.seed).trial
            status, ticks, success = "", (), trial.success
    return FieldTrial(
        the_field.name,
        job.preset,
        job.seed,
        bool(success),
        trial.reason,
        status,
        trial.detail,
        time.perf_counter() - started,
        ticks,
    )


def _tally(finished: list[FieldTrial]) -> Callable[[FieldTrial], str]:
    """A progress note counting the successful trials among those finished so far."""

    def note(trial: FieldTrial) -> str:
        finished.append(trial)
        return f"{sum(t.success for t in finished)} ok"

    return note


def run_field_batch(
    fields: Sequence[tuple[Field, str]],
    modes: Sequence[str] = ("navigator",),
    *,
    expect_no_way: bool = False,
    noise_sigma: float = 8.0,
    lighting_gain: float = 0.8,
    pitch_error_deg: float = 1.0,
    imu: bool = True,
    workers: int = 0,
    progress: bool = True,
    first_seed: int = 0,
    seeds: Sequence[int] | None = None,
) -> list[ModeResult]:
    """One trial per field and mode (trial seed ``first_seed`` + field index); see the module
    notes.

    Parameters
    ----------
    fields : sequence of (Field, preset name)
    modes : sequence of str
        Of :data:`BATCH_MODES`, run one after the other.
    expect_no_way : bool
        Gate-only fields: a navigator trial succeeds by stopping with ``"no_way"``.
    noise_sigma, lighting_gain, pitch_error_deg : float
        The image's realism knobs (every mode).
    imu : bool
        The navigator reads the modelled gyro (True) or the true yaw.
    workers : int
        Processes; 0: one per core.
    progress : bool
        A progress bar per mode on stderr.
    first_seed : int
        Trial seed of the first field (the others follow in order).
    seeds : sequence of int, optional
        One trial seed per field instead (``first_seed`` is then not used).
    """
    for mode in modes:
        if mode not in BATCH_MODES:
            raise ValueError(f"mode must be one of {BATCH_MODES}, got {mode!r}")
    if not fields:
        raise ValueError("fields must name at least one field")
    if seeds is None:
        seeds = [first_seed + index for index in range(len(fields))]
    if len(seeds) != len(fields):
        raise ValueError("seeds must hold one seed per field")
    count = (os.cpu_count() or 1) if workers == 0 else int(workers)
    if count < 1:
        raise ValueError("workers must be at least 0")
    results: list[ModeResult] = []
    for mode in modes:
        jobs = [
            _Job(
                mode,
                the_field.to_dict(),
                preset,
                int(seeds[index]),
                expect_no_way,
                float(noise_sigma),
                float(lighting_gain),
                float(pitch_error_deg),
                bool(imu),
            )
            for index, (the_field, preset) in enumerate(fields)
        ]
        started = time.perf_counter()
        trials = execute(
            _run_job,
            jobs,
            None,
            worker_count(count, len(jobs)),
            progress,
            f"{mode} ",
            on_done=_tally([]),
        )
        done = sorted(trials, key=lambda t: t.seed)
        results.append(
            ModeResult(
                mode, tuple(done), time.perf_counter() - started, max(1, min(count, len(jobs)))
            )
        )
    return results
