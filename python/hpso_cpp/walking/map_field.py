"""A bitmap map as a field the walking world can build: its obstacle pixels merged into few
axis-aligned boxes, each one :class:`~hpso_cpp.fields.FieldObstacle` (one PyBullet prism).

:func:`merge_boxes` covers the obstacle pixels of a kind raster exactly with rectangles:
the pixel runs of each row, each run extended down over the rows that repeat it. A ROS map
of a few hundred thousand pixels becomes a few hundred boxes, so the world builds in
milliseconds to a second instead of one body per pixel.

:func:`field_from_problem` turns a planning problem (pixels) into a :class:`Field` in field
metres (``m = (px + 0.5) * resolution`` at pixel centres, so pixel ``(c, r)`` covers the
square ``[c, c + 1) x [r, r + 1)`` times the resolution), with the problem's safety width,
the path's first vertex as the start and the problem's finish as the finish line. A finish
that is a point becomes a line through it, across the path's last segment, one safety width
long: the walk succeeds when both feet are past it.

A box covers its pixels in full, as an occupied cell of a ROS map is occupied in full, while
the planner keeps w / 2 from obstacle pixel *centres*: the body may come up to half a
pixel's diagonal (0.035 m at 0.05 m/px) closer to a box than the plan's half width says, so
on coarse maps the safety width needs that much to spare.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import numpy.typing as npt

from hpso_cpp import _core
from hpso_cpp.fields import Field, FieldObstacle
from hpso_cpp.walking.trial import paths_to_field

__all__ = ["field_from_problem", "merge_boxes"]

#: Box kind of each value of a kind raster (:func:`hpso_cpp.plot.obstacle_classes`): walls,
#: gates and holes as they are; unknown cells and obstacles of unknown kind are walls.
RASTER_KINDS: Mapping[int, str] = {1: "wall", 2: "gate", 3: "hole", 4: "wall", 5: "wall"}


def merge_boxes(kinds: npt.ArrayLike) -> list[tuple[int, int, int, int, int]]:
    """Rectangles that cover the nonzero pixels of a raster exactly, one value each.

    Parameters
    ----------
    kinds : array_like
        Integer raster ``(H, W)``; 0 is free, any other value an obstacle of that kind.

    Returns
    -------
    list of (int, int, int, int, int)
        ``(col0, row0, col1, row1, value)``, columns ``col0 <= c < col1`` and rows
        ``row0 <= r < row1``, disjoint, in the order of their top rows.

    Raises
    ------
    ValueError
        If ``kinds`` is not two-dimensional.
    """
    raster = np.asarray(kinds)
    if raster.ndim != 2:
        raise ValueError(f"kinds must be a 2-D raster, got {raster.ndim} dimension(s)")
    height, width = raster.shape
    boxes: list[tuple[int, int, int, int, int]] = []
    open_boxes: dict[tuple[int, int, int], int] = {}  # (col0, col1, value) -> top row
    for row in range(height + 1):
        runs: set[tuple[int, int, int]] = set()
        if row < height:
            line = raster[row]
            edges = np.flatnonzero(np.diff(line)) + 1
            starts = np.concatenate(([0], edges))
            ends = np.concatenate((edges, [width]))
            values = line[starts]
            runs = {(int(a), int(b), int(v)) for a, b, v in zip(starts, ends, values) if v != 0}
        for key in [key for key in open_boxes if key not in runs]:
            col0, col1, value = key
            boxes.append((col0, open_boxes.pop(key), col1, row, value))
        for key in runs:
            open_boxes.setdefault(key, row)
    boxes.sort(key=lambda box: (box[1], box[0]))
    return boxes


def field_from_problem(
    problem: _core.Problem,
    path_px: npt.ArrayLike,
    *,
    name: str,
    kinds: npt.ArrayLike | None = None,
) -> Field:
    """The field (metres) of a bitmap problem, its obstacles the boxes of :func:`merge_boxes`.

    Parameters
    ----------
    problem
        The planning problem (pixels) of the bitmap.
    path_px
        The planned path ``(K, 2)``, pixels: its first vertex is the field's start, and its
        last segment gives the direction of the finish line when the finish is a point.
    name
        The field's name.
    kinds
        Raster ``(H, W)`` of obstacle kinds (:data:`RASTER_KINDS`); default: every obstacle
        pixel a wall.

    Raises
    ------
    ValueError
        If ``kinds`` does not match the map, or the path has fewer than two vertices.
    """
    bitmap = np.asarray(problem.map.bitmap) != 0
    raster = bitmap.astype(np.uint8) if kinds is None else np.asarray(kinds, dtype=np.uint8)
    if raster.shape != bitmap.shape:
        raise ValueError(f"kinds is {raster.shape}, the map is {bitmap.shape}")
    box_kinds = {kind: value for value, kind in enumerate(("wall", "gate", "hole"), start=1)}
    lookup = np.full(256, box_kinds["wall"], dtype=np.uint8)
    for value, kind in RASTER_KINDS.items():
        lookup[value] = box_kinds[kind]
    raster = np.where(bitmap, lookup[raster], 0)  # unknown and unclassed cells: one kind
    path = np.asarray(path_px, dtype=np.float64)
    if path.ndim != 2 or path.shape[0] < 2 or path.shape[1] != 2:
        raise ValueError(f"path_px must be (K, 2) with K >= 2, got {path.shape}")
    res = float(problem.map.resolution)
    height, width = bitmap.shape
    obstacles = []
    for col0, row0, col1, row1, value in merge_boxes(raster):
        corners = [(col0, row0), (col1, row0), (col1, row1), (col0, row1)]
        polygon = np.array(corners, dtype=np.float64) * res
        obstacles.append(FieldObstacle(("wall", "gate", "hole")[value - 1], polygon))
    start = paths_to_field(path[0], res)
    finish = _finish_line(problem, path, res)
    return Field(
        name=name,
        width=width * res,
        height=height * res,
        start=(float(start[0]), float(start[1])),
        finish=finish,
        safety_width=float(problem.safety_width) * res,
        obstacles=tuple(obstacles),
    )


def _finish_line(
    problem: _core.Problem, path: npt.NDArray[np.float64], res: float
) -> tuple[tuple[float, float], tuple[float, float]]:
    """The problem's finish segment in metres; a point finish becomes a line through it,
    across the path's last segment, one safety width long, kept inside the map."""
    a = paths_to_field(np.asarray(problem.finish.a, dtype=np.float64).ravel(), res)
    b = paths_to_field(np.asarray(problem.finish.b, dtype=np.float64).ravel(), res)
    if float(np.hypot(*(b - a))) > 1e-9:
        return (float(a[0]), float(a[1])), (float(b[0]), float(b[1]))
    direction = path[-1] - path[-2]
    length = float(np.hypot(*direction))
    if length <= 0.0:
        direction, length = np.array([0.0, -1.0]), 1.0
    across = np.array([-direction[1], direction[0]]) / length
    half = 0.5 * max(float(problem.safety_width) * res, 2.0 * res)
    limit = np.array([problem.map.width, problem.map.height], dtype=np.float64) * res
    p = np.clip(a - half * across, 0.0, limit)
    q = np.clip(a + half * across, 0.0, limit)
    return (float(p[0]), float(p[1])), (float(q[0]), float(q[1]))
