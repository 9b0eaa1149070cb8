"""``hpso field``, ``hpso score`` and ``hpso plan``: one map, one result, printed."""

from __future__ import annotations

import argparse
import json
import logging
import math
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from hpso_cpp import _core, _runner

if TYPE_CHECKING:
    from hpso_cpp.commands.common import Request
    from hpso_cpp.fields import Field
    from hpso_cpp.frames import MapFrame

from hpso_cpp.commands.common import (
    CliError,
    _field_config,
    _map_record,
    _obstacle_classes,
    _random_field_problem,
    _save_figure,
    _single_path_figures,
    _write_json,
    _write_path_files,
    default_snapshot_iterations,
    load_problem,
    load_request,
)
from hpso_cpp.commands.peers_plan import check_time_budget, command_plan_ompl, ompl_method

_log = logging.getLogger(__name__)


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
        problem, source, field = _random_field_problem(args)
    from hpso_cpp.frames import MapFrame

    analysis = analyse(problem, _field_config(args))
    summary = analysis.summary()
    summary["source"] = source
    frame = MapFrame.of_map(problem.map)
    summary["frame"] = frame.to_dict()
    area_m2 = problem.map.resolution**2
    for entry in summary["obstacles"]:
        entry["centroid_m"] = frame.to_world(entry["centroid_px"]).tolist()
        entry["area_m2"] = entry["area_px"] * area_m2
    if args.random is not None:
        summary["generator"] = {
            "seed": args.random,
            "preset": args.preset or "adult",
            "gate_only": args.gate_only,
        }
    m = problem.map
    print(
        f"map: {source}: {m.height} x {m.width} px at {m.resolution:g} m/px, "
        f"{len(m.obstacles)} obstacles ({summary['obstacle_fraction']:.1%} of the pixels)"
    )
    unit = "px" if args.pixels else "m"
    for o in summary["obstacles"]:
        cx, cy = o["centroid_px"] if args.pixels else o["centroid_m"]
        area = f"{o['area_px']:>7} px" if args.pixels else f"{o['area_m2']:8.4f} m^2"
        print(
            f"  obstacle {o['label']:>3}: area {area}, centroid ({cx:7.2f}, {cy:7.2f}) {unit}, "
            f"q = {o['charge_q']:.3f}"
        )
    print(
        f"potential field ({args.repulsion} repulsion): "
        f"{summary['seconds']['potential_field'] * 1e3:.1f} ms"
    )
    if args.json:
        from hpso_cpp.planning import config_to_dict
        from hpso_cpp.provenance import provenance

        record = {
            "provenance": provenance(args.random),
            "field_config": config_to_dict(_field_config(args)),
        }
        _write_json(args.json, record | summary, "summary")
    if args.save_field:
        if field is None:
            from hpso_cpp.fields import default_field

            field = default_field()
        _write_json(args.save_field, field.to_json(indent=2), "field description")
    if args.out:
        import matplotlib

        matplotlib.use("Agg")
        from hpso_cpp.plot import field_figure

        args._figure_field = field
        fig = field_figure(
            analysis,
            step=args.quiver_step,
            units="px" if args.pixels else "m",
            classes=_obstacle_classes(args, problem),
        )
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        fig.savefig(args.out, dpi=args.dpi)
        print(f"figure: {args.out}")
    return 0


