"""The kinematic and the physics validator on the same plans: one table row per field.

For the default field and generated rule fields (:func:`hpso_cpp.generator.random_field`)
the headline planner (H-PSO, planner seed 0) plans once; the same path is then walked by the
kinematic validator (:func:`hpso_cpp.walking.batch.run_batch`, one process) and under
physics (:func:`.field_trial.run_physics_trial`) with the same trial seeds. Run as::

    python -m hpso_cpp.walking.dynamic.compare --fields 3 --trials 2
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np

from hpso_cpp.fields import Field, default_field
from hpso_cpp.generator import random_field
from hpso_cpp.planning import plan
from hpso_cpp.problems import problem_from_field
from hpso_cpp.walking.batch import run_batch
from hpso_cpp.walking.dynamic.field_trial import run_physics_trial
from hpso_cpp.walking.trial import paths_to_field

__all__ = ["compare_field", "main"]


def compare_field(field: Field, trials: int, preset: str, resolution: float = 0.01) -> str:
    """Plan ``field`` once and return one Markdown table row comparing the two validators."""
    result = plan(problem_from_field(field, resolution), None, "h-pso", 0)
    path_m = paths_to_field(np.asarray(result.path), resolution)
    kin = run_batch(field, path_m, trials, preset=preset, workers=1, progress=False)
    kin_summary = kin.summary()
    kin_time = kin_summary["time_to_finish_s"]
    started = time.perf_counter()
    runs = [run_physics_trial(field, path_m, preset, seed) for seed in range(trials)]
    wall = time.perf_counter() - started
    reasons: dict[str, int] = {}
    for r in runs:
        key = r.reason if r.reason != "contact" else f"contact ({r.detail})"
        reasons[key] = reasons.get(key, 0) + 1
    finished = [r.sim_time for r in runs if r.success]
    sim = sum(r.sim_time for r in runs)
    return (
        f"| {field.name} | {kin_summary['successes']}/{trials} | "
        f"{kin_time['median'] if kin_time else math.nan:.1f} | "
        f"{sum(r.success for r in runs)}/{trials} | "
        f"{np.median(finished) if finished else math.nan:.1f} | "
        f"{np.median([r.cross_track_median for r in runs]) * 100:.1f} | "
        f"{'; '.join(f'{k} {v}' for k, v in sorted(reasons.items()))} | {sim / wall:.2f} |"
    )


def main(argv: list[str] | None = None) -> int:
    """Print the comparison table (the script entry point)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fields", type=int, default=3, help="generated fields (seeds 0..)")
    parser.add_argument("--trials", type=int, default=2, help="trials per field and validator")
    parser.add_argument("--preset", default="adult", choices=("adult", "kid"))
    parser.add_argument("--no-default", action="store_true", help="skip the default field")
    args = parser.parse_args(argv)
    print(
        "| field | kinematic finished | kinematic median time s | physics finished | "
        "physics median time s | physics cross-track median cm | physics end reasons | "
        "physics real-time factor |"
    )
    print("|---|---|---|---|---|---|---|---|")
    fields = [] if args.no_default else [default_field()]
    fields += [random_field(seed, args.preset) for seed in range(args.fields)]
    for field in fields:
        print(compare_field(field, args.trials, args.preset), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
