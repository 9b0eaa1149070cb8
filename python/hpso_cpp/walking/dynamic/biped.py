"""A 12-joint biped built in PyBullet, its size classes and the analytic leg inverse kinematics.

The body is assembled with ``createMultiBody`` from boxes and a sphere, so it needs no mesh or
URDF file. The base link is the pelvis with the trunk, the arms and the head rigidly attached.
Each leg is a chain of six revolute joints whose axes meet in two points, the layout of most
position-controlled humanoids:

``hip_yaw`` (z), ``hip_roll`` (x), ``hip_pitch`` (y) meet at the hip centre; ``knee`` (y);
``ankle_pitch`` (y), ``ankle_roll`` (x) meet at the ankle centre, directly above the middle of
the foot sole.

Frames: PyBullet world, z up, the robot faces +x when its yaw is 0, +y is its left. All lengths
are metres, angles radians, masses kilograms.

Size classes (:data:`BIPED_SIZES`): the adult body is about 1.30 m tall with 0.22 m feet,
the kid body is the adult scaled by 0.45 (0.59 m tall, 0.099 m feet), both inside the robot
height and foot length limits of the FIRA HuroCup rules (kid: height <= 0.60 m, foot <= 0.12 m;
adult: height 0.80-1.80 m, foot <= 0.32 m). Masses scale with the cube of the length scale and
joint torque limits with its fourth power, so the kid is dynamically similar to the adult.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np
import numpy.typing as npt

__all__ = [
    "BIPED_SIZES",
    "JOINTS_PER_LEG",
    "LEG_JOINT_NAMES",
    "BipedBody",
    "BipedSize",
    "biped_size",
    "leg_ik",
    "rot_x",
    "rot_y",
    "rot_z",
]

FloatArray = npt.NDArray[np.float64]

#: Joint names of one leg, from the hip down.
LEG_JOINT_NAMES = ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
JOINTS_PER_LEG = len(LEG_JOINT_NAMES)


@dataclass(frozen=True)
class BipedSize:
    """The dimensions of one biped, metres and kilograms.

    Attributes
    ----------
    name : str
        Size class name.
    scale : float
        Length scale relative to the adult body (1 for the adult).
    thigh, shank : float
        Hip-to-knee and knee-to-ankle lengths.
    hip_width : float
        Lateral distance between the two hip centres (also the feet's nominal separation).
    hip_drop : float
        Height of the pelvis origin above the hip centres.
    ankle_height : float
        Height of the ankle centre above the sole.
    foot_length, foot_width : float
        Size of the sole box.
    trunk_size : tuple of float
        Depth, width and height of the trunk box above the pelvis origin.
    head_radius : float
        Radius of the head sphere on top of the trunk.
    arm_size : tuple of float
        Depth, width and length of each arm box hanging from the shoulders.
    trunk_mass, thigh_mass, shank_mass, foot_mass, joint_link_mass : float
        Masses; the arms and head are part of ``trunk_mass``.
    max_torque : float
        Torque limit of every leg joint, N m.
    """

    name: str
    scale: float
    thigh: float
    shank: float
    hip_width: float
    hip_drop: float
    ankle_height: float
    foot_length: float
    foot_width: float
    trunk_size: tuple[float, float, float]
    head_radius: float
    arm_size: tuple[float, float, float]
    trunk_mass: float
    thigh_mass: float
    shank_mass: float
    foot_mass: float
    joint_link_mass: float
    max_torque: float

    @property
    def height(self) -> float:
        """Standing height with straight legs, sole to the top of the head."""
        return (
            self.ankle_height
            + self.shank
            + self.thigh
            + self.hip_drop
            + self.trunk_size[2]
            + 2.0 * self.head_radius
        )

    @property
    def leg_length(self) -> float:
        """Hip centre to ankle centre with the knee straight."""
        return self.thigh + self.shank

    @property
    def total_mass(self) -> float:
        """Mass of the whole body."""
        leg = self.thigh_mass + self.shank_mass + self.foot_mass + 3.0 * self.joint_link_mass
        return self.trunk_mass + 2.0 * leg


def _scaled(name: str, scale: float) -> BipedSize:
    s = scale
    m = scale**3
    return BipedSize(
        name=name,
        scale=s,
        thigh=0.28 * s,
        shank=0.28 * s,
        hip_width=0.20 * s,
        hip_drop=0.07 * s,
        ankle_height=0.05 * s,
        foot_length=0.22 * s,
        foot_width=0.12 * s,
        trunk_size=(0.16 * s, 0.26 * s, 0.48 * s),
        head_radius=0.07 * s,
        arm_size=(0.07 * s, 0.06 * s, 0.46 * s),
        trunk_mass=24.0 * m,
        thigh_mass=1.5 * m,
        shank_mass=1.0 * m,
        foot_mass=0.6 * m,
        joint_link_mass=0.2 * m,
        max_torque=400.0 * scale**4,
    )


BIPED_SIZES: Mapping[str, BipedSize] = MappingProxyType(
    {"adult": _scaled("adult", 1.0), "kid": _scaled("kid", 0.45)}
)


def biped_size(size: str | BipedSize) -> BipedSize:
    """Return a size class given by name (a key of :data:`BIPED_SIZES`) or as a BipedSize."""
    if isinstance(size, BipedSize):
        return size
    if not isinstance(size, str):
        raise TypeError(f"size must be a str or BipedSize, got {type(size).__name__}")
    if size not in BIPED_SIZES:
        raise ValueError(f"unknown biped size {size!r}; known: {', '.join(sorted(BIPED_SIZES))}")
    return BIPED_SIZES[size]


# --------------------------------------------------------------------------------------------
# rotations and inverse kinematics


def rot_x(angle: float) -> FloatArray:
    """Rotation matrix about x by ``angle`` radians."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle: float) -> FloatArray:
    """Rotation matrix about y by ``angle`` radians."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle: float) -> FloatArray:
    """Rotation matrix about z by ``angle`` radians."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def leg_ik(
    hip: FloatArray,
    body_rotation: FloatArray,
    ankle: FloatArray,
    foot_rotation: FloatArray,
    thigh: float,
    shank: float,
) -> FloatArray:
    """Joint angles of one leg that put the ankle centre and the foot at a given pose.

    The closed form for a leg whose three hip axes (z, x, y) meet in one point and whose two
    ankle axes (y, x) meet in another. A target farther than the straight leg reaches is
    pulled in along the hip-ankle line, so the knee straightens instead of failing.

    Parameters
    ----------
    hip : numpy.ndarray
        World position of the hip centre, shape ``(3,)``.
    body_rotation : numpy.ndarray
        World rotation of the pelvis, ``(3, 3)``.
    ankle : numpy.ndarray
        World position of the ankle centre, ``(3,)``.
    foot_rotation : numpy.ndarray
        World rotation of the foot, ``(3, 3)``.
    thigh, shank : float
        Segment lengths, metres.

    Returns
    -------
    numpy.ndarray
        ``(hip_yaw, hip_roll, hip_pitch, knee, ankle_pitch, ankle_roll)``, radians.
    """
    r = foot_rotation.T @ (hip - ankle)
    dist = float(np.linalg.norm(r))
    reach = (thigh + shank) * 0.9999
    if dist > reach:
        r = r * (reach / dist)
        dist = reach
    cos_knee = (dist * dist - thigh * thigh - shank * shank) / (2.0 * thigh * shank)
    knee = math.acos(min(1.0, max(-1.0, cos_knee)))
    alpha = math.asin(min(1.0, thigh / dist * math.sin(math.pi - knee)))
    ankle_roll = math.atan2(r[1], r[2])
    if ankle_roll > math.pi / 2.0:
        ankle_roll -= math.pi
    elif ankle_roll < -math.pi / 2.0:
        ankle_roll += math.pi
    sign = 1.0 if r[2] >= 0.0 else -1.0
    ankle_pitch = -math.atan2(r[0], sign * math.hypot(r[1], r[2])) - alpha
    rot = body_rotation.T @ foot_rotation @ rot_x(-ankle_roll) @ rot_y(-ankle_pitch - knee)
    hip_yaw = math.atan2(-rot[0, 1], rot[1, 1])
    cz, sz = math.cos(hip_yaw), math.sin(hip_yaw)
    hip_roll = math.atan2(rot[2, 1], -rot[0, 1] * sz + rot[1, 1] * cz)
    hip_pitch = math.atan2(-rot[2, 0], rot[2, 2])
    return np.array([hip_yaw, hip_roll, hip_pitch, knee, ankle_pitch, ankle_roll])


