"""The ``hpso`` command line (also ``python -m hpso_cpp``)."""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from hpso_cpp import _core
from hpso_cpp.api import make_problem

if TYPE_CHECKING:
    from hpso_cpp.fields import Field

#: Safety width (metres) for maps that do not carry one: a 40 cm wide adult robot.
DEFAULT_SAFETY_WIDTH_M = 0.40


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
        help="robot safety width in metres (default: the field's, else 0.40)",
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
    path = Path(args.map)
    if path.suffix.lower() != ".json":
        return None
    if not path.is_file():
        raise FileNotFoundError(f"field file not found: {path}")
    try:
        description = json.loads(path.read_text())
    except json.JSONDecodeError as error:
        raise ValueError(f"{path} is not valid JSON: {error}") from error
    if not isinstance(description, dict):
        raise ValueError(f"{path} must hold a field description (a JSON object)")
    return fields.field_from_dict(description)


def load_problem(args: argparse.Namespace) -> tuple[_core.Problem, str]:
    """The problem named by the map arguments, and a description of where it came from."""
    from hpso_cpp import loaders

    start = _segment_argument(args.start, "start")
    finish = _segment_argument(args.finish, "finish")
    field = load_field(args)
    if field is not None:
        from hpso_cpp.api import problem_from_field

        resolution = args.resolution if args.resolution is not None else 0.01
        problem = problem_from_field(field, resolution)
        width_m = args.safety_width if args.safety_width is not None else field.safety_width
        problem = make_problem(
            problem.map,
            problem.start if start is None else start,
            problem.finish if finish is None else finish,
            safety_width=width_m / resolution,
        )
        if args.map is None:
            return problem, f"built-in field '{field.name}'"
        return problem, f"{args.map} (field '{field.name}')"

    path = Path(args.map)
    suffix = path.suffix.lower()
    if suffix in (".yaml", ".yml"):
        loaded = loaders.load_ros_map(path, unknown_is_obstacle=not args.unknown_free)
    elif suffix == ".npy":
        if not path.is_file():
            raise FileNotFoundError(f"map file not found: {path}")
        loaded = loaders.from_array(
            np.load(path, allow_pickle=False), resolution=args.resolution or 0.01
        )
    else:
        loaded = loaders.load_image(path, resolution=args.resolution or 0.01)
    resolution = loaded.resolution
    width_m = args.safety_width if args.safety_width is not None else DEFAULT_SAFETY_WIDTH_M
    obstacle_map = _core.ObstacleMap(loaded.bitmap, resolution)
    return make_problem(obstacle_map, start, finish, safety_width=width_m / resolution), str(path)


def _field_problem(
    field: Field, args: argparse.Namespace, start: np.ndarray | None, finish: np.ndarray | None
) -> _core.Problem:
    """The problem of a generated field with the map arguments' overrides applied (as
    :func:`load_problem` does for the built-in field)."""
    from hpso_cpp.api import problem_from_field

    resolution = args.resolution if args.resolution is not None else 0.01
    problem = problem_from_field(field, resolution)
    width_m = args.safety_width if args.safety_width is not None else field.safety_width
    return make_problem(
        problem.map,
        problem.start if start is None else start,
        problem.finish if finish is None else finish,
        safety_width=width_m / resolution,
    )


def _random_field_problem(args: argparse.Namespace) -> tuple[_core.Problem, str, Field]:
    """The problem, description and field of ``hpso field --random SEED``."""
    from hpso_cpp.generator import random_field

    if args.map is not None:
        raise CliError("--random generates the field; do not also give a map file")
    start = _segment_argument(args.start, "start")
    finish = _segment_argument(args.finish, "finish")
    try:
        field = random_field(args.random, args.preset, gate_only=args.gate_only)
    except RuntimeError as error:
        raise CliError(str(error)) from error
    return _field_problem(field, args, start, finish), f"random field '{field.name}'", field


