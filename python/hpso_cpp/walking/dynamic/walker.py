"""The walking controller: preview-control CoM pattern, leg IK, stabiliser, PyBullet loop.

Each control period the :class:`Walker`

1. advances the preview servo (:mod:`.preview`) on the ZMP reference of the footstep pattern
   (:mod:`.pattern`) to get the reference CoM;
2. places the pelvis so that the body's CoM follows that reference (the pelvis-to-CoM offset
   is measured on the body in its current posture), at a constant height, its yaw halfway
   between the feet;
3. corrects the pelvis from the IMU: torso roll and pitch rates and angles are fed back into
   the pelvis attitude and the measured CoM error into its position (the stabiliser);
4. solves both legs in closed form (:func:`.biped.leg_ik`) and sends the joint targets to
   PyBullet's position motors, with seeded joint tracking noise.

The body runs in its own PyBullet client in DIRECT mode. Every random choice comes from the
``seed`` of :class:`WalkNoise`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from hpso_cpp._checks import non_negative, positive
from hpso_cpp.walking.dynamic.biped import (
    JOINTS_PER_LEG,
    BipedBody,
    BipedSize,
    biped_size,
    leg_ik,
    rot_x,
    rot_y,
    rot_z,
)
from hpso_cpp.walking.dynamic.pattern import Footstep, StepTiming, WalkPattern, wrap
from hpso_cpp.walking.dynamic.preview import PreviewController, preview_gains
from hpso_cpp.walking.gait import Pose2D

__all__ = [
    "FALL_TILT",
    "ControllerConfig",
    "Touchdown",
    "WalkNoise",
    "Walker",
    "WalkLog",
    "hull_depth",
]

FloatArray = npt.NDArray[np.float64]

#: Torso tilt (radians from vertical) beyond which the body counts as fallen.
FALL_TILT = math.radians(45.0)


@dataclass(frozen=True)
class ControllerConfig:
    """Settings of the controller; defaults scale with the body.

    Attributes
    ----------
    sim_dt : float
        Physics time step, seconds.
    control_substeps : int
        Physics steps per control period.
    leg_bend : float
        Hip-to-ankle distance while walking as a fraction of the straight leg.
    period_scale : float
        Step period in units of the pendulum time ``sqrt(z_c / g)``.
    double_support_ratio : float
        Fraction of each step spent in double support.
    step_height_ratio : float
        Swing height as a fraction of the leg length.
    swing_vertical_fraction : float
        :attr:`.pattern.StepTiming.vertical_fraction`: the part of the swing, at each end,
        in which the foot only lifts or lands.
    stabiliser : bool
        Whether the IMU stabiliser is on.
    attitude_gain, rate_gain : float
        Stabiliser gains: the pelvis attitude target follows this fraction of the measured
        torso roll and pitch (rad/rad) and of their rates (rad per rad/s), so that the
        support ankle yields to a torso tilt instead of pressing the sole onto an edge.
        The default 0.4 damps a sideways rocking of the torso on the soles' edges that at
        0.3 grew over a few steps of some turning walks until the body fell.
    capture_gain : float
        Sideways footstep adjustment: while the swing foot travels (until it lands
        vertically), its footstep moves across the support foot by this fraction of the
        measured CoM's sideways offset from the pattern's CoM, both taken relative to the
        support foot (the measured from where that foot stands, the pattern's from where it
        was commanded). A torso that rocks sideways on the soles' edges carries the CoM off
        its pattern towards one side; the foot then lands under it, and the next support
        phase starts with the CoM over the sole instead of beyond its edge. (The CoM
        velocity, a finite difference of joint angles that carry tracking noise every tick,
        is left out.) 0 walks the footsteps as planned.
    capture_limit : float
        Largest sideways adjustment of a footstep, as a fraction of the hip width (inwards,
        towards the support foot, it is also kept to half the gap between the soles).
    com_gain : float
        Stabiliser gain on the measured CoM error (fraction fed back into the pelvis).
    position_gain, velocity_gain : float
        Gains of PyBullet's joint position motors of a supporting leg (compliant, so that a
        sole settles flat on the ground).
    swing_position_gain, swing_velocity_gain : float
        Gains of the swinging leg (stiff, so that the foot lands where it is sent).
    spinning_friction : float
        Torsional friction of each sole contact, in units of the foot width (PyBullet's
        ``spinningFriction`` is this times the foot width).
    ankle_torque_ratio : float or None
        Torque limit of the ankle motors as a fraction of the torque at which the body's
        weight, standing on one sole, tips it over an edge (pitch: weight times half the
        foot length; roll: times half the foot width). Below 1 the ankle yields before the
        sole rolls onto an edge, so the sole stays flat and its contacts hold; the joint
        tracking noise then shakes the ankle instead of making the sole creep. None keeps
        the body's ``max_torque`` for the ankles too.
    """

    sim_dt: float = 1.0 / 400.0
    control_substeps: int = 2
    leg_bend: float = 0.90
    period_scale: float = 1.9
    double_support_ratio: float = 0.2
    step_height_ratio: float = 0.09
    swing_vertical_fraction: float = 0.15
    stabiliser: bool = True
    attitude_gain: float = 0.4
    rate_gain: float = 0.0
    capture_gain: float = 1.0
    capture_limit: float = 0.4
    com_gain: float = 0.0
    position_gain: float = 0.05
    velocity_gain: float = 0.5
    swing_position_gain: float = 0.05
    swing_velocity_gain: float = 0.5
    spinning_friction: float = 0.3
    ankle_torque_ratio: float | None = None

    def __post_init__(self) -> None:
        positive(self.sim_dt, "sim_dt")
        if not isinstance(self.control_substeps, int) or self.control_substeps < 1:
            raise ValueError(
                f"control_substeps must be a positive int, got {self.control_substeps!r}"
            )
        for name in (
            "com_gain",
            "position_gain",
            "velocity_gain",
            "swing_position_gain",
            "swing_velocity_gain",
            "spinning_friction",
            "step_height_ratio",
            "capture_gain",
            "capture_limit",
        ):
            non_negative(getattr(self, name), name)
        positive(self.period_scale, "period_scale")
        if not 0.0 < self.leg_bend < 1.0:
            raise ValueError(f"leg_bend must be in (0, 1), got {self.leg_bend!r}")
        if not 0.0 <= self.double_support_ratio < 1.0:
            raise ValueError(
                f"double_support_ratio must be in [0, 1), got {self.double_support_ratio!r}"
            )
        if self.ankle_torque_ratio is not None:
            positive(self.ankle_torque_ratio, "ankle_torque_ratio")

    @property
    def control_dt(self) -> float:
        """Control period, seconds."""
        return self.sim_dt * self.control_substeps

    @classmethod
    def for_size(cls, size: BipedSize | str) -> ControllerConfig:
        """The default settings for a body size: a body below 0.6 of the adult's scale gets
        half the physics step (1/800 s, four per control period), as the kid body needs to
        keep its contacts from rocking."""
        if biped_size(size).scale < 0.6:
            return cls(sim_dt=1.0 / 800.0, control_substeps=4)
        return cls()


@dataclass(frozen=True)
class WalkNoise:
    """Seeded disturbances of one walk.

    Attributes
    ----------
    seed : int
        Seed of the trial's random stream.
    joint_std : float
        Standard deviation of the joint tracking noise added to every target, radians.
    joint_bias_std : float
        Standard deviation of a constant per-joint offset (calibration error), radians.
    friction_range : tuple of float
        Ground friction coefficient drawn uniformly in this range.
    timing_std : float
        Relative standard deviation of the step period, drawn once per walk.
    gyro_drift_std : float
        Standard deviation of the IMU's yaw-rate bias, rad/s, drawn once per walk from its
        own stream (``default_rng([seed, 1])``) so that the other draws do not move.
    """

    seed: int = 0
    joint_std: float = 0.005
    joint_bias_std: float = 0.005
    friction_range: tuple[float, float] = (0.7, 1.0)
    timing_std: float = 0.03
    gyro_drift_std: float = 0.002

    def __post_init__(self) -> None:
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise ValueError(f"seed must be a non-negative int, got {self.seed!r}")
        for name in ("joint_std", "joint_bias_std", "timing_std", "gyro_drift_std"):
            non_negative(getattr(self, name), name)
        low, high = self.friction_range
        if not 0.0 < non_negative(low, "friction_range") <= non_negative(high, "friction_range"):
            raise ValueError(f"friction_range must be 0 < low <= high, got {self.friction_range!r}")


@dataclass(frozen=True)
class Touchdown:
    """Where a swing foot landed compared with its footstep.

    Attributes
    ----------
    index : int
        Footstep index.
    target : Footstep
        The footstep commanded, in the frame in which the controller places its feet
        (:meth:`Walker.retarget`).
    position_error : float
        Horizontal distance between the landed ankle centre and the footstep planned on the
        ground (:attr:`planned`), metres (world frame: includes every earlier slip of the
        body that the follower did not correct).
    yaw_error : float
        Absolute heading error of the landed foot against :attr:`planned`, radians (world
        frame).
    step_error : float
        Error of the step itself: distance between the landed foot's pose relative to the
        support foot's actual pose and the planned relative pose, metres.
    step_yaw_error : float
        Absolute error of the heading change from the support foot to the landed foot,
        radians.
    planned : Footstep
        Where the footstep was planned on the ground (world frame): :attr:`target` unless a
        follower re-targeted it.
    """

    index: int
    target: Footstep
    position_error: float
    yaw_error: float
    step_error: float
    step_yaw_error: float
    planned: Footstep


@dataclass
class WalkLog:
    """What one walk recorded.

    Attributes
    ----------
    fell : bool
        Whether the body fell.
    fall_time : float or None
        Simulated time of the fall, seconds.
    sim_time : float
        Simulated time at the end.
    touchdowns : list of Touchdown
        One per landed footstep.
    zmp : list of tuple
        ``(t, zmp_x, zmp_y, depth)`` the measured ZMP (centre of pressure of the ground
        contacts) and how far it lay inside the support polygon (the convex hull of the
        soles' contact points; :func:`hull_depth`), per control tick with a contact. The
        centre of pressure never lies outside that hull; a depth near 0 means the sole
        bears on an edge, about to tip.
    base : list of tuple
        ``(t, x, y, yaw)`` true pelvis pose per control tick.
    """

    fell: bool = False
    fall_time: float | None = None
    sim_time: float = 0.0
    touchdowns: list[Touchdown] = field(default_factory=list)
    zmp: list[tuple[float, float, float, float]] = field(default_factory=list)
    base: list[tuple[float, float, float, float]] = field(default_factory=list)


def _yaw_of(rot: FloatArray) -> float:
    return math.atan2(rot[1, 0], rot[0, 0])


def hull_depth(points: FloatArray, query: FloatArray) -> float:
    """Signed distance of ``query`` from the boundary of the convex hull of ``points``
    (positive inside, negative outside), metres; ``-inf`` when the points span no area."""
    pts = sorted({(round(float(x), 9), round(float(y), 9)) for x, y in points[:, :2]})
    if len(pts) < 3:
        return -math.inf

    def cross(o: tuple[float, float], a: tuple[float, float], b: tuple[float, float]) -> float:
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    # monotone chain hull, counter-clockwise
    lower: list[tuple[float, float]] = []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    upper: list[tuple[float, float]] = []
    for p in reversed(pts):
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    hull = lower[:-1] + upper[:-1]
    if len(hull) < 3:
        return -math.inf
    q = (float(query[0]), float(query[1]))
    depth = math.inf
    for a, b in zip(hull, hull[1:] + hull[:1], strict=True):
        length = math.hypot(b[0] - a[0], b[1] - a[1])
        if length > 0.0:
            depth = min(depth, cross(a, b, q) / length)
    return depth


class Walker:
    """A biped standing in a PyBullet world, walked by preview control.

    Parameters
    ----------
    size : BipedSize or str
        Body size class.
    start : tuple of float
        ``(x, y, yaw)`` of the start pose on the ground (world frame, metres, radians).
    noise : WalkNoise
        Seeded disturbances.
    config : ControllerConfig, optional
        Controller settings; default :meth:`ControllerConfig.for_size`.
    client : int or None
        A PyBullet client to build in (its ground and obstacles already loaded); None
        connects a new DIRECT client with a flat ground plane and owns it.
    """

    def __init__(
        self,
        size: BipedSize | str = "adult",
        start: tuple[float, float, float] = (0.0, 0.0, 0.0),
        noise: WalkNoise | None = None,
        config: ControllerConfig | None = None,
        client: int | None = None,
    ) -> None:
        import pybullet as pb

        self._pb: Any = pb
        self.size = biped_size(size)
        self.noise = noise if noise is not None else WalkNoise()
        self.config = config if config is not None else ControllerConfig.for_size(self.size)
        self.rng = np.random.default_rng(self.noise.seed)
        cfg = self.config
        if client is None:
            self.client = pb.connect(pb.DIRECT)
            self._owns_client = True
            plane = pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=self.client)
            self.ground_id: int = pb.createMultiBody(0.0, plane, physicsClientId=self.client)
        else:
            self.client = client
            self._owns_client = False
            self.ground_id = -1
        pb.setGravity(0.0, 0.0, -9.81, physicsClientId=self.client)
        pb.setTimeStep(cfg.sim_dt, physicsClientId=self.client)
        sz = self.size
        x0, y0, yaw0 = (float(v) for v in start)
        self.pelvis_height = sz.ankle_height + cfg.leg_bend * sz.leg_length + sz.hip_drop
        lift = sz.trunk_size[2] * 0.45
        self.body = BipedBody(self.client, sz, (x0, y0, self.pelvis_height + lift), yaw0)
        friction = float(self.rng.uniform(*self.noise.friction_range))
        self.friction = friction
        for link in (-1, *self.body.all_joints):
            pb.changeDynamics(
                self.body.body_id, link, lateralFriction=friction, physicsClientId=self.client
            )
        # a sole's pressure spreads over an area: torsional friction about the contact normal
        for link in self.body.foot_links.values():
            pb.changeDynamics(
                self.body.body_id,
                link,
                spinningFriction=cfg.spinning_friction * sz.foot_width,
                physicsClientId=self.client,
            )
        if self.ground_id >= 0:
            pb.changeDynamics(self.ground_id, -1, lateralFriction=1.0, physicsClientId=self.client)
        if cfg.ankle_torque_ratio is not None:
            weight = sz.total_mass * 9.81
            pitch = cfg.ankle_torque_ratio * weight * sz.foot_length / 2.0
            roll = cfg.ankle_torque_ratio * weight * sz.foot_width / 2.0
            for base in (0, JOINTS_PER_LEG):
                self.body.max_forces[base + 4] = min(pitch, sz.max_torque)
                self.body.max_forces[base + 5] = min(roll, sz.max_torque)
        self.joint_bias = self.rng.normal(0.0, self.noise.joint_bias_std, 12)
        half = sz.hip_width / 2.0
        cos0, sin0 = math.cos(yaw0), math.sin(yaw0)
        self.feet_now = {
            "left": Footstep(x0 - sin0 * half, y0 + cos0 * half, yaw0, "left"),
            "right": Footstep(x0 + sin0 * half, y0 - cos0 * half, yaw0, "right"),
        }
        self.time = 0.0
        self.log = WalkLog()
        self.base_lift = lift
        # posture, then the CoM offset and the pendulum height
        self._pelvis_xy = np.array([x0, y0])
        self._pelvis_yaw = yaw0
        targets = self._solve_legs(self._pelvis_xy, yaw0, self._stand_targets(), np.eye(3))
        self.body.reset_joints(targets)
        self.body.set_joint_targets(targets)
        self._targets_prev = targets
        com = self.body.centre_of_mass()
        base_pos, _ = self.body.base_pose()
        self.com_height = float(com[2])
        self.com_offset = rot_z(-yaw0)[:2, :2] @ (com[:2] - base_pos[:2])
        self.gains = preview_gains(cfg.control_dt, self.com_height)
        self.preview = PreviewController(self.gains, com[:2])
        pendulum = math.sqrt(self.com_height / 9.81)
        period = (
            cfg.period_scale
            * pendulum
            * (1.0 + self.noise.timing_std * float(self.rng.standard_normal()))
        )
        self.timing = StepTiming(
            period=period,
            double_support=cfg.double_support_ratio * period,
            step_height=cfg.step_height_ratio * sz.leg_length,
            vertical_fraction=cfg.swing_vertical_fraction,
        )
        self.pattern: WalkPattern | None = None
        #: Footsteps planned on the ground by :meth:`retarget`, by pattern index.
        self._planned: dict[int, Footstep] = {}
        self._last_step = 1
        self._tilt_prev = np.zeros(2)
        #: Measured CoM ``(x, y)`` of the last tick.
        self._com_seen: FloatArray | None = None
        #: The footstep of the swing under way before :meth:`_capture_step` moved it.
        self._capture_base: dict[int, Footstep] = {}
        imu_rng = np.random.default_rng([self.noise.seed, 1])
        self.gyro_bias = float(imu_rng.normal(0.0, self.noise.gyro_drift_std))
        #: Estimated pose ``(x, y, yaw)`` of each planted foot: leg odometry and IMU yaw.
        self.foot_estimates: dict[str, tuple[float, float, float]] = {
            f.side: (f.x, f.y, f.yaw) for f in self.feet_now.values()
        }

    # ----------------------------------------------------------------------------------------

    def close(self) -> None:
        """Disconnect the PyBullet client if this walker created it."""
        if self._owns_client:
            self._pb.disconnect(self.client)
            self._owns_client = False

    def __enter__(self) -> Walker:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _stand_targets(self) -> dict[str, tuple[float, float, float, float]]:
        return {s: (f.x, f.y, 0.0, f.yaw) for s, f in self.feet_now.items()}

    def _solve_legs(
        self,
        pelvis_xy: FloatArray,
        pelvis_yaw: float,
        feet: dict[str, tuple[float, float, float, float]],
        tilt: FloatArray,
    ) -> FloatArray:
        sz = self.size
        rot_body = rot_z(pelvis_yaw) @ tilt
        base = np.array([pelvis_xy[0], pelvis_xy[1], self.pelvis_height + self.base_lift])
        out = np.empty(12)
        for k, side in enumerate(("left", "right")):
            fx, fy, fz, fyaw = feet[side]
            hip = base + rot_body @ self.body.hip_offset(side)
            ankle = np.array([fx, fy, sz.ankle_height + fz])
            out[6 * k : 6 * k + 6] = leg_ik(hip, rot_body, ankle, rot_z(fyaw), sz.thigh, sz.shank)
        return out

    def fallen(self) -> bool:
        """Whether the torso has tilted beyond :data:`FALL_TILT` or dropped to the ground."""
        pos, rot = self.body.base_pose()
        tilt = math.acos(max(-1.0, min(1.0, rot[2, 2])))
        return tilt > FALL_TILT or pos[2] < 0.5 * (self.pelvis_height + self.base_lift)

    def measured_zmp(self) -> tuple[FloatArray, FloatArray] | None:
        """Centre of pressure of the feet's ground contacts and the contact points, or None."""
        pb = self._pb
        points = []
        forces = []
        for side in ("left", "right"):
            for c in pb.getContactPoints(
                bodyA=self.body.body_id,
                linkIndexA=self.body.foot_links[side],
                physicsClientId=self.client,
            ):
                if c[2] == self.body.body_id:
                    continue
                points.append(c[5][:2])
                forces.append(c[9])
        if not points:
            return None
        pts = np.array(points)
        f = np.array(forces)
        if f.sum() <= 0.0:
            return None
        return (f[:, None] * pts).sum(axis=0) / f.sum(), pts

    # ----------------------------------------------------------------------------------------

    def start_walk(self, feet: list[Footstep], delay: float = 0.3) -> WalkPattern:
        """Begin walking ``feet`` (the footsteps after the two standing feet) after ``delay`` s.

        The first footstep's side swings first; the standing foot of the other side supports.
        """
        if not feet:
            raise ValueError("feet must hold at least one footstep")
        first_swing = feet[0].side
        support = "right" if first_swing == "left" else "left"
        stand = [self.feet_now[first_swing], self.feet_now[support]]
        self.pattern = WalkPattern(stand + list(feet), self.timing, self.time + delay)
        self._planned = {}
        self._capture_base = {}
        self._last_step = 1
        return self.pattern

    def retarget(self, index: int, feet: list[Footstep]) -> None:
        """Replace the footsteps from pattern index ``index`` on by ``feet`` planned on the
        ground (world frame), as seen from the estimated pose of the last landed foot.

        The controller places a swing foot relative to where it commanded the support foot,
        so a footstep planned on the ground is expressed in that frame: its pose relative to
        the estimated pose of the foot at ``index - 1`` (leg odometry and the IMU,
        :attr:`foot_estimates`), composed with that foot's commanded pose. A heading or
        position error of the walk that the estimate sees is corrected by the next step.
        The touchdown errors are measured against ``feet`` (:attr:`Touchdown.planned`).
        """
        pattern = self.pattern
        if pattern is None:
            raise ValueError("retarget needs a walk under way (start_walk)")
        if not 2 <= index <= len(pattern.feet):
            raise ValueError(f"index must be in [2, {len(pattern.feet)}], got {index!r}")
        landed = pattern.feet[index - 1]
        ex, ey, eyaw = self.foot_estimates[landed.side]
        estimated = Pose2D(ex, ey, eyaw)
        commanded = Pose2D(landed.x, landed.y, landed.yaw)
        mapped = []
        for foot in feet:
            pose = commanded.compose(estimated.between(Pose2D(foot.x, foot.y, foot.yaw)))
            mapped.append(Footstep(pose.x, pose.y, pose.heading, foot.side))
        pattern.replace_from(index, mapped)
        self._planned = {k: f for k, f in self._planned.items() if k < index}
        self._planned.update({index + k: foot for k, foot in enumerate(feet)})

    def tick(self) -> None:
        """Advance one control period."""
        pb = self._pb
        cfg = self.config
        dt = cfg.control_dt
        t = self.time
        pattern = self.pattern
        if pattern is not None:
            horizon = np.arange(self.gains.horizon + 1) * dt + t
            ref = pattern.zmp_reference(horizon)
            swing = pattern.swing_state(t)
            support = swing.support
            self._note_steps(pattern, swing.step)
            if support is not None and self._capture_step(pattern, swing.step, t):
                swing = pattern.swing_state(t)
            feet = swing.feet
        else:
            centre = 0.5 * (self.feet_now["left"].xy + self.feet_now["right"].xy)
            ref = np.repeat(centre[None, :], self.gains.horizon + 1, axis=0)
            feet = self._stand_targets()
            support = None
        com_ref = self.preview.step(ref)
        yaw = wrap(feet["left"][3] + 0.5 * wrap(feet["right"][3] - feet["left"][3]))
        base_pos, rot = self.body.base_pose()
        com = self.body.centre_of_mass(base_pos)
        self._com_seen = com[:2].copy()
        pelvis_xy = com_ref - (com[:2] - base_pos[:2])
        tilt = np.eye(3)
        if cfg.stabiliser:
            local = rot_z(-yaw) @ rot
            roll = math.atan2(local[2, 1], local[2, 2])
            pitch = math.atan2(-local[2, 0], math.hypot(local[2, 1], local[2, 2]))
            now = np.array([roll, pitch])
            rate = (now - self._tilt_prev) / dt
            self._tilt_prev = now
            corr = cfg.attitude_gain * now + cfg.rate_gain * rate
            tilt = rot_x(float(corr[0])) @ rot_y(float(corr[1]))
            pelvis_xy = pelvis_xy + cfg.com_gain * (com_ref - com[:2])
        targets = self._solve_legs(pelvis_xy, yaw, feet, tilt)
        velocities = (targets - self._targets_prev) / dt
        self._targets_prev = targets
        commanded = targets + self.joint_bias + self.rng.normal(0.0, self.noise.joint_std, 12)
        kp = np.full(12, cfg.position_gain)
        kd = np.full(12, cfg.velocity_gain)
        if support is not None:
            k = 0 if support == "right" else 6  # the swinging leg
            kp[k : k + 6] = cfg.swing_position_gain
            kd[k : k + 6] = cfg.swing_velocity_gain
        self.body.set_joint_targets(commanded, velocities, kp, kd)
        for _ in range(cfg.control_substeps):
            pb.stepSimulation(physicsClientId=self.client)
        self.time = t + dt
        self.log.sim_time = self.time
        pos, rot = self.body.base_pose()
        self.log.base.append((self.time, float(pos[0]), float(pos[1]), _yaw_of(rot)))
        zmp = self.measured_zmp()
        if zmp is not None:
            depth = hull_depth(zmp[1], zmp[0])
            self.log.zmp.append((self.time, float(zmp[0][0]), float(zmp[0][1]), depth))

    def _capture_step(self, pattern: WalkPattern, step: int, t: float) -> bool:
        """Move the footstep of swing ``step`` sideways by :attr:`ControllerConfig.capture_gain`
        of the measured CoM's sideways offset from the pattern's; False when it is not moved
        (no gain, or the foot is already landing vertically)."""
        cfg = self.config
        timing = self.timing
        swing_time = timing.period - timing.double_support
        into_swing = t - pattern.step_start(step) - timing.double_support
        if cfg.capture_gain <= 0.0 or into_swing > (1.0 - timing.vertical_fraction) * swing_time:
            return False
        if self._com_seen is None:
            return False
        target = self._capture_base.get(step)
        if target is None:
            target = pattern.feet[step]
            self._capture_base = {step: target}
        support = pattern.feet[step - 1]
        # the CoM relative to the support foot, measured (from the foot where it stands)
        # against the pattern's (from the foot where it was commanded), across the foot
        foot_pos, foot_rot = self.body.foot_pose(support.side)
        measured = rot_z(-_yaw_of(foot_rot))[:2, :2] @ (self._com_seen - foot_pos[:2])
        planned = rot_z(-support.yaw)[:2, :2] @ (self.preview.com - support.xy)
        lateral = float(measured[1] - planned[1])
        across = np.array([-math.sin(support.yaw), math.cos(support.yaw)])
        outward = 1.0 if target.side == "left" else -1.0
        sz = self.size
        shift = cfg.capture_gain * lateral * outward
        gap = max(0.0, sz.hip_width - sz.foot_width)
        inward = min(cfg.capture_limit * sz.hip_width, 0.5 * gap)
        shift = outward * min(max(shift, -inward), cfg.capture_limit * sz.hip_width)
        moved = Footstep(
            target.x + shift * across[0], target.y + shift * across[1], target.yaw, target.side
        )
        pattern.replace_from(step, [moved, *pattern.feet[step + 1 :]])
        return True

    def _note_steps(self, pattern: WalkPattern, step: int) -> None:
        """Record the touchdown of every step that ended since the last tick."""
        while self._last_step < step:
            j = self._last_step
            if j >= 2:
                target = pattern.feet[j]
                planned = self._planned.get(j, target)
                support = pattern.feet[j - 1]
                pos, rot = self.body.foot_pose(target.side)
                sup_pos, sup_rot = self.body.foot_pose(support.side)
                err = float(np.hypot(pos[0] - planned.x, pos[1] - planned.y))
                yaw_err = abs(wrap(_yaw_of(rot) - planned.yaw))
                sup_yaw = _yaw_of(sup_rot)
                actual_rel = rot_z(-sup_yaw)[:2, :2] @ (pos[:2] - sup_pos[:2])
                planned_rel = rot_z(-support.yaw)[:2, :2] @ (target.xy - support.xy)
                step_err = float(np.linalg.norm(actual_rel - planned_rel))
                step_yaw_err = abs(
                    wrap(wrap(_yaw_of(rot) - sup_yaw) - wrap(target.yaw - support.yaw))
                )
                self.log.touchdowns.append(
                    Touchdown(j, target, err, yaw_err, step_err, step_yaw_err, planned)
                )
                self.feet_now[target.side] = target
                self._estimate_landing(support.side, target.side)
            self._last_step = j + 1

    def imu_yaw(self) -> float:
        """The IMU's heading: the true torso yaw plus the integrated gyro bias."""
        _, rot = self.body.base_pose()
        return wrap(_yaw_of(rot) + self.gyro_bias * self.time)

    def _estimate_landing(self, support: str, landed: str) -> None:
        """Leg odometry: the landed foot's pose from the support foot's estimate.

        The offset between the feet comes from the leg kinematics (their relative pose
        depends only on the joint angles). Each foot's yaw is the IMU heading plus its
        kinematic yaw relative to the torso, read now: a support foot that turned on the
        ground since it landed is seen by the IMU, and the offset is turned with it. A
        support foot that slid is not seen.
        """
        sx, sy, _ = self.foot_estimates[support]
        sup_pos, sup_rot = self.body.foot_pose(support)
        pos, rot = self.body.foot_pose(landed)
        _, base_rot = self.body.base_pose()
        heading = self.imu_yaw() - _yaw_of(base_rot)
        sup_yaw = wrap(heading + _yaw_of(sup_rot))
        rel = rot_z(-_yaw_of(sup_rot))[:2, :2] @ (pos[:2] - sup_pos[:2])
        xy = np.array([sx, sy]) + rot_z(sup_yaw)[:2, :2] @ rel
        self.foot_estimates[support] = (sx, sy, sup_yaw)
        self.foot_estimates[landed] = (float(xy[0]), float(xy[1]), wrap(heading + _yaw_of(rot)))

    def estimated_body(self) -> tuple[float, float, float]:
        """Estimated body pose ``(x, y, yaw)``: midway between the estimated feet."""
        lx, ly, lyaw = self.foot_estimates["left"]
        rx, ry, ryaw = self.foot_estimates["right"]
        return 0.5 * (lx + rx), 0.5 * (ly + ry), wrap(lyaw + 0.5 * wrap(ryaw - lyaw))

    def run(self, duration: float, on_tick: Callable[[Walker], None] | None = None) -> WalkLog:
        """Tick for ``duration`` simulated seconds or until the body falls."""
        n = int(round(duration / self.config.control_dt))
        for _ in range(n):
            self.tick()
            if on_tick is not None:
                on_tick(self)
            if self.fallen():
                self.log.fell = True
                self.log.fall_time = self.time
                break
        return self.log

    def walk(self, feet: list[Footstep], settle: float = 0.5, follow: bool = True) -> WalkLog:
        """Walk ``feet`` (world frame) from standing and stand ``settle`` seconds after the
        last step.

        With ``follow`` the footsteps not yet begun are re-targeted after every touchdown
        (:meth:`retarget`), so that the feet land where ``feet`` puts them on the ground as
        far as the estimated pose tells; without it they are walked as planned relative to
        one another, and every slip of the body stays in the walk.
        """
        pattern = self.start_walk(feet)
        plan = list(pattern.feet)
        landed = len(self.log.touchdowns)

        def correct(walker: Walker) -> None:
            nonlocal landed
            if len(walker.log.touchdowns) > landed:
                landed = len(walker.log.touchdowns)
                index = walker.log.touchdowns[-1].index + 1
                if index < len(plan):
                    walker.retarget(index, plan[index:])

        return self.run(pattern.end_time - self.time + settle, correct if follow else None)
