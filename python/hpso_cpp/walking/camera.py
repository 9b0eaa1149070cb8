"""The robot's head camera: a pinhole model placed by the robot's pose, rendered by PyBullet.

Frames and units. Poses are :class:`~hpso_cpp.walking.gait.Pose2D` in the field frame (metres,
x right, y *down*, origin at the map's top-left corner, heading ``theta`` facing
``(cos theta, sin theta)``). The camera itself is described in PyBullet's world frame
(``X = x``, ``Y = -y``, ``Z`` up, metres; see :mod:`hpso_cpp.walking.world`), because that
frame is right-handed. The camera's own axes follow the OpenCV convention: x to the right of
the image, y down the image, z along the optical axis.

Model. The camera sits ``forward_m`` ahead of the body centre at ``height_m`` above the floor,
looks along the body's heading and is pitched down by ``pitch_deg`` (no roll). Its intrinsics
follow from the vertical field of view and the image size: square pixels, the principal point
at the image centre, ``f = (height / 2) / tan(fov / 2)`` pixels. Continuous pixel coordinates
put the top-left corner of the image at ``(0, 0)``; pixel ``(column u, row v)`` covers
``[u, u + 1) x [v, v + 1)``, so its centre is ``(u + 0.5, v + 0.5)``.

The *true* camera (the one rendering the picture) is pitched by ``pitch_deg +
pitch_error_deg``; the robot *believes* it is pitched by ``pitch_deg`` and uses that for
inverse perspective mapping. Every :class:`Frame` carries both.

Rendering. PyBullet's EGL renderer plugin (headless, also without a GPU through Mesa's
llvmpipe) draws only bodies created after it was loaded, no vertex-list meshes and no
recoloured textures, and loading then unloading it in a client breaks that client's
TinyRenderer. So :class:`HeadCamera` never touches the world it is given: for EGL it builds a
*mirror* of it (a client that loads the plugin first and rebuilds the field with OBJ meshes,
plus a copy of the robot's body re-posed from the real one before every picture), renders a
probe view there and compares it with TinyRenderer's view of the real world. It keeps EGL when
they agree and falls back to TinyRenderer otherwise (:attr:`HeadCamera.egl_problem` says why).
:attr:`Frame.renderer` names the renderer of each picture. At most one camera per process
holds an EGL mirror (two live EGL contexts with bodies crash the plugin): a newer camera takes
it over and the older one goes on with TinyRenderer.
"""

from __future__ import annotations

import importlib.util
import math
import time
import weakref
from dataclasses import dataclass, replace
from types import MappingProxyType, TracebackType
from typing import Any

import numpy as np
import numpy.typing as npt

from hpso_cpp._checks import real
from hpso_cpp._config_dict import ConfigDict
from hpso_cpp.walking.gait import Pose2D
from hpso_cpp.walking.humanoid import BODY_HEIGHTS
from hpso_cpp.walking.world import FieldWorld, quiet_native_output

__all__ = [
    "CAMERA_HEIGHT_FRACTION",
    "EGL_PROBE_TOLERANCE",
    "RENDERERS",
    "SAMPLE_OFFSETS",
    "CameraConfig",
    "CameraPose",
    "Frame",
    "HeadCamera",
    "egl_plugin_path",
]

#: Renderer choices of :class:`CameraConfig`: ``"auto"`` tries EGL and falls back to the
#: software TinyRenderer.
RENDERERS = ("auto", "egl", "tiny")

#: Continuous image position ``(u, v)`` that the pixel of index ``(0, 0)`` shows, per renderer
#: (pixel ``(column c, row r)`` shows ``(c + du, r + dv)``). Measured with a straight floor
#: edge at 12 known distances between 1.5 and 1.6 m: with these offsets the mean row error of
#: the detected edge is -0.01 px for both renderers (standard deviation 0.28-0.29 px, the
#: quantisation of one row). TinyRenderer samples its bottom-up raster at integer positions
#: and flips it, hence its ``dv = 1``; EGL samples pixel centres.
SAMPLE_OFFSETS = MappingProxyType({"tiny": (0.0, 1.0), "egl": (0.5, 0.5)})

