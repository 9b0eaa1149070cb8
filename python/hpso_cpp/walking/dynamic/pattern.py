"""Footsteps and their timing: the ZMP reference and the swing-foot trajectory.

A walk is a list of footsteps ``feet``. ``feet[0]`` and ``feet[1]`` are where the two feet
stand at the start (``feet[1]`` carries the body first); step ``j >= 2`` swings the foot that
stands at ``feet[j - 2]`` to ``feet[j]`` while the body rests on ``feet[j - 1]``. Every step
lasts ``period`` seconds: a double-support phase of ``double_support`` seconds in which the
ZMP moves from the previous support foot to the new one, then single support with the ZMP at
the middle of the support foot while the swing foot travels. After the last footstep the ZMP
returns to the middle between the two feet and stays there.

Footsteps are in the PyBullet world frame (z up): ``x, y`` of the ankle centre above the
middle of the sole, ``yaw`` the foot's heading, radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from hpso_cpp._checks import non_negative, positive, real

__all__ = ["Footstep", "StepTiming", "SwingState", "WalkPattern", "wrap"]

FloatArray = npt.NDArray[np.float64]


def wrap(angle: float) -> float:
    """Wrap an angle to ``[-pi, pi)``."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


@dataclass(frozen=True)
class Footstep:
    """Where one foot stands: ankle centre ``(x, y)`` in metres, ``yaw`` in radians, side.

    Attributes
    ----------
    x, y, yaw : float
        World position of the ankle centre's ground projection and the foot heading.
    side : str
        ``"left"`` or ``"right"``.
    """

    x: float
    y: float
    yaw: float
    side: str

    def __post_init__(self) -> None:
        object.__setattr__(self, "x", real(self.x, "x"))
        object.__setattr__(self, "y", real(self.y, "y"))
        object.__setattr__(self, "yaw", real(self.yaw, "yaw"))
        if self.side not in ("left", "right"):
            raise ValueError(f"side must be 'left' or 'right', got {self.side!r}")

    @property
    def xy(self) -> FloatArray:
        """``(x, y)`` as an array."""
        return np.array([self.x, self.y])


@dataclass(frozen=True)
class StepTiming:
    """Timing and swing shape of every step.

    Attributes
    ----------
    period : float
        Duration of one step, seconds.
    double_support : float
        Duration of the double-support phase at the start of each step, seconds
        (``0 <= double_support < period``).
    step_height : float
        Peak height of the swing foot above the ground, metres.
    vertical_fraction : float
        Fraction of the swing, at its start and again at its end, in which the swing foot
        only rises or descends (``0 <= vertical_fraction < 0.5``): it leaves the ground and
        lands vertically, so a sole that touches down early, or is still loaded as it
        lifts, is not dragged along the ground.
    """

    period: float
    double_support: float
    step_height: float
    vertical_fraction: float = 0.0

    def __post_init__(self) -> None:
        period = positive(self.period, "period")
        ds = non_negative(self.double_support, "double_support")
        if ds >= period:
            raise ValueError(f"double_support {ds} must be shorter than period {period}")
        object.__setattr__(self, "period", period)
        object.__setattr__(self, "double_support", ds)
        object.__setattr__(self, "step_height", non_negative(self.step_height, "step_height"))
        vertical = non_negative(self.vertical_fraction, "vertical_fraction")
        if vertical >= 0.5:
            raise ValueError(f"vertical_fraction must be below 0.5, got {vertical}")
        object.__setattr__(self, "vertical_fraction", vertical)


@dataclass(frozen=True)
class SwingState:
    """Where both feet are meant to be at one instant.

    Attributes
    ----------
    step : int
        Index ``j`` of the step under way (1 before the first step, ``len(feet)`` after the
        last).
    support : str or None
        Side of the single support foot, None in double support.
    feet : dict
        ``{"left": (x, y, z, yaw), "right": (...)}`` target ankle-centre ground projection,
        lift above the ground and yaw of each foot.
    """

    step: int
    support: str | None
    feet: dict[str, tuple[float, float, float, float]]


