"""Runs hpso_bench's plan benchmark for every method and prints the Markdown tables of
BENCHMARKS.md (C++ only, no Python in the timed loop).

    .venv/bin/python tools/bench_plans.py [--bench build/dev/hpso_bench] [--runs 200]
"""

from __future__ import annotations

import argparse
import json
import subprocess
from pathlib import Path
from typing import Any

from hpso_cpp.cli import HelpFormatter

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
    out = subprocess.run(
        [str(binary), command, *args, "--json"], check=True, capture_output=True, text=True
    ).stdout
    return dict(json.loads(out))


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__.splitlines()[0], formatter_class=HelpFormatter
    )
    parser.add_argument("--bench", type=Path, default=Path("build/dev/hpso_bench"))
    parser.add_argument("--runs", type=int, default=200)
    args = parser.parse_args()
    runs = str(args.runs)

    optimum = bench(args.bench, "--repeats", "101", command="optimal")
    best = optimum["length_px"]
    print(
        f"Default field, {runs} seeds per row, up to 3 restarts, no per-iteration history; "
        f"L* = {best:.1f} px (exact optimum, {optimum['ms']['median']:.2f} ms):\n"
    )
    print(
        "| method | ms per plan, median | p90 | max | first free path, median ms "
        "| success | first attempt | final fitness, mean | median length / L* "
        "| paper: success, ms per plan |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    machine = ""
    for method in METHODS:
        r = bench(args.bench, "--method", method, "--runs", runs)
        machine = r["machine"]
        t, ff = r["ms_per_plan"], r["first_free_ms"]
        paper_success, paper_seconds = PAPER[method]
        print(
            f"| {method} | {t['median']:.2f} | {t['p90']:.2f} | {t['max']:.1f} "
            f"| {ff['median']:.2f} | {100 * r['success_rate']:.1f} % "
            f"| {100 * r['first_attempt_success_rate']:.1f} % | {r['fitness']['mean']:.2f} "
            f"| {r['free_length_px']['median'] / best:.3f} "
            f"| {paper_success} %, {paper_seconds * 10:.0f} |"
        )

    print("\nH-PSO variants, same field and seeds:\n")
    print("| variant | ms per plan, median | p90 | throughput ms per plan | success |")
    print("| --- | --- | --- | --- | --- |")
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
        r = bench(args.bench, *options)
        t = r["ms_per_plan"]
        print(
            f"| {label} | {t['median']:.2f} | {t['p90']:.2f} "
            f"| {r['throughput_ms_per_plan']:.2f} | {100 * r['success_rate']:.1f} % |"
        )
    print("\nWhere an H-PSO plan spends its time: one attempt stopped after E iterations:\n")
    print("| E | ms per plan, median | collision free |")
    print("| --- | --- | --- |")
    for iterations in (0, 1, 5, 10, 20, 50, 100, 300):
        options = ("--method", "h-pso", "--runs", runs, "--restarts", "0")
        r = bench(args.bench, *options, "--iterations", str(iterations))
        print(
            f"| {iterations} | {r['ms_per_plan']['median']:.3f} | {100 * r['success_rate']:.1f} % |"
        )
    print(f"\nmachine: {machine}")


if __name__ == "__main__":
    main()