def _read_path(path_file: str) -> np.ndarray:
    path = Path(path_file)
    if not path.is_file():
        raise FileNotFoundError(f"path file not found: {path}")
    text = path.read_text()
    if path.suffix.lower() == ".json":
        data: Any = json.loads(text)
        if isinstance(data, dict):
            if "path" not in data:
                raise CliError(f"{path}: a JSON object needs a 'path' key with [[x, y], ...]")
            data = data["path"]
        points = np.asarray(data, dtype=np.float64)
    else:
        rows = [row for row in csv.reader(text.splitlines()) if row and row[0].strip()]
        try:
            values = [[float(v) for v in row[:2]] for row in rows]
        except ValueError:
            values = [[float(v) for v in row[:2]] for row in rows[1:]]  # a header row
        points = np.asarray(values, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 2:
        raise CliError(f"{path}: expected a list of [x, y] vertices, got shape {points.shape}")
    return points


def _field_config(args: argparse.Namespace) -> _core.FieldConfig:
    """The potential-field configuration chosen by ``--repulsion``."""
    forms = {"boundary": _core.RepulsionForm.BOUNDARY, "centroid": _core.RepulsionForm.CENTROID}
    return _core.FieldConfig(repulsion=forms[args.repulsion])


def _command_field(args: argparse.Namespace) -> int:
    from hpso_cpp.analysis import analyse

    if args.random is None:
        if args.gate_only or args.preset is not None:
            raise CliError("--preset and --gate-only need --random SEED")
        if args.save_field and args.map is not None:
            raise CliError("--save-field needs a field description: --random SEED or no map")
        problem, source = load_problem(args)
        field: Field | None = None
    else:
        if args.preset is None:
            args.preset = "adult"
        problem, source, field = _random_field_problem(args)
    analysis = analyse(problem, _field_config(args))
    summary = analysis.summary()
    summary["source"] = source
    if args.random is not None:
        summary["generator"] = {
            "seed": args.random,
            "preset": args.preset,
            "gate_only": args.gate_only,
        }
    m = problem.map
    print(
        f"map: {source}: {m.height} x {m.width} px at {m.resolution:g} m/px, "
        f"{len(m.obstacles)} obstacles ({summary['obstacle_fraction']:.1%} of the pixels)"
    )
    for o in summary["obstacles"]:
        cx, cy = o["centroid_px"]
        print(
            f"  obstacle {o['label']:>3}: area {o['area_px']:>7} px, centroid ({cx:7.1f}, "
            f"{cy:7.1f}), q = {o['charge_q']:.3f}"
        )
    print(
        f"potential field ({args.repulsion} repulsion): "
        f"{summary['seconds']['potential_field'] * 1e3:.1f} ms"
    )
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(summary, indent=2))
        print(f"summary: {args.json}")
    if args.save_field:
        if field is None:
            from hpso_cpp.fields import default_field

            field = default_field()
        Path(args.save_field).parent.mkdir(parents=True, exist_ok=True)
        Path(args.save_field).write_text(json.dumps(field.to_dict(), indent=2))
        print(f"field description: {args.save_field}")
    if args.out:
        import matplotlib

        matplotlib.use("Agg")
        from hpso_cpp.plot import field_figure

        fig = field_figure(analysis, step=args.quiver_step)
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(args.out, dpi=args.dpi)
        print(f"figure: {args.out}")
    return 0


def _command_score(args: argparse.Namespace) -> int:
    from hpso_cpp.api import path_fitness

    problem, source = load_problem(args)
    path = _read_path(args.path_file)
    result = path_fitness(problem, path)
    record = {
        "source": source,
        "vertices": int(path.shape[0]),
        "fitness": result.fitness,
        "touch": result.touch,
        "length_px": result.length,
        "length_m": result.length * problem.map.resolution,
        "collision_free": result.collision_free,
        "safety_width_px": problem.safety_width,
    }
    if args.json:
        print(json.dumps(record, indent=2))
    else:
        verdict = "collision free" if result.collision_free else "touches obstacles"
        print(
            f"{args.path_file} on {source}: {verdict}; fitness {result.fitness:.3f}, "
            f"T = {result.touch:g}, D = {result.length:.1f} px "
            f"({record['length_m']:.2f} m), w = {problem.safety_width:g} px"
        )
    return 0


def default_snapshot_iterations(iterations: int) -> list[int]:
    """The iterations ``--convergence`` shows: 0, 5, 20 and the last, clipped to E."""
    return sorted({min(t, iterations) for t in (0, 5, 20, iterations)})


def _save_figure(figure: Any, path: str, dpi: int, what: str) -> None:
    import matplotlib.pyplot as plt

    Path(path).parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(path, dpi=dpi)
    plt.close(figure)
    print(f"{what}: {path}")


def _plan_field(args: argparse.Namespace) -> Field | None:
    """The map's field (built-in or a field JSON) when the plan runs on it unchanged, else
    None: the exact optimum needs the field's polygons, which a bitmap does not carry."""
    if args.start or args.finish or args.safety_width is not None:
        return None
    return load_field(args)


