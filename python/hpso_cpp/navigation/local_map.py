"""A map that moves with the robot: obstacle floor points in the robot frame, with memory.

Every frame's obstacle points (:class:`~hpso_cpp.navigation.camera.FrameView`) are added with
the time and the distance walked when they were seen. Each odometry increment moves the points
by the inverse of the robot's motion (:meth:`LocalMap.move`), so they stay where the world put
them, seen from the robot. A point is forgotten when it is older than ``memory_s`` seconds,
when the robot walked more than ``memory_m`` metres since it was seen, or when the ground it
lies on is in view again within ``clear_range_m`` and no obstacle is seen in its cell (the
point was noise, or the robot's motion estimate moved it off its obstacle). Points are merged
per ``merge_m`` cell, keeping the newest.

The planning raster (:meth:`LocalMap.raster`) is a grid of ``resolution`` metres around the
robot: ``back_m`` behind to ``forward_m`` ahead, ``side_m`` to either side. Grid pixel
coordinates follow the planner's convention (column right, row down, pixel centres on
integers): column ``(x + back_m) / resolution``, row ``(side_m - y) / resolution``, so the
grid's rows grow to the robot's right.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from hpso_cpp._checks import positive
from hpso_cpp._config_dict import ConfigDict

__all__ = ["GridGeometry", "LocalMap", "LocalMapConfig"]


@dataclass(frozen=True)
class LocalMapConfig(ConfigDict):
    """Extent, resolution and memory of the local map.

    Attributes
    ----------
    resolution : float
        Metres per raster cell.
    forward_m, back_m, side_m : float
        Raster extent ahead of, behind and to each side of the robot, metres.
    memory_s : float
        Points older than this are forgotten, seconds.
    memory_m : float
        Points seen more than this many metres of walking ago are forgotten.
    clear_range_m : float
        Points in view nearer than this (from the robot) and not seen again are forgotten.
    merge_m : float
        Points closer than one cell of this size merge (the newest stays), metres.
    """

    resolution: float = 0.025
    forward_m: float = 3.5
    back_m: float = 1.0
    side_m: float = 2.5
    memory_s: float = 60.0
    memory_m: float = 3.0
    clear_range_m: float = 2.5
    merge_m: float = 0.01

    def __post_init__(self) -> None:
        for name in (
            "resolution",
            "forward_m",
            "back_m",
            "side_m",
            "memory_s",
            "memory_m",
            "clear_range_m",
            "merge_m",
        ):
            positive(getattr(self, name), name)


@dataclass(frozen=True)
class GridGeometry:
    """Where the raster lies in the robot frame."""

    resolution: float
    back_m: float
    side_m: float
    cols: int
    rows: int

    def to_grid(self, points: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Robot-frame points ``(..., 2)`` (metres) to grid pixels ``(column, row)``."""
        p = np.asarray(points, dtype=np.float64)
        out = np.empty_like(p)
        out[..., 0] = (p[..., 0] + self.back_m) / self.resolution
        out[..., 1] = (self.side_m - p[..., 1]) / self.resolution
        return out

    def to_robot(self, pixels: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """Grid pixels ``(..., 2)`` to robot-frame metres."""
        g = np.asarray(pixels, dtype=np.float64)
        out = np.empty_like(g)
        out[..., 0] = g[..., 0] * self.resolution - self.back_m
        out[..., 1] = self.side_m - g[..., 1] * self.resolution
        return out

    @property
    def upper(self) -> npt.NDArray[np.float64]:
        """Largest pixel coordinates ``(cols - 1, rows - 1)``."""
        return np.array([self.cols - 1.0, self.rows - 1.0])


def rotate(points: npt.NDArray[np.float64], angle: float) -> npt.NDArray[np.float64]:
    """Rotate ``(N, 2)`` points counter-clockwise by ``angle`` radians."""
    c, s = np.cos(angle), np.sin(angle)
    return np.column_stack(
        [c * points[:, 0] - s * points[:, 1], s * points[:, 0] + c * points[:, 1]]
    )


class LocalMap:
    """Obstacle points around the robot, robot frame, with memory (see the module notes)."""

    def __init__(self, config: LocalMapConfig | None = None) -> None:
        self.config = LocalMapConfig() if config is None else config
        if not isinstance(self.config, LocalMapConfig):
            raise TypeError(f"config must be a LocalMapConfig, got {type(self.config).__name__}")
        c = self.config
        self.geometry = GridGeometry(
            c.resolution,
            c.back_m,
            c.side_m,
            int(round((c.back_m + c.forward_m) / c.resolution)) + 1,
            int(round(2.0 * c.side_m / c.resolution)) + 1,
        )
        self.points = np.zeros((0, 2))
        self.classes = np.zeros(0, dtype=np.uint8)
        self.seen_at = np.zeros(0)
        self.seen_walked = np.zeros(0)
        self.walked = 0.0
        self._view_key = b""
        self._view = np.zeros((0, 0), dtype=bool)

    def move(self, forward: float, left: float, turn: float) -> None:
        """The robot moved by ``(forward, left)`` metres in its old frame, then turned by
        ``turn`` radians (counter-clockwise): express every point in the new frame."""
        self.walked += float(np.hypot(forward, left))
        if len(self.points):
            self.points = rotate(self.points - np.array([forward, left]), -turn)

    def add(
        self,
        points: npt.NDArray[np.float64],
        classes: npt.NDArray[np.uint8],
        visible: npt.NDArray[np.float64],
        now: float,
    ) -> None:
        """Fold one frame's obstacle points (robot frame) and its visible ground polygon in."""
        c = self.config
        keep = np.ones(len(self.points), dtype=bool)
        if len(self.points) and len(visible) >= 3:
            g = self.geometry
            px = np.round(g.to_grid(self.points)).astype(np.int64)
            on_grid = (px[:, 0] >= 0) & (px[:, 0] < g.cols) & (px[:, 1] >= 0) & (px[:, 1] < g.rows)
            near = on_grid & (np.hypot(self.points[:, 0], self.points[:, 1]) <= c.clear_range_m)
            if np.any(near):
                in_view = self._view_mask(visible)
                stale = near.copy()
                stale[near] = in_view[px[near, 1], px[near, 0]]
                if np.any(stale):
                    # still an obstacle when the new frame has a point within one raster cell
                    import cv2

                    seen = np.zeros((g.rows, g.cols), dtype=np.uint8)
                    new_px = np.round(g.to_grid(points.reshape(-1, 2))).astype(np.int64)
                    inside = (
                        (new_px[:, 0] >= 0)
                        & (new_px[:, 0] < g.cols)
                        & (new_px[:, 1] >= 0)
                        & (new_px[:, 1] < g.rows)
                    )
                    seen[new_px[inside, 1], new_px[inside, 0]] = 1
                    grown = np.asarray(cv2.dilate(seen, np.ones((3, 3), np.uint8)))
                    confirmed = grown[px[stale, 1], px[stale, 0]] != 0
                    index = np.nonzero(stale)[0]
                    keep[index[~confirmed]] = False
        keep &= (now - self.seen_at) <= c.memory_s
        keep &= (self.walked - self.seen_walked) <= c.memory_m
        all_points = np.vstack([self.points[keep], points.reshape(-1, 2)])
        all_classes = np.concatenate([self.classes[keep], classes.astype(np.uint8)])
        all_at = np.concatenate([self.seen_at[keep], np.full(len(points), float(now))])
        all_walked = np.concatenate([self.seen_walked[keep], np.full(len(points), self.walked)])
        if len(all_points):
            keys = self._cell_keys(all_points, c.merge_m)
            # the newest point of each cell: the last occurrence (new points come last)
            _, last = np.unique(keys[::-1], return_index=True)
            index = np.sort(len(keys) - 1 - last)
            all_points, all_classes = all_points[index], all_classes[index]
            all_at, all_walked = all_at[index], all_walked[index]
        self.points, self.classes = all_points, all_classes
        self.seen_at, self.seen_walked = all_at, all_walked

    def _view_mask(self, visible: npt.NDArray[np.float64]) -> npt.NDArray[np.bool_]:
        """Raster cells inside the visible polygon (cached while the polygon stays the same)."""
        key = np.ascontiguousarray(visible, dtype=np.float64).tobytes()
        if self._view_key != key:
            import cv2

            g = self.geometry
            mask = np.zeros((g.rows, g.cols), dtype=np.uint8)
            corners = np.round(g.to_grid(visible) * 16.0).astype(np.int32)
            cv2.fillPoly(mask, [corners.reshape(-1, 1, 2)], 1, shift=4)
            self._view_key, self._view = key, mask != 0
        return self._view

    @staticmethod
    def _cell_keys(points: npt.NDArray[np.float64], size: float) -> npt.NDArray[np.int64]:
        cells = np.floor(np.asarray(points).reshape(-1, 2) / size).astype(np.int64)
        keys: npt.NDArray[np.int64] = (cells[:, 0] << 32) + (cells[:, 1] & 0xFFFFFFFF)
        return keys

    def raster(self) -> npt.NDArray[np.uint8]:
        """Occupancy ``uint8 (rows, cols)``: 1 where a point lies, 0 elsewhere (free or
        unseen)."""
        g = self.geometry
        grid = np.zeros((g.rows, g.cols), dtype=np.uint8)
        if len(self.points):
            px = np.round(g.to_grid(self.points)).astype(np.int64)
            inside = (px[:, 0] >= 0) & (px[:, 0] < g.cols) & (px[:, 1] >= 0) & (px[:, 1] < g.rows)
            grid[px[inside, 1], px[inside, 0]] = 1
        return grid