def _command_score(args: argparse.Namespace) -> int:
    """``hpso score PATH [MAP]``: the planner's fitness, length and clearance of a path read
    in metres in the map's frame (pixels with --pixels), on the map as ``plan`` reads it."""
    from hpso_cpp import measures
    from hpso_cpp.path_export import read_path
    from hpso_cpp.planning import config_to_dict
    from hpso_cpp.problems import path_fitness
    from hpso_cpp.provenance import provenance

    request = load_request(args)
    problem, frame = request.problem, request.frame
    units = "px" if args.pixels else "m"
    read = read_path(args.path_file, units=units)
    _check_path_frame(args.path_file, read.frame, frame)
    path = _path_on_map(
        read.points if args.pixels else frame.to_pixels(read.points), frame, args.pixels
    )
    result = path_fitness(problem, path)
    s = problem.map.resolution
    clearance = measures.path_clearance(problem.map, path)
    half = 0.5 * problem.safety_width
    record: dict[str, Any] = {
        "provenance": provenance(),
        "fitness_config": config_to_dict(_core.FitnessConfig()),
        "source": request.source,
        "frame": frame.to_dict(),
        "path_units": units,
        "path_layout": read.layout,
        "vertices": int(path.shape[0]),
        "fitness": result.fitness,
        "touch": result.touch,
        "collision_free": result.collision_free,
        "length_m": result.length * s,
        "safety_width_m": problem.safety_width * s,
        "margin_m": args.margin,
        "edge": args.edge,
        "clearance_m": clearance * s if math.isfinite(clearance) else None,
        "clearance_beyond_half_width_m": (clearance - half) * s
        if math.isfinite(clearance)
        else None,
    }
    record.update(_end_offsets(args, problem, path, s))
    if args.pixels:
        record.update(
            {
                "length_px": result.length,
                "safety_width_px": problem.safety_width,
                "clearance_px": clearance if math.isfinite(clearance) else None,
            }
        )
    if args.json:
        print(json.dumps(record, indent=2))
        return 0
    verdict = "collision free" if result.collision_free else "touches obstacles"
    near = (
        "no obstacle on the map"
        if record["clearance_m"] is None
        else f"clearance {record['clearance_m']:.3f} m "
        f"({record['clearance_beyond_half_width_m']:+.4f} m beyond w/2)"
    )
    pixels = f" ({result.length:.1f} px, w = {problem.safety_width:g} px)" if args.pixels else ""
    print(
        f"{args.path_file} on {record['source']}: {verdict}; fitness {result.fitness:.3f}, "
        f"T = {result.touch:g}, length {record['length_m']:.3f} m, w = "
        f"{record['safety_width_m']:.3f} m{pixels}; {near}"
    )
    for end, name in (("start", "start"), ("finish", request.goal_name)):
        offset = record.get(f"{end}_offset_m")
        if offset is not None:
            print(
                f"  the path's {'first' if end == 'start' else 'last'} vertex is "
                f"{offset:.3f} m from the {name}"
            )
    return 0


#: Vertices this close to the map's cells (pixels) count as on it: the six decimals of a
#: path file in metres round a vertex on an edge cell's centre by up to 1e-6 m.
_ON_MAP_TOLERANCE_PX = 1e-3


def _path_on_map(path_px: Any, frame: MapFrame, pixels: bool) -> Any:
    """The path's vertices (pixels), each checked to lie on the map's cell centres within
    :data:`_ON_MAP_TOLERANCE_PX` (a RequestError naming it in metres, or in pixels when the
    path was given in pixels, otherwise) and those within the tolerance put on the edge
    cells' centres."""
    from hpso_cpp.reachability import RequestError, check_on_map

    points = np.asarray(path_px, dtype=np.float64)
    upper = np.array([frame.width - 1.0, frame.height - 1.0])
    close = np.clip(points, 0.0, upper)
    for index, (point, nearest) in enumerate(zip(points, close)):
        if np.abs(point - nearest).max() <= _ON_MAP_TOLERANCE_PX:
            continue
        if pixels:
            raise RequestError(
                f"path vertex {index} ({point[0]:g}, {point[1]:g}) px lies off the map, whose "
                f"cell centres span columns 0 .. {frame.width - 1} and rows 0 .. "
                f"{frame.height - 1}"
            )
        check_on_map(f"path vertex {index}", point, frame)
    return close


def _check_path_frame(file: str, stated: dict[str, Any] | None, frame: MapFrame) -> None:
    """CliError when the path file names another frame than the map's: a nav_msgs/Path's
    ``frame_id``, or a record's resolution, origin or size."""
    if stated is None:
        return
    frame_id = stated.get("frame_id")
    if frame_id is not None and frame_id != frame.frame_id:
        raise CliError(f"{file} is in frame {frame_id!r}, the map's frame is {frame.frame_id!r}")
    mine = frame.to_dict()
    for key in ("resolution", "origin", "size_px"):
        if key in stated and not np.allclose(
            np.asarray(stated[key], dtype=np.float64), np.asarray(mine[key], dtype=np.float64)
        ):
            raise CliError(
                f"{file} was planned on another map: its frame's {key} is {stated[key]}, this "
                f"map's {mine[key]} (score it on the map it was planned on)"
            )


