"""What the commands of ``hpso`` share: map arguments, loading, writing figures and JSON."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from hpso_cpp import _core
from hpso_cpp.fields import DEFAULT_SAFETY_WIDTH_M
from hpso_cpp.loaders import COLOUR_PALETTES
from hpso_cpp.problems import GATE_POLICIES

if TYPE_CHECKING:
    from hpso_cpp.fields import Field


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
        metavar="PX",
        help="start point X Y or segment X0 Y0 X1 Y1, pixels",
    )
    parser.add_argument(
        "--finish",
        type=float,
        nargs="+",
        metavar="PX",
        help="finish point X Y or segment X0 Y0 X1 Y1, pixels",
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
    """The problem named by the map arguments, and a description of where it came from."""
    problem, source, _ = load_problem_and_field(args)
    return problem, source


def load_problem_and_field(args: argparse.Namespace) -> tuple[_core.Problem, str, Field | None]:
    """:func:`load_problem` and the field the plan runs on unchanged (the built-in field or a
    field JSON without --start, --finish or --safety-width), else None: L* needs the field's
    polygons, which a bitmap does not carry."""
    from hpso_cpp.problems import load_problem as load

    problem, field = load(
        args.map,
        resolution=args.resolution,
        safety_width_m=args.safety_width,
        start=_segment_argument(args.start, "start"),
        finish=_segment_argument(args.finish, "finish"),
        unknown_free=args.unknown_free,
        colours=args.colours,
        gate=args.gate,
    )
    if field is None:
        return problem, _bitmap_source(args), None
    unchanged = not (args.start or args.finish or args.safety_width is not None)
    if args.map is None:
        return problem, f"built-in field '{field.name}'", field if unchanged else None
    return problem, f"{args.map} (field '{field.name}')", field if unchanged else None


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
        field = random_field(args.random, args.preset, gate_only=args.gate_only)
    except RuntimeError as error:
        raise CliError(str(error)) from error
    problem = problem_from_field(
        field,
        0.01 if args.resolution is None else args.resolution,
        start=_segment_argument(args.start, "start"),
        finish=_segment_argument(args.finish, "finish"),
        safety_width_m=args.safety_width,
    )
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


def _write_json(path: str, record: Any, what: str) -> None:
    """Writes ``record`` as JSON (a str as it is) to ``path``, creating its folder."""
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    Path(path).write_text(record if isinstance(record, str) else json.dumps(record, indent=2))
    print(f"{what}: {path}")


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


def _obstacle_kinds(args: argparse.Namespace, problem: _core.Problem) -> dict[str, Any]:
    """The obstacles of the map by kind (each obstacle the kind of most of its pixels, from
    :func:`_obstacle_classes`) and the gate policy, for the JSON of a plan."""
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
        "obstacle_kinds": kinds,
        "obstacle_kind_counts": {kind: kinds.count(kind) for kind in sorted(set(kinds))},
    }