#: Largest fraction of differing pixels for which the EGL probe view still counts as equal
#: to the TinyRenderer one (shading differs slightly between the two).
EGL_PROBE_TOLERANCE = 0.05

#: Default camera height as a fraction of the body's standing height (eyes of the humanoid).
CAMERA_HEIGHT_FRACTION = 0.93


@dataclass(frozen=True)
class CameraConfig(ConfigDict):
    """Head camera parameters.

    Attributes
    ----------
    width, height : int
        Image size in pixels (16 .. 4096).
    fov_deg : float
        Vertical field of view, degrees, in ``(1, 170)``.
    height_m : float or None
        Height of the optical centre above the floor, metres. None: ``0.93`` times the
        body's standing height (:data:`CAMERA_HEIGHT_FRACTION`; the adult body when the
        camera is built on a bare :class:`FieldWorld`).
    pitch_deg : float
        Downward tilt of the optical axis from the horizontal, degrees, in ``(-90, 90)``.
    forward_m : float
        Distance of the optical centre ahead of the body centre along the heading, metres.
    near, far : float
        Clipping distances of the renderer, metres (``0 < near < far``).
    pitch_error_deg : float
        The true pitch is ``pitch_deg + pitch_error_deg``; the robot believes ``pitch_deg``.
    renderer : {"auto", "egl", "tiny"}
        ``"egl"`` fails when the plugin does not load; ``"auto"`` falls back to TinyRenderer.
    """

    width: int = 320
    height: int = 240
    fov_deg: float = 60.0
    height_m: float | None = None
    pitch_deg: float = 35.0
    forward_m: float = 0.08
    near: float = 0.05
    far: float = 20.0
    pitch_error_deg: float = 0.0
    renderer: str = "auto"

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise TypeError(f"{name} must be an int, got {type(value).__name__}")
            if not 16 <= int(value) <= 4096:
                raise ValueError(f"{name} must be in [16, 4096], got {value}")
        fov = real(self.fov_deg, "fov_deg")
        if not 1.0 < fov < 170.0:
            raise ValueError(f"fov_deg must be in (1, 170), got {fov}")
        if self.height_m is not None and not real(self.height_m, "height_m") > 0.0:
            raise ValueError(f"height_m must be positive, got {self.height_m}")
        pitch = real(self.pitch_deg, "pitch_deg")
        error = real(self.pitch_error_deg, "pitch_error_deg")
        if not (-90.0 < pitch < 90.0 and -90.0 < pitch + error < 90.0):
            raise ValueError("pitch_deg and pitch_deg + pitch_error_deg must be in (-90, 90)")
        real(self.forward_m, "forward_m")
        near, far = real(self.near, "near"), real(self.far, "far")
        if not 0.0 < near < far:
            raise ValueError(f"need 0 < near < far, got near={near}, far={far}")
        if self.renderer not in RENDERERS:
            raise ValueError(f"renderer must be one of {RENDERERS}, got {self.renderer!r}")

    @property
    def focal_px(self) -> float:
        """Focal length in pixels (square pixels)."""
        return 0.5 * self.height / math.tan(math.radians(self.fov_deg) / 2.0)

    @property
    def intrinsics(self) -> npt.NDArray[np.float64]:
        """The 3 x 3 camera matrix ``K`` (pixels; principal point at the image centre)."""
        f = self.focal_px
        return np.array([[f, 0.0, self.width / 2.0], [0.0, f, self.height / 2.0], [0.0, 0.0, 1.0]])


