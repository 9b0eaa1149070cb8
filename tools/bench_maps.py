"""Plans on the ROS maps of the shared data and the drawn PNG of the tests, start and goal in
metres (BENCHMARKS.md, "Any map in its world frame"): the headline planner on every pair,
the paper's H-PSO over many seeds on the PNG, and the time to refuse a start on an obstacle.

    .venv/bin/python tools/bench_maps.py [--shared DIR] [--seeds 50]   # DIR: ../shared
"""

from __future__ import annotations

import argparse
import os
import statistics
from pathlib import Path

from hpso_cpp import _core
from hpso_cpp.cli import HelpFormatter
from hpso_cpp.experiments import world_maps

ROOT = Path(__file__).resolve().parent.parent
PNG = ROOT / "tests" / "data" / "walls_to_border.png"
HEADLINE = _core.PlannerConfig(
    corridor_seed=True, corridor_spread=5.0, refine=True, stall_iterations=5
)


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__.splitlines()[0], formatter_class=HelpFormatter
    )
    parser.add_argument("--shared", type=Path, default=ROOT.parent / "shared")
    parser.add_argument("--seeds", type=int, default=50, help="seeds of the paper's H-PSO")
    args = parser.parse_args()
    print(f"load average before: {os.getloadavg()}")
    maps = {name: args.shared / "data" / "ros_maps" / name for name in world_maps.ROS_PAIRS}
    rows = [(str(path), world_maps.ROS_PAIRS[name]) for name, path in maps.items()]
    rows.append((str(PNG), world_maps.PNG_PAIRS))
    print("| map | start -> goal (m) | collision free | length (m) | check ms | plan ms |")
    print("|---|---|---|---|---|---|")
    for path, pairs in rows:
        for r in world_maps.plan_pairs(path, pairs, HEADLINE):
            print(
                f"| {Path(path).name} | {r.start} -> {r.goal} | {r.collision_free} | "
                f"{r.length_m:.2f} | {r.check_ms:.1f} | {r.plan_ms:.1f} |"
            )
    seeds = range(1, args.seeds + 1)
    print(f"\nthe paper's H-PSO (PlannerConfig()), seeds 1-{args.seeds}, on {PNG.name}:")
    literal = _core.PlannerConfig(
        start_off_obstacles=False, ordered_restarts=False, reflect_at_box=False
    )
    for start, goal in world_maps.PNG_PAIRS:
        for edge in ("obstacle", "free"):
            found = world_maps.seed_success(
                PNG, start, goal, _core.PlannerConfig(), seeds, edge=edge
            )
            print(f"  {start} -> {goal}, beyond the edge {edge}: {found}/{args.seeds}")
        found = world_maps.seed_success(PNG, start, goal, literal, seeds)
        print(
            f"  {start} -> {goal}, beyond the edge obstacle, uniform fresh swarms and box "
            f"walls that stop: {found}/{args.seeds}"
        )
        random = _core.PlannerConfig(free_space_restarts=False)
        found = world_maps.seed_success(PNG, start, goal, random, seeds)
        print(
            f"  {start} -> {goal}, beyond the edge obstacle, restarts at random like the "
            f"first swarm: {found}/{args.seeds}"
        )
    times = []
    for _ in range(20):
        ms, message = world_maps.refusal_ms(PNG, (0.8, 0.62), (3.7, 2.7))
        times.append(ms)
    print(
        f"\nstart on an obstacle refused (map read + checks), 20 runs: median "
        f"{statistics.median(times):.1f} ms, max {max(times):.1f} ms: {message}"
    )
    ros = maps["turtlebot3/map.yaml"]
    if ros.is_file():
        times = [world_maps.refusal_ms(ros, (-8.0, -8.0), (0.0, 0.0))[0] for _ in range(20)]
        print(
            f"turtlebot3 start in unknown space refused: median {statistics.median(times):.1f} ms"
        )
    print(f"load average after: {os.getloadavg()}")


if __name__ == "__main__":
    main()
