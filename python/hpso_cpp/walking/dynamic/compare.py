"""The kinematic and the physics validator on the same plans: one table row per field.

For the default field and generated rule fields (:func:`hpso_cpp.generator.random_field`)
one planner (planner seed 0) plans once: the headline planner of BENCHMARKS.md (H-PSO around
the corridor, refined; :func:`hpso_cpp.navigation.default_planner_config`) or, with
``--planner paper``, the paper's H-PSO at its defaults. The same path is then walked by the
kinematic validator (:func:`hpso_cpp.walking.batch.run_batch`, one process) and under
physics (:func:`.field_trial.run_physics_trial`) with the same trial seeds. Run as::

    python -m hpso_cpp.walking.dynamic.compare --fields 3 --trials 2 [--planner paper]
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import dataclass

import numpy as np

from hpso_cpp.fields import Field, default_field
from hpso_cpp.generator import random_field
from hpso_cpp.navigation import default_planner_config
from hpso_cpp.planning import plan
from hpso_cpp.problems import problem_from_field
from hpso_cpp.walking.batch import run_batch
from hpso_cpp.walking.dynamic.field_trial import PhysicsTrialResult, run_physics_trial
from hpso_cpp.walking.trial import paths_to_field

__all__ = ["PLANNERS", "FieldComparison", "compare_field", "main"]

#: The planners a comparison can walk: the headline planner or the paper's H-PSO defaults.
PLANNERS = ("headline", "paper")


@dataclass(frozen=True)
class FieldComparison:
    """Both validators on one field's plan.

    Attributes
    ----------
    field : str
        Field name.
    kinematic_successes, physics_successes, trials : int
        Finished trials of each validator and trials per validator.
    row : str
        The Markdown table row.
    physics : list of PhysicsTrialResult
        The physics trials.
    """

    field: str
    kinematic_successes: int
    physics_successes: int
    trials: int
    row: str
    physics: list[PhysicsTrialResult]


def _clearance_cm(values: list[float | None]) -> str:
    """Median clearance in cm of the trials that measured one, ``-`` when none did."""
    known = [v for v in values if v is not None]
    return f"{np.median(known) * 100:.1f}" if known else "-"


def compare_field(
    field: Field,
    trials: int,
    preset: str,
    resolution: float = 0.01,
    planner: str = "headline",
) -> FieldComparison:
    """Plan ``field`` once with ``planner`` (one of :data:`PLANNERS`) and walk the plan with
    both validators (trial seeds ``0 .. trials - 1``); the comparison holds one Markdown
    table row."""
    if planner not in PLANNERS:
        raise ValueError(f"planner must be one of {', '.join(PLANNERS)}, got {planner!r}")
    config = default_planner_config() if planner == "headline" else None
    result = plan(problem_from_field(field, resolution), config, "h-pso", 0)
    path_m = paths_to_field(np.asarray(result.path), resolution)
    kin = run_batch(field, path_m, trials, preset=preset, workers=1, progress=False)
    kin_summary = kin.summary()
    kin_time = kin_summary["time_to_finish_s"]
    started = time.perf_counter()
    runs = [run_physics_trial(field, path_m, preset, seed) for seed in range(trials)]
    wall = time.perf_counter() - started
    reasons: dict[str, int] = {}
    for r in runs:
        key = r.reason if r.reason == "finished" else f"{r.reason} ({r.detail})"
        reasons[key] = reasons.get(key, 0) + 1
    finished = [r.sim_time for r in runs if r.success]
    sim = sum(r.sim_time for r in runs)
    row = (
        f"| {field.name} | {kin_summary['successes']}/{trials} | "
        f"{_clearance_cm([t.min_clearance for t in kin.trials])} | "
        f"{kin_time['median'] if kin_time else math.nan:.1f} | "
        f"{sum(r.success for r in runs)}/{trials} | "
        f"{_clearance_cm([r.min_clearance for r in runs])} | "
        f"{np.median(finished) if finished else math.nan:.1f} | "
        f"{np.median([r.cross_track_median for r in runs]) * 100:.1f} | "
        f"{'; '.join(f'{k} {v}' for k, v in sorted(reasons.items()))} | {sim / wall:.2f} |"
    )
    return FieldComparison(
        field.name, int(kin_summary["successes"]), sum(r.success for r in runs), trials, row, runs
    )


def main(argv: list[str] | None = None) -> int:
    """Print the comparison table (the script entry point)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fields", type=int, default=3, help="generated fields")
    parser.add_argument(
        "--first-field", type=int, default=0, help="generator seed of the first generated field"
    )
    parser.add_argument("--trials", type=int, default=2, help="trials per field and validator")
    parser.add_argument("--preset", default="adult", choices=("adult", "kid"))
    parser.add_argument("--no-default", action="store_true", help="skip the default field")
    parser.add_argument(
        "--planner",
        default="headline",
        choices=PLANNERS,
        help="the headline planner (around the corridor, refined) or the paper's H-PSO",
    )
    args = parser.parse_args(argv)
    print(
        "| field | kinematic finished | kinematic clearance median cm | kinematic median "
        "time s | physics finished | physics clearance median cm | physics median time s | "
        "physics cross-track median cm | physics end reasons | physics real-time factor |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|")
    fields = [] if args.no_default else [default_field()]
    fields += [
        random_field(seed, args.preset)
        for seed in range(args.first_field, args.first_field + args.fields)
    ]
    rows = []
    for field in fields:
        rows.append(compare_field(field, args.trials, args.preset, planner=args.planner))
        print(rows[-1].row, flush=True)
    physics = [r for row in rows for r in row.physics]
    total = sum(row.trials for row in rows)
    print(
        f"kinematic {sum(row.kinematic_successes for row in rows)}/{total} finished; physics "
        f"{sum(row.physics_successes for row in rows)}/{total} finished; physics cross-track "
        f"median {np.median([r.cross_track_median for r in physics]) * 100:.1f} cm; physics "
        f"real-time factor median {np.median([r.real_time_factor for r in physics]):.2f}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