# --------------------------------------------------------------------------------------------
# the PyBullet body


class BipedBody:
    """The biped in one PyBullet client.

    Parameters
    ----------
    client : int
        PyBullet physics client id.
    size : BipedSize or str
        Size class.
    base_position : sequence of float
        Initial world position of the pelvis origin.
    yaw : float
        Initial heading, radians.

    Attributes
    ----------
    body_id : int
        PyBullet body unique id.
    joint_indices : dict
        ``{"left": [...], "right": [...]}`` PyBullet joint indices of each leg, hip first.
    foot_links : dict
        ``{"left": i, "right": j}`` link indices of the feet.
    link_names : list of str
        Name of every link by index (the base is ``"trunk"``, index -1 not listed).
    """

    def __init__(
        self,
        client: int,
        size: BipedSize | str,
        base_position: tuple[float, float, float],
        yaw: float = 0.0,
    ) -> None:
        import pybullet as pb

        self.client = client
        self.size = biped_size(size)
        sz = self.size
        self._pb: Any = pb
        tx, ty, tz = sz.trunk_size
        ax, ay, az = sz.arm_size
        # the base frame sits at the trunk's centre of mass, ``lift`` above the pelvis
        lift = tz * 0.45
        self._lift = lift
        shoulder_z = tz * 0.95 - lift
        arm_y = ty / 2 + ay / 2 + 0.005 * sz.scale
        trunk_shapes = [
            (pb.GEOM_BOX, [tx / 2, ty / 2, tz / 2], [0.0, 0.0, tz / 2 - lift]),
            (pb.GEOM_SPHERE, sz.head_radius, [0.0, 0.0, tz + sz.head_radius - lift]),
            (pb.GEOM_BOX, [ax / 2, ay / 2, az / 2], [0.0, arm_y, shoulder_z - az / 2]),
            (pb.GEOM_BOX, [ax / 2, ay / 2, az / 2], [0.0, -arm_y, shoulder_z - az / 2]),
        ]
        types = [t for t, _, _ in trunk_shapes]
        half = [h if isinstance(h, list) else [0.0, 0.0, 0.0] for _, h, _ in trunk_shapes]
        radii = [h if isinstance(h, float) else 0.0 for _, h, _ in trunk_shapes]
        frames = [p for _, _, p in trunk_shapes]
        trunk_col = pb.createCollisionShapeArray(
            shapeTypes=types,
            halfExtents=half,
            radii=radii,
            collisionFramePositions=frames,
            physicsClientId=client,
        )
        trunk_vis = pb.createVisualShapeArray(
            shapeTypes=types,
            halfExtents=half,
            radii=radii,
            visualFramePositions=frames,
            physicsClientId=client,
        )
        r_small = 0.02 * sz.scale
        small_col = pb.createCollisionShape(pb.GEOM_SPHERE, radius=r_small, physicsClientId=client)
        thigh_w = 0.09 * sz.scale
        thigh_col = pb.createCollisionShape(
            pb.GEOM_BOX,
            halfExtents=[thigh_w / 2, thigh_w / 2, sz.thigh * 0.4],
            collisionFramePosition=[0.0, 0.0, -sz.thigh / 2],
            physicsClientId=client,
        )
        shank_col = pb.createCollisionShape(
            pb.GEOM_BOX,
            halfExtents=[thigh_w / 2, thigh_w / 2, sz.shank * 0.4],
            collisionFramePosition=[0.0, 0.0, -sz.shank / 2],
            physicsClientId=client,
        )
        foot_col = pb.createCollisionShape(
            pb.GEOM_BOX,
            halfExtents=[sz.foot_length / 2, sz.foot_width / 2, sz.ankle_height / 2],
            collisionFramePosition=[0.0, 0.0, -sz.ankle_height / 2],
            physicsClientId=client,
        )
        masses: list[float] = []
        cols: list[int] = []
        positions: list[list[float]] = []
        parents: list[int] = []
        axes: list[list[float]] = []
        com_frames: list[list[float]] = []
        names: list[str] = []
        joint_lists: dict[str, list[int]] = {}
        self.foot_links: dict[str, int] = {}
        for side in ("left", "right"):
            base = len(masses)
            chain: list[tuple[str, float, int, list[float], list[int], list[float]]] = [
                # (name, mass, collision, offset from parent, axis, com)
                (
                    "hip_yaw",
                    sz.joint_link_mass,
                    -1,
                    list(self.hip_offset(side)),
                    [0, 0, 1],
                    [0, 0, 0],
                ),
                ("hip_roll", sz.joint_link_mass, -1, [0.0, 0.0, 0.0], [1, 0, 0], [0, 0, 0]),
                (
                    "hip_pitch",
                    sz.thigh_mass,
                    thigh_col,
                    [0.0, 0.0, 0.0],
                    [0, 1, 0],
                    [0, 0, -sz.thigh / 2],
                ),
                (
                    "knee",
                    sz.shank_mass,
                    shank_col,
                    [0.0, 0.0, -sz.thigh],
                    [0, 1, 0],
                    [0, 0, -sz.shank / 2],
                ),
                (
                    "ankle_pitch",
                    sz.joint_link_mass,
                    -1,
                    [0.0, 0.0, -sz.shank],
                    [0, 1, 0],
                    [0, 0, 0],
                ),
                (
                    "ankle_roll",
                    sz.foot_mass,
                    foot_col,
                    [0.0, 0.0, 0.0],
                    [1, 0, 0],
                    [0, 0, -sz.ankle_height / 2],
                ),
            ]
            ids = []
            for k, (jname, mass, col, offset, axis, com) in enumerate(chain):
                masses.append(mass)
                cols.append(col)
                positions.append(offset)
                parents.append(0 if k == 0 else base + k)  # parent index is 1-based (0 = base)
                axes.append([float(a) for a in axis])
                com_frames.append([float(c) for c in com])
                names.append(f"{side}_{jname}")
                ids.append(base + k)
            joint_lists[side] = ids
            self.foot_links[side] = ids[-1]
        n = len(masses)
        self.body_id: int = pb.createMultiBody(
            baseMass=sz.trunk_mass,
            baseCollisionShapeIndex=trunk_col,
            baseVisualShapeIndex=trunk_vis,
            basePosition=list(base_position),
            baseOrientation=pb.getQuaternionFromEuler([0.0, 0.0, yaw]),
            linkMasses=masses,
            linkCollisionShapeIndices=[c if c >= 0 else small_col for c in cols],
            linkVisualShapeIndices=[-1] * n,
            linkPositions=positions,
            linkOrientations=[[0, 0, 0, 1]] * n,
            linkInertialFramePositions=com_frames,
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * n,
            linkParentIndices=parents,
            linkJointTypes=[pb.JOINT_REVOLUTE] * n,
            linkJointAxis=axes,
            physicsClientId=client,
        )
        self._link_masses = masses
        #: Torque limit of each joint's motor (left leg then right, hip first), N m.
        self.max_forces = [float(sz.max_torque)] * n
        self.joint_indices = joint_lists
        self.link_names = names
        self.all_joints = joint_lists["left"] + joint_lists["right"]
        for j in self.all_joints:
            pb.changeDynamics(
                self.body_id,
                j,
                linearDamping=0.0,
                angularDamping=0.0,
                jointDamping=0.0,
                physicsClientId=client,
            )
        # small joint links must not collide with anything
        for side in ("left", "right"):
            for k in (0, 1, 4):
                pb.setCollisionFilterGroupMask(
                    self.body_id, joint_lists[side][k], 0, 0, physicsClientId=client
                )
        pb.setJointMotorControlArray(
            self.body_id,
            self.all_joints,
            pb.VELOCITY_CONTROL,
            forces=[0.0] * n,
            physicsClientId=client,
        )

    def hip_offset(self, side: str) -> FloatArray:
        """Hip centre in the pelvis frame."""
        sign = 1.0 if side == "left" else -1.0
        return np.array(
            [
                0.0,
                sign * self.size.hip_width / 2,
                -self.size.hip_drop - self.size.trunk_size[2] * 0.45,
            ]
        )

    def set_joint_targets(
        self,
        angles: FloatArray,
        velocities: FloatArray | None = None,
        position_gain: float | FloatArray = 0.3,
        velocity_gain: float | FloatArray = 1.0,
    ) -> None:
        """Command all twelve joint positions and velocities (left leg then right, hip first).

        The gains are PyBullet's motor gains, one for all joints or one per joint.
        """
        pb = self._pb
        n = len(self.all_joints)
        kp = np.broadcast_to(np.asarray(position_gain, dtype=np.float64), (n,))
        kd = np.broadcast_to(np.asarray(velocity_gain, dtype=np.float64), (n,))
        vel = [0.0] * n if velocities is None else [float(v) for v in velocities]
        pb.setJointMotorControlArray(
            self.body_id,
            self.all_joints,
            pb.POSITION_CONTROL,
            targetPositions=[float(a) for a in angles],
            targetVelocities=vel,
            forces=self.max_forces,
            positionGains=[float(k) for k in kp],
            velocityGains=[float(k) for k in kd],
            physicsClientId=self.client,
        )

    def reset_joints(self, angles: FloatArray) -> None:
        """Teleport the joints to ``angles`` (left leg then right) at zero velocity."""
        for j, a in zip(self.all_joints, angles, strict=True):
            self._pb.resetJointState(self.body_id, j, float(a), 0.0, physicsClientId=self.client)

    def joint_angles(self) -> FloatArray:
        """Measured joint angles, left leg then right."""
        states = self._pb.getJointStates(self.body_id, self.all_joints, physicsClientId=self.client)
        return np.array([s[0] for s in states])

    def base_pose(self) -> tuple[FloatArray, FloatArray]:
        """World position of the pelvis origin and its rotation matrix."""
        pos, quat = self._pb.getBasePositionAndOrientation(
            self.body_id, physicsClientId=self.client
        )
        rot = np.array(self._pb.getMatrixFromQuaternion(quat)).reshape(3, 3)
        return np.array(pos), rot

    def foot_pose(self, side: str) -> tuple[FloatArray, FloatArray]:
        """World position of the ankle centre of one foot and the foot's rotation matrix."""
        state = self._pb.getLinkState(
            self.body_id,
            self.foot_links[side],
            computeForwardKinematics=True,
            physicsClientId=self.client,
        )
        rot = np.array(self._pb.getMatrixFromQuaternion(state[5])).reshape(3, 3)
        return np.array(state[4]), rot

    def centre_of_mass(self, base_position: FloatArray | None = None) -> FloatArray:
        """World position of the whole body's centre of mass (``base_position``: the pelvis
        origin's, when the caller has just read it)."""
        pb = self._pb
        base_pos = self.base_pose()[0] if base_position is None else base_position
        mass = float(self.size.trunk_mass)
        total = mass * base_pos
        states = pb.getLinkStates(self.body_id, self.all_joints, physicsClientId=self.client)
        for j, st in zip(self.all_joints, states, strict=True):
            m = self._link_masses[j]
            total = total + m * np.array(st[0])
            mass += m
        return np.asarray(total / mass, dtype=np.float64)
