"""The soak benchmark: many plans, planning contexts and walking trials in one process, the
resident set size sampled after each round; prints a Markdown table for BENCHMARKS.md.

Takes minutes (not part of the test run). Usage::

    nice -n 10 python tools/soak.py [--plans 100000] [--contexts 1000] [--trials 100]
"""

from __future__ import annotations

import argparse

from hpso_cpp.cli import HelpFormatter
from hpso_cpp.experiments.soak import report_lines


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__.splitlines()[0], formatter_class=HelpFormatter
    )
    parser.add_argument("--plans", type=int, default=100_000, help="plans (batches of 1 000)")
    parser.add_argument("--contexts", type=int, default=1000, help="contexts (rounds of 20)")
    parser.add_argument("--trials", type=int, default=100, help="walking trials (rounds of 5)")
    args = parser.parse_args()
    for line in report_lines(args.plans, args.contexts, args.trials):
        print(line, flush=True)


if __name__ == "__main__":
    main()
