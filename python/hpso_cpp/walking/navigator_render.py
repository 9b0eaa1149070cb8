"""Pictures of a navigator trial: the robot's view with the plan, next to its local map.

Each picture (:func:`tick_picture`) is the BGR frame the navigator saw, with the current plan
and the tracked finish line projected onto the floor (plan cyan, finish magenta), and to its
right the local map seen from above (forward up, the robot's left on the left; obstacles
white, plan cyan, goal green, finish magenta, the robot a red dot), scaled to the frame's
height. Drawing uses OpenCV; :func:`write_trial_pictures` writes PNGs and an animated GIF
(Pillow, through :func:`hpso_cpp.walking.render.write_gif`).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import numpy.typing as npt

from hpso_cpp.navigation import CameraModel, TickDebug
from hpso_cpp.walking.camera import CameraPose
from hpso_cpp.walking.gait import Pose2D
from hpso_cpp.walking.navigator_loop import TickRecord

__all__ = ["tick_picture", "write_trial_pictures"]

_PLAN = (255, 255, 0)
_FINISH = (255, 0, 255)
_GOAL = (0, 200, 0)


def _project(camera: CameraPose, points: npt.NDArray[np.float64]) -> list[npt.NDArray[np.int32]]:
    """Robot-frame floor points to image polylines (parts in front of the camera)."""
    dense = []
    for a, b in zip(points[:-1], points[1:]):
        t = np.linspace(0.0, 1.0, 20)[:, None]
        dense.append(a + t * (b - a))
    if not dense:
        return []
    samples = np.vstack(dense)
    field = np.column_stack([samples[:, 0], -samples[:, 1]])
    image, ahead = camera.project(field, 0.0)
    ok = ahead & np.isfinite(image).all(axis=1)
    parts: list[npt.NDArray[np.int32]] = []
    current: list[npt.NDArray[np.float64]] = []
    for point, good in zip(image, ok):
        if good and np.all(np.abs(point) < 1e4):
            current.append(point)
        elif current:
            parts.append(np.round(np.array(current)).astype(np.int32))
            current = []
    if current:
        parts.append(np.round(np.array(current)).astype(np.int32))
    return parts


def tick_picture(
    debug: TickDebug, bgr: npt.NDArray[np.uint8], model: CameraModel, head_pitch: float = 0.0
) -> npt.NDArray[np.uint8]:
    """The annotated view (taken with the head tilted down by ``head_pitch`` radians) and the
    local map side by side (BGR)."""
    import cv2

    view = np.ascontiguousarray(bgr.copy())
    config = model.config(math.degrees(head_pitch))
    camera = CameraPose.from_pose(config, Pose2D(0.0, 0.0, 0.0), config.pitch_deg)
    if debug.plan is not None:
        for part in _project(camera, debug.plan):
            cv2.polylines(view, [part.reshape(-1, 1, 2)], False, _PLAN, 2)
    if debug.finish is not None:
        for part in _project(camera, debug.finish):
            cv2.polylines(view, [part.reshape(-1, 1, 2)], False, _FINISH, 2)

    g = debug.geometry
    grey = np.where(debug.occupancy.T[::-1, :] != 0, 255, 40).astype(np.uint8)
    panel = np.ascontiguousarray(cv2.cvtColor(grey, cv2.COLOR_GRAY2BGR), dtype=np.uint8)

    def to_panel(points: npt.NDArray[np.float64]) -> npt.NDArray[np.int32]:
        px = g.to_grid(points)  # (forward column, right row)
        out = np.column_stack([px[:, 1], g.cols - 1 - px[:, 0]])
        return np.round(out).astype(np.int32).reshape(-1, 1, 2)

    if debug.goal is not None:
        cv2.polylines(panel, [to_panel(debug.goal)], False, _GOAL, 2)
    if debug.finish is not None:
        cv2.polylines(panel, [to_panel(debug.finish)], False, _FINISH, 2)
    if debug.plan is not None:
        cv2.polylines(panel, [to_panel(debug.plan)], False, _PLAN, 2)
    centre = to_panel(np.zeros((1, 2)))[0, 0]
    cv2.circle(panel, (int(centre[0]), int(centre[1])), 4, (0, 0, 255), -1)
    scale = view.shape[0] / panel.shape[0]
    size = (max(1, int(round(panel.shape[1] * scale))), view.shape[0])
    picture = np.hstack([view, np.asarray(cv2.resize(panel, size), dtype=np.uint8)])
    text = debug.replan or ""
    if debug.note:
        text = f"{text} {debug.note}".strip()
    if text:
        cv2.putText(picture, text[:60], (4, 14), cv2.FONT_HERSHEY_SIMPLEX, 0.4, (255, 255, 255), 1)
    return picture


def write_trial_pictures(
    ticks: Sequence[TickRecord],
    model: CameraModel,
    *,
    frames_dir: str | Path | None = None,
    gif: str | Path | None = None,
    every: int = 1,
    fps: float = 6.0,
) -> list[Path]:
    """PNG per ``every``-th tick into ``frames_dir`` and an animated GIF; returns the files."""
    import cv2

    from hpso_cpp.walking.render import write_gif

    if every < 1:
        raise ValueError("every must be at least 1")
    pictures = [tick_picture(t.debug, t.bgr, model, t.head_pitch) for t in ticks[::every]]
    written: list[Path] = []
    if frames_dir is not None:
        folder = Path(frames_dir)
        folder.mkdir(parents=True, exist_ok=True)
        for index, picture in enumerate(pictures):
            name = folder / f"navigator_{index * every:04d}.png"
            cv2.imwrite(str(name), picture)
            written.append(name)
    if gif is not None and pictures:
        written.append(write_gif([p[:, :, ::-1] for p in pictures], gif, fps))
    return written
