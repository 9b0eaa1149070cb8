"""The closed loop: look, map, re-plan with H-PSO and walk the newest path, step by step.

One trial (:func:`run_loop_trial`) starts the robot at the field's start point, facing the
finish line, knowing nothing about the obstacles. Before every step it has a picture of the
ground in front of it folded into a ground map; from the map's occupancy it plans with H-PSO
(or another planner) from where it believes it stands to the finish line, and a new
:class:`~hpso_cpp.walking.follower.PathFollower` steers the gait along the newest path. The
ground the robot has not seen counts as free, so the first plan usually runs straight at the
finish line and later plans bend around what comes into view.

Perception has two modes (:mod:`hpso_cpp.walking.loop_views` describes them): ``"oracle"``
(:class:`OraclePerception`), perfect perception inside the camera's view footprint, and
``"camera"`` (:class:`CameraPerception`), the head camera's picture segmented and projected.

When to re-plan (:class:`LoopConfig`): every ``replan_every`` steps (skipped while the map
has not changed since the last plan, unless ``skip_unchanged`` is off), and after a map change
according to ``on_change`` (``"blocked"``: only when the remaining part of the current path now
passes an obstacle closer than half the safety width; ``"any"``: after every change;
``"never"``). No re-plan is made once the robot believes it is within half a safety width of
the finish line or beyond it, alongside the line; the follower then walks the last path
across the line.

The map's edges count as obstacles for planning (its outermost cells are set), since a body
centre that leaves the map ends the trial. On the rule fields the start point lies closer to
the bottom edge than half a safety width, so the first plan usually starts a few centimetres
further up (a shifted start, below); the bottom edge keeps plans from detouring behind the
start point.

Starting inside an obstacle's clearance. When the believed position lies closer than half the
safety width to a mapped obstacle (the robot walked into a clearance that was unseen when the
path was planned), the planner starts from the nearest map cell outside every clearance
instead, and the path is prefixed with the believed position (the robot first steps out to
that point). When no cell is outside every clearance, the current path is kept. A new plan
whose path touches the map's obstacles is adopted only when the current path is blocked too
(a blocked path is no better); otherwise the current path is kept. A new plan also replaces a
clear current path only when it is shorter than :data:`ADOPT_RATIO` times what remains of the
current one, so that plans with fresh seeds do not make the robot swing between two detours of
about the same length. A plan that the reachability check refuses on the ground map (no chain
of cells clear by w / 2 joins the robot to the finish there) has no path to walk: the robot
stops where it stands, and the trial ends short of the finish (:data:`NO_WAY_NOTE`). Each plan
is logged as a :class:`PlanEvent`, with the planner's status and the reachability verdict
(:attr:`PlanEvent.no_way`; :func:`stopped_on_no_way` reads a trial's JSON record). The plans run
on lazy planning contexts: the reachability check comes first, so a plan refused for want of
a way never computes the potential field.

On maps other than FIRA fields (``LoopConfig.start_scan``) the robot first looks round at the
ground near its start, since it may start beside a wall it does not face.

Contacts, falls, the time limit and the end zone are checked as in
:func:`hpso_cpp.walking.trial.run_trial`, on the whole executed walk after it ended (the
validator is kinematic: what the body touches does not change where it goes). The walk stops
early when the true body centre enters an obstacle polygon or leaves the map, since the trial
has failed by then.

Randomness: the gait draws from the trial seed (as in :func:`run_trial`), the perception from
``default_rng([seed, 1])``, and plan ``i`` (0 for the first) uses the planner seed
``seed * 1000 + i``.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
from collections.abc import Mapping
from dataclasses import dataclass
from dataclasses import field as dataclass_field
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from hpso_cpp import _checks, _core
from hpso_cpp._checks import real
from hpso_cpp._config_dict import ConfigDict
from hpso_cpp.fields import Field
from hpso_cpp.walking.camera import CameraConfig
from hpso_cpp.walking.follower import LOCALISATION_MODES, PathFollower, WalkResult
from hpso_cpp.walking.gait import DeadReckoning, Gait, GaitPreset, Pose2D, StepOutcome
from hpso_cpp.walking.loop_views import (
    CameraPerception,
    OraclePerception,
    ViewGeometry,
    _make_perception,
    _Perception,
    view_footprint,
)
from hpso_cpp.walking.trial import (
    MIN_TICK_HZ,
    TIME_LIMIT,
    TrialResult,
    WalkingSession,
    check_tick_rate,
    check_walk,
    motion_from_walk,
)

__all__ = [
    "ADOPT_RATIO",
    "NO_WAY_NOTE",
    "ON_CHANGE_MODES",
    "PERCEPTION_MODES",
    "PLANS_PER_SEED",
    "SCAN_HEAD_PITCH_DEG",
    "CameraPerception",
    "LoopConfig",
    "OraclePerception",
    "PlanEvent",
    "VisionTrialResult",
    "ViewGeometry",
    "planner_seed",
    "run_loop_trial",
    "stopped_on_no_way",
    "view_footprint",
]

#: Perception modes of the loop.
PERCEPTION_MODES = ("oracle", "camera")
#: What a map change triggers (see :class:`LoopConfig`).
ON_CHANGE_MODES = ("blocked", "any", "never")
#: Plan ``i`` of trial seed ``s`` uses planner seed ``s * PLANS_PER_SEED + i``.
PLANS_PER_SEED = 1000

#: The note of a plan that the reachability check refused on the ground map: no chain of
#: cells clear by w / 2 joins the robot to the finish there. The robot stops (a straight
#: line through what it mapped is no path to walk); the trial ends short of the finish.
NO_WAY_NOTE = "no way on the mapped ground"
_NO_WAY_STATUS = _core.PlanStatus.NO_WAY.label

#: How much further down than its mounting the head tilts in the start scan (degrees): the
#: default camera (35 degrees, 1.1 m up) then sees the floor from 0.15 m in front of it.
SCAN_HEAD_PITCH_DEG = 25.0

_BLOCK_TOLERANCE_PX = 1.0  # a path is blocked when it comes this much inside a clearance
#: A re-plan replaces a clear current path only when it is shorter than this fraction of what
#: remains of the current one (hysteresis: plans of new seeds do not flip between detours).
ADOPT_RATIO = 0.9


# --------------------------------------------------------------------------------------------
# configuration


def _choice(value: object, name: str, choices: tuple[str, ...]) -> str:
    if not isinstance(value, str):
        raise TypeError(f"{name} must be a str, got {type(value).__name__}")
    if value not in choices:
        raise ValueError(f"{name} must be one of {choices}, got {value!r}")
    return value


@dataclass(frozen=True)
class LoopConfig(ConfigDict):
    """How a closed-loop trial sees, re-plans and walks.

    Attributes
    ----------
    perception : {"oracle", "camera"}
        Perfect perception inside the view footprint, or the rendered head camera.
    replan_every : int
        Re-plan after this many steps on the same path (0: only after map changes).
    skip_unchanged : bool
        Skip a periodic re-plan while the map has not changed since the last plan (the new
        plan would see the same map from a little further along).
    on_change : {"blocked", "any", "never"}
        Re-plan after a map change when the current path is blocked, after any change, or
        never.
    resolution : float
        Metres per pixel of the ground map and the planning raster.
    planner : str
        Planner name (see :func:`hpso_cpp.planning.as_method`).
    planner_config : PlannerConfig or None
        Planner settings; None: the paper's defaults.
    localisation : {"truth", "odometry"}
        The pose the robot believes (follower input, planning start, map frame).
    camera : object or None
        A :class:`hpso_cpp.walking.camera.CameraConfig` (camera mode) or a
        :class:`ViewGeometry` (oracle mode); None: defaults with the camera at 93 % of the
        body height.
    noise_sigma, lighting_gain, pitch_error_deg : float
        Realism knobs of the camera mode (image noise, brightness factor, camera pitch error
        in degrees); the oracle takes none of them.
    tick_hz, clearance_hz, time_limit : float
        As in :func:`hpso_cpp.walking.trial.run_trial`.
    start_scan : int
        Before the first plan, look round from the start in this many headings evenly
        spaced, the head tilted :data:`SCAN_HEAD_PITCH_DEG` further down, at the ground
        within about 1.9 m (0: only the view in the start heading). Only the near ground:
        what the views mapped further off, where a pixel spans centimetres, could close a
        gap that the walk's own nearer views would find open. The robot turns on the spot for it
        before its run's clock starts; the turn is not stepped, so it costs no simulated
        time and is not checked for contacts. On a FIRA field the robot starts facing the
        finish with nothing near; on other maps it may start beside a wall it does not face
        or that lies in the blind zone in front of its feet, which nothing else shows it.
    """

    perception: str = "oracle"
    replan_every: int = 5
    skip_unchanged: bool = True
    on_change: str = "blocked"
    resolution: float = 0.01
    planner: str = "h-pso"
    planner_config: _core.PlannerConfig | None = None
    localisation: str = "truth"
    camera: Any = dataclass_field(default=None, metadata={"configs": (CameraConfig, ViewGeometry)})
    noise_sigma: float = 0.0
    lighting_gain: float = 1.0
    pitch_error_deg: float = 0.0
    tick_hz: float = MIN_TICK_HZ
    clearance_hz: float = 10.0
    time_limit: float = TIME_LIMIT
    start_scan: int = 0

    def __post_init__(self) -> None:
        _choice(self.perception, "perception", PERCEPTION_MODES)
        _checks.count(self.replan_every, "replan_every", 0)
        _checks.count(self.start_scan, "start_scan", 0)
        _choice(self.on_change, "on_change", ON_CHANGE_MODES)
        if not isinstance(self.skip_unchanged, bool):
            raise TypeError(
                f"skip_unchanged must be a bool, got {type(self.skip_unchanged).__name__}"
            )
        _choice(self.localisation, "localisation", LOCALISATION_MODES)
        for name in ("resolution", "time_limit", "tick_hz", "clearance_hz"):
            if real(getattr(self, name), name) <= 0.0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)!r}")
        check_tick_rate(self.tick_hz, self.time_limit)
        if self.clearance_hz > self.tick_hz:
            raise ValueError("clearance_hz must not exceed tick_hz")
        if self.replan_every == 0 and self.on_change == "never":
            raise ValueError("replan_every = 0 with on_change = 'never' would never re-plan")
        noise = real(self.noise_sigma, "noise_sigma")
        gain = real(self.lighting_gain, "lighting_gain")
        pitch = real(self.pitch_error_deg, "pitch_error_deg")
        if noise < 0.0:
            raise ValueError(f"noise_sigma must be non-negative, got {noise}")
        if gain <= 0.0:
            raise ValueError(f"lighting_gain must be positive, got {gain}")
        if self.perception == "oracle" and (noise != 0.0 or gain != 1.0 or pitch != 0.0):
            raise ValueError(
                "the oracle perception is perfect: noise_sigma, lighting_gain and "
                "pitch_error_deg apply to perception='camera' only"
            )
        if self.planner_config is not None and not isinstance(
            self.planner_config, _core.PlannerConfig
        ):
            raise TypeError(
                f"planner_config must be a PlannerConfig, got {type(self.planner_config).__name__}"
            )
        from hpso_cpp.planning import as_method

        as_method(self.planner)
        if self.perception == "oracle" and not (
            self.camera is None or isinstance(self.camera, ViewGeometry)
        ):
            raise TypeError(
                f"the oracle takes a ViewGeometry as camera, got {type(self.camera).__name__}"
            )


def planner_seed(trial_seed: int, plan_index: int) -> int:
    """Planner seed of plan ``plan_index`` (0 for the first) of a trial."""
    return int(trial_seed) * PLANS_PER_SEED + int(plan_index)


# --------------------------------------------------------------------------------------------
# results


@dataclass(frozen=True)
class PlanEvent:
    """One planning call of a loop trial.

    Attributes
    ----------
    step : int
        Steps walked before the plan.
    trigger : str
        ``"initial"``, ``"periodic"``, ``"blocked"`` (a map change blocked the current path)
        or ``"map_changed"``.
    seed : int
        Planner seed.
    adopted : bool
        The robot follows the new path (False: the current path was kept).
    collision_free : bool
        The planner's verdict on the ground map.
    start_shifted : bool
        The believed position lay inside a clearance and the plan started from the nearest
        free cell.
    planning_ms : float
        Wall time of the call (clearance map, context, plan).
    note : str
        Why a path was kept or none was walked, or empty; for people (:attr:`status` and
        :attr:`reach` are the structured verdicts).
    status : str
        The planner's :class:`~hpso_cpp._core.PlanStatus` label (``"found"``,
        ``"not_found"``, ``"budget"``, ``"no_way"``), or empty when no plan ran (no map cell
        outside every clearance).
    reach : str
        The reachability check's :class:`~hpso_cpp._core.Reach` label (``"joined"``,
        ``"start_blocked"``, ``"finish_blocked"``, ``"apart"``), or empty when it did not run.
    """

    step: int
    trigger: str
    seed: int
    adopted: bool
    collision_free: bool
    start_shifted: bool
    planning_ms: float
    note: str = ""
    status: str = ""
    reach: str = ""

    @property
    def no_way(self) -> bool:
        """The reachability check refused the plan: no way on the ground map (the robot
        stops)."""
        return self.status == _NO_WAY_STATUS


def stopped_on_no_way(trial: Mapping[str, Any]) -> bool:
    """Whether a trial's JSON record (:meth:`VisionTrialResult.to_dict`) holds a plan the
    reachability check refused (:attr:`PlanEvent.no_way`). Records written before the plans
    carried their status are read by the note, which began with :data:`NO_WAY_NOTE`. A
    record without plans made none, so none was refused."""
    for event in trial.get("plans", ()):
        status = event.get("status")
        if status == _NO_WAY_STATUS or (
            status is None and str(event.get("note", "")).startswith(NO_WAY_NOTE)
        ):
            return True
    return False


@dataclass(frozen=True)
class VisionTrialResult:
    """Outcome of one closed-loop trial.

    Attributes
    ----------
    trial : TrialResult
        The walk's checks, with the reasons of :class:`TrialResult` (``"success"``,
        ``"contact"``, ``"fall"``, ``"timeout"``, ``"left_field"``, ``"not_across"``,
        ``"no_steps"``).
    perception : str
    replan_every : int
    plans : tuple of PlanEvent
        Every planning call, the first included.
    frames : int
        Observations made.
    render_ms, vision_ms, planning_ms, walking_ms : float
        Wall time spent rendering, perceiving and mapping, planning, and stepping, posing and
        checking the walk.
    map_iou : float
        Final ground map against the true field (intersection over union of obstacle cells).
    paths : tuple of numpy.ndarray
        The adopted paths in field metres, in order.
    """

    trial: TrialResult
    perception: str
    replan_every: int
    plans: tuple[PlanEvent, ...]
    frames: int
    render_ms: float
    vision_ms: float
    planning_ms: float
    walking_ms: float
    map_iou: float
    paths: tuple[npt.NDArray[np.float64], ...] = dataclass_field(repr=False)

    @property
    def success(self) -> bool:
        """The trial succeeded."""
        return self.trial.success

    @property
    def reason(self) -> str:
        """End reason, as in :class:`TrialResult`."""
        return self.trial.reason

    @property
    def seed(self) -> int:
        """Trial seed."""
        return self.trial.seed

    @property
    def replans(self) -> int:
        """Planning calls after the first."""
        return max(0, len(self.plans) - 1)

    @property
    def total_ms(self) -> float:
        """Render, vision, planning and walking time together."""
        return self.render_ms + self.vision_ms + self.planning_ms + self.walking_ms

    def to_dict(self, include_walk: bool = False) -> dict[str, Any]:
        """A JSON-ready dictionary (walked poses and paths only with ``include_walk``)."""
        record: dict[str, Any] = {
            "trial": self.trial.to_dict(include_walk),
            "perception": self.perception,
            "replan_every": self.replan_every,
            "replans": self.replans,
            "plans": [dataclasses.asdict(event) for event in self.plans],
            "frames": self.frames,
            "render_ms": self.render_ms,
            "vision_ms": self.vision_ms,
            "planning_ms": self.planning_ms,
            "walking_ms": self.walking_ms,
            "map_iou": self.map_iou,
        }
        if include_walk:
            record["paths"] = [path.tolist() for path in self.paths]
        return record

    def to_json(self, include_walk: bool = False) -> str:
        """:meth:`to_dict` as a JSON string."""
        return json.dumps(self.to_dict(include_walk))


# --------------------------------------------------------------------------------------------
# planning on the ground map


class _Plan(NamedTuple):
    """One plan on the ground map: the path in field metres (None: nothing to walk), the
    planner's verdict on the map, whether the start was shifted, a note for people, and the
    plan's status and reachability labels (see :class:`PlanEvent`)."""

    path: npt.NDArray[np.float64] | None
    collision_free: bool
    shifted: bool
    note: str = ""
    status: str = ""
    reach: str = ""


