"""The PyBullet trial driven only through :class:`hpso_cpp.navigation.Navigator`.

Per step the simulation renders the head camera from the true pose (the body posed standing,
as :class:`~hpso_cpp.walking.loop.CameraPerception` does), applies the realism knobs (image
noise, lighting gain; the camera's true pitch differs from the believed one by
``pitch_error_deg``), reads the seeded yaw gyro (:mod:`hpso_cpp.walking.imu`) and passes the
navigator the image, the IMU yaw, the odometry increment (the last *commanded* step: the
gait's noise and drift are what the odometry does not know) and the time. The navigator's
command is executed by :class:`~hpso_cpp.walking.gait.Gait`; on a ``"look"`` command the
robot stands and the next frame is rendered with the head tilted down by the command's
``head_pitch`` (and passed with that tilt and the body's mask in that view). The true pose
and the true field serve only the referee: the walk ends when the body centre enters an
obstacle or leaves the map, when the body centre is half a foot and half the last step plus
2 cm past the finish line (both heels are across; the feet are checked after the walk), when
the navigator stops with ``"finished"`` or has reported ``"no_way"`` on ``no_way_ticks`` ticks
in a row, or at the time limit; then :func:`~hpso_cpp.walking.trial.check_walk` checks
contacts, falls, the time limit and the end zone on the whole walk.

Randomness: the gait draws from the trial seed, the image noise from
``default_rng([seed, 1])``, the IMU from ``default_rng([seed, 2])``, plan ``i`` from
planner seed ``seed * 1000 + i``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import numpy.typing as npt

from hpso_cpp import _checks, _core
from hpso_cpp._checks import real
from hpso_cpp._config_dict import ConfigDict
from hpso_cpp.fields import Field
from hpso_cpp.navigation import CameraModel, Navigator, NavigatorConfig, TickDebug
from hpso_cpp.walking.camera import CAMERA_HEIGHT_FRACTION, CameraConfig, HeadCamera
from hpso_cpp.walking.follower import WalkResult
from hpso_cpp.walking.gait import STAND_STILL, Gait, GaitPreset, Pose2D, StepOutcome
from hpso_cpp.walking.imu import ImuConfig, YawGyro
from hpso_cpp.walking.loop import PLANS_PER_SEED, _initial_heading, _signed_to_finish
from hpso_cpp.walking.perception import PerceptionConfig, prepare_image
from hpso_cpp.walking.trial import (
    MIN_TICK_HZ,
    TIME_LIMIT,
    TrialResult,
    WalkingSession,
    check_tick_rate,
    check_walk,
    motion_from_walk,
)

__all__ = ["NavigatorTrialConfig", "NavigatorTrialResult", "TickRecord", "run_navigator_trial"]


@dataclass(frozen=True)
class TickRecord:
    """One tick of a trial: the navigator's inputs (with the head's tilt, radians), its debug
    record and the true pose."""

    debug: TickDebug
    bgr: npt.NDArray[np.uint8] = field(repr=False)
    true_pose: Pose2D
    imu_yaw: float
    odometry: tuple[float, float, float]
    timestamp: float
    head_pitch: float = 0.0


@dataclass(frozen=True)
class NavigatorTrialConfig(ConfigDict):
    """Settings of a navigator trial.

    Attributes
    ----------
    navigator : NavigatorConfig
    planner : str
    planner_config : PlannerConfig or None
        None: :func:`hpso_cpp.navigation.default_planner_config`.
    noise_sigma, lighting_gain, pitch_error_deg : float
        Realism knobs of the image (as in :class:`~hpso_cpp.walking.loop.LoopConfig`).
    imu : ImuConfig or None
        The gyro's error model; None: a perfect yaw.
    no_way_ticks : int
        Consecutive ``"no_way"`` stops that end the trial.
    keep_ticks : bool
        Keep every tick's debug record and image in the result (for drawing).
    tick_hz, clearance_hz, time_limit : float
        As in :func:`hpso_cpp.walking.trial.run_trial`.
    """

    navigator: NavigatorConfig = field(default_factory=NavigatorConfig)
    planner: str = "h-pso"
    planner_config: _core.PlannerConfig | None = None
    noise_sigma: float = 0.0
    lighting_gain: float = 1.0
    pitch_error_deg: float = 0.0
    imu: ImuConfig | None = field(default_factory=ImuConfig)
    no_way_ticks: int = 5
    keep_ticks: bool = False
    tick_hz: float = MIN_TICK_HZ
    clearance_hz: float = 10.0
    time_limit: float = TIME_LIMIT

    def __post_init__(self) -> None:
        check_tick_rate(self.tick_hz, self.time_limit)
        if not isinstance(self.navigator, NavigatorConfig):
            raise TypeError("navigator must be a NavigatorConfig")
        if real(self.noise_sigma, "noise_sigma") < 0.0:
            raise ValueError("noise_sigma must be non-negative")
        if real(self.lighting_gain, "lighting_gain") <= 0.0:
            raise ValueError("lighting_gain must be positive")
        real(self.pitch_error_deg, "pitch_error_deg")
        if self.imu is not None and not isinstance(self.imu, ImuConfig):
            raise TypeError("imu must be an ImuConfig or None")
        if isinstance(self.no_way_ticks, bool) or not isinstance(self.no_way_ticks, int):
            raise TypeError("no_way_ticks must be an int")
        if self.no_way_ticks < 1:
            raise ValueError("no_way_ticks must be at least 1")


@dataclass(frozen=True)
class NavigatorTrialResult:
    """One navigator trial.

    Attributes
    ----------
    trial : TrialResult
        The referee's verdict (reasons as in :class:`TrialResult`).
    status : str
        How the navigator ended: ``"finished"``, ``"no_way"``, ``"crossed"`` (the referee saw
        the feet across before the navigator stopped), ``"contact"``, ``"left_field"``,
        ``"timeout"`` or ``"fall"``.
    ticks : int
    plans : int
    tick_ms : numpy.ndarray
        Navigator compute per tick (perception, map, plan), ms.
    render_ms : float
        Rendering time of the whole trial, ms.
    finish_seen : bool
        The navigator tracked a finish line at the end.
    debug : tuple
        A :class:`TickRecord` per tick when ``keep_ticks``.
    camera : CameraModel
        The camera model the navigator used (for drawing).
    """

    trial: TrialResult
    status: str
    ticks: int
    plans: int
    tick_ms: npt.NDArray[np.float64] = field(repr=False)
    render_ms: float
    finish_seen: bool
    debug: tuple[TickRecord, ...] = field(default=(), repr=False)
    camera: CameraModel | None = field(default=None, repr=False)

    @property
    def success(self) -> bool:
        return self.trial.success

    @property
    def reason(self) -> str:
        return self.trial.reason

    @property
    def seed(self) -> int:
        return self.trial.seed

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready summary."""
        return {
            "trial": self.trial.to_dict(False),
            "status": self.status,
            "ticks": self.ticks,
            "plans": self.plans,
            "tick_ms_median": float(np.median(self.tick_ms)) if len(self.tick_ms) else None,
            "render_ms": self.render_ms,
            "finish_seen": self.finish_seen,
        }


