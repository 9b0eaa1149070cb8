"""Pictures of a walking trial: overhead, oblique and head-camera frames, and an animation.

Frames come from PyBullet's software renderer (``ER_TINY_RENDERER`` through
``getCameraImage``, so no display or GPU is needed). The planned path (white) and the walked
path (magenta, the body centre at each step) are projected with the camera's own view and
projection matrices and drawn into the image with OpenCV, because the software renderer does
not draw PyBullet's debug lines; :func:`annotate` adds a legend of the two and the simulated
time. :func:`write_gif` stores frames as an animated GIF with Pillow (which matplotlib brings
along); :func:`render_trial` plays it in real time, one frame per ``gif_seconds_per_frame``
of the walk, so the animation lasts as long as the walk.

The body is posed exactly as in the trial (:func:`hpso_cpp.walking.trial.trial_motion`), so
the pictures show the checked motion; the validator behind them is kinematic.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from hpso_cpp.walking.trial import (
    MIN_TICK_HZ,
    TIME_LIMIT,
    WalkingSession,
    trial_motion,
)

__all__ = ["CAMERAS", "annotate", "render_frame", "render_trial", "write_gif"]

#: Camera names :func:`render_frame` knows.
CAMERAS = ("overhead", "oblique", "head")

_PLANNED_BGR = (255, 255, 255)
_WALKED_BGR = (255, 0, 255)


def _camera(
    session: WalkingSession, camera: str, width: int, height: int, body: tuple[float, float, float]
) -> tuple[list[float], list[float]]:
    """View and projection matrices (PyBullet's column-major lists) of a named camera."""
    p = session.world.p
    field = session.field
    aspect = width / height
    cx, cy = field.width / 2.0, -field.height / 2.0
    if camera == "overhead":
        span = max(field.height, field.width / aspect)
        fov = 40.0
        distance = 0.5 * span / math.tan(math.radians(fov / 2.0)) * 1.04
        view = p.computeViewMatrix(
            [cx, cy, distance], [cx, cy, 0.0], [0.0, 1.0, 0.0], physicsClientId=session.world.client
        )
        projection = p.computeProjectionMatrixFOV(fov, aspect, 0.1, distance + 1.0)
    elif camera == "oblique":
        span = max(field.height, field.width)
        view = p.computeViewMatrix(
            [cx + 0.25 * span, cy - 0.95 * span, 0.75 * span],
            [cx, cy + 0.05 * span, 0.0],
            [0.0, 0.0, 1.0],
            physicsClientId=session.world.client,
        )
        projection = p.computeProjectionMatrixFOV(45.0, aspect, 0.1, 4.0 * span)
    elif camera == "head":
        x, y, heading = body
        eye_height = 0.92 * session.humanoid.height
        forward = (math.cos(heading), -math.sin(heading))  # field heading to world direction
        eye = [x + 0.08 * forward[0], -y + 0.08 * forward[1], eye_height]
        # Looking down by about 40 degrees: the upper edge of the 70 degree view stays below
        # the horizon, so the picture shows the field, not the empty sky.
        target = [x + 1.0 * forward[0], -y + 1.0 * forward[1], eye_height - 0.85]
        view = p.computeViewMatrix(
            eye, target, [0.0, 0.0, 1.0], physicsClientId=session.world.client
        )
        projection = p.computeProjectionMatrixFOV(70.0, aspect, 0.02, 10.0)
    else:
        raise ValueError(f"camera must be one of {CAMERAS}, got {camera!r}")
    return list(view), list(projection)


def _project(
    points_field: npt.NDArray[np.float64],
    z: float,
    view: list[float],
    projection: list[float],
    width: int,
    height: int,
) -> tuple[npt.NDArray[np.int32], npt.NDArray[np.bool_]]:
    """Pixel positions of field points lifted to height ``z``, and which lie before the
    camera."""
    world = np.column_stack(
        [
            points_field[:, 0],
            -points_field[:, 1],
            np.full(len(points_field), z),
            np.ones(len(points_field)),
        ]
    )
    v = np.array(view).reshape(4, 4).T  # PyBullet matrices are column-major
    proj = np.array(projection).reshape(4, 4).T
    clip = world @ (proj @ v).T
    visible = clip[:, 3] > 1e-6
    w = np.where(visible, clip[:, 3], 1.0)
    ndc = clip[:, :3] / w[:, None]
    u = (ndc[:, 0] + 1.0) * 0.5 * width
    vv = (1.0 - ndc[:, 1]) * 0.5 * height
    return np.column_stack([u, vv]).round().astype(np.int32), visible


def _polyline(
    image: npt.NDArray[np.uint8],
    points_field: npt.NDArray[np.float64] | None,
    colour: tuple[int, int, int],
    view: list[float],
    projection: list[float],
    thickness: int,
) -> None:
    import cv2

    if points_field is None or len(points_field) < 2:
        return
    height, width = image.shape[:2]
    pixels, visible = _project(points_field, 0.02, view, projection, width, height)
    run: list[npt.NDArray[np.int32]] = []
    for pixel, ok in zip(pixels, visible):
        if ok:
            run.append(pixel)
        elif len(run) > 1:
            cv2.polylines(image, [np.array(run)], False, colour, thickness, cv2.LINE_AA)
            run = []
        else:
            run = []
    if len(run) > 1:
        cv2.polylines(image, [np.array(run)], False, colour, thickness, cv2.LINE_AA)


def render_frame(
    session: WalkingSession,
    camera: str = "overhead",
    *,
    width: int = 480,
    height: int = 480,
    planned: npt.ArrayLike | None = None,
    walked: npt.ArrayLike | None = None,
    body: tuple[float, float, float] | None = None,
) -> npt.NDArray[np.uint8]:
    """Render the session's world as it is posed now.

    Parameters
    ----------
    session : WalkingSession
        Preferably built with ``visuals=True`` (carpet, lines and marks).
    camera : {"overhead", "oblique", "head"}
        Top-down view of the whole field (oriented like the field's image, y down), a view
        from behind the start corner, or the robot's eye looking ahead and down.
    width, height : int
        Image size in pixels.
    planned, walked : array_like, optional
        ``(K, 2)`` field points drawn as the planned (white) and walked (magenta) paths.
    body : (x, y, heading), optional
        Field pose of the body, needed by the head camera.

    Returns
    -------
    numpy.ndarray
        ``uint8`` RGB image ``(height, width, 3)``.
    """
    if not (isinstance(width, int) and isinstance(height, int)) or width < 16 or height < 16:
        raise ValueError(f"width and height must be integers >= 16, got {width}, {height}")
    if camera == "head" and body is None:
        raise ValueError("the head camera needs the body pose (x, y, heading)")
    p = session.world.p
    view, projection = _camera(session, camera, width, height, body or (0.0, 0.0, 0.0))
    _, _, rgba, _, _ = p.getCameraImage(
        width,
        height,
        view,
        projection,
        renderer=p.ER_TINY_RENDERER,
        shadow=0,
        physicsClientId=session.world.client,
    )
    image = np.ascontiguousarray(
        np.reshape(np.asarray(rgba, dtype=np.uint8), (height, width, 4))[:, :, :3]
    )
    thickness = max(1, round(min(width, height) / 240))
    for points, colour in ((planned, _PLANNED_BGR), (walked, _WALKED_BGR)):
        if points is not None:
            _polyline(
                image, np.asarray(points, dtype=np.float64), colour, view, projection, thickness
            )
    return image


def annotate(image: npt.NDArray[np.uint8], time_s: float | None = None) -> npt.NDArray[np.uint8]:
    """``image`` (RGB, changed in place and returned) with a legend of the planned (white)
    and walked (magenta) paths in the upper left corner and, when given, the simulated time
    in the upper right. Images narrower than 120 pixels are left as they are."""
    import cv2

    height, width = image.shape[:2]
    if width < 120:
        return image
    scale = max(0.35, min(width, 2 * height) / 900.0)
    font = cv2.FONT_HERSHEY_SIMPLEX
    line_height = int(round(26 * scale)) + 4
    entries = (("planned path", _PLANNED_BGR), ("walked path", _WALKED_BGR))
    box_width = int(round(180 * scale)) + 12
    overlay = image.copy()
    cv2.rectangle(overlay, (4, 4), (4 + box_width, 8 + line_height * len(entries)), (0, 0, 0), -1)
    image[:] = cv2.addWeighted(overlay, 0.55, image, 0.45, 0)
    sample = int(30 * scale) + 6
    for k, (text, colour) in enumerate(entries):
        y = 4 + line_height * (k + 1) - 4
        mid = y - line_height // 3
        cv2.line(image, (10, mid), (10 + sample, mid), colour, 2, cv2.LINE_AA)
        cv2.putText(image, text, (16 + sample, y), font, scale, (255, 255, 255), 1, cv2.LINE_AA)
    if time_s is not None:
        clock = f"t = {time_s:5.1f} s"
        (text_width, text_height), _ = cv2.getTextSize(clock, font, scale, 1)
        overlay = image.copy()
        cv2.rectangle(
            overlay, (width - text_width - 12, 4), (width - 4, 12 + text_height), (0, 0, 0), -1
        )
        image[:] = cv2.addWeighted(overlay, 0.55, image, 0.45, 0)
        cv2.putText(
            image, clock, (width - text_width - 8, 8 + text_height), font, scale,
            (255, 255, 255), 1, cv2.LINE_AA,
        )  # fmt: skip
    return image


def write_gif(
    frames: Sequence[npt.NDArray[np.uint8]],
    path: str | Path,
    fps: float = 8.0,
    *,
    durations_ms: Sequence[float] | None = None,
) -> Path:
    """Write RGB frames as a looping animated GIF (Pillow), ``fps`` frames per second or, when
    given, each frame shown for its own duration in milliseconds; returns the path."""
    from PIL import Image

    if len(frames) == 0:
        raise ValueError("no frames to write")
    if not (math.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be positive, got {fps}")
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    images = [Image.fromarray(frame) for frame in frames]
    if durations_ms is None:
        duration: int | list[int] = max(20, int(round(1000.0 / fps)))
    else:
        if len(durations_ms) != len(frames):
            raise ValueError(f"{len(durations_ms)} durations for {len(frames)} frames")
        duration = [max(20, int(round(d))) for d in durations_ms]
    images[0].save(
        out,
        save_all=True,
        append_images=images[1:],
        duration=duration,
        loop=0,
        optimize=False,
    )
    return out


def render_trial(
    session: WalkingSession,
    path_m: npt.ArrayLike,
    *,
    seed: int | None,
    localisation: str = "truth",
    frames_dir: str | Path | None = None,
    gif: str | Path | None = None,
    gif_camera: str = "oblique",
    gif_seconds_per_frame: float = 0.5,
    size: tuple[int, int] = (480, 360),
    gif_size: tuple[int, int] = (320, 240),
) -> dict[str, Any]:
    """Replay one trial and write its pictures.

    ``frames_dir`` receives ``overhead.png``, ``oblique.png`` and ``head.png`` of the final
    pose (head: the pose half way through the walk) with the planned and walked paths drawn
    in, a legend and the clock; ``gif`` an animation with one frame every
    ``gif_seconds_per_frame`` simulated seconds, each shown for that long (the animation
    runs in real time and lasts as long as the walk), the walked path drawn up to the
    current step.

    Returns
    -------
    dict
        ``{"frames": [paths], "gif": path or None, "gif_frames": count, "gif_seconds":
        duration of the animation, "walk_seconds": simulated time of the walk}``.
    """
    from PIL import Image

    path = np.array(path_m, dtype=np.float64)
    motion = trial_motion(session, path, seed, localisation, MIN_TICK_HZ, TIME_LIMIT)
    if not (math.isfinite(gif_seconds_per_frame) and gif_seconds_per_frame > 0):
        raise ValueError(f"gif_seconds_per_frame must be positive, got {gif_seconds_per_frame}")
    written: dict[str, Any] = {
        "frames": [], "gif": None, "gif_frames": 0, "gif_seconds": 0.0, "walk_seconds": 0.0,
    }  # fmt: skip
    if motion.count == 0:
        return written
    humanoid = session.humanoid
    walked = motion.walked[:, :2]
    traj = motion.trajectory

    def pose_at(tick: int) -> tuple[float, float, float]:
        humanoid.apply(motion.poses, tick)
        return (
            float(traj.centres[tick, 0]),
            float(traj.centres[tick, 1]),
            float(traj.headings[tick]),
        )

    if frames_dir is not None:
        out = Path(frames_dir)
        out.mkdir(parents=True, exist_ok=True)
        last = motion.count - 1
        for camera in CAMERAS:
            tick = last if camera != "head" else motion.count // 2
            body = pose_at(tick)
            image = render_frame(
                session, camera, width=size[0], height=size[1], planned=path,
                walked=walked[: int(traj.steps[tick]) + 2], body=body,
            )  # fmt: skip
            annotate(image, tick / MIN_TICK_HZ)
            target = out / f"{camera}.png"
            Image.fromarray(image).save(target)
            written["frames"].append(str(target))
    if gif is not None:
        every = max(1, int(round(gif_seconds_per_frame * MIN_TICK_HZ)))
        ticks = list(range(0, motion.count, every))
        if ticks[-1] != motion.count - 1:
            ticks.append(motion.count - 1)
        frames = []
        for tick in ticks:
            body = pose_at(tick)
            image = render_frame(
                session, gif_camera, width=gif_size[0], height=gif_size[1], planned=path,
                walked=np.vstack([walked[: int(traj.steps[tick]) + 1], [body[:2]]]),
                body=body,
            )  # fmt: skip
            frames.append(annotate(image, tick / MIN_TICK_HZ))
        # Each frame lasts until the next one's simulated time; the last one a frame's worth.
        times = np.array(ticks, dtype=np.float64) / MIN_TICK_HZ
        durations = np.append(np.diff(times), gif_seconds_per_frame) * 1000.0
        written["gif"] = str(write_gif(frames, gif, durations_ms=durations.tolist()))
        written["gif_frames"] = len(frames)
        written["gif_seconds"] = float(durations.sum() / 1000.0)
    written["walk_seconds"] = float((motion.count - 1) / MIN_TICK_HZ)
    return written
