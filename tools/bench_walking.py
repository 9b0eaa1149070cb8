"""Benchmark the kinematic walking validator; prints a Markdown table for BENCHMARKS.md.

Measures, on the built-in field with an H-PSO plan (fixed seeds):

* walking trials per second in one process (one core) and with a process pool;
* the share of ticks that needed a PyBullet contact query (the rest are settled by the
  exact polygon distance of the broad phase);
* how long the same humanoid stands when it is simulated physically without a controller
  (the reason the validator is kinematic).

Usage::

    python tools/bench_walking.py [--trials 100] [--workers 2] [--localisation truth]
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from hpso_cpp._runner import machine
from hpso_cpp.cli import HelpFormatter
from hpso_cpp.fields import default_field
from hpso_cpp.planning import plan
from hpso_cpp.problems import problem_from_field
from hpso_cpp.walking import BODY_HEIGHTS, paths_to_field, run_batch
from hpso_cpp.walking.world import physical_standing_time


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__.splitlines()[0], formatter_class=HelpFormatter
    )
    parser.add_argument("--trials", type=int, default=100)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--localisation", default="truth", choices=("truth", "odometry"))
    parser.add_argument("--plan-seed", type=int, default=1)
    args = parser.parse_args()

    field = default_field()
    result = plan(problem_from_field(field, 0.01), None, "h-pso", args.plan_seed)
    path = paths_to_field(np.asarray(result.path), 0.01)

    rows = []
    for workers in sorted({1, args.workers}):
        started = time.perf_counter()
        cpu_started = time.process_time()
        batch = run_batch(
            field, path, args.trials, workers=workers, localisation=args.localisation,
            progress=False,
        )  # fmt: skip
        wall = time.perf_counter() - started
        cpu = time.process_time() - cpu_started  # this process only: meaningful for 1 worker
        ticks = sum(t.ticks for t in batch.trials)
        queried = sum(t.ticks_queried for t in batch.trials)
        simulated = sum(t.time for t in batch.trials)
        rows.append(
            (
                workers,
                wall,
                args.trials / wall,
                wall * workers / args.trials * 100,
                cpu / args.trials * 100 if workers == 1 else None,
                batch.success_rate,
                ticks / len(batch.trials),
                queried / max(ticks, 1),
                simulated / wall,
            )
        )
    print(f"Machine: {machine()}")
    print(
        f"Built-in field, H-PSO plan seed {args.plan_seed} ({result.length / 100:.2f} m), "
        f"{args.trials} trials, adult humanoid {BODY_HEIGHTS['adult']} m, "
        f"{args.localisation} localisation, 30 Hz contact checks, 10 Hz clearance samples."
    )
    print()
    print(
        "| workers | wall (s) | trials/s | wall s per 100 trials per core | CPU s per 100 "
        "trials | success | ticks/trial | ticks queried in PyBullet | simulated s per wall s |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for workers, wall, rate, per_core, cpu, success, ticks, share, speed in rows:
        cpu_text = "-" if cpu is None else f"{cpu:.2f}"
        print(
            f"| {workers} | {wall:.2f} | {rate:.1f} | {per_core:.2f} | {cpu_text} | "
            f"{success:.0%} | {ticks:.0f} | {share:.0%} | {speed:.0f} |"
        )
    print()
    for preset, height in BODY_HEIGHTS.items():
        standing = physical_standing_time(field, height)
        print(
            f"Physically simulated {preset} body ({height} m), gravity, no controller: pelvis "
            f"below half its height after {standing:.2f} s."
        )


if __name__ == "__main__":
    main()
