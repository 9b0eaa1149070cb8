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

import math
from os import PathLike
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import numpy.typing as npt

from hpso_cpp import _checks, _core
from hpso_cpp.fields import DEFAULT_RESOLUTION, DEFAULT_SAFETY_WIDTH_M, Field
from hpso_cpp.frames import MapFrame

__all__ = [
    "DEFAULT_SAFETY_WIDTH_PX",
    "EDGES",
    "GATE_POLICIES",
    "MapProblem",
    "as_edge",
    "as_segment",
    "batch_fitness",
    "default_problem",
    "load_map_problem",
    "load_problem",
    "make_problem",
    "path_fitness",
    "problem_from_field",
    "with_edge",
    "with_endpoints",
]

ArrayLike = npt.ArrayLike

#: What the gate is to the planner: an obstacle, or (``crawl``) a bar the robot passes under.
GATE_POLICIES = ("obstacle", "crawl")

#: Default safety width in pixels: the adult robot's width at the default resolution.
DEFAULT_SAFETY_WIDTH_PX = DEFAULT_SAFETY_WIDTH_M / DEFAULT_RESOLUTION

#: The rules for what lies beyond a map's edge, by name (the first is the default).
EDGES = {"obstacle": _core.MapEdge.OBSTACLE, "free": _core.MapEdge.FREE}


def as_edge(value: str | _core.MapEdge) -> _core.MapEdge:
    """A :class:`~hpso_cpp._core.MapEdge` from itself or its name, ``"obstacle"`` or ``"free"``."""
    if isinstance(value, _core.MapEdge):
        return value
    if not isinstance(value, str):
        raise TypeError(f"edge must be 'obstacle', 'free' or a MapEdge, got {type(value).__name__}")
    if value.strip().lower() not in EDGES:
        raise ValueError(f"edge must be one of {', '.join(EDGES)}, got {value!r}")
    return EDGES[value.strip().lower()]


def with_edge(problem: _core.Problem, edge: str | _core.MapEdge) -> _core.Problem:
    """The problem on the same obstacles with ``edge`` beyond the map's edge."""
    rule = as_edge(edge)
    if problem.map.edge == rule:
        return problem
    return _core.Problem(problem.map.with_edge(rule), problem.start, problem.finish,
                         problem.safety_width)  # fmt: skip


def with_endpoints(
    problem: _core.Problem,
    start: ArrayLike | _core.Segment | None = None,
    finish: ArrayLike | _core.Segment | None = None,
) -> _core.Problem:
    """The problem with another start and/or finish (pixels); None keeps the problem's."""
    if start is None and finish is None:
        return problem
    return make_problem(
        problem.map,
        problem.start if start is None else start,
        problem.finish if finish is None else finish,
        safety_width=problem.safety_width,
    )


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
    edge: str | _core.MapEdge | None = None,
) -> _core.Problem:
    """Builds a validated planning problem, all in pixels.

    Parameters
    ----------
    obstacle_map
        An :class:`ObstacleMap`, or a 2-D uint8/bool array (0 free, nonzero obstacle).
    start, finish
        A point ``(x, y)`` or a segment ``((x0, y0), (x1, y1))``. Defaults: a segment across
        the map at the bottom for the start, at the top for the finish: on the outermost
        pixel rows when nothing lies beyond the map's edge, else ``floor(w / 2) + 1`` pixels
        inside them, the nearest rows a robot of width w can stand on.
    safety_width
        Robot width w in pixels; the safety region reaches w / 2 from the path.
    resolution
        Metres per pixel, used only when ``obstacle_map`` is an array.
    edge
        What lies beyond the map's edge (``"obstacle"`` or ``"free"``). Default: an
        ObstacleMap's own rule, ``"obstacle"`` for an array; given with an ObstacleMap, the
        problem plans on that map under this rule (:meth:`ObstacleMap.with_edge`).
    """
    if not isinstance(obstacle_map, _core.ObstacleMap):
        array = obstacle_map if isinstance(obstacle_map, np.ndarray) else np.asarray(obstacle_map)
        obstacle_map = _core.ObstacleMap(
            array, resolution, as_edge("obstacle" if edge is None else edge)
        )
    elif edge is not None and as_edge(edge) != obstacle_map.edge:
        obstacle_map = obstacle_map.with_edge(as_edge(edge))
    width = _checks.real(safety_width, "safety_width")
    defaults = _core.Problem.with_default_segments(obstacle_map, 0.0)
    if obstacle_map.edge == _core.MapEdge.OBSTACLE and (start is None or finish is None):
        right, bottom = obstacle_map.width - 1.0, obstacle_map.height - 1.0
        inset = math.floor(0.5 * width) + 1.0 if math.isfinite(width) and width >= 0 else 0.0
        dx, dy = min(inset, 0.5 * right), min(inset, 0.5 * bottom)
        defaults = _core.Problem(
            obstacle_map,
            _core.Segment((dx, bottom - dy), (right - dx, bottom - dy)),
            _core.Segment((dx, dy), (right - dx, dy)),
            0.0,
        )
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


class MapProblem(NamedTuple):
    """A map file's problem with what the commands need besides: the field behind it (None
    for a bitmap), its world frame and the cells its source declared unknown (ROS maps)."""

    problem: _core.Problem
    field: Field | None
    frame: MapFrame
    unknown: npt.NDArray[np.bool_] | None


