"""How soon Ctrl-C stops each long call of the core: SIGINT is sent to this process at a
random moment into the call, and the time from the signal to the KeyboardInterrupt is
measured, several times per call; medians and maxima are printed with the machine's load.

    .venv/bin/python tools/bench_interrupt.py [--repeats 7] [--seed 1]

What the interruption points cost is measured on hpso_bench (``--poll`` runs it under a
scope whose poll never stops), by instruction counts under callgrind; BENCHMARKS.md has both.
"""

from __future__ import annotations

import argparse
import os
import random
import statistics
import subprocess
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

import hpso_cpp as h
from hpso_cpp import _core, _runner


def latency(call: Callable[[], Any], delay: float) -> float:
    """Seconds from SIGINT (sent `delay` s into `call` by another process, as a terminal's
    Ctrl-C would be) to the KeyboardInterrupt in this one."""
    sender = subprocess.Popen(
        [
            sys.executable, "-c",
            "import os, sys, time; time.sleep(float(sys.argv[1])); t = time.perf_counter(); "
            "os.kill(int(sys.argv[2]), 2); print(t)",
            str(delay), str(os.getpid()),
        ],
        stdout=subprocess.PIPE, text=True,
    )  # fmt: skip
    returned = False
    try:
        call()
        returned = True
        time.sleep(60.0)  # the signal lands here
        raise RuntimeError("no KeyboardInterrupt")
    except KeyboardInterrupt:
        stopped = time.perf_counter()  # CLOCK_MONOTONIC: the same clock in both processes
    out, _ = sender.communicate()
    if returned:
        raise RuntimeError("the call ended before the signal")
    sent = float(out)
    if stopped < sent:
        raise RuntimeError("the interrupt came before the signal")
    return stopped - sent


def _squares(count: int, size: int = 1000) -> h.Problem:
    rng = np.random.default_rng(1)
    bitmap = np.zeros((size, size), np.uint8)
    for x, y in rng.integers(5, size - 10, (count, 2)):
        bitmap[y : y + 3, x : x + 3] = 1
    return h.make_problem(
        bitmap,
        start=(0, size // 2),
        finish=((size - 1, 0), (size - 1, size - 1)),
        safety_width=4,
        edge="free",
    )


def calls() -> dict[str, Callable[[], Any]]:
    """The long calls measured, each minutes long uninterrupted."""
    context = h.PlanningContext(h.default_problem())
    long_plan = _core.PlannerConfig(iterations=30_000_000, record_history=False, max_restarts=0)
    squares = _squares(1500)
    dotted = np.zeros((1000, 1000), np.uint8)
    dotted[5::10, 5::10] = 1
    dotted_problem = h.make_problem(dotted, start=(0, 500), finish=((999, 0), (999, 999)))
    centroid = _core.PotentialFieldConfig(repulsion=_core.RepulsionForm.CENTROID, exact=True)
    big = np.zeros((3000, 3000), np.uint8)
    big[100:2900:50, 100:2900:50] = 1
    big_map = h.ObstacleMap(big)
    finish = _core.Segment((2999, 0), (2999, 2999))
    return {
        "plan, E = 3e7": lambda: h.plan(context, long_plan, seed=1),
        "plan_batch, 6 000 plans, 2 threads": lambda: h.plan_batch(
            [context] * 6000, range(6000), threads=2
        ),
        "map_shortest_path, 1 500 squares": lambda: _core.map_shortest_path(
            squares, max_outlines=0, max_outline_vertices=0
        ),
        "PlanningContext, centroid field, 10 000 obstacles": lambda: h.PlanningContext(
            dotted_problem, centroid
        ),
        "compute_potential_field, 3000 x 3000": lambda: _core.compute_potential_field(
            big_map, finish
        ),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=7, help="signals per call")
    parser.add_argument("--seed", type=int, default=1, help="seed of the signal times")
    args = parser.parse_args()
    rng = random.Random(args.seed)
    print(f"machine: {_runner.machine()}")
    for name, call in calls().items():
        # The field takes a third of a second on a quiet machine; the rest seconds or more.
        latest = 0.25 if name.startswith("compute_potential_field") else 0.4
        times = [latency(call, rng.uniform(0.05, latest)) for _ in range(args.repeats)]
        print(
            f"{name}: signal to KeyboardInterrupt median {statistics.median(times) * 1e3:.1f} ms,"
            f" max {max(times) * 1e3:.1f} ms ({args.repeats} signals)"
        )


if __name__ == "__main__":
    main()
