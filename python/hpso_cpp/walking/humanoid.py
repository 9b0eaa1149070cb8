"""A kinematic humanoid body posed from a walk cycle along a sequence of steps.

The body is PyBullet's bundled DeepMimic humanoid (``pybullet_data/humanoid/humanoid.urdf``):
15 links of spheres, capsules and boxes (pelvis, chest, head, upper and lower legs, feet,
upper and lower arms, hands). The file is Y-up with the walking direction along +x; it is
loaded rotated a quarter turn about x so that it stands on the world's z = 0 floor, and with
``globalScaling`` chosen so that the standing body is as tall as the preset's robot
(:data:`BODY_HEIGHTS`; the scaling shrinks geometry, not mass, which no query here uses).

Posing. Nothing is simulated: at every tick the base is placed with
``resetBasePositionAndOrientation`` and the joints with ``resetJointStatesMultiDof`` (the
spherical hips, ankles, shoulders, chest and neck take quaternions, the knees and elbows an
angle). The joint angles come from the bundled motion-capture walk
``pybullet_data/data/motions/humanoid3d_walk.txt`` (:class:`WalkCycle`; its quaternions are
stored ``w, x, y, z`` and converted to PyBullet's ``x, y, z, w``). One robot step plays half
a cycle. Humanoid robots take far shorter steps than the captured person, so the cycle's
joint rotations are shrunk towards the standing pose by the ratio of the robot's step to
the cycle's natural step (never below :data:`MIN_AMPLITUDE`, so the feet still lift); the
pelvis height is set from a table so that the lower foot rests on the floor. The body's
centre follows the step poses, interpolated linearly between the pose before and after each
step (:func:`body_trajectory`).

Physically simulating this body without a trained balance controller makes it collapse in
well under a second (``tools/bench_walking.py`` measures it), so the validator is kinematic:
it checks the volume the walking body sweeps and the gait's limits, not its balance (falls
are drawn by the gait model instead).

Sizes. The captured arms swing slightly sideways; played as captured they would reach 27 cm
from the centre line of a 1.2 m body, more than the adult planner's half safety width of
20 cm. The shoulders therefore keep only the swing in the walking plane, and the 1.2 m adult
body reaches at most about 19 cm from its centre line (the kid body at 0.6 m about 9.4 cm,
inside 12.5 cm); below the 30 cm obstacle height only the legs and feet reach out, about
15 cm with the adult preset's 20 cm foot separation and its short steps.
``tests/test_walking_world.py`` measures these figures and checks them against the planner's
safety widths.
"""

from __future__ import annotations

import functools
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any, Protocol

import numpy as np
import numpy.typing as npt

from hpso_cpp.walking.quaternions import _normalised, _qmul, _qpow, _qyaw, _twist_about_z
from hpso_cpp.walking.world import field_to_world, import_pybullet, quiet_native_output

__all__ = [
    "BODY_HEIGHTS",
    "MIN_AMPLITUDE",
    "BodyTrajectory",
    "Humanoid",
    "WalkCycle",
    "body_trajectory",
    "humanoid_urdf_path",
    "load_walk_cycle",
    "walk_cycle_path",
]

#: Standing height (metres) of the body for each gait preset: an adult-size robot of the
#: rules' lower range (80 - 180 cm; the body's lateral reach must stay inside the planner's
#: half safety width, see ``BENCHMARKS.md``) and a kid-size robot at the 60 cm limit.
BODY_HEIGHTS: Mapping[str, float] = MappingProxyType({"adult": 1.20, "kid": 0.60})

#: Smallest fraction of the captured joint motion played, however short the step.
MIN_AMPLITUDE = 0.3

# Joint layout of humanoid.urdf and of one frame of the DeepMimic motion file.
_SPHERICAL = ("chest", "neck", "right_hip", "right_ankle", "right_shoulder", "left_hip",
              "left_ankle", "left_shoulder")  # fmt: skip
