"""The head camera as the navigator knows it: a pinhole on the robot, and one frame's perception.

Frames and units (the whole of :mod:`hpso_cpp.navigation`): the *robot frame* has its origin
on the floor under the body centre, x forward, y to the robot's left, z up, metres and
radians (yaw counter-clockwise seen from above). The camera looks along the robot's x axis
(turned by the head's yaw when the head pans), ``forward_m`` ahead of the body centre and
``height_m`` above the floor, tilted down by ``pitch_deg`` (plus the head's tilt and the
body's pitch from the IMU, when given). Image pixels follow OpenCV: column u to the right, row
v down, BGR channels.

Perception reuses :func:`hpso_cpp.walking.perception.perceive` (the core's FIRA colour
segmentation, floor contacts and inverse perspective mapping), run on a robot at the origin of
a frame with y to the right; :func:`observe` turns its output into the robot frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from hpso_cpp._checks import real
from hpso_cpp.walking.camera import CameraConfig, CameraPose, Frame
from hpso_cpp.walking.gait import Pose2D
from hpso_cpp.walking.perception import Observation, PerceptionConfig, perceive

__all__ = ["PIXEL_CONVENTIONS", "CameraModel", "FrameView", "observe"]

#: Which continuous image position pixel (0, 0) shows: ``"centre"`` (0.5, 0.5), as a real
#: camera and EGL; ``"tiny"`` (0, 1), PyBullet's TinyRenderer (see
#: :data:`hpso_cpp.walking.camera.SAMPLE_OFFSETS`).
PIXEL_CONVENTIONS = {"centre": "egl", "tiny": "tiny"}


@dataclass(frozen=True)
class CameraModel:
    """Intrinsics and mounting of the head camera.

    Attributes
    ----------
    width, height : int
        Image size, pixels.
    fov_deg : float
        Vertical field of view, degrees (square pixels, principal point at the image centre;
        undistort and crop a real camera's image to this model first). With a calibrated
        focal length ``fy`` in pixels: ``fov_deg = 2 * degrees(atan(height / (2 * fy)))``.
    height_m : float
        Optical centre above the floor, metres.
    pitch_deg : float
        Downward tilt of the optical axis below the horizontal, degrees.
    forward_m : float
        Optical centre ahead of the body centre, metres.
    pixel_convention : {"centre", "tiny"}
        See :data:`PIXEL_CONVENTIONS`.
    self_mask : numpy.ndarray or None
        ``bool (height, width)``: pixels showing the robot's own body (they block the view);
        None: none.
    """

    width: int = 320
    height: int = 240
    fov_deg: float = 60.0
    height_m: float = 1.116
    pitch_deg: float = 35.0
    forward_m: float = 0.08
    pixel_convention: str = "centre"
    self_mask: npt.NDArray[np.bool_] | None = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        # CameraConfig validates sizes, field of view and pitch.
        self.config()
        if self.pixel_convention not in PIXEL_CONVENTIONS:
            raise ValueError(
                f"pixel_convention must be one of {tuple(PIXEL_CONVENTIONS)}, "
                f"got {self.pixel_convention!r}"
            )
        if self.self_mask is not None:
            mask = np.asarray(self.self_mask)
            if mask.shape != (self.height, self.width):
                raise ValueError(
                    f"self_mask must have shape {(self.height, self.width)}, got {mask.shape}"
                )
            object.__setattr__(self, "self_mask", mask.astype(bool))

    @classmethod
    def from_config(cls, config: CameraConfig, **changes: object) -> CameraModel:
        """The model of a simulated :class:`~hpso_cpp.walking.camera.CameraConfig` (its
        believed pitch; the TinyRenderer's pixel convention unless ``renderer == "egl"``)."""
        if config.height_m is None:
            raise ValueError("config.height_m must be a number")
        values: dict[str, object] = {
            "width": config.width,
            "height": config.height,
            "fov_deg": config.fov_deg,
            "height_m": config.height_m,
            "pitch_deg": config.pitch_deg,
            "forward_m": config.forward_m,
            "pixel_convention": "centre" if config.renderer == "egl" else "tiny",
        }
        values.update(changes)
        return cls(**values)  # type: ignore[arg-type]

    def config(self, extra_pitch_deg: float = 0.0) -> CameraConfig:
        """This model as a :class:`~hpso_cpp.walking.camera.CameraConfig`."""
        return CameraConfig(
            width=self.width,
            height=self.height,
            fov_deg=self.fov_deg,
            height_m=self.height_m,
            pitch_deg=self.pitch_deg + extra_pitch_deg,
            forward_m=self.forward_m,
            renderer="tiny" if self.pixel_convention == "tiny" else "egl",
        )


@dataclass(frozen=True)
class FrameView:
    """What one frame shows, in the robot frame (metres).

    Attributes
    ----------
    points : numpy.ndarray
        ``(K, 2)`` obstacle floor points (contacts and samples along the segments).
    classes : numpy.ndarray
        ``uint8 (K,)`` their class ids (1 wall, 2 gate, 3 hole or yellow boundary line).
    visible : numpy.ndarray
        ``(P, 2)`` ground polygon in view.
    finish_points : numpy.ndarray
        ``(F, 2)`` floor points of finish-line (white) pixels.
    camera : CameraPose
        The camera used (in the y-right frame of :func:`observe`).
    ms : float
        Wall time of the whole perception, milliseconds.
    blind : numpy.ndarray
        ``(B, 2)`` floor points between the robot and a wall or gate that runs out of the
        image's bottom edge: blocked now, not remembered (the obstacle is somewhere on them).
    """

    points: npt.NDArray[np.float64]
    classes: npt.NDArray[np.uint8]
    visible: npt.NDArray[np.float64]
    finish_points: npt.NDArray[np.float64]
    camera: CameraPose
    ms: float
    blind: npt.NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 2)))


