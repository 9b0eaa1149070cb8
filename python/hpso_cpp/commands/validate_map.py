"""``hpso validate MAP`` on any map, and ``--planner optimal``: plan on the map's own raster,
then walk the path in a PyBullet world of the map's obstacles (a field's polygons, or a
bitmap's obstacle pixels merged into boxes, :mod:`hpso_cpp.walking.map_field`)."""

from __future__ import annotations

import argparse
import time
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from hpso_cpp import _core

if TYPE_CHECKING:
    from hpso_cpp.fields import Field
    from hpso_cpp.frames import MapFrame

from hpso_cpp.commands.common import (
    CliError,
    _corridor_settings,
    _obstacle_classes,
    _write_json,
    load_field,
)

#: Headings of the camera loop's look round at the start of a bitmap map (LoopConfig's
#: start_scan): the start heading faces the finish line's normal, and a start pose chosen
#: on a map may have a wall beside or behind it, or in the blind zone in front of its feet.
START_SCAN = 8


def _plan(
    args: argparse.Namespace,
    planning_context: _core.PlanningContext,
    field: Field | None,
    frame: MapFrame,
    config: _core.PlannerConfig,
    seed: int,
) -> tuple[npt.NDArray[np.float64], bool, dict[str, Any]]:
    """The path (pixels), whether the swarm's check passes it, and its JSON record: the exact
    optimum for ``optimal`` (on the field's polygons, else the bitmap's outlines), else the
    named planner's (:func:`~hpso_cpp.planning.result_to_dict`: ``history`` null, as
    ``config`` records none), planned on the checked request's context."""
    from hpso_cpp import measures
    from hpso_cpp.commands.maps import optimal_record
    from hpso_cpp.planning import as_method, plan, result_to_dict

    if args.method.strip().lower() != "optimal":
        result = plan(planning_context, config, as_method(args.method), seed)
        return (
            np.asarray(result.path),
            bool(result.collision_free),
            result_to_dict(result, frame),
        )
    problem = planning_context.problem
    started = time.perf_counter()
    planned, margin = measures.shortest_path(problem, field)
    wall_ms = (time.perf_counter() - started) * 1e3
    if not planned.feasible:
        raise CliError("optimal: no path keeps the clearance on this map (infeasible)")
    record = optimal_record(problem, field, frame, planned, margin, wall_ms)
    return np.asarray(planned.points), bool(record["collision_free"]), record


def overrun_check(
    problem: _core.Problem, frame: MapFrame, path_px: npt.ArrayLike, preset: str
) -> dict[str, Any] | None:
    """Whether the ground past a point goal is clear for the walk, which goes on past a
    finish until both feet are across: the body centre :func:`default_overshoot` metres past
    it, the front toes half a foot further. That stretch, along the path's last segment,
    should keep w/2 from the obstacle pixel centres and the map's edge (if an obstacle) as
    the path does. None for a finish line; else ``length_m``, ``clear`` and the first point
    within w/2 (``obstacle_near_m``, metres in the map's frame, or None)."""
    from hpso_cpp.walking.follower import default_overshoot
    from hpso_cpp.walking.gait import gait_preset

    finish_a = np.asarray(problem.finish.a, dtype=np.float64).ravel()
    if float(np.hypot(*(np.asarray(problem.finish.b).ravel() - finish_a))) > 1e-9:
        return None
    path = np.asarray(path_px, dtype=np.float64)
    direction = path[-1] - path[-2]
    norm = float(np.hypot(*direction))
    if norm <= 0.0:
        return None
    s = problem.map.resolution
    length_m = default_overshoot(preset) + 0.5 * gait_preset(preset).foot_length
    steps = np.arange(0.0, length_m / s + 0.5, 0.5)
    samples = path[-1] + steps[:, None] * (direction / norm)
    cells = np.round(samples).astype(np.int64)
    height, width = problem.map.height, problem.map.width
    inside = (
        (cells[:, 0] >= 0) & (cells[:, 0] < width) & (cells[:, 1] >= 0) & (cells[:, 1] < height)
    )
    distance = np.asarray(problem.map.distance)
    near = np.full(len(cells), problem.map.edge == _core.MapEdge.OBSTACLE)
    near[inside] = distance[cells[inside, 1], cells[inside, 0]] < 0.5 * problem.safety_width
    first = int(np.argmax(near)) if near.any() else None
    return {
        "length_m": length_m,
        "clear": first is None,
        "obstacle_near_m": None if first is None else frame.to_world(samples[first]).tolist(),
    }


