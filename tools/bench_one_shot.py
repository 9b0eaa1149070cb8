"""One plan from a fresh bitmap on the default field, timed step by step.

Each repetition analyses the bitmap (ObstacleMap), makes the problem, builds a lazy
context (the fitness evaluator), computes the potential field on first read, and plans
with the headline planner and with the paper's H-PSO (seed 1), each twice: with
``PlannerConfig``'s defaults (no per-iteration history, as ``hpso_bench plan`` runs them)
and with the history, which scores every path exactly (the same plans). Prints the median
of each step in ms; "binding" is the plan call's time beyond the plan's own ``wall_ms`` (the
Python checks, the conversions and the result's copy).

    .venv/bin/python tools/bench_one_shot.py [--runs 60]

To time another build of the package in the same session, put its directory first on
PYTHONPATH and pass ``--no-editable``. The freed buffers are kept for reuse
(``hpso_cpp.keep_freed_memory_for_reuse``, as a robot's loop would call it) unless
``--default-allocator`` is given.
"""

from __future__ import annotations

import argparse
import statistics
import time
from typing import TYPE_CHECKING

from _build_choice import add_no_editable_option, apply_no_editable_option

if TYPE_CHECKING:
    from hpso_cpp import PlannerConfig


def with_history(config: PlannerConfig) -> PlannerConfig:
    """``config`` with its per-iteration history on (the plan does not change)."""
    config.record_history = True
    return config


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=60, help="repetitions per planner")
    add_no_editable_option(parser)
    parser.add_argument(
        "--default-allocator",
        action="store_true",
        help="leave glibc's allocator settings (freed buffers go back to the system)",
    )
    args = parser.parse_args()
    apply_no_editable_option(args)

    import hpso_cpp as h
    from hpso_cpp import fields, planning
    from hpso_cpp.navigation import default_planner_config

    if not args.default_allocator and hasattr(h, "keep_freed_memory_for_reuse"):
        h.keep_freed_memory_for_reuse()

    bitmap, _ = fields.default_field().rasterise(0.01)
    reference = h.default_problem()
    planners = {
        "headline": default_planner_config(),
        "headline, history": with_history(default_planner_config()),
        "paper": h.PlannerConfig(),
        "paper, history": h.PlannerConfig(record_history=True),
    }
    steps = ("map", "problem", "context", "field", "plan", "wall_ms", "total")
    times: dict[str, dict[str, list[float]]] = {
        name: {step: [] for step in steps} for name in planners
    }
    for _ in range(args.runs):
        for name, config in planners.items():
            t0 = time.perf_counter()
            obstacle_map = h.ObstacleMap(bitmap, 0.01)
            t1 = time.perf_counter()
            problem = h.make_problem(
                obstacle_map,
                start=reference.start,
                finish=reference.finish,
                safety_width=reference.safety_width,
            )
            t2 = time.perf_counter()
            context = planning.context(problem, lazy_field=True)
            t3 = time.perf_counter()
            _ = context.field
            t4 = time.perf_counter()
            result = h.plan(context, config, "h-pso", 1)
            t5 = time.perf_counter()
            row = times[name]
            for step, seconds in zip(steps, (t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4)):
                row[step].append(1e3 * seconds)
            row["wall_ms"].append(result.wall_ms)
            row["total"].append(1e3 * (t5 - t0))
    print(f"package: {h.__file__}")
    print("| planner | " + " | ".join(steps) + " | binding |")
    print("| --- " * (len(steps) + 2) + "|")
    for name, row in times.items():
        medians = {step: statistics.median(values) for step, values in row.items()}
        binding = medians["plan"] - medians["wall_ms"]
        cells = " | ".join(f"{medians[step]:.2f}" for step in steps)
        print(f"| {name} | {cells} | {binding:.2f} |")


if __name__ == "__main__":
    main()
