"""``hpso plan --method rrt-connect|rrt-star|informed-rrt-star|bit-star``: one OMPL search
(:func:`hpso_cpp.experiments.peers.plan_ompl`, the ``peers`` extra) on the map, judged by the
swarm's own collision check, printed and written like the other plans."""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

from hpso_cpp import _checks
from hpso_cpp.commands.common import (
    CliError,
    _map_record,
    _single_path_figures,
    _write_json,
    _write_path_files,
)

#: The wall-time budget of an OMPL search unless ``--time-budget`` says otherwise, seconds.
DEFAULT_OMPL_BUDGET_S = 1.0


def ompl_method(name: str) -> str | None:
    """The OMPL planner named by ``--method`` (``'rrt-connect'``, ...), or None for any other
    method."""
    from hpso_cpp.experiments.peers_ompl import OMPL_CLASSES

    key = name.strip().lower().replace("_", "-")
    return key if key in OMPL_CLASSES else None


def ompl_status(solved: bool, exact: bool) -> str:
    """OMPL's verdict in one word: ``exact`` (the path reaches the finish line within the
    goal tolerance), ``approximate`` (the closest it got) or ``unsolved`` (no path)."""
    return "exact" if solved and exact else "approximate" if solved else "unsolved"


def check_time_budget(args: argparse.Namespace, planner: str | None) -> float:
    """The OMPL budget of ``--time-budget`` (seconds); the option is refused for the other
    methods, whose budget is ``--time-budget-ms``."""
    given = getattr(args, "time_budget", None)
    if planner is None:
        if given is not None:
            raise CliError(
                "--time-budget (seconds) is the budget of the OMPL methods; "
                "the swarm methods take --time-budget-ms"
            )
        return 0.0
    if given is None:
        return DEFAULT_OMPL_BUDGET_S
    return _checks.positive(given, "--time-budget")


def command_plan_ompl(args: argparse.Namespace, planner: str, seed: int | None) -> int:
    """Plans with the OMPL planner ``planner`` under ``--time-budget`` seconds; exit status 0
    for an exact, collision-free path ending on the finish line, else 1."""
    from hpso_cpp import measures
    from hpso_cpp.experiments import peers

    budget = check_time_budget(args, planner)
    try:
        peers.import_ompl()  # before the map is loaded: say at once what is missing
    except ImportError as error:
        raise CliError(f"--method {planner}: {error}") from error
    from hpso_cpp.commands.maps import checked_request

    request = checked_request(args)
    problem, source, field, frame = request.problem, request.source, request.field, request.frame
    resolution = problem.map.resolution
    optimum = measures.optimum(field.spec(), resolution) if field is not None else None
    result = peers.plan_ompl(
        problem, planner, budget, _checks.draw_seed(seed, limit=peers.MAX_SEED + 1),
        optimum=optimum,
    )  # fmt: skip
    status = ompl_status(result.solved, result.exact)
    print(
        f"map: {source}: {problem.map.height} x {problem.map.width} px at {resolution:g} m/px, "
        f"w = {problem.safety_width:g} px"
    )
    if result.solved:
        verdict = "collision free" if result.collision_free else "touches obstacles"
        ending = "ends on the finish line" if result.on_finish else "ends off the finish line"
        print(
            f"{planner}: {status} solution ({verdict}, {ending}), D = {result.length:.1f} px "
            f"({result.length * resolution:.2f} m)"
            + (f", length / L* = {result.ratio:.4f}" if np.isfinite(result.ratio) else "")
        )
    else:
        print(f"{planner}: no path within the budget (unsolved)")
    print(
        f"  budget {budget:g} s, search {result.solve_ms:.1f} ms, {result.wall_ms:.1f} ms in "
        f"all; {result.state_checks} state and {result.motion_checks} motion checks; "
        f"seed {result.seed}"
    )
    if args.json:
        from hpso_cpp.provenance import provenance

        record: dict[str, Any] = {
            "provenance": provenance(result.seed),
            "source": source,
            "method": planner,
            "status": status,
            "safety_width_px": problem.safety_width,
        }
        record.update(result.to_dict())
        record["path_m"] = frame.to_world(result.path).tolist() if result.solved else []
        record["frame"] = frame.to_dict()
        record["length_m"] = result.length * resolution if result.solved else None
        record.update(_map_record(args, problem))
        _write_json(args.json, record, "result")
    if result.solved:
        from hpso_cpp.plot.maps import length_label

        _write_path_files(args, frame, result.path)
        _single_path_figures(
            args,
            problem,
            result.path,
            collision_free=result.collision_free,
            title=f"{planner} ({status}): "
            + length_label(result.length, resolution, "px" if args.pixels else "m"),
            label=f"{planner} path",
            planner=planner,
        )
    return 0 if result.success else 1
