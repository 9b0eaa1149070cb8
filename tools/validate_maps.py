"""Walks the plans of every start/goal pair of the ROS maps of the shared data and the drawn
PNG of the tests (``hpso validate MAP --start X Y --goal X Y``, the headline planner) in the
world of the map's boxes: the kinematic validation of one plan, the oracle loop and the
camera loop (BENCHMARKS.md, "Any map in its world frame").

    .venv/bin/python tools/validate_maps.py [--shared DIR] [--trials 5] [--loop-trials 1]
"""

from __future__ import annotations

import argparse
import contextlib
import io
import json
import os
import tempfile
import time
from pathlib import Path
from typing import Any

from hpso_cpp.cli import HelpFormatter, main
from hpso_cpp.experiments import world_maps

ROOT = Path(__file__).resolve().parent.parent
PNG = ROOT / "tests" / "data" / "walls_to_border.png"
HEADLINE = ["--corridor", "--refine", "--stall", "5"]


def _validate(argv: list[str], out: Path) -> tuple[dict[str, Any], float]:
    """The JSON record of ``hpso validate ARGV`` (its printout dropped) and its wall time."""
    started = time.perf_counter()
    with contextlib.redirect_stdout(io.StringIO()):
        main(["validate", *argv, "--no-progress", "-q", "--json", str(out)])
    return json.loads(out.read_text()), time.perf_counter() - started


def main_cli() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__.splitlines()[0], formatter_class=HelpFormatter
    )
    parser.add_argument("--shared", type=Path, default=ROOT.parent / "shared")
    parser.add_argument("--trials", type=int, default=5, help="kinematic trials per pair")
    parser.add_argument("--loop-trials", type=int, default=1, help="loop trials per pair")
    parser.add_argument("--seed", type=int, default=1)
    args = parser.parse_args()
    print(f"load average before: {os.getloadavg()}")
    rows = [
        (args.shared / "data" / "ros_maps" / name, pairs)
        for name, pairs in world_maps.ROS_PAIRS.items()
    ]
    rows.append((PNG, world_maps.PNG_PAIRS))
    print(
        "| map | start -> goal (m) | past the goal clear | kinematic | oracle loop | "
        "camera loop | camera s |"
    )
    print("|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as folder:
        out = Path(folder) / "v.json"
        for path, pairs in rows:
            for start, goal in pairs:
                ends = ["--start", *map(str, start), "--goal", *map(str, goal)]
                common = [str(path), *ends, *HEADLINE, "--seed", str(args.seed), "--workers", "1"]
                walked, _ = _validate([*common, "--trials", str(args.trials)], out)
                loop = [*common, "--vision", "--trials", str(args.loop_trials)]
                oracle, _ = _validate([*loop, "--oracle"], out)
                camera, camera_s = _validate(loop, out)
                cells = [
                    _rate(walked["walking"]),
                    _rate(oracle["rows"][1]) + _no_way(oracle),
                    _rate(camera["rows"][1]) + _no_way(camera),
                ]
                print(
                    f"| {path.parent.name}/{path.name} | {start} -> {goal} | "
                    f"{walked['past_the_goal']['clear']} | "
                    + " | ".join(cells)
                    + f" | {camera_s:.1f} |",
                    flush=True,
                )
    print(f"load average after: {os.getloadavg()}")


def _rate(summary: dict[str, Any]) -> str:
    """``successes/trials`` and the failures by reason."""
    reasons = {k: v for k, v in summary.get("reasons", {}).items() if k != "success"}
    failures = ", ".join(f"{k} {v}" for k, v in sorted(reasons.items()))
    return f"{summary['successes']}/{summary['trials']}" + (f" ({failures})" if failures else "")


def _no_way(record: dict[str, Any]) -> str:
    """How many loop trials stopped on a plan refused on their own map (the plans' status)."""
    from hpso_cpp.walking.loop import NO_WAY_NOTE, stopped_on_no_way

    trials = next(iter(record["loops"].values()))["trials"]
    stopped = sum(stopped_on_no_way(trial) for trial in trials)
    return f" ({NO_WAY_NOTE}: {stopped})" if stopped else ""


if __name__ == "__main__":
    main_cli()
