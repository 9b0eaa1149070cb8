"""FIRA HuroCup obstacle-run fields: description in metres, rasteriser and renderer.

A :class:`Field` lists the obstacles of one field as polygons in field coordinates: metres,
origin at the top-left corner of the map, x to the right and y down, the same orientation as
the pixel grid. A point in metres maps to pixel coordinates as ``px = m / resolution - 0.5``,
so that pixel ``(col c, row r)``, centred at ``(x=c, y=r)``, covers the square
``[c * res, (c + 1) * res) x [r * res, (r + 1) * res)`` in metres.

The package ships one adult-size field (:func:`default_field`); other fields round-trip through
plain dictionaries (:func:`field_from_dict`, :meth:`Field.to_dict`). Their one JSON form,
:meth:`Field.to_json` (keys sorted), is what the compiled core reads (:meth:`Field.spec`, a
:class:`~hpso_cpp._core.FieldSpec`) and what files and worker tasks carry
(:func:`field_from_json`, :func:`load_field`).

The safety width of a field is in metres (:attr:`Field.safety_width_m`); a planning problem's
is in pixels (``Problem.safety_width``).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from importlib import resources
from os import PathLike
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from hpso_cpp import _checks
from hpso_cpp._checks import positive, real

if TYPE_CHECKING:
    from hpso_cpp import _core

__all__ = [
    "CLASS_IDS",
    "DEFAULT_RESOLUTION",
    "DEFAULT_SAFETY_WIDTH_M",
    "FIRA_COLOURS_BGR",
    "Field",
    "FieldObstacle",
    "default_field",
    "field_from_dict",
    "field_from_json",
    "load_field",
]

#: Safety width of the adult-size robot, metres: the width of maps that carry none.
DEFAULT_SAFETY_WIDTH_M = 0.40

#: Metres per pixel of a rasterised field unless another resolution is asked for.
DEFAULT_RESOLUTION = 0.01

#: Class-map value of each obstacle kind; 0 means no obstacle.
CLASS_IDS: Mapping[str, int] = MappingProxyType({"wall": 1, "gate": 2, "hole": 3})

#: BGR colours of the rendered top-down view: carpet and one colour per obstacle kind.
FIRA_COLOURS_BGR: Mapping[str, tuple[int, int, int]] = MappingProxyType(
    {
        "carpet": (40, 140, 40),
        "wall": (200, 80, 20),
        "gate": (30, 30, 200),
        "hole": (30, 220, 230),
    }
)

#: Fractional bits kept of each vertex coordinate when a field is rasterised.
SUBPIXEL_SHIFT = 8

_DEFAULT_FIELD_RESOURCE = ("data", "default_field.json")
_FIELD_KEYS = frozenset({"name", "width", "height", "start", "finish", "safety_width", "obstacles"})
_OBSTACLE_KEYS = frozenset({"kind", "polygon"})


# --------------------------------------------------------------------------------------------
# validation helpers


def _point(value: object, name: str) -> tuple[float, float]:
    """Return a 2-D point given as a length-2 sequence of finite numbers."""
    if isinstance(value, (str, bytes)) or not isinstance(value, (Sequence, np.ndarray)):
        raise TypeError(f"{name} must be a pair of numbers (x, y), got {type(value).__name__}")
    if len(value) != 2:
        raise ValueError(f"{name} must have exactly 2 coordinates, got {len(value)}")
    return (real(value[0], f"{name}[0]"), real(value[1], f"{name}[1]"))


def _polygon(value: object) -> npt.NDArray[np.float64]:
    """A float64 (K, 2) copy of a polygon whose coordinates are all real numbers.

    The same schema as the compiled core's field JSON reader: a bool or a string is not a
    coordinate, although numpy would convert ``True`` or ``"1.5"``.
    """
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in "iuf":
            raise TypeError(f"polygon must hold real numbers, got dtype {value.dtype}")
        poly = np.array(value, dtype=np.float64)  # always a copy
    elif isinstance(value, (str, bytes)) or not isinstance(value, Sequence):
        raise TypeError(f"polygon must be a K x 2 array of numbers, got {type(value).__name__}")
    else:
        poly = np.array([_point(v, f"polygon[{k}]") for k, v in enumerate(value)], np.float64)
        poly = poly.reshape(len(value), 2)
    if poly.ndim != 2 or poly.shape[1] != 2:
        raise ValueError(f"polygon must have shape (K, 2), got {poly.shape}")
    return poly


def _check_resolution(resolution: object) -> float:
    """Return a positive finite resolution (m/px) or raise."""
    return _checks.resolution(resolution)


# --------------------------------------------------------------------------------------------
# data types


@dataclass(frozen=True, eq=False)
class FieldObstacle:
    """One obstacle of a field.

    Attributes
    ----------
    kind : str
        ``"wall"``, ``"gate"`` or ``"hole"`` (the keys of :data:`CLASS_IDS`).
    polygon : numpy.ndarray
        ``float64`` array of shape ``(K, 2)``, ``K >= 3``, vertices ``(x, y)`` in metres in
        field coordinates. Stored as a read-only copy of the value passed in.

    Notes
    -----
    Two obstacles are equal when their kinds match and their vertex arrays are identical.
    """

    kind: str
    polygon: npt.NDArray[np.float64]

    def __post_init__(self) -> None:
        if not isinstance(self.kind, str):
            raise TypeError(f"kind must be a str, got {type(self.kind).__name__}")
        if self.kind not in CLASS_IDS:
            raise ValueError(f"kind must be one of {sorted(CLASS_IDS)}, got {self.kind!r}")
        poly = _polygon(self.polygon)
        if poly.shape[0] < 3:
            raise ValueError(f"polygon must have at least 3 vertices, got {poly.shape[0]}")
        if not np.isfinite(poly).all():
            raise ValueError("polygon coordinates must be finite")
        poly.setflags(write=False)
        object.__setattr__(self, "polygon", poly)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, FieldObstacle):
            return NotImplemented
        return self.kind == other.kind and np.array_equal(self.polygon, other.polygon)

    def __hash__(self) -> int:
        return hash((self.kind, self.polygon.shape, self.polygon.tobytes()))

    @property
    def class_id(self) -> int:
        """Class-map value of this obstacle's kind."""
        return CLASS_IDS[self.kind]

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-ready dictionary ``{"kind": ..., "polygon": [[x, y], ...]}``."""
        return {"kind": self.kind, "polygon": self.polygon.tolist()}


@dataclass(frozen=True)
class Field:
    """An obstacle-run field in metres.

    Attributes
    ----------
    name : str
        Human-readable identifier.
    width, height : float
        Map size in metres along x and y.
    start : tuple of float
        Start point ``(x, y)`` in metres.
    finish : tuple of tuple of float
        Endpoints ``((x0, y0), (x1, y1))`` of the finish line in metres.
    safety_width : float
        Safety width of the robot in metres (also :attr:`safety_width_m`).
    obstacles : tuple of FieldObstacle
        Obstacles in drawing order; where two overlap, the later one owns the class map.

    Raises
    ------
    ValueError, TypeError
        On construction, if a number is not finite, a size is not positive, or a point or
        polygon vertex lies outside ``[0, width] x [0, height]``.
    """

    name: str
    width: float
    height: float
    start: tuple[float, float]
    finish: tuple[tuple[float, float], tuple[float, float]]
    safety_width: float
    obstacles: tuple[FieldObstacle, ...]

    def __post_init__(self) -> None:
        if not isinstance(self.name, str):
            raise TypeError(f"name must be a str, got {type(self.name).__name__}")
        width = positive(self.width, "width")
        height = positive(self.height, "height")
        start = _point(self.start, "start")
        if isinstance(self.finish, (str, bytes)) or not isinstance(
            self.finish, (Sequence, np.ndarray)
        ):
            raise TypeError("finish must be a pair of points ((x0, y0), (x1, y1))")
        if len(self.finish) != 2:
            raise ValueError(f"finish must have exactly 2 endpoints, got {len(self.finish)}")
        finish = (_point(self.finish[0], "finish[0]"), _point(self.finish[1], "finish[1]"))
        if finish[0] == finish[1]:
            raise ValueError("finish endpoints must differ")
        safety_width = positive(self.safety_width, "safety_width")
        if isinstance(self.obstacles, (str, bytes)) or not isinstance(
            self.obstacles, (Sequence, np.ndarray)
        ):
            raise TypeError("obstacles must be a sequence of FieldObstacle")
        obstacles = tuple(self.obstacles)
        for i, obstacle in enumerate(obstacles):
            if not isinstance(obstacle, FieldObstacle):
                raise TypeError(
                    f"obstacles[{i}] must be a FieldObstacle, got {type(obstacle).__name__}"
                )

        def inside(x: float, y: float) -> bool:
            return 0.0 <= x <= width and 0.0 <= y <= height

        for label, pt in (("start", start), ("finish[0]", finish[0]), ("finish[1]", finish[1])):
            if not inside(*pt):
                raise ValueError(f"{label} {pt} lies outside the {width} x {height} m map")
        for i, obstacle in enumerate(obstacles):
            xs, ys = obstacle.polygon[:, 0], obstacle.polygon[:, 1]
            if xs.min() < 0.0 or ys.min() < 0.0 or xs.max() > width or ys.max() > height:
                raise ValueError(
                    f"obstacles[{i}] ({obstacle.kind}) has vertices outside the "
                    f"{width} x {height} m map"
                )

        object.__setattr__(self, "width", width)
        object.__setattr__(self, "height", height)
        object.__setattr__(self, "start", start)
        object.__setattr__(self, "finish", finish)
        object.__setattr__(self, "safety_width", safety_width)
        object.__setattr__(self, "obstacles", obstacles)

    @property
    def safety_width_m(self) -> float:
        """Safety width of the robot in metres (a problem's ``safety_width`` is pixels)."""
        return self.safety_width

    # ----------------------------------------------------------------------------------------
    # geometry

    def shape(self, resolution: float) -> tuple[int, int]:
        """Return the raster size ``(H, W)`` at ``resolution`` m/px.

        ``H = round(height / resolution)`` and ``W = round(width / resolution)``, halves
        rounded up (as ``std::lround`` does for positive values).

        Raises
        ------
        ValueError
            If ``resolution`` is not positive and finite, or so coarse that the raster
            would be empty.
        """
        res = _check_resolution(resolution)
        rows = math.floor(self.height / res + 0.5)
        cols = math.floor(self.width / res + 0.5)
        if rows < 1 or cols < 1:
            raise ValueError(f"resolution {res} m/px is too coarse for the map")
        return (rows, cols)

    def to_pixels(self, points_m: npt.ArrayLike, resolution: float) -> npt.NDArray[np.float64]:
        """Convert points from metres to pixel coordinates, ``px = m / resolution - 0.5``.

        Parameters
        ----------
        points_m : array_like
            Shape ``(2,)`` or ``(..., 2)``, coordinates ``(x, y)`` in metres.
        resolution : float
            Metres per pixel.

        Returns
        -------
        numpy.ndarray
            New ``float64`` array of the same shape, ``(x, y)`` in pixel units.
        """
        res = _check_resolution(resolution)
        try:
            pts = np.asarray(points_m, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"points_m must be an array of numbers: {exc}") from exc
        if pts.ndim == 0 or pts.shape[-1] != 2:
            raise ValueError(f"points_m must have shape (..., 2), got {pts.shape}")
        if not np.isfinite(pts).all():
            raise ValueError("points_m must be finite")
        result: npt.NDArray[np.float64] = pts / res - 0.5
        return result

    def start_px(self, resolution: float) -> npt.NDArray[np.float64]:
        """Start point in pixel coordinates, shape ``(2,)``."""
        return self.to_pixels(self.start, resolution)

    def finish_px(self, resolution: float) -> npt.NDArray[np.float64]:
        """Finish-line endpoints in pixel coordinates, shape ``(2, 2)`` (one row per end)."""
        return self.to_pixels(self.finish, resolution)

    # ----------------------------------------------------------------------------------------
    # raster output

    def rasterise(
        self, resolution: float = 0.01
    ) -> tuple[npt.NDArray[np.uint8], npt.NDArray[np.uint8]]:
        """Draw the obstacles into an occupancy bitmap and a class map.

        The compiled core draws them (the same rasteriser serves the C++ side, so both see
        identical maps whatever OpenCV the Python side has): each vertex is rounded to
        :data:`SUBPIXEL_SHIFT` fractional bits, a pixel is set when its centre lies inside
        the polygon or the 8-connected outline passes through it, so thin obstacles never
        vanish and obstacles grow by up to half a pixel at their edges; later obstacles
        overwrite earlier ones in the class map. This is the fill rule of OpenCV >= 4.11's
        ``fillPoly`` with ``LINE_8``.

        Parameters
        ----------
        resolution : float, default 0.01
            Metres per pixel.

        Returns
        -------
        bitmap : numpy.ndarray
            ``uint8`` of shape :meth:`shape`, 1 on obstacles and 0 elsewhere.
        class_map : numpy.ndarray
            ``uint8`` of the same shape: 0 none, then :data:`CLASS_IDS` (1 wall, 2 gate,
            3 hole).
        """
        from hpso_cpp import _core

        res = _check_resolution(resolution)
        spec = self.spec()
        class_map = np.asarray(_core.rasterise_field_classes(spec, res), dtype=np.uint8)
        bitmap = (class_map != 0).astype(np.uint8)
        return bitmap, class_map

    def render_bgr(
        self,
        resolution: float = 0.01,
        *,
        noise_sigma: float = 0.0,
        seed: int | None = None,
        illumination: float = 0.0,
    ) -> npt.NDArray[np.uint8]:
        """Render a top-down colour image of the field.

        Parameters
        ----------
        resolution : float, default 0.01
            Metres per pixel.
        noise_sigma : float, default 0.0
            Standard deviation, in grey levels, of additive Gaussian noise drawn
            independently per pixel and channel; the result is rounded and clipped to
            ``0 .. 255``. 0 renders the exact colours of :data:`FIRA_COLOURS_BGR`.
        seed : int or None, default None
            Seed of ``numpy.random.default_rng`` for the noise. With ``None`` the noise comes
            from fresh OS entropy and differs on every call; tests and reproducible
            experiments should pass a seed.
        illumination : float, default 0.0
            Strength of a linear illumination gradient, in ``[0, 1)``: every channel is
            scaled by a factor that runs from ``1 - illumination`` at one side of the image
            to ``1 + illumination`` at the opposite side, along a direction drawn from the
            same seeded generator (after the noise, so the noise of a seed does not depend
            on this option). Applied before the noise. 0 leaves the brightness unchanged;
            0.1 - 0.2 is a mild gradient.

        Returns
        -------
        numpy.ndarray
            ``uint8`` array of shape ``(H, W, 3)`` in BGR channel order.
        """
        sigma = real(noise_sigma, "noise_sigma")
        if sigma < 0.0:
            raise ValueError(f"noise_sigma must be non-negative, got {sigma!r}")
        gradient = real(illumination, "illumination")
        if not 0.0 <= gradient < 1.0:
            raise ValueError(f"illumination must be in [0, 1), got {gradient!r}")
        checked_seed = _checks.seed(seed)
        _, class_map = self.rasterise(resolution)
        palette = np.zeros((256, 3), dtype=np.uint8)
        palette[0] = FIRA_COLOURS_BGR["carpet"]
        for kind, class_id in CLASS_IDS.items():
            palette[class_id] = FIRA_COLOURS_BGR[kind]
        image: npt.NDArray[np.uint8] = palette[class_map]
        if sigma > 0.0 or gradient > 0.0:
            rng = np.random.default_rng(checked_seed)
            noise = rng.normal(0.0, sigma, size=image.shape) if sigma > 0.0 else None
            shaded = image.astype(np.float64)
            if gradient > 0.0:
                angle = float(rng.uniform(0.0, 2.0 * math.pi))
                rows, cols = class_map.shape
                ys, xs = np.mgrid[0:rows, 0:cols].astype(np.float64)
                along = (xs - (cols - 1) / 2.0) * math.cos(angle)
                along += (ys - (rows - 1) / 2.0) * math.sin(angle)
                extent = float(np.abs(along).max())
                if extent > 0.0:
                    shaded *= (1.0 + gradient * along / extent)[:, :, None]
            if noise is not None:
                shaded += noise
            image = np.clip(np.rint(shaded), 0.0, 255.0).astype(np.uint8)
        return np.ascontiguousarray(image)

    # ----------------------------------------------------------------------------------------
    # serialisation

    def to_dict(self) -> dict[str, Any]:
        """Return a JSON-ready dictionary that :func:`field_from_dict` reads back."""
        return {
            "name": self.name,
            "width": self.width,
            "height": self.height,
            "start": list(self.start),
            "finish": [list(self.finish[0]), list(self.finish[1])],
            "safety_width": self.safety_width,
            "obstacles": [obstacle.to_dict() for obstacle in self.obstacles],
        }

    def to_json(self, indent: int | None = None) -> str:
        """The field's JSON form (:meth:`to_dict`, keys sorted), which
        :func:`field_from_json` and the compiled core read."""
        return json.dumps(self.to_dict(), indent=indent, sort_keys=True)

    def spec(self) -> _core.FieldSpec:
        """The field as the compiled core holds it (``_core.parse_field_spec`` of
        :meth:`to_json`), for ``_core.field_problem`` and ``_core.field_shortest_path``."""
        from hpso_cpp import _core

        return _core.parse_field_spec(self.to_json())


# --------------------------------------------------------------------------------------------
# construction


def field_from_dict(d: Mapping[str, Any]) -> Field:
    """Build and validate a :class:`Field` from a dictionary such as parsed JSON.

    Parameters
    ----------
    d : Mapping
        Keys ``name`` (str), ``width``, ``height``, ``safety_width`` (metres), ``start``
        (``[x, y]``), ``finish`` (``[[x0, y0], [x1, y1]]``) and ``obstacles`` (a list of
        ``{"kind": "wall" | "gate" | "hole", "polygon": [[x, y], ...]}``). No other keys
        are accepted.

    Returns
    -------
    Field

    Raises
    ------
    ValueError
        If a key is missing or unknown, a kind is unknown, a polygon has fewer than 3
        vertices or the wrong shape, a number is not finite, or a point or obstacle lies
        outside the map.
    TypeError
        If ``d`` or one of its values has the wrong type.
    """
    if not isinstance(d, Mapping):
        raise TypeError(f"d must be a mapping, got {type(d).__name__}")
    missing = sorted(_FIELD_KEYS - set(d))
    if missing:
        raise ValueError(f"field description lacks the key(s) {missing}")
    unknown = sorted(str(k) for k in set(d) - _FIELD_KEYS)
    if unknown:
        raise ValueError(f"field description has unknown key(s) {unknown}")
    raw_obstacles = d["obstacles"]
    if isinstance(raw_obstacles, (str, bytes, Mapping)) or not isinstance(raw_obstacles, Sequence):
        raise TypeError("obstacles must be a list of {'kind': ..., 'polygon': ...} mappings")
    obstacles = []
    for i, item in enumerate(raw_obstacles):
        if not isinstance(item, Mapping):
            raise TypeError(f"obstacles[{i}] must be a mapping, got {type(item).__name__}")
        if set(item) != _OBSTACLE_KEYS:
            raise ValueError(
                f"obstacles[{i}] must have exactly the keys {sorted(_OBSTACLE_KEYS)}, "
                f"got {sorted(str(k) for k in item)}"
            )
        try:
            obstacles.append(FieldObstacle(kind=item["kind"], polygon=item["polygon"]))
        except (TypeError, ValueError) as exc:
            raise type(exc)(f"obstacles[{i}]: {exc}") from exc
    finish = d["finish"]
    if isinstance(finish, (str, bytes)) or not isinstance(finish, Sequence) or len(finish) != 2:
        raise ValueError("finish must be a pair of points [[x0, y0], [x1, y1]]")
    return Field(
        name=d["name"],
        width=d["width"],
        height=d["height"],
        start=_point(d["start"], "start"),
        finish=(_point(finish[0], "finish[0]"), _point(finish[1], "finish[1]")),
        safety_width=d["safety_width"],
        obstacles=tuple(obstacles),
    )


def default_field() -> Field:
    """Load the adult-size field shipped with the package.

    The field is 3.50 m wide and 4.50 m high. The finish line spans the full width at
    ``y = 0.40`` m with the end zone above it; the start point ``(1.75, 4.40)`` lies 4.00 m
    from the finish line. Six blue walls (one V-shaped), one red gate and one yellow hole
    block every straight line from the start to the finish line, while a winding corridor at
    least 0.60 m wide (left of the V, through the gap at the left side line, then right of
    the hole row) leads from the start to the finish line.

    Returns
    -------
    Field
    """
    package = __name__.rpartition(".")[0] or "hpso_cpp"
    resource = resources.files(package)
    for part in _DEFAULT_FIELD_RESOURCE:
        resource = resource.joinpath(part)
    data = json.loads(resource.read_text(encoding="utf-8"))
    return field_from_dict(data)


def field_from_json(text: str, source: str = "field JSON") -> Field:
    """The field of a JSON text (:meth:`Field.to_json`); ValueError naming ``source`` and the
    offending key when the text is not JSON or not a field description.

    The verdict is the compiled core's (``_core.parse_field_spec``), so that a text the
    package accepts here is one the core accepts too; :func:`field_from_dict` applies the
    same schema to the parsed object.
    """
    from hpso_cpp import _core

    if not isinstance(text, str):
        raise TypeError(f"{source} must be a str, got {type(text).__name__}")
    try:
        _core.parse_field_spec(text)
    except ValueError as error:
        raise ValueError(f"{source}: {error}") from error
    return field_from_dict(json.loads(text))


def load_field(path: str | PathLike[str]) -> Field:
    """The field of a JSON file (``hpso field --save-field``); FileNotFoundError when there
    is no such file, ValueError when it holds no field description."""
    checked = _checks.existing_file(path, "field file")
    return field_from_json(checked.read_text(), str(checked))
