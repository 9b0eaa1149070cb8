"""Turn a planned polyline into humanoid step commands: pure pursuit with side-step correction.

The :class:`PathFollower` tracks its progress along the planned path (field metres, the frame
of :mod:`hpso_cpp.walking.gait`), aims at a point ``lookahead`` metres further along it and
produces one :class:`~hpso_cpp.walking.gait.StepCommand` per call:

* heading error ``alpha`` = bearing of the lookahead point minus the heading (radians);
* ``|alpha|`` above the preset's ``turn_in_place_threshold``: the robot turns in place
  (``forward = side = 0``, ``turn`` clamped to the in-place limit);
* otherwise it walks: ``turn = heading_gain * alpha``, ``forward = forward_max * cos(alpha)``
  (shortened while turning, see :attr:`FollowerConfig.turn_slowdown`, and near the end of the
  path), and a side step of ``-cross_track_gain`` times the signed cross-track error,
  expressed in the robot frame, pulls the body back onto the line;
* every command is clamped into the preset's :class:`~hpso_cpp.walking.gait.GaitLimits`, so a
  follower never makes the robot fall by exceeding them.

The planned path ends on the finish line; both feet must cross it, so the follower walks on past
the last vertex by ``overshoot`` metres: perpendicular to the finish line when it is given (first
reaching it if the path stops short), along the last segment otherwise. The follower is
:attr:`~PathFollower.finished` once the estimate passes the end of that extended path; whether
the trial succeeded is for the caller to decide.

:func:`iter_steps` and :func:`walk_steps` close the loop with a
:class:`~hpso_cpp.walking.gait.Gait` (no collision checking, no physics), using either the true
pose or dead reckoning from the robot's own commands as the follower's estimate.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterator
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from hpso_cpp._checks import non_negative, real
from hpso_cpp._config_dict import ConfigDict

from .gait import (
    STAND_STILL,
    DeadReckoning,
    Gait,
    GaitPreset,
    Pose2D,
    StepCommand,
    StepOutcome,
    gait_preset,
    wrap_angle,
)

__all__ = [
    "LOCALISATION_MODES",
    "MIN_SEGMENT",
    "OVERSHOOT_MARGIN",
    "FollowerConfig",
    "PathFollower",
    "WalkResult",
    "default_overshoot",
    "iter_steps",
    "start_pose",
    "walk",
    "walk_steps",
]

#: Pose estimates the follower can be fed: the true pose, or odometry from the commands.
LOCALISATION_MODES = ("truth", "odometry")


@dataclass(frozen=True)
class FollowerConfig(ConfigDict):
    """Tuning of :class:`PathFollower`.

    Attributes
    ----------
    lookahead : float
        Distance along the path from the tracked progress to the aim point, metres.
    heading_gain : float
        Fraction of the heading error turned per walking step (before clamping).
    cross_track_gain : float
        Side step per metre of cross-track error (fraction of the error corrected per step,
        before clamping); 0 switches side-step correction off.
    goal_tolerance : float
        The follower is finished once it is less than this many metres short of the end of the
        extended path (or past it).
    slow_down_near_goal : bool
        Shorten the forward step so that the last step lands on the end rather than past it.
    search_back, search_ahead : float
        Window (metres of arc length behind and ahead of the tracked progress) in which the
        nearest path point is looked for while following, so that a path passing close to
        itself does not make the progress jump.
    turn_slowdown : float
        How much the forward step shrinks while turning: it is multiplied by
        ``1 - turn_slowdown * |alpha| / turn_in_place_threshold`` (floored at 0), so that the
        body does not swing wide of a corner while the walking turn limit is still turning it.

    Notes
    -----
    The defaults (lookahead of 1.5 maximal steps, ``turn_slowdown`` 0.9) were chosen on H-PSO
    paths of random fields with the noisy presets and true-pose localisation: against a
    lookahead of 2 steps without slow-down they halved the 90th percentile of the largest
    cross-track error (adult 0.071 -> 0.030 m, kid 0.034 -> 0.018 m) for about 10 % more steps.
    """

    lookahead: float = 0.21
    heading_gain: float = 1.0
    cross_track_gain: float = 0.5
    goal_tolerance: float = 0.02
    slow_down_near_goal: bool = True
    search_back: float = 0.25
    search_ahead: float = 0.60
    turn_slowdown: float = 0.9

    def __post_init__(self) -> None:
        lookahead = non_negative(self.lookahead, "lookahead")
        if lookahead == 0.0:
            raise ValueError("lookahead must be positive")
        object.__setattr__(self, "lookahead", lookahead)
        for name in (
            "heading_gain",
            "cross_track_gain",
            "goal_tolerance",
            "search_back",
            "search_ahead",
            "turn_slowdown",
        ):
            object.__setattr__(self, name, non_negative(getattr(self, name), name))
        if not isinstance(self.slow_down_near_goal, (bool, np.bool_)):
            raise TypeError(
                f"slow_down_near_goal must be a bool, got {type(self.slow_down_near_goal).__name__}"
            )
        object.__setattr__(self, "slow_down_near_goal", bool(self.slow_down_near_goal))

    @classmethod
    def for_preset(cls, preset: GaitPreset | str, **changes: object) -> FollowerConfig:
        """Defaults scaled to a robot: lookahead of 1.5 maximal forward steps.

        Parameters
        ----------
        preset : GaitPreset or str
            The robot preset (or its name).
        **changes
            Fields to override, as in :func:`dataclasses.replace`.

        Returns
        -------
        FollowerConfig
            The scaled configuration.
        """
        step = gait_preset(preset).limits.forward_max
        base = cls(lookahead=max(1.5 * step, 1e-3))
        return dataclasses.replace(base, **changes)  # type: ignore[arg-type]


#: Consecutive path points closer than this (metres) are merged into one.
MIN_SEGMENT = 1e-9

#: Extra distance (metres) past the finish line beyond the rear heel, so that a walk that ends
#: up to ``goal_tolerance`` short of its end point still has both feet across.
OVERSHOOT_MARGIN = 0.05


def default_overshoot(preset: GaitPreset | str) -> float:
    """How far past the finish line the body centre should stop, metres.

    Half a foot length plus half a maximal step (the rear heel is at most that far behind the
    centre) plus :data:`OVERSHOOT_MARGIN`: 0.23 m for the adult preset, 0.13 m for the kid, both
    inside the rules' end zones (0.5 m and 0.3 m deep) with the front toes.
    """
    chosen = gait_preset(preset)
    return 0.5 * chosen.foot_length + 0.5 * chosen.limits.forward_max + OVERSHOOT_MARGIN


class _Nearest(NamedTuple):
    """Nearest point of the path to a query point."""

    arc: float  # arc length of the nearest point, metres
    segment: int  # index of its segment
    along: float  # unclamped coordinate of the query along that segment, metres from its start
    offset: float  # signed distance (+ towards the segment's +90 deg side), metres


def _as_path(path_m: npt.ArrayLike, name: str = "path_m") -> np.ndarray:
    """Validate a polyline and return a fresh float64 (K, 2) array without repeated vertices."""
    if isinstance(path_m, (str, bytes)):
        raise TypeError(f"{name} must be an array of shape (K, 2), got {type(path_m).__name__}")
    try:
        raw = np.asarray(path_m)
    except (TypeError, ValueError) as error:
        raise TypeError(f"{name} must be an array of shape (K, 2): {error}") from None
    if raw.dtype == np.bool_ or not (
        np.issubdtype(raw.dtype, np.integer) or np.issubdtype(raw.dtype, np.floating)
    ):
        raise TypeError(f"{name} must hold real numbers, got dtype {raw.dtype}")
    if raw.ndim != 2 or raw.shape[1] != 2:
        raise ValueError(f"{name} must have shape (K, 2), got {raw.shape}")
    if raw.shape[0] < 2:
        raise ValueError(f"{name} needs at least 2 points, got {raw.shape[0]}")
    path = np.array(raw, dtype=np.float64, copy=True)
    if not np.all(np.isfinite(path)):
        raise ValueError(f"{name} must be finite")
    kept = [0]
    for k in range(1, len(path)):
        step = path[k] - path[kept[-1]]
        if math.hypot(float(step[0]), float(step[1])) > MIN_SEGMENT:
            kept.append(k)
    if len(kept) < 2:
        raise ValueError(f"{name} must not have all points equal")
    return np.array(path[kept], dtype=np.float64)


def _as_finish(finish: object) -> np.ndarray:
    """Validate a finish line ``((x0, y0), (x1, y1))`` in metres and return it as (2, 2)."""
    line = _as_path(finish, "finish")  # type: ignore[arg-type]
    if line.shape != (2, 2):
        raise ValueError(f"finish must be two distinct points ((x0, y0), (x1, y1)), got {line}")
    return line


class PathFollower:
    """Follow a planned polyline with step commands.

    Parameters
    ----------
    path_m : array_like, shape (K, 2)
        The planned path in field metres, from the start point to the finish line, ``K >= 2``
        finite points, not all equal (consecutive points closer than :data:`MIN_SEGMENT` are
        merged). Copied.
    preset : GaitPreset or str
        Robot preset (or its name): limits and the turn-in-place threshold.
    config : FollowerConfig, optional
        Tuning; default :meth:`FollowerConfig.for_preset`.
    finish : ((x0, y0), (x1, y1)), optional
        Finish line in field metres (e.g. ``Field.finish``). When given, the path is extended
        perpendicular to it, away from the start, until ``overshoot`` metres past it.
    overshoot : float, optional
        How far (metres) to walk past the last vertex (past the finish line when given).
        Default: :func:`default_overshoot` of the preset.

    Attributes
    ----------
    preset : GaitPreset
        The preset in use.
    config : FollowerConfig
        The configuration in use.
    overshoot : float
        The overshoot in use, metres.
    """

    def __init__(
        self,
        path_m: npt.ArrayLike,
        preset: GaitPreset | str,
        config: FollowerConfig | None = None,
        finish: tuple[tuple[float, float], tuple[float, float]] | None = None,
        overshoot: float | None = None,
    ) -> None:
        path = _as_path(path_m)
        self.preset = gait_preset(preset)
        if config is None:
            config = FollowerConfig.for_preset(self.preset)
        if not isinstance(config, FollowerConfig):
            raise TypeError(f"config must be a FollowerConfig, got {type(config).__name__}")
        self.config = config
        if overshoot is None:
            overshoot = default_overshoot(self.preset)
        self.overshoot = non_negative(overshoot, "overshoot")

        last = path[-1]
        last_dir = (path[-1] - path[-2]) / np.linalg.norm(path[-1] - path[-2])
        if finish is None:
            direction, extension = last_dir, self.overshoot
            self._finish: np.ndarray | None = None
        else:
            line = _as_finish(finish)
            self._finish = line
            along_line = (line[1] - line[0]) / np.linalg.norm(line[1] - line[0])
            direction = np.array([-along_line[1], along_line[0]])
            towards = float(direction @ (last - path[0]))
            if towards < 0.0 or (towards == 0.0 and float(direction @ last_dir) < 0.0):
                direction = -direction
            ahead = float(direction @ (line[0] - last))  # > 0: the line is still ahead
            extension = max(ahead, 0.0) + self.overshoot
        self._path = path
        self._path.flags.writeable = False
        vertices = path if extension == 0.0 else np.vstack([path, last + extension * direction])
        self._vertices = vertices
        self._vertices.flags.writeable = False
        self._starts = vertices[:-1]
        deltas = vertices[1:] - vertices[:-1]
        self._lengths = np.linalg.norm(deltas, axis=1)
        self._tangents = deltas / self._lengths[:, None]
        self._arc = np.concatenate([[0.0], np.cumsum(self._lengths)])
        #: per segment: start x, start y, unit tangent x, y, length, arc length at the start
        self._segments = [
            (float(a[0]), float(a[1]), float(t[0]), float(t[1]), float(n), float(s0))
            for a, t, n, s0 in zip(self._starts, self._tangents, self._lengths, self._arc[:-1])
        ]
        self._progress: float | None = None
        self._finished = False

    # ---------------------------------------------------------------------------------------
    # geometry

    @property
    def path(self) -> np.ndarray:
        """The planned path as given (read-only copy, float64 (K, 2), metres)."""
        return self._path

    @property
    def extended_path(self) -> np.ndarray:
        """The path with the overshoot vertex appended (read-only, float64 (M, 2), metres)."""
        return self._vertices

    @property
    def length(self) -> float:
        """Arc length of the planned path, metres."""
        return float(self._arc[len(self._path) - 1])

    @property
    def extended_length(self) -> float:
        """Arc length of the extended path, metres."""
        return float(self._arc[-1])

    def _nearest(self, estimate: Pose2D, window: tuple[float, float] | None = None) -> _Nearest:
        """Nearest path point; with ``window``, among the segments overlapping that arc range.

        Plain Python over the segments: planned paths have tens of vertices at most, where
        this is several times faster than numpy's per-call overhead.
        """
        px, py = estimate.x, estimate.y
        best: tuple[float, int, float, float, float] | None = None  # dist2, k, along, t, offset
        for restrict in (True, False) if window is not None else (False,):
            for k, (x0, y0, tx, ty, length, arc0) in enumerate(self._segments):
                if restrict and window is not None:
                    if arc0 + length < window[0] or arc0 > window[1]:
                        continue
                rx, ry = px - x0, py - y0
                along = rx * tx + ry * ty
                clamped = 0.0 if along < 0.0 else (length if along > length else along)
                offset = ry * tx - rx * ty
                dist2 = (along - clamped) ** 2 + offset * offset
                if best is None or dist2 < best[0]:
                    best = (dist2, k, along, clamped, offset)
            if best is not None:
                break
        assert best is not None  # at least one segment exists
        dist2, k, along, clamped, offset = best
        signed = math.copysign(math.sqrt(dist2), offset) if dist2 > 0.0 else 0.0
        return _Nearest(self._segments[k][5] + clamped, k, along, signed)

    def _point_at(self, arc: float) -> tuple[float, float]:
        """Point at arc length ``arc``; beyond the end it continues along the last segment."""
        segment = self._segments[-1]
        for candidate in self._segments:
            if arc < candidate[5] + candidate[4]:
                segment = candidate
                break
        x0, y0, tx, ty, _, arc0 = segment
        along = max(arc - arc0, 0.0)
        return (x0 + along * tx, y0 + along * ty)

    def progress(self, estimate: Pose2D) -> float:
        """Arc length (metres, along the extended path) of the path point nearest ``estimate``.

        Stateless: searches the whole path, unlike the windowed tracking inside :meth:`command`.
        """
        return self._nearest(_check_pose(estimate)).arc

    def cross_track_error(self, estimate: Pose2D) -> float:
        """Signed distance (metres) from the extended path to ``estimate``.

        Positive on the side the path's tangent would call ``+side`` (towards ``+90`` degrees
        from the direction of travel, the robot's right on a y-down picture), negative on the
        other. Stateless, like :meth:`progress`.
        """
        return self._nearest(_check_pose(estimate)).offset

    # ---------------------------------------------------------------------------------------
    # following

    @property
    def finished(self) -> bool:
        """True once an estimate passed to :meth:`command` reached the end of the extended path."""
        return self._finished

    @property
    def tracked_progress(self) -> float | None:
        """Arc length (metres) the follower has reached so far (None before the first command)."""
        return self._progress

    def reset(self) -> None:
        """Forget the tracked progress and the finished flag (start following again)."""
        self._progress = None
        self._finished = False

    def command(self, estimate: Pose2D) -> StepCommand:
        """One step command from the current pose estimate.

        Parameters
        ----------
        estimate : Pose2D
            Where the robot believes it is (field metres, radians).

        Returns
        -------
        StepCommand
            A step within ``preset.limits``; :data:`~hpso_cpp.walking.gait.STAND_STILL` once
            :attr:`finished`.
        """
        estimate = _check_pose(estimate)
        config, limits = self.config, self.preset.limits
        if self._finished:
            return STAND_STILL
        if self._progress is None:
            near = self._nearest(estimate)
        else:
            window = (self._progress - config.search_back, self._progress + config.search_ahead)
            near = self._nearest(estimate, window)
        tracked = near.arc if self._progress is None else max(self._progress, near.arc)
        self._progress = tracked

        last = len(self._lengths) - 1
        remaining = self.extended_length - tracked
        if near.segment == last:
            remaining = float(self._lengths[last]) - near.along
        if near.segment == last and remaining <= config.goal_tolerance:
            self._finished = True
            return STAND_STILL

        aim = self._point_at(tracked + config.lookahead)
        bearing = math.atan2(aim[1] - estimate.y, aim[0] - estimate.x)
        alpha = wrap_angle(bearing - estimate.heading)
        if abs(alpha) > self.preset.turn_in_place_threshold:
            return limits.clamp(StepCommand(0.0, 0.0, alpha))

        threshold = self.preset.turn_in_place_threshold
        slowdown = 1.0 - config.turn_slowdown * abs(alpha) / threshold if threshold > 0 else 1.0
        forward = limits.forward_max * math.cos(alpha) * max(slowdown, 0.0)
        if config.slow_down_near_goal:
            forward = min(forward, max(remaining, 0.0))
        _, _, tx, ty, _, _ = self._segments[near.segment]
        # correction -gain * offset along the path's +side normal (-t_y, t_x), in the robot frame
        correction = -config.cross_track_gain * near.offset
        side_axis = (-math.sin(estimate.heading), math.cos(estimate.heading))
        side = correction * (-ty * side_axis[0] + tx * side_axis[1])
        turn = config.heading_gain * alpha
        return limits.clamp(StepCommand(forward, side, turn))


def _check_pose(pose: object) -> Pose2D:
    if not isinstance(pose, Pose2D):
        raise TypeError(f"estimate must be a Pose2D, got {type(pose).__name__}")
    return pose


def _check_localisation(localisation: object) -> str:
    if not isinstance(localisation, str):
        raise TypeError(f"localisation must be a str, got {type(localisation).__name__}")
    if localisation not in LOCALISATION_MODES:
        raise ValueError(
            f"localisation must be one of {', '.join(LOCALISATION_MODES)}, got {localisation!r}"
        )
    return localisation


def start_pose(path_m: npt.ArrayLike, heading: float | None = None) -> Pose2D:
    """The pose at the first vertex of a path, facing along its first segment by default.

    Parameters
    ----------
    path_m : array_like, shape (K, 2)
        Path in field metres.
    heading : float, optional
        Heading in radians; default: the direction of the first non-degenerate segment.

    Returns
    -------
    Pose2D
        The start pose.
    """
    path = _as_path(path_m)
    if heading is None:
        delta = path[1] - path[0]
        heading = math.atan2(float(delta[1]), float(delta[0]))
    return Pose2D(float(path[0, 0]), float(path[0, 1]), real(heading, "heading"))


def iter_steps(
    follower: PathFollower,
    gait: Gait,
    start: Pose2D,
    localisation: str = "truth",
) -> Iterator[StepOutcome]:
    """Run follower and gait step by step, yielding each :class:`StepOutcome`.

    The loop stops after a fall (that outcome is the last one yielded) or when the follower is
    finished; it never stops on its own otherwise, so bound it (e.g. with
    :func:`itertools.islice`) and check contacts between steps as the caller needs. Each
    outcome's ``estimate`` holds the pose estimate the command was computed from.

    Parameters
    ----------
    follower : PathFollower
        The follower (its tracked progress is used and updated).
    gait : Gait
        The trial's gait (its random stream is consumed).
    start : Pose2D
        True start pose; the odometry estimate also starts there.
    localisation : {"truth", "odometry"}
        Estimate fed to the follower: the true pose, or dead reckoning from the commands.

    Yields
    ------
    StepOutcome
        One per executed (or fallen) step.
    """
    if not isinstance(follower, PathFollower):
        raise TypeError(f"follower must be a PathFollower, got {type(follower).__name__}")
    if not isinstance(gait, Gait):
        raise TypeError(f"gait must be a Gait, got {type(gait).__name__}")
    if not isinstance(start, Pose2D):
        raise TypeError(f"start must be a Pose2D, got {type(start).__name__}")
    use_truth = _check_localisation(localisation) == "truth"
    odometry = DeadReckoning(start)
    true_pose = start
    while True:
        estimate = true_pose if use_truth else odometry.pose
        cmd = follower.command(estimate)
        if follower.finished:
            return
        outcome = gait.step(true_pose, cmd, estimate)
        yield outcome
        if outcome.fall is not None:
            return
        true_pose = outcome.pose_after
        odometry.update(cmd)


@dataclass(frozen=True)
class WalkResult:
    """Outcome of :func:`walk`.

    Attributes
    ----------
    outcomes : tuple of StepOutcome
        The steps made, in order.
    finished : bool
        The follower reached the end of the extended path (by its estimate).
    fall : str or None
        Why the walk ended in a fall, else None.
    seed : int
        The gait seed used (replays the walk).
    start : Pose2D
        True start pose.
    """

    outcomes: tuple[StepOutcome, ...]
    finished: bool
    fall: str | None
    seed: int
    start: Pose2D

    @property
    def final_pose(self) -> Pose2D:
        """True pose after the last step (the start pose when no step was made)."""
        return self.outcomes[-1].pose_after if self.outcomes else self.start


def walk(
    path_m: npt.ArrayLike,
    preset: GaitPreset | str,
    seed: int | None,
    localisation: str = "truth",
    max_steps: int = 2000,
    *,
    config: FollowerConfig | None = None,
    finish: tuple[tuple[float, float], tuple[float, float]] | None = None,
    overshoot: float | None = None,
    start_heading: float | None = None,
) -> WalkResult:
    """Walk a path with follower and gait only (no collisions, no physics).

    Parameters
    ----------
    path_m : array_like, shape (K, 2)
        Planned path in field metres (see :class:`PathFollower`).
    preset : GaitPreset or str
        Robot preset or its name.
    seed : int or None
        Seed of the trial's gait (noise, drift, hazard); None draws one (see the result).
    localisation : {"truth", "odometry"}
        Pose estimate given to the follower.
    max_steps : int
        Upper bound on the number of steps (>= 0).
    config, finish, overshoot
        Passed to :class:`PathFollower`.
    start_heading : float, optional
        Initial heading in radians; default: along the first segment.

    Returns
    -------
    WalkResult
        Steps, whether the follower finished, the fall reason, the seed.
    """
    if isinstance(max_steps, bool) or not isinstance(max_steps, (int, np.integer)):
        raise TypeError(f"max_steps must be an int, got {type(max_steps).__name__}")
    if max_steps < 0:
        raise ValueError(f"max_steps must be non-negative, got {max_steps}")
    _check_localisation(localisation)
    follower = PathFollower(path_m, preset, config, finish=finish, overshoot=overshoot)
    gait = Gait(follower.preset, seed)
    start = start_pose(follower.path, start_heading)
    outcomes: list[StepOutcome] = []
    steps = iter_steps(follower, gait, start, localisation)
    while len(outcomes) < max_steps:
        outcome = next(steps, None)
        if outcome is None:
            break
        outcomes.append(outcome)
    if outcomes and len(outcomes) == max_steps and outcomes[-1].fall is None:
        # the budget ran out: one more look tells whether the last step reached the end
        last = outcomes[-1]
        if localisation == "truth" or last.estimate is None:
            follower.command(last.pose_after)
        else:
            follower.command(last.estimate.compose(last.commanded))
    fall = outcomes[-1].fall if outcomes else None
    return WalkResult(tuple(outcomes), follower.finished, fall, gait.seed, start)


def walk_steps(
    path_m: npt.ArrayLike,
    preset: GaitPreset | str,
    seed: int | None,
    localisation: str = "truth",
    max_steps: int = 2000,
    *,
    config: FollowerConfig | None = None,
    finish: tuple[tuple[float, float], tuple[float, float]] | None = None,
    overshoot: float | None = None,
    start_heading: float | None = None,
) -> list[StepOutcome]:
    """The steps of :func:`walk` as a list (same arguments); see :func:`walk` for the status."""
    result = walk(
        path_m,
        preset,
        seed,
        localisation,
        max_steps,
        config=config,
        finish=finish,
        overshoot=overshoot,
        start_heading=start_heading,
    )
    return list(result.outcomes)