@dataclass(frozen=True)
class CameraPose:
    """Intrinsics and extrinsics of one camera placement.

    Attributes
    ----------
    config : CameraConfig
        Image size and field of view (its ``height_m`` is resolved).
    position : tuple of float
        Optical centre in the world frame ``(X, Y, Z)``, metres (``X = x``, ``Y = -y``).
    yaw : float
        World yaw of the optical axis, radians (``-heading``).
    pitch : float
        Downward tilt from the horizontal, radians.
    """

    config: CameraConfig
    position: tuple[float, float, float]
    yaw: float
    pitch: float

    @classmethod
    def from_pose(cls, config: CameraConfig, pose: Pose2D, pitch_deg: float) -> CameraPose:
        """Place the camera on a robot pose (field frame) with a given pitch (degrees)."""
        if not isinstance(pose, Pose2D):
            raise TypeError(f"pose must be a Pose2D, got {type(pose).__name__}")
        if config.height_m is None:
            raise ValueError("config.height_m must be resolved (a number) to place the camera")
        cos_h, sin_h = math.cos(pose.heading), math.sin(pose.heading)
        x = pose.x + config.forward_m * cos_h
        y = pose.y + config.forward_m * sin_h
        return cls(config, (x, -y, float(config.height_m)), -pose.heading, math.radians(pitch_deg))

    @property
    def rotation(self) -> npt.NDArray[np.float64]:
        """Camera-to-world rotation (3 x 3): columns are the camera's x (right), y (down) and
        z (forward) axes in the world frame."""
        cy, sy = math.cos(self.yaw), math.sin(self.yaw)
        cp, sp = math.cos(self.pitch), math.sin(self.pitch)
        forward = np.array([cy * cp, sy * cp, -sp])
        right = np.array([sy, -cy, 0.0])
        down = np.cross(forward, right)
        return np.column_stack([right, down, forward])

    def rays(self, u: npt.ArrayLike, v: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """World directions ``(..., 3)`` (not normalised, camera-z component 1) of continuous
        pixel coordinates ``u`` (column) and ``v`` (row)."""
        uu, vv = np.broadcast_arrays(np.asarray(u, np.float64), np.asarray(v, np.float64))
        f = self.config.focal_px
        local = np.stack(
            [
                (uu - self.config.width / 2.0) / f,
                (vv - self.config.height / 2.0) / f,
                np.ones_like(uu),
            ],
            axis=-1,
        )
        result: npt.NDArray[np.float64] = local @ self.rotation.T
        return result

    def intersect(
        self, u: npt.ArrayLike, v: npt.ArrayLike, z: npt.ArrayLike = 0.0
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.bool_]]:
        """Back-project pixels onto the horizontal plane(s) at height ``z`` (metres).

        Returns
        -------
        points : numpy.ndarray
            ``(..., 2)`` *field* coordinates ``(x, y)`` in metres (y down); NaN where the ray
            does not reach the plane.
        hit : numpy.ndarray
            ``bool (...)``: the ray reaches the plane in front of the camera.
        """
        d = self.rays(u, v)
        zz = np.broadcast_to(np.asarray(z, np.float64), d.shape[:-1])
        drop = self.position[2] - zz
        with np.errstate(divide="ignore", invalid="ignore"):
            t = drop / -d[..., 2]
        hit = np.isfinite(t) & (t > 0.0)
        t = np.where(hit, t, np.nan)
        x = self.position[0] + t * d[..., 0]
        y_world = self.position[1] + t * d[..., 1]
        return np.stack([x, -y_world], axis=-1), hit

    def project(
        self, points_field: npt.ArrayLike, z: npt.ArrayLike = 0.0
    ) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.bool_]]:
        """Continuous pixel coordinates ``(..., 2)`` (u, v) of field points ``(..., 2)``
        (metres) lifted to height ``z``, and which lie in front of the camera."""
        pts = np.asarray(points_field, np.float64)
        if pts.ndim == 0 or pts.shape[-1] != 2:
            raise ValueError(f"points must have shape (..., 2), got {pts.shape}")
        zz = np.broadcast_to(np.asarray(z, np.float64), pts.shape[:-1])
        world = np.stack([pts[..., 0], -pts[..., 1], zz], axis=-1) - np.array(self.position)
        local = world @ self.rotation
        ahead = local[..., 2] > 1e-9
        depth = np.where(ahead, local[..., 2], np.nan)
        f = self.config.focal_px
        u = self.config.width / 2.0 + f * local[..., 0] / depth
        v = self.config.height / 2.0 + f * local[..., 1] / depth
        return np.stack([u, v], axis=-1), ahead

    def ground_distance(self, points_field: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Horizontal distance (metres) of field points from the optical centre."""
        pts = np.asarray(points_field, np.float64)
        return np.hypot(pts[..., 0] - self.position[0], -pts[..., 1] - self.position[1])

    def matrices(self, p: Any) -> tuple[list[float], list[float]]:
        """PyBullet view and projection matrices (column-major lists) of this camera."""
        rotation = self.rotation
        eye = np.array(self.position)
        target = eye + rotation[:, 2]
        up = -rotation[:, 1]
        view = p.computeViewMatrix(eye.tolist(), target.tolist(), up.tolist())
        projection = p.computeProjectionMatrixFOV(
            self.config.fov_deg,
            self.config.width / self.config.height,
            self.config.near,
            self.config.far,
        )
        return list(view), list(projection)


@dataclass(frozen=True)
class Frame:
    """One head-camera picture.

    Attributes
    ----------
    rgb : numpy.ndarray
        ``uint8 (H, W, 3)`` RGB image (row 0 at the top).
    body_mask : numpy.ndarray
        ``bool (H, W)``: pixels showing the robot's own body (from the renderer's object ids;
        the robot knows where its body is). All False when the camera has no body.
    pose : Pose2D
        The true robot pose the picture was taken from (field frame).
    true_camera : CameraPose
        Where the camera really was (true pitch).
    believed_camera : CameraPose
        The same placement with the pitch the robot believes (``pitch_deg``).
    render_ms : float
        Wall time of the render call, milliseconds.
    renderer : str
        ``"egl"`` or ``"tiny"``.
    """

    rgb: npt.NDArray[np.uint8]
    body_mask: npt.NDArray[np.bool_]
    pose: Pose2D
    true_camera: CameraPose
    believed_camera: CameraPose
    render_ms: float
    renderer: str

    @property
    def sample_offset(self) -> tuple[float, float]:
        """Continuous image position shown by pixel ``(0, 0)`` (:data:`SAMPLE_OFFSETS`)."""
        return SAMPLE_OFFSETS[self.renderer]

    @property
    def bgr(self) -> npt.NDArray[np.uint8]:
        """The image as a new contiguous BGR array (OpenCV order)."""
        return np.ascontiguousarray(self.rgb[:, :, ::-1])

    def camera_at(self, believed_pose: Pose2D) -> CameraPose:
        """The camera the robot believes in when it believes it stands at ``believed_pose``."""
        return CameraPose.from_pose(
            self.believed_camera.config, believed_pose, math.degrees(self.believed_camera.pitch)
        )


def egl_plugin_path() -> str | None:
    """File of PyBullet's EGL renderer plugin, or None when it is not installed."""
    spec = importlib.util.find_spec("eglRenderer")
    return None if spec is None or spec.origin is None else str(spec.origin)


