"""Typed helpers over the compiled core: problems from numpy, path scoring."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from hpso_cpp import _core

if TYPE_CHECKING:
    from hpso_cpp.fields import Field

ArrayLike = npt.ArrayLike

#: Default safety width in pixels: a 40 cm wide adult robot at 1 cm per pixel.
DEFAULT_SAFETY_WIDTH_PX = 40.0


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
    resolution: float = 0.01,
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


def problem_from_field(field: Field, resolution: float = 0.01) -> _core.Problem:
    """The planning problem of a FIRA field description rasterised at ``resolution``."""
    bitmap, _ = field.rasterise(resolution)
    height, width = bitmap.shape
    # A line drawn to the field's edge in metres ends half a pixel beyond the outermost
    # pixel centre; path vertices live on pixel centres, so the segments stop there.
    upper = np.array([width - 1.0, height - 1.0])
    start = np.clip(field.start_px(resolution), 0.0, upper)
    finish = np.clip(field.finish_px(resolution), 0.0, upper)
    return make_problem(
        _core.ObstacleMap(bitmap, resolution),
        start=start,
        finish=finish,
        safety_width=field.safety_width / resolution,
    )


def default_problem(resolution: float = 0.01) -> _core.Problem:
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
    return _evaluator(problem, config).evaluate(np.asarray(path, dtype=np.float64))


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
