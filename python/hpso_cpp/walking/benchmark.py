"""The walking validator's benchmark (``tools/bench_walking.py``), as the Markdown of
BENCHMARKS.md: trials per second in one process and with a process pool on the built-in
field with one H-PSO plan, the share of ticks that needed a PyBullet contact query (the rest
are settled by the exact polygon distance of the broad phase), and how long the same humanoid
stands when simulated physically without a controller (the reason the validator is
kinematic)."""

from __future__ import annotations

import time
from collections.abc import Iterator

import numpy as np

from hpso_cpp._runner import machine
from hpso_cpp.fields import default_field
from hpso_cpp.planning import plan
from hpso_cpp.problems import problem_from_field
from hpso_cpp.walking import BODY_HEIGHTS, paths_to_field, run_batch
from hpso_cpp.walking.world import physical_standing_time


def report_lines(trials: int, workers: int, localisation: str, plan_seed: int) -> Iterator[str]:
    """The report's lines: ``trials`` walks of the plan of ``plan_seed`` with one worker and
    with ``workers``, then the physically simulated standing time of each preset's body."""
    field = default_field()
    result = plan(problem_from_field(field, 0.01), None, "h-pso", plan_seed)
    path = paths_to_field(np.asarray(result.path), 0.01)

    rows = []
    for pool in sorted({1, workers}):
        started = time.perf_counter()
        cpu_started = time.process_time()
        batch = run_batch(
            field, path, trials, workers=pool, localisation=localisation, progress=False,
        )  # fmt: skip
        wall = time.perf_counter() - started
        cpu = time.process_time() - cpu_started  # this process only: meaningful for 1 worker
        ticks = sum(t.ticks for t in batch.trials)
        queried = sum(t.ticks_queried for t in batch.trials)
        simulated = sum(t.time for t in batch.trials)
        rows.append(
            (
                pool,
                wall,
                trials / wall,
                wall * pool / trials * 100,
                cpu / trials * 100 if pool == 1 else None,
                batch.success_rate,
                ticks / len(batch.trials),
                queried / max(ticks, 1),
                simulated / wall,
            )
        )
    yield f"Machine: {machine()}"
    yield (
        f"Built-in field, H-PSO plan seed {plan_seed} ({result.length / 100:.2f} m), "
        f"{trials} trials, adult humanoid {BODY_HEIGHTS['adult']} m, "
        f"{localisation} localisation, 30 Hz contact checks, 10 Hz clearance samples."
    )
    yield ""
    yield (
        "| workers | wall (s) | trials/s | wall s per 100 trials per core | CPU s per 100 "
        "trials | success | ticks/trial | ticks queried in PyBullet | simulated s per wall s |"
    )
    yield "|---|---|---|---|---|---|---|---|---|"
    for pool, wall, rate, per_core, cpu_s, success, ticks_per_trial, share, speed in rows:
        cpu_text = "-" if cpu_s is None else f"{cpu_s:.2f}"
        yield (
            f"| {pool} | {wall:.2f} | {rate:.1f} | {per_core:.2f} | {cpu_text} | "
            f"{success:.0%} | {ticks_per_trial:.0f} | {share:.0%} | {speed:.0f} |"
        )
    yield ""
    for preset, height in BODY_HEIGHTS.items():
        standing = physical_standing_time(field, height)
        yield (
            f"Physically simulated {preset} body ({height} m), gravity, no controller: pelvis "
            f"below half its height after {standing:.2f} s."
        )