#: The one HeadCamera that holds an EGL mirror world (at most one per process).
_EGL_OWNER: weakref.ref[HeadCamera] | None = None


class _EglFieldWorld(FieldWorld):
    """A copy of a :class:`FieldWorld` that PyBullet's EGL plugin can draw.

    The plugin draws only bodies created after it was loaded, no vertex-list meshes and no
    recoloured textures, so this client loads it first, builds each obstacle prism from a
    Wavefront OBJ file (written to a temporary directory, removed on :meth:`close`), replaces
    the textured ground plane by a grey slab just below the floor and lifts the visual-only
    marks (carpet, end zone, lines) 4 mm per layer instead of 1 mm, which EGL's depth buffer
    would not separate at a few metres. Nothing in it collides; it is only drawn.
    """

    def __init__(
        self, field: Any, plugin_path: str, heights: dict[str, float], visuals: bool
    ) -> None:
        import tempfile

        self._plugin_path = plugin_path
        self._meshes = tempfile.TemporaryDirectory(prefix="hpso_egl_")
        self._mesh_count = 0
        try:
            super().__init__(field, obstacle_heights=heights, visuals=visuals)
        except BaseException:
            self._meshes.cleanup()
            raise

    def close(self) -> None:
        super().close()
        self._meshes.cleanup()

    def _build_plane(self) -> int:
        with quiet_native_output():
            plugin = int(
                self.p.loadPlugin(
                    self._plugin_path, "_eglRendererPlugin", physicsClientId=self.client
                )
            )
        if plugin < 0:
            raise RuntimeError("loadPlugin failed")
        visual = self.p.createVisualShape(
            self.p.GEOM_BOX,
            halfExtents=[100.0, 100.0, 0.005],
            rgbaColor=[0.55, 0.55, 0.55, 1.0],
            physicsClientId=self.client,
        )
        return int(
            self.p.createMultiBody(
                baseMass=0.0,
                baseCollisionShapeIndex=-1,
                baseVisualShapeIndex=visual,
                basePosition=[0.0, 0.0, -0.006],
                physicsClientId=self.client,
            )
        )

    def _prism(self, polygon: npt.NDArray[np.float64], height: float, rgba: list[float]) -> int:
        from pathlib import Path

        from hpso_cpp.walking.world import field_to_world

        world = field_to_world(polygon)
        centre = world.mean(axis=0)
        local = world - centre
        k = len(local)
        lines = [f"v {x:.6f} {y:.6f} {z:.6f}" for z in (0.0, height) for x, y in local]
        faces: list[tuple[int, int, int]] = []
        for i in range(1, k - 1):  # both windings, as the world's own prism
            faces += [(0, i, i + 1), (0, i + 1, i), (k, k + i, k + i + 1), (k, k + i + 1, k + i)]
        for i in range(k):
            j = (i + 1) % k
            faces += [(i, j, k + j), (i, k + j, k + i), (i, k + j, j), (i, k + i, k + j)]
        lines += [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in faces]
        self._mesh_count += 1
        path = Path(self._meshes.name) / f"prism_{self._mesh_count}.obj"
        path.write_text("\n".join(lines) + "\n")
        with quiet_native_output():
            visual = self.p.createVisualShape(
                self.p.GEOM_MESH, fileName=str(path), rgbaColor=rgba, physicsClientId=self.client
            )
        return int(
            self.p.createMultiBody(
                baseMass=0.0,
                baseCollisionShapeIndex=-1,
                baseVisualShapeIndex=visual,
                basePosition=[float(centre[0]), float(centre[1]), 0.0],
                physicsClientId=self.client,
            )
        )

    def _visual_box(
        self,
        centre_field: npt.ArrayLike,
        half_x: float,
        half_y: float,
        rgba: list[float],
        z: float = 0.0,
        yaw: float = 0.0,
    ) -> int:
        return super()._visual_box(centre_field, half_x, half_y, rgba, z=4.0 * z, yaw=yaw)