def _spec_of(field: Field | None) -> Any | None:
    """The core's FieldSpec of ``field``; None for None."""
    return None if field is None else _core.parse_field_spec(json.dumps(field.to_dict()))


def _field_spec(args: argparse.Namespace) -> Any | None:
    """The core's FieldSpec of :func:`_plan_field`'s field, or None."""
    return _spec_of(_plan_field(args))


def _optimum_length(spec: Any | None, resolution: float) -> float | None:
    """L* (pixels, margin 0) on ``spec``; None without a spec or when infeasible."""
    if spec is None:
        return None
    optimum = _core.field_shortest_path(spec, resolution)
    return float(optimum.length) if optimum.feasible else None


def _raster_bracket(
    field: Field, spec: Any, result: _core.PlanResult, resolution: float
) -> dict[str, float | None]:
    """L* at the raster's proven margins (optimal.hpp, "Raster margins"), the plan's length
    over the reachable one, and the plan's clearance on the polygons beyond w / 2 (pixels;
    None without a path)."""
    from hpso_cpp.generator import polygon_margin
    from hpso_cpp.sweep import polygon_bracket

    floor, safe = polygon_bracket(spec, resolution)
    safe_length = float(safe.length) if safe.feasible else None
    margin = polygon_margin(field, result.path, resolution) if result.path.shape[0] else None
    return {
        "optimal_floor_px": float(floor.length) if floor.feasible else None,
        "optimal_safe_px": safe_length,
        "length_over_safe": (
            result.length / safe_length if result.collision_free and safe_length else None
        ),
        # None also on a field without obstacles (infinite clearance; JSON has no infinity).
        "polygon_clearance_margin_px": (
            margin if margin is not None and math.isfinite(margin) else None
        ),
    }


def _command_plan_optimal(args: argparse.Namespace) -> int:
    """``hpso plan --method optimal``: the exact shortest path with clearance. On a field with
    polygons (the built-in field, a field JSON) it is computed on the polygons at the raster's
    safe margin, so that the swarm's own check passes it; on a bitmap map (an image, a ROS
    map) on the outlines of the bitmap's obstacles."""
    from hpso_cpp.api import path_fitness

    problem, source = load_problem(args)
    resolution = problem.map.resolution
    spec = _field_spec(args)
    started = time.perf_counter()
    if spec is not None:
        planned = _core.field_shortest_path(spec, resolution, _core.RASTER_SAFE_MARGIN)
        margin, where = _core.RASTER_SAFE_MARGIN, "the polygons"
    else:
        if not np.array_equal(problem.start.a, problem.start.b):
            raise CliError("--method optimal needs a point start (--start X Y) on a bitmap map")
        planned = _core.map_shortest_path(problem)
        margin, where = _core.MAP_OPTIMUM_MARGIN, "the bitmap's obstacle outlines"
    wall_ms = (time.perf_counter() - started) * 1e3
    optimum = _optimum_length(spec, resolution) if spec is not None else None
    print(
        f"map: {source}: {problem.map.height} x {problem.map.width} px at {resolution:g} m/px, "
        f"w = {problem.safety_width:g} px"
    )
    if not planned.feasible:
        print("optimal: no path keeps the clearance (infeasible)")
        return 1
    path = np.asarray(planned.points)
    check = path_fitness(problem, path)
    verdict = "collision free" if check.collision_free else "touches obstacles"
    ratio = planned.length / optimum if optimum else None
    against = (
        f"L* = {optimum:.1f} px at margin 0, length / L* = {ratio:.4f}"
        if optimum is not None and ratio is not None
        else "no polygons, so no L*"
    )
    print(
        f"optimal on {where}: {verdict} under the swarm's check, D = {planned.length:.1f} px "
        f"({planned.length * resolution:.2f} m) at margin {margin:g} px; {against}; "
        f"{wall_ms:.2f} ms"
    )
    if args.json:
        record: dict[str, Any] = {
            "source": source,
            "method": "optimal",
            "safety_width_px": problem.safety_width,
            "margin_px": margin,
            "computed_on": "polygons" if spec is not None else "bitmap",
            "path": path.tolist(),
            "path_m": (path * resolution).tolist(),
            "length": planned.length,
            "length_m": planned.length * resolution,
            "collision_free": check.collision_free,
            "fitness": check.fitness,
            "optimal_length_px": optimum,
            "length_over_optimum": ratio,
            "wall_ms": wall_ms,
            "graph_nodes": planned.graph_nodes,
            "graph_edges": planned.graph_edges,
        }
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(record, indent=2))
        print(f"result: {args.json}")
    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        from hpso_cpp.plot import plot_path

        axes = plot_path(
            problem,
            path,
            collision_free=check.collision_free,
            title=f"optimal: D = {planned.length:.0f} px"
            + (f" (L* = {optimum:.0f} px)" if optimum is not None else ""),
            label="exact shortest path",
        )
        _save_figure(axes.figure, args.plot, args.dpi, "plan")
    if args.convergence or args.curve:
        print("--convergence and --curve need a swarm; the optimal planner has none")
    return 0 if check.collision_free else 1