#: Joints whose captured rotation is reduced to its swing in the walking plane: the arms swing
#: forwards and backwards but are never lifted sideways, which keeps the hands inside the
#: planner's safety band (the captured arms reach 27 cm from the centre line of a 1.2 m body).
_SAGITTAL_ONLY = frozenset({"right_shoulder", "left_shoulder"})
_REVOLUTE = ("right_knee", "right_elbow", "left_knee", "left_elbow")
_JOINT_INDEX = MappingProxyType({
    "chest": 1, "neck": 2, "right_hip": 3, "right_knee": 4, "right_ankle": 5,
    "right_shoulder": 6, "right_elbow": 7, "left_hip": 9, "left_knee": 10, "left_ankle": 11,
    "left_shoulder": 12, "left_elbow": 13,
})  # fmt: skip
_FRAME_OFFSET = MappingProxyType({
    "chest": 8, "neck": 12, "right_hip": 16, "right_knee": 20, "right_ankle": 21,
    "right_shoulder": 25, "right_elbow": 29, "left_hip": 30, "left_knee": 34,
    "left_ankle": 35, "left_shoulder": 39, "left_elbow": 43,
})  # fmt: skip
_FRAME_SIZE = 44
_FOOT_LINKS = (5, 11)  # right_ankle, left_ankle
#: Foot collision box of humanoid.urdf in its link frame (unit scale): centre, half extents.
_FOOT_BOX_HALF = np.array([0.354, 0.11, 0.18])
_CLIP_SCALE = 0.25  # the DeepMimic clips are recorded for the body at globalScaling 0.25
_TABLE_AMPLITUDES = np.linspace(0.0, 1.0, 6)
# Quarter turn about x: the URDF's +y (up) becomes +z.
_Y_UP_TO_Z_UP = np.array([math.sin(math.pi / 4), 0.0, 0.0, math.cos(math.pi / 4)])


def humanoid_urdf_path() -> Path:
    """Path of PyBullet's bundled DeepMimic ``humanoid/humanoid.urdf``."""
    import pybullet_data

    return Path(pybullet_data.getDataPath()) / "humanoid" / "humanoid.urdf"


def walk_cycle_path() -> Path:
    """Path of the bundled walk clip ``data/motions/humanoid3d_walk.txt`` (in pybullet_data)."""
    import pybullet_data

    return Path(pybullet_data.getDataPath()) / "data" / "motions" / "humanoid3d_walk.txt"


# --------------------------------------------------------------------------------------------
# the walk cycle


