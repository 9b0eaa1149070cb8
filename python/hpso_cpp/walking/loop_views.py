"""What the closed loop of :mod:`hpso_cpp.walking.loop` sees: the head camera's view footprint on
the ground, and the two perceptions that map the field from it.

``"oracle"`` (:class:`OraclePerception`)
    Perfect perception: every map cell inside the camera's view footprint on the ground (from
    the true pose) takes the true field's occupancy. This is the ground-truth comparison for
    the camera mode: it has the same field of view, blind zone and memory, but no image, no
    segmentation and no projection error.
``"camera"`` (:class:`CameraPerception`)
    The robot's head camera rendered by PyBullet, segmented and projected to the ground by
    :mod:`hpso_cpp.walking.camera`, :mod:`hpso_cpp.walking.perception` and
    :mod:`hpso_cpp.walking.ground_map`, with the seeded realism knobs (image noise, lighting
    gain, camera pitch error).
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
import numpy.typing as npt

from hpso_cpp import _checks
from hpso_cpp._checks import real
from hpso_cpp._config_dict import ConfigDict
from hpso_cpp.fields import Field
from hpso_cpp.walking.camera import CAMERA_HEIGHT_FRACTION, CameraConfig, HeadCamera
from hpso_cpp.walking.gait import Pose2D
from hpso_cpp.walking.ground_map import GroundMap
from hpso_cpp.walking.perception import PerceptionConfig, perceive
from hpso_cpp.walking.trial import WalkingSession

if TYPE_CHECKING:
    from hpso_cpp.walking.loop import LoopConfig

__all__ = ["CameraPerception", "OraclePerception", "ViewGeometry", "view_footprint"]


@dataclass(frozen=True)
class ViewGeometry(ConfigDict):
    """Pinhole camera on the head, for the footprint of the oracle perception.

    Attributes
    ----------
    width, height : int
        Image size in pixels (only the aspect ratio matters here).
    fov_deg : float
        Vertical field of view, degrees (PyBullet's convention).
    height_m : float
        Camera height above the floor, metres.
    pitch_deg : float
        Downward tilt of the optical axis below the horizontal, degrees.
    far : float
        Farthest ground distance from the camera that is mapped, metres (the range
        ring of :class:`hpso_cpp.walking.perception.PerceptionConfig`).
    forward_m : float
        Camera position in front of the body centre, metres.
    """

    width: int = 320
    height: int = 240
    fov_deg: float = 60.0
    height_m: float = 1.2
    pitch_deg: float = 35.0
    far: float = 4.0
    forward_m: float = CameraConfig.forward_m

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            _checks.count(getattr(self, name), name, 1)
        for name in ("fov_deg", "height_m", "far"):
            if real(getattr(self, name), name) <= 0.0:
                raise ValueError(f"{name} must be positive, got {getattr(self, name)!r}")
        if not self.fov_deg < 180.0:
            raise ValueError(f"fov_deg must be below 180, got {self.fov_deg}")
        if not -90.0 < real(self.pitch_deg, "pitch_deg") < 90.0:
            raise ValueError(f"pitch_deg must lie in (-90, 90), got {self.pitch_deg}")
        real(self.forward_m, "forward_m")


def view_footprint(
    pose: Pose2D, geometry: ViewGeometry, samples: int = 16
) -> npt.NDArray[np.float64]:
    """The ground polygon a camera sees from ``pose`` (field metres), clipped to ``far``.

    The image border is sampled at ``samples`` points per edge; each ray that meets the floor
    within ``geometry.far`` of the camera's foot point gives its floor point, any other ray the
    point at ``far`` in its horizontal direction.

    Returns
    -------
    numpy.ndarray
        ``(M, 2)`` polygon vertices, field frame (x right, y down).
    """
    if not isinstance(pose, Pose2D):
        raise TypeError(f"pose must be a Pose2D, got {type(pose).__name__}")
    if not isinstance(geometry, ViewGeometry):
        raise TypeError(f"geometry must be a ViewGeometry, got {type(geometry).__name__}")
    c, s = math.cos(pose.heading), math.sin(pose.heading)
    pitch = math.radians(geometry.pitch_deg)
    tan_v = math.tan(math.radians(geometry.fov_deg) / 2.0)
    tan_h = tan_v * geometry.width / geometry.height
    # Field frame with z up: forward d, the robot's right r (y is down), up z.
    d = np.array([c, s, 0.0])
    r = np.array([-s, c, 0.0])
    z = np.array([0.0, 0.0, 1.0])
    axis = math.cos(pitch) * d - math.sin(pitch) * z
    up = math.sin(pitch) * d + math.cos(pitch) * z
    t = np.linspace(-1.0, 1.0, samples)
    ones = np.ones(samples)
    # border in order: bottom edge left to right, right edge up, top edge right to left, left down
    a = np.concatenate([t, ones, -t, -ones])
    b = np.concatenate([-ones, t, ones, -t])
    rays = axis[None, :] + a[:, None] * tan_h * r[None, :] + b[:, None] * tan_v * up[None, :]
    eye = np.array([pose.x + geometry.forward_m * c, pose.y + geometry.forward_m * s])
    horizontal = np.hypot(rays[:, 0], rays[:, 1])
    down = -rays[:, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        reach = np.where(down > 1e-9, geometry.height_m * horizontal / down, np.inf)
    reach = np.minimum(reach, geometry.far)
    unit = rays[:, :2] / np.maximum(horizontal, 1e-12)[:, None]
    points: npt.NDArray[np.float64] = eye[None, :] + reach[:, None] * unit
    return points


class _Perception(Protocol):
    """What the loop needs from a perception mode."""

    render_ms: float
    vision_ms: float
    frames: int

    def observe(
        self, true_pose: Pose2D, believed_pose: Pose2D, head_pitch_deg: float = 0.0
    ) -> bool: ...

    def occupancy(self) -> npt.NDArray[np.uint8]: ...

    def iou(self) -> float: ...


def _iou(mapped: npt.NDArray[np.uint8], truth: npt.NDArray[np.uint8]) -> float:
    a, b = mapped != 0, truth != 0
    union = int(np.count_nonzero(a | b))
    return 1.0 if union == 0 else int(np.count_nonzero(a & b)) / union


class OraclePerception:
    """Perfect perception: the true occupancy inside the view footprint, remembered.

    Parameters
    ----------
    field : Field
    resolution : float
        Metres per map cell.
    geometry : ViewGeometry
        The camera whose footprint is mapped.

    Attributes
    ----------
    render_ms, vision_ms : float
        Accumulated time: 0 for rendering (there is no image), the footprint fill for vision.
    frames : int
        Observations made.
    """

    def __init__(self, field: Field, resolution: float, geometry: ViewGeometry) -> None:
        if not isinstance(field, Field):
            raise TypeError(f"field must be a Field, got {type(field).__name__}")
        if not isinstance(geometry, ViewGeometry):
            raise TypeError(f"geometry must be a ViewGeometry, got {type(geometry).__name__}")
        self.field = field
        self.resolution = float(resolution)
        self.geometry = geometry
        self._truth, _ = field.rasterise(self.resolution)
        self._seen = np.zeros(self._truth.shape, dtype=np.uint8)
        self._occupancy = np.zeros(self._truth.shape, dtype=np.uint8)
        self.render_ms = 0.0
        self.vision_ms = 0.0
        self.frames = 0

    def observe(
        self, true_pose: Pose2D, believed_pose: Pose2D, head_pitch_deg: float = 0.0
    ) -> bool:
        """Map the footprint seen from the true pose (the head tilted ``head_pitch_deg``
        further down); True when the occupancy changed."""
        import cv2

        started = time.perf_counter()
        geometry = self.geometry
        if head_pitch_deg:
            pitch = geometry.pitch_deg + head_pitch_deg
            geometry = dataclasses.replace(geometry, pitch_deg=pitch)
        polygon = view_footprint(true_pose, geometry)
        pixels = np.round(self.field.to_pixels(polygon, self.resolution)).astype(np.int32)
        cv2.fillPoly(self._seen, [pixels.reshape(-1, 1, 2)], 1)
        occupancy = self._truth & self._seen
        changed = not np.array_equal(occupancy, self._occupancy)
        self._occupancy = occupancy
        self.frames += 1
        self.vision_ms += (time.perf_counter() - started) * 1e3
        return changed

    def occupancy(self) -> npt.NDArray[np.uint8]:
        """Mapped occupancy ``(H, W)`` (1 obstacle, 0 free or unseen); a copy."""
        return self._occupancy.copy()

    def seen(self) -> npt.NDArray[np.bool_]:
        """Cells seen at least once ``(H, W)``."""
        seen: npt.NDArray[np.bool_] = self._seen != 0
        return seen

    def iou(self) -> float:
        """Intersection over union of mapped and true obstacle cells (1 with neither)."""
        return _iou(self._occupancy, self._truth)


class CameraPerception:
    """The rendered head camera, segmentation, ground projection and the ground map.

    Built on :mod:`hpso_cpp.walking.camera`, :mod:`hpso_cpp.walking.perception` and
    :mod:`hpso_cpp.walking.ground_map`; the image is rendered from the true pose and
    projected with the believed one.

    Parameters
    ----------
    session : WalkingSession
        A session built with ``visuals=True`` (the camera sees carpet and lines).
    resolution : float
        Metres per map cell.
    camera : CameraConfig or None
        None: the defaults with the camera at 93 % of the body height, ``pitch_error_deg``
        and the TinyRenderer.
    noise_sigma, lighting_gain, pitch_error_deg : float
        Realism knobs.
    rng : numpy.random.Generator
        The perception's random stream.
    """

    def __init__(
        self,
        session: WalkingSession,
        resolution: float,
        camera: Any,
        noise_sigma: float,
        lighting_gain: float,
        pitch_error_deg: float,
        rng: np.random.Generator,
    ) -> None:
        if camera is None:
            # TinyRenderer by default: at 320 x 240 it is faster than EGL on a CPU-only
            # machine (BENCHMARKS.md); CameraConfig.renderer chooses.
            camera = CameraConfig(
                height_m=CAMERA_HEIGHT_FRACTION * session.humanoid.height,
                pitch_error_deg=pitch_error_deg,
                renderer="tiny",
            )
        elif pitch_error_deg != 0.0:
            camera = dataclasses.replace(camera, pitch_error_deg=pitch_error_deg)
        self.session = session
        self.camera = HeadCamera(session, camera)
        self.config = PerceptionConfig(noise_sigma=noise_sigma, lighting_gain=lighting_gain)
        self._perceive = perceive
        field = session.field
        self.map = GroundMap(field.width, field.height, resolution=resolution)
        self.rng = rng
        self.render_ms = 0.0
        self.vision_ms = 0.0
        self.frames = 0

    def observe(
        self, true_pose: Pose2D, believed_pose: Pose2D, head_pitch_deg: float = 0.0
    ) -> bool:
        """Pose the body standing at the true pose, render from there (the head tilted
        ``head_pitch_deg`` further down), perceive with the believed pose and update the
        map."""
        started = time.perf_counter()
        humanoid = self.session.humanoid
        humanoid.pose(
            (true_pose.x, true_pose.y),
            true_pose.heading,
            humanoid.cycle.step_start_phase,
            float(humanoid.amplitudes([0.0])[0]),
        )
        frame = self.camera.render(true_pose, head_pitch_deg)
        rendered = time.perf_counter()
        observation = self._perceive(frame, believed_pose, self.config, self.rng)
        changed = bool(self.map.update(observation))
        self.render_ms += (rendered - started) * 1e3
        self.vision_ms += (time.perf_counter() - rendered) * 1e3
        self.frames += 1
        return changed

    def occupancy(self) -> npt.NDArray[np.uint8]:
        """The ground map's occupancy ``(H, W)``."""
        return np.asarray(self.map.occupancy(), dtype=np.uint8)

    def iou(self) -> float:
        """The ground map's IoU against the true field."""
        return float(self.map.iou(self.session.field))


def _default_geometry(session: WalkingSession, camera: Any) -> ViewGeometry:
    if isinstance(camera, ViewGeometry):
        return camera
    return ViewGeometry(height_m=CAMERA_HEIGHT_FRACTION * session.humanoid.height)


def _make_perception(
    session: WalkingSession, config: LoopConfig, seed: int
) -> OraclePerception | CameraPerception:
    if config.perception == "oracle":
        return OraclePerception(
            session.field, config.resolution, _default_geometry(session, config.camera)
        )
    return CameraPerception(
        session,
        config.resolution,
        config.camera,
        float(config.noise_sigma),
        float(config.lighting_gain),
        float(config.pitch_error_deg),
        np.random.default_rng([seed, 1]),
    )
