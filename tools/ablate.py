"""Ablations behind hpso_cpp's own choices: fuzzy breakpoints and the repulsion form.

The paper's membership figures carry no numbers, and eq. 1 measures repulsion from an
obstacle's centre although its prose and figures suggest the boundary, so both are choices.
This script measures how often one attempt of each variant (the paper's budget, no
restarts) ends with a collision-free path, on the built-in default field and on generated
fields of thin walls, and prints a Markdown table.

    .venv/bin/python tools/ablate.py [--seeds 60] [--fields 12] [--threads 2]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from hpso_cpp.cli import HelpFormatter
from hpso_cpp.experiments import ablation


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__.splitlines()[0], formatter_class=HelpFormatter
    )
    parser.add_argument("--seeds", type=int, default=60, help="plans per field and variant")
    parser.add_argument("--fields", type=int, default=12, help="generated fields")
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()

    contexts = ablation.contexts(args.fields)
    seeds = list(range(args.seeds))
    print(
        f"{args.seeds} seeds per field; default field + {args.fields} generated fields; "
        "one attempt (max_restarts = 0), M = 10, N = 8, E = 300\n"
    )
    print("| variant | success, default field | success, generated (mean) | median ms |")
    print("| --- | --- | --- | --- |")
    started = time.perf_counter()
    for variant in ablation.variants():
        rates, times = ablation.success_rates(variant, contexts, seeds, args.threads)
        print(
            f"| {variant.label} | {100 * rates[0]:.1f} % | {100 * np.mean(rates[1:]):.1f} % "
            f"| {np.median(times):.2f} |"
        )
    print(f"\n({time.perf_counter() - started:.0f} s)")


if __name__ == "__main__":
    main()