class _Planner:
    """Plans on ground-map snapshots of one field and checks paths against them."""

    def __init__(self, field: Field, config: LoopConfig) -> None:
        self.field = field
        self.resolution = float(config.resolution)
        self.safety_px = field.safety_width_m / self.resolution
        self.half_px = 0.5 * self.safety_px
        self.config = config
        rows, cols = field.shape(self.resolution)
        upper = np.array([cols - 1.0, rows - 1.0])
        self.upper = upper
        self.finish_px = np.clip(field.finish_px(self.resolution), 0.0, upper)
        self._clearance: npt.NDArray[np.float32] | None = None

    def update_map(self, occupancy: npt.NDArray[np.uint8]) -> None:
        """Remember the occupancy with the map's outermost cells set (the robot must stay on
        the map, so the planner keeps half a safety width from its edges too) as the core's
        :class:`ObstacleMap`, whose distance map (pixels) is the clearance."""
        framed = np.array(occupancy, dtype=np.uint8, copy=True)
        framed[[0, -1], :] = 1
        framed[:, [0, -1]] = 1
        self.occupancy = framed
        self.obstacle_map = _core.ObstacleMap(framed, self.resolution, _core.MapEdge.FREE)
        self._clearance = np.asarray(self.obstacle_map.distance)

    @property
    def clearance(self) -> npt.NDArray[np.float32]:
        assert self._clearance is not None
        return self._clearance

    def to_px(self, point_m: npt.ArrayLike) -> npt.NDArray[np.float64]:
        return np.clip(self.field.to_pixels(point_m, self.resolution), 0.0, self.upper)

    def blocked(self, path_m: npt.NDArray[np.float64], from_arc: float) -> bool:
        """The path, from arc length ``from_arc`` (metres) on, enters a clearance: a sample
        every half cell along it lies where the core's distance map (:meth:`update_map`) is
        below half the safety width less the tolerance."""
        step = 0.5 * self.resolution
        points: list[npt.NDArray[np.float64]] = []
        arc = 0.0
        for a, b in zip(path_m[:-1], path_m[1:]):
            length = float(np.hypot(*(b - a)))
            if length <= 0.0:
                continue
            t = np.arange(0.0, length, step)
            keep = arc + t >= from_arc
            points.append(a + (t[keep, None] / length) * (b - a))
            arc += length
        points.append(path_m[-1:])
        samples = np.vstack(points)
        if len(samples) == 0:
            return False
        px = np.round(self.to_px(samples)).astype(np.int64)
        values = self.clearance[px[:, 1], px[:, 0]]
        return bool(np.any(values < self.half_px - _BLOCK_TOLERANCE_PX))

    def free_start(
        self, believed_m: npt.NDArray[np.float64]
    ) -> tuple[npt.NDArray[np.float64] | None, bool]:
        """Planning start in pixels and whether it was shifted; None when nowhere is free."""
        start = self.to_px(believed_m)
        col, row = (int(v) for v in np.round(start))
        if self.clearance[row, col] >= self.half_px:
            return start, False
        rows, cols = np.nonzero(self.clearance >= self.half_px + 1.0)
        if len(rows) == 0:
            return None, True
        nearest = int(np.argmin((cols - start[0]) ** 2 + (rows - start[1]) ** 2))
        return np.array([float(cols[nearest]), float(rows[nearest])]), True

    def plan(self, believed_m: npt.NDArray[np.float64], seed: int) -> _Plan:
        """Plan from the believed position, on a lazy context: the planner's reachability
        check runs before the potential field, which a refused plan never computes."""
        from hpso_cpp.planning import context, plan
        from hpso_cpp.problems import make_problem
        from hpso_cpp.walking.trial import paths_to_field

        start, shifted = self.free_start(believed_m)
        if start is None:
            return _Plan(None, False, True, "no map cell outside every clearance")
        problem = make_problem(
            self.obstacle_map,
            start=start,
            finish=self.finish_px,
            safety_width=self.safety_px,
            resolution=self.resolution,
        )
        planning_context = context(problem, lazy_field=True)  # no field for a refused plan
        result = plan(planning_context, self.config.planner_config, self.config.planner, seed)
        status = result.status.label
        reach = "" if result.reach is None else result.reach.label
        if result.status == _core.PlanStatus.NO_WAY:
            return _Plan(None, False, shifted, f"{NO_WAY_NOTE} ({reach})", status, reach)
        path = paths_to_field(np.asarray(result.path), self.resolution)
        if shifted:
            path = np.vstack([believed_m[None, :], path])
        else:
            path[0] = believed_m
        keep = np.concatenate([[True], np.hypot(*np.diff(path, axis=0).T) > 1e-9])
        path = path[keep]
        free = bool(result.collision_free)
        if len(path) < 2:
            return _Plan(None, free, shifted, "the plan has no length", status, reach)
        return _Plan(path, free, shifted, "", status, reach)


