"""The navigator: head camera, IMU yaw and odometry in, gait commands out, all robot frame.

Frames and units: see :mod:`hpso_cpp.navigation.camera` (x forward, y left, z up, metres,
radians counter-clockwise). On every control tick :meth:`Navigator.tick` takes

- ``bgr``: the head camera's picture (``uint8 (H, W, 3)``, OpenCV order, the size of the
  :class:`~hpso_cpp.navigation.camera.CameraModel`);
- ``imu_yaw``: the IMU's integrated yaw, radians (any fixed zero; only changes count, and the
  yaw held at the first tick is the finish direction);
- ``odometry``: ``(forward, left, turn)`` of the motion since the previous tick, in the robot
  frame of the previous tick (metres, metres, radians; the turn is used only without an IMU);
- ``timestamp``: seconds, increasing;

and optionally the IMU's pitch and roll (radians, nose down and left side up positive) and the
head's pan and tilt. It returns a :class:`Command` and a :class:`TickDebug`.

What it does: the frame is segmented and projected to the floor
(:func:`~hpso_cpp.navigation.camera.observe`) and folded into the robot-centred
:class:`~hpso_cpp.navigation.local_map.LocalMap`, moved by each odometry increment first. The
white finish line is fitted to the white floor pixels and tracked through the same motion;
until it is seen, the goal is the far edge of the local map in the finish direction (the yaw
held since the first tick). The plan is made in the local map by the compiled core (any
planner name with its PlannerConfig; :func:`hpso_cpp.problems.make_problem`,
:func:`hpso_cpp.planning.context`, :func:`hpso_cpp.planning.plan`) every ``replan_every``
ticks and at once when the map blocks the current path (the core's
:class:`FitnessEvaluator` decides). The plan is followed with
:class:`hpso_cpp.walking.follower.PathFollower` in the navigator's odometry frame (the start
pose of the plan composed with the increments since: a few steps of dead reckoning only).

Commands: ``"walk"`` (a step within the preset's limits), ``"turn_in_place"``, ``"back_off"``
(a short step backwards when the robot stands inside an obstacle's clearance with nowhere
free to plan from), ``"look"`` (stand and take the next frame with the head tilted down by
:attr:`Command.head_pitch`: before the first step and after turning in place, the floor just
ahead of the feet lies in the camera's blind zone; :attr:`NavigatorConfig.look_down_deg`),
``"stop"``. :attr:`Command.reason` says why (``"finished"``,
``"no_way"``, ``"bad_image"``, ``"no_plan"``).

The configuration and what a tick returns (:class:`NavigatorConfig`, :class:`Command`,
:class:`TickDebug`) are defined in :mod:`hpso_cpp.navigation.commands`, the line fits of the
boundaries and the finish in :mod:`hpso_cpp.navigation.lines`; both are re-exported here.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
import numpy.typing as npt

from hpso_cpp import _core
from hpso_cpp._checks import real
from hpso_cpp.navigation.camera import CameraModel, observe
from hpso_cpp.navigation.commands import (
    COMMAND_KINDS,
    DEFAULT_SAFETY_WIDTHS,
    Command,
    NavigatorConfig,
    TickDebug,
    default_planner_config,
)
from hpso_cpp.navigation.lines import clip_line, fit_line, ray_exit
from hpso_cpp.navigation.local_map import LocalMap, rotate
from hpso_cpp.walking.follower import PathFollower, default_overshoot
from hpso_cpp.walking.gait import GaitPreset, Pose2D, gait_preset, wrap_angle

__all__ = [
    "COMMAND_KINDS",
    "DEFAULT_SAFETY_WIDTHS",
    "Command",
    "Navigator",
    "NavigatorConfig",
    "TickDebug",
    "default_planner_config",
    "fit_line",
]

_BLOCK_TOLERANCE_PX = 1.0
#: Added to the follower's default overshoot: the finish line's estimate is a few centimetres
#: off, and stopping short of the end zone fails the run.
_OVERSHOOT_MARGIN = 0.04


def _length(path: npt.NDArray[np.float64]) -> float:
    return float(np.hypot(*np.diff(path, axis=0).T).sum()) if len(path) > 1 else 0.0


class Navigator:
    """Navigate the obstacle run from the head camera, in the robot's own frame.

    Parameters
    ----------
    robot : str or GaitPreset, default "adult"
        Step limits, step period and foot size (``"kid"``, ``"adult"`` or a
        :class:`~hpso_cpp.walking.gait.GaitPreset` with explicit figures).
    camera : CameraModel, optional
        Default ``CameraModel()`` (320 x 240, 60 degrees, 1.116 m, pitched 35 degrees down).
    planner : str, default "h-pso"
        Any planner name of :func:`hpso_cpp.planning.as_method`.
    planner_config : PlannerConfig, optional
        Default :func:`default_planner_config`.
    safety_width : float, optional
        Width the planner keeps clear, metres; default :data:`DEFAULT_SAFETY_WIDTHS` of the
        preset's name (0.40 m otherwise).
    config : NavigatorConfig, optional
    seed : int, default 0
        Plan ``i`` uses planner seed ``seed * 1000 + i``.
    """

    def __init__(
        self,
        robot: str | GaitPreset = "adult",
        camera: CameraModel | None = None,
        planner: str = "h-pso",
        planner_config: _core.PlannerConfig | None = None,
        safety_width: float | None = None,
        config: NavigatorConfig | None = None,
        seed: int = 0,
    ) -> None:
        from hpso_cpp.planning import as_method

        self.preset = gait_preset(robot)
        self.camera = CameraModel() if camera is None else camera
        if not isinstance(self.camera, CameraModel):
            raise TypeError(f"camera must be a CameraModel, got {type(self.camera).__name__}")
        as_method(planner)
        self.planner = planner
        self.planner_config = default_planner_config() if planner_config is None else planner_config
        if not isinstance(self.planner_config, _core.PlannerConfig):
            raise TypeError("planner_config must be a PlannerConfig")
        if safety_width is None:
            safety_width = DEFAULT_SAFETY_WIDTHS.get(self.preset.name, 0.40)
        if real(safety_width, "safety_width") <= 0.0:
            raise ValueError(f"safety_width must be positive, got {safety_width}")
        self.safety_width = float(safety_width)
        self.config = NavigatorConfig() if config is None else config
        if not isinstance(self.config, NavigatorConfig):
            raise TypeError(f"config must be a NavigatorConfig, got {type(self.config).__name__}")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed must be a non-negative int, got {seed!r}")
        self.seed = int(seed)
        self.overshoot = (
            default_overshoot(self.preset) + _OVERSHOOT_MARGIN
            if self.config.overshoot is None
            else self.config.overshoot
        )
        self.reset()

    @property
    def plan_width(self) -> float:
        """The width the planner keeps clear: the safety width plus ``margin_m`` per side."""
        return self.safety_width + 2.0 * self.config.margin_m

    def plan_widths(self) -> tuple[float, ...]:
        """The widths a plan tries in turn: :attr:`plan_width`, then the safety width plus
        ``fallback_margin_m`` per side when that is set (and narrower)."""
        widths = [self.plan_width]
        fallback = self.config.fallback_margin_m
        if fallback is not None and fallback < self.config.margin_m:
            widths.append(self.safety_width + 2.0 * fallback)
        return tuple(widths)

    def reset(self) -> None:
        """Forget the map, the plan and the finish line (a new run)."""
        self.map = LocalMap(self.config.local_map)
        self.plans = 0
        self._yaw: float | None = None
        self._finish_yaw = 0.0
        self._time: float | None = None
        self._pose = np.zeros(3)  # odometry frame: x, y (left), yaw (ccw)
        self._path: npt.NDArray[np.float64] | None = None  # odometry frame
        self._path_width = self.plan_width  # the width the current path was planned with
        self._follower: PathFollower | None = None
        self._since_plan = 0
        self._failed_plans = 0
        self._skip_arc = 0.0
        self._finish: tuple[npt.NDArray[np.float64], float] | None = None  # normal, offset
        self._goal: npt.NDArray[np.float64] | None = None
        self._no_way = False
        # in-place turning since the floor ahead of the feet was last in view (the start counts
        # as unseen), and the distance walked since the last in-place turn
        self._unseen_turn = math.inf
        self._walked_since_turn = 0.0
        self._last_kind = ""
        # field side lines: unit normal (from the robot towards the line), offset, walked and
        # time when last seen
        self._boundaries: list[tuple[npt.NDArray[np.float64], float, float, float]] = []

    # ---------------------------------------------------------------------------------------
    # frames

    @property
    def finish_seen(self) -> bool:
        """A finish line is tracked."""
        return self._finish is not None

    @property
    def finish_direction(self) -> float:
        """Bearing of the finish direction in the robot frame, radians."""
        return wrap_angle(self._finish_yaw - (self._yaw or 0.0))

    def finish_line(self) -> npt.NDArray[np.float64] | None:
        """The tracked finish line clipped to the local map ``(2, 2)``, robot frame."""
        if self._finish is None:
            return None
        normal, offset = self._finish
        g = self.map.geometry
        low = g.to_robot(np.array([0.0, g.rows - 1.0]))
        high = g.to_robot(np.array([g.cols - 1.0, 0.0]))
        return clip_line(normal * offset, np.array([-normal[1], normal[0]]), low, high)

    def _robot_to_odom(self, points: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        out: npt.NDArray[np.float64] = rotate(points, self._pose[2]) + self._pose[:2]
        return out

    def _odom_to_robot(self, points: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        return rotate(points - self._pose[:2], -self._pose[2])

    @staticmethod
    def _flip(points: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        """y-left to the follower's y-down convention (and back)."""
        out = np.array(points, dtype=np.float64, copy=True)
        out[..., 1] = -out[..., 1]
        return out

    # ---------------------------------------------------------------------------------------
    # the tick

    def tick(
        self,
        bgr: npt.ArrayLike,
        imu_yaw: float | None,
        odometry: tuple[float, float, float] = (0.0, 0.0, 0.0),
        timestamp: float = 0.0,
        *,
        imu_pitch: float | None = None,
        imu_roll: float | None = None,
        head_yaw: float = 0.0,
        head_pitch: float = 0.0,
        self_mask: npt.ArrayLike | None = None,
    ) -> tuple[Command, TickDebug]:
        """One control tick (see the module notes for the inputs' units and frames;
        ``self_mask``, optional, replaces the camera model's mask of the robot's own body for
        this frame, e.g. with the head tilted)."""
        image = self._check_image(bgr)
        now = real(timestamp, "timestamp")
        if self._time is not None and now < self._time:
            raise ValueError(f"timestamp must not decrease ({now} < {self._time})")
        forward, left, turn = (real(v, "odometry") for v in odometry)
        yaw = None if imu_yaw is None else real(imu_yaw, "imu_yaw")
        extra_pitch = math.degrees(real(head_pitch, "head_pitch"))
        if imu_pitch is not None:
            extra_pitch += math.degrees(real(imu_pitch, "imu_pitch"))
        if imu_roll is not None:
            real(imu_roll, "imu_roll")  # accepted; the projection assumes a level camera

        started = time.perf_counter()
        if self._time is None:
            self._yaw = 0.0 if yaw is None else yaw
            self._finish_yaw = self._yaw
        else:
            assert self._yaw is not None
            if yaw is not None:
                turn = wrap_angle(yaw - self._yaw)
                self._yaw = yaw
            else:
                self._yaw += turn
            self._move(forward, left, turn)
            self._count_unseen(forward, left, turn)
        self._time = now

        if image is None:
            beyond = self._beyond_finish()
            if self._follower is not None and beyond is not None and -beyond < self.blind_reach:
                # The finish line lies nearer than the floor the camera can see: the way to it
                # was seen on the approach, and a frame of the floor beyond the field holds
                # nothing to judge by. Keep to the current path, without a new observation.
                if beyond >= self.overshoot:
                    return self._stop("finished", "", 0.0, started)
                note = "no usable image; the finish line is inside the blind zone: on the path"
                command = self._follow()
                self._last_kind = command.kind
                elapsed = (time.perf_counter() - started) * 1e3
                return command, self._debug(self.map.raster(), "", note, 0.0, 0.0, elapsed)
            return self._stop("bad_image", "", 0.0, started)
        camera = self.camera
        if self_mask is not None:
            camera = dataclasses.replace(camera, self_mask=np.asarray(self_mask))
        if self._looking_down(real(head_pitch, "head_pitch")):
            self._unseen_turn = 0.0
        view = observe(
            image,
            camera,
            self.config.perception,
            head_yaw=real(head_yaw, "head_yaw"),
            extra_pitch_deg=extra_pitch,
            sample_spacing=self.config.local_map.resolution,
        )
        mapped = time.perf_counter()
        self.map.add(view.points, view.classes, view.visible, now)
        self._track_finish(view.finish_points)
        self._track_boundaries(view.points[view.classes == 3], now)
        occupancy = self.map.raster()
        self._draw_boundaries(occupancy)
        if self.config.block_blind_zone:
            self._draw_points(occupancy, view.blind)
        framed = occupancy.copy()
        framed[[0, -1], :] = 1
        framed[:, [0, -1]] = 1
        obstacle_map = _core.ObstacleMap(
            framed, self.config.local_map.resolution, _core.MapEdge.FREE
        )  # framed above
        map_ms = (time.perf_counter() - mapped) * 1e3
        perception_ms = view.ms

        planning = time.perf_counter()
        beyond = self._beyond_finish()
        if beyond is not None and beyond >= self.overshoot:
            return self._stop("finished", "", perception_ms, started, occupancy, map_ms)
        near_finish = beyond is not None and beyond > -0.5 * self.plan_width
        trigger = ""
        note = ""
        if not near_finish or self._follower is None:
            if self._follower is None:
                trigger = "initial" if self.plans == 0 else "no_path"
            elif self._since_plan >= self.config.replan_every:
                trigger = "periodic"
            elif self._blocked(obstacle_map):
                trigger = "blocked"
        if trigger:
            note = self._replan(obstacle_map, trigger)
        plan_ms = (time.perf_counter() - planning) * 1e3
        if self._no_way:
            return self._stop("no_way", trigger, perception_ms, started, occupancy, map_ms, note)
        if self._follower is None:
            if note == "no free cell":
                command = Command("back_off", self.preset.limits.forward_min * 0.5)
            else:
                return self._stop(
                    "no_plan", trigger, perception_ms, started, occupancy, map_ms, note
                )
        else:
            command = self._follow()
        if command.kind == "walk" and self._look_due(real(head_pitch, "head_pitch")):
            assert self.config.look_down_deg is not None
            command = Command("look", head_pitch=math.radians(self.config.look_down_deg))
            note = (note + "; " if note else "") + "look down: the floor ahead of the feet"
        self._last_kind = command.kind
        debug = self._debug(occupancy, trigger, note, perception_ms, map_ms, plan_ms)
        return command, debug

    # ---------------------------------------------------------------------------------------
    # parts of the tick

    def _follow(self) -> Command:
        """The follower's next step on the current path (which must exist)."""
        assert self._follower is not None
        step = self._follower.command(self._follower_pose())
        self._since_plan += 1
        if self._follower.finished:
            # the path's end is reached: plan again from here on the next tick
            self._follower = None
            return Command("stop", reason="no_plan")
        if step.in_place:
            return Command("turn_in_place", 0.0, 0.0, -step.turn)
        return Command("walk", step.forward, -step.side, -step.turn)

    @property
    def blind_reach(self) -> float:
        """How far ahead of the body centre the floor at the image's bottom edge lies at the
        mounting pitch (the depth of the camera's blind zone), metres."""
        c = self.camera
        down = math.radians(c.pitch_deg + 0.5 * c.fov_deg)
        if down >= 0.5 * math.pi:
            return c.forward_m
        return c.forward_m + c.height_m / math.tan(down)

    def _looking_down(self, head_pitch: float) -> bool:
        look = self.config.look_down_deg
        return look is not None and head_pitch >= math.radians(look) - 1e-6

    def _look_due(self, head_pitch: float) -> bool:
        """A look down is due before the next walking step (see
        :attr:`NavigatorConfig.look_down_deg`)."""
        if self.config.look_down_deg is None or self._looking_down(head_pitch):
            return False
        return self._unseen_turn >= math.radians(self.config.look_turn_deg)

    def _count_unseen(self, forward: float, left: float, turn: float) -> None:
        if self._last_kind == "turn_in_place":
            self._unseen_turn += abs(turn)
            self._walked_since_turn = 0.0
        else:
            self._walked_since_turn += math.hypot(forward, left)
            if self._walked_since_turn >= self.blind_reach:
                # the floor now ahead of the feet was in view from farther back
                self._unseen_turn = 0.0

    def _check_image(self, bgr: npt.ArrayLike) -> npt.NDArray[np.uint8] | None:
        image = np.asarray(bgr)
        shape = (self.camera.height, self.camera.width, 3)
        if image.dtype != np.uint8:
            raise TypeError(f"bgr must be a uint8 array, got {image.dtype}")
        if image.shape != shape:
            raise ValueError(f"bgr must have shape {shape}, got {image.shape}")
        import cv2

        image = np.ascontiguousarray(image)
        means, deviations = cv2.meanStdDev(image)  # per channel
        mean, spread = float(means.mean()), float(deviations.max())
        c = self.config
        if mean < c.dark_level or mean > c.bright_level or spread < c.min_contrast:
            return None
        return image

    def _move(self, forward: float, left: float, turn: float) -> None:
        self.map.move(forward, left, turn)
        c, s = math.cos(self._pose[2]), math.sin(self._pose[2])
        self._pose = np.array(
            [
                self._pose[0] + c * forward - s * left,
                self._pose[1] + s * forward + c * left,
                wrap_angle(self._pose[2] + turn),
            ]
        )
        shift = np.array([forward, left])
        if self._finish is not None:
            normal, offset = self._finish
            offset = offset - float(normal @ shift)
            self._finish = (rotate(normal[None, :], -turn)[0], offset)
        self._boundaries = [
            (rotate(n[None, :], -turn)[0], d - float(n @ shift), walked, at)
            for n, d, walked, at in self._boundaries
        ]

    def _track_finish(self, points: npt.NDArray[np.float64]) -> None:
        c = self.config
        fit = fit_line(points, c.finish_min_points, c.finish_min_length, c.finish_max_width)
        if fit is None:
            return
        normal, centre = fit
        heading = self.finish_direction
        towards = np.array([math.cos(heading), math.sin(heading)])
        if float(normal @ towards) < 0.0:
            normal = -normal
        if float(normal @ towards) < math.cos(math.radians(50.0)):
            return  # not across the finish direction: some other white line
        offset = float(normal @ centre)
        if self._finish is None:
            self._finish = (normal, offset)
            return
        old_normal, old_offset = self._finish
        a = c.finish_blend
        blended = (1.0 - a) * old_normal + a * normal
        blended /= float(np.hypot(*blended))
        self._finish = (blended, (1.0 - a) * old_offset + a * offset)

    def boundary_lines(self) -> list[npt.NDArray[np.float64]]:
        """The tracked side lines, each clipped to the local map ``(2, 2)``, robot frame."""
        g = self.map.geometry
        low = g.to_robot(np.array([0.0, g.rows - 1.0]))
        high = g.to_robot(np.array([g.cols - 1.0, 0.0]))
        lines = []
        for normal, offset, _, _ in self._boundaries:
            clipped = clip_line(normal * offset, np.array([-normal[1], normal[0]]), low, high)
            if clipped is not None:
                lines.append(clipped)
        return lines

    def _track_boundaries(self, points: npt.NDArray[np.float64], now: float) -> None:
        import cv2

        c = self.config
        memory = c.local_map
        self._boundaries = [
            b
            for b in self._boundaries
            if self.map.walked - b[2] <= memory.memory_m and now - b[3] <= memory.memory_s
        ]
        g = self.map.geometry
        length_px = c.boundary_min_length / g.resolution
        if len(points) < length_px / 2:
            return
        image = np.zeros((g.rows, g.cols), dtype=np.uint8)
        px = np.round(g.to_grid(points)).astype(np.int64)
        inside = (px[:, 0] >= 0) & (px[:, 0] < g.cols) & (px[:, 1] >= 0) & (px[:, 1] < g.rows)
        image[px[inside, 1], px[inside, 0]] = 255
        found = cv2.HoughLinesP(
            image,
            1.0,
            math.pi / 360.0,
            threshold=int(length_px / 2),
            minLineLength=length_px,
            maxLineGap=max(2.0, 0.1 / g.resolution),
        )
        if found is None:
            return
        for x0, y0, x1, y1 in found.reshape(-1, 4):
            a, b = g.to_robot(np.array([[x0, y0], [x1, y1]], dtype=np.float64))
            along = (b - a) / max(float(np.hypot(*(b - a))), 1e-12)
            normal = np.array([-along[1], along[0]])
            offset = float(normal @ a)
            if offset < 0.0:
                normal, offset = -normal, -offset
            for i, (n, d, _, _) in enumerate(self._boundaries):
                if float(n @ normal) > math.cos(math.radians(8.0)) and abs(d - offset) < 0.15:
                    merged = 0.5 * (n + normal)
                    merged /= float(np.hypot(*merged))
                    self._boundaries[i] = (merged, 0.5 * (d + offset), self.map.walked, now)
                    break
            else:
                self._boundaries.append((normal, offset, self.map.walked, now))

    def _draw_points(
        self, occupancy: npt.NDArray[np.uint8], points: npt.NDArray[np.float64]
    ) -> None:
        g = self.map.geometry
        px = np.round(g.to_grid(points)).astype(np.int64)
        inside = (px[:, 0] >= 0) & (px[:, 0] < g.cols) & (px[:, 1] >= 0) & (px[:, 1] < g.rows)
        occupancy[px[inside, 1], px[inside, 0]] = 1

    def _draw_boundaries(self, occupancy: npt.NDArray[np.uint8]) -> None:
        import cv2

        g = self.map.geometry
        for line in self.boundary_lines():
            ends = np.round(g.to_grid(line)).astype(np.int32)
            cv2.line(
                occupancy, tuple(int(v) for v in ends[0]), tuple(int(v) for v in ends[1]), 1, 1
            )

    def _beyond_finish(self) -> float | None:
        """How far the robot stands beyond the tracked finish line (negative: before it)."""
        if self._finish is None:
            return None
        return -self._finish[1]

    def _follower_pose(self) -> Pose2D:
        return Pose2D(float(self._pose[0]), float(-self._pose[1]), float(-self._pose[2]))

    def _current_robot_path(self) -> npt.NDArray[np.float64] | None:
        if self._path is None:
            return None
        return self._odom_to_robot(self._path)

    def _remaining(self, path: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        """The part of ``path`` (robot frame) from the follower's progress on."""
        assert self._follower is not None
        arc = max(self._follower.tracked_progress or 0.0, self._skip_arc)
        lengths = np.hypot(*np.diff(path, axis=0).T)
        arcs = np.concatenate([[0.0], np.cumsum(lengths)])
        if arc >= arcs[-1]:
            return path[-1:]
        k = int(np.searchsorted(arcs, arc, side="right")) - 1
        point = path[k] + (arc - arcs[k]) / max(lengths[k], 1e-12) * (path[k + 1] - path[k])
        return np.vstack([point[None, :], path[k + 1 :]])

    def _blocked(self, obstacle_map: _core.ObstacleMap) -> bool:
        path = self._current_robot_path()
        if path is None or self._follower is None:
            return False
        rest = self._remaining(path)
        if len(rest) < 2:
            return False
        g = self.map.geometry
        px = np.clip(g.to_grid(rest), 0.0, g.upper)
        safety_px = self._path_width / g.resolution
        evaluator = _core.FitnessEvaluator(
            obstacle_map, max(safety_px - 2 * _BLOCK_TOLERANCE_PX, 0.5)
        )
        return not evaluator.evaluate(px).collision_free

    def _goal_segment(self, scale: float = 1.0) -> npt.NDArray[np.float64]:
        """The goal of the next plan, robot frame ``(2, 2)``: the tracked finish line (with
        the overshoot beyond it) when it fits on the map, else the line across the finish
        direction ``scale * goal_distance`` ahead (nearer when the map's edge in that
        direction is nearer), clipped to the map."""
        g = self.map.geometry
        low = g.to_robot(np.array([1.0, g.rows - 2.0]))
        high = g.to_robot(np.array([g.cols - 2.0, 1.0]))
        line = self.finish_line()
        margin = 0.5 * self.plan_width + 2 * g.resolution
        if line is not None:
            assert self._finish is not None
            normal, offset = self._finish
            ahead = ray_exit(normal, low, high) - margin
            if offset + self.overshoot <= min(ahead, scale * self.config.goal_distance):
                # the line and the overshoot beyond it fit on the map
                point = normal * (offset + self.overshoot)
                segment = clip_line(
                    point, np.array([-normal[1], normal[0]]), low + margin, high - margin
                )
                if segment is not None:
                    return segment
            direction = normal
        else:
            heading = self.finish_direction
            direction = np.array([math.cos(heading), math.sin(heading)])
        exit_distance = ray_exit(direction, low, high) - margin
        reach = scale * min(self.config.goal_distance, 0.8 * exit_distance)
        point = direction * max(reach, 0.0)
        segment = clip_line(
            point, np.array([-direction[1], direction[0]]), low + margin, high - margin
        )
        if segment is None:
            return np.array([point, point])
        return segment

    def _free_start(
        self, obstacle_map: _core.ObstacleMap, start: npt.NDArray[np.float64]
    ) -> tuple[npt.NDArray[np.float64] | None, bool]:
        distance = np.asarray(obstacle_map.distance)
        half = 0.5 * self.plan_width / self.map.geometry.resolution
        col, row = (int(v) for v in np.round(start))
        if distance[row, col] >= half:
            return start, False
        rows, cols = np.nonzero(distance >= half + 1.0)
        if len(rows) == 0:
            return None, True
        nearest = int(np.argmin((cols - start[0]) ** 2 + (rows - start[1]) ** 2))
        return np.array([float(cols[nearest]), float(rows[nearest])]), True

    def _replan(self, obstacle_map: _core.ObstacleMap, trigger: str) -> str:
        from hpso_cpp.planning import context, plan
        from hpso_cpp.problems import make_problem

        g = self.map.geometry
        origin = g.to_grid(np.zeros(2))
        start, shifted = self._free_start(obstacle_map, origin)
        self._since_plan = 0
        if start is None:
            self._follower, self._path = None, None
            return "no free cell"
        found = None
        width = self.plan_width
        for width in self.plan_widths():
            safety_px = width / g.resolution
            for scale in self.config.goal_scales:
                goal = self._goal_segment(scale)
                goal_px = np.clip(g.to_grid(goal), 0.0, g.upper)
                problem = make_problem(
                    obstacle_map,
                    start=start,
                    finish=goal_px,
                    safety_width=safety_px,
                    resolution=g.resolution,
                )
                planning_context = context(problem, lazy_field=True)
                if planning_context.reachability != _core.Reach.JOINED:
                    continue  # proved impossible: no corridor can open either
                found, _ = _core.corridor_path(planning_context)
                if found is not None:
                    break
            if found is not None:
                break
        self._goal = goal
        pixels: npt.NDArray[np.float64] | None = None
        note = ""
        if found is not None:
            seed = self.seed * 1000 + self.plans
            self.plans += 1
            result = plan(planning_context, self.planner_config, self.planner, seed)
            pixels = np.asarray(result.path, dtype=np.float64)
            if not result.collision_free:
                # the corridor search's path is collision free
                pixels = np.asarray(found, dtype=np.float64)
                note = "the corridor path (the plan touches obstacles)"
        current = self._current_robot_path()
        clear = (
            current is not None and self._follower is not None and not self._blocked(obstacle_map)
        )
        if pixels is None or len(pixels) < 2:
            self._failed_plans += 1
            if self._failed_plans >= self.config.no_way_plans:
                self._no_way = True
            if clear:
                return "no corridor open; the current path is clear"
            self._follower, self._path = None, None
            return "no corridor open"
        self._failed_plans = 0
        self._no_way = False
        if width < self.plan_width:
            note = (note + "; " if note else "") + f"planned at the narrower width {width:.2f} m"
        path = g.to_robot(pixels)
        if shifted:
            path = np.vstack([np.zeros((1, 2)), path])
        else:
            path[0] = 0.0
        keep = np.concatenate([[True], np.hypot(*np.diff(path, axis=0).T) > 1e-9])
        path = path[keep]
        if len(path) < 2:
            if clear:
                return "the plan has no length; the current path is clear"
            self._follower, self._path = None, None
            return "the plan has no length"
        if (
            clear
            and trigger == "periodic"
            and current is not None
            and self.config.adopt_ratio is not None
        ):
            remaining = self._remaining(current)
            kept_length = float(np.hypot(*remaining[0])) + _length(remaining)
            if _length(path) >= self.config.adopt_ratio * kept_length:
                return "kept: the current path is clear and not much longer"
        odom_path = self._robot_to_odom(path)
        # the follower walks the planned path only (no extension past its end: the plan's
        # goal already lies beyond the finish line when the line is on the map)
        self._follower = PathFollower(self._flip(odom_path), self.preset, overshoot=0.0)
        self._path = odom_path
        self._path_width = width
        self._skip_arc = float(np.hypot(*(path[1] - path[0]))) if shifted else 0.0
        return note

    def _debug(
        self,
        occupancy: npt.NDArray[np.uint8],
        trigger: str,
        note: str,
        perception_ms: float,
        map_ms: float,
        plan_ms: float,
    ) -> TickDebug:
        return TickDebug(
            occupancy=occupancy,
            geometry=self.map.geometry,
            plan=self._current_robot_path(),
            finish=self.finish_line(),
            goal=self._goal,
            replan=trigger,
            note=note,
            perception_ms=perception_ms,
            map_ms=map_ms,
            plan_ms=plan_ms,
            points=len(self.map.points),
        )

    def _stop(
        self,
        reason: str,
        trigger: str,
        perception_ms: float,
        started: float,
        occupancy: npt.NDArray[np.uint8] | None = None,
        map_ms: float = 0.0,
        note: str = "",
    ) -> tuple[Command, TickDebug]:
        if occupancy is None:
            occupancy = self.map.raster()
        elapsed = (time.perf_counter() - started) * 1e3
        plan_ms = max(0.0, elapsed - perception_ms - map_ms)
        debug = self._debug(occupancy, trigger, note or reason, perception_ms, map_ms, plan_ms)
        return Command("stop", reason=reason), debug
