"""Footstep sequences: a straight walk, an arc, and the footsteps that follow a planned path.

Every sequence is built from body steps of the kinematic gait layer
(:class:`hpso_cpp.walking.gait.StepCommand`, composed with :meth:`Pose2D.compose`), so it
obeys the same :class:`hpso_cpp.walking.gait.GaitLimits`: step length, lateral step and turn
per step, with the larger in-place turn used whenever a step does not translate. Each body
pose then puts one foot half the foot separation to its side; the feet alternate, the first
step swings the left foot.

Poses are planar and frame-agnostic here; the dynamic walker uses PyBullet's world frame
(z up), in which the side ``heading + pi/2`` is the robot's left.
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt
import shapely

from hpso_cpp._checks import polyline, positive
from hpso_cpp.walking.dynamic.pattern import Footstep
from hpso_cpp.walking.gait import GaitPreset, Pose2D, StepCommand, gait_preset, wrap_angle

__all__ = [
    "feet_clear_of_obstacles",
    "feet_from_steps",
    "foot_outline",
    "path_steps",
    "straight_steps",
    "turn_steps",
]


def _foot(pose: Pose2D, side: str, separation: float) -> Footstep:
    offset = separation / 2.0 if side == "left" else -separation / 2.0
    return Footstep(
        pose.x - offset * math.sin(pose.heading),
        pose.y + offset * math.cos(pose.heading),
        pose.heading,
        side,
    )


def feet_from_steps(
    start: Pose2D, steps: list[StepCommand], separation: float, first: str = "left"
) -> list[Footstep]:
    """The footsteps of a list of body steps, plus a closing step that brings the feet together.

    Parameters
    ----------
    start : Pose2D
        Body pose between the two standing feet.
    steps : list of StepCommand
        Body steps in order.
    separation : float
        Distance between the feet's centres, metres.
    first : str
        Side of the first swinging foot.

    Returns
    -------
    list of Footstep
        ``len(steps) + 1`` footsteps (the two standing feet are not included).
    """
    positive(separation, "separation")
    if first not in ("left", "right"):
        raise ValueError(f"first must be 'left' or 'right', got {first!r}")
    side = first
    pose = start
    feet = []
    for cmd in steps:
        pose = pose.compose(cmd)
        feet.append(_foot(pose, side, separation))
        side = "right" if side == "left" else "left"
    feet.append(_foot(pose, side, separation))
    return feet


def straight_steps(distance: float, preset: GaitPreset | str) -> list[StepCommand]:
    """Equal forward steps, each at most the preset's ``forward_max``, covering ``distance``."""
    distance = positive(distance, "distance")
    limits = gait_preset(preset).limits
    n = math.ceil(distance / limits.forward_max - 1e-9)
    return [StepCommand(distance / n, 0.0, 0.0)] * n


def turn_steps(angle: float, distance: float, preset: GaitPreset | str) -> list[StepCommand]:
    """Turn by ``angle`` radians while walking ``distance`` metres, within the gait limits.

    The walk is split into equal steps that each turn equally; when the turn per step would
    exceed the walking limit, the turn beyond it is made in place, half before and half after
    the walk.
    """
    distance = positive(distance, "distance")
    angle = float(angle)
    preset = gait_preset(preset)
    limits = preset.limits
    walk = straight_steps(distance, preset)
    n = len(walk)
    per_step = max(-limits.turn_max_walking, min(limits.turn_max_walking, angle / n))
    rest = angle - per_step * n
    in_place_n = math.ceil(abs(rest) / limits.turn_max_in_place - 1e-9) if rest else 0
    in_place = [StepCommand(0.0, 0.0, rest / in_place_n)] * in_place_n if in_place_n else []
    half = len(in_place) // 2
    walking = [StepCommand(cmd.forward, 0.0, per_step) for cmd in walk]
    return in_place[:half] + walking + in_place[half:]


