"""What the commands of ``hpso`` share: map arguments, loading, writing figures and JSON."""

from __future__ import annotations

import argparse
import json
import logging
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any, NamedTuple, TextIO

import numpy as np

from hpso_cpp import _core
from hpso_cpp.fields import DEFAULT_RESOLUTION, DEFAULT_SAFETY_WIDTH_M
from hpso_cpp.loaders import COLOUR_PALETTES
from hpso_cpp.problems import EDGES, GATE_POLICIES

if TYPE_CHECKING:
    import numpy.typing as npt

    from hpso_cpp.fields import Field
    from hpso_cpp.frames import MapFrame


_log = logging.getLogger(__name__)


class CliError(Exception):
    """An error to report to the user in one line, without a traceback."""


def _add_map_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "map",
        nargs="?",
        default=None,
        help="ROS map_server YAML, image (PNG/PGM/...), .npy bitmap or field JSON (hpso field "
        "--save-field); default: the built-in FIRA adult field",
    )
    parser.add_argument(
        "--resolution",
        type=float,
        default=None,
        help="metres per pixel for images and .npy (default 0.01)",
    )
    parser.add_argument(
        "--safety-width",
        type=float,
        default=None,
        help=f"robot safety width in metres (default: the field's, else {DEFAULT_SAFETY_WIDTH_M})",
    )
    parser.add_argument(
        "--start",
        type=float,
        nargs="+",
        metavar="X",
        help="start point X Y (or segment X0 Y0 X1 Y1), metres in the map's frame (pixels with "
        "--pixels); plan and validate need it on maps other than FIRA fields",
    )
    goal = parser.add_mutually_exclusive_group()
    goal.add_argument(
        "--goal",
        type=float,
        nargs=2,
        metavar="X",
        help="goal point X Y, metres in the map's frame (pixels with --pixels)",
    )
    goal.add_argument(
        "--finish",
        type=float,
        nargs="+",
        metavar="X",
        help="finish segment X0 Y0 X1 Y1 (or point X Y), metres in the map's frame (pixels "
        "with --pixels); default for FIRA fields: their finish line",
    )
    parser.add_argument(
        "--pixels",
        action="store_true",
        help="--start, --goal, --finish and score's path in pixels (column, row from the "
        "top), figure axes in pixels, y down, and score's lengths in pixels as well (default: "
        "metres in the map's world frame, y up: a ROS map's YAML origin, else the lower-left "
        "corner of the map)",
    )
    parser.add_argument(
        "--unknown-free",
        action="store_true",
        help="ROS maps: treat unknown cells as free (default: obstacles)",
    )
    parser.add_argument(
        "--colours",
        choices=COLOUR_PALETTES,
        default=None,
        help="images: a top-down colour view, segmented by this palette into walls, gates "
        "and holes (default: the grey level, dark is obstacle)",
    )
    parser.add_argument(
        "--gate",
        choices=GATE_POLICIES,
        default="obstacle",
        help="field JSON, built-in field, --colours images: the gate is an obstacle, or the "
        "robot crawls under it (crawl: no obstacle to plan around)",
    )
    parser.add_argument(
        "--edge",
        choices=tuple(EDGES),
        default="obstacle",
        help="what lies beyond the map's edge: an obstacle (the robot's safety band may not "
        "cross it; a FIRA robot that leaves the field fails its run) or free space",
    )
    parser.add_argument(
        "--margin",
        type=float,
        default=0.0,
        metavar="M",
        help="safety margin in metres kept beyond the robot's half width on each side: a "
        "bitmap marks an obstacle only where it covers pixel centres, so a tip or edge thinner "
        "than a pixel may reach about a pixel past the obstacle pixels (one pixel or more covers "
        "it)",
    )


def _segment_argument(values: list[float] | None, name: str) -> np.ndarray | None:
    if values is None:
        return None
    if len(values) == 2:
        return np.array(values, dtype=np.float64)
    if len(values) == 4:
        return np.array(values, dtype=np.float64).reshape(2, 2)
    raise CliError(f"--{name} takes 2 numbers (a point) or 4 (a segment), got {len(values)}")


def load_field(args: argparse.Namespace) -> Field | None:
    """The field in metres behind the map argument: the built-in field when none is given, the
    field of a field JSON (``hpso field --save-field``), or None for bitmaps."""
    from hpso_cpp import fields

    if args.map is None:
        return fields.default_field()
    if Path(args.map).suffix.lower() != ".json":
        return None
    return fields.load_field(args.map)