class WalkPattern:
    """A footstep list with its timing; footsteps not yet begun may be replaced.

    Parameters
    ----------
    feet : list of Footstep
        At least the two standing feet, of opposite sides; the sides must alternate.
    timing : StepTiming
        Step timing.
    start_time : float
        Time at which step 2 begins, seconds.
    """

    def __init__(self, feet: list[Footstep], timing: StepTiming, start_time: float) -> None:
        if not isinstance(timing, StepTiming):
            raise TypeError(f"timing must be a StepTiming, got {type(timing).__name__}")
        self.timing = timing
        self.start_time = real(start_time, "start_time")
        self.feet: list[Footstep] = []
        self.replace_from(0, feet)

    def replace_from(self, index: int, feet: list[Footstep]) -> None:
        """Replace ``self.feet[index:]`` by ``feet``, checking that the sides alternate."""
        new = self.feet[:index] + list(feet)
        if len(new) < 2:
            raise ValueError("a walk needs at least the two standing feet")
        for a, b in zip(new, new[1:], strict=False):
            if not isinstance(b, Footstep):
                raise TypeError(f"feet must be Footsteps, got {type(b).__name__}")
            if a.side == b.side:
                raise ValueError("footstep sides must alternate")
        self.feet = new
        self._xy = np.array([f.xy for f in new])

    @property
    def end_time(self) -> float:
        """Time at which the last step's double support towards standing ends."""
        n_steps = len(self.feet) - 2
        return self.start_time + n_steps * self.timing.period + self.timing.double_support

    def step_index(self, t: float) -> int:
        """Index ``j`` of the step under way at time ``t`` (1 before the walk starts)."""
        if t < self.start_time:
            return 1
        return min(2 + int((t - self.start_time) // self.timing.period), len(self.feet))

    def step_start(self, j: int) -> float:
        """Start time of step ``j``."""
        return self.start_time + (j - 2) * self.timing.period

    def zmp_reference(self, times: FloatArray) -> FloatArray:
        """Reference ZMP ``(x, y)`` at each time of ``times``, shape ``(len(times), 2)``."""
        feet = self.feet
        xy = self._xy
        m = len(feet) - 1
        t = np.asarray(times, dtype=np.float64)
        rel = t - self.start_time
        j = np.where(rel < 0.0, 1, 2 + np.floor_divide(rel, self.timing.period).astype(np.int64))
        phase = np.where(rel < 0.0, 0.0, np.mod(rel, self.timing.period))
        j = np.minimum(j, m + 1)
        ds = self.timing.double_support
        frac = np.clip(phase / ds, 0.0, 1.0) if ds > 0.0 else np.ones_like(phase)
        mid0 = 0.5 * (xy[0] + xy[1])
        mid_end = 0.5 * (xy[m - 1] + xy[m])
        out = np.empty((t.shape[0], 2))
        before = j <= 1
        out[before] = mid0
        walking = (j >= 2) & (j <= m)
        jw = j[walking]
        prev = np.where((jw == 2)[:, None], mid0[None, :], xy[np.maximum(jw - 2, 0)])
        sup = xy[jw - 1]
        fw = frac[walking][:, None]
        out[walking] = prev + (sup - prev) * fw
        ending = j > m
        if np.any(ending):
            since = rel[ending] - (m - 1) * self.timing.period
            fe = (np.clip(since / ds, 0.0, 1.0) if ds > 0.0 else np.ones_like(since))[:, None]
            out[ending] = xy[m - 1] + (mid_end - xy[m - 1]) * fe
        return out

    def swing_state(self, t: float) -> SwingState:
        """Target pose of both feet at time ``t``."""
        feet = self.feet
        j = self.step_index(t)
        if j < 2 or j >= len(feet):
            standing = feet[:2] if j < 2 else feet[-2:]
            return SwingState(j, None, {f.side: (f.x, f.y, 0.0, f.yaw) for f in standing})
        support = feet[j - 1]
        source = feet[j - 2]
        target = feet[j]
        phase = t - self.step_start(j)
        ds = self.timing.double_support
        swing_time = self.timing.period - ds
        targets = {support.side: (support.x, support.y, 0.0, support.yaw)}
        if phase < ds:
            targets[source.side] = (source.x, source.y, 0.0, source.yaw)
            return SwingState(j, None, targets)
        tau = min(1.0, (phase - ds) / swing_time)
        vertical = self.timing.vertical_fraction
        across = min(1.0, max(0.0, (tau - vertical) / (1.0 - 2.0 * vertical)))
        s = across - math.sin(2.0 * math.pi * across) / (2.0 * math.pi)
        lift = self.timing.step_height * 0.5 * (1.0 - math.cos(2.0 * math.pi * tau))
        yaw = source.yaw + wrap(target.yaw - source.yaw) * s
        targets[source.side] = (
            source.x + (target.x - source.x) * s,
            source.y + (target.y - source.y) * s,
            lift,
            yaw,
        )
        return SwingState(j, support.side, targets)
