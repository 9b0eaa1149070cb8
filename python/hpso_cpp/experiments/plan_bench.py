"""hpso_bench's plan benchmark for every method, as the Markdown tables of BENCHMARKS.md
(``tools/bench_plans.py``; C++ only, no Python in the timed loop)."""

from __future__ import annotations

import json
import subprocess
from collections.abc import Iterator
from pathlib import Path
from typing import Any

METHODS = ("h-pso", "pso-pfn", "pso-native", "h-gsa", "gsa-pfn", "gsa-native", "ga-native")
#: The paper's Table 5: success rate (%) and run time of 100 runs (s) on its own map.
PAPER = {
    "h-pso": (100, 21.701),
    "pso-pfn": (100, 21.762),
    "pso-native": (89, 20.231),
    "h-gsa": (66, 32.706),
    "gsa-pfn": (54, 31.930),
    "gsa-native": (34, 30.231),
    "ga-native": (100, 26.567),
}


def bench(binary: Path, *args: str, command: str = "plan") -> dict[str, Any]:
    """The JSON record of one ``hpso_bench`` run of ``command`` with these arguments."""
    out = subprocess.run(
        [str(binary), command, *args, "--json"], check=True, capture_output=True, text=True
    ).stdout
    return dict(json.loads(out))


def report_lines(binary: Path, runs: str) -> Iterator[str]:
    """The tables' lines, each as soon as its benchmark has run: every method with ``runs``
    seeds beside the paper's Table 5, the H-PSO variants and the cost of E iterations."""
    optimum = bench(binary, "--repeats", "101", command="optimal")
    best = optimum["length_px"]
    yield (
        f"Default field, {runs} seeds per row, up to 3 restarts, no per-iteration history; "
        f"L* = {best:.1f} px (exact optimum, {optimum['ms']['median']:.2f} ms):\n"
    )
    yield (
        "| method | ms per plan, median | p90 | max | first free path, median ms "
        "| success | first attempt | final fitness, mean | median length / L* "
        "| paper: success, ms per plan |"
    )
    yield "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"
    machine = ""
    for method in METHODS:
        r = bench(binary, "--method", method, "--runs", runs)
        machine = r["machine"]
        t, ff = r["ms_per_plan"], r["first_free_ms"]
        paper_success, paper_seconds = PAPER[method]
        yield (
            f"| {method} | {t['median']:.2f} | {t['p90']:.2f} | {t['max']:.1f} "
            f"| {ff['median']:.2f} | {100 * r['success_rate']:.1f} % "
            f"| {100 * r['first_attempt_success_rate']:.1f} % | {r['fitness']['mean']:.2f} "
            f"| {r['free_length_px']['median'] / best:.3f} "
            f"| {paper_success} %, {paper_seconds * 10:.0f} |"
        )

    yield "\nH-PSO variants, same field and seeds:\n"
    yield "| variant | ms per plan, median | p90 | throughput ms per plan | success |"
    yield "| --- | --- | --- | --- | --- |"
    cases = [
        ("one attempt (no restarts)", ("--restarts", "0")),
        ("with per-iteration history", ("--history",)),
        ("time budget 1 ms (anytime)", ("--time-budget-ms", "1")),
        ("time budget 2 ms (anytime)", ("--time-budget-ms", "2")),
        ("plan_batch, 2 threads", ("--threads", "2")),
        ("20 generated fields x 10 seeds", ("--generated", "20", "--runs", "10")),
    ]
    for label, extra in cases:
        options = ("--method", "h-pso", "--runs", runs, *extra)
        r = bench(binary, *options)
        t = r["ms_per_plan"]
        yield (
            f"| {label} | {t['median']:.2f} | {t['p90']:.2f} "
            f"| {r['throughput_ms_per_plan']:.2f} | {100 * r['success_rate']:.1f} % |"
        )
    yield "\nWhere an H-PSO plan spends its time: one attempt stopped after E iterations:\n"
    yield "| E | ms per plan, median | collision free |"
    yield "| --- | --- | --- |"
    for iterations in (0, 1, 5, 10, 20, 50, 100, 300):
        options = ("--method", "h-pso", "--runs", runs, "--restarts", "0")
        r = bench(binary, *options, "--iterations", str(iterations))
        yield (
            f"| {iterations} | {r['ms_per_plan']['median']:.3f} | {100 * r['success_rate']:.1f} % |"
        )
    yield f"\nmachine: {machine}"