def load_problem(args: argparse.Namespace) -> tuple[_core.Problem, str]:
    """The problem named by the map arguments, and a description of where it came from
    (:func:`load_request`, without its checks of --start and --goal)."""
    request = load_request(args)
    return request.problem, request.source


class Request(NamedTuple):
    """What the map arguments name: the problem (start and finish from the options, else the
    field's), where it came from, the field the plan runs on unchanged (the built-in field or
    a field JSON without --start, --finish, --safety-width, --margin or --edge free, else
    None: L* needs the field's polygons, which a bitmap does not carry), the world frame and
    a ROS map's unknown cells."""

    problem: _core.Problem
    source: str
    field: Field | None
    frame: MapFrame
    unknown: npt.NDArray[np.bool_] | None
    goal_name: str


def _endpoint(values: list[float] | None, name: str, frame: MapFrame, pixels: bool) -> Any:
    """The --start/--goal/--finish numbers as a pixel point or segment (None if not given);
    RequestError (hpso_cpp.reachability) when they lie off the map."""
    from hpso_cpp.reachability import check_on_map

    points = _segment_argument(values, name)
    if points is None:
        return None
    points = points if pixels else frame.to_pixels(points)
    check_on_map(name, points, frame)
    return points


def ros_map_of_image(image: str | None) -> Path | None:
    """The ROS map YAML beside ``image`` whose ``image`` entry names that file, if any: a ROS
    user who gives the PGM instead of its YAML loses the YAML's resolution and origin."""
    if image is None or Path(image).suffix.lower() in (".json", ".yaml", ".yml", ".npy"):
        return None
    import yaml

    target = Path(image).resolve()
    for candidate in sorted(target.parent.glob("*.y*ml")):
        try:
            entry = yaml.safe_load(candidate.read_text())
        except (OSError, yaml.YAMLError):
            continue
        named = entry.get("image") if isinstance(entry, dict) else None
        if isinstance(named, str) and (candidate.parent / named).resolve() == target:
            return candidate
    return None


def load_request(args: argparse.Namespace, *, need_endpoints: bool = False) -> Request:
    """The problem and frame of the map arguments, start and goal converted from metres in
    the map's frame (pixels with --pixels). ``need_endpoints``: a map other than a FIRA field
    needs --start and --goal (or --finish), a CliError otherwise."""
    from hpso_cpp.problems import load_map_problem, with_endpoints

    ros_yaml = ros_map_of_image(args.map)
    if ros_yaml is not None:
        _log.warning(
            "%s is the image of the ROS map %s; read as an image it lies at the origin "
            "(0, 0, 0) with %g m/px; give the YAML for the map's own resolution and origin",
            args.map, ros_yaml, DEFAULT_RESOLUTION if args.resolution is None else args.resolution,
        )  # fmt: skip
    loaded = load_map_problem(
        args.map,
        resolution=args.resolution,
        safety_width_m=args.safety_width,
        margin_m=args.margin,
        unknown_free=args.unknown_free,
        colours=args.colours,
        gate=args.gate,
        edge=args.edge,
    )
    goal_values = args.goal if args.goal is not None else args.finish
    if need_endpoints and loaded.field is None and (args.start is None or goal_values is None):
        raise CliError(
            f"{args.map} is not a FIRA field: give --start X Y and --goal X Y (or --finish "
            "X0 Y0 X1 Y1), metres in the map's frame"
        )
    pixels = bool(getattr(args, "pixels", False))
    problem = with_endpoints(
        loaded.problem,
        _endpoint(args.start, "start", loaded.frame, pixels),
        _endpoint(goal_values, "goal" if args.goal is not None else "finish", loaded.frame, pixels),
    )
    field = loaded.field
    goal_name = "goal" if args.goal is not None or field is None else "finish"
    if field is None:
        return Request(problem, _bitmap_source(args), None, loaded.frame, loaded.unknown, goal_name)
    unchanged = not (
        args.start
        or goal_values
        or args.safety_width is not None
        or args.margin
        or args.edge != "obstacle"
    )
    where = (
        f"built-in field '{field.name}'"
        if args.map is None
        else f"{args.map} (field '{field.name}')"
    )
    return Request(problem, where, field if unchanged else None, loaded.frame, None, goal_name)