def _add_corridor_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--corridor",
        action="store_true",
        help="not in the paper: seed the swarm with the corridor search (a global grid search "
        "on the distance map) and refine its path as well; with --iterations 0 --particles 1 "
        "--restarts 0 --refine the search and the refinement plan alone",
    )
    parser.add_argument(
        "--corridor-cell",
        type=int,
        default=_core.CorridorConfig().cell,
        help="cell side of the corridor search, pixels (default 0: a third of the robot's "
        "safety radius, rounded down: 6 px for the adult robot at 1 cm/px, 4 px for the kid)",
    )
    parser.add_argument(
        "--corridor-spread",
        type=float,
        default=_core.PlannerConfig().corridor_spread,
        metavar="PX",
        help="with --corridor, start the other particles this many pixels (standard "
        "deviation) around the corridor's path instead of at random (default 0: at random)",
    )


def _corridor_settings(args: argparse.Namespace) -> dict[str, Any]:
    """PlannerConfig keywords of --corridor, --corridor-cell and --corridor-spread (the
    config's ValueError for a bad value)."""
    return {
        "corridor_seed": bool(args.corridor),
        "corridor": _core.CorridorConfig(cell=args.corridor_cell),
        "corridor_spread": args.corridor_spread,
    }


def _command_plan(args: argparse.Namespace) -> int:
    from hpso_cpp.planning import as_method, context, plan, result_to_dict

    if args.method.strip().lower() == "optimal":
        return _command_plan_optimal(args)
    method = as_method(args.method)  # a bad name fails before the field is computed
    config = _core.PlannerConfig(
        particles=args.particles,
        vertices=args.vertices,
        iterations=args.iterations,
        max_restarts=args.restarts,
        time_budget_ms=args.time_budget_ms,
        fuzzy=_core.FuzzyConfig(w_big=args.w_big),
        stall_iterations=args.stall,
        refine=args.refine,
        **_corridor_settings(args),
    )
    if args.convergence:
        config.snapshot_iterations = default_snapshot_iterations(config.iterations)
    problem, source = load_problem(args)
    started = time.perf_counter()
    planning_context = context(problem, _field_config(args))
    field_ms = (time.perf_counter() - started) * 1e3
    result = plan(planning_context, config, method, args.seed)

    resolution = problem.map.resolution
    m = problem.map
    print(
        f"map: {source}: {m.height} x {m.width} px at {resolution:g} m/px, "
        f"w = {problem.safety_width:g} px; potential field {field_ms:.1f} ms"
    )
    verdict = "collision free" if result.collision_free else "touches obstacles"
    print(
        f"{result.method.label}: {result.status.label} ({verdict}), fitness "
        f"{result.fitness:.3f}, T = {result.touch:g}, D = {result.length:.1f} px "
        f"({result.length * resolution:.2f} m)"
    )
    print(
        f"  {result.iterations} iterations, {result.restarts} "
        f"restart{'' if result.restarts == 1 else 's'}, "
        f"{result.evaluations} evaluations, {result.wall_ms:.1f} ms, seed {result.seed}"
    )
    if config.corridor_seed:
        search = result.corridor_stats
        seeded = "seeded the swarm" if result.corridor_seeded else "too many vertices to seed"
        found = f"{search.length:.1f} px, {seeded}" if search.found else "no corridor on the grid"
        print(
            f"  corridor search ({search.cell} px cells): {found}; "
            f"{search.expanded} cells expanded, {result.corridor_ms:.2f} ms"
        )
    if result.unrefined_path.shape[0] >= 2:
        stats = result.refine_stats
        print(
            f"  refinement: {result.unrefined_length:.1f} px -> {result.length:.1f} px, "
            f"{stats.vertices_before} -> {stats.vertices_after} vertices, "
            f"{stats.segment_checks} segment checks, {result.refine_ms:.2f} ms"
        )
    field = _plan_field(args)
    spec = _spec_of(field)
    optimum = _optimum_length(spec, resolution)
    references: dict[str, float | None] = {}
    if field is not None and optimum is not None:
        ratio = result.length / optimum if result.collision_free else None
        print(
            f"  exact optimum L* = {optimum:.1f} px"
            + (f"; length / L* = {ratio:.4f}" if ratio is not None else "")
        )
        references = _raster_bracket(field, spec, result, resolution)
        floor, safe = references["optimal_floor_px"], references["optimal_safe_px"]
        over_safe = references["length_over_safe"]
        bound = f"{floor:.1f} px (no free plan is shorter)" if floor is not None else "none"
        reachable = f"{safe:.1f} px (reachable)" if safe is not None else "none at that margin"
        print(
            f"  raster bracket: L*floor = {bound}, L*safe = {reachable}"
            + (f"; length / L*safe = {over_safe:.4f}" if over_safe is not None else "")
        )
        margin = references["polygon_clearance_margin_px"]
        if margin is not None:
            print(f"  clearance on the polygons beyond w/2: {margin:+.2f} px")
    if args.json:
        record: dict[str, Any] = {"source": source, "safety_width_px": problem.safety_width}
        record.update(result_to_dict(result, resolution))
        if optimum is not None:
            record["optimal_length_px"] = optimum
            record["length_over_optimum"] = (
                result.length / optimum if result.collision_free else None
            )
            record.update(references)
        record["config"] = {
            "particles": config.particles,
            "vertices": config.vertices,
            "iterations": config.iterations,
            "max_restarts": config.max_restarts,
            "time_budget_ms": config.time_budget_ms,
            "w_big": config.fuzzy.w_big,
            "repulsion": args.repulsion,
            "stall_iterations": config.stall_iterations,
            "refine": config.refine,
            "corridor_seed": config.corridor_seed,
            "corridor_cell": config.corridor.cell,
            "corridor_spread": config.corridor_spread,
        }
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(record, indent=2))
        print(f"result: {args.json}")
    if args.plot or args.convergence or args.curve:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from hpso_cpp.plot import plot_convergence, plot_learning_curve, plot_plan

        if args.plot:
            _save_figure(plot_plan(problem, result).figure, args.plot, args.dpi, "plan")
        if args.convergence:
            axes = plot_convergence(problem, result)
            _save_figure(axes[0].figure, args.convergence, args.dpi, "convergence")
        if args.curve:
            fitness_ax, _ = plot_learning_curve(result)
            _save_figure(fitness_ax.figure, args.curve, args.dpi, "learning curve")
        plt.close("all")
    return 0 if result.collision_free else 1


