"""The ``hpso`` command line (also ``python -m hpso_cpp``): it parses the arguments, calls the
package's functions and prints their results; no computation of its own.

The commands themselves are in :mod:`hpso_cpp.commands`; the argument tables are
:func:`build_parser`'s.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import os
import sys
from collections.abc import Sequence
from typing import Any

from hpso_cpp import _core
from hpso_cpp.commands.common import (
    CliError,
    _add_corridor_arguments,
    _add_map_arguments,
    default_snapshot_iterations,
    load_field,
    load_problem,
)
from hpso_cpp.commands.maps import _command_field, _command_plan, _command_score
from hpso_cpp.commands.runs import _command_table5, _command_validate

__all__ = [
    "EXIT_NO_WAY",
    "CliError",
    "HelpFormatter",
    "build_parser",
    "default_snapshot_iterations",
    "load_field",
    "load_problem",
    "main",
]


#: Exit status of a request no path can satisfy (reachability.NoWay): start and goal lie in
#: parts of the free space that the robot's safety width cannot join.
EXIT_NO_WAY = 3


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """Shows each option's default after its help, unless the help already says it, or the
    default is None or False (an option that is off unless given)."""

    def _get_help_string(self, action: argparse.Action) -> str | None:
        text = action.help or ""
        if (
            "%(default)" in text
            or "(default" in text
            or action.default is None
            or action.default is False
            or action.default is argparse.SUPPRESS
            or not action.option_strings
        ):
            return text
        return text + " (default: %(default)s)"


def _version() -> str:
    from hpso_cpp.provenance import git_commit, package_version

    commit = git_commit()
    return f"hpso {package_version()}" + (f" (git {commit})" if commit else "")


def _add_output_arguments(parser: argparse.ArgumentParser) -> None:
    """--quiet and --verbose: how much the command logs on stderr."""
    loudness = parser.add_mutually_exclusive_group()
    loudness.add_argument(
        "-q",
        "--quiet",
        action="store_true",
        help="log only errors and show no progress bars",
    )
    loudness.add_argument(
        "-v",
        "--verbose",
        action="store_true",
        help="log diagnostics (timings, settings, worker counts) on stderr",
    )


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="hpso",
        description="H-PSO path planning for humanoid obstacle runs.",
        formatter_class=HelpFormatter,
    )
    parser.add_argument(
        "--version", action="version", version=_version(), help="print the version and exit"
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    field = sub.add_parser(
        "field",
        formatter_class=HelpFormatter,
        help="analyse a field: obstacles, distance map, potential "
        "field; writes a figure and a summary",
    )
    _add_map_arguments(field)
    field.add_argument("--out", default=None, help="figure file (PNG, PDF, ...)")
    field.add_argument(
        "--json", default=None, help="write the summary as JSON to this file ('-': standard output)"
    )
    _add_repulsion_argument(field)
    field.add_argument(
        "--quiver-step", type=_positive_int, default=15, help="pixels between arrows (>= 1)"
    )
    _add_dpi_argument(field)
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
        help="size class of the --random field (default: adult)",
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
    _add_output_arguments(field)

    score = sub.add_parser(
        "score",
        formatter_class=HelpFormatter,
        help="score a path with the planner's fitness on a map read as plan reads it: "
        "collision status, length and clearance in metres",
    )
    score.add_argument(
        "path_file",
        help="the path, metres in the map's frame (pixels with --pixels): what plan --path "
        "writes (CSV x_m,y_m,yaw_rad; nav_msgs/Path-shaped JSON or YAML), plan --json's record "
        "(path_m; with --pixels its path), or a JSON/YAML list [[x, y], ...] or CSV rows x,y",
    )
    _add_map_arguments(score)
    score.add_argument(
        "--json", action="store_true", help="print the result as JSON on standard output"
    )
    _add_output_arguments(score)
    score.set_defaults(handler=_command_score)

    defaults = _core.PlannerConfig()
    methods = ", ".join(m.label for m in _core.all_methods())
    plan = sub.add_parser(
        "plan",
        formatter_class=HelpFormatter,
        help="plan a path with H-PSO or a baseline; prints a summary, writes JSON and figures "
        "(exit status 1 when the best path is not collision free, 2 for bad input such as a "
        "start on an obstacle, 3 when no path can exist: 'no way')",
    )
    _add_map_arguments(plan)
    plan.add_argument(
        "--method",
        default="h-pso",
        help=f"one of {methods}, or optimal (the exact shortest path: on the polygons of the "
        "built-in field or a field JSON, else on the bitmap's obstacle outlines), or an OMPL "
        "planner (the peers extra): rrt-connect, rrt-star, informed-rrt-star, bit-star",
    )
    plan.add_argument(
        "--seed", type=int, default=None, help="random seed (default: drawn below 2**31, printed)"
    )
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
        "--time-budget-ms",
        type=float,
        default=defaults.time_budget_ms,
        help="wall-time budget of the plan in milliseconds (0: none)",
    )
    plan.add_argument(
        "--time-budget",
        type=float,
        default=None,
        metavar="S",
        help="the OMPL methods' wall-time budget in seconds (default: 1)",
    )
    plan.add_argument(
        "--refine",
        action=argparse.BooleanOptionalAction,
        default=defaults.refine,
        help="not in the paper: pull the best path taut with the refinement stage",
    )
    plan.add_argument(
        "--stall",
        type=int,
        default=defaults.stall_iterations,
        help="not in the paper: end an attempt once its collision-free best has not improved "
        "for this many iterations (0: run all E)",
    )
    _add_corridor_arguments(plan, plan_options=True)
    _add_repulsion_argument(plan)
    plan.add_argument(
        "--config",
        default=None,
        metavar="FILE",
        help="read the settings from a TOML file (.json: JSON) as --print-config writes it; "
        "options given on the command line override it",
    )
    plan.add_argument(
        "--print-config",
        nargs="?",
        const="toml",
        choices=("toml", "json"),
        default=None,
        help="print the effective settings (file, then options) as TOML or JSON and exit",
    )
    plan.add_argument(
        "--json",
        default=None,
        help="write the result as JSON to this file ('-': standard output), with the "
        'per-iteration history ("history": null when the config file sets record_history = '
        "false, which --curve and --convergence then refuse)",
    )
    plan.add_argument(
        "--path",
        dest="path_files",
        action="append",
        default=None,
        metavar="FILE",
        help="write the path in metres in the map's frame: FILE.csv (x_m, y_m, yaw_rad) or a "
        "nav_msgs/Path-shaped FILE.json or FILE.yaml (header.frame_id, poses with the heading "
        "as orientation); may be repeated",
    )
    plan.add_argument("--plot", default=None, help="figure of the path and its safety band")
    plan.add_argument(
        "--convergence",
        default=None,
        help="figure of the swarm at iterations 0, 5, 20 and E",
    )
    plan.add_argument("--curve", default=None, help="figure of fitness and W_field per iteration")
    _add_dpi_argument(plan)
    _add_output_arguments(plan)
    plan.set_defaults(handler=_command_plan)

    table5 = sub.add_parser(
        "table5",
        formatter_class=HelpFormatter,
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
        "--iterations", type=int, default=None, help=f"E (default: {defaults.iterations})"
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
    _add_dpi_argument(table5)
    _add_output_arguments(table5)
    table5.set_defaults(handler=_command_table5)

    validate = sub.add_parser(
        "validate",
        formatter_class=HelpFormatter,
        help="plan on a map and walk the path with a kinematic PyBullet humanoid in seeded "
        "trials, among a field's obstacle polygons or a bitmap's obstacles as boxes (exit "
        "status 1 when the plan touches obstacles or fewer trials than --min-success succeed)",
    )
    _add_map_arguments(validate)
    validate.add_argument(
        "--method",
        "--planner",
        dest="method",
        default="h-pso",
        help=f"planner of the walked path, one of {methods}, or optimal (the exact shortest "
        "path) (--planner: the same)",
    )
    validate.add_argument(
        "--refine",
        action=argparse.BooleanOptionalAction,
        default=defaults.refine,
        help="not in the paper: walk the plan pulled taut by the refinement stage",
    )
    validate.add_argument(
        "--stall",
        type=int,
        default=defaults.stall_iterations,
        help="not in the paper: end a planner attempt after this many iterations without "
        "improvement (0: run all E)",
    )
    _add_corridor_arguments(validate, plan_options=False)
    validate.add_argument("--trials", type=int, default=100, help="walking trials (seeds)")
    validate.add_argument(
        "--localisation", choices=("truth", "odometry"), default="truth",
        help="pose the follower steers by: the true pose or dead reckoning",
    )  # fmt: skip
    validate.add_argument(
        "--seed", type=int, default=None,
        help="planner seed and first trial seed (default: drawn below 2**31, printed)",
    )  # fmt: skip
    validate.add_argument(
        "--preset", choices=("adult", "kid"), default=None,
        help="robot size (default: kid when the field's safety width is below 0.30 m)",
    )  # fmt: skip
    validate.add_argument(
        "--workers", type=int, default=0, help="processes; 0: one per core, 1: no pool"
    )
    validate.add_argument(
        "--min-success", type=float, default=1.0,
        help="success rate below which the exit status is 1 (1.0: every trial)",
    )  # fmt: skip
    validate.add_argument(
        "--json",
        default=None,
        help="write plan, summary and trials as JSON to this file ('-': standard output); a "
        'swarm plan\'s "history" is null (validate records no per-iteration history)',
    )
    validate.add_argument("--gif", default=None, help="animated GIF of the first trial")
    validate.add_argument(
        "--frames",
        default=None,
        metavar="DIR",
        help="overhead/oblique/head PNGs of the first trial",
    )
    validate.add_argument("--no-progress", action="store_true", help="no progress bar on stderr")
    validate.add_argument(
        "--dynamics", choices=("kinematic", "physics"), default="kinematic",
        help="kinematic: the posed humanoid (quick check); physics: a ZMP preview-control "
        "biped in PyBullet that has to keep its balance (trials run one after another)",
    )  # fmt: skip
    _add_output_arguments(validate)
    vision = validate.add_argument_group(
        "closed loop (--vision): see, map, re-plan and walk, next to ground-truth validation"
    )
    vision.add_argument(
        "--vision", action="store_true",
        help="re-plan from the robot's head camera as it walks; prints the side-by-side table",
    )  # fmt: skip
    vision.add_argument(
        "--replan-every", type=int, default=5, metavar="K",
        help="re-plan every K steps (0: only when a map change blocks the path)",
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


def _add_repulsion_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--repulsion",
        choices=("boundary", "centroid"),
        default=_core.FieldConfig().repulsion.name.lower(),
        help="how obstacles push in the potential field: from the nearest boundary point, or "
        "from each obstacle's centroid (the paper's eq. 5)",
    )


def _add_dpi_argument(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--dpi", type=int, default=110, help="resolution of the figures, dots per inch"
    )


def given_options(argv: Sequence[str]) -> set[str]:
    """The argparse dests of the options ``argv`` gives explicitly (defaults left out), so
    that a config file fills only the others."""
    parser = build_parser()
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for subparser in action.choices.values():
                for sub_action in subparser._actions:
                    sub_action.default = argparse.SUPPRESS
    return set(vars(parser.parse_args(argv)))


class _StderrHandler(logging.StreamHandler):  # type: ignore[type-arg]
    """Writes to whatever ``sys.stderr`` is at the time of each record (a test's capture,
    a redirected stream), not to the stream of the moment it was made."""

    def __init__(self) -> None:
        super().__init__(sys.stderr)

    @property
    def stream(self) -> Any:
        return sys.stderr

    @stream.setter
    def stream(self, value: Any) -> None:
        pass


def configure_logging(quiet: bool, verbose: bool) -> None:
    """The package's log on stderr: warnings by default, errors only with --quiet,
    diagnostics with --verbose."""
    level = logging.ERROR if quiet else logging.DEBUG if verbose else logging.WARNING
    logger = logging.getLogger("hpso_cpp")
    logger.setLevel(level)
    if not any(isinstance(handler, _StderrHandler) for handler in logger.handlers):
        handler = _StderrHandler()
        handler.setFormatter(logging.Formatter("hpso: %(levelname)s: %(message)s"))
        logger.addHandler(handler)
        logger.propagate = False  # printed once, whatever the root logger does


def main(argv: Sequence[str] | None = None) -> int:
    """Runs the command line; returns the exit status (0 ok, 1 no collision-free path found by
    ``plan`` or ``validate``, or fewer walking trials than ``--min-success`` succeeded, 2 bad
    input, 3 no collision-free path can exist: :data:`EXIT_NO_WAY`)."""
    from hpso_cpp.provenance import set_command_line
    from hpso_cpp.reachability import NoWay

    arguments = list(sys.argv[1:] if argv is None else argv)
    args = build_parser().parse_args(arguments)
    from hpso_cpp import _core

    _core.keep_freed_memory_for_reuse()  # a command plans on fresh maps: keep their buffers
    set_command_line(["hpso", *arguments])
    args.given = given_options(arguments)
    configure_logging(args.quiet, args.verbose)
    if args.quiet and hasattr(args, "no_progress"):
        args.no_progress = True
    try:
        if getattr(args, "json", None) == "-":
            return _run_with_json_on_stdout(args)
        return int(args.handler(args))
    except BrokenPipeError:
        # The reader of standard output went away (`hpso field | head`): say nothing more,
        # and keep Python's own flush at exit from raising again.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return 1
    except NoWay as error:
        print(f"hpso {args.command}: no way: {error}", file=sys.stderr)
        return EXIT_NO_WAY
    except KeyboardInterrupt:
        print(f"hpso {args.command}: interrupted", file=sys.stderr)
        return 130
    except MemoryError:
        print(
            f"hpso {args.command}: error: not enough memory for this request "
            "(fewer iterations, particles or a smaller map)",
            file=sys.stderr,
        )
        return 2
    except (CliError, ValueError, TypeError, OSError) as error:
        print(f"hpso {args.command}: error: {error}", file=sys.stderr)
        return 2


def _run_with_json_on_stdout(args: argparse.Namespace) -> int:
    """Runs the command with its JSON on standard output and everything else it prints on
    standard error, so that ``hpso plan --json - | jq`` reads JSON alone."""
    from hpso_cpp.commands import common

    common.json_stdout = sys.stdout
    try:
        with contextlib.redirect_stdout(sys.stderr):
            return int(args.handler(args))
    finally:
        common.json_stdout = None


def _positive_int(text: str) -> int:
    """An argparse type: a whole number of at least 1."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
