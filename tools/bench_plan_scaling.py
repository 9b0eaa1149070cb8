"""Scaling of the planning context, the plans and the exact optimum with the map's side and its
obstacle count (the scaling table of BENCHMARKS.md).

Generates the maps of ``hpso_cpp.experiments.plan_scaling`` (8 thin walls on square maps of
side 100 to 4000 px, 1 to 40 000 single-pixel specks on 1000 x 1000 px, 10 % noise and a room
grid on 512 x 512 px), times the context, the paper's H-PSO, the headline planner and
``map_shortest_path`` on each, and prints the markdown table with the growth exponents and the
potential field it measured (the last commit of cpp/src/potential_field.cpp). Rerun it after
the potential field changes:

    nice -n 10 .venv/bin/python tools/bench_plan_scaling.py [--repeats 3] [--seeds 5]

``--no-reachability`` plans without the core's reachability check (the planners before it, a
baseline in the same build); ``--kinds specks,noise`` keeps only those series.
"""

from __future__ import annotations

import argparse

from hpso_cpp.experiments import plan_scaling


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3, help="contexts and optima per map")
    parser.add_argument("--seeds", type=int, default=5, help="plans per planner and map")
    parser.add_argument(
        "--no-reachability",
        action="store_true",
        help="plan without the reachability check (PlannerConfig.check_reachability=False)",
    )
    parser.add_argument(
        "--kinds", default="", help="comma-separated series to keep (walls, specks, noise, rooms)"
    )
    a = parser.parse_args()
    rows = plan_scaling.measure(a.repeats, a.seeds, not a.no_reachability, a.kinds)
    print(plan_scaling.markdown(rows), flush=True)


if __name__ == "__main__":
    main()
