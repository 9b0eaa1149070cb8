"""A planned path walked under physics on a FIRA field, judged by the obstacle-run referee.

:func:`run_physics_trial` builds the field's obstacles in PyBullet
(:class:`hpso_cpp.walking.world.FieldWorld`), stands the biped on the start at the path's
first heading, turns the path into footsteps within the gait limits
(:func:`.footsteps.path_steps`, turning in place above the preset's heading threshold) and
walks them with the preview-control walker. After every touchdown a follower re-plans the
footsteps not yet begun from the pose estimated by leg odometry and the IMU (not the true
pose).

The referee checks at :data:`REFEREE_HZ` per simulated second:

* a contact between any link of the body and any obstacle (PyBullet contact points after the
  physics step) ends the trial with ``"contact"`` and names the link and the obstacle;
* the pelvis leaving the map ends it with ``"left field"``;
* a fall (:meth:`.walker.Walker.fallen`) ends it with ``"fall"``;
* both feet on the ground beyond the finish line, inside the end zone, end it with
  ``"finished"`` (success);
* the rules' time limit (:data:`hpso_cpp.walking.trial.TIME_LIMIT`) ends it with
  ``"time limit"``; the footsteps running out first ends it with ``"stopped short"``.

Between the contact checks the referee measures the body's clearance, the smallest distance
from any link to any obstacle within :data:`hpso_cpp.walking.trial.CLEARANCE_CAP`
(PyBullet ``getClosestPoints``), at every referee tick.

The body sways about the path by a few centimetres as its weight moves from foot to foot,
which a posed kinematic body never does, so a plan that grazes the map's edge would take the
pelvis off the field. Before the path becomes footsteps its vertices are therefore moved
into the map shrunk by half the feet's separation (:func:`inside_field`): the feet then
stay on the map and the pelvis, which stays between them, too. Where there is room, the
path is also moved up to a sway (a quarter of the feet's separation) farther from the
obstacles than half the safety width (:func:`clear_of_obstacles`). The path keeps the
body's centre line off the obstacles, but the outer foot stands half the feet's separation
beside it: every footstep plan then moves a sole that is nearer than a sway to an obstacle
sideways, away from it, by up to a sway
(:func:`hpso_cpp.walking.dynamic.footsteps.feet_clear_of_obstacles`). The planner's safety
width is left as it is; these margins are the walking body's own.

Frames: the field is in metres with y down; the world uses ``X = x, Y = -y`` and a field
heading ``theta`` is the world yaw ``-theta`` (:func:`hpso_cpp.walking.world.field_to_world`).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, cast

import numpy as np
import numpy.typing as npt
import shapely
import shapely.ops

from hpso_cpp import _core
from hpso_cpp._checks import polyline
from hpso_cpp.fields import Field
from hpso_cpp.walking.dynamic.biped import biped_size as biped_size_of
from hpso_cpp.walking.dynamic.footsteps import (
    feet_clear_of_obstacles,
    feet_from_steps,
    path_steps,
)
from hpso_cpp.walking.dynamic.pattern import Footstep
from hpso_cpp.walking.dynamic.walker import ControllerConfig, Walker, WalkNoise
from hpso_cpp.walking.gait import GaitPreset, Pose2D, StepCommand, gait_preset
from hpso_cpp.walking.trial import CLEARANCE_CAP, FINISH_TOLERANCE, TIME_LIMIT, _in_end_zone
from hpso_cpp.walking.world import FieldWorld, field_to_world

if TYPE_CHECKING:
    from hpso_cpp.walking.trial import WalkingSession

__all__ = [
    "REFEREE_HZ",
    "PhysicsTrialResult",
    "PhysicsValidation",
    "clear_of_obstacles",
    "inside_field",
    "run_physics_trial",
    "validate_physics",
]

#: Referee checks per simulated second.
REFEREE_HZ = 30.0
#: How far (metres) the body aims past the finish line beyond half a foot length: room for
#: the estimate to be that much ahead of the true pose.
_PAST_LINE = 0.2


@dataclass(frozen=True)
class PhysicsTrialResult:
    """The outcome of one walk of a path under physics.

    Attributes
    ----------
    seed : int
        Noise seed.
    success : bool
        True when the body finished without a fall, a contact or leaving the field.
    reason : str
        ``"finished"``, ``"contact"``, ``"fall"``, ``"left field"``, ``"time limit"`` or
        ``"stopped short"``.
    detail : str
        For a contact, ``"<link> touched <obstacle>"``; else a short note.
    sim_time : float
        Simulated seconds until the trial ended.
    wall_time : float
        Wall-clock seconds of the trial.
    steps : int
        Footsteps planned.
    in_place_steps : int
        Of those, steps that only turn.
    cross_track_median, cross_track_max : float
        Distance of the pelvis from the path (field metres), median and largest over the
        referee ticks.
    min_clearance : float or None
        Smallest distance between the body and an obstacle over the referee ticks, metres
        (0 after a contact); None when no obstacle came within
        :data:`hpso_cpp.walking.trial.CLEARANCE_CAP`.
    gif : str or None
        The animation written for this trial, if one was asked for.
    """

    seed: int
    success: bool
    reason: str
    detail: str
    sim_time: float
    wall_time: float
    steps: int
    in_place_steps: int
    cross_track_median: float
    cross_track_max: float
    min_clearance: float | None = None
    gif: str | None = None

    @property
    def real_time_factor(self) -> float:
        """Simulated seconds per wall-clock second."""
        return self.sim_time / self.wall_time if self.wall_time > 0 else math.inf


def _into_end_zone(
    field: Field, path: npt.NDArray[np.float64], extra: float
) -> npt.NDArray[np.float64]:
    """The path (field metres) walked ``extra`` metres past its end.

    A path ending on the finish line continues perpendicular to the line into the end zone
    (the feet then stand side by side along the line); any other path is prolonged along its
    last segment.
    """
    a = np.asarray(field.finish[0], dtype=np.float64)
    b = np.asarray(field.finish[1], dtype=np.float64)
    finish = shapely.LineString([a, b])
    end = path[-1]
    if finish.distance(shapely.Point(float(end[0]), float(end[1]))) <= FINISH_TOLERANCE:
        normal = np.array([-(b - a)[1], (b - a)[0]]) / float(np.hypot(*(b - a)))
        if float(normal @ (np.asarray(field.start) - a)) > 0.0:
            normal = -normal
        return np.vstack((path, end + normal * extra))
    d = path[-1] - path[-2]
    length = float(np.hypot(d[0], d[1]))
    if length == 0.0:
        return path
    return np.vstack((path, end + d / length * extra))


def inside_field(
    path: npt.NDArray[np.float64], field: Field, margin: float
) -> npt.NDArray[np.float64]:
    """The path (field metres) with every vertex moved at least ``margin`` inside the map's
    edges (a vertex already that far inside stays where it is)."""
    if not 0.0 <= margin < 0.5 * min(field.width, field.height):
        raise ValueError(f"margin must be in [0, half the map's size), got {margin!r}")
    out = np.array(path, dtype=np.float64)
    out[:, 0] = np.clip(out[:, 0], margin, field.width - margin)
    out[:, 1] = np.clip(out[:, 1], margin, field.height - margin)
    return out


def clear_of_obstacles(
    path: npt.NDArray[np.float64], field: Field, clearance: float, spacing: float
) -> npt.NDArray[np.float64]:
    """The path (field metres) resampled every ``spacing`` metres (its vertices kept), each
    point that lies nearer than ``clearance`` to an obstacle moved away from the nearest one
    by up to the shortfall, at most ``spacing / 2``, and only where that takes it farther
    from every obstacle (in a narrow gap it stays). The start and the last vertex stay."""
    if not field.obstacles:
        return np.array(path, dtype=np.float64)
    solid = shapely.union_all([shapely.Polygon(o.polygon) for o in field.obstacles])
    line = shapely.LineString(path)
    keep = [float(line.project(shapely.Point(*v))) for v in path]
    arcs = np.unique(np.concatenate([np.arange(0.0, line.length, spacing), keep]))
    points = np.array([line.interpolate(a).coords[0] for a in arcs])
    out = points.copy()
    for k in range(1, len(points) - 1):
        here = shapely.Point(*points[k])
        gap = float(solid.distance(here))
        if gap >= clearance or gap == 0.0:
            continue
        nearest = np.asarray(shapely.ops.nearest_points(solid, here)[0].coords[0])
        away = (points[k] - nearest) / gap
        moved = points[k] + away * min(clearance - gap, 0.5 * spacing)
        if float(solid.distance(shapely.Point(*moved))) > gap:
            out[k] = moved
    return out


def run_physics_trial(
    field: Field,
    path: npt.ArrayLike,
    preset: GaitPreset | str = "adult",
    seed: int = 0,
    config: ControllerConfig | None = None,
    time_limit: float = TIME_LIMIT,
    follow: bool = True,
    gif: str | Path | None = None,
    gif_seconds_per_frame: float = 0.5,
) -> PhysicsTrialResult:
    """Walk ``path`` (field metres, from the start) under physics and referee the walk.

    Parameters
    ----------
    field : Field
        The field with its obstacles, start and finish line.
    path : array_like
        ``(N, 2)`` path in field metres, ``N >= 2``; the first vertex is the start.
    preset : GaitPreset or str
        Gait limits and the body size class (``"adult"`` or ``"kid"``).
    seed : int
        Seed of the walk's noise (joint tracking, ground friction, step timing).
    config : ControllerConfig, optional
        Controller settings.
    time_limit : float
        Simulated seconds allowed.
    follow : bool
        Re-plan the footsteps not yet begun after every touchdown from the estimated pose
        (:func:`_replan`); False walks the first footstep plan open loop.
    gif : str or Path, optional
        Write an animation of the walk here: the oblique view of
        :func:`hpso_cpp.walking.render.render_frame` every ``gif_seconds_per_frame``
        simulated seconds, each frame shown that long, with the planned and the walked
        (pelvis) path drawn in. The field's visual marks are then built too; they have no
        collision shapes, so the walk is the same as without the animation.
    """
    if not isinstance(field, Field):
        raise TypeError(f"field must be a Field, got {type(field).__name__}")
    pts = polyline(path, "path", 2)
    chosen = gait_preset(preset)
    if not (math.isfinite(gif_seconds_per_frame) and gif_seconds_per_frame > 0.0):
        raise ValueError(f"gif_seconds_per_frame must be positive, got {gif_seconds_per_frame}")
    world_path = field_to_world(pts)
    first = world_path[1] - world_path[0]
    start = Pose2D(world_path[0][0], world_path[0][1], math.atan2(first[1], first[0]))
    body = biped_size_of(chosen.name)
    margin = body.hip_width / 2.0
    along = _into_end_zone(field, pts, chosen.foot_length / 2 + _PAST_LINE)
    sway = body.hip_width / 4.0
    along = clear_of_obstacles(along, field, field.safety_width_m / 2.0 + sway, 2.0 * sway)
    walk_path = field_to_world(inside_field(along, field, margin))
    steps = path_steps(walk_path, start, chosen)
    started = time.perf_counter()
    line = shapely.LineString(pts)
    offsets: list[float] = []
    clearance: float | None = None
    reason, detail = "stopped short", "the footsteps ran out before the finish"
    frames: list[npt.NDArray[np.uint8]] = []
    frame_times: list[float] = []
    walked: list[tuple[float, float]] = []
    with FieldWorld(field, visuals=gif is not None) as world:
        walker = Walker(
            chosen.name,
            (start.x, start.y, start.heading),
            WalkNoise(seed=seed),
            config,
            client=world.client,
        )
        soles = _SoleMargin(
            [field_to_world(np.asarray(o.polygon)) for o in field.obstacles],
            (walker.size.foot_length, walker.size.foot_width),
            sway,
        )
        feet = soles.apply(feet_from_steps(start, steps, walker.size.hip_width))
        shapes = [field.obstacles[piece.obstacle_index].polygon for piece in world.obstacles]
        outlines = np.array([shapely.Polygon(shape) for shape in shapes], dtype=object)
        ids = np.array(world.obstacle_ids, dtype=np.int64)
        # no link reaches farther from the pelvis than a straight leg's length, horizontally
        reach = walker.size.leg_length + walker.size.foot_length + CLEARANCE_CAP
        every = max(1, int(round(1.0 / (REFEREE_HZ * walker.config.control_dt))))
        frame_every = max(1, int(round(gif_seconds_per_frame / walker.config.control_dt)))
        walker.run(1.0)
        pattern = walker.start_walk(feet)
        end_time = min(pattern.end_time + 1.0, time_limit)
        tick = 0
        landed = 0
        while True:
            walker.tick()
            tick += 1
            if follow and len(walker.log.touchdowns) > landed:
                landed = len(walker.log.touchdowns)
                _replan(walker, walk_path, chosen, soles)
                end_time = min(walker.pattern.end_time + 1.0, time_limit)  # type: ignore[union-attr]
            if walker.time >= time_limit:
                reason, detail = "time limit", f"{time_limit:.0f} s"
                break
            if walker.fallen():
                reason, detail = "fall", f"at {walker.time:.2f} s"
                break
            if gif is not None and tick % frame_every == 1 % frame_every:
                frames.append(_frame(world, walker, pts, walked))
                frame_times.append(walker.time)
            if tick % every:
                if walker.time >= end_time:
                    break
                continue
            base, _ = walker.body.base_pose()
            fx, fy = float(base[0]), -float(base[1])
            walked.append((fx, fy))
            offsets.append(float(line.distance(shapely.Point(fx, fy))))
            if not (0.0 <= fx <= field.width and 0.0 <= fy <= field.height):
                reason, detail = "left field", f"pelvis at ({fx:.2f}, {fy:.2f}) m"
                break
            near = ids[shapely.distance(outlines, shapely.Point(fx, fy)) <= reach]
            obstacles = tuple(int(i) for i in near)
            touched = _first_contact(walker, world, obstacles)
            if touched is not None:
                reason, detail = "contact", touched
                clearance = 0.0
                break
            gap = _clearance(walker, world, obstacles)
            if gap is not None:
                clearance = gap if clearance is None else min(clearance, gap)
            if _finished(walker, field):
                reason, detail = "finished", f"at {walker.time:.2f} s"
                break
            if walker.time >= end_time:
                break
        sim_time = walker.time
        if gif is not None:
            frames.append(_frame(world, walker, pts, walked))
            frame_times.append(walker.time)
        walker.close()
    written = None
    if gif is not None:
        from hpso_cpp.walking.render import write_gif

        durations = np.append(np.diff(frame_times), gif_seconds_per_frame) * 1000.0
        written = str(write_gif(frames, gif, durations_ms=durations.tolist()))
    return PhysicsTrialResult(
        seed=seed,
        success=reason == "finished",
        reason=reason,
        detail=detail,
        sim_time=sim_time,
        wall_time=time.perf_counter() - started,
        steps=len(steps),
        in_place_steps=sum(s.in_place for s in steps),
        cross_track_median=float(np.median(offsets)) if offsets else math.nan,
        cross_track_max=float(np.max(offsets)) if offsets else math.nan,
        min_clearance=clearance,
        gif=written,
    )


def _frame(
    world: FieldWorld,
    walker: Walker,
    planned: npt.NDArray[np.float64],
    walked: list[tuple[float, float]],
) -> npt.NDArray[np.uint8]:
    """The oblique view of the world as it is now, the paths drawn in and the clock."""
    from hpso_cpp.walking.render import annotate, render_frame

    base, _ = walker.body.base_pose()
    trace = np.array([*walked, (float(base[0]), -float(base[1]))])
    # the oblique camera reads only the scene's world and field
    scene = cast("WalkingSession", _Scene(world, world.field))
    image = render_frame(scene, "oblique", width=320, height=240, planned=planned, walked=trace)
    return annotate(image, walker.time)


@dataclass(frozen=True)
class _Scene:
    """What :func:`hpso_cpp.walking.render.render_frame` reads of a session for the
    overhead and oblique cameras."""

    world: FieldWorld
    field: Field


def _clearance(walker: Walker, world: FieldWorld, obstacles: tuple[int, ...]) -> float | None:
    """The body's distance from the nearest obstacle, None when none is within
    :data:`hpso_cpp.walking.trial.CLEARANCE_CAP`."""
    p = world.p
    gaps = [
        point[8]
        for body_id in obstacles
        for point in p.getClosestPoints(
            walker.body.body_id, body_id, CLEARANCE_CAP, physicsClientId=world.client
        )
    ]
    return max(0.0, float(min(gaps))) if gaps else None


@dataclass(frozen=True)
class _SoleMargin:
    """The soles kept ``clearance`` off the obstacles (world polygons) by a sideways move
    of up to ``clearance`` (:func:`.footsteps.feet_clear_of_obstacles`)."""

    obstacles: list[npt.NDArray[np.float64]]
    foot_size: tuple[float, float]
    clearance: float

    def apply(self, feet: list[Footstep]) -> list[Footstep]:
        return feet_clear_of_obstacles(
            feet, self.obstacles, self.foot_size, self.clearance, self.clearance
        )


def _replan(
    walker: Walker, path: npt.NDArray[np.float64], preset: GaitPreset, soles: _SoleMargin
) -> None:
    """The follower: re-plan the footsteps after the one just landed from the estimated pose.

    The landed foot's pose is estimated by leg odometry and the IMU
    (:meth:`Walker.estimated_body` and the per-foot estimates); the body steps along
    ``path`` are planned from the estimated body pose and handed to the controller with
    :meth:`Walker.retarget`, which expresses them relative to the landed foot's commanded
    pose, so that the walk corrects what the estimate says went wrong. The new soles are
    kept off the obstacles (``soles``) where the estimate puts them. At the goal the plan is
    only the step that brings the feet together.
    """
    pattern = walker.pattern
    if pattern is None:
        return
    j = pattern.step_index(walker.time) - 1  # the step that just ended
    if j < 2 or j >= len(pattern.feet) - 1:
        return
    landed = pattern.feet[j]
    ex, ey, eyaw = walker.foot_estimates[landed.side]
    half = walker.size.hip_width / 2.0
    toward_body = -half if landed.side == "left" else half
    body = Pose2D(ex, ey, eyaw).compose(StepCommand(0.0, toward_body, 0.0))
    try:
        steps = path_steps(path, body, preset)
    except ValueError:
        return
    swing = "right" if landed.side == "left" else "left"
    walker.retarget(
        j + 1, soles.apply(feet_from_steps(body, steps, walker.size.hip_width, first=swing))
    )


def _first_contact(walker: Walker, world: FieldWorld, obstacles: tuple[int, ...]) -> str | None:
    """``"<link> touched <obstacle>"`` for the first body link touching an obstacle, or None."""
    p = world.p
    for body_id in obstacles:
        points = p.getContactPoints(
            bodyA=walker.body.body_id, bodyB=body_id, physicsClientId=world.client
        )
        if points:
            link = int(points[0][3])
            name = "trunk" if link < 0 else walker.body.link_names[link]
            obstacle = world.obstacle_of(body_id)
            label = obstacle.label if obstacle is not None else f"body {body_id}"
            return f"{name} touched {label}"
    return None


def _finished(walker: Walker, field: Field) -> bool:
    """Both feet on the ground beyond the finish line and inside the end zone."""
    sz = walker.size
    corners = []
    centres = []
    for side in ("left", "right"):
        ankle, rot = walker.body.foot_pose(side)
        if ankle[2] > sz.ankle_height + 0.01 * sz.scale:
            return False
        centres.append((ankle[0], -ankle[1]))
        for dx in (-sz.foot_length / 2, sz.foot_length / 2):
            for dy in (-sz.foot_width / 2, sz.foot_width / 2):
                corner = ankle + rot @ np.array([dx, dy, 0.0])
                corners.append((corner[0], -corner[1]))
    return _in_end_zone(field, np.array(corners), np.array(centres))


@dataclass(frozen=True)
class PhysicsValidation:
    """A plan on a field and its walks under physics.

    Attributes
    ----------
    field : Field
        The field.
    path_m : numpy.ndarray
        The planned path, field metres.
    planner : str
        Planner name.
    trials : list of PhysicsTrialResult
        One per seed.
    """

    field: Field
    path_m: npt.NDArray[np.float64]
    planner: str
    trials: list[PhysicsTrialResult]

    @property
    def success_rate(self) -> float:
        """Fraction of trials that finished."""
        return sum(t.success for t in self.trials) / len(self.trials) if self.trials else 0.0

    def report(self) -> str:
        """One line per trial and a summary line with medians."""
        lines = [
            f"seed {t.seed}: {t.reason} ({t.detail}); {t.steps} footsteps "
            f"({t.in_place_steps} turning in place), cross-track median "
            f"{t.cross_track_median * 100:.1f} cm, max {t.cross_track_max * 100:.1f} cm, "
            f"clearance {_cm(t.min_clearance)}, "
            f"{t.sim_time:.1f} s simulated, real-time factor {t.real_time_factor:.2f}"
            for t in self.trials
        ]
        reasons: dict[str, int] = {}
        for t in self.trials:
            reasons[t.reason] = reasons.get(t.reason, 0) + 1
        finished = [t.sim_time for t in self.trials if t.success]
        gaps = [t.min_clearance for t in self.trials if t.min_clearance is not None]
        lines.append(
            f"{sum(t.success for t in self.trials)}/{len(self.trials)} finished "
            f"({', '.join(f'{k} {v}' for k, v in sorted(reasons.items()))}); median time "
            f"{np.median(finished) if finished else math.nan:.1f} s, median cross-track "
            f"{np.median([t.cross_track_median for t in self.trials]) * 100:.1f} cm, median "
            f"clearance {_cm(float(np.median(gaps)) if gaps else None)}, median "
            f"real-time factor {np.median([t.real_time_factor for t in self.trials]):.2f}"
        )
        return "\n".join(lines)


def _cm(metres: float | None) -> str:
    """A clearance in centimetres, or that no obstacle came within the cap."""
    if metres is None:
        return f"over {CLEARANCE_CAP * 100:.0f} cm"
    return f"{metres * 100:.1f} cm"


def validate_physics(
    field: Field,
    *,
    planner: str = "h-pso",
    config: _core.PlannerConfig | None = None,
    trials: int = 5,
    preset: str = "adult",
    seed: int = 0,
    resolution: float = 0.01,
    gif: str | Path | None = None,
) -> PhysicsValidation:
    """Plan a path on ``field`` (planner seed ``seed``) and walk it under physics in
    ``trials`` seeded trials (seeds ``seed .. seed + trials - 1``), one after another; ``gif``
    receives the animation of the first trial."""
    from hpso_cpp.planning import as_method, plan
    from hpso_cpp.problems import problem_from_field
    from hpso_cpp.walking.trial import paths_to_field

    if not isinstance(field, Field):
        raise TypeError(f"field must be a Field, got {type(field).__name__}")
    if not isinstance(trials, int) or trials < 1:
        raise ValueError(f"trials must be a positive int, got {trials!r}")
    method = as_method(planner)
    result = plan(problem_from_field(field, resolution), config, method, seed)
    path_m = paths_to_field(np.asarray(result.path), resolution)
    runs = [
        run_physics_trial(field, path_m, preset, seed + k, gif=gif if k == 0 else None)
        for k in range(trials)
    ]
    return PhysicsValidation(field, path_m, method.label, runs)
