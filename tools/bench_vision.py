"""Side-by-side table of ground-truth-map validation and the closed loop (oracle and camera).

Runs, on the same trial seeds, :func:`hpso_cpp.walking.batch.validate_plan` (one H-PSO plan on
the whole true map, walked in every trial) and closed-loop batches
(:func:`hpso_cpp.walking.vision_batch.run_vision_batch`) with perfect perception inside the
camera's view (``oracle``) and with the rendered head camera (``camera``), and prints the
Markdown table for BENCHMARKS.md: success, failures by reason, mean wall time per trial split
into render, vision, planning and walking, re-plans and the final map IoU; then the machine and
its load.

Usage::

    python tools/bench_vision.py [FIELD.json] --trials 20 --workers 2 --replan-every 5 \
        [--noise 4 --lighting 0.8 --pitch-error 2] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys
from pathlib import Path

from hpso_cpp import _core
from hpso_cpp.cli import HelpFormatter
from hpso_cpp.fields import default_field, field_from_dict
from hpso_cpp.walking.loop import LoopConfig
from hpso_cpp.walking.vision_batch import compare_validation


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__.splitlines()[0], formatter_class=HelpFormatter
    )
    parser.add_argument("field", nargs="?", default=None, help="field JSON (default: built-in)")
    parser.add_argument("--trials", type=int, default=20)
    parser.add_argument("--seed", type=int, default=0, help="first trial seed")
    parser.add_argument("--workers", type=int, default=0)
    parser.add_argument("--preset", choices=("adult", "kid"), default=None)
    parser.add_argument("--replan-every", type=int, default=5)
    parser.add_argument("--resolution", type=float, default=0.01)
    parser.add_argument("--localisation", choices=("truth", "odometry"), default="truth")
    parser.add_argument("--noise", type=float, default=0.0)
    parser.add_argument("--lighting", type=float, default=1.0)
    parser.add_argument("--pitch-error", type=float, default=0.0)
    parser.add_argument("--no-camera", action="store_true", help="skip the camera loop")
    parser.add_argument("--json", default=None)
    args = parser.parse_args(argv)

    if args.field is None:
        field = default_field()
    else:
        field = field_from_dict(json.loads(Path(args.field).read_text()))
    preset = args.preset or ("kid" if field.safety_width < 0.3 else "adult")
    common = {
        "replan_every": args.replan_every,
        "resolution": args.resolution,
        "localisation": args.localisation,
    }
    configs = [("oracle loop", LoopConfig(perception="oracle", **common))]  # type: ignore[arg-type]
    if not args.no_camera:
        camera = LoopConfig(
            perception="camera",
            noise_sigma=args.noise,
            lighting_gain=args.lighting,
            pitch_error_deg=args.pitch_error,
            **common,  # type: ignore[arg-type]
        )
        configs.append(("camera loop", camera))
    side = compare_validation(
        field,
        configs,
        args.trials,
        preset=preset,
        first_seed=args.seed,
        planner_config=_core.PlannerConfig(),
        localisation=args.localisation,
        resolution=args.resolution,
        workers=args.workers,
    )
    print(
        f"field '{field.name}', {preset} humanoid, {args.trials} trials from seed {args.seed}, "
        f"{args.localisation} localisation, re-plan every {args.replan_every} steps, "
        f"{args.resolution} m/px; camera knobs: noise {args.noise}, lighting {args.lighting}, "
        f"pitch error {args.pitch_error} deg"
    )
    print()
    print(side.table())
    print()
    if side.loops:
        print(side.loop_reports())
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    print(
        f"\nmachine: {platform.processor() or platform.machine()}, {os.cpu_count()} CPUs, "
        f"Python {platform.python_version()}; load average {load[0]:.2f} {load[1]:.2f} "
        f"{load[2]:.2f}; ground-truth walking ms = batch wall x workers / trials"
    )
    if args.json:
        Path(args.json).write_text(json.dumps(side.to_dict(), indent=2))
        print(f"result: {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
