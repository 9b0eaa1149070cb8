"""OMPL's sampling-based planners against H-PSO on the same fields, judged by our check and L*.

Every map is the built-in default field or a generated FIRA field (``random_field(seed,
preset)``, adult and kid), rasterised at 1 cm per pixel; L* is the exact shortest path with
clearance w / 2 on its polygons (``field_shortest_path``, margin 0). Each OMPL planner
(:data:`hpso_cpp.experiments.peers.PLANNERS`) runs at every time budget with every seed;
H-PSO runs with the paper's budget (``PlannerConfig()``) and the same seeds, and so do the
variants of :func:`hpso_cpp.experiments.peers_bench.hpso_variants`. A run succeeds when the
planner returned a path that ends on the finish line and that our fitness check finds
collision free (for OMPL also: OMPL calls it an exact solution).

Printed (Markdown): success, median and maximum length / L* over the successful runs, the
median wall time of a call, and for OMPL the median validity checks per second; then the
time-to-quality: when the best cost first came within 10 %, 5 %, 2 %, 0.5 % of L* (from the
runs at the largest budget; H-PSO's estimated from its per-iteration best fitness, assuming
equally long iterations). Runs one plan at a time; the machine's load is printed with the
results because OMPL's time budgets make its results depend on it.

    python tools/bench_peers.py --quick                      # default + 2 fields, 2 seeds
    python tools/bench_peers.py --fields 5 --seeds 5 --out out/peers
"""

from __future__ import annotations

import argparse
import logging
import sys
from collections.abc import Sequence
from pathlib import Path

from hpso_cpp.cli import HelpFormatter
from hpso_cpp.experiments import peers, peers_bench


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__.splitlines()[0], formatter_class=HelpFormatter
    )
    parser.add_argument("--fields", type=int, default=5, help="generated fields per preset")
    parser.add_argument("--presets", nargs="+", default=["adult", "kid"])
    parser.add_argument("--first-seed", type=int, default=1, help="seed of the first field")
    parser.add_argument("--seeds", type=int, default=5, help="runs per planner, budget, map")
    parser.add_argument("--first-run-seed", type=int, default=0)
    parser.add_argument(
        "--budgets", type=float, nargs="+", default=list(peers_bench.DEFAULT_BUDGETS)
    )
    parser.add_argument("--planners", nargs="*", default=list(peers.PLANNERS))
    parser.add_argument(
        "--hpso-set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="PlannerConfig override for the H-PSO rows (repeatable), e.g. iterations=60",
    )
    parser.add_argument("--quick", action="store_true", help="2 fields per preset, 2 seeds")
    parser.add_argument("--paths", action="store_true", help="keep OMPL's paths in the JSON")
    parser.add_argument("--out", type=Path, help="folder for peers.json, peers_runs.csv, .md")
    args = parser.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s")  # a line per map
    if args.quick:
        args.fields, args.seeds = min(args.fields, 2), min(args.seeds, 2)
    for planner in args.planners:
        if planner not in peers.PLANNERS:
            parser.error(f"unknown planner {planner!r}; known: {', '.join(peers.PLANNERS)}")
    if args.fields < 0 or args.seeds < 1 or any(not b > 0 for b in args.budgets):
        parser.error("--fields must be >= 0, --seeds >= 1 and every budget > 0")
    peers.import_ompl()  # fail early with the install hint
    seeds = list(range(args.first_run_seed, args.first_run_seed + args.seeds))
    report = peers_bench.run(
        args.fields,
        args.presets,
        args.first_seed,
        seeds,
        args.budgets,
        args.planners,
        args.hpso_set,
        args.paths,
    )
    print(peers_bench.markdown(report))
    if args.out is not None:
        peers_bench.write_outputs(report, args.out)
        print(f"\nwritten: {args.out}/peers.json, peers_runs.csv, peers.md", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