def _command_table5(args: argparse.Namespace) -> int:
    from hpso_cpp.evaluation import run_table5, select_rows, table5_maps

    rows = select_rows(args.rows)  # a bad name fails before any map is built
    presets = [p.strip() for p in args.presets.split(",") if p.strip()]
    try:
        maps = table5_maps(
            args.fields,
            presets,
            resolution=args.resolution,
            include_default=not args.no_default_field,
            first_seed=args.field_seed,
        )
    except RuntimeError as error:  # the generator gave up on a seed
        raise CliError(str(error)) from error
    overrides = {} if args.iterations is None else {"iterations": args.iterations}
    client = None
    executor = None
    if args.dask_scheduler:
        try:
            from dask import distributed
        except ImportError as error:
            raise CliError(
                "--dask-scheduler needs dask.distributed: pip install 'hpso_cpp[dask]'"
            ) from error
        dask_distributed: Any = distributed  # untyped
        client = dask_distributed.Client(args.dask_scheduler)
        executor = client.get_executor()
    try:
        result = run_table5(
            maps,
            rows,
            runs=args.runs,
            first_seed=args.seed,
            max_restarts=args.restarts,
            config_overrides=overrides,
            executor=executor,
            workers=args.workers,
            progress=not args.no_progress,
        )
    finally:
        if client is not None:
            client.close()
    written = result.write_all(args.out, dpi=args.dpi)
    print(result.markdown())
    print(
        f"{len(result.records)} runs ({len(rows)} rows x {len(maps)} maps x {args.runs} seeds) "
        f"in {result.settings['wall_s']:.1f} s wall; wrote "
        + ", ".join(str(path) for path in written.values())
    )
    return 0


def _validation_field(args: argparse.Namespace) -> Field:
    """The field ``hpso validate`` walks on: the built-in one or a field JSON. Bitmap maps are
    rejected: the PyBullet world needs the obstacles' polygons and heights."""
    field = load_field(args)
    if field is None:
        raise CliError(
            "validate needs a field description with obstacle polygons (JSON, e.g. from "
            "'hpso field --random SEED --save-field FILE'); bitmap maps are not supported"
        )
    return field