def _length(path: npt.NDArray[np.float64]) -> float:
    return float(np.hypot(*np.diff(path, axis=0).T).sum())


def _remaining(
    path: npt.NDArray[np.float64], progress: float, here: npt.NDArray[np.float64]
) -> float:
    """Length still to walk on ``path``: from ``here`` to the point at arc ``progress``, then
    along the path to its end."""
    lengths = np.hypot(*np.diff(path, axis=0).T)
    arcs = np.concatenate([[0.0], np.cumsum(lengths)])
    if progress >= arcs[-1]:
        return float(np.hypot(*(path[-1] - here)))
    k = int(np.searchsorted(arcs, progress, side="right")) - 1
    point = path[k] + (progress - arcs[k]) / max(lengths[k], 1e-12) * (path[k + 1] - path[k])
    return float(np.hypot(*(point - here))) + float(arcs[-1] - progress)


def _signed_to_finish(field: Field, point: npt.NDArray[np.float64]) -> float:
    """Distance of ``point`` before the finish line (negative beyond it), metres."""
    a = np.asarray(field.finish[0], dtype=np.float64)
    b = np.asarray(field.finish[1], dtype=np.float64)
    normal = np.array([-(b - a)[1], (b - a)[0]]) / float(np.hypot(*(b - a)))
    if float(normal @ (np.asarray(field.start) - a)) < 0.0:
        normal = -normal
    return float(normal @ (point - a))


