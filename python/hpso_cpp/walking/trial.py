"""One walking trial of a planned path: follower, gait, a posed body and contact checks.

This validator is **kinematic**. A physically simulated humanoid without a trained balance
controller collapses in well under a second, so nothing here is simulated: the path follower
(:mod:`hpso_cpp.walking.follower`) turns the planned path into step commands, the gait model
(:mod:`hpso_cpp.walking.gait`) executes them with seeded noise, drift, hard limits and a fall
hazard, and the DeepMimic humanoid (:mod:`hpso_cpp.walking.humanoid`) is posed along the
executed steps at every tick. What is checked is the volume the walking body sweeps through
the field and the gait's limits, not whether the robot would keep its balance.

A trial (:func:`run_trial`) succeeds as in the obstacle-run rules when

* no part of the body (legs, feet, arms, hands, trunk, head) touches any obstacle at any
  tick; ticks are ``1 / tick_hz`` apart, at least 30 per simulated second;
* at the end both feet have crossed the finish line completely (every corner of both foot
  boxes lies beyond it) and stand in the end zone (both foot centres inside the map);
* the walk ends within the time limit (3 minutes of simulated time) without a fall and
  without the body centre leaving the map.

Contacts come from PyBullet's ``performCollisionDetection`` and ``getContactPoints``; a tick
whose body centre is farther from every obstacle polygon than the body's horizontal reach
(an upper bound measured once per session, plus a margin) cannot touch anything and is
settled by that exact polygon distance instead of a PyBullet query. The trial's minimum
clearance (the smallest distance between the body and any obstacle, from
``getClosestPoints``) is sampled at ``clearance_hz`` and at the tick where the centre comes
closest to an obstacle; a sample is skipped when the same bound shows that the body cannot be
closer to any obstacle than the smallest clearance found so far (or than
:data:`CLEARANCE_CAP`), which leaves the minimum unchanged.

The follower extends a path whose last vertex lies on the finish line perpendicular to the
line, past it by the preset's overshoot; a path that ends anywhere else is only extended along
its last segment by that overshoot, so a plan that stops short of the line fails.
"""

from __future__ import annotations

import functools
import json
import math
from dataclasses import asdict, dataclass
from dataclasses import field as dataclass_field
from types import TracebackType
from typing import Any

import numpy as np
import numpy.typing as npt
import shapely

from hpso_cpp._checks import polyline, positive
from hpso_cpp.fields import Field
from hpso_cpp.walking.follower import LOCALISATION_MODES, WalkResult, walk
from hpso_cpp.walking.gait import GaitPreset, Pose2D, gait_preset
from hpso_cpp.walking.humanoid import BODY_HEIGHTS, BodyTrajectory, Humanoid, body_trajectory
from hpso_cpp.walking.world import FieldWorld

__all__ = [
    "CLEARANCE_CAP",
    "FINISH_TOLERANCE",
    "MIN_TICK_HZ",
    "MAX_TICK_HZ",
    "MAX_TRIAL_TICKS",
    "TIME_LIMIT",
    "Contact",
    "TrialMotion",
    "TrialResult",
    "WalkingSession",
    "check_tick_rate",
    "check_walk",
    "motion_from_walk",
    "paths_to_field",
    "run_trial",
    "trial_motion",
    "trial_summary_line",
]

#: Rules' time limit of one run, seconds of simulated time.
TIME_LIMIT = 180.0
#: Lowest contact-check rate allowed, ticks per simulated second.
MIN_TICK_HZ = 30.0
#: Highest contact-check rate allowed, ticks per simulated second (the resource policy; 33
#: times the default, beyond any use of a kinematic check).
MAX_TICK_HZ = 1000.0
#: Most ticks one trial may hold, tick_hz x time_limit: the body trajectory and the poses
#: keep about 200 bytes per tick, so this bounds a trial near 200 MB.
MAX_TRIAL_TICKS = 1 << 20
#: Clearances larger than this (metres) are not measured exactly (reported as "at least").
CLEARANCE_CAP = 0.5
#: A path whose last vertex lies within this distance (metres) of the finish line ends on it.
FINISH_TOLERANCE = 0.02
_BROAD_PHASE_MARGIN = 0.02  # m added to the body's measured horizontal reach