def _command_validate_vision(args: argparse.Namespace, field: Field, preset: str, seed: int) -> int:
    """``hpso validate --vision``: the closed loop next to ground-truth-map validation."""
    from hpso_cpp.walking.loop import LoopConfig
    from hpso_cpp.walking.vision_batch import compare_validation

    planner_config = _core.PlannerConfig(
        refine=args.refine, stall_iterations=args.stall, **_corridor_settings(args)
    )
    mode = "oracle" if args.oracle else "camera"
    loop = LoopConfig(  # the oracle refuses the camera's realism knobs (ValueError)
        perception=mode,
        replan_every=args.replan_every,
        resolution=args.resolution,
        planner=args.planner,
        planner_config=planner_config,
        localisation=args.localisation,
        noise_sigma=args.noise,
        lighting_gain=args.lighting,
        pitch_error_deg=args.pitch_error,
    )
    side = compare_validation(
        field,
        [(f"{mode} loop", loop)],
        args.trials,
        preset=preset,
        first_seed=seed,
        planner=args.planner,
        planner_config=planner_config,
        localisation=args.localisation,
        resolution=args.resolution,
        workers=args.workers,
        progress=not args.no_progress,
    )
    print(
        f"field '{field.name}': {args.trials} trials from seed {seed} ({preset} humanoid, "
        f"{args.localisation} localisation, kinematic); {mode} loop re-plans every "
        f"{args.replan_every} steps"
    )
    print(side.table())
    batch = side.loops[0][1]
    print(batch.report())
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(side.to_dict(), indent=2))
        print(f"result: {args.json}")
    return 0 if batch.success_rate >= args.min_success else 1


