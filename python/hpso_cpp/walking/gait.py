"""A step-based humanoid gait: step commands, hard limits, seeded noise, drift and falls.

The walking engine of a small humanoid is driven one step at a time: each step asks for a
displacement ``(forward, side, turn)`` of the body, which the robot executes within one step
period. This module models that layer without any physics. A :class:`Gait` takes the commanded
step, checks it against the robot's hard limits (a command beyond them counts as a fall), then
perturbs it with noise proportional to the command and a constant per-trial drift, and applies
it to the true pose. :class:`DeadReckoning` integrates the commands alone, as the robot's own
odometry would, so its estimate drifts away from the true pose.

Frames and units
----------------
Poses live in the field frame of :class:`hpso_cpp.fields.Field`: metres, x to the right, y
*down*, origin at the top-left corner of the map. The heading ``theta`` (radians, wrapped to
``(-pi, pi]``) says the robot faces the direction ``(cos theta, sin theta)``.

A :class:`StepCommand` is written in the robot frame at the start of the step:

* ``forward`` [m] along the heading ``(cos theta, sin theta)``;
* ``side`` [m] along ``(-sin theta, cos theta)``, i.e. towards ``theta + pi/2``. Because y points
  down, on the usual top-down picture (y growing downwards) that is the robot's *right*;
* ``turn`` [rad] added to the heading after the translation. A positive turn goes from +x towards
  +y, which is clockwise on that picture.

All angles in the API are radians; the presets are written in degrees and converted with
:func:`math.radians`.

Randomness
----------
Every random number of a trial comes from one ``numpy.random.default_rng(seed)`` owned by the
:class:`Gait`: first the per-trial drift (two normals, drawn in ``__init__``), then per step
three standard normals (forward, side, turn noise) and one uniform (the fall hazard), always in
that order and always all four, so that the stream of a trial does not depend on which steps
fall or which presets switch a feature off.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

import numpy as np

from hpso_cpp import _checks
from hpso_cpp._checks import non_negative, real
from hpso_cpp._config_dict import ConfigDict

__all__ = [
    "GAIT_PRESETS",
    "DeadReckoning",
    "Gait",
    "GaitLimits",
    "GaitPreset",
    "Pose2D",
    "StepCommand",
    "StepOutcome",
    "gait_preset",
    "wrap_angle",
]

_TWO_PI = 2.0 * math.pi


# --------------------------------------------------------------------------------------------
# helpers


def wrap_angle(angle: float) -> float:
    """Wrap an angle to ``(-pi, pi]``.

    Parameters
    ----------
    angle : float
        Any finite angle in radians.

    Returns
    -------
    float
        The equivalent angle in ``(-pi, pi]`` radians.
    """
    wrapped = math.remainder(float(angle), _TWO_PI)  # in [-pi, pi]
    return math.pi if wrapped <= -math.pi else wrapped


# --------------------------------------------------------------------------------------------
# value types


@dataclass(frozen=True)
class StepCommand:
    """One step in the robot frame at the start of the step.

    Attributes
    ----------
    forward : float
        Displacement along the heading, metres (negative walks backwards).
    side : float
        Displacement towards ``heading + pi/2`` (direction ``(-sin, cos)`` of the heading in
        field coordinates), metres.
    turn : float
        Heading change applied after the translation, radians (positive goes from +x to +y).
    """

    forward: float
    side: float
    turn: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "forward", real(self.forward, "forward"))
        object.__setattr__(self, "side", real(self.side, "side"))
        object.__setattr__(self, "turn", real(self.turn, "turn"))

    @property
    def in_place(self) -> bool:
        """True when the step does not translate (``forward == side == 0``)."""
        return self.forward == 0.0 and self.side == 0.0


#: The step that does nothing (standing, or what a fallen body executes).
STAND_STILL = StepCommand(0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Pose2D:
    """A planar pose in the field frame.

    Attributes
    ----------
    x, y : float
        Position in metres (field frame: x right, y down, origin at the map's top-left corner).
    heading : float
        Facing direction ``(cos heading, sin heading)``, radians; wrapped to ``(-pi, pi]`` on
        construction.
    """

    x: float
    y: float
    heading: float

    def __post_init__(self) -> None:
        object.__setattr__(self, "x", real(self.x, "x"))
        object.__setattr__(self, "y", real(self.y, "y"))
        object.__setattr__(self, "heading", wrap_angle(real(self.heading, "heading")))

    def compose(self, step: StepCommand) -> Pose2D:
        """Apply one step given in this pose's robot frame (SE(2) product ``self * step``).

        The translation ``(forward, side)`` is rotated by the current heading and added to the
        position; then the heading turns by ``step.turn``.

        Parameters
        ----------
        step : StepCommand
            The step, robot frame (metres, metres, radians).

        Returns
        -------
        Pose2D
            The pose after the step.
        """
        if not isinstance(step, StepCommand):
            raise TypeError(f"step must be a StepCommand, got {type(step).__name__}")
        cos_h, sin_h = math.cos(self.heading), math.sin(self.heading)
        return Pose2D(
            self.x + step.forward * cos_h - step.side * sin_h,
            self.y + step.forward * sin_h + step.side * cos_h,
            self.heading + step.turn,
        )

    def between(self, other: Pose2D) -> StepCommand:
        """The step that takes this pose to ``other`` (inverse of :meth:`compose`).

        Parameters
        ----------
        other : Pose2D
            Target pose.

        Returns
        -------
        StepCommand
            ``step`` such that ``self.compose(step) == other`` up to rounding.
        """
        if not isinstance(other, Pose2D):
            raise TypeError(f"other must be a Pose2D, got {type(other).__name__}")
        dx, dy = other.x - self.x, other.y - self.y
        cos_h, sin_h = math.cos(self.heading), math.sin(self.heading)
        return StepCommand(
            dx * cos_h + dy * sin_h,
            -dx * sin_h + dy * cos_h,
            wrap_angle(other.heading - self.heading),
        )

    def as_array(self) -> np.ndarray:
        """The pose as a ``float64`` array ``[x, y, heading]`` (metres, metres, radians)."""
        return np.array([self.x, self.y, self.heading], dtype=np.float64)


@dataclass(frozen=True)
class GaitLimits(ConfigDict):
    """Hard limits of one step; a command beyond them makes the robot fall.

    Attributes
    ----------
    forward_min, forward_max : float
        Allowed range of ``forward``, metres (``forward_min <= 0 <= forward_max``).
    side_max : float
        Allowed ``|side|``, metres.
    turn_max_walking : float
        Allowed ``|turn|`` (radians) for a step that also translates.
    turn_max_in_place : float
        Allowed ``|turn|`` (radians) for a step with ``forward == side == 0``.
    """

    forward_min: float = -0.06
    forward_max: float = 0.14
    side_max: float = 0.05
    turn_max_walking: float = math.radians(10.0)
    turn_max_in_place: float = math.radians(20.0)

    def __post_init__(self) -> None:
        forward_min = real(self.forward_min, "forward_min")
        forward_max = real(self.forward_max, "forward_max")
        if forward_min > 0.0 or forward_max < 0.0:
            raise ValueError(
                f"need forward_min <= 0 <= forward_max, got {forward_min!r}, {forward_max!r}"
            )
        object.__setattr__(self, "forward_min", forward_min)
        object.__setattr__(self, "forward_max", forward_max)
        for name in ("side_max", "turn_max_walking", "turn_max_in_place"):
            object.__setattr__(self, name, non_negative(getattr(self, name), name))

    def turn_limit(self, cmd: StepCommand) -> float:
        """The ``|turn|`` limit (radians) that applies to ``cmd`` (in place or walking)."""
        return self.turn_max_in_place if cmd.in_place else self.turn_max_walking

    def clamp(self, cmd: StepCommand) -> StepCommand:
        """Clamp each component of ``cmd`` into the limits.

        Forward and side are clamped first; the turn limit then depends on whether the clamped
        step still translates. The result always passes :meth:`violation`.

        Parameters
        ----------
        cmd : StepCommand
            Any step.

        Returns
        -------
        StepCommand
            The nearest step, component by component, that the limits allow.
        """
        if not isinstance(cmd, StepCommand):
            raise TypeError(f"cmd must be a StepCommand, got {type(cmd).__name__}")
        forward = min(max(cmd.forward, self.forward_min), self.forward_max)
        side = min(max(cmd.side, -self.side_max), self.side_max)
        turn_max = (
            self.turn_max_in_place if forward == 0.0 and side == 0.0 else self.turn_max_walking
        )
        turn = min(max(cmd.turn, -turn_max), turn_max)
        return StepCommand(forward, side, turn)

    def violation(self, cmd: StepCommand) -> str | None:
        """Say which limit ``cmd`` exceeds, if any.

        Parameters
        ----------
        cmd : StepCommand
            The commanded step.

        Returns
        -------
        str or None
            None when the step is allowed, else a short reason naming the first limit exceeded
            (forward, then side, then turn), e.g. ``"forward 0.2 m exceeds limit 0.14 m"``.
        """
        if not isinstance(cmd, StepCommand):
            raise TypeError(f"cmd must be a StepCommand, got {type(cmd).__name__}")
        if cmd.forward > self.forward_max:
            return f"forward {cmd.forward:.4g} m exceeds limit {self.forward_max:.4g} m"
        if cmd.forward < self.forward_min:
            return f"forward {cmd.forward:.4g} m below limit {self.forward_min:.4g} m"
        if abs(cmd.side) > self.side_max:
            return f"side {cmd.side:.4g} m exceeds limit +-{self.side_max:.4g} m"
        turn_max = self.turn_limit(cmd)
        if abs(cmd.turn) > turn_max:
            mode = "in place" if cmd.in_place else "while walking"
            return (
                f"turn {math.degrees(cmd.turn):.4g} deg exceeds limit "
                f"+-{math.degrees(turn_max):.4g} deg {mode}"
            )
        return None


@dataclass(frozen=True)
class GaitPreset(ConfigDict):
    """Everything the gait and the follower need to know about one robot size class.

    Use :func:`dataclasses.replace` to derive a variant, e.g.
    ``replace(GAIT_PRESETS["adult"], fall_hazard=0.001)``.

    Attributes
    ----------
    name : str
        Preset name.
    limits : GaitLimits
        Hard limits of one step.
    step_period : float
        Duration of one step, seconds.
    forward_noise, side_noise, turn_noise : float
        Standard deviation of the executed component as a fraction of the commanded one
        (0.1 means 10 % of the command); a zero component gets no noise.
    drift_heading_std : float
        Standard deviation of the per-trial heading drift, radians per step. The drift is drawn
        once per trial and added to the turn of every step.
    drift_side_std : float
        Standard deviation of the per-trial lateral drift, metres per step, drawn once per trial
        and added to the side displacement of every step.
    foot_separation : float
        Lateral distance between the two feet's centres, metres (body animation).
    step_height : float
        Swing-foot clearance, metres (body animation).
    foot_length : float
        Length of one foot, metres (body animation; sets how far the follower walks past the
        finish line by default).
    turn_in_place_threshold : float
        Heading error (radians) above which the follower stops and turns in place.
    fall_hazard : float
        Probability of a fall at any step, in ``[0, 1]`` (0 switches the hazard off).
    """

    name: str
    limits: GaitLimits
    step_period: float
    forward_noise: float
    side_noise: float
    turn_noise: float
    drift_heading_std: float
    drift_side_std: float
    foot_separation: float
    step_height: float
    foot_length: float
    turn_in_place_threshold: float
    fall_hazard: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.name, str):
            raise TypeError(f"name must be a str, got {type(self.name).__name__}")
        if not isinstance(self.limits, GaitLimits):
            raise TypeError(f"limits must be a GaitLimits, got {type(self.limits).__name__}")
        step_period = non_negative(self.step_period, "step_period")
        if step_period == 0.0:
            raise ValueError("step_period must be positive")
        object.__setattr__(self, "step_period", step_period)
        for name in (
            "forward_noise",
            "side_noise",
            "turn_noise",
            "drift_heading_std",
            "drift_side_std",
            "foot_separation",
            "step_height",
            "foot_length",
            "turn_in_place_threshold",
            "fall_hazard",
        ):
            object.__setattr__(self, name, non_negative(getattr(self, name), name))
        if self.fall_hazard > 1.0:
            raise ValueError(f"fall_hazard must be a probability in [0, 1], got {self.fall_hazard}")

    @property
    def max_speed(self) -> float:
        """Top forward speed ``forward_max / step_period``, metres per second."""
        return self.limits.forward_max / self.step_period


# The numbers below are engineering estimates for a generic position-controlled humanoid, not
# measurements of a particular robot and not from the H-PSO paper (which does not model the gait).
#
# Adult (~1.3 m tall, leg ~0.6 m): the step limits are the example figures, forward
# -0.06..0.14 m, side +-0.05 m, turn +-10 deg while walking; 0.14 m is about a quarter of the leg
# length, a conservative stride for a statically cautious walk. 20 deg in place is twice the
# walking limit. Step period 0.6 s gives 0.23 m/s. Foot length 0.22 m is inside the rules'
# <= 0.32 m; the feet sit 0.20 m apart, half the 0.40 m safety width of the adult field preset.
#
# Kid (~0.6 m tall): lengths scaled by the height ratio 0.6 / 1.3 ~= 0.46 (forward -0.03..0.065
# m, side +-0.023 m, feet 0.09 m apart, foot 0.10 m within the rules' <= 0.12 m), angles kept;
# the step period scales with the square root of the length ratio, as a pendulum's period does
# (0.6 s * sqrt(0.46) ~= 0.41 s), giving 0.16 m/s.
#
# Noise: 10 % of the commanded forward step, 15 % of side and turn (side steps and turns slip
# more than straight steps on carpet). Drift: a per-trial bias (std) of 0.2 deg per step in
# heading and 2 mm per step sideways for the adult, halved for the kid so that the drift per metre
# walked is about the same for both. An open-loop walk over the 4 m / 3 m course (30 / 65 steps)
# then typically ends a few tens of centimetres off the path, while closed-loop walking corrects it.
_KID_SCALE = 0.6 / 1.3

GAIT_PRESETS: Mapping[str, GaitPreset] = MappingProxyType(
    {
        "adult": GaitPreset(
            name="adult",
            limits=GaitLimits(
                forward_min=-0.06,
                forward_max=0.14,
                side_max=0.05,
                turn_max_walking=math.radians(10.0),
                turn_max_in_place=math.radians(20.0),
            ),
            step_period=0.6,
            forward_noise=0.10,
            side_noise=0.15,
            turn_noise=0.15,
            drift_heading_std=math.radians(0.2),
            drift_side_std=0.002,
            foot_separation=0.20,
            step_height=0.05,
            foot_length=0.22,
            turn_in_place_threshold=math.radians(30.0),
        ),
        "kid": GaitPreset(
            name="kid",
            limits=GaitLimits(
                forward_min=round(-0.06 * _KID_SCALE, 3),
                forward_max=round(0.14 * _KID_SCALE, 3),
                side_max=round(0.05 * _KID_SCALE, 3),
                turn_max_walking=math.radians(10.0),
                turn_max_in_place=math.radians(20.0),
            ),
            step_period=round(0.6 * math.sqrt(_KID_SCALE), 2),
            forward_noise=0.10,
            side_noise=0.15,
            turn_noise=0.15,
            drift_heading_std=math.radians(0.1),
            drift_side_std=0.001,
            foot_separation=0.09,
            step_height=0.025,
            foot_length=0.10,
            turn_in_place_threshold=math.radians(30.0),
        ),
    }
)


def gait_preset(preset: str | GaitPreset) -> GaitPreset:
    """Return a preset given by name (a key of :data:`GAIT_PRESETS`) or as a :class:`GaitPreset`."""
    if isinstance(preset, GaitPreset):
        return preset
    if not isinstance(preset, str):
        raise TypeError(f"preset must be a str or GaitPreset, got {type(preset).__name__}")
    if preset not in GAIT_PRESETS:
        raise ValueError(
            f"unknown gait preset {preset!r}; known: {', '.join(sorted(GAIT_PRESETS))}"
        )
    return GAIT_PRESETS[preset]


# --------------------------------------------------------------------------------------------
# the gait


@dataclass(frozen=True)
class StepOutcome:
    """What happened during one step.

    Attributes
    ----------
    commanded : StepCommand
        The step the follower asked for.
    executed : StepCommand
        The step the body really made, after noise and drift; :data:`STAND_STILL` on a fall.
    pose_before, pose_after : Pose2D
        True poses at the start and the end of the step (equal on a fall).
    fall : str or None
        None, or why the robot fell: a limit violation (the text of
        :meth:`GaitLimits.violation`) or ``"hazard"``.
    estimate : Pose2D or None
        The pose estimate the command was computed from, when the caller passes it to
        :meth:`Gait.step` (:func:`hpso_cpp.walking.follower.iter_steps` does).
    """

    commanded: StepCommand
    executed: StepCommand
    pose_before: Pose2D
    pose_after: Pose2D
    fall: str | None
    estimate: Pose2D | None = None


class Gait:
    """The executing side of a walk: one trial's limits, noise, drift and hazard.

    Parameters
    ----------
    preset : GaitPreset or str
        Robot preset (or the name of one in :data:`GAIT_PRESETS`).
    seed : int or None
        Seed of the trial's random stream; None draws one (kept in :attr:`seed`).

    Attributes
    ----------
    preset : GaitPreset
        The preset in use.
    seed : int
        The seed actually used (replay a trial by passing it again).
    drift_heading : float
        This trial's heading drift, radians per step.
    drift_side : float
        This trial's lateral drift, metres per step.
    """

    def __init__(self, preset: GaitPreset | str, seed: int | None) -> None:
        self.preset = gait_preset(preset)
        self.seed = _checks.draw_seed(seed)
        self._rng = np.random.default_rng(self.seed)
        drift = self._rng.standard_normal(2)
        self.drift_heading = float(drift[0]) * self.preset.drift_heading_std
        self.drift_side = float(drift[1]) * self.preset.drift_side_std

    def step(self, pose: Pose2D, cmd: StepCommand, estimate: Pose2D | None = None) -> StepOutcome:
        """Execute one commanded step from the true pose ``pose``.

        A command beyond :attr:`GaitPreset.limits` is a fall and the body stays where it was;
        so is a draw below :attr:`GaitPreset.fall_hazard`. Otherwise each component gets
        Gaussian noise with standard deviation proportional to its magnitude, then the trial's
        drift is added to side and turn, and the result is applied to ``pose``.

        Parameters
        ----------
        pose : Pose2D
            True pose at the start of the step.
        cmd : StepCommand
            The commanded step (robot frame).
        estimate : Pose2D, optional
            The pose estimate ``cmd`` was computed from; only recorded in the outcome.

        Returns
        -------
        StepOutcome
            Commanded and executed steps, true poses before and after, fall reason.
        """
        if not isinstance(pose, Pose2D):
            raise TypeError(f"pose must be a Pose2D, got {type(pose).__name__}")
        if not isinstance(cmd, StepCommand):
            raise TypeError(f"cmd must be a StepCommand, got {type(cmd).__name__}")
        if estimate is not None and not isinstance(estimate, Pose2D):
            raise TypeError(f"estimate must be a Pose2D or None, got {type(estimate).__name__}")
        preset = self.preset
        noise = self._rng.standard_normal(3)  # always drawn: the stream stays aligned
        hazard_draw = float(self._rng.random())
        fall = preset.limits.violation(cmd)
        if fall is None and hazard_draw < preset.fall_hazard:
            fall = "hazard"
        if fall is not None:
            return StepOutcome(cmd, STAND_STILL, pose, pose, fall, estimate)
        executed = StepCommand(
            cmd.forward * (1.0 + preset.forward_noise * float(noise[0])),
            cmd.side * (1.0 + preset.side_noise * float(noise[1])) + self.drift_side,
            cmd.turn * (1.0 + preset.turn_noise * float(noise[2])) + self.drift_heading,
        )
        return StepOutcome(cmd, executed, pose, pose.compose(executed), None, estimate)


class DeadReckoning:
    """Odometry from the robot's own commands: the estimate a robot without vision keeps.

    Every commanded step is composed onto the estimate as if executed exactly, so the gait's
    noise and drift accumulate as an error between this estimate and the true pose.

    Parameters
    ----------
    start : Pose2D
        Initial estimate (normally the true start pose).
    """

    def __init__(self, start: Pose2D) -> None:
        if not isinstance(start, Pose2D):
            raise TypeError(f"start must be a Pose2D, got {type(start).__name__}")
        self._pose = start

    @property
    def pose(self) -> Pose2D:
        """The current estimate."""
        return self._pose

    def update(self, cmd: StepCommand) -> Pose2D:
        """Integrate one commanded step and return the new estimate.

        Parameters
        ----------
        cmd : StepCommand
            The step as commanded (not as executed).

        Returns
        -------
        Pose2D
            The estimate after the step.
        """
        self._pose = self._pose.compose(cmd)
        return self._pose