@dataclass(frozen=True)
class Contact:
    """The first contact of a failed trial.

    Attributes
    ----------
    time : float
        Simulated time, seconds.
    link : str
        Body part (URDF link name, e.g. ``"left_ankle"`` for the left foot).
    obstacle : str
        Obstacle label, kind and index in ``field.obstacles`` (e.g. ``"wall 3"``).
    kind : str
        Obstacle kind.
    depth : float
        Penetration depth, metres (positive).
    position : tuple of float
        Contact point on the body in field coordinates ``(x, y, z)`` (metres, y down).
    """

    time: float
    link: str
    obstacle: str
    kind: str
    depth: float
    position: tuple[float, float, float]


@dataclass(frozen=True)
class TrialResult:
    """Outcome of one trial.

    Attributes
    ----------
    success : bool
    reason : str
        ``"success"``, ``"contact"``, ``"fall"``, ``"timeout"``, ``"left_field"``,
        ``"not_across"`` (the walk ended without both feet in the end zone) or ``"no_steps"``.
    detail : str
        One line saying what happened (which link touched which obstacle when, ...).
    seed : int
        Gait seed (replays the trial).
    preset : str
    localisation : str
    time : float
        Simulated time at which the trial ended (seconds): the end of the walk, or the
        contact or fall.
    steps : int
        Steps taken until the end.
    min_clearance : float or None
        Smallest exact body-obstacle distance sampled before the end (metres); None when no
        obstacle came within :data:`CLEARANCE_CAP` (clearance larger than that).
    clearance_samples : int
        Number of exact distance samples taken.
    contact : Contact or None
        The first contact of a ``"contact"`` failure.
    ticks : int
        Ticks checked; ``ticks_queried`` of them by PyBullet, the rest by the exact polygon
        distance of the broad phase.
    ticks_queried : int
    tick_hz : float
    walked : numpy.ndarray
        ``(S + 1, 3)`` true poses ``(x, y, heading)`` at each step boundary (field frame).
    feet : numpy.ndarray
        ``(2, 2)`` final foot centres (right, left), field coordinates.
    """

    success: bool
    reason: str
    detail: str
    seed: int
    preset: str
    localisation: str
    time: float
    steps: int
    min_clearance: float | None
    clearance_samples: int
    contact: Contact | None
    ticks: int
    ticks_queried: int
    tick_hz: float
    walked: npt.NDArray[np.float64] = dataclass_field(repr=False)
    feet: npt.NDArray[np.float64] = dataclass_field(repr=False)

    def to_dict(self, include_walk: bool = False) -> dict[str, Any]:
        """A JSON-ready dictionary (the walked poses only with ``include_walk``)."""
        record: dict[str, Any] = {
            key: value
            for key, value in asdict(self).items()
            if key not in ("walked", "feet", "contact")
        }
        record["contact"] = None if self.contact is None else asdict(self.contact)
        record["feet"] = self.feet.tolist()
        if include_walk:
            record["walked"] = self.walked.tolist()
        return record

    def to_json(self, include_walk: bool = False) -> str:
        """:meth:`to_dict` as a JSON string."""
        return json.dumps(self.to_dict(include_walk))