def _command_validate(args: argparse.Namespace) -> int:
    from hpso_cpp.walking.batch import validate_plan

    field = _validation_field(args)
    preset = args.preset
    if preset is None:
        preset = "kid" if field.safety_width < 0.3 else "adult"
    seed = args.seed if args.seed is not None else int(np.random.default_rng().integers(2**31))
    if args.vision and args.navigator:
        from hpso_cpp.walking.navigator_cli import validate_navigator

        return validate_navigator(args, field, preset, seed)
    if args.vision:
        return _command_validate_vision(args, field, preset, seed)
    validation = validate_plan(
        field,
        planner=args.planner,
        config=_core.PlannerConfig(
            refine=args.refine, stall_iterations=args.stall, **_corridor_settings(args)
        ),
        trials=args.trials,
        preset=preset,
        seed=seed,
        localisation=args.localisation,
        workers=args.workers,
        resolution=args.resolution,
        progress=not args.no_progress,
    )
    result = validation.plan
    verdict = "collision free" if result.collision_free else "touches obstacles"
    print(
        f"field '{field.name}': {result.method.label} plan ({verdict}), "
        f"{result.length * args.resolution:.2f} m, seed {seed}; walking {args.trials} trials "
        f"({preset} humanoid, {args.localisation} localisation, kinematic)"
    )
    print(validation.batch.report())
    if args.json:
        Path(args.json).parent.mkdir(parents=True, exist_ok=True)
        Path(args.json).write_text(json.dumps(validation.to_dict(), indent=2))
        print(f"result: {args.json}")
    if args.gif or args.frames:
        from hpso_cpp.walking.render import render_trial
        from hpso_cpp.walking.trial import WalkingSession

        with WalkingSession(field, preset, visuals=True) as session:
            written = render_trial(
                session,
                validation.path_m,
                seed=seed,
                localisation=args.localisation,
                frames_dir=args.frames,
                gif=args.gif,
            )
        for frame in written["frames"]:
            print(f"frame: {frame}")
        if written["gif"]:
            print(
                f"animation: {written['gif']} ({written['gif_frames']} frames, trial seed {seed})"
            )
    required = args.min_success
    return 0 if result.collision_free and validation.batch.success_rate >= required else 1


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hpso", description="H-PSO path planning for humanoid obstacle runs."
    )
    sub = parser.add_subparsers(dest="command", required=True)

    field = sub.add_parser(
        "field",
        help="analyse a field: obstacles, distance map, potential "
        "field; writes a figure and a summary",
    )
    _add_map_arguments(field)
    field.add_argument("--out", default=None, help="figure file (PNG, PDF, ...)")
    field.add_argument("--json", default=None, help="write the summary as JSON to this file")
    field.add_argument("--repulsion", choices=("boundary", "centroid"), default="boundary")
    field.add_argument("--quiver-step", type=int, default=15, help="pixels between arrows")
    field.add_argument("--dpi", type=int, default=110)
    field.add_argument(
        "--random",
        type=int,
        default=None,
        metavar="SEED",
        help="analyse a random FIRA field drawn from this seed instead of a map",
    )
    field.add_argument(
        "--preset",
        choices=("adult", "kid"),
        default=None,
        help="size class of the --random field (default adult)",
    )
    field.add_argument(
        "--gate-only",
        action="store_true",
        help="--random: the only corridor of the rules' width S leads under the gate",
    )
    field.add_argument(
        "--save-field",
        default=None,
        metavar="JSON",
        help="write the field description (the --random field, else the built-in one)",
    )
    field.set_defaults(handler=_command_field)

    score = sub.add_parser(
        "score",
        help="score a path (JSON [[x, y], ...] or CSV x,y rows, pixels) with the planner's fitness",
    )
    score.add_argument("path_file")
    _add_map_arguments(score)
    score.add_argument("--json", action="store_true", help="print the result as JSON")
    score.set_defaults(handler=_command_score)

    defaults = _core.PlannerConfig()
    methods = ", ".join(m.label for m in _core.all_methods())
    plan = sub.add_parser(
        "plan",
        help="plan a path with H-PSO or a baseline; prints a summary, writes JSON and figures "
        "(exit status 1 when the best path is not collision free)",
    )
    _add_map_arguments(plan)
    plan.add_argument(
        "--method",
        default="h-pso",
        help=f"one of {methods}, or optimal (the exact shortest path: on the polygons of the "
        "built-in field or a field JSON, else on the bitmap's obstacle outlines) (default h-pso)",
    )
    plan.add_argument("--seed", type=int, default=None, help="random seed (default: drawn)")
    plan.add_argument("--iterations", type=int, default=defaults.iterations, help="E per attempt")
    plan.add_argument("--particles", type=int, default=defaults.particles, help="M")
    plan.add_argument(
        "--vertices", type=int, default=defaults.vertices, help="N, start and end included"
    )
    plan.add_argument(
        "--restarts",
        type=int,
        default=defaults.max_restarts,
        help="fresh swarms allowed after the first",
    )
    plan.add_argument(
        "--w-big", type=float, default=defaults.fuzzy.w_big, help="the fuzzy output w_B"
    )
    plan.add_argument(
        "--time-budget-ms", type=float, default=defaults.time_budget_ms, help="0: none"
    )
    plan.add_argument(
        "--refine",
        action="store_true",
        help="not in the paper: pull the best path taut with the refinement stage",
    )
    plan.add_argument(
        "--stall",
        type=int,
        default=defaults.stall_iterations,
        help="not in the paper: end an attempt once its collision-free best has not improved "
        "for this many iterations (default 0: run all E)",
    )
    _add_corridor_arguments(plan)
    plan.add_argument("--repulsion", choices=("boundary", "centroid"), default="boundary")
    plan.add_argument("--json", default=None, help="write the result as JSON to this file")
    plan.add_argument("--plot", default=None, help="figure of the path and its safety band")
    plan.add_argument(
        "--convergence",
        default=None,
        help="figure of the swarm at iterations 0, 5, 20 and E",
    )
    plan.add_argument("--curve", default=None, help="figure of fitness and W_field per iteration")
    plan.add_argument("--dpi", type=int, default=110)
    plan.set_defaults(handler=_command_plan)

    table5 = sub.add_parser(
        "table5",
        help="reproduce the paper's Table 5: every planner, many seeded runs per map, on the "
        "default field and generated FIRA fields; writes CSV, JSON, Markdown and figures",
    )
    table5.add_argument("--runs", type=int, default=100, help="seeded runs per row and map")
    table5.add_argument(
        "--fields", type=int, default=4, help="generated fields per preset (besides the default)"
    )
    table5.add_argument(
        "--presets", default="adult,kid", help="comma-separated size classes of generated fields"
    )
    table5.add_argument(
        "--rows",
        default="all",
        help="'all' (the paper's rows and h-pso+refine), 'paper', or comma-separated methods "
        "(h-pso selects its five w_B rows) or rows such as h-pso@0.8",
    )
    table5.add_argument(
        "--workers", type=int, default=0, help="local processes; 0: one per core, 1: no pool"
    )
    table5.add_argument("--out", default="out/table5", help="directory for the outputs")
    table5.add_argument(
        "--restarts", type=int, default=0, help="fresh swarms allowed after the first (paper: 0)"
    )
    table5.add_argument(
        "--iterations", type=int, default=None, help=f"E (default {defaults.iterations})"
    )
    table5.add_argument("--seed", type=int, default=1, help="first planner seed")
    table5.add_argument("--field-seed", type=int, default=1, help="seed of the first field")
    table5.add_argument("--resolution", type=float, default=0.01, help="metres per pixel")
    table5.add_argument("--no-default-field", action="store_true", help="only the generated fields")
    table5.add_argument(
        "--dask-scheduler",
        default=None,
        metavar="ADDRESS",
        help="run the tasks on a Dask cluster (e.g. tcp://host:8786) instead of local processes",
    )
    table5.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    table5.add_argument("--dpi", type=int, default=110)
    table5.set_defaults(handler=_command_table5)

    validate = sub.add_parser(
        "validate",
        help="plan on a field and walk the path with a kinematic PyBullet humanoid in seeded "
        "trials (exit status 1 when the plan touches obstacles or fewer trials than "
        "--min-success succeed)",
    )
    validate.add_argument(
        "map",
        nargs="?",
        default=None,
        help="field JSON (hpso field --save-field); default: the built-in FIRA adult field",
    )
    validate.add_argument("--planner", default="h-pso", help=f"one of {methods} (default h-pso)")
    validate.add_argument(
        "--refine",
        action="store_true",
        help="not in the paper: walk the plan pulled taut by the refinement stage",
    )
    validate.add_argument(
        "--stall",
        type=int,
        default=0,
        help="not in the paper: end a planner attempt after this many iterations without "
        "improvement (0: run all E)",
    )
    _add_corridor_arguments(validate)
    validate.add_argument("--trials", type=int, default=100, help="walking trials (seeds)")
    validate.add_argument(
        "--localisation", choices=("truth", "odometry"), default="truth",
        help="pose the follower steers by: the true pose or dead reckoning",
    )  # fmt: skip
    validate.add_argument(
        "--seed", type=int, default=None,
        help="planner seed and first trial seed (default: drawn and printed)",
    )  # fmt: skip
    validate.add_argument(
        "--preset", choices=("adult", "kid"), default=None,
        help="robot size (default: kid when the field's safety width is below 0.30 m)",
    )  # fmt: skip
    validate.add_argument(
        "--workers", type=int, default=0, help="processes; 0: one per core, 1: no pool"
    )
    validate.add_argument("--resolution", type=float, default=0.01, help="planning m/px")
    validate.add_argument(
        "--min-success", type=float, default=1.0,
        help="success rate below which the exit status is 1 (default 1.0: every trial)",
    )  # fmt: skip
    validate.add_argument("--json", default=None, help="write plan, summary and trials as JSON")
    validate.add_argument("--gif", default=None, help="animated GIF of the first trial")
    validate.add_argument(
        "--frames",
        default=None,
        metavar="DIR",
        help="overhead/oblique/head PNGs of the first trial",
    )
    validate.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    vision = validate.add_argument_group(
        "closed loop (--vision): see, map, re-plan and walk, next to ground-truth validation"
    )
    vision.add_argument(
        "--vision", action="store_true",
        help="re-plan from the robot's head camera as it walks; prints the side-by-side table",
    )  # fmt: skip
    vision.add_argument(
        "--replan-every", type=int, default=5, metavar="K",
        help="re-plan every K steps (0: only when a map change blocks the path; default 5)",
    )  # fmt: skip
    vision.add_argument("--noise", type=float, default=0.0, help="image noise sigma, grey levels")
    vision.add_argument("--lighting", type=float, default=1.0, help="lighting gain (1: none)")
    vision.add_argument(
        "--pitch-error", type=float, default=0.0, metavar="DEG", help="camera pitch error"
    )
    vision.add_argument(
        "--oracle", action="store_true",
        help="perfect perception: the true field inside the camera's view footprint",
    )  # fmt: skip
    from hpso_cpp.walking.navigator_cli import add_navigator_arguments

    add_navigator_arguments(vision)
    validate.set_defaults(handler=_command_validate)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Runs the command line; returns the exit status (0 ok, 1 no collision-free path found by
    ``plan`` or ``validate``, or fewer walking trials than ``--min-success`` succeeded, 2 bad
    input)."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.handler(args))
    except (CliError, ValueError, TypeError, FileNotFoundError) as error:
        print(f"hpso {args.command}: error: {error}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