class _MirrorBody:
    """A copy of the session's humanoid in the EGL world, re-posed before every picture."""

    def __init__(self, mirror: FieldWorld, humanoid: Any) -> None:
        from hpso_cpp.walking.humanoid import humanoid_urdf_path

        p = mirror.p
        self.p, self.source, self.client = p, humanoid, mirror.client
        with quiet_native_output():
            self.body_id = int(
                p.loadURDF(
                    str(humanoid_urdf_path()),
                    [0.0, 0.0, 1.0],
                    globalScaling=humanoid.scale,
                    flags=p.URDF_MAINTAIN_LINK_ORDER,
                    physicsClientId=self.client,
                )
            )
        for shape in p.getVisualShapeData(humanoid.body_id, physicsClientId=humanoid.client):
            p.changeVisualShape(
                self.body_id, shape[1], rgbaColor=list(shape[7]), physicsClientId=self.client
            )

    def sync(self) -> None:
        p, source = self.p, self.source
        position, orientation = p.getBasePositionAndOrientation(
            source.body_id, physicsClientId=source.client
        )
        p.resetBasePositionAndOrientation(
            self.body_id, position, orientation, physicsClientId=self.client
        )
        states = p.getJointStatesMultiDof(
            source.body_id, source.joint_indices, physicsClientId=source.client
        )
        p.resetJointStatesMultiDof(
            self.body_id,
            source.joint_indices,
            [list(state[0]) for state in states],
            physicsClientId=self.client,
        )