class WalkingSession:
    """A field world with the humanoid of one preset, reused by many trials.

    Building the world and loading the body take tens of milliseconds, more than checking a
    trial's ticks, so a batch keeps one session per field and process.

    Parameters
    ----------
    field : Field
        The field (metres); not modified.
    preset : str or GaitPreset, default "adult"
        Gait preset; its name selects the body height in :data:`BODY_HEIGHTS` unless
        ``body_height`` is given.
    body_height : float, optional
        Standing height of the body, metres.
    visuals : bool, default False
        Build the visual-only carpet and lines (for pictures).
    """

    def __init__(
        self,
        field: Field,
        preset: str | GaitPreset = "adult",
        *,
        body_height: float | None = None,
        visuals: bool = False,
    ) -> None:
        self.preset = gait_preset(preset)
        if body_height is None:
            if self.preset.name not in BODY_HEIGHTS:
                raise ValueError(
                    f"no body height for preset {self.preset.name!r}; pass body_height"
                )
            body_height = BODY_HEIGHTS[self.preset.name]
        height = positive(body_height, "body_height")
        self.world = FieldWorld(field, visuals=visuals)
        try:
            self.field = field
            self.humanoid = Humanoid(
                self.world.client,
                height,
                ignore_bodies=[self.world.plane_id],
                foot_separation=self.preset.foot_separation,
            )
            self.body_radius = self.humanoid.reach((1.0,), samples=38)["radius"]
            p = self.world.p
            self.link_names = {
                -1: "base",
                **{
                    j: p.getJointInfo(self.humanoid.body_id, j, physicsClientId=self.world.client)[
                        12
                    ].decode()
                    for j in range(
                        p.getNumJoints(self.humanoid.body_id, physicsClientId=self.world.client)
                    )
                },
            }
            self.bodies_of: dict[int, list[int]] = {}
            for piece in self.world.obstacles:
                self.bodies_of.setdefault(piece.obstacle_index, []).append(piece.body_id)
            self._polygons = [shapely.Polygon(o.polygon) for o in field.obstacles]
        except BaseException:
            self.world.close()
            raise

    def close(self) -> None:
        """Disconnect the world."""
        self.world.close()

    def __enter__(self) -> WalkingSession:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()

    def centre_distances(self, centres: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        """``(T, n_obstacles)`` exact distances from body centres to the obstacle polygons."""
        if not self._polygons:
            return np.full((len(centres), 0), np.inf)
        points = shapely.points(centres)
        polygons = np.array(self._polygons, dtype=object)
        result: npt.NDArray[np.float64] = shapely.distance(points[:, None], polygons[None, :])
        return result


def _ends_on_line(point: npt.NDArray[np.float64], line: Any) -> bool:
    a, b = np.asarray(line[0], dtype=np.float64), np.asarray(line[1], dtype=np.float64)
    d = b - a
    t = float(np.clip((point - a) @ d / (d @ d), 0.0, 1.0))
    return float(np.hypot(*(point - (a + t * d)))) <= FINISH_TOLERANCE


def run_trial(
    field: Field | WalkingSession,
    path_m: npt.ArrayLike,
    *,
    preset: str | GaitPreset = "adult",
    seed: int | None = None,
    localisation: str = "truth",
    tick_hz: float = MIN_TICK_HZ,
    clearance_hz: float = 10.0,
    time_limit: float = TIME_LIMIT,
    broad_phase: bool = True,
) -> TrialResult:
    """Walk a planned path once with the kinematic humanoid and check every tick.

    Parameters
    ----------
    field : Field or WalkingSession
        The field, or a ready session on it (its preset wins over ``preset``). A Field
        builds a session for this call only.
    path_m : array_like
        ``(K, 2)`` planned path in field metres (start to finish line); copied.
    preset : str or GaitPreset, default "adult"
        Gait preset (limits, noise, step period) and body size.
    seed : int or None
        Gait seed; None draws one (returned in the result).
    localisation : {"truth", "odometry"}
        Pose estimate the follower steers by.
    tick_hz : float, default 30
        Contact checks per simulated second (at least :data:`MIN_TICK_HZ`).
    clearance_hz : float, default 10
        Exact clearance samples per simulated second (at most ``tick_hz``).
    time_limit : float, default 180
        Simulated seconds allowed.
    broad_phase : bool, default True
        Settle ticks far from every obstacle by the polygon distance; False queries PyBullet
        at every tick (same result, slower; for tests and measurements).

    Returns
    -------
    TrialResult

    Raises
    ------
    TypeError, ValueError
        On a bad path, preset, mode, seed or rate.
    """
    path = polyline(path_m, "path_m", 2)
    tick_hz, time_limit = check_tick_rate(tick_hz, time_limit)
    clearance_hz = positive(clearance_hz, "clearance_hz")
    if clearance_hz > tick_hz:
        raise ValueError("clearance_hz must not exceed tick_hz")
    if localisation not in LOCALISATION_MODES:
        raise ValueError(f"localisation must be one of {LOCALISATION_MODES}, got {localisation!r}")
    if isinstance(field, WalkingSession):
        return _run(field, path, seed, localisation, tick_hz, clearance_hz, time_limit, broad_phase)
    if not isinstance(field, Field):
        raise TypeError(f"field must be a Field or WalkingSession, got {type(field).__name__}")
    with WalkingSession(field, preset) as session:
        return _run(
            session, path, seed, localisation, tick_hz, clearance_hz, time_limit, broad_phase
        )


def check_tick_rate(tick_hz: object, time_limit: object) -> tuple[float, float]:
    """``(tick_hz, time_limit)`` as floats, checked against the resource policy:
    :data:`MIN_TICK_HZ` <= tick_hz <= :data:`MAX_TICK_HZ` and at most
    :data:`MAX_TRIAL_TICKS` ticks in the time limit. TypeError or ValueError naming the
    argument, the limit and how to raise it."""
    rate = positive(tick_hz, "tick_hz")
    limit = positive(time_limit, "time_limit")
    if rate < MIN_TICK_HZ:
        raise ValueError(f"tick_hz must be at least {MIN_TICK_HZ:g}, got {rate:g}")
    where = "hpso_cpp/walking/trial.py, or raise it there"
    if rate > MAX_TICK_HZ:
        raise ValueError(
            f"tick_hz is {rate:g}, above the limit of {MAX_TICK_HZ:g} ticks per simulated "
            f"second (MAX_TICK_HZ in {where}; use a lower tick_hz)"
        )
    if rate * limit > MAX_TRIAL_TICKS:
        raise ValueError(
            f"tick_hz x time_limit ({rate:g} x {limit:g} s, the ticks of one trial) is "
            f"{rate * limit:g}, above the limit of {MAX_TRIAL_TICKS} (MAX_TRIAL_TICKS in "
            f"{where}; use a lower tick_hz or time_limit)"
        )
    return rate, limit


@dataclass(frozen=True, eq=False)
class TrialMotion:
    """The executed walk of a trial and the body's pose at every checked tick.

    Attributes
    ----------
    walk : WalkResult
        Follower and gait outcome (steps, seed, start).
    trajectory : BodyTrajectory
        Centre, heading and step of every tick of the walk.
    poses : object
        Body poses of the first ``count`` ticks (for :meth:`Humanoid.apply`).
    count : int
        Ticks up to the end of the walk, the fall or the time limit.
    end_time : float
        Simulated time of that end, seconds.
    fall_step : int or None
        Index of the step that fell.
    max_steps : int
        Step budget of the time limit.
    walked : numpy.ndarray
        ``(S + 1, 3)`` true poses at the step boundaries.
    """

    walk: WalkResult
    trajectory: BodyTrajectory
    poses: Any
    count: int
    end_time: float
    fall_step: int | None
    max_steps: int
    walked: npt.NDArray[np.float64]


def trial_motion(
    session: WalkingSession,
    path: npt.NDArray[np.float64],
    seed: int | None,
    localisation: str,
    tick_hz: float,
    time_limit: float,
) -> TrialMotion:
    """Walk the path with follower and gait and pose the body along it (no checks)."""
    preset = session.preset
    field = session.field
    finish = field.finish if _ends_on_line(path[-1], field.finish) else None
    max_steps = int(math.floor(time_limit / preset.step_period + 1e-9))
    result = walk(path, preset, seed, localisation, max_steps, finish=finish)
    return motion_from_walk(session, result, tick_hz, time_limit)


def motion_from_walk(
    session: WalkingSession, result: WalkResult, tick_hz: float, time_limit: float
) -> TrialMotion:
    """Pose the body along an executed walk (no checks); used by :func:`trial_motion` and by
    walks made of several plans (:mod:`hpso_cpp.walking.loop`)."""
    preset = session.preset
    max_steps = int(math.floor(time_limit / preset.step_period + 1e-9))
    outcomes = result.outcomes
    walked = np.array(
        [[result.start.x, result.start.y, result.start.heading]]
        + [[o.pose_after.x, o.pose_after.y, o.pose_after.heading] for o in outcomes]
    )
    if not outcomes:
        empty = body_trajectory([_Still(result.start)], preset.step_period, tick_hz)
        return TrialMotion(result, empty, None, 0, 0.0, None, max_steps, walked)
    fall_step = next((i for i, o in enumerate(outcomes) if o.fall is not None), None)
    trajectory = body_trajectory(outcomes, preset.step_period, tick_hz)
    humanoid = session.humanoid
    lengths = np.array([math.hypot(o.executed.forward, o.executed.side) for o in outcomes])
    amplitudes = humanoid.amplitudes(lengths)[trajectory.steps]
    phases = humanoid.cycle.step_start_phase + 0.5 * (trajectory.steps + trajectory.step_fraction)
    end_time = len(outcomes) * preset.step_period
    if fall_step is not None:
        end_time = fall_step * preset.step_period
    end_time = min(end_time, time_limit)
    count = int(np.sum(trajectory.times <= end_time + 1e-9))
    poses = humanoid.pose_arrays(
        trajectory.centres[:count],
        trajectory.headings[:count],
        phases[:count],
        amplitudes[:count],
    )
    return TrialMotion(result, trajectory, poses, count, end_time, fall_step, max_steps, walked)


@dataclass(frozen=True)
class _Still:
    """A step that stays at one pose (for the trajectory of a walk without steps)."""

    pose_before: Pose2D
    pose_after: Pose2D

    def __init__(self, pose: Pose2D) -> None:
        object.__setattr__(self, "pose_before", pose)
        object.__setattr__(self, "pose_after", pose)


def check_walk(
    session: WalkingSession,
    motion: TrialMotion,
    *,
    seed: int | None,
    localisation: str = "truth",
    tick_hz: float = MIN_TICK_HZ,
    clearance_hz: float = 10.0,
    time_limit: float = TIME_LIMIT,
) -> TrialResult:
    """Check a walk that is already posed (:func:`motion_from_walk`) as :func:`run_trial`
    checks its own: contacts every tick, clearance samples, the finish. For walks made of
    several plans (:mod:`hpso_cpp.walking.loop`)."""
    return _run(
        session,
        np.empty((0, 2)),
        seed,
        localisation,
        float(tick_hz),
        float(clearance_hz),
        float(time_limit),
        given_motion=motion,
    )


def _run(
    session: WalkingSession,
    path: npt.NDArray[np.float64],
    seed: int | None,
    localisation: str,
    tick_hz: float,
    clearance_hz: float,
    time_limit: float,
    broad_phase: bool = True,
    given_motion: TrialMotion | None = None,
) -> TrialResult:
    preset = session.preset
    field = session.field
    motion = given_motion
    if motion is None:
        motion = trial_motion(session, path, seed, localisation, tick_hz, time_limit)
    result = motion.walk
    outcomes = result.outcomes
    walked = motion.walked
    max_steps = motion.max_steps

    finished = functools.partial(
        _trial_result, result.seed, preset.name, localisation, len(outcomes), tick_hz, walked
    )

    if not outcomes:
        return finished("no_steps", "the follower made no step", 0.0)
    fall_step, end_time, count = motion.fall_step, motion.end_time, motion.count
    trajectory, poses = motion.trajectory, motion.poses
    humanoid = session.humanoid
    centres = trajectory.centres[:count]
    distances = session.centre_distances(centres)
    nearest = distances.min(axis=1) if distances.shape[1] else np.full(count, np.inf)
    reach = session.body_radius + _BROAD_PHASE_MARGIN
    clearance_every = max(1, int(round(tick_hz / clearance_hz)))
    closest_tick = int(np.argmin(nearest)) if count else -1

    min_clearance: float | None = None
    samples = 0
    queried = 0
    width, height = field.width, field.height
    for tick in range(count):
        cx, cy = centres[tick]
        if not (0.0 <= cx <= width and 0.0 <= cy <= height):
            return finished(
                "left_field",
                f"the body centre left the map at ({cx:.2f}, {cy:.2f}) m, "
                f"t = {trajectory.times[tick]:.2f} s",
                float(trajectory.times[tick]),
                min_clearance=min_clearance,
                clearance_samples=samples,
                ticks=tick,
                ticks_queried=queried,
            )
        sample_clearance = tick % clearance_every == 0 or tick == closest_tick
        near_contact = nearest[tick] <= reach or not broad_phase
        # A sample can only lower the trial's minimum when the body may come closer than
        # it: the body is at least nearest - reach from every obstacle.
        floor = CLEARANCE_CAP if min_clearance is None else min_clearance
        near_clearance = sample_clearance and (nearest[tick] - reach < floor or not broad_phase)
        if not (near_contact or near_clearance):
            continue
        humanoid.apply(poses, tick)
        if near_contact:
            queried += 1
            contact = _contact(session, float(trajectory.times[tick]))
            if contact is not None:
                return finished(
                    "contact",
                    f"{contact.link} touched {contact.obstacle} at t = {contact.time:.2f} s "
                    f"(step {int(trajectory.steps[tick])})",
                    contact.time,
                    min_clearance=0.0,
                    clearance_samples=samples,
                    contact=contact,
                    ticks=tick + 1,
                    ticks_queried=queried,
                )
        if near_clearance:
            samples += 1
            gap = _gap(session, distances[tick], float(nearest[tick]), reach)
            if gap is not None:
                min_clearance = gap if min_clearance is None else min(min_clearance, gap)

    humanoid.apply(poses, count - 1)
    corners = humanoid.foot_corners()
    feet_field = np.stack([corners[..., 0], -corners[..., 1]], axis=-1)  # (2, 8, 2)
    feet = feet_field.mean(axis=1)
    common = {
        "min_clearance": min_clearance,
        "clearance_samples": samples,
        "ticks": count,
        "ticks_queried": queried,
        "feet": feet,
    }
    if fall_step is not None:
        reason = outcomes[fall_step].fall
        return finished(
            "fall",
            f"fell at step {fall_step} (t = {end_time:.2f} s): {reason}",
            end_time,
            **common,
        )
    if len(outcomes) * preset.step_period > time_limit + 1e-9 or (
        not result.finished and len(outcomes) >= max_steps
    ):
        detail = f"not finished within {time_limit:g} s of simulated time"
        return finished("timeout", detail, end_time, **common)
    if not _in_end_zone(field, feet_field.reshape(-1, 2), feet):
        detail = f"the walk ended at t = {end_time:.2f} s without both feet in the end zone"
        return finished("not_across", detail, end_time, **common)
    detail = f"both feet in the end zone at t = {end_time:.2f} s"
    return finished("success", detail, end_time, **common)


def _trial_result(
    seed: int,
    preset: str,
    localisation: str,
    steps: int,
    tick_hz: float,
    walked: Any,
    reason: str,
    detail: str,
    time: float,
    **extra: Any,
) -> TrialResult:
    """A trial's result: its verdict and what was measured until then (``extra``)."""
    values: dict[str, Any] = {
        "min_clearance": None,
        "clearance_samples": 0,
        "contact": None,
        "ticks": 0,
        "ticks_queried": 0,
        "feet": np.full((2, 2), np.nan),
    }
    values.update(extra)
    return TrialResult(
        success=reason == "success",
        reason=reason,
        detail=detail,
        seed=seed,
        preset=preset,
        localisation=localisation,
        time=time,
        steps=steps,
        tick_hz=tick_hz,
        walked=walked,
        **values,
    )


def _contact(session: WalkingSession, time: float) -> Contact | None:
    """The first contact of the posed body with an obstacle (penetration, not a touch at a
    distance), or None."""
    world = session.world
    p, client = world.p, world.client
    p.performCollisionDetection(physicsClientId=client)
    for point in p.getContactPoints(bodyA=session.humanoid.body_id, physicsClientId=client):
        obstacle = world.obstacle_of(point[2])
        if obstacle is None or point[8] > 0.0:
            continue
        where = point[5]
        return Contact(
            time=time,
            link=session.link_names.get(point[3], str(point[3])),
            obstacle=obstacle.label,
            kind=obstacle.kind,
            depth=-float(point[8]),
            position=(float(where[0]), -float(where[1]), float(where[2])),
        )
    return None


def _gap(
    session: WalkingSession, distances: npt.NDArray[np.float64], nearest: float, reach: float
) -> float | None:
    """The posed body's clearance (metres, at most CLEARANCE_CAP) from the obstacles that may
    hold it, None when none is within the cap. The pelvis sits on the centre, so the body is
    at most ``nearest`` from the closest obstacle and at least ``distances - reach`` from
    each: only obstacles with ``distances - reach <= min(nearest, cap)`` can hold it."""
    world = session.world
    p, client, body = world.p, world.client, session.humanoid.body_id
    bound = min(nearest, CLEARANCE_CAP) + reach
    gaps = [
        point[8]
        for index in np.nonzero(distances <= bound)[0]
        for body_id in session.bodies_of[int(index)]
        for point in p.getClosestPoints(body, body_id, CLEARANCE_CAP, physicsClientId=client)
    ]
    return max(0.0, float(min(gaps))) if gaps else None


def _in_end_zone(
    field: Field, corners: npt.NDArray[np.float64], centres: npt.NDArray[np.float64]
) -> bool:
    """True when every foot corner lies beyond the finish line (away from the start) and
    every foot centre inside the map: the feet have crossed the line and stand in the end
    zone (a toe may reach past the map's edge, which is not the end of the end zone)."""
    a = np.asarray(field.finish[0], dtype=np.float64)
    b = np.asarray(field.finish[1], dtype=np.float64)
    normal = np.array([-(b - a)[1], (b - a)[0]])
    if float(normal @ (np.asarray(field.start) - a)) > 0.0:
        normal = -normal
    beyond = bool(np.all((corners - a) @ normal > 0.0))
    inside = (
        (centres[:, 0] >= 0.0)
        & (centres[:, 0] <= field.width)
        & (centres[:, 1] >= 0.0)
        & (centres[:, 1] <= field.height)
    )
    return beyond and bool(np.all(inside))


def trial_summary_line(result: TrialResult) -> str:
    """One human-readable line for a trial."""
    clearance = "n/a" if result.min_clearance is None else f"{result.min_clearance * 100:.1f} cm"
    return (
        f"seed {result.seed}: {result.reason} ({result.detail}); {result.steps} steps, "
        f"min clearance {clearance}"
    )


def paths_to_field(points_px: npt.ArrayLike, resolution: float) -> npt.NDArray[np.float64]:
    """Pixel coordinates to field metres (``m = (px + 0.5) * resolution``)."""
    pts = np.asarray(points_px, dtype=np.float64)
    result: npt.NDArray[np.float64] = (pts + 0.5) * resolution
    return result
