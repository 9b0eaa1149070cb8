"""A headless PyBullet world built from a FIRA obstacle-run field.

:class:`FieldWorld` turns a :class:`hpso_cpp.fields.Field` (metres) into PyBullet bodies in a
``DIRECT`` (headless) physics client of its own: the walls and the gate become solid prisms of
their real height (about 30 cm, :data:`OBSTACLE_HEIGHTS`), the hole a flat patch a few
millimetres high (so that a foot resting on it is in contact), the field a green carpet with
yellow side lines, a white finish line, a lighter end zone and a white start mark. Only the
obstacles collide; the carpet, the lines and the marks are visual only, and PyBullet's
blue-checker ground plane is recoloured a neutral grey and excluded from every query.

Frames. The field frame has x to the right and y *down* (origin at the top-left corner of the
map), which seen from above is a mirror image of a right-handed frame with z up. The world
therefore uses ``X = x``, ``Y = -y``, ``Z`` up (:func:`field_to_world`); a heading ``theta``
in the field (facing ``(cos theta, sin theta)``) is the yaw ``-theta`` in the world. Seen
from above with world ``+Y`` pointing up the picture, the world looks exactly like the field's
top-down image.

The world is static: nothing in this package calls ``stepSimulation``. The walking validator
built on it is kinematic (see :mod:`hpso_cpp.walking.trial`).
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from types import MappingProxyType, TracebackType
from typing import Any

import numpy as np
import numpy.typing as npt

from hpso_cpp.fields import FIRA_COLOURS_BGR, Field

__all__ = [
    "OBSTACLE_HEIGHTS",
    "FieldWorld",
    "ObstacleBody",
    "convex_pieces",
    "field_to_world",
    "import_pybullet",
]

#: Height (metres) of the prism built for each obstacle kind: walls and gate about 30 cm as
#: in the rules, the hole a thin patch (1 cm) that a foot on it touches.
OBSTACLE_HEIGHTS: Mapping[str, float] = MappingProxyType({"wall": 0.30, "gate": 0.30, "hole": 0.01})

_LINE_WIDTH = 0.05  # m, side and finish lines (FIRA: about 5 cm)
_MARK_HEIGHT = 0.001  # m, visual-only carpet and lines lie this thin on the floor


@contextlib.contextmanager
def quiet_native_output() -> Iterator[None]:
    """Silences what native code prints on the process's stdout and stderr while the block
    runs (PyBullet's build banner and its URDF importer's warnings about the humanoid's
    joints, about 40 lines per body). Python's own streams are flushed first; where the
    descriptors cannot be duplicated, nothing is silenced."""
    try:
        sys.stdout.flush()
        sys.stderr.flush()
        saved = (os.dup(1), os.dup(2))
    except (OSError, ValueError):  # closed or unusual streams: keep the output
        yield
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, 1)
        os.dup2(devnull, 2)
        yield
    finally:
        os.dup2(saved[0], 1)
        os.dup2(saved[1], 2)
        for fd in (*saved, devnull):
            os.close(fd)


def import_pybullet() -> Any:
    """Import :mod:`pybullet`, or raise an ImportError that says how to install it."""
    try:
        with quiet_native_output():
            import pybullet
    except ImportError as error:  # pragma: no cover - depends on the environment
        raise ImportError(
            "the walking validator needs PyBullet: pip install 'hpso_cpp[sim]' "
            "(or pip install pybullet)"
        ) from error
    return pybullet


def _rgba(kind: str, alpha: float = 1.0) -> list[float]:
    b, g, r = FIRA_COLOURS_BGR[kind]
    return [r / 255.0, g / 255.0, b / 255.0, alpha]


def field_to_world(points: npt.ArrayLike) -> npt.NDArray[np.float64]:
    """Map field points ``(x, y)`` (metres, y down) to world ``(X, Y)`` with ``Y = -y``.

    Parameters
    ----------
    points : array_like
        Shape ``(2,)`` or ``(..., 2)``.

    Returns
    -------
    numpy.ndarray
        New ``float64`` array of the same shape.
    """
    pts = np.array(points, dtype=np.float64)
    if pts.ndim == 0 or pts.shape[-1] != 2:
        raise ValueError(f"points must have shape (..., 2), got {pts.shape}")
    pts[..., 1] *= -1.0
    return pts


# --------------------------------------------------------------------------------------------
# polygon decomposition


def _signed_area(poly: npt.NDArray[np.float64]) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))


def _is_convex(poly: npt.NDArray[np.float64]) -> bool:
    edges = np.roll(poly, -1, axis=0) - poly
    cross = edges[:, 0] * np.roll(edges[:, 1], -1) - edges[:, 1] * np.roll(edges[:, 0], -1)
    scale = float(np.max(np.abs(cross))) if cross.size else 0.0
    tol = 1e-12 * max(scale, 1.0)
    return bool(np.all(cross >= -tol) or np.all(cross <= tol))


def _point_in_triangle(p: npt.NDArray[np.float64], a: Any, b: Any, c: Any) -> bool:
    def cross(o: Any, u: Any, v: Any) -> float:
        return float((u[0] - o[0]) * (v[1] - o[1]) - (u[1] - o[1]) * (v[0] - o[0]))

    d1, d2, d3 = cross(a, b, p), cross(b, c, p), cross(c, a, p)
    return d1 >= 0.0 and d2 >= 0.0 and d3 >= 0.0


def convex_pieces(polygon: npt.ArrayLike) -> list[npt.NDArray[np.float64]]:
    """Split a simple polygon into convex pieces that cover it.

    A convex polygon is returned whole; any other simple polygon is cut into triangles by ear
    clipping (the V-shaped walls become four triangles).

    Parameters
    ----------
    polygon : array_like
        ``(K, 2)`` vertices, ``K >= 3``, in either orientation, without self-intersections.

    Returns
    -------
    list of numpy.ndarray
        Counter-clockwise ``(k, 2)`` arrays (in the polygon's own axes).

    Raises
    ------
    ValueError
        If the polygon has the wrong shape, non-finite or degenerate (zero-area) vertices,
        or cannot be triangulated (it intersects itself).
    """
    poly = np.array(polygon, dtype=np.float64)
    if poly.ndim != 2 or poly.shape[1] != 2 or poly.shape[0] < 3:
        raise ValueError(f"polygon must have shape (K, 2) with K >= 3, got {poly.shape}")
    if not np.isfinite(poly).all():
        raise ValueError("polygon vertices must be finite")
    area = _signed_area(poly)
    if abs(area) < 1e-12:
        raise ValueError("polygon has zero area")
    if area < 0.0:
        poly = poly[::-1].copy()
    if _is_convex(poly):
        return [poly]
    remaining = list(range(len(poly)))
    triangles: list[npt.NDArray[np.float64]] = []
    guard = 0
    while len(remaining) > 3:
        guard += 1
        if guard > 10 * len(poly) ** 2:
            raise ValueError("polygon could not be triangulated (does it intersect itself?)")
        n = len(remaining)
        for i in range(n):
            ia, ib, ic = remaining[(i - 1) % n], remaining[i], remaining[(i + 1) % n]
            a, b, c = poly[ia], poly[ib], poly[ic]
            turn = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
            if turn <= 0.0:
                continue  # reflex or flat vertex: not an ear
            others = [poly[j] for j in remaining if j not in (ia, ib, ic)]
            if any(_point_in_triangle(p, a, b, c) for p in others):
                continue
            triangles.append(np.array([a, b, c]))
            del remaining[i]
            break
        else:
            raise ValueError("polygon could not be triangulated (does it intersect itself?)")
    triangles.append(poly[remaining].copy())
    return triangles


# --------------------------------------------------------------------------------------------
# the world


@dataclass(frozen=True)
class ObstacleBody:
    """One PyBullet body built for (a convex piece of) a field obstacle.

    Attributes
    ----------
    body_id : int
        PyBullet body unique id in the world's client.
    obstacle_index : int
        Index of the obstacle in ``field.obstacles``.
    kind : str
        ``"wall"``, ``"gate"`` or ``"hole"``.
    height : float
        Height of the prism, metres.
    """

    body_id: int
    obstacle_index: int
    kind: str
    height: float

    @property
    def label(self) -> str:
        """A name such as ``"wall 3"`` (the obstacle's index in the field)."""
        return f"{self.kind} {self.obstacle_index}"


class FieldWorld:
    """A headless PyBullet client holding the bodies of one field.

    Use it as a context manager (or call :meth:`close`): the client is disconnected on exit.
    Every PyBullet call passes this world's ``client`` id, so several worlds can live in one
    process.

    Parameters
    ----------
    field : Field
        The field (metres). It is not modified.
    obstacle_heights : Mapping, optional
        Override of :data:`OBSTACLE_HEIGHTS` per kind (metres, positive).
    visuals : bool, default True
        Also build the visual-only carpet, lines and marks (only pictures need them).

    Attributes
    ----------
    field : Field
    client : int
        PyBullet physics client id.
    obstacles : tuple of ObstacleBody
        One entry per convex piece of every obstacle.
    plane_id : int
        The recoloured ground plane (never queried for contacts).

    Raises
    ------
    TypeError
        If ``field`` is not a :class:`Field`.
    ValueError
        If a height is not positive or an obstacle polygon is degenerate.
    ImportError
        If PyBullet is not installed.
    """

    def __init__(
        self,
        field: Field,
        *,
        obstacle_heights: Mapping[str, float] | None = None,
        visuals: bool = True,
    ) -> None:
        if not isinstance(field, Field):
            raise TypeError(f"field must be a Field, got {type(field).__name__}")
        heights = dict(OBSTACLE_HEIGHTS)
        if obstacle_heights is not None:
            for kind, value in obstacle_heights.items():
                if kind not in heights:
                    raise ValueError(f"unknown obstacle kind {kind!r}")
                number = float(value)
                if not (math.isfinite(number) and number > 0.0):
                    raise ValueError(f"obstacle height of {kind!r} must be positive, got {value}")
                heights[kind] = number
        pieces = [
            (index, obstacle.kind, convex_pieces(obstacle.polygon))
            for index, obstacle in enumerate(field.obstacles)
        ]
        self.p = import_pybullet()
        self.field = field
        self.heights: Mapping[str, float] = MappingProxyType(heights)
        self.client: int = int(self.p.connect(self.p.DIRECT))
        self._closed = False
        try:
            self.plane_id = self._build_plane()
            bodies: list[ObstacleBody] = []
            for index, kind, convex in pieces:
                for piece in convex:
                    body = self._prism(piece, heights[kind], _rgba(kind))
                    bodies.append(ObstacleBody(body, index, kind, heights[kind]))
            self.obstacles: tuple[ObstacleBody, ...] = tuple(bodies)
            self._by_body = {body.body_id: body for body in bodies}
            if visuals:
                self._build_marks()
        except BaseException:
            self.close()
            raise

    # ----------------------------------------------------------------------------------------
    # lifetime

    def close(self) -> None:
        """Disconnect the PyBullet client (idempotent)."""
        if not self._closed:
            self._closed = True
            try:
                self.p.disconnect(physicsClientId=self.client)
            except Exception:  # pragma: no cover - already gone
                pass

    def __enter__(self) -> FieldWorld:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        traceback: TracebackType | None,
    ) -> None:
        self.close()

    def __del__(self) -> None:  # pragma: no cover - depends on garbage collection
        if not getattr(self, "_closed", True):
            self.close()

    # ----------------------------------------------------------------------------------------
    # queries

    def obstacle_of(self, body_id: int) -> ObstacleBody | None:
        """The obstacle entry of a body id, or None for any other body."""
        return self._by_body.get(int(body_id))

    @property
    def obstacle_ids(self) -> tuple[int, ...]:
        """Body ids of every obstacle piece."""
        return tuple(body.body_id for body in self.obstacles)

    # ----------------------------------------------------------------------------------------
    # construction

    def _build_plane(self) -> int:
        import pybullet_data

        p = self.p
        plane = int(
            p.loadURDF(
                str(pybullet_data.getDataPath()) + "/plane.urdf",
                [0.0, 0.0, 0.0],
                useFixedBase=True,
                physicsClientId=self.client,
            )
        )
        # Recolour the blue checker: a plain grey floor around the (green) field.
        p.changeVisualShape(
            plane, -1, rgbaColor=[0.55, 0.55, 0.55, 1.0], textureUniqueId=-1,
            physicsClientId=self.client,
        )  # fmt: skip
        return plane

    def _prism(self, polygon: npt.NDArray[np.float64], height: float, rgba: list[float]) -> int:
        """A static convex prism over a counter-clockwise field polygon."""
        p = self.p
        world = field_to_world(polygon)
        centre = world.mean(axis=0)
        local = world - centre
        vertices = [[float(x), float(y), z] for z in (0.0, height) for x, y in local]
        collision = p.createCollisionShape(
            p.GEOM_MESH, vertices=vertices, physicsClientId=self.client
        )
        # The visual is a triangle mesh of the same prism (PyBullet draws no convex hulls).
        k = len(local)
        indices: list[int] = []
        for i in range(1, k - 1):  # bottom and top fans (mirroring flips the winding: both)
            indices += [0, i, i + 1, 0, i + 1, i, k, k + i, k + i + 1, k, k + i + 1, k + i]
        for i in range(k):
            j = (i + 1) % k
            indices += [i, j, k + j, i, k + j, k + i, i, k + j, j, i, k + i, k + j]
        visual = p.createVisualShape(
            p.GEOM_MESH,
            vertices=vertices,
            indices=indices,
            rgbaColor=rgba,
            physicsClientId=self.client,
        )
        return int(
            p.createMultiBody(
                baseMass=0.0,
                baseCollisionShapeIndex=collision,
                baseVisualShapeIndex=visual,
                basePosition=[float(centre[0]), float(centre[1]), 0.0],
                physicsClientId=self.client,
            )
        )

    def _visual_box(
        self, centre_field: npt.ArrayLike, half_x: float, half_y: float, rgba: list[float],
        z: float = 0.0, yaw: float = 0.0,
    ) -> int:  # fmt: skip
        p = self.p
        visual = p.createVisualShape(
            p.GEOM_BOX,
            halfExtents=[half_x, half_y, _MARK_HEIGHT / 2.0],
            rgbaColor=rgba,
            physicsClientId=self.client,
        )
        world = field_to_world(centre_field)
        return int(
            p.createMultiBody(
                baseMass=0.0,
                baseCollisionShapeIndex=-1,
                baseVisualShapeIndex=visual,
                basePosition=[float(world[0]), float(world[1]), z + _MARK_HEIGHT / 2.0],
                baseOrientation=p.getQuaternionFromEuler([0.0, 0.0, yaw]),
                physicsClientId=self.client,
            )
        )

    def _build_marks(self) -> None:
        """Carpet, end zone, side lines, finish line and start mark (visual only)."""
        field = self.field
        width, height = field.width, field.height
        self._visual_box((width / 2, height / 2), width / 2, height / 2, _rgba("carpet"))
        (x0, y0), (x1, y1) = field.finish
        start = np.array(field.start)
        a, b = np.array([x0, y0]), np.array([x1, y1])
        # The end zone: the part of the map beyond the finish line, drawn as a lighter band
        # when the line is horizontal (as in every FIRA field); otherwise the line suffices.
        if abs(y1 - y0) < 1e-9:
            beyond_top = start[1] > y0
            top, bottom = (0.0, y0) if beyond_top else (y0, height)
            if bottom - top > 0.0:
                lighter = [0.35, 0.70, 0.35, 1.0]
                self._visual_box(
                    (width / 2, (top + bottom) / 2), width / 2, (bottom - top) / 2, lighter,
                    z=_MARK_HEIGHT,
                )  # fmt: skip
        lines = _rgba("hole")  # FIRA boundary lines are yellow
        for x in (0.0, width):
            self._visual_box(
                (x, height / 2), _LINE_WIDTH / 2, height / 2, lines, z=2 * _MARK_HEIGHT
            )
        length = float(np.hypot(*(b - a)))
        angle = math.atan2(float(b[1] - a[1]), float(b[0] - a[0]))
        mid = (a + b) / 2
        white = [0.95, 0.95, 0.95, 1.0]
        self._visual_box(mid, length / 2, _LINE_WIDTH / 2, white, z=2 * _MARK_HEIGHT, yaw=-angle)
        self._visual_box(start, 0.04, 0.04, white, z=2 * _MARK_HEIGHT)


def physical_standing_time(field: Field, height: float, limit: float = 5.0) -> float:
    """Seconds until the body, simulated with gravity and no controller, has its pelvis below
    half its standing height (``limit`` if it never does), standing near the start of
    ``field`` (what makes the walking validator kinematic, ``tools/bench_walking.py``)."""
    from hpso_cpp.walking.humanoid import Humanoid

    with FieldWorld(field, visuals=False) as world:
        p = world.p
        body = Humanoid(world.client, height)  # collides with the floor here
        body.pose([field.start[0], field.start[1] - 0.2], -np.pi / 2, 0.0, 0.0)
        start = p.getBasePositionAndOrientation(body.body_id, physicsClientId=world.client)[0][2]
        for joint in body.joint_indices:  # switch the default velocity motors off
            info = p.getJointInfo(body.body_id, joint, physicsClientId=world.client)
            if info[2] == p.JOINT_SPHERICAL:
                p.setJointMotorControlMultiDof(
                    body.body_id, joint, p.POSITION_CONTROL, targetPosition=[0, 0, 0, 1],
                    force=[0, 0, 0], physicsClientId=world.client,
                )  # fmt: skip
            else:
                p.setJointMotorControl2(
                    body.body_id, joint, p.VELOCITY_CONTROL, force=0,
                    physicsClientId=world.client,
                )  # fmt: skip
        p.setGravity(0, 0, -9.81, physicsClientId=world.client)
        dt = 1.0 / 240.0
        p.setTimeStep(dt, physicsClientId=world.client)
        steps = int(limit / dt)
        for step in range(steps):
            p.stepSimulation(physicsClientId=world.client)
            z = p.getBasePositionAndOrientation(body.body_id, physicsClientId=world.client)[0][2]
            if z < 0.5 * start:
                return (step + 1) * dt
        return limit
