"""Plans on many generated FIRA rule fields with H-PSO as in the paper, with the refinement
stage and with the corridor search, and prints success and length / L* per variant (the sweep
of BENCHMARKS.md).

    .venv/bin/python tools/sweep_fields.py [--fields 1000] [--plans 1] [--workers 0]
        [--literal-draws] [--random-restarts] [--out DIR]
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

from hpso_cpp.cli import HelpFormatter
from hpso_cpp.experiments import sweep


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__.splitlines()[0], formatter_class=HelpFormatter
    )
    parser.add_argument("--fields", type=int, default=1000, help="generated fields")
    parser.add_argument("--plans", type=int, default=1, help="plans per variant and field")
    parser.add_argument("--first-seed", type=int, default=1, help="seed of the first field")
    parser.add_argument("--presets", default="adult,kid", help="presets, alternating")
    parser.add_argument("--workers", type=int, default=0, help="processes (0: one per core)")
    parser.add_argument(
        "--candidates",
        type=int,
        default=0,
        help="also run the refined variant with this many refinement candidates (0: no)",
    )
    parser.add_argument(
        "--restarts",
        type=int,
        default=0,
        help="also run the refined variant with this many restarts allowed (0: no)",
    )
    parser.add_argument(
        "--corridor-cells",
        default="",
        help="also run the two corridor variants with these cell sizes, e.g. 4,8",
    )
    parser.add_argument(
        "--literal-draws",
        action="store_true",
        help="also run the paper's H-PSO with uniform fresh swarms and box walls that stop",
    )
    parser.add_argument(
        "--random-restarts",
        action="store_true",
        help="also run the paper's H-PSO with restarts drawn at random like its first swarm",
    )
    parser.add_argument(
        "--edge-strips",
        default="",
        help="also run the paper's H-PSO on fields whose map sides repel, one variant per "
        "FieldConfig.edge_strip (px), e.g. 1,5",
    )
    parser.add_argument("--out", type=Path, default=None, help="write records.csv, summary.json")
    args = parser.parse_args()

    cells = [int(c) for c in args.corridor_cells.split(",") if c.strip()]
    variants = [
        *sweep.DEFAULT_VARIANTS,
        *sweep.extra_variants(
            args.candidates,
            args.restarts,
            cells,
            literal_draws=args.literal_draws,
            random_restarts=args.random_restarts,
            edge_strips=[float(v) for v in args.edge_strips.split(",") if v.strip()],
        ),
    ]
    started = time.perf_counter()
    records = sweep.sweep_fields(
        args.fields,
        presets=[p.strip() for p in args.presets.split(",") if p.strip()],
        first_seed=args.first_seed,
        variants=variants,
        plans_per_field=args.plans,
        workers=args.workers,
    )
    wall_s = time.perf_counter() - started
    summaries = sweep.summarise(records)
    machine = f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores"
    print(sweep.markdown(summaries))
    safe_free, fields_run = summaries[0].safe_free_fields, summaries[0].fields
    print(f"\nL*safe paths collision free on the raster: {safe_free} of {fields_run} fields")
    print(f"\n{len(records)} plans in {wall_s:.1f} s on {machine}, load {os.getloadavg()[0]:.2f}")
    if args.out:
        args.out.mkdir(parents=True, exist_ok=True)
        sweep.write_csv(records, args.out / "records.csv")
        sweep.write_summary(
            args.out / "summary.json", variants, summaries, wall_s, machine,
            first_seed=args.first_seed,
        )  # fmt: skip
        print(f"records: {args.out / 'records.csv'}")


if __name__ == "__main__":
    main()
