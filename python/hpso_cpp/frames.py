"""The world frame of a map: the one conversion between pixels and metres.

The planner works in pixels: pixel ``(col c, row r)`` of a bitmap is centred at
``(x=c, y=r)``, x to the right and y down, row 0 the top row of the image. Everything a user
gives or reads (command-line points, JSON, figures) is in metres in the map's world frame,
the ROS ``map_server`` convention: ``origin = (x0, y0, yaw)`` is the pose of the lower-left
corner of the lower-left cell, x to the right and y up (before the rotation by yaw). So, with
resolution ``s`` metres per pixel and ``H`` rows, a pixel point ``(c, r)`` lies at

    u = (c + 0.5) * s,  v = (H - r - 0.5) * s        (the map's own axes, metres)
    x = x0 + u cos(yaw) - v sin(yaw),  y = y0 + u sin(yaw) + v cos(yaw)

and a cell's centre is the point of its integer pixel coordinates. The inverse is
:meth:`MapFrame.to_pixels`. Maps without an origin of their own (images, ``.npy`` bitmaps,
FIRA fields) take ``(0, 0, 0)``: the lower-left corner of the map is the world's origin.

A FIRA field description (:mod:`hpso_cpp.fields`) keeps its own coordinates, metres from the
top-left corner with y down; the world frame of its raster is that with y turned up:
``x = x_field``, ``y = H * s - y_field`` (:meth:`MapFrame.field_to_world`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from hpso_cpp import _checks

if TYPE_CHECKING:
    from hpso_cpp import _core
    from hpso_cpp.fields import Field

__all__ = ["MapFrame"]


def _points(values: npt.ArrayLike, name: str) -> npt.NDArray[np.float64]:
    """``values`` as a finite float64 array of shape ``(2,)`` or ``(..., 2)``, or raise."""
    try:
        points = np.array(values, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise TypeError(f"{name} must be an array of numbers of shape (..., 2)") from error
    if points.ndim == 0 or points.shape[-1] != 2:
        raise ValueError(f"{name} must have shape (..., 2), got {points.shape}")
    if not np.isfinite(points).all():
        raise ValueError(f"{name} must be finite")
    return points


@dataclass(frozen=True)
class MapFrame:
    """Where a bitmap of ``height`` x ``width`` pixels lies in its world frame.

    Attributes
    ----------
    resolution : float
        Metres per pixel.
    height, width : int
        Rows and columns of the bitmap.
    origin : tuple of float
        ``(x, y, yaw)``: the pose of the lower-left corner of the lower-left cell in the
        world frame (metres, radians), as in a ROS map YAML.
    frame_id : str
        The name of the world frame (``header.frame_id`` of ROS messages), ``"map"``.
    """

    resolution: float
    height: int
    width: int
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    frame_id: str = "map"

    def __post_init__(self) -> None:
        _checks.resolution(self.resolution)
        for name in ("height", "width"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
                raise ValueError(f"{name} must be a whole number of pixels >= 1, got {value!r}")
        if len(self.origin) != 3 or not all(math.isfinite(float(v)) for v in self.origin):
            raise ValueError(f"origin must be three finite numbers (x, y, yaw), got {self.origin}")
        object.__setattr__(self, "origin", tuple(float(v) for v in self.origin))

    @classmethod
    def of_map(cls, obstacle_map: _core.ObstacleMap) -> MapFrame:
        """The frame of an :class:`~hpso_cpp._core.ObstacleMap`, at the origin it carries."""
        origin = tuple(float(v) for v in obstacle_map.origin)
        return cls(
            obstacle_map.resolution, obstacle_map.height, obstacle_map.width,
            (origin[0], origin[1], origin[2]),
        )  # fmt: skip

    @classmethod
    def of_field(cls, field: Field, resolution: float) -> MapFrame:
        """The frame of ``field``'s raster at ``resolution`` (origin ``(0, 0, 0)``)."""
        height, width = field.shape(resolution)
        return cls(resolution, height, width)

    def _rotation(self) -> tuple[float, float]:
        yaw = self.origin[2]
        return math.cos(yaw), math.sin(yaw)

    def to_world(self, pixels: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Pixel points ``(..., 2)`` (``(col, row)``, cell centres at integers) in metres."""
        points = _points(pixels, "pixels")
        s = self.resolution
        u = (points[..., 0] + 0.5) * s
        v = (self.height - points[..., 1] - 0.5) * s
        c, n = self._rotation()
        world = np.empty_like(points)
        world[..., 0] = self.origin[0] + c * u - n * v
        world[..., 1] = self.origin[1] + n * u + c * v
        return world

    def to_pixels(self, points_m: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """World points ``(..., 2)`` in metres as pixel points ``(col, row)``; the inverse of
        :meth:`to_world`. Points off the map are converted all the same."""
        points = _points(points_m, "points_m")
        dx = points[..., 0] - self.origin[0]
        dy = points[..., 1] - self.origin[1]
        c, n = self._rotation()
        u = c * dx + n * dy
        v = -n * dx + c * dy
        pixels = np.empty_like(points)
        pixels[..., 0] = u / self.resolution - 0.5
        pixels[..., 1] = self.height - 0.5 - v / self.resolution
        return pixels

    def field_to_world(self, points_field_m: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Points in a field description's coordinates (metres, y down from the top-left
        corner) in this frame: through the pixels, ``px = m / resolution - 0.5``."""
        pixels = _points(points_field_m, "points_field_m") / self.resolution - 0.5
        return self.to_world(pixels)

    def world_to_field(self, points_m: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """The inverse of :meth:`field_to_world`."""
        result: npt.NDArray[np.float64] = (self.to_pixels(points_m) + 0.5) * self.resolution
        return result

    def cell(self, point_m: npt.ArrayLike) -> tuple[int, int]:
        """The ``(col, row)`` of the cell holding the world point (possibly off the map)."""
        col, row = self.to_pixels(point_m).reshape(2)
        return int(math.floor(col + 0.5)), int(math.floor(row + 0.5))

    def contains(self, point_m: npt.ArrayLike) -> bool:
        """Whether the world point lies on the map (its cell is one of the bitmap's)."""
        col, row = self.cell(point_m)
        return 0 <= col < self.width and 0 <= row < self.height

    def bounds(self) -> tuple[float, float, float, float]:
        """``(xmin, xmax, ymin, ymax)`` in metres of the map's area (its cells' corners)."""
        corners = self.to_world(
            [[-0.5, -0.5], [self.width - 0.5, -0.5], [-0.5, self.height - 0.5],
             [self.width - 0.5, self.height - 0.5]]
        )  # fmt: skip
        return (
            float(corners[:, 0].min()),
            float(corners[:, 0].max()),
            float(corners[:, 1].min()),
            float(corners[:, 1].max()),
        )

    def heading(self, path_m: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """The yaw (radians, world frame) of each vertex of a path in metres: the direction
        of the segment leaving it, the last vertex that of the segment reaching it."""
        points = _points(path_m, "path_m").reshape(-1, 2)
        if points.shape[0] < 2:
            return np.zeros(points.shape[0])
        steps = np.diff(points, axis=0)
        yaw = np.arctan2(steps[:, 1], steps[:, 0])
        result: npt.NDArray[np.float64] = np.append(yaw, yaw[-1])
        return result

    def to_dict(self) -> dict[str, Any]:
        """A JSON-ready description: ``frame_id``, ``resolution``, ``origin`` [x, y, yaw],
        ``size_px`` [width, height] and the convention in words."""
        return {
            "frame_id": self.frame_id,
            "resolution": self.resolution,
            "origin": list(self.origin),
            "size_px": [self.width, self.height],
            "convention": "ROS map_server: metres, x right, y up; origin is the pose of the "
            "lower-left corner of the lower-left cell; a cell's coordinates are its centre",
        }