def _bitmap_source(args: argparse.Namespace) -> str:
    """How the command names a bitmap map: its file, and the colour palette and gate policy
    it was read with."""
    if args.colours is None:
        return str(args.map)
    return f"{args.map} (colours {args.colours}, gate {args.gate})"


def _random_field_problem(args: argparse.Namespace) -> tuple[_core.Problem, str, Field]:
    """The problem, description and field of ``hpso field --random SEED``."""
    from hpso_cpp.generator import random_field

    if args.map is not None:
        raise CliError("--random generates the field; do not also give a map file")
    from hpso_cpp.problems import problem_from_field

    try:
        field = random_field(args.random, args.preset or "adult", gate_only=args.gate_only)
    except RuntimeError as error:
        raise CliError(str(error)) from error
    from hpso_cpp.frames import MapFrame
    from hpso_cpp.problems import with_edge

    resolution = 0.01 if args.resolution is None else args.resolution
    frame = MapFrame.of_field(field, resolution)
    pixels = bool(getattr(args, "pixels", False))
    goal_values = args.goal if args.goal is not None else args.finish
    width_m = field.safety_width_m if args.safety_width is None else args.safety_width
    problem = problem_from_field(
        field,
        resolution,
        start=_endpoint(args.start, "start", frame, pixels),
        finish=_endpoint(goal_values, "finish", frame, pixels),
        safety_width_m=width_m + 2.0 * args.margin if args.margin else args.safety_width,
    )
    problem = with_edge(problem, args.edge)
    return problem, f"random field '{field.name}'", field


def _field_config(args: argparse.Namespace) -> _core.FieldConfig:
    """The potential-field configuration chosen by ``--repulsion``."""
    forms = {"boundary": _core.RepulsionForm.BOUNDARY, "centroid": _core.RepulsionForm.CENTROID}
    return _core.FieldConfig(repulsion=forms[args.repulsion])


def default_snapshot_iterations(iterations: int) -> list[int]:
    """The iterations ``--convergence`` shows: 0, 5, 20 and the last, clipped to E."""
    return sorted({min(t, iterations) for t in (0, 5, 20, iterations)})


def _save_figure(figure: Any, path: str, dpi: int, what: str) -> None:
    import matplotlib.pyplot as plt

    Path(path).parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=dpi)
    plt.close(figure)
    print(f"{what}: {path}")


def _single_path_figures(
    args: argparse.Namespace,
    problem: _core.Problem,
    path: Any,
    *,
    collision_free: bool,
    title: str,
    label: str,
    planner: str,
) -> None:
    """The figures of a planner without a swarm (the optimal planner, OMPL's): ``--plot``, the
    map with the path and its safety band; ``--convergence`` and ``--curve`` said to need a
    swarm."""
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        from hpso_cpp.plot import plot_path

        axes = plot_path(
            problem,
            path,
            collision_free=collision_free,
            title=title,
            label=label,
            units="px" if args.pixels else "m",
            classes=_obstacle_classes(args, problem),
        )
        _save_figure(axes.figure, args.plot, args.dpi, "plan")
    if args.convergence or args.curve:
        print(f"--convergence and --curve need a swarm; the {planner} planner has none")


def _add_corridor_arguments(parser: argparse.ArgumentParser, *, plan_options: bool) -> None:
    """--corridor, --corridor-cell and --corridor-spread; ``plan_options``: the parser also
    has --iterations, --particles and --restarts (``hpso plan``), which the help names."""
    alone = (
        "; with --iterations 0 --particles 1 --restarts 0 --refine the search and the "
        "refinement plan alone"
        if plan_options
        else ""
    )
    parser.add_argument(
        "--corridor",
        action=argparse.BooleanOptionalAction,
        default=_core.PlannerConfig().corridor_seed,
        help="not in the paper: seed the swarm with the corridor search (a global grid search "
        f"on the distance map) and refine its path as well{alone}",
    )
    parser.add_argument(
        "--corridor-cell",
        type=int,
        default=_core.CorridorConfig().cell,
        metavar="PX",
        help="cell side of the corridor search, pixels (0: a third of the robot's "
        "safety radius, rounded down: 6 px for the adult robot at 1 cm/px, 4 px for the kid)",
    )
    parser.add_argument(
        "--corridor-spread",
        type=float,
        default=_core.PlannerConfig().corridor_spread,
        metavar="PX",
        help="with --corridor, start the other particles this many pixels (standard "
        "deviation) around the corridor's path instead of at random (0: at random)",
    )