def command_validate_map(args: argparse.Namespace, seed: int) -> int:
    """Plans on the map (``--method``, ``optimal`` included) and walks the path in
    ``--trials`` seeded trials; exit status 1 when the plan touches obstacles or fewer
    trials than ``--min-success`` succeed."""
    from hpso_cpp.commands.runs import _run_record, render_first_trial
    from hpso_cpp.walking.batch import run_batch
    from hpso_cpp.walking.humanoid import BODY_HEIGHTS
    from hpso_cpp.walking.map_field import field_from_problem
    from hpso_cpp.walking.trial import paths_to_field

    config = _core.PlannerConfig(
        refine=args.refine, stall_iterations=args.stall, **_corridor_settings(args)
    )
    from hpso_cpp.commands.maps import checked_context

    request, planning_context = checked_context(args)
    problem, source, field = request.problem, request.source, request.field
    resolution = problem.map.resolution
    path, collision_free, plan_record = _plan(
        args, planning_context, field, request.frame, config, seed
    )
    polygons = field if field is not None else load_field(args)  # a field with --margin too
    if polygons is None:
        field = field_from_problem(
            problem, path, name=source, kinds=_obstacle_classes(args, problem)
        )
        world = f"a world of {len(field.obstacles)} boxes merged from the obstacle pixels"
    else:
        field = polygons
        world = f"the field's {len(field.obstacles)} obstacle polygons"
    preset = args.preset or ("kid" if field.safety_width_m < 0.3 else "adult")
    overrun = overrun_check(problem, request.frame, path, preset)
    if overrun is not None and not overrun["clear"]:
        x, y = overrun["obstacle_near_m"]
        print(
            f"note: the walk goes {overrun['length_m']:.2f} m on past a point goal (both feet "
            f"across the finish), and there it comes within w/2 of an obstacle at ({x:.3f}, "
            f"{y:.3f}) m: the trials may touch it. Give the goal room beyond it or a finish "
            "line (--finish X0 Y0 X1 Y1)"
        )
    if args.vision:
        from hpso_cpp.commands.runs import _command_validate_vision

        print(f"{source}: {world}; the camera loop and the plan on the whole map")
        about = {
            "source": source,
            "frame": request.frame.to_dict(),
            "world_obstacles": len(field.obstacles),
            "safety_width_m": problem.safety_width * resolution,
            "past_the_goal": overrun,
        }
        return _command_validate_vision(
            args, field, preset, seed, resolution, about, start_scan=START_SCAN
        )
    path_m = paths_to_field(path, resolution)
    batch = run_batch(
        field,
        path_m,
        args.trials,
        preset=preset,
        first_seed=seed,
        localisation=args.localisation,
        workers=args.workers,
        progress=not args.no_progress,
    )
    verdict = "collision free" if collision_free else "touches obstacles"
    length_m = float(plan_record["length_m"])
    print(
        f"{source}: {plan_record['method']} plan ({verdict}), {length_m:.2f} m, seed {seed}; "
        f"walking {args.trials} trials ({preset} humanoid, {args.localisation} localisation, "
        f"kinematic) in {world}"
    )
    print(batch.report())
    if args.json:
        record = _run_record(seed, config) | {
            "source": source,
            "field": field.name,
            "world_obstacles": len(field.obstacles),
            "preset": preset,
            "localisation": args.localisation,
            "validator": "kinematic (posed humanoid, contact queries; no balance simulation)",
            "body_height_m": BODY_HEIGHTS.get(preset),
            "plan": plan_record,
            "safety_width_m": problem.safety_width * resolution,
            "margin_m": args.margin,
            "edge": args.edge,
            "past_the_goal": overrun,
            "path_m": request.frame.to_world(path).tolist(),
            "frame": request.frame.to_dict(),
            "path_field_m": path_m.tolist(),  # the simulated world: origin at the lower-left corner
            "walking": batch.summary(),
            "trials": [t.to_dict() for t in batch.trials],
        }
        _write_json(args.json, record, "result")
    render_first_trial(args, field, preset, path_m, seed)
    return 0 if collision_free and batch.success_rate >= args.min_success else 1
