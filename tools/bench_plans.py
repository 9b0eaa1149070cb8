"""Runs hpso_bench's plan benchmark for every method and prints the Markdown tables of
BENCHMARKS.md (C++ only, no Python in the timed loop).

    .venv/bin/python tools/bench_plans.py [--bench build/dev/hpso_bench] [--runs 200]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from hpso_cpp.cli import HelpFormatter
from hpso_cpp.experiments import plan_bench


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__.splitlines()[0], formatter_class=HelpFormatter
    )
    parser.add_argument("--bench", type=Path, default=Path("build/dev/hpso_bench"))
    parser.add_argument("--runs", type=int, default=200)
    args = parser.parse_args()
    for line in plan_bench.report_lines(args.bench, str(args.runs)):
        print(line)


if __name__ == "__main__":
    main()