def path_steps(
    path: npt.ArrayLike,
    start: Pose2D,
    preset: GaitPreset | str,
    lookahead: float | None = None,
    goal_tolerance: float | None = None,
) -> list[StepCommand]:
    """Body steps that walk along a polyline from ``start`` to its last vertex.

    Each step heads for the point ``lookahead`` metres further along the path than the
    body's projection on it, but not past the next corner: a vertex at which the path turns
    by more than the preset's ``turn_in_place_threshold``. The body walks up to such a
    corner (within a quarter step), turns there and walks on, instead of cutting the bend,
    whose inside is where the obstacle stands that the path bends around. A heading error
    above the threshold is turned in place (at most ``turn_max_in_place`` per step);
    otherwise the step walks forward (at most ``forward_max``, less near the end) and turns
    by the error clamped to ``turn_max_walking``. Every step passes
    :meth:`GaitLimits.violation`.

    Parameters
    ----------
    path : array_like
        ``(N, 2)`` vertices, metres, N >= 2.
    start : Pose2D
        Initial body pose.
    preset : GaitPreset or str
        Gait limits and thresholds.
    lookahead : float, optional
        Carrot distance, default two maximal steps.
    goal_tolerance : float, optional
        Distance to the last vertex at which the walk ends, default a quarter step.

    Returns
    -------
    list of StepCommand
        The steps; walking them with :func:`feet_from_steps` gives the footsteps.
    """
    pts = polyline(path, "path", 2)
    if not isinstance(start, Pose2D):
        raise TypeError(f"start must be a Pose2D, got {type(start).__name__}")
    preset = gait_preset(preset)
    limits = preset.limits
    ahead = 2.0 * limits.forward_max if lookahead is None else positive(lookahead, "lookahead")
    tol = (
        0.25 * limits.forward_max
        if goal_tolerance is None
        else positive(goal_tolerance, "goal_tolerance")
    )
    seg = np.diff(pts, axis=0)
    seg_len = np.hypot(seg[:, 0], seg[:, 1])
    cum = np.concatenate(([0.0], np.cumsum(seg_len)))
    total = float(cum[-1])
    # arc lengths of the corners: vertices where the path turns by more than the threshold
    moving = np.nonzero(seg_len > 0.0)[0]
    corners = []
    for a, b in zip(moving, moving[1:], strict=False):
        turn = wrap_angle(math.atan2(seg[b, 1], seg[b, 0]) - math.atan2(seg[a, 1], seg[a, 0]))
        if abs(turn) > preset.turn_in_place_threshold:
            corners.append(float(cum[b]))
    corner_reached = 0.25 * limits.forward_max

    real = seg_len > 0.0
    real_pts, real_seg, real_len = pts[:-1][real], seg[real], seg_len[real]
    real_cum = cum[:-1][real]

    def project(xy: npt.NDArray[np.float64]) -> float:
        """Arc length of the path's point nearest ``xy`` (the first of equals)."""
        rel = xy - real_pts
        u = np.clip((rel[:, 0] * real_seg[:, 0] + rel[:, 1] * real_seg[:, 1]) / real_len**2, 0, 1)
        gap = np.hypot(
            real_pts[:, 0] + u * real_seg[:, 0] - xy[0], real_pts[:, 1] + u * real_seg[:, 1] - xy[1]
        )
        i = int(np.argmin(gap))
        return float(real_cum[i] + u[i] * real_len[i])

    def point_at(s: float) -> npt.NDArray[np.float64]:
        s = min(max(s, 0.0), total)
        i = min(int(np.searchsorted(cum, s, side="right")) - 1, len(seg) - 1)
        u = 0.0 if seg_len[i] == 0.0 else (s - cum[i]) / seg_len[i]
        return np.asarray(pts[i] + u * seg[i], dtype=np.float64)

    steps: list[StepCommand] = []
    pose = start
    max_steps = int(10 * (total / limits.forward_max + 2 * math.pi / limits.turn_max_in_place)) + 50
    goal = pts[-1]
    for _ in range(max_steps):
        xy = np.array([pose.x, pose.y])
        to_goal = float(np.hypot(*(goal - xy)))
        if to_goal <= tol:
            return steps
        s = project(xy)
        corner = next((c for c in corners if c > s + corner_reached), total)
        at_corner = corner < s + ahead < total
        target = point_at(min(s + ahead, corner)) if total - s > ahead else goal
        dx, dy = target - xy
        error = wrap_angle(math.atan2(dy, dx) - pose.heading)
        if abs(error) > preset.turn_in_place_threshold:
            turn = max(-limits.turn_max_in_place, min(limits.turn_max_in_place, error))
            cmd = StepCommand(0.0, 0.0, turn)
        else:
            forward = min(limits.forward_max, to_goal)
            if at_corner:  # step up to the corner, not past it
                forward = min(forward, float(np.hypot(dx, dy)))
            turn = max(-limits.turn_max_walking, min(limits.turn_max_walking, error))
            cmd = StepCommand(forward, 0.0, turn)
        steps.append(cmd)
        pose = pose.compose(cmd)
    raise ValueError(f"the path was not walked within {max_steps} steps")