def _end_offsets(
    args: argparse.Namespace, problem: _core.Problem, path: Any, resolution: float
) -> dict[str, float]:
    """How far (metres) the path's first vertex lies from the start and its last from the
    finish segment, when the map (a FIRA field) or the options name them."""
    fira = args.map is None or Path(args.map).suffix.lower() == ".json"
    offsets: dict[str, float] = {}
    if fira or args.start is not None:
        offsets["start_offset_m"] = _to_segment(path[0], problem.start) * resolution
    if fira or args.goal is not None or args.finish is not None:
        offsets["finish_offset_m"] = _to_segment(path[-1], problem.finish) * resolution
    return offsets


def _to_segment(point: Any, segment: _core.Segment) -> float:
    """The distance from a point to a segment (pixels)."""
    a = np.asarray(segment.a, dtype=np.float64)
    b = np.asarray(segment.b, dtype=np.float64)
    direction = b - a
    length2 = float(direction @ direction)
    t = 0.0 if length2 == 0.0 else float(np.clip((point - a) @ direction / length2, 0.0, 1.0))
    return float(np.hypot(*(point - (a + t * direction))))


def optimal_record(
    problem: _core.Problem,
    field: Field | None,
    frame: MapFrame,
    planned: _core.OptimalPath,
    margin: float,
    wall_ms: float,
) -> dict[str, Any]:
    """The JSON record of an exact shortest path (``measures.shortest_path``) on ``problem``:
    where it was computed, the path in pixels and in the map's frame, and the swarm's verdict
    on it."""
    from hpso_cpp.problems import path_fitness

    path = np.asarray(planned.points)
    check = path_fitness(problem, path)
    return {
        "method": "optimal",
        "computed_on": "polygons" if field is not None else "bitmap",
        "margin_px": margin,
        "path": path.tolist(),
        "path_m": frame.to_world(path).tolist(),
        "frame": frame.to_dict(),
        "length": planned.length,
        "length_m": planned.length * problem.map.resolution,
        "collision_free": check.collision_free,
        "fitness": check.fitness,
        "wall_ms": wall_ms,
        "graph_nodes": planned.graph_nodes,
        "graph_edges": planned.graph_edges,
    }


def _command_plan_optimal(args: argparse.Namespace) -> int:
    """``hpso plan --method optimal``: the exact shortest path with clearance. On a field with
    polygons (the built-in field, a field JSON) it is computed on the polygons at the raster's
    safe margin, so that the swarm's own check passes it; on a bitmap map (an image, a ROS
    map) on the outlines of the bitmap's obstacles."""
    from hpso_cpp import measures

    request = checked_request(args)
    problem, source, field = request.problem, request.source, request.field
    resolution = problem.map.resolution
    started = time.perf_counter()
    planned, margin = measures.shortest_path(problem, field)
    wall_ms = (time.perf_counter() - started) * 1e3
    where = "the polygons" if field is not None else "the bitmap's obstacle outlines"
    optimum = (
        measures.feasible_length(measures.optimum(field.spec(), resolution)) if field else None
    )
    print(
        f"map: {source}: {problem.map.height} x {problem.map.width} px at {resolution:g} m/px, "
        f"w = {problem.safety_width:g} px"
    )
    if not planned.feasible:
        print(
            f"optimal on {where}: no path keeps the clearance w/2 = "
            f"{0.5 * problem.safety_width * resolution:.3f} m (+ {margin:g} px) from the "
            "obstacles (infeasible)"
        )
        return 1
    path = np.asarray(planned.points)
    planned_record = optimal_record(problem, field, request.frame, planned, margin, wall_ms)
    verdict = "collision free" if planned_record["collision_free"] else "touches obstacles"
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
        from hpso_cpp.provenance import provenance

        record: dict[str, Any] = {
            "provenance": provenance(),
            "source": source,
            "safety_width_px": problem.safety_width,
        }
        record.update(planned_record)
        record.update({"optimal_length_px": optimum, "length_over_optimum": ratio})
        record.update(_map_record(args, problem))
        _write_json(args.json, record, "result")
    _write_path_files(args, request.frame, path)
    from hpso_cpp.plot.maps import length_label

    units = "px" if args.pixels else "m"
    _single_path_figures(
        args,
        problem,
        path,
        collision_free=bool(planned_record["collision_free"]),
        title=f"optimal: {length_label(planned.length, resolution, units)}"
        + (f" ({length_label(optimum, resolution, units, 'L*')})" if optimum else ""),
        label="exact shortest path",
        planner="optimal",
    )
    return 0 if planned_record["collision_free"] else 1