def _camera_config(session: WalkingSession, pitch_error_deg: float) -> CameraConfig:
    return CameraConfig(
        height_m=CAMERA_HEIGHT_FRACTION * session.humanoid.height,
        pitch_error_deg=pitch_error_deg,
        renderer="tiny",
    )


def run_navigator_trial(
    field_or_session: Field | WalkingSession,
    config: NavigatorTrialConfig | None = None,
    *,
    preset: str | GaitPreset = "adult",
    seed: int | None = None,
) -> NavigatorTrialResult:
    """Walk from the start to the finish line, driven only by the navigator.

    Parameters
    ----------
    field_or_session : Field or WalkingSession
        A session must be built with ``visuals=True``.
    config : NavigatorTrialConfig, optional
    preset : str or GaitPreset, default "adult"
        For a Field only (a session brings its own).
    seed : int or None
        Trial seed; None draws one.
    """
    config = NavigatorTrialConfig() if config is None else config
    if not isinstance(config, NavigatorTrialConfig):
        raise TypeError(f"config must be a NavigatorTrialConfig, got {type(config).__name__}")
    trial_seed = _checks.draw_seed(seed, limit=2**64 // PLANS_PER_SEED)
    if isinstance(field_or_session, WalkingSession):
        return _trial(field_or_session, config, trial_seed)
    if not isinstance(field_or_session, Field):
        raise TypeError("field_or_session must be a Field or WalkingSession")
    with WalkingSession(field_or_session, preset, visuals=True) as session:
        return _trial(session, config, trial_seed)


def _walk_end(session: WalkingSession, pose: Pose2D, last_forward: float) -> str | None:
    """Why the walk ends with the robot at ``pose`` after a step of ``last_forward`` metres
    (``left_field``, ``contact`` or ``crossed``), or None while it goes on."""
    field, preset = session.field, session.preset
    if not (0.0 <= pose.x <= field.width and 0.0 <= pose.y <= field.height):
        return "left_field"
    centre = np.array([[pose.x, pose.y]])
    if field.obstacles and float(session.centre_distances(centre).min()) <= 0.0:
        return "contact"
    # both heels past the line: half a foot and half the last step behind the centre
    past = 0.5 * preset.foot_length + 0.5 * abs(last_forward) + 0.02
    if _signed_to_finish(field, centre[0]) <= -past:
        return "crossed"
    return None


def _trial(
    session: WalkingSession, config: NavigatorTrialConfig, seed: int
) -> NavigatorTrialResult:
    field = session.field
    preset = session.preset
    humanoid = session.humanoid
    max_steps = int(math.floor(config.time_limit / preset.step_period + 1e-9))
    camera_config = _camera_config(session, config.pitch_error_deg)
    image_knobs = PerceptionConfig(
        noise_sigma=config.noise_sigma, lighting_gain=config.lighting_gain
    )
    image_rng = np.random.default_rng([seed, 1])
    start = Pose2D(float(field.start[0]), float(field.start[1]), _initial_heading(field))
    gait = Gait(preset, seed)
    gyro = (
        None
        if config.imu is None
        else YawGyro(config.imu, np.random.default_rng([seed, 2]), -start.heading)
    )
    true_pose = start
    outcomes: list[StepOutcome] = []
    tick_ms: list[float] = []
    kept: list[TickRecord] = []
    render_ms = 0.0
    status = "timeout"
    no_way = 0
    odometry = (0.0, 0.0, 0.0)
    with HeadCamera(session, camera_config) as camera:

        def picture(pose: Pose2D, head_pitch: float = 0.0) -> Any:
            humanoid.pose(
                (pose.x, pose.y),
                pose.heading,
                humanoid.cycle.step_start_phase,
                float(humanoid.amplitudes([0.0])[0]),
            )
            return camera.render(pose, math.degrees(head_pitch))

        first = picture(true_pose)
        model = CameraModel.from_config(camera.config, self_mask=first.body_mask)
        navigator = Navigator(
            preset,
            model,
            config.planner,
            config.planner_config,
            safety_width=field.safety_width,
            config=config.navigator,
            seed=seed,
        )
        frame = first
        head_pitch = 0.0
        while True:
            render_ms += frame.render_ms
            bgr = prepare_image(frame.rgb, image_knobs, image_rng)
            yaw = -true_pose.heading if gyro is None else gyro.yaw
            now = len(outcomes) * preset.step_period
            started = time.perf_counter()
            command, debug = navigator.tick(
                bgr,
                yaw,
                odometry,
                now,
                head_pitch=head_pitch,
                self_mask=frame.body_mask if head_pitch else None,
            )
            tick_ms.append((time.perf_counter() - started) * 1e3)
            if config.keep_ticks:
                kept.append(TickRecord(debug, bgr, true_pose, yaw, odometry, now, head_pitch))
            if command.kind == "stop" and command.reason == "finished":
                status = "finished"
                break
            no_way = no_way + 1 if command.reason == "no_way" else 0
            if no_way >= config.no_way_ticks:
                status = "no_way"
                break
            if len(outcomes) >= max_steps:
                status = "timeout"
                break
            standing = command.kind in ("stop", "look")
            step = STAND_STILL if standing else command.step()
            if standing:
                outcome = StepOutcome(step, STAND_STILL, true_pose, true_pose, None)
            else:
                outcome = gait.step(true_pose, step)
            outcomes.append(outcome)
            if outcome.fall is not None:
                status = "fall"
                break
            before = true_pose
            true_pose = outcome.pose_after
            if gyro is not None:
                gyro.update(-(true_pose.heading - before.heading), preset.step_period)
            odometry = (step.forward, -step.side, -step.turn)
            stopped = _walk_end(session, true_pose, outcome.executed.forward)
            if stopped is not None:
                status = stopped
                break
            head_pitch = command.head_pitch
            frame = picture(true_pose, head_pitch)

    fall = outcomes[-1].fall if outcomes else None
    finished = status in ("finished", "crossed", "no_way")
    walk = WalkResult(tuple(outcomes), finished, fall, seed, start)
    motion = motion_from_walk(session, walk, config.tick_hz, config.time_limit)
    trial = check_walk(
        session,
        motion,
        seed=seed,
        localisation="navigator",
        tick_hz=config.tick_hz,
        clearance_hz=config.clearance_hz,
        time_limit=config.time_limit,
    )
    return NavigatorTrialResult(
        trial=trial,
        status=status,
        ticks=len(tick_ms),
        plans=navigator.plans,
        tick_ms=np.asarray(tick_ms),
        render_ms=render_ms,
        finish_seen=navigator.finish_seen,
        debug=tuple(kept),
        camera=model,
    )
