"""Planning problems: from a FIRA field through the core in one call, from a bitmap or a map
file, and the scoring of paths on them.

A :class:`~hpso_cpp._core.Problem` is all in pixels: its map, start and finish segments and
the robot's safety width. :func:`problem_from_field` asks the core for the problem of a
field (``_core.field_problem`` on :meth:`Field.spec`), so the Python and the C++ sides
rasterise a field the same way by construction; :func:`make_problem` builds one from a
bitmap; :func:`load_problem` from whatever a command line names (the built-in field, a field
JSON, a ROS map, an image or a ``.npy`` bitmap).
"""

from __future__ import annotations

from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from hpso_cpp import _checks, _core
from hpso_cpp.fields import DEFAULT_RESOLUTION, DEFAULT_SAFETY_WIDTH_M, Field

__all__ = [
    "DEFAULT_SAFETY_WIDTH_PX",
    "as_segment",
    "batch_fitness",
    "default_problem",
    "load_problem",
    "make_problem",
    "path_fitness",
    "problem_from_field",
]

ArrayLike = npt.ArrayLike

#: Default safety width in pixels: the adult robot's width at the default resolution.
DEFAULT_SAFETY_WIDTH_PX = DEFAULT_SAFETY_WIDTH_M / DEFAULT_RESOLUTION


def as_segment(value: ArrayLike | _core.Segment, name: str) -> _core.Segment:
    """A :class:`Segment` from a point ``(2,)``, a segment ``(2, 2)`` or a Segment.

    Raises
    ------
    ValueError
        If the value has another shape or holds non-finite numbers; the message names
        ``name``.
    """
    if isinstance(value, _core.Segment):
        return value
    try:
        points = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise TypeError(f"{name} must be a point (2,) or a segment (2, 2) of numbers") from error
    if points.shape == (2,):
        points = np.stack([points, points])
    if points.shape != (2, 2):
        raise ValueError(f"{name} must be a point (2,) or a segment (2, 2), got {points.shape}")
    if not np.all(np.isfinite(points)):
        raise ValueError(f"{name} must be finite, got {points.tolist()}")
    return _core.Segment(points[0], points[1])


def make_problem(
    obstacle_map: _core.ObstacleMap | ArrayLike,
    start: ArrayLike | _core.Segment | None = None,
    finish: ArrayLike | _core.Segment | None = None,
    *,
    safety_width: float = DEFAULT_SAFETY_WIDTH_PX,
    resolution: float = DEFAULT_RESOLUTION,
) -> _core.Problem:
    """Builds a validated planning problem, all in pixels.

    Parameters
    ----------
    obstacle_map
        An :class:`ObstacleMap`, or a 2-D uint8/bool array (0 free, nonzero obstacle).
    start, finish
        A point ``(x, y)`` or a segment ``((x0, y0), (x1, y1))``. Defaults: the bottom edge
        of the map for the start, the top edge for the finish.
    safety_width
        Robot width w in pixels; the safety region reaches w / 2 from the path.
    resolution
        Metres per pixel, used only when ``obstacle_map`` is an array.
    """
    if not isinstance(obstacle_map, _core.ObstacleMap):
        array = obstacle_map if isinstance(obstacle_map, np.ndarray) else np.asarray(obstacle_map)
        obstacle_map = _core.ObstacleMap(array, resolution)
    defaults = _core.Problem.with_default_segments(obstacle_map, 0.0)
    return _core.Problem(
        obstacle_map,
        defaults.start if start is None else as_segment(start, "start"),
        defaults.finish if finish is None else as_segment(finish, "finish"),
        float(safety_width),
    )