def _at_finish(field: Field, point: npt.NDArray[np.float64], margin: float) -> bool:
    """Whether ``point`` lies within ``margin`` before the finish line or beyond it, alongside
    the line (its projection on the line within ``margin`` of the segment). A FIRA finish line
    spans the field, so every point of the field is alongside it; the short line through a
    bitmap map's goal point is not crossed by a detour that passes beyond its extension."""
    a = np.asarray(field.finish[0], dtype=np.float64)
    b = np.asarray(field.finish[1], dtype=np.float64)
    length = float(np.hypot(*(b - a)))
    along = float((point - a) @ (b - a)) / length
    return _signed_to_finish(field, point) <= margin and -margin <= along <= length + margin


def _initial_heading(field: Field) -> float:
    """Facing the finish line: along its normal, from the start side."""
    a = np.asarray(field.finish[0], dtype=np.float64)
    b = np.asarray(field.finish[1], dtype=np.float64)
    normal = np.array([-(b - a)[1], (b - a)[0]])
    if float(normal @ (np.asarray(field.start) - a)) > 0.0:
        normal = -normal
    return math.atan2(float(normal[1]), float(normal[0]))


# --------------------------------------------------------------------------------------------
# the trial


def run_loop_trial(
    field: Field | WalkingSession,
    config: LoopConfig | None = None,
    *,
    preset: str | GaitPreset = "adult",
    seed: int | None = None,
) -> VisionTrialResult:
    """Walk from the start to the finish line, seeing, mapping and re-planning on the way.

    Parameters
    ----------
    field : Field or WalkingSession
        The field, or a ready session on it (its preset wins; the camera mode needs one built
        with ``visuals=True``). A Field builds a session for this call only.
    config : LoopConfig, optional
        Perception, re-planning and checking settings; default ``LoopConfig()`` (oracle).
    preset : str or GaitPreset, default "adult"
    seed : int or None
        Trial seed (gait, perception, planner seeds); None draws one (see the result).

    Returns
    -------
    VisionTrialResult

    Raises
    ------
    TypeError, ValueError
        On a bad field, configuration, preset or seed.
    ImportError
        For the camera mode when the perception modules are missing.
    """
    if config is None:
        config = LoopConfig()
    if not isinstance(config, LoopConfig):
        raise TypeError(f"config must be a LoopConfig, got {type(config).__name__}")
    trial_seed = _checks.draw_seed(seed, limit=2**64 // PLANS_PER_SEED)
    if isinstance(field, WalkingSession):
        return _loop(field, config, trial_seed)
    if not isinstance(field, Field):
        raise TypeError(f"field must be a Field or WalkingSession, got {type(field).__name__}")
    with WalkingSession(field, preset, visuals=config.perception == "camera") as session:
        return _loop(session, config, trial_seed)


def _trigger(config: LoopConfig, steps_on_path: int, dirty: bool, changed: bool) -> str | None:
    """Why to re-plan after a step: ``'periodic'``, ``'map_changed'``, ``'check'`` (the map
    changed: re-plan if the current path is now blocked) or None."""
    if (
        config.replan_every
        and steps_on_path >= config.replan_every
        and (dirty or not config.skip_unchanged)
    ):
        return "periodic"
    if changed and config.on_change == "any":
        return "map_changed"
    if changed and config.on_change == "blocked":
        return "check"
    return None


def _check_trial(session: WalkingSession, config: LoopConfig, walk: WalkResult) -> TrialResult:
    """The walk replayed and checked as a trial (what the robot's body touched, and when)."""
    motion = motion_from_walk(session, walk, config.tick_hz, config.time_limit)
    return check_walk(
        session,
        motion,
        seed=walk.seed,
        localisation=config.localisation,
        tick_hz=config.tick_hz,
        clearance_hz=config.clearance_hz,
        time_limit=config.time_limit,
    )


def _loop(session: WalkingSession, config: LoopConfig, seed: int) -> VisionTrialResult:
    field = session.field
    preset = session.preset
    max_steps = int(math.floor(config.time_limit / preset.step_period + 1e-9))
    if max_steps + 1 > PLANS_PER_SEED:
        raise ValueError(
            f"time_limit allows {max_steps} steps; at most {PLANS_PER_SEED - 1} fit the "
            "planner seed scheme"
        )
    perception: _Perception = _make_perception(session, config, seed)
    planner = _Planner(field, config)
    use_truth = config.localisation == "truth"
    walking_ms = 0.0
    planning_ms = 0.0

    start = Pose2D(float(field.start[0]), float(field.start[1]), _initial_heading(field))
    gait = Gait(preset, seed)
    odometry = DeadReckoning(start)
    true_pose = start
    events: list[PlanEvent] = []
    paths: list[npt.NDArray[np.float64]] = []
    follower: PathFollower | None = None
    current: npt.NDArray[np.float64] | None = None
    skip_arc = 0.0  # the step-out segment of a shifted start is not checked for blocking

    def believed() -> Pose2D:
        return true_pose if use_truth else odometry.pose

    def replan(step: int, trigger: str) -> None:
        nonlocal follower, current, skip_arc, planning_ms
        started = time.perf_counter()
        pose = believed()
        here = np.array([pose.x, pose.y])
        planner.update_map(perception.occupancy())
        index = len(events)
        plan_seed = planner_seed(seed, index)
        planned = planner.plan(here, plan_seed)
        path, free, shifted, note = planned[:4]
        adopt = path is not None
        if path is not None and current is not None and follower is not None:
            progress = follower.tracked_progress or 0.0
            clear = not planner.blocked(current, max(progress, skip_arc))
            if clear and not free:
                adopt, note = False, "the new plan touches obstacles; the current path is clear"
            elif clear and _length(path) >= ADOPT_RATIO * _remaining(current, progress, here):
                adopt, note = False, "the current path is clear and not much longer"
        if planned.status == _NO_WAY_STATUS:
            follower = None  # stop: every way on the map is closed
        if path is not None and adopt:
            follower = PathFollower(path, preset, finish=field.finish)
            current = path
            skip_arc = float(np.hypot(*(path[1] - path[0]))) if shifted else 0.0
            paths.append(path)
        elapsed = (time.perf_counter() - started) * 1e3
        planning_ms += elapsed
        status, reach = planned.status, planned.reach
        events.append(
            PlanEvent(step, trigger, plan_seed, adopt, free, shifted, elapsed, note, status, reach)
        )

    for k in range(config.start_scan):
        turn = 2.0 * math.pi * k / config.start_scan
        turned = [Pose2D(p.x, p.y, p.heading + turn) for p in (true_pose, believed())]
        perception.observe(turned[0], turned[1], SCAN_HEAD_PITCH_DEG)
    perception.observe(true_pose, believed())
    replan(0, "initial")
    outcomes: list[StepOutcome] = []
    finished = False
    steps_on_path = 0
    dirty = False  # the map changed since the last plan
    stop_margin = 0.5 * field.safety_width_m
    while follower is not None and len(outcomes) < max_steps:
        started = time.perf_counter()
        estimate = believed()
        command = follower.command(estimate)
        if follower.finished:
            finished = True
            walking_ms += (time.perf_counter() - started) * 1e3
            break
        outcome = gait.step(true_pose, command, estimate)
        outcomes.append(outcome)
        walking_ms += (time.perf_counter() - started) * 1e3
        if outcome.fall is not None:
            break
        true_pose = outcome.pose_after
        odometry.update(command)
        centre = np.array([[true_pose.x, true_pose.y]])
        if not (0.0 <= true_pose.x <= field.width and 0.0 <= true_pose.y <= field.height):
            break
        if field.obstacles and float(session.centre_distances(centre).min()) <= 0.0:
            break  # the centre is inside an obstacle: the trial has failed by now
        steps_on_path += 1
        changed = perception.observe(true_pose, believed())
        dirty = dirty or changed
        here = believed()
        if _at_finish(field, np.array([here.x, here.y]), stop_margin):
            continue
        trigger = _trigger(config, steps_on_path, dirty, changed)
        if trigger == "check" and current is not None:
            checked = time.perf_counter()
            planner.update_map(perception.occupancy())
            progress = follower.tracked_progress or 0.0
            blocked = planner.blocked(current, max(progress, skip_arc))
            trigger = "blocked" if blocked else None
            planning_ms += (time.perf_counter() - checked) * 1e3
        if trigger is not None and trigger != "check":
            replan(len(outcomes), trigger)
            steps_on_path = 0
            dirty = False

    started = time.perf_counter()
    fall = outcomes[-1].fall if outcomes else None
    trial = _check_trial(session, config, WalkResult(tuple(outcomes), finished, fall, seed, start))
    walking_ms += (time.perf_counter() - started) * 1e3
    return VisionTrialResult(
        trial=trial,
        perception=config.perception,
        replan_every=config.replan_every,
        plans=tuple(events),
        frames=perception.frames,
        render_ms=perception.render_ms,
        vision_ms=perception.vision_ms,
        planning_ms=planning_ms,
        walking_ms=walking_ms,
        map_iou=perception.iou(),
        paths=tuple(paths),
    )