class HeadCamera:
    """The head camera of a robot standing in a :class:`FieldWorld`.

    Parameters
    ----------
    world : FieldWorld or WalkingSession
        Where to render. With a :class:`~hpso_cpp.walking.trial.WalkingSession` the body of
        its humanoid is masked in every frame and the default camera height follows the body
        (``0.93 x`` its height); the caller poses the body (as the trial does), the camera
        never moves it. A bare world has no body (adult height for the default).
    config : CameraConfig, optional

    Attributes
    ----------
    config : CameraConfig
        The configuration with ``height_m`` resolved.
    renderer : str
        ``"egl"`` or ``"tiny"``: what :meth:`render` uses.
    egl_problem : str or None
        Why EGL is not in use (None when it is, or when ``renderer="tiny"`` was asked for).

    Raises
    ------
    TypeError
        For a world of another type or a config that is not a :class:`CameraConfig`.
    RuntimeError
        If ``renderer="egl"`` and EGL is not usable.

    Notes
    -----
    Building the EGL mirror and its probe takes about 1.5 s (2 cores, loaded machine); a
    session should keep one camera for many frames. Call :meth:`close` (or use ``with``)
    to free the mirror.
    """

    def __init__(self, world: Any, config: CameraConfig | None = None) -> None:
        from hpso_cpp.walking.trial import WalkingSession

        config = CameraConfig() if config is None else config
        if not isinstance(config, CameraConfig):
            raise TypeError(f"config must be a CameraConfig, got {type(config).__name__}")
        if isinstance(world, WalkingSession):
            self.world: FieldWorld = world.world
            self.body_id: int | None = world.humanoid.body_id
            self._humanoid: Any = world.humanoid
            body_height = world.humanoid.height
        elif isinstance(world, FieldWorld):
            self.world = world
            self.body_id = None
            self._humanoid = None
            body_height = BODY_HEIGHTS["adult"]
        else:
            raise TypeError(
                f"world must be a FieldWorld or WalkingSession, got {type(world).__name__}"
            )
        if config.height_m is None:
            config = replace(config, height_m=CAMERA_HEIGHT_FRACTION * body_height)
        self.config = config
        self.p = self.world.p
        self.renderer = "tiny"
        self.egl_problem: str | None = None
        self._mirror: FieldWorld | None = None
        self._mirror_body: _MirrorBody | None = None
        if config.renderer != "tiny":
            self.egl_problem = self._try_egl()
            if self.egl_problem is not None and config.renderer == "egl":
                raise RuntimeError(f"EGL rendering is not usable: {self.egl_problem}")

    def _try_egl(self) -> str | None:
        """Build a mirror of the world with the EGL plugin loaded first (EGL draws only bodies
        created after it), render a probe view there and compare it with TinyRenderer's view
        of the real world. Returns None when EGL is in use, else why not. The real world is
        never touched: loading and unloading the plugin there would break its TinyRenderer.
        """
        path = egl_plugin_path()
        if path is None:
            return "the EGL renderer plugin of PyBullet is not installed"
        probe = self._probe_pose()
        reference = self.render(probe).rgb
        global _EGL_OWNER
        previous = _EGL_OWNER() if _EGL_OWNER is not None else None
        if previous is not None and previous is not self:
            # Two live EGL contexts with their own bodies crash the plugin: the newest camera
            # takes EGL, the older one goes on with TinyRenderer (its frames say so).
            previous.close()
            previous.egl_problem = "a newer HeadCamera took the EGL renderer"
        world = self.world
        marks = world.p.getNumBodies(physicsClientId=world.client) - 1 - len(world.obstacles)
        marks -= 0 if self._humanoid is None else 1
        try:
            mirror = _EglFieldWorld(world.field, path, dict(world.heights), visuals=marks > 0)
        except Exception as error:  # pragma: no cover - depends on the machine's EGL
            return f"the EGL renderer plugin did not load ({error})"
        self._mirror, self.renderer = mirror, "egl"
        _EGL_OWNER = weakref.ref(self)
        if self._humanoid is not None:
            self._mirror_body = _MirrorBody(mirror, self._humanoid)
        problem = self._compare(self.render(probe).rgb, reference)
        if problem is not None:
            self.close()
        return problem

    def _probe_pose(self) -> Pose2D:
        """The start of the field, facing the middle of the finish line."""
        field = self.world.field
        (x0, y0), (x1, y1) = field.finish
        start = field.start
        heading = math.atan2(0.5 * (y0 + y1) - start[1], 0.5 * (x0 + x1) - start[0])
        return Pose2D(float(start[0]), float(start[1]), heading)

    @staticmethod
    def _compare(egl: npt.NDArray[np.uint8], tiny: npt.NDArray[np.uint8]) -> str | None:
        """None when the EGL probe picture agrees with the TinyRenderer one (at most
        :data:`EGL_PROBE_TOLERANCE` of the pixels differ by more than 60 grey levels in a
        channel), else the reason. EGL draws only bodies created after the plugin was loaded
        and none of the vertex-list meshes the world builds its obstacles from, so in a
        :class:`FieldWorld` it shows an empty or incomplete scene and fails this check."""
        differs = np.abs(egl.astype(np.int16) - tiny.astype(np.int16)).max(axis=2) > 60
        fraction = float(np.count_nonzero(differs)) / differs.size
        if fraction > EGL_PROBE_TOLERANCE:
            return (
                f"EGL and TinyRenderer disagree on {100 * fraction:.0f} % of the pixels of a "
                "probe view (EGL shows no vertex-list meshes nor bodies created before the "
                "plugin was loaded)"
            )
        return None

    def close(self) -> None:
        """Close the EGL mirror world, if any (idempotent); the world itself stays open."""
        if self._mirror is not None:
            self._mirror.close()
            self._mirror = None
            self._mirror_body = None
        self.renderer = "tiny"

    def __del__(self) -> None:  # pragma: no cover - depends on garbage collection
        if getattr(self, "_mirror", None) is not None:
            self.close()

    def __enter__(self) -> HeadCamera:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()

    def camera_pose(
        self, pose: Pose2D, *, true_pitch: bool = True, head_pitch_deg: float = 0.0
    ) -> CameraPose:
        """The camera placement on a robot pose, with the true or the believed pitch (the
        head tilted down by ``head_pitch_deg`` beyond the mounting pitch)."""
        pitch = self.config.pitch_deg + real(head_pitch_deg, "head_pitch_deg")
        if true_pitch:
            pitch += self.config.pitch_error_deg
        if not -90.0 < pitch < 90.0:
            raise ValueError(
                f"the camera's pitch with the head's tilt must lie in (-90, 90), got {pitch}"
            )
        return CameraPose.from_pose(self.config, pose, pitch)

    def render(self, pose: Pose2D, head_pitch_deg: float = 0.0) -> Frame:
        """Render the world as it is posed now, seen from the camera on ``pose``.

        Parameters
        ----------
        pose : Pose2D
            The robot's *true* pose (field frame, metres and radians).
        head_pitch_deg : float
            The head's tilt below the mounting pitch, degrees (down positive).

        Returns
        -------
        Frame
        """
        if not isinstance(pose, Pose2D):
            raise TypeError(f"pose must be a Pose2D, got {type(pose).__name__}")
        true_camera = self.camera_pose(pose, true_pitch=True, head_pitch_deg=head_pitch_deg)
        believed = self.camera_pose(pose, true_pitch=False, head_pitch_deg=head_pitch_deg)
        view, projection = true_camera.matrices(self.p)
        width, height = self.config.width, self.config.height
        p = self.p
        flags = 0 if self.body_id is not None else p.ER_NO_SEGMENTATION_MASK
        renderer = p.ER_BULLET_HARDWARE_OPENGL if self.renderer == "egl" else p.ER_TINY_RENDERER
        client, body_id = self.world.client, self.body_id
        if self._mirror is not None:
            client = self._mirror.client
            if self._mirror_body is not None:
                self._mirror_body.sync()
                body_id = self._mirror_body.body_id
        start = time.perf_counter()
        _, _, rgba, _, segmentation = p.getCameraImage(
            width,
            height,
            view,
            projection,
            renderer=renderer,
            shadow=0,
            flags=flags,
            physicsClientId=client,
        )
        render_ms = 1e3 * (time.perf_counter() - start)
        rgb = np.ascontiguousarray(
            np.reshape(np.asarray(rgba, dtype=np.uint8), (height, width, 4))[:, :, :3]
        )
        if body_id is not None:
            ids = np.reshape(np.asarray(segmentation, dtype=np.int64), (height, width))
            body_mask = (ids & ((1 << 24) - 1)) == body_id
        else:
            body_mask = np.zeros((height, width), dtype=bool)
        return Frame(rgb, body_mask, pose, true_camera, believed, render_ms, self.renderer)
