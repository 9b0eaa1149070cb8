"""Walking trials under physics: a straight walk and a turn, with seeded noise, summarised.

:func:`walk_steps` walks a list of body steps (:mod:`.footsteps`) from standing and returns a
:class:`WalkSummary`: whether the body fell, how far it got, the touchdown errors and the
real-time factor. The module also runs as a script that prints one line per seed::

    python -m hpso_cpp.walking.dynamic.trials --size adult --walk straight --seeds 5
"""

from __future__ import annotations

import argparse
import math
import time
from dataclasses import dataclass, replace

import numpy as np

from hpso_cpp.walking.dynamic.biped import biped_size
from hpso_cpp.walking.dynamic.footsteps import feet_from_steps, straight_steps, turn_steps
from hpso_cpp.walking.dynamic.walker import ControllerConfig, Walker, WalkNoise
from hpso_cpp.walking.gait import GAIT_PRESETS, Pose2D, StepCommand

__all__ = ["SETTLE_TIME", "WalkSummary", "walk_steps", "main"]

#: Seconds the body stands before the first step (the contacts settle).
SETTLE_TIME = 1.0


@dataclass(frozen=True)
class WalkSummary:
    """The outcome of one walk.

    Attributes
    ----------
    seed : int
        Noise seed.
    fell : bool
        Whether the body fell.
    fall_time : float or None
        Simulated time of the fall, seconds.
    steps_planned, steps_landed : int
        Footsteps in the plan and touchdowns recorded.
    end_error : float
        Distance between the pelvis at the end and the planned final body position, metres.
    heading_error : float
        Absolute final torso heading error, radians.
    median_position_error, median_yaw_error : float
        Median world-frame touchdown errors (metres, radians).
    median_step_error, median_step_yaw_error : float
        Median errors of each step relative to its actual support foot.
    sim_time, wall_time : float
        Simulated and wall-clock seconds of the walk (standing included).
    estimate_error, estimate_yaw_error : float
        Distance and heading difference between the body pose estimated by leg odometry and
        the IMU (:meth:`Walker.estimated_body`) and the true pose between the feet at the end.
    """

    seed: int
    fell: bool
    fall_time: float | None
    steps_planned: int
    steps_landed: int
    end_error: float
    heading_error: float
    median_position_error: float
    median_yaw_error: float
    median_step_error: float
    median_step_yaw_error: float
    sim_time: float
    wall_time: float
    estimate_error: float
    estimate_yaw_error: float

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return self.sim_time / self.wall_time if self.wall_time > 0 else math.inf


def walk_steps(
    steps: list[StepCommand],
    size: str = "adult",
    seed: int = 0,
    noise: WalkNoise | None = None,
    config: ControllerConfig | None = None,
    follow: bool = True,
) -> WalkSummary:
    """Walk body steps from standing at the origin facing +x and summarise the walk.

    The touchdown errors in the world frame are measured against the footsteps of
    ``steps`` on the ground; with ``follow`` the footsteps not yet begun are re-targeted
    after every touchdown from the estimated pose (:meth:`Walker.walk`).

    Parameters
    ----------
    steps : list of StepCommand
        Body steps (:func:`.footsteps.straight_steps`, :func:`.footsteps.turn_steps`, ...).
    size : str
        Body size class, also the gait preset that sets the foot separation.
    seed : int
        Noise seed (used when ``noise`` is None).
    noise : WalkNoise, optional
        Disturbances; default :class:`WalkNoise` with ``seed``.
    config : ControllerConfig, optional
        Controller settings.
    follow : bool
        Whether the follower corrects the footsteps not yet begun.
    """
    noise = noise if noise is not None else WalkNoise(seed=seed)
    separation = biped_size(size).hip_width
    start = Pose2D(0.0, 0.0, 0.0)
    feet = feet_from_steps(start, steps, separation)
    end = start
    for cmd in steps:
        end = end.compose(cmd)
    t0 = time.perf_counter()
    with Walker(size, (0.0, 0.0, 0.0), noise, config) as walker:
        walker.run(SETTLE_TIME)
        log = walker.log
        if not log.fell:
            log = walker.walk(feet, follow=follow)
        wall = time.perf_counter() - t0
        pos, rot = walker.body.base_pose()
        ex, ey, eyaw = walker.estimated_body()
        soles = [walker.body.foot_pose(side) for side in ("left", "right")]
        true_xy = 0.5 * (soles[0][0][:2] + soles[1][0][:2])
        true_yaw = math.atan2(
            soles[0][1][1, 0] + soles[1][1][1, 0], soles[0][1][0, 0] + soles[1][1][0, 0]
        )
    heading = math.atan2(rot[1, 0], rot[0, 0])
    tds = log.touchdowns

    def med(values: list[float]) -> float:
        return float(np.median(values)) if values else math.nan

    return WalkSummary(
        seed=noise.seed,
        fell=log.fell,
        fall_time=log.fall_time,
        steps_planned=len(feet),
        steps_landed=len(tds),
        end_error=float(math.hypot(pos[0] - end.x, pos[1] - end.y)),
        heading_error=abs(math.remainder(heading - end.heading, 2 * math.pi)),
        median_position_error=med([t.position_error for t in tds]),
        median_yaw_error=med([t.yaw_error for t in tds]),
        median_step_error=med([t.step_error for t in tds]),
        median_step_yaw_error=med([t.step_yaw_error for t in tds]),
        sim_time=log.sim_time,
        wall_time=wall,
        estimate_error=float(math.hypot(ex - true_xy[0], ey - true_xy[1])),
        estimate_yaw_error=abs(math.remainder(eyaw - true_yaw, 2 * math.pi)),
    )