def _command_plan(args: argparse.Namespace) -> int:
    from hpso_cpp import _checks, measures
    from hpso_cpp.commands.config_file import plan_settings, settings_to_dict, to_toml
    from hpso_cpp.planning import as_method, config_to_dict, result_to_dict
    from hpso_cpp.provenance import provenance

    settings = plan_settings(args, getattr(args, "given", None) if args.config else None)
    args = settings.apply(args)  # the map options and the OMPL budget, file then options
    if args.print_config:
        values = settings_to_dict(settings)
        print(to_toml(values) if args.print_config == "toml" else json.dumps(values, indent=2))
        return 0
    planner = ompl_method(settings.method)
    check_time_budget(args, planner)
    if settings.method.strip().lower() == "optimal":
        return _command_plan_optimal(args)
    if planner is not None:
        return command_plan_ompl(args, planner, settings.seed)
    method = as_method(settings.method)  # a bad name fails before the field is computed
    config = settings.planner
    # The learning curve draws the history, the convergence figure finds the attempt of the
    # best path in it, and the JSON record holds it, unless the config file turns it off.
    drawn = [name for name in ("curve", "convergence") if getattr(args, name)]
    if settings.history_given and not config.record_history:
        if drawn:
            raise CliError(
                " and ".join(f"--{name}" for name in drawn)
                + " cannot be drawn: the config file turns the per-iteration history off "
                "(record_history = false); set it to true or leave it out"
            )
    elif args.json or drawn:
        config.record_history = True
    if args.convergence:
        config.snapshot_iterations = default_snapshot_iterations(config.iterations)
    seed = _checks.draw_seed(settings.seed)
    request, planning_context = checked_context(args, settings.field, settings.fitness)
    problem, source, field = request.problem, request.source, request.field
    started = time.perf_counter()
    _ = planning_context.field  # the lazy context's field: computed once the request passed
    field_ms = (time.perf_counter() - started) * 1e3
    _log.info("potential field: %.1f ms", field_ms)
    result = _plan_reporting(planning_context, config, method, seed)
    resolution = problem.map.resolution
    m = problem.map
    print(
        f"map: {source}: {m.height} x {m.width} px at {resolution:g} m/px, "
        f"w = {problem.safety_width:g} px; potential field {field_ms:.1f} ms"
    )
    _print_plan(result, config, resolution)
    if not result.collision_free and not config.corridor_seed:
        print(
            "  start and goal are joined by cells clear of about w/2 (the reachability check), "
            "but the swarm found no collision-free path; the corridor search seeds it with "
            "one (--corridor --refine), and --method optimal gives the exact shortest path"
        )
    references: dict[str, float | None] = {}
    if field is not None:
        references = measures.plan_references(field, field.spec(), result, resolution)
        optimum = references["optimal_length_px"]
        if optimum is None:  # no L*: no references at all
            references = {}
        else:
            _print_references(optimum, references, result.collision_free, args.verbose)
    if args.json:
        record: dict[str, Any] = {
            "provenance": provenance(seed),
            "source": source,
            "safety_width_px": problem.safety_width,
        }
        record.update(result_to_dict(result, request.frame))
        record.update(references)
        record["planner_config"] = config_to_dict(config)
        record["field_config"] = config_to_dict(settings.field)
        record["fitness_config"] = config_to_dict(settings.fitness)
        record.update(_map_record(args, problem))
        _write_json(args.json, record, "result")
    _write_path_files(args, request.frame, result.path)
    if args.plot or args.convergence or args.curve:
        _plan_figures(args, problem, result, settings.fitness)
    return 0 if result.collision_free else 1