def load_map_problem(
    map_path: str | PathLike[str] | None,
    *,
    resolution: float | None = None,
    safety_width_m: float | None = None,
    margin_m: float = 0.0,
    unknown_free: bool = False,
    edge: str | _core.MapEdge = "obstacle",
    colours: str | None = None,
    gate: str = "obstacle",
) -> MapProblem:
    """The problem of a map file (start and finish: the field's, else the map's bottom and
    top edges), its field, world frame and unknown cells.

    Parameters
    ----------
    map_path, resolution, unknown_free
        As for :func:`load_problem`.
    safety_width_m
        Robot width in metres; default the field's, else :data:`DEFAULT_SAFETY_WIDTH_M`.
    margin_m
        Safety margin in metres kept on each side beyond the robot's half width: the
        problem's safety width is ``safety_width_m + 2 margin_m``. A bitmap shows an obstacle
        only where it covers pixel centres, so a tip or edge thinner than a pixel can reach
        up to about a pixel past the obstacle pixels; a margin of a pixel or more covers it.
    edge
        What lies beyond the map's edge: ``"obstacle"`` (default: a FIRA robot that leaves
        the field fails its run) or ``"free"``.
    colours
        Images: segment the image by this colour palette
        (:func:`~hpso_cpp.loaders.load_colour_image`, e.g. ``"fira"``) instead of
        thresholding its grey level.
    gate
        :data:`GATE_POLICIES`: ``"obstacle"`` (default), or ``"crawl"``: the robot crawls
        under the gate, so the gate is no obstacle to plan around (fields and colour images).

    Raises
    ------
    ValueError
        For a negative margin, a gate policy other than these, ``crawl`` on a map without
        obstacle kinds (a grey image, a ROS map, ``.npy``), ``colours`` on a map that is
        not an image, ``unknown_free`` on a map other than a ROS map, or a ``resolution``
        other than a ROS map's own.
    """
    from hpso_cpp import fields, loaders

    margin = _checks.real(margin_m, "margin_m")
    if margin < 0.0:
        raise ValueError(f"margin_m must be >= 0, got {margin:g}")
    rule = as_edge(edge)
    if gate not in GATE_POLICIES:
        raise ValueError(f"gate must be one of {GATE_POLICIES}, got {gate!r}")
    passable = ("gate",) if gate == "crawl" else ()
    res = DEFAULT_RESOLUTION if resolution is None else resolution
    path = None if map_path is None else Path(map_path)
    suffix = "" if path is None else path.suffix.lower()
    if colours is not None and (path is None or suffix in (".json", ".yaml", ".yml", ".npy")):
        raise ValueError("colours segments a colour image; this map is not one")
    if unknown_free and suffix not in (".yaml", ".yml"):
        raise ValueError("unknown_free: only a ROS map (its YAML) has unknown cells")
    if passable and colours is None and path is not None and suffix != ".json":
        raise ValueError(
            "gate 'crawl' needs obstacle kinds: a field (JSON or built-in) or a colour image "
            "read with colours"
        )
    if path is None or suffix == ".json":
        field = fields.default_field() if path is None else fields.load_field(path)
        if passable:
            from hpso_cpp.measures import without_kinds

            field = without_kinds(field, passable)
        width_m = field.safety_width_m if safety_width_m is None else safety_width_m
        width_m = _checks.real(width_m, "safety_width_m") + 2.0 * margin
        problem = problem_from_field(
            field, res, safety_width_m=None if width_m == field.safety_width_m else width_m
        )
        problem = with_edge(problem, rule)
        return MapProblem(problem, field, MapFrame.of_map(problem.map), None)
    if colours is not None:
        loaded = loaders.load_colour_image(
            path, resolution=res, colours=colours, ignore_kinds=passable
        )
    elif suffix in (".yaml", ".yml"):
        loaded = loaders.load_ros_map(path, unknown_is_obstacle=not unknown_free)
        if resolution is not None and not math.isclose(resolution, loaded.resolution):
            raise ValueError(
                f"resolution: the ROS map's YAML gives its resolution, {loaded.resolution:g} "
                "m/px; resolution is for images, .npy bitmaps and field descriptions"
            )
    elif suffix == ".npy":
        checked = _checks.existing_file(path, "map file")
        loaded = loaders.from_array(np.load(checked, allow_pickle=False), resolution=res)
    else:
        loaded = loaders.load_image(path, resolution=res)
    width_m = DEFAULT_SAFETY_WIDTH_M if safety_width_m is None else safety_width_m
    width_m = _checks.real(width_m, "safety_width_m") + 2.0 * margin
    obstacle_map = _core.ObstacleMap(loaded.bitmap, loaded.resolution, rule, loaded.origin)
    problem = make_problem(obstacle_map, safety_width=width_m / loaded.resolution)
    return MapProblem(problem, None, MapFrame.of_map(obstacle_map), loaded.unknown)


def load_problem(
    map_path: str | PathLike[str] | None,
    *,
    resolution: float | None = None,
    safety_width_m: float | None = None,
    start: ArrayLike | _core.Segment | None = None,
    finish: ArrayLike | _core.Segment | None = None,
    unknown_free: bool = False,
    margin_m: float = 0.0,
    edge: str | _core.MapEdge = "obstacle",
    colours: str | None = None,
    gate: str = "obstacle",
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
    margin_m, edge, colours, gate
        As for :func:`load_map_problem`.
    """
    loaded = load_map_problem(
        map_path,
        resolution=resolution,
        safety_width_m=safety_width_m,
        margin_m=margin_m,
        unknown_free=unknown_free,
        edge=edge,
        colours=colours,
        gate=gate,
    )
    return with_endpoints(loaded.problem, start, finish), loaded.field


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