def _to_robot(points: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """From the y-right frame of the perception to the robot frame (y left)."""
    out = np.array(points, dtype=np.float64, copy=True).reshape(-1, 2)
    out[:, 1] = -out[:, 1]
    return out


def _segment_samples(
    observation: Observation, spacing: float
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.uint8]]:
    segments = observation.segments
    if len(segments) == 0:
        return np.zeros((0, 2)), np.zeros(0, dtype=np.uint8)
    lengths = np.hypot(*(segments[:, 1] - segments[:, 0]).T)
    counts = np.maximum(1, np.ceil(lengths / spacing).astype(np.intp))
    owner = np.repeat(np.arange(len(segments)), counts + 1)
    start = np.concatenate([[0], np.cumsum(counts + 1)[:-1]])
    t = (np.arange(len(owner)) - np.repeat(start, counts + 1)) / np.repeat(counts, counts + 1)
    a, b = segments[owner, 0], segments[owner, 1]
    return a + t[:, None] * (b - a), observation.segment_classes[owner]


def finish_mask(
    bgr: npt.NDArray[np.uint8], min_level: int, max_spread: int
) -> npt.NDArray[np.bool_]:
    """Pixels of the white finish line: every channel at least ``min_level`` and the channels
    within ``max_spread`` of each other, cleaned by a 1 x 3 opening."""
    import cv2

    blue, green, red = cv2.split(bgr)
    low = cv2.min(cv2.min(blue, green), red)
    high = cv2.max(cv2.max(blue, green), red)
    spread = cv2.subtract(high, low)
    mask = ((low >= min_level) & (spread <= max_spread)).astype(np.uint8)
    # a 1 x 3 opening: removes isolated noise pixels but keeps a line one or two rows thin
    # (the 5 cm line is about 1.5 rows high 3 m ahead)
    opened = np.asarray(cv2.morphologyEx(mask, cv2.MORPH_OPEN, np.ones((1, 3), np.uint8)))
    result: npt.NDArray[np.bool_] = opened != 0
    return result