def problem_from_field(
    field: Field,
    resolution: float = DEFAULT_RESOLUTION,
    *,
    start: ArrayLike | _core.Segment | None = None,
    finish: ArrayLike | _core.Segment | None = None,
    safety_width_m: float | None = None,
) -> _core.Problem:
    """The planning problem of a FIRA field description rasterised at ``resolution``.

    The core builds it (``_core.field_problem``): the field's raster, its start and finish
    in pixels (clipped to the outermost pixel centres, where path vertices live) and its
    safety width in pixels. ``start``, ``finish`` (pixels, as for :func:`make_problem`) and
    ``safety_width_m`` (metres) replace the field's own.
    """
    if not isinstance(field, Field):
        raise TypeError(f"field must be a Field, got {type(field).__name__}")
    res = _checks.resolution(resolution)
    problem = _core.field_problem(field.spec(), res)
    if start is None and finish is None and safety_width_m is None:
        return problem
    width_m = field.safety_width_m if safety_width_m is None else safety_width_m
    return make_problem(
        problem.map,
        problem.start if start is None else start,
        problem.finish if finish is None else finish,
        safety_width=_checks.real(width_m, "safety_width_m") / res,
    )


def load_problem(
    map_path: str | PathLike[str] | None,
    *,
    resolution: float | None = None,
    safety_width_m: float | None = None,
    start: ArrayLike | _core.Segment | None = None,
    finish: ArrayLike | _core.Segment | None = None,
    unknown_free: bool = False,
) -> tuple[_core.Problem, Field | None]:
    """The problem of a map file and the field behind it (None for a bitmap).

    Parameters
    ----------
    map_path
        None for the built-in field (:func:`~hpso_cpp.fields.default_field`), a field JSON
        (``.json``), a ROS map_server YAML, a ``.npy`` bitmap or an image.
    resolution
        Metres per pixel of the raster (fields) or of the bitmap (images, ``.npy``); default
        0.01. A ROS map carries its own.
    safety_width_m
        Robot width in metres; default the field's, else :data:`DEFAULT_SAFETY_WIDTH_M`.
    start, finish
        Pixels, as for :func:`make_problem`; default the field's, else the map's edges.
    unknown_free
        ROS maps: unknown cells are free (default: obstacles).
    """
    from hpso_cpp import fields, loaders

    res = DEFAULT_RESOLUTION if resolution is None else resolution
    path = None if map_path is None else Path(map_path)
    if path is None or path.suffix.lower() == ".json":
        field = fields.default_field() if path is None else fields.load_field(path)
        return problem_from_field(
            field, res, start=start, finish=finish, safety_width_m=safety_width_m
        ), field
    suffix = path.suffix.lower()
    if suffix in (".yaml", ".yml"):
        loaded = loaders.load_ros_map(path, unknown_is_obstacle=not unknown_free)
    elif suffix == ".npy":
        checked = _checks.existing_file(path, "map file")
        loaded = loaders.from_array(np.load(checked, allow_pickle=False), resolution=res)
    else:
        loaded = loaders.load_image(path, resolution=res)
    width_m = DEFAULT_SAFETY_WIDTH_M if safety_width_m is None else safety_width_m
    obstacle_map = _core.ObstacleMap(loaded.bitmap, loaded.resolution)
    safety_width = _checks.real(width_m, "safety_width_m") / loaded.resolution
    return make_problem(obstacle_map, start, finish, safety_width=safety_width), None


def default_problem(resolution: float = DEFAULT_RESOLUTION) -> _core.Problem:
    """The built-in FIRA adult-size default field as a planning problem."""
    from hpso_cpp.fields import default_field

    return problem_from_field(default_field(), resolution)


def _evaluator(
    problem: _core.Problem, config: _core.FitnessConfig | None
) -> _core.FitnessEvaluator:
    return _core.FitnessEvaluator(
        problem.map, problem.safety_width, config if config is not None else _core.FitnessConfig()
    )


def path_fitness(
    problem: _core.Problem, path: ArrayLike, config: _core.FitnessConfig | None = None
) -> _core.FitnessResult:
    """Scores one path ``(N, 2)`` (pixels) on the problem's map with its safety width."""
    return _evaluator(problem, config).evaluate(_checks.float_array(path, "path"))


def batch_fitness(
    problem: _core.Problem,
    paths: ArrayLike,
    *,
    threads: int = 0,
    config: _core.FitnessConfig | None = None,
) -> dict[str, Any]:
    """Scores many paths ``(K, N, 2)`` in one call, the GIL released.

    Returns a dict of arrays of length K: ``fitness``, ``touch`` (T), ``length`` (D) and
    ``collision_free``.
    """
    return dict(_evaluator(problem, config).evaluate_batch(paths, threads))
