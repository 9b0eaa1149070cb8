"""Navigate the obstacle run on a robot: head camera, IMU and odometry in, gait commands out.

Everything here works in the robot's own frame (x forward, y left, z up; metres, radians
counter-clockwise) without a true pose or a global map; see :class:`Navigator`. The package
imports neither PyBullet nor matplotlib (the simulation that drives it lives in
:mod:`hpso_cpp.walking.navigator_loop`).
"""

from __future__ import annotations

from hpso_cpp.navigation.camera import CameraModel, FrameView, finish_mask, observe
from hpso_cpp.navigation.local_map import GridGeometry, LocalMap, LocalMapConfig
from hpso_cpp.navigation.navigator import (
    COMMAND_KINDS,
    DEFAULT_SAFETY_WIDTHS,
    Command,
    Navigator,
    NavigatorConfig,
    TickDebug,
    default_planner_config,
    fit_line,
)

__all__ = [
    "COMMAND_KINDS",
    "DEFAULT_SAFETY_WIDTHS",
    "CameraModel",
    "Command",
    "FrameView",
    "GridGeometry",
    "LocalMap",
    "LocalMapConfig",
    "Navigator",
    "NavigatorConfig",
    "TickDebug",
    "default_planner_config",
    "finish_mask",
    "fit_line",
    "observe",
]
