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

from hpso_cpp.cli import HelpFormatter
from hpso_cpp.walking.benchmark import report_lines


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__.splitlines()[0], formatter_class=HelpFormatter
    )
    parser.add_argument("--trials", type=int, default=100)
    parser.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    parser.add_argument("--localisation", default="truth", choices=("truth", "odometry"))
    parser.add_argument("--plan-seed", type=int, default=1)
    args = parser.parse_args()
    for line in report_lines(args.trials, args.workers, args.localisation, args.plan_seed):
        print(line)


if __name__ == "__main__":
    main()
