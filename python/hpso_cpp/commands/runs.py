"""``hpso table5`` and ``hpso validate``: many runs, their report printed."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING, Any

from hpso_cpp import _checks, _core
from hpso_cpp.fields import DEFAULT_RESOLUTION

if TYPE_CHECKING:
    from collections.abc import Sequence

    from hpso_cpp.fields import Field
    from hpso_cpp.walking.loop import VisionTrialResult

from hpso_cpp.commands.common import (
    CliError,
    _corridor_settings,
    _write_json,
    load_field,
)


def _command_table5(args: argparse.Namespace) -> int:
    from hpso_cpp._runner import dask_executor
    from hpso_cpp.experiments.table5 import run_table5, select_rows, table5_maps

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
            client, executor = dask_executor(args.dask_scheduler)
        except (ImportError, OSError) as error:
            raise CliError(f"--dask-scheduler: {error}") from error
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


def _run_record(seed: int, planner_config: _core.PlannerConfig) -> dict[str, Any]:
    """The provenance and the planner's configuration in full, for a validation's JSON."""
    from hpso_cpp.planning import config_to_dict
    from hpso_cpp.provenance import provenance

    return {
        "provenance": provenance(seed),
        "planner_config": config_to_dict(planner_config),
        "field_config": config_to_dict(_core.FieldConfig()),
        "fitness_config": config_to_dict(_core.FitnessConfig()),
    }


def _command_validate_vision(
    args: argparse.Namespace,
    field: Field,
    preset: str,
    seed: int,
    resolution: float,
    about: dict[str, Any] | None = None,
    start_scan: int = 0,
) -> int:
    """``hpso validate --vision``: the closed loop next to ground-truth-map validation, on
    rasters of ``resolution`` metres per pixel; ``about``: more entries of the JSON record
    (a bitmap's source, frame and world); ``start_scan``: :class:`LoopConfig`'s."""
    from hpso_cpp.provenance import plain
    from hpso_cpp.walking.loop import LoopConfig
    from hpso_cpp.walking.vision_batch import compare_validation

    planner_config = _core.PlannerConfig(
        refine=args.refine, stall_iterations=args.stall, **_corridor_settings(args)
    )
    mode = "oracle" if args.oracle else "camera"
    loop = LoopConfig(  # the oracle refuses the camera's realism knobs (ValueError)
        perception=mode,
        replan_every=args.replan_every,
        resolution=resolution,
        planner=args.method,
        planner_config=planner_config,
        localisation=args.localisation,
        noise_sigma=args.noise,
        lighting_gain=args.lighting,
        pitch_error_deg=args.pitch_error,
        start_scan=start_scan,
    )
    side = compare_validation(
        field,
        [(f"{mode} loop", loop)],
        args.trials,
        preset=preset,
        first_seed=seed,
        planner=args.method,
        planner_config=planner_config,
        localisation=args.localisation,
        resolution=resolution,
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
    _report_no_way(batch.trials, mode)
    if args.json:
        record = _run_record(seed, planner_config) | {"loop_config": plain(loop)} | (about or {})
        _write_json(args.json, record | side.to_dict(), "result")
    return 0 if batch.success_rate >= args.min_success else 1


def _report_no_way(trials: Sequence[VisionTrialResult], mode: str) -> None:
    """Says which trials stopped because the reachability check found no way on the map
    the robot had made (the loop never walks such a plan), and where."""
    for trial in trials:
        refused = [event for event in trial.plans if event.no_way]
        if refused:
            print(
                f"seed {trial.seed}: stopped after {refused[-1].step} steps, {refused[-1].note}: "
                f"the {mode} loop's map closes every way to the goal there (on a map the "
                "oracle loop crosses, the likely cause: obstacles the camera maps a few "
                "centimetres wider than they are close a gap with less to spare)"
            )


def render_first_trial(
    args: argparse.Namespace, field: Field, preset: str, path_m: Any, seed: int
) -> None:
    """``--gif`` and ``--frames``: the pictures of the first trial (seed ``seed``) of the
    path ``path_m`` (field metres), when asked for."""
    if not (args.gif or args.frames):
        return
    from hpso_cpp.walking.render import render_trial
    from hpso_cpp.walking.trial import WalkingSession

    with WalkingSession(field, preset, visuals=True) as session:
        written = render_trial(
            session,
            path_m,
            seed=seed,
            localisation=args.localisation,
            frames_dir=args.frames,
            gif=args.gif,
        )
    for frame in written["frames"]:
        print(f"frame: {frame}")
    if written["gif"]:
        print(
            f"animation: {written['gif']} ({written['gif_frames']} frames, "
            f"{written['gif_seconds']:.1f} s for a {written['walk_seconds']:.1f} s walk, "
            f"trial seed {seed})"
        )


def _check_validate_options(args: argparse.Namespace, on_field: bool) -> None:
    """Refuses what ``hpso validate`` cannot do rather than ignore it: the camera loop
    renders no pictures, the walking humanoid does not crawl, and the camera loop and a
    field's own start, finish and width are the field's alone."""
    if args.vision and not args.navigator and (args.gif or args.frames):
        raise CliError(
            "--vision renders no pictures of the camera loop; --gif and --frames work "
            "without --vision (the walked plan) or with --vision --navigator"
        )
    if args.gate == "crawl":
        raise CliError(
            "--gate crawl: the walking humanoid does not crawl, and the world's gate is a "
            "solid bar; validate with the gate as an obstacle"
        )
    if not on_field and args.vision and args.navigator:
        raise CliError(
            "--vision --navigator needs a FIRA field (JSON or the built-in field): the "
            "navigator has no goal position; it walks in its start heading until it sees a "
            "white finish line across the field, which a bitmap map has not got. Use --vision "
            "without --navigator (the camera loop plans to the goal on the map it sees)"
        )
    if on_field and (args.start or args.finish or args.safety_width is not None):
        raise CliError(
            "a field carries its own start, finish and safety width; --start, --finish "
            "and --safety-width are for bitmap maps"
        )
    if args.vision and args.method.strip().lower() == "optimal":
        raise CliError(
            "--vision re-plans with a swarm planner as the robot sees more of the map; "
            "--planner optimal walks one exact shortest path: use it without --vision"
        )
    if (args.vision or args.dynamics == "physics") and args.edge != "obstacle":
        raise CliError(
            "--edge free: the camera loop and the physics biped keep the robot on the map "
            "(beyond its edge is an obstacle to them); --edge free is for the kinematic "
            "validation of one plan"
        )
    if on_field and (args.vision or args.dynamics == "physics") and args.margin:
        raise CliError(
            "--margin: the camera loop and the physics biped plan with the field's own safety "
            "width; --margin on a field is for the kinematic validation of one plan"
        )
    if args.dynamics == "physics" and (
        not on_field or args.vision or args.method.strip().lower() == "optimal"
    ):
        raise CliError(
            "--dynamics physics walks a swarm planner's plan on a field description (JSON or "
            "the built-in field), without --vision and without --planner optimal"
        )
    if args.dynamics == "physics" and args.frames:
        raise CliError(
            "--dynamics physics draws an animation of its first trial (--gif), no still frames"
        )


def _command_validate_physics(
    args: argparse.Namespace,
    field: Field,
    preset: str,
    seed: int,
    planner_config: _core.PlannerConfig,
    resolution: float,
) -> int:
    """``hpso validate --dynamics physics``: the plan walked by the balancing biped, planned
    on the field's raster of ``resolution`` metres per pixel."""
    from hpso_cpp.walking.dynamic.field_trial import validate_physics

    validation = validate_physics(
        field,
        planner=args.method,
        config=planner_config,
        trials=args.trials,
        preset=preset,
        seed=seed,
        resolution=resolution,
        gif=args.gif,
    )
    print(
        f"field '{field.name}': {validation.planner} plan, seed {seed}; walking {args.trials} "
        f"trials ({preset} biped, physics, ZMP preview control)"
    )
    print(validation.report())
    first = validation.trials[0]
    if first.gif is not None:
        print(f"animation: {first.gif} (trial seed {first.seed}, {first.sim_time:.1f} s walk)")
    return 0 if validation.success_rate >= args.min_success else 1


def _command_validate(args: argparse.Namespace) -> int:
    from hpso_cpp.walking.batch import validate_plan

    if not 0.0 <= args.min_success <= 1.0:  # NaN included
        raise CliError(f"--min-success must be a success rate in [0, 1], got {args.min_success}")
    field = load_field(args)
    _check_validate_options(args, field is not None)
    if (
        field is None
        or args.method.strip().lower() == "optimal"
        or args.margin
        or args.edge != "obstacle"
    ):
        from hpso_cpp.commands.validate_map import command_validate_map

        return command_validate_map(args, _checks.draw_seed(args.seed))
    resolution = DEFAULT_RESOLUTION if args.resolution is None else args.resolution
    preset = args.preset
    if preset is None:
        preset = "kid" if field.safety_width_m < 0.3 else "adult"
    seed = _checks.draw_seed(args.seed)
    if args.vision and args.navigator:
        from hpso_cpp.walking.navigator_cli import validate_navigator

        return validate_navigator(args, field, preset, seed)
    if args.vision:
        return _command_validate_vision(args, field, preset, seed, resolution)
    planner_config = _core.PlannerConfig(
        refine=args.refine, stall_iterations=args.stall, **_corridor_settings(args)
    )
    if args.dynamics == "physics":
        return _command_validate_physics(args, field, preset, seed, planner_config, resolution)
    validation = validate_plan(
        field,
        planner=args.method,
        config=planner_config,
        trials=args.trials,
        preset=preset,
        seed=seed,
        localisation=args.localisation,
        workers=args.workers,
        resolution=resolution,
        progress=not args.no_progress,
    )
    result = validation.plan
    verdict = "collision free" if result.collision_free else "touches obstacles"
    print(
        f"field '{field.name}': {result.method.label} plan ({verdict}), "
        f"{result.length * resolution:.2f} m, seed {seed}; walking {args.trials} trials "
        f"({preset} humanoid, {args.localisation} localisation, kinematic)"
    )
    print(validation.batch.report())
    if args.json:
        _write_json(args.json, _run_record(seed, planner_config) | validation.to_dict(), "result")
    render_first_trial(args, field, preset, validation.path_m, seed)
    required = args.min_success
    return 0 if result.collision_free and validation.batch.success_rate >= required else 1
