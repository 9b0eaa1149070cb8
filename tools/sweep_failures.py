"""Why the paper's H-PSO fails where it fails on the sweep's generated fields (BENCHMARKS.md,
"Fresh swarms off the obstacles, ordered restarts, box walls that reflect"): for each field
whose plan (seed 1) is not collision free, T of its best path, T of the same path with the map's
edge free, the distance of its nearest turning point to the map's edge against w/2 (a
turning point on the swarm's box wall), the corners of the exact optimum (segments longer
than 30 px less one) and how many of ``--seeds`` single attempts find a free path.

    .venv/bin/python tools/sweep_failures.py [--fields 1000] [--first-seed 1] [--seeds 20]
        [--literal-draws] [--random-restarts] [--workers 2]
"""

from __future__ import annotations

import argparse
import concurrent.futures
import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from hpso_cpp import _core, generator, measures
from hpso_cpp.cli import HelpFormatter
from hpso_cpp.planning import context, plan
from hpso_cpp.problems import path_fitness, problem_from_field, with_edge

RESOLUTION = 0.01


@dataclass(frozen=True)
class Failure:
    seed: int
    preset: str
    touch: float
    touch_edge_free: float
    edge_distance: float
    half_width: float
    corners: int
    single_attempts: int


def _field(task: tuple[int, str, dict[str, Any], int]) -> Failure | None:
    seed, preset, overrides, attempts = task
    field = generator.random_field(seed, preset=preset)
    problem = problem_from_field(field, RESOLUTION)
    ctx = context(problem)
    result = plan(ctx, _core.PlannerConfig(record_history=False, **overrides), "h-pso", 1)
    if result.collision_free:
        return None
    path = np.asarray(result.path)
    size = np.array([problem.map.width - 1, problem.map.height - 1], dtype=np.float64)
    inner = path[1:-1]
    edge_distance = float(np.min(np.minimum(inner, size - inner))) if len(inner) else np.inf
    optimum = np.asarray(measures.optimum(field.spec(), RESOLUTION).points)
    long_segments = int(np.sum(np.linalg.norm(np.diff(optimum, axis=0), axis=1) > 30.0))
    single = _core.PlannerConfig(record_history=False, max_restarts=0, **overrides)
    found = sum(plan(ctx, single, "h-pso", k).collision_free for k in range(1, attempts + 1))
    return Failure(
        seed=seed,
        preset=preset,
        touch=float(result.touch),
        touch_edge_free=float(path_fitness(with_edge(problem, "free"), path).touch),
        edge_distance=edge_distance,
        half_width=problem.safety_width / 2,
        corners=max(long_segments - 1, 0),
        single_attempts=int(found),
    )


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__.splitlines()[0], formatter_class=HelpFormatter
    )
    parser.add_argument("--fields", type=int, default=1000, help="generated fields")
    parser.add_argument("--first-seed", type=int, default=1, help="seed of the first field")
    parser.add_argument("--seeds", type=int, default=20, help="single attempts per failure")
    parser.add_argument(
        "--literal-draws",
        action="store_true",
        help="uniform fresh swarms and box walls that stop (the choices before the defaults)",
    )
    parser.add_argument(
        "--random-restarts",
        action="store_true",
        help="restarts drawn at random like the first swarm (free_space_restarts off)",
    )
    parser.add_argument("--workers", type=int, default=2, help="processes")
    args = parser.parse_args()
    overrides: dict[str, Any] = (
        {"start_off_obstacles": False, "ordered_restarts": False, "reflect_at_box": False}
        if args.literal_draws
        else {}
    )
    if args.random_restarts:
        overrides["free_space_restarts"] = False
    presets = ("adult", "kid")
    tasks = [
        (args.first_seed + i, presets[i % 2], overrides, args.seeds) for i in range(args.fields)
    ]
    with concurrent.futures.ProcessPoolExecutor(args.workers) as pool:
        failures = [f for f in pool.map(_field, tasks, chunksize=8) if f is not None]
    print("| field | T | T, edge free | nearest turning point to the edge, px (w/2) | "
          f"corners of L* | free single attempts of {args.seeds} |")  # fmt: skip
    print("|---|---|---|---|---|---|")
    for f in failures:
        print(
            f"| {f.preset} {f.seed} | {f.touch:.0f} | {f.touch_edge_free:.0f} | "
            f"{f.edge_distance:.1f} ({f.half_width:g}) | {f.corners} | {f.single_attempts} |"
        )
    on_wall = sum(f.edge_distance <= f.half_width + 0.5 for f in failures)
    edge_only = sum(f.touch_edge_free < f.touch for f in failures)
    attempts = sum(f.single_attempts for f in failures)
    print(
        f"\n{len(failures)} of {args.fields} fields failed; {edge_only} touch less with the "
        f"edge free; {on_wall} have a turning point within 0.5 px of the box wall (w/2 from "
        f"the edge); at most {max((f.corners for f in failures), default=0)} corners in L*; "
        f"single attempts on them: {attempts} of {args.seeds * len(failures)} free; "
        f"load {os.getloadavg()[0]:.2f}"
    )


if __name__ == "__main__":
    main()