def observe(
    bgr: npt.NDArray[np.uint8],
    model: CameraModel,
    perception: PerceptionConfig,
    *,
    head_yaw: float = 0.0,
    extra_pitch_deg: float = 0.0,
    sample_spacing: float = 0.02,
    finish_level: int = 150,
    finish_spread: int = 60,
    near_limit_m: float = 0.15,
) -> FrameView:
    """Segment one BGR frame and project it to the floor, robot frame.

    Parameters
    ----------
    bgr : numpy.ndarray
        ``uint8 (height, width, 3)``, OpenCV channel order; not modified.
    model : CameraModel
    perception : PerceptionConfig
        Segmentation and projection settings (its noise and lighting knobs should stay off:
        the image is what the camera gave).
    head_yaw : float
        Head pan, radians, counter-clockwise.
    extra_pitch_deg : float
        Tilt added to the mounting pitch (head tilt, body pitch), degrees, down positive.
    sample_spacing : float
        Spacing of the points sampled along obstacle segments, metres.
    finish_level, finish_spread : int
        White-pixel thresholds of :func:`finish_mask`.
    near_limit_m : float
        Blind-zone marks (walls and gates running out of the image's bottom edge) stop this
        far from the body centre, metres.
    """
    import time

    started = time.perf_counter()
    config = model.config(extra_pitch_deg)
    # y-right frame: a robot at the origin facing +x; a left pan is a negative heading there.
    pose = Pose2D(0.0, 0.0, -real(head_yaw, "head_yaw"))
    camera = CameraPose.from_pose(config, pose, config.pitch_deg)
    mask = (
        np.zeros((model.height, model.width), dtype=bool)
        if model.self_mask is None
        else model.self_mask
    )
    frame = Frame(
        rgb=bgr[:, :, ::-1],
        body_mask=mask,
        pose=pose,
        true_camera=camera,
        believed_camera=camera,
        render_ms=0.0,
        renderer=PIXEL_CONVENTIONS[model.pixel_convention],
    )
    observation = perceive(frame, pose, perception, None)
    samples, sample_classes = _segment_samples(observation, sample_spacing)
    # A wall or gate that runs out of the image's bottom edge stands in the blind zone, between
    # the robot and that edge's floor point: the edge's floor point is an obstacle point, and
    # the floor along those columns' rays from the edge back to ``near_limit_m`` from the body
    # centre is blocked for this frame (``FrameView.blind``).
    assert observation.class_map is not None
    last_rows = observation.class_map[-4:]
    bottom = last_rows[-1]
    solid_rows = ((last_rows == 1) | (last_rows == 2)).all(axis=0) & (last_rows == bottom).all(
        axis=0
    )
    # runs at least 5 columns wide (a 1-D opening): image noise never marks the blind zone
    run = np.convolve(solid_rows.astype(np.int32), np.ones(5, np.int32), "same") == 5
    solid_rows = np.convolve(run.astype(np.int32), np.ones(5, np.int32), "same") > 0
    solid = np.nonzero(solid_rows)[0][::2]
    du, dv = frame.sample_offset
    edge, edge_hit = camera.intersect(solid + du, np.full(len(solid), model.height + dv - 0.5), 0.0)
    edge, edge_classes = edge[edge_hit], bottom[solid][edge_hit].astype(np.uint8)
    blind = np.zeros((0, 2))
    if len(edge):
        foot = np.array([camera.position[0], -camera.position[1]])
        reach = np.hypot(*(edge - foot).T)
        steps = np.arange(0.0, float(reach.max()) + sample_spacing, sample_spacing)
        along = (edge - foot) / np.maximum(reach, 1e-9)[:, None]
        ray = foot[None, None, :] + steps[None, :, None] * along[:, None, :]
        inside = (steps[None, :] <= reach[:, None]) & (
            np.hypot(*ray.transpose(2, 0, 1)) >= near_limit_m
        )
        blind = ray[inside]
    points = np.vstack([observation.contacts, samples, edge])
    classes = np.concatenate([observation.classes, sample_classes, edge_classes]).astype(np.uint8)

    white = finish_mask(bgr, finish_level, finish_spread) & ~mask
    rows, cols = np.nonzero(white[:, ::2])  # every other column: enough for a line fit
    floor, hit = camera.intersect(cols * 2 + du, rows + dv, 0.0)
    floor = floor[hit]
    if len(floor):
        near = camera.ground_distance(floor) <= perception.max_range_m
        floor = floor[near]
    return FrameView(
        points=_to_robot(points),
        classes=classes,
        visible=_to_robot(observation.visible),
        finish_points=_to_robot(floor),
        camera=camera,
        ms=(time.perf_counter() - started) * 1e3,
        blind=_to_robot(blind),
    )


def vertical_fov_deg(focal_px: float, height: int) -> float:
    """Vertical field of view (degrees) of a focal length in pixels and an image height."""
    return 2.0 * math.degrees(math.atan(0.5 * height / real(focal_px, "focal_px")))
