"""``hpso validate --vision --navigator``: navigator trials next to the global-map loop."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from hpso_cpp.fields import Field

__all__ = ["add_navigator_arguments", "validate_navigator"]


def add_navigator_arguments(group: argparse._ArgumentGroup) -> None:
    """The options of the navigator batch (added to ``hpso validate``'s vision group)."""
    group.add_argument(
        "--navigator", action="store_true",
        help="with --vision: drive the robot only through hpso_cpp.navigation.Navigator "
        "(image, IMU, odometry in; commands out), next to the global-map loop",
    )  # fmt: skip
    group.add_argument(
        "--rule-fields", type=int, default=0, metavar="N",
        help="with --navigator: also N generated kid and N adult rule fields, one trial each",
    )  # fmt: skip
    group.add_argument(
        "--gate-only", type=int, default=0, metavar="N",
        help="with --navigator: also N gate-only fields (N/2 kid, N - N/2 adult); the "
        "navigator succeeds there by stopping with 'no way' untouched",
    )  # fmt: skip
    group.add_argument(
        "--modes", default="navigator,global-odometry,global-truth",
        help="with --navigator: comma-separated modes (navigator, global-odometry, global-truth)",
    )  # fmt: skip
    group.add_argument(
        "--compare-every", type=int, default=1, metavar="K",
        help="with --navigator: run the global-map modes on every K-th field only (default 1)",
    )  # fmt: skip
    group.add_argument(
        "--no-imu", action="store_true",
        help="with --navigator: the navigator reads the true yaw instead of the modelled gyro",
    )  # fmt: skip


def validate_navigator(args: argparse.Namespace, field: Field, preset: str, seed: int) -> int:
    """Run the batch, print one line per mode, write JSON, frames and a GIF when asked."""
    from hpso_cpp.generator import random_field
    from hpso_cpp.walking.navigator_batch import (
        BATCH_MODES,
        ModeResult,
        mode_config,
        rule_fields,
        run_field_batch,
    )

    modes = [m.strip() for m in str(args.modes).split(",") if m.strip()]
    unknown = [m for m in modes if m not in BATCH_MODES]
    if unknown or not modes:
        raise ValueError(f"--modes must name some of {', '.join(BATCH_MODES)}, got {args.modes!r}")
    if args.rule_fields < 0 or args.gate_only < 0 or args.trials < 0:
        raise ValueError("--trials, --rule-fields and --gate-only must be non-negative")
    fields = [(field, preset)] * args.trials + rule_fields(args.rule_fields)
    imu = not args.no_imu
    knobs = {
        "noise_sigma": args.noise,
        "lighting_gain": args.lighting,
        "pitch_error_deg": args.pitch_error,
        "imu": imu,
        "workers": args.workers,
        "progress": not args.no_progress,
    }
    print(
        f"{len(fields)} trials: field '{field.name}' x {args.trials} from seed {seed}"
        f" + {2 * args.rule_fields} rule fields; noise {args.noise:g}, lighting "
        f"{args.lighting:g}, pitch error {args.pitch_error:g} deg, "
        f"{'true yaw' if args.no_imu else 'IMU model'}"
    )
    record: dict[str, object] = {}
    results = []

    def report(result: ModeResult, key: str) -> None:
        print(result.line(), flush=True)
        config = mode_config(result.mode, args.noise, args.lighting, args.pitch_error, imu)
        record[key] = result.to_dict() | {"config": config.to_dict()}
        results.append(result)
        if args.json:  # after every mode: a long run keeps what it finished
            Path(args.json).parent.mkdir(parents=True, exist_ok=True)
            Path(args.json).write_text(json.dumps(record, indent=2))

    ordered = [m for m in modes if m == "navigator"] + [m for m in modes if m != "navigator"]
    if fields and "navigator" in ordered:
        (first,) = run_field_batch(fields, ["navigator"], first_seed=seed, **knobs)
        report(first, "navigator")
    if args.gate_only:
        half = args.gate_only // 2
        gates = [(random_field(s, "kid", gate_only=True), "kid") for s in range(1, half + 1)]
        gates += [
            (random_field(s, "adult", gate_only=True), "adult")
            for s in range(1, args.gate_only - half + 1)
        ]
        (gate,) = run_field_batch(
            gates, ["navigator"], expect_no_way=True, first_seed=seed, **knobs
        )
        report(
            ModeResult("navigator (gate-only: no way)", gate.trials, gate.wall_s, gate.workers),
            "gate_only",
        )
    if args.compare_every < 1:
        raise ValueError("--compare-every must be at least 1")
    for mode in ordered:
        if mode != "navigator" and fields:
            # the same fields and trial seeds as the navigator's, every K-th of them
            picked = list(range(0, len(fields), args.compare_every))
            (other,) = run_field_batch(
                [fields[i] for i in picked], [mode], seeds=[seed + i for i in picked], **knobs
            )
            report(other, mode)
    if args.frames or args.gif:
        from hpso_cpp.walking.navigator_loop import NavigatorTrialConfig, run_navigator_trial
        from hpso_cpp.walking.navigator_render import write_trial_pictures

        config = NavigatorTrialConfig(
            noise_sigma=args.noise,
            lighting_gain=args.lighting,
            pitch_error_deg=args.pitch_error,
            keep_ticks=True,
        )
        shown = run_navigator_trial(field, config, preset=preset, seed=seed)
        assert shown.camera is not None
        files = write_trial_pictures(
            shown.debug, shown.camera, frames_dir=args.frames, gif=args.gif
        )
        print(f"pictures of seed {seed} ({shown.reason}): {len(files)} files")
    if args.json:
        print(f"result: {args.json}")
    total = sum(len(r.trials) for r in results if r.mode.startswith("navigator"))
    ok = sum(r.succeeded for r in results if r.mode.startswith("navigator"))
    return 0 if total == 0 or ok >= args.min_success * total else 1