def foot_outline(foot: Footstep, length: float, width: float) -> shapely.Polygon:
    """The sole's rectangle (``length`` along the foot's yaw, ``width`` across) round its centre."""
    c, s = math.cos(foot.yaw), math.sin(foot.yaw)
    half_l, half_w = length / 2.0, width / 2.0
    return shapely.Polygon(
        [
            (foot.x + c * a - s * b, foot.y + s * a + c * b)
            for a, b in ((half_l, half_w), (-half_l, half_w), (-half_l, -half_w), (half_l, -half_w))
        ]
    )


def feet_clear_of_obstacles(
    feet: list[Footstep],
    obstacles: list[npt.NDArray[np.float64]],
    foot_size: tuple[float, float],
    clearance: float,
    max_shift: float,
) -> list[Footstep]:
    """The footsteps with each sole kept ``clearance`` from the obstacles where it can be.

    A foot whose outline (:func:`foot_outline`) lies nearer than ``clearance`` to an obstacle
    polygon is moved sideways, across its own heading, by the smallest of the moves 1 cm
    apart up to ``max_shift`` either way that puts the sole ``clearance`` from every
    obstacle, or else by the one that puts it farthest; it stays where no move takes it
    farther (between two obstacles, or deep in one). Headings and sides are unchanged.
    The path keeps the body's centre line off the obstacles; this keeps the outer foot,
    which stands half the feet's separation beside it, off a wall end that the path passes.

    Parameters
    ----------
    feet : list of Footstep
        Footsteps in the obstacles' frame.
    obstacles : list of ndarray
        ``(K, 2)`` polygons, metres.
    foot_size : tuple of float
        The sole's length and width, metres.
    clearance : float
        Distance wanted between a sole and any obstacle, metres.
    max_shift : float
        Largest sideways move of one foot, metres.
    """
    length = positive(foot_size[0], "foot_size[0]")
    width = positive(foot_size[1], "foot_size[1]")
    clearance = positive(clearance, "clearance")
    if not (math.isfinite(max_shift) and max_shift >= 0.0):
        raise ValueError(f"max_shift must be finite and >= 0, got {max_shift!r}")
    if not obstacles:
        return list(feet)
    solid = shapely.union_all([shapely.Polygon(o) for o in obstacles])
    # candidate sideways moves, smallest first: 1 cm apart, both ways, up to max_shift
    n = math.ceil(max_shift / 0.01 - 1e-9)
    shifts = sorted((max_shift * k / n for k in range(-n, n + 1) if k), key=abs) if n else []
    out = []
    for foot in feet:
        gap = float(solid.distance(foot_outline(foot, length, width)))
        if gap >= clearance:
            out.append(foot)
            continue
        left = (-math.sin(foot.yaw), math.cos(foot.yaw))
        best, best_gap = foot, gap
        for shift in shifts:
            moved = Footstep(
                foot.x + shift * left[0], foot.y + shift * left[1], foot.yaw, foot.side
            )
            moved_gap = float(solid.distance(foot_outline(moved, length, width)))
            if moved_gap > best_gap:
                best, best_gap = moved, moved_gap
                if moved_gap >= clearance:
                    break
        out.append(best)
    return out