def main(argv: list[str] | None = None) -> int:
    """Print one line per seed and a median line (the script entry point)."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--size", default="adult", choices=sorted(GAIT_PRESETS))
    parser.add_argument("--walk", default="straight", choices=("straight", "turn"))
    parser.add_argument("--distance", type=float, default=3.0, help="metres walked")
    parser.add_argument("--angle", type=float, default=90.0, help="turn, degrees (--walk turn)")
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--first-seed", type=int, default=0)
    parser.add_argument("--no-stabiliser", action="store_true")
    parser.add_argument(
        "--no-follow",
        action="store_true",
        help="walk the footsteps as planned relative to one another, without the follower",
    )
    parser.add_argument(
        "--joint-std", type=float, default=None, help="joint tracking noise per tick, rad"
    )
    parser.add_argument(
        "--joint-bias-std", type=float, default=None, help="joint calibration offsets, rad"
    )
    parser.add_argument(
        "--ankle-torque-ratio",
        type=float,
        default=None,
        help="ankle torque limit, fraction of the sole's tipping torque (default: none)",
    )
    parser.add_argument(
        "--attitude-gain",
        type=float,
        default=None,
        help="stabiliser: fraction of the measured torso roll and pitch the pelvis follows",
    )
    parser.add_argument(
        "--capture-gain",
        type=float,
        default=None,
        help="sideways capture step: fraction of the CoM's sideways offset from its pattern "
        "the swing footstep moves by (0: footsteps as planned)",
    )
    parser.add_argument(
        "--swing-vertical-fraction",
        type=float,
        default=None,
        help="part of each end of the swing in which the foot only lifts or lands",
    )
    args = parser.parse_args(argv)
    preset = GAIT_PRESETS[args.size]
    if args.walk == "straight":
        steps = straight_steps(args.distance, preset)
    else:
        steps = turn_steps(math.radians(args.angle), args.distance, preset)
    config = replace(ControllerConfig.for_size(args.size), stabiliser=not args.no_stabiliser)
    if args.ankle_torque_ratio is not None:
        config = replace(config, ankle_torque_ratio=args.ankle_torque_ratio)
    if args.attitude_gain is not None:
        config = replace(config, attitude_gain=args.attitude_gain)
    if args.capture_gain is not None:
        config = replace(config, capture_gain=args.capture_gain)
    if args.swing_vertical_fraction is not None:
        config = replace(config, swing_vertical_fraction=args.swing_vertical_fraction)
    noise_settings = {
        name: value
        for name, value in (("joint_std", args.joint_std), ("joint_bias_std", args.joint_bias_std))
        if value is not None
    }
    rows = []
    for seed in range(args.first_seed, args.first_seed + args.seeds):
        noise = WalkNoise(seed=seed, **noise_settings)
        s = walk_steps(steps, args.size, seed, noise, config, follow=not args.no_follow)
        rows.append(s)
        print(
            f"seed {seed}: fell={s.fell} fall_time={s.fall_time} landed={s.steps_landed}/"
            f"{s.steps_planned} end_error={s.end_error:.3f} m "
            f"heading_error={math.degrees(s.heading_error):.1f} deg "
            f"touchdown={s.median_position_error:.3f} m/{math.degrees(s.median_yaw_error):.1f} deg "
            f"step={s.median_step_error:.3f} m/{math.degrees(s.median_step_yaw_error):.1f} deg "
            f"estimate={s.estimate_error:.3f} m/{math.degrees(s.estimate_yaw_error):.1f} deg "
            f"rtf={s.real_time_factor:.2f}",
            flush=True,
        )
    standing = sum(not s.fell for s in rows)
    step_yaw = math.degrees(float(np.nanmedian([s.median_step_yaw_error for s in rows])))
    touchdown_yaw = math.degrees(float(np.nanmedian([s.median_yaw_error for s in rows])))
    print(
        f"{args.size} {args.walk}: {standing}/{len(rows)} without a fall; medians "
        f"end_error={np.median([s.end_error for s in rows]):.3f} m "
        f"touchdown={np.nanmedian([s.median_position_error for s in rows]):.3f} m/"
        f"{touchdown_yaw:.1f} deg "
        f"step={np.nanmedian([s.median_step_error for s in rows]):.3f} m "
        f"step_yaw={step_yaw:.1f} deg "
        f"rtf={np.median([s.real_time_factor for s in rows]):.2f}"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