def _corridor_settings(args: argparse.Namespace) -> dict[str, Any]:
    """PlannerConfig keywords of --corridor, --corridor-cell and --corridor-spread (the
    config's ValueError for a bad value)."""
    return {
        "corridor_seed": bool(args.corridor),
        "corridor": _core.CorridorConfig(cell=args.corridor_cell),
        "corridor_spread": args.corridor_spread,
    }


#: Where ``--json -`` writes: the standard output the command line started with (while a
#: command runs with ``--json -``, its other output goes to standard error).
json_stdout: TextIO | None = None


def _write_json(path: str, record: Any, what: str) -> None:
    """Writes ``record`` as JSON (a str as it is) to ``path``, creating its folder; ``-`` is
    standard output."""
    text = record if isinstance(record, str) else json.dumps(record, indent=2)
    if path == "-":
        stream = json_stdout if json_stdout is not None else sys.stdout
        stream.write(text if text.endswith("\n") else text + "\n")
        stream.flush()
        return
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(text)
    print(f"{what}: {path}")


def _write_path_files(args: argparse.Namespace, frame: MapFrame, path_px: Any) -> None:
    """``--path FILE`` (repeatable): the path in metres in the map's frame, as CSV or a
    nav_msgs/Path-shaped JSON or YAML (:mod:`hpso_cpp.path_export`)."""
    from hpso_cpp.path_export import write_path

    for file in getattr(args, "path_files", None) or []:
        kind = write_path(file, frame, frame.to_world(np.asarray(path_px, dtype=np.float64)))
        print(f"path ({kind}, frame '{frame.frame_id}'): {file}")


def _obstacle_classes(args: argparse.Namespace, problem: _core.Problem) -> Any:
    """The kind of each obstacle pixel for the figures (:func:`hpso_cpp.plot.obstacle_classes`):
    walls, gates and holes from the field behind the map (the built-in field, a field JSON,
    ``--random``), a ROS map's unknown cells, and an obstacle of unknown kind elsewhere."""
    from hpso_cpp.plot import obstacle_classes

    field = getattr(args, "_figure_field", None)
    if field is None:
        field = load_field(args)
    unknown = None
    if args.map is not None and Path(args.map).suffix.lower() in (".yaml", ".yml"):
        from hpso_cpp.loaders import load_ros_map

        unknown = load_ros_map(args.map, unknown_is_obstacle=True).unknown
    kinds = None
    if getattr(args, "colours", None) is not None:
        from hpso_cpp.loaders import load_colour_image

        resolution = problem.map.resolution
        kinds = load_colour_image(args.map, resolution=resolution, colours=args.colours).classes
    try:
        return obstacle_classes(problem, field, unknown, kinds)
    except ValueError:  # a raster of another size (e.g. a --resolution the field lacks)
        return obstacle_classes(problem)


def _map_record(args: argparse.Namespace, problem: _core.Problem) -> dict[str, Any]:
    """The map options that shape the problem (gate policy, colours, edge, margin, unknown
    cells) and the obstacles of the map by kind (each obstacle the kind of most of its pixels,
    from :func:`_obstacle_classes`), for the JSON of a plan."""
    from hpso_cpp.plot.maps import OBSTACLE_KINDS

    labels = np.asarray(problem.map.labels, dtype=np.int64)
    classes = np.asarray(_obstacle_classes(args, problem), dtype=np.int64)
    count = len(problem.map.obstacles)
    cells = (labels * 8 + classes).ravel()  # (obstacle, kind) of every pixel, 8 kinds
    votes = np.bincount(cells, minlength=(count + 1) * 8).reshape(count + 1, 8)
    majority = votes[1:, 1:].argmax(axis=1) + 1
    kinds = [OBSTACLE_KINDS.get(int(k), "obstacle") for k in majority]
    return {
        "gate": getattr(args, "gate", "obstacle"),
        "colours": getattr(args, "colours", None),
        "edge": args.edge,
        "margin_m": args.margin,
        "unknown_free": args.unknown_free,
        "obstacle_kinds": kinds,
        "obstacle_kind_counts": {kind: kinds.count(kind) for kind in sorted(set(kinds))},
    }
