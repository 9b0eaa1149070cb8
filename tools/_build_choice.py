"""The ``--no-editable`` option of the timing scripts: import a build of the package from
PYTHONPATH instead of the editable install, to time two builds in the same session."""

from __future__ import annotations

import argparse
import sys


def add_no_editable_option(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--no-editable",
        action="store_true",
        help="bypass the editable install's finder (to import a build from PYTHONPATH)",
    )


def apply_no_editable_option(args: argparse.Namespace) -> None:
    """Drops the editable install's finder when asked; call before importing hpso_cpp."""
    if args.no_editable:
        sys.meta_path = [f for f in sys.meta_path if "editable" not in repr(f).lower()]
