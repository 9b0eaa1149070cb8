"""What the navigator is configured with and what it hands out each tick: :class:`NavigatorConfig`,
the gait :class:`Command` and the per-tick :class:`TickDebug`."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from hpso_cpp import _core
from hpso_cpp._checks import real
from hpso_cpp._config_dict import ConfigDict
from hpso_cpp.navigation.local_map import GridGeometry, LocalMapConfig
from hpso_cpp.walking.gait import StepCommand
from hpso_cpp.walking.perception import PerceptionConfig

#: What a command asks the gait to do.
COMMAND_KINDS = ("walk", "turn_in_place", "back_off", "look", "stop")
#: Robot width the planner keeps clear (metres) per preset: the FIRA fields' safety widths.
DEFAULT_SAFETY_WIDTHS = {"adult": 0.40, "kid": 0.25}


def default_planner_config() -> _core.PlannerConfig:
    """The headline planner of BENCHMARKS.md (with ``"h-pso"``)."""
    return _core.PlannerConfig(
        corridor_seed=True, corridor_spread=5.0, refine=True, stall_iterations=5
    )


@dataclass(frozen=True)
class NavigatorConfig(ConfigDict):
    """How the navigator maps, re-plans and stops.

    Attributes
    ----------
    local_map : LocalMapConfig
    perception : PerceptionConfig
        Segmentation and projection (range ring, slanted-side filter).
    replan_every : int
        Re-plan after this many ticks on one path (and at once when it is blocked).
    no_way_plans : int
        Consecutive plans without a collision-free path before the navigator stops with
        ``"no_way"``.
    finish_min_points : int
        White floor points a frame needs for a finish-line fit.
    finish_min_length : float
        Smallest extent of those points along the fitted line, metres.
    finish_max_width : float
        Largest standard deviation across the line, metres.
    finish_blend : float
        Weight of a new fit against the tracked line, in (0, 1].
    overshoot : float or None
        How far past the finish line the robot walks before it stops, metres; None: the
        follower's default for the preset plus 4 cm.
    margin_m : float
        Added to each side of the safety width for planning and for the blocked check
        (the map's cells, the odometry between plans and the follower's tracking error),
        metres.
    fallback_margin_m : float or None
        When no corridor of the planning width opens to any goal line, the goal lines are
        tried again with the safety width plus this margin per side (at most ``margin_m``)
        before the plan counts as failed: the margin is a few map cells, and on a field whose
        gaps are only a little wider than the safety width the mapping error can close them
        at the full margin. The path found so is checked for blocking at its own width.
        None: no second try.
    look_down_deg : float or None
        Before the first step, and before walking on after turning in place by at least
        ``look_turn_deg`` (since the last look or the last ``blind_reach`` metres walked),
        the navigator stands for one tick and asks for a frame with the head tilted this far
        below its mounting pitch (a ``"look"`` command with :attr:`Command.head_pitch`): the
        floor in front of the feet lies below the image's bottom edge at the mounting pitch
        (the camera's blind zone, about 0.6 m deep for the adult camera), and an obstacle
        standing there would otherwise never be seen. Degrees; choose a tilt at which the
        floor just ahead of the feet is in view (20 degrees shows it from about 0.25 m for
        the default adult and kid cameras). None: never.
    look_turn_deg : float
        Turning in place by this much since the last look makes a new look due, degrees.
    block_blind_zone : bool
        Also block, for the current frame, the floor between the robot and a wall or gate
        that runs out of the image's bottom edge (:attr:`FrameView.blind`; off by default:
        it makes the robot turn away from walls it could pass).
    adopt_ratio : float or None
        A periodic plan replaces a clear current path only when it is shorter than this
        fraction of what remains of that path; None: always (the new plan is made on the
        newest map from where the robot stands, while the current one has been followed by
        odometry since it was made).
    goal_distance : float
        Until the finish line is seen (or while it lies farther), the goal is the line across
        the finish direction this far ahead, metres (at most 0.8 of the distance to the map's
        edge in that direction).
    goal_scales : tuple of float
        When no corridor leads to the goal, the goal lines at these fractions of the distance
        are tried in turn (the robot approaches as far as it can); with none open the plan
        fails (after ``no_way_plans`` such plans: ``"no_way"``).
    boundary_min_length : float
        A straight run of yellow floor points (class 3) at least this long is a field side
        line: it is drawn across the whole local map as a boundary, metres.
    dark_level, bright_level, min_contrast : float
        A frame whose mean level (over pixels and channels) lies below ``dark_level`` or above
        ``bright_level``, or whose largest per-channel standard deviation lies below
        ``min_contrast``, is not used (the robot stops).
    """

    local_map: LocalMapConfig = field(default_factory=LocalMapConfig)
    perception: PerceptionConfig = field(default_factory=PerceptionConfig)
    replan_every: int = 5
    no_way_plans: int = 3
    finish_min_points: int = 40
    finish_min_length: float = 0.4
    finish_max_width: float = 0.06
    finish_blend: float = 0.5
    overshoot: float | None = None
    margin_m: float = 0.04
    fallback_margin_m: float | None = 0.0
    look_down_deg: float | None = 20.0
    look_turn_deg: float = 45.0
    block_blind_zone: bool = False
    adopt_ratio: float | None = None
    goal_distance: float = 2.5
    goal_scales: tuple[float, ...] = (1.0, 0.6, 0.35)
    boundary_min_length: float = 1.0
    dark_level: float = 20.0
    bright_level: float = 235.0
    min_contrast: float = 0.05

    def __post_init__(self) -> None:
        if not isinstance(self.local_map, LocalMapConfig):
            raise TypeError("local_map must be a LocalMapConfig")
        if not isinstance(self.perception, PerceptionConfig):
            raise TypeError("perception must be a PerceptionConfig")
        for name in ("replan_every", "no_way_plans", "finish_min_points"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise ValueError(f"{name} must be an int >= 1, got {value!r}")
        if not 0.0 < real(self.finish_blend, "finish_blend") <= 1.0:
            raise ValueError("finish_blend must lie in (0, 1]")
        if self.adopt_ratio is not None and not 0.0 < real(self.adopt_ratio, "adopt_ratio") <= 1.0:
            raise ValueError("adopt_ratio must lie in (0, 1] or be None")
        if real(self.margin_m, "margin_m") < 0.0:
            raise ValueError("margin_m must be non-negative")
        if self.fallback_margin_m is not None and not (
            0.0 <= real(self.fallback_margin_m, "fallback_margin_m") <= self.margin_m
        ):
            raise ValueError("fallback_margin_m must lie in [0, margin_m] or be None")
        if real(self.goal_distance, "goal_distance") <= 0.0:
            raise ValueError("goal_distance must be positive")
        scales = tuple(real(v, "goal_scales") for v in self.goal_scales)
        if not scales or not all(0.0 < v <= 1.0 for v in scales):
            raise ValueError("goal_scales must be fractions in (0, 1], at least one")
        object.__setattr__(self, "goal_scales", scales)
        for name in ("finish_min_length", "finish_max_width", "boundary_min_length"):
            if real(getattr(self, name), name) <= 0.0:
                raise ValueError(f"{name} must be positive")
        if self.overshoot is not None and real(self.overshoot, "overshoot") < 0.0:
            raise ValueError("overshoot must be non-negative")
        look = self.look_down_deg
        if look is not None and not 0.0 < real(look, "look_down_deg") < 90.0:
            raise ValueError("look_down_deg must lie in (0, 90) degrees or be None")
        if real(self.look_turn_deg, "look_turn_deg") <= 0.0:
            raise ValueError("look_turn_deg must be positive")


@dataclass(frozen=True)
class Command:
    """The next gait command, robot frame.

    Attributes
    ----------
    kind : {"walk", "turn_in_place", "back_off", "look", "stop"}
        ``"look"``: stand still and take the next frame with the head tilted by
        :attr:`head_pitch` (pass that tilt as the next tick's ``head_pitch``).
    forward, lateral : float
        Step displacement, metres (lateral to the left).
    turn : float
        Heading change, radians, counter-clockwise.
    reason : str
        Why a stop (``"finished"``, ``"no_way"``, ``"bad_image"``, ``"no_plan"``), or empty.
    head_pitch : float
        The head's tilt below its mounting pitch wanted for the next frame, radians (down
        positive; 0: the mounting pitch).
    """

    kind: str
    forward: float = 0.0
    lateral: float = 0.0
    turn: float = 0.0
    reason: str = ""
    head_pitch: float = 0.0

    def step(self) -> StepCommand:
        """As a :class:`~hpso_cpp.walking.gait.StepCommand` (whose side and turn point to the
        right: the field frame has y down)."""
        return StepCommand(self.forward, -self.lateral, -self.turn)


@dataclass(frozen=True)
class TickDebug:
    """What the navigator knew and did on one tick (robot frame, metres).

    Attributes
    ----------
    occupancy : numpy.ndarray
        The local map's raster (``uint8 (rows, cols)``, 1 obstacle).
    geometry : GridGeometry
        Where that raster lies in the robot frame.
    plan : numpy.ndarray or None
        The current path ``(K, 2)``, robot frame.
    finish : numpy.ndarray or None
        The tracked finish line as two points ``(2, 2)`` (clipped to the map), robot frame.
    goal : numpy.ndarray or None
        The goal segment of the last plan ``(2, 2)``, robot frame.
    replan : str
        Why a plan was made this tick (``"initial"``, ``"periodic"``, ``"blocked"``,
        ``"no_path"``), or empty.
    note : str
        What came of it (a kept path, no collision-free path, ...).
    perception_ms, map_ms, plan_ms : float
        Wall time of the parts of this tick.
    points : int
        Obstacle points in the local map.
    """

    occupancy: npt.NDArray[np.uint8]
    geometry: GridGeometry
    plan: npt.NDArray[np.float64] | None
    finish: npt.NDArray[np.float64] | None
    goal: npt.NDArray[np.float64] | None
    replan: str
    note: str
    perception_ms: float
    map_ms: float
    plan_ms: float
    points: int

    @property
    def total_ms(self) -> float:
        """Perception, map and plan time together."""
        return self.perception_ms + self.map_ms + self.plan_ms