@dataclass(frozen=True, eq=False)
class WalkCycle:
    """A looping motion-capture walk in the DeepMimic layout, quaternions ``x, y, z, w``.

    Attributes
    ----------
    period : float
        Duration of one cycle (two steps), seconds.
    root_positions : numpy.ndarray
        ``(F, 3)`` pelvis positions in the clip's Y-up frame (x forward, z lateral) at
        globalScaling 0.25; frame ``F - 1`` closes the loop.
    root_rotations : numpy.ndarray
        ``(F, 4)`` pelvis orientations.
    rotations : Mapping of str to numpy.ndarray
        ``(F, 4)`` per spherical joint.
    angles : Mapping of str to numpy.ndarray
        ``(F,)`` per revolute joint (knees, elbows), radians.
    """

    period: float
    root_positions: npt.NDArray[np.float64]
    root_rotations: npt.NDArray[np.float64]
    rotations: Mapping[str, npt.NDArray[np.float64]]
    angles: Mapping[str, npt.NDArray[np.float64]]

    @property
    def frames(self) -> int:
        """Number of key frames ``F`` (the last one closes the loop)."""
        return int(self.root_positions.shape[0])

    @property
    def stride(self) -> float:
        """Forward travel of the pelvis over one cycle at globalScaling 0.25, metres."""
        return float(self.root_positions[-1, 0] - self.root_positions[0, 0])

    @property
    def step_start_phase(self) -> float:
        """Cycle phase in ``[0, 1)`` at which a step starts: the left leg straightest (it has
        just landed), so the right leg swings first."""
        return float(np.argmax(self.angles["left_knee"][:-1])) / (self.frames - 1)

    def sample(self, phase: npt.ArrayLike) -> dict[str, npt.NDArray[np.float64]]:
        """Interpolate the cycle at phases (fractions of a cycle, wrapped into ``[0, 1)``).

        Returns
        -------
        dict
            ``"root_offset"`` ``(T, 3)``: pelvis position minus the cycle's steady forward
            progress (Y-up clip frame, scaling 0.25); ``"root_rotation"`` ``(T, 4)``; one
            ``(T, 4)`` entry per spherical joint and one ``(T,)`` entry per revolute joint.
        """
        u = np.mod(np.asarray(phase, dtype=np.float64).reshape(-1), 1.0)
        s = u * (self.frames - 1)
        i = np.minimum(np.floor(s).astype(np.int64), self.frames - 2)
        t = (s - i)[:, None]

        def lerp(values: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
            a, b = values[i], values[i + 1]
            if values.ndim == 1:
                return np.asarray(a + (b - a) * t[:, 0], dtype=np.float64)
            return np.asarray(a + (b - a) * t, dtype=np.float64)

        def qlerp(values: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
            a, b = values[i], values[i + 1]
            b = np.where(np.sum(a * b, axis=-1, keepdims=True) < 0.0, -b, b)
            return _normalised(a + (b - a) * t)

        start, end = self.root_positions[0], self.root_positions[-1]
        out: dict[str, npt.NDArray[np.float64]] = {
            "root_offset": lerp(self.root_positions) - (start + (end - start) * u[:, None]),
            "root_rotation": qlerp(self.root_rotations),
        }
        for name, rotation in self.rotations.items():
            out[name] = qlerp(rotation)
        for name, angle in self.angles.items():
            out[name] = lerp(angle)
        return out


def load_walk_cycle(path: str | Path | None = None) -> WalkCycle:
    """Parse a DeepMimic motion file (default: the bundled ``humanoid3d_walk.txt``).

    Raises
    ------
    FileNotFoundError
        If the file does not exist.
    ValueError
        If it is not a looping DeepMimic clip of 44-number frames.
    """
    file = walk_cycle_path() if path is None else Path(path)
    if not file.is_file():
        raise FileNotFoundError(f"motion file not found: {file}")
    return _parse_cycle(str(file))


@functools.lru_cache(maxsize=4)
def _parse_cycle(file: str) -> WalkCycle:
    try:
        data = json.loads(Path(file).read_text())
        frames = np.asarray(data["Frames"], dtype=np.float64)
    except (ValueError, KeyError, TypeError) as error:
        raise ValueError(f"{file}: not a DeepMimic motion file: {error}") from error
    if frames.ndim != 2 or frames.shape[1] != _FRAME_SIZE or frames.shape[0] < 3:
        raise ValueError(f"{file}: expected F x {_FRAME_SIZE} frames, got {frames.shape}")
    if not np.isfinite(frames).all():
        raise ValueError(f"{file}: frames hold non-finite numbers")

    def wxyz_to_xyzw(column: int) -> npt.NDArray[np.float64]:
        q = frames[:, column : column + 4]
        return _normalised(np.concatenate([q[:, 1:], q[:, :1]], axis=1))

    rotations = {name: wxyz_to_xyzw(_FRAME_OFFSET[name]) for name in _SPHERICAL}
    angles = {name: frames[:, _FRAME_OFFSET[name]].copy() for name in _REVOLUTE}
    return WalkCycle(
        period=float(frames[:-1, 0].sum()),
        root_positions=frames[:, 1:4].copy(),
        root_rotations=wxyz_to_xyzw(4),
        rotations=MappingProxyType(rotations),
        angles=MappingProxyType(angles),
    )


# --------------------------------------------------------------------------------------------
# the body trajectory


class _PoseLike(Protocol):
    @property
    def x(self) -> float: ...
    @property
    def y(self) -> float: ...
    @property
    def heading(self) -> float: ...


class _StepLike(Protocol):
    @property
    def pose_before(self) -> _PoseLike: ...
    @property
    def pose_after(self) -> _PoseLike: ...


@dataclass(frozen=True, eq=False)
class BodyTrajectory:
    """The body's centre, heading and gait phase at every tick of a trial.

    Attributes
    ----------
    times : numpy.ndarray
        ``(T,)`` seconds since the start; ticks are ``1 / tick_hz`` apart.
    centres : numpy.ndarray
        ``(T, 2)`` body centre in field coordinates (metres, y down).
    headings : numpy.ndarray
        ``(T,)`` heading in the field frame, radians.
    steps : numpy.ndarray
        ``(T,)`` index of the step being taken at each tick.
    step_fraction : numpy.ndarray
        ``(T,)`` progress through that step, ``[0, 1)``.
    step_lengths : numpy.ndarray
        ``(T,)`` horizontal length of that step, metres.
    """

    times: npt.NDArray[np.float64]
    centres: npt.NDArray[np.float64]
    headings: npt.NDArray[np.float64]
    steps: npt.NDArray[np.int64]
    step_fraction: npt.NDArray[np.float64]
    step_lengths: npt.NDArray[np.float64]

    def __len__(self) -> int:
        return int(self.times.shape[0])


def body_trajectory(
    steps: Sequence[_StepLike], step_period: float, tick_hz: float
) -> BodyTrajectory:
    """Sample the body's centre between the step poses at ``tick_hz``.

    Each step lasts ``step_period``; during it the centre moves linearly from the step's
    ``pose_before`` to its ``pose_after`` and the heading turns the shorter way. A final
    tick at the end of the last step holds the last pose.

    Raises
    ------
    ValueError
        If there are no steps, or the period or rate is not positive.
    """
    if len(steps) == 0:
        raise ValueError("at least one step is needed")
    if not (math.isfinite(step_period) and step_period > 0.0):
        raise ValueError(f"step_period must be positive, got {step_period}")
    if not (math.isfinite(tick_hz) and tick_hz > 0.0):
        raise ValueError(f"tick_hz must be positive, got {tick_hz}")
    before = np.array([[s.pose_before.x, s.pose_before.y, s.pose_before.heading] for s in steps])
    after = np.array([[s.pose_after.x, s.pose_after.y, s.pose_after.heading] for s in steps])
    total = len(steps) * step_period
    count = int(math.floor(total * tick_hz + 1e-9)) + 1
    times = np.arange(count, dtype=np.float64) / tick_hz
    position = np.minimum(times / step_period, len(steps) - 1e-12)
    index = np.floor(position).astype(np.int64)
    fraction = position - index
    fraction[-1] = 1.0 if times[-1] >= total - 1e-12 else fraction[-1]
    a, b = before[index], after[index]
    turn = np.angle(np.exp(1j * (b[:, 2] - a[:, 2])))
    centres = a[:, :2] + (b[:, :2] - a[:, :2]) * fraction[:, None]
    headings = a[:, 2] + turn * fraction
    lengths = np.hypot(*(after[:, :2] - before[:, :2]).T)[index]
    return BodyTrajectory(
        times=times,
        centres=centres,
        headings=headings,
        steps=index,
        step_fraction=np.minimum(fraction, 1.0 - 1e-12),
        step_lengths=lengths,
    )


# --------------------------------------------------------------------------------------------
# the body


@functools.lru_cache(maxsize=1)
def _unit_height() -> float:
    """Standing height of humanoid.urdf at globalScaling 1, measured once per process."""
    p = import_pybullet()
    client = p.connect(p.DIRECT)
    try:
        with quiet_native_output():
            body = p.loadURDF(
                str(humanoid_urdf_path()), [0, 0, 0], _Y_UP_TO_Z_UP.tolist(), globalScaling=1.0,
                physicsClientId=client,
            )  # fmt: skip
        low, high = math.inf, -math.inf
        for link in range(-1, p.getNumJoints(body, physicsClientId=client)):
            aabb_min, aabb_max = p.getAABB(body, link, physicsClientId=client)
            low, high = min(low, aabb_min[2]), max(high, aabb_max[2])
        return float(high - low)
    finally:
        p.disconnect(physicsClientId=client)


@dataclass(frozen=True)
class _PoseArrays:
    """Poses of many ticks: base ``(T, 3)`` and ``(T, 4)``, spherical joints ``(T, 8, 4)``
    and revolute joints ``(T, 4, 1)``, in the joint order of :attr:`Humanoid.joint_indices`."""

    base_positions: npt.NDArray[np.float64]
    base_orientations: npt.NDArray[np.float64]
    spherical: npt.NDArray[np.float64]
    revolute: npt.NDArray[np.float64]

    def __len__(self) -> int:
        return int(self.base_positions.shape[0])


class Humanoid:
    """The DeepMimic humanoid loaded into a world and posed kinematically.

    Parameters
    ----------
    client : int
        PyBullet physics client id (e.g. :attr:`FieldWorld.client`).
    height : float
        Standing height in metres; ``globalScaling`` is chosen to match it.
    cycle : WalkCycle, optional
        The walk clip; default the bundled one.
    ignore_bodies : Sequence of int
        Bodies the robot never collides with in PyBullet's broad phase (the floor plane).
    foot_separation : float, optional
        Lateral distance between the foot centres, metres (e.g.
        :attr:`GaitPreset.foot_separation`); the legs are rolled outwards (or inwards) at the
        hips by a constant angle to match it. Default: the body's own (about 0.105 x height).

    Attributes
    ----------
    body_id : int
    scale : float
        The ``globalScaling`` used.
    natural_step : float
        Length of one step of the clip at this scale, metres (half the cycle's stride).
    foot_links : tuple of int
        Link indices of the right and left foot.
    """

    def __init__(
        self,
        client: int,
        height: float,
        cycle: WalkCycle | None = None,
        ignore_bodies: Sequence[int] = (),
        foot_separation: float | None = None,
    ) -> None:
        height = float(height)
        if not (math.isfinite(height) and 0.1 <= height <= 3.0):
            raise ValueError(f"height must be between 0.1 and 3.0 m, got {height}")
        self.p = import_pybullet()
        self.client = int(client)
        self.cycle = load_walk_cycle() if cycle is None else cycle
        self.height = height
        self.scale = height / _unit_height()
        self.natural_step = 0.5 * self.cycle.stride * self.scale / _CLIP_SCALE
        self.foot_links = _FOOT_LINKS
        with quiet_native_output():
            self.body_id = int(
                self.p.loadURDF(
                    str(humanoid_urdf_path()),
                    [0.0, 0.0, 1.0],
                    _Y_UP_TO_Z_UP.tolist(),
                    globalScaling=self.scale,
                    flags=self.p.URDF_MAINTAIN_LINK_ORDER,
                    physicsClientId=self.client,
                )
            )
        self.links = tuple(range(-1, self.p.getNumJoints(self.body_id, physicsClientId=client)))
        for other in ignore_bodies:
            for link in self.links:
                self.p.setCollisionFilterPair(
                    self.body_id, int(other), link, -1, 0, physicsClientId=self.client
                )
        for link in self.links:
            self.p.changeVisualShape(
                self.body_id, link, rgbaColor=[0.30, 0.30, 0.36, 1.0], physicsClientId=self.client
            )
        self.joint_indices = [_JOINT_INDEX[name] for name in (*_SPHERICAL, *_REVOLUTE)]
        self.hip_roll = 0.0
        self._pelvis_table = np.zeros((self.cycle.frames - 1, len(_TABLE_AMPLITUDES)))
        self.natural_foot_separation, leg_length = self._rest_feet()
        self.foot_separation = self.natural_foot_separation
        if foot_separation is not None:
            target = float(foot_separation)
            if not (math.isfinite(target) and 0.0 < target < 0.5 * height):
                raise ValueError(
                    f"foot_separation must be in (0, height / 2) m, got {foot_separation!r}"
                )
            self.hip_roll = math.atan2(0.5 * (target - self.natural_foot_separation), leg_length)
            self.foot_separation = self._rest_feet()[0]
        self._pelvis_table = self._measure_pelvis_heights()

    def _rest_feet(self) -> tuple[float, float]:
        """Foot-centre separation and hip-to-foot height in the standing pose, metres."""
        self.pose([0.0, 0.0], 0.0, 0.0, 0.0)
        feet = self.foot_corners().mean(axis=1)
        hips = [
            self.p.getLinkState(self.body_id, link, physicsClientId=self.client)[4]
            for link in (_JOINT_INDEX["right_hip"], _JOINT_INDEX["left_hip"])
        ]
        leg = float(np.mean([hip[2] for hip in hips]) - feet[:, 2].mean())
        return float(abs(feet[0, 1] - feet[1, 1])), leg

    # ----------------------------------------------------------------------------------------
    # poses

    def amplitudes(self, step_lengths: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Fraction of the captured joint motion played for steps of these lengths."""
        lengths = np.asarray(step_lengths, dtype=np.float64)
        result: npt.NDArray[np.float64] = np.clip(lengths / self.natural_step, MIN_AMPLITUDE, 1.0)
        return result

    def _joint_pose(
        self, phase: npt.NDArray[np.float64], amplitude: npt.NDArray[np.float64]
    ) -> tuple[dict[str, npt.NDArray[np.float64]], npt.NDArray[np.float64]]:
        """Shrunk joint values and pelvis orientation (clip frame) at phases/amplitudes."""
        sample = self.cycle.sample(phase)
        joints: dict[str, npt.NDArray[np.float64]] = {}
        for name in _SPHERICAL:
            rotation = sample[name]
            if name in _SAGITTAL_ONLY:
                rotation = _twist_about_z(rotation)
            joints[name] = _qpow(rotation, amplitude)
        if self.hip_roll != 0.0:
            # Roll each leg outwards about the forward axis (the clip's x): the right hip
            # (clip +z side) by -roll, the left by +roll.
            half = 0.5 * self.hip_roll
            for name, sign in (("right_hip", -1.0), ("left_hip", 1.0)):
                roll = np.array([math.sin(sign * half), 0.0, 0.0, math.cos(sign * half)])
                joints[name] = _qmul(np.broadcast_to(roll, joints[name].shape), joints[name])
        for name in _REVOLUTE:
            joints[name] = sample[name] * amplitude
        root = _qpow(sample["root_rotation"], amplitude)
        root_offset = sample["root_offset"] * amplitude[:, None] * (self.scale / _CLIP_SCALE)
        joints["root_offset"] = root_offset
        return joints, root

    def pose_arrays(
        self,
        centres: npt.ArrayLike,
        headings: npt.ArrayLike,
        phases: npt.ArrayLike,
        amplitudes: npt.ArrayLike,
    ) -> _PoseArrays:
        """Base poses and joint values for many ticks at once (lists ready for PyBullet).

        Parameters
        ----------
        centres : array_like
            ``(T, 2)`` body centres in field coordinates (metres, y down).
        headings : array_like
            ``(T,)`` field headings, radians.
        phases : array_like
            ``(T,)`` cycle phases (fractions of a cycle).
        amplitudes : array_like
            ``(T,)`` fractions of the captured joint motion, ``[0, 1]``.
        """
        c = np.asarray(centres, dtype=np.float64).reshape(-1, 2)
        h = np.asarray(headings, dtype=np.float64).reshape(-1)
        u = np.asarray(phases, dtype=np.float64).reshape(-1)
        a = np.asarray(amplitudes, dtype=np.float64).reshape(-1)
        if not (len(c) == len(h) == len(u) == len(a)):
            raise ValueError("centres, headings, phases and amplitudes must have equal lengths")
        joints, root = self._joint_pose(u, a)
        yaw = _qyaw(-h)  # the world's Y axis is the field's -y: headings change sign
        orientation = _qmul(yaw, _qmul(np.broadcast_to(_Y_UP_TO_Z_UP, root.shape), root))
        offset = joints.pop("root_offset")
        # Clip offsets: x forward, z lateral (to the right of a Y-up walker: world -Y).
        forward, lateral = offset[:, 0], -offset[:, 2]
        world = field_to_world(c)
        cos, sin = np.cos(-h), np.sin(-h)
        base = np.empty((len(c), 3))
        base[:, 0] = world[:, 0] + cos * forward - sin * lateral
        base[:, 1] = world[:, 1] + sin * forward + cos * lateral
        base[:, 2] = self._pelvis_height(u, a)
        spherical = np.stack([joints[name] for name in _SPHERICAL], axis=1)
        revolute = np.stack([joints[name] for name in _REVOLUTE], axis=1)[:, :, None]
        return _PoseArrays(base, _normalised(orientation), spherical, revolute)

    def apply(self, poses: _PoseArrays, tick: int) -> None:
        """Place the body in the pose of one tick of :meth:`pose_arrays`."""
        p = self.p
        p.resetBasePositionAndOrientation(
            self.body_id,
            poses.base_positions[tick].tolist(),
            poses.base_orientations[tick].tolist(),
            physicsClientId=self.client,
        )
        p.resetJointStatesMultiDof(
            self.body_id,
            self.joint_indices,
            poses.spherical[tick].tolist() + poses.revolute[tick].tolist(),
            physicsClientId=self.client,
        )

    def pose(self, centre: Sequence[float], heading: float, phase: float, amplitude: float) -> None:
        """Place the body at one field pose and gait phase."""
        poses = self.pose_arrays([centre], [heading], [phase], [amplitude])
        self.apply(poses, 0)

    # ----------------------------------------------------------------------------------------
    # measurements

    def foot_corners(self) -> npt.NDArray[np.float64]:
        """World corners ``(2, 8, 3)`` of the right and left foot boxes in the current pose."""
        p = self.p
        corners = []
        signs = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        local = signs * _FOOT_BOX_HALF * self.scale
        for link in self.foot_links:
            state = p.getLinkState(
                self.body_id, link, computeForwardKinematics=True, physicsClientId=self.client
            )
            position, orientation = np.array(state[0]), state[1]
            rotation = np.array(p.getMatrixFromQuaternion(orientation)).reshape(3, 3)
            corners.append(position + local @ rotation.T)
        return np.array(corners)

    def link_aabbs(self) -> npt.NDArray[np.float64]:
        """``(L, 2, 3)`` world AABBs (min, max) of every link in the current pose; PyBullet
        pads them by the collision margin, so they slightly over-estimate the body."""
        p = self.p
        return np.array(
            [p.getAABB(self.body_id, link, physicsClientId=self.client) for link in self.links]
        )

    def _measure_pelvis_heights(self) -> npt.NDArray[np.float64]:
        """Table ``(frames - 1, amplitudes)``: pelvis height that puts the lower sole on z=0."""
        frames = self.cycle.frames - 1
        phases = np.repeat(np.arange(frames) / frames, len(_TABLE_AMPLITUDES))
        amps = np.tile(_TABLE_AMPLITUDES, frames)
        self._pelvis_table = np.zeros((frames, len(_TABLE_AMPLITUDES)))
        poses = self.pose_arrays(np.zeros((len(phases), 2)), np.zeros(len(phases)), phases, amps)
        table = np.empty(len(phases))
        for tick in range(len(phases)):
            self.apply(poses, tick)
            table[tick] = -float(self.foot_corners()[..., 2].min())
        return table.reshape(frames, len(_TABLE_AMPLITUDES))

    def _pelvis_height(
        self, phase: npt.NDArray[np.float64], amplitude: npt.NDArray[np.float64]
    ) -> npt.NDArray[np.float64]:
        table = self._pelvis_table
        frames = table.shape[0]
        s = np.mod(phase, 1.0) * frames
        i0 = np.floor(s).astype(np.int64) % frames
        i1 = (i0 + 1) % frames
        t = s - np.floor(s)
        a = np.clip(amplitude, 0.0, 1.0) * (len(_TABLE_AMPLITUDES) - 1)
        j0 = np.minimum(np.floor(a).astype(np.int64), len(_TABLE_AMPLITUDES) - 2)
        v = a - j0
        top = table[i0, j0] * (1 - v) + table[i0, j0 + 1] * v
        bottom = table[i1, j0] * (1 - v) + table[i1, j0 + 1] * v
        result: npt.NDArray[np.float64] = top * (1 - t) + bottom * t
        return result

    def reach(self, amplitudes: Sequence[float] = (1.0,), samples: int = 76) -> dict[str, float]:
        """Measure how far the walking body extends from its centre (heading along +x).

        The body walks the cycle in place (centre at the origin) at each amplitude. At
        ``samples`` phases per amplitude PyBullet's exact distance query measures the gap to
        two long thin probe boxes on either side of the centre line, which gives the lateral
        reach exactly; the horizontal radius comes from the links' padded AABBs (an upper
        bound). The probes are removed afterwards.

        Returns
        -------
        dict
            ``"lateral"``: largest distance of any part of the body from the centre line
            (either side), ``"radius"``: upper bound of the horizontal distance from the
            centre, ``"height"``: highest AABB point, all metres.
        """
        p = self.p
        offset, half = 2.0, 0.01
        shape = p.createCollisionShape(
            p.GEOM_BOX, halfExtents=[10.0, half, 5.0], physicsClientId=self.client
        )
        probes = [
            p.createMultiBody(0.0, shape, -1, [0.0, side * (offset + half), 0.0],
                              physicsClientId=self.client)
            for side in (-1.0, 1.0)
        ]  # fmt: skip
        lateral = radius = top = 0.0
        try:
            for amplitude in amplitudes:
                phases = np.arange(samples) / samples
                poses = self.pose_arrays(
                    np.zeros((samples, 2)), np.zeros(samples), phases, np.full(samples, amplitude)
                )
                for tick in range(samples):
                    self.apply(poses, tick)
                    for probe in probes:
                        points = p.getClosestPoints(
                            self.body_id, probe, 2.0 * offset, physicsClientId=self.client
                        )
                        gap = min(point[8] for point in points)
                        lateral = max(lateral, offset - float(gap))
                    boxes = self.link_aabbs()
                    corners_x = np.abs(boxes[:, :, 0]).max(axis=1)
                    corners_y = np.abs(boxes[:, :, 1]).max(axis=1)
                    radius = max(radius, float(np.hypot(corners_x, corners_y).max()))
                    top = max(top, float(boxes[:, 1, 2].max()))
        finally:
            for probe in probes:
                p.removeBody(probe, physicsClientId=self.client)
        return {"lateral": lateral, "radius": radius, "height": top}

    def info(self) -> dict[str, Any]:
        """Size figures of the body (for reports)."""
        return {
            "height_m": self.height,
            "global_scaling": self.scale,
            "natural_step_m": self.natural_step,
            "foot_separation_m": self.foot_separation,
            "hip_roll_deg": math.degrees(self.hip_roll),
        }