def checked_request(args: argparse.Namespace) -> Request:
    """The request of ``hpso plan``, its start and goal checked before any planning
    (:func:`hpso_cpp.reachability.check_request`: RequestError, a ValueError, for a start or
    goal off the map or too close to an obstacle; NoWay when no path can exist), and a line
    naming them in metres."""
    return _checked(args, None)[0]


def checked_context(
    args: argparse.Namespace,
    field_config: _core.FieldConfig | None = None,
    fitness_config: _core.FitnessConfig | None = None,
) -> tuple[Request, _core.PlanningContext]:
    """:func:`checked_request` with the planning context its plans use, built after the
    checks of the start and goal (:func:`~hpso_cpp.reachability.check_endpoints`) and before
    the reachability verdict, which is then the context's own
    (:func:`~hpso_cpp.reachability.check_way`): computed once, and the plans reuse it. The
    context is lazy, so a request refused for want of a way never computes the potential
    field; the first plan that needs the field, or a read of ``context.field``, does."""
    from hpso_cpp.planning import context

    request, planning_context = _checked(
        args, lambda problem: context(problem, field_config, fitness_config, lazy_field=True)
    )
    assert planning_context is not None
    return request, planning_context


def _checked(
    args: argparse.Namespace,
    build: Callable[[_core.Problem], _core.PlanningContext] | None,
) -> tuple[Request, _core.PlanningContext | None]:
    """The request's checks, with the context ``build`` makes (None: no context) between the
    ends' checks and the reachability verdict, and the line naming start and goal."""
    from hpso_cpp.reachability import check_endpoints, check_way

    request = load_request(args, need_endpoints=True)
    problem, frame = request.problem, request.frame
    started = time.perf_counter()
    check_endpoints(problem, frame, unknown=request.unknown, goal_name=request.goal_name)
    checked_ms = (time.perf_counter() - started) * 1e3
    planning_context = None
    if build is not None:
        started = time.perf_counter()
        planning_context = build(problem)
        _log.info("fitness evaluator: %.1f ms", (time.perf_counter() - started) * 1e3)
    started = time.perf_counter()
    check_way(
        problem if planning_context is None else planning_context,
        frame,
        goal_name=request.goal_name,
    )
    checked_ms += (time.perf_counter() - started) * 1e3
    _log.info("request checked in %.1f ms", checked_ms)
    start = frame.to_world(problem.start.a)
    a, b = frame.to_world(problem.finish.a), frame.to_world(problem.finish.b)
    goal = (
        f"({a[0]:.3f}, {a[1]:.3f})"
        if np.array_equal(a, b)
        else f"({a[0]:.3f}, {a[1]:.3f}) .. ({b[0]:.3f}, {b[1]:.3f})"
    )
    print(
        f"frame '{frame.frame_id}' (origin {tuple(round(v, 4) for v in frame.origin)}): start "
        f"({start[0]:.3f}, {start[1]:.3f}) m, {request.goal_name} {goal} m; beyond the edge: "
        f"{args.edge}"
    )
    return request, planning_context


#: A plan whose iteration budget is above this shows a progress bar (on a terminal).
LONG_PLAN_ITERATIONS = 5000


def _plan_reporting(
    planning_context: _core.PlanningContext,
    config: _core.PlannerConfig,
    method: _core.Method,
    seed: int,
) -> _core.PlanResult:
    """:func:`hpso_cpp.planning.plan`; a long plan draws a progress bar of its iterations on
    stderr when that is a terminal (fed by the core's progress callback) and logs its
    budget and time."""
    from hpso_cpp.planning import plan

    budget = config.iterations * (config.max_restarts + 1)
    if budget <= LONG_PLAN_ITERATIONS:
        return plan(planning_context, config, method, seed)
    _log.info(
        "planning: up to %d iterations (%d per attempt, %d attempts) of %d particles",
        budget, config.iterations, config.max_restarts + 1, config.particles,
    )  # fmt: skip
    started = time.perf_counter()
    quiet = logging.getLogger("hpso_cpp").getEffectiveLevel() > logging.WARNING
    with _runner.progress_bar(budget, label="plan", enabled=not quiet) as bar:

        def advance(where: _core.PlanProgress) -> None:
            bar.update(where.attempt * where.iterations + where.iteration - bar.n)

        report = None if bar.disable else advance
        result = plan(planning_context, config, method, seed, progress=report)
    _log.info("planned %d iterations in %.2f s", result.iterations, time.perf_counter() - started)
    return result


_ROUTE_WORDS = {
    _core.RouteSearch.FOUND: "found",
    _core.RouteSearch.NONE: "none through the free space (random restarts)",
    _core.RouteSearch.OVER_BUDGET: "map too large for its memory budget (random restarts)",
}


def _print_plan(result: _core.PlanResult, config: _core.PlannerConfig, resolution: float) -> None:
    """The plan's verdict, counts and times, and those of the corridor search and the
    refinement stage when they ran."""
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
    if result.free_route != _core.RouteSearch.NOT_NEEDED:
        print(f"  restarts' free-space route: {_ROUTE_WORDS[result.free_route]}")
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


def _print_references(
    optimum: float,
    references: dict[str, float | None],
    collision_free: bool,
    verbose: bool = False,
) -> None:
    """L*, the plan's ratio, the raster bracket and the clearance on the polygons
    (:func:`hpso_cpp.measures.plan_references`); the clearance only when it is negative or
    ``verbose``, in words (:func:`_clearance_line`)."""
    ratio = references["length_over_optimum"]
    print(
        f"  exact optimum L* = {optimum:.1f} px"
        + (f"; length / L* = {ratio:.4f}" if ratio is not None else "")
    )
    floor, safe = references["optimal_floor_px"], references["optimal_safe_px"]
    over_safe = references["length_over_safe"]
    bound = f"{floor:.1f} px (no free plan is shorter)" if floor is not None else "none"
    reachable = f"{safe:.1f} px (reachable)" if safe is not None else "none at that margin"
    print(
        f"  raster bracket: L*floor = {bound}, L*safe = {reachable}"
        + (f"; length / L*safe = {over_safe:.4f}" if over_safe is not None else "")
    )
    margin = references["polygon_clearance_margin_px"]
    if margin is not None and (verbose or margin < 0):
        print(_clearance_line(margin, collision_free))


def _clearance_line(margin: float, collision_free: bool) -> str:
    """The plan's clearance from the true polygons beyond w/2, explained: the swarm checks
    its paths on the raster, whose obstacle pixels may fall short of a polygon's edge by up
    to ``RASTER_COVER_BOUND`` pixels, so a path clean on the raster may pass that much closer
    to the polygon than w/2."""
    bound = _core.RASTER_COVER_BOUND
    line = f"  clearance from the field's polygons beyond w/2: {margin:+.2f} px"
    if margin >= 0:
        return line + " (the safety band clears the true obstacles)"
    if not collision_free:
        return line + " (the plan touches obstacles on the raster too)"
    within = "within" if margin >= -bound else "beyond"
    return (
        f"{line}, {within} the {bound:g} px the raster allows:\n"
        f"    the plan is checked on the raster, whose obstacle pixels may stop up to {bound:g} "
        f"px short of a polygon's edge,\n    so a path clear on the raster may come that much "
        "closer to the true polygons than w/2"
    )


def _plan_figures(
    args: argparse.Namespace,
    problem: _core.Problem,
    result: _core.PlanResult,
    fitness_config: _core.FitnessConfig,
) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from hpso_cpp.plot import plot_convergence, plot_learning_curve, plot_plan

    units = "px" if args.pixels else "m"
    classes = _obstacle_classes(args, problem)
    if args.plot:
        axes = plot_plan(problem, result, classes=classes, units=units)
        _save_figure(axes.figure, args.plot, args.dpi, "plan")
    if args.convergence:
        axes_row = plot_convergence(
            problem, result, fitness_config=fitness_config, classes=classes, units=units
        )
        _save_figure(axes_row[0].figure, args.convergence, args.dpi, "convergence")
    if args.curve:
        fitness_ax, _ = plot_learning_curve(result, k_bias=fitness_config.k_bias)
        _save_figure(fitness_ax.figure, args.curve, args.dpi, "learning curve")
    plt.close("all")
