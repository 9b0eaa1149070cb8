"""Where a result comes from: the package version, the git commit, the command line, the seed
and every configuration in full, for the JSON records the commands and experiments write.

A record carries enough to rerun it: :func:`provenance` gives the block every JSON result
holds under ``"provenance"``, and :func:`configs_to_dicts` turns bound configuration structs
(:func:`hpso_cpp.planning.config_to_dict`) and Python dataclasses holding them into the plain
dicts the result holds beside it (``"planner_config"``, ``"field_config"``, ...), which
:func:`hpso_cpp.planning.config_from_dict` reads back.
"""

from __future__ import annotations

import dataclasses
import functools
import platform
import subprocess
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from hpso_cpp._config_dict import ConfigDict

__all__ = [
    "command_line",
    "configs_to_dicts",
    "git_commit",
    "package_version",
    "plain",
    "provenance",
    "set_command_line",
]

_COMMAND_LINE: list[str] | None = None


def package_version() -> str:
    """The installed version of hpso_cpp (its metadata), else the package's ``__version__``."""
    from importlib import metadata

    try:
        return metadata.version("hpso_cpp")
    except metadata.PackageNotFoundError:
        from hpso_cpp import __version__

        return __version__


@functools.lru_cache(maxsize=1)
def git_commit() -> str | None:
    """The commit of the git checkout the package is imported from, with ``-dirty`` appended
    when tracked files differ from it; None outside a checkout or without git (never an
    error)."""
    here = Path(__file__).resolve().parent
    try:
        head = subprocess.run(
            ["git", "-C", str(here), "rev-parse", "HEAD"],
            capture_output=True, text=True, timeout=5, check=False,
        )  # fmt: skip
        if head.returncode != 0:
            return None
        commit = head.stdout.strip()
        status = subprocess.run(
            ["git", "-C", str(here), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True, text=True, timeout=5, check=False,
        )  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return None
    if not commit:
        return None
    return commit + ("-dirty" if status.returncode == 0 and status.stdout.strip() else "")


def set_command_line(argv: Sequence[str]) -> None:
    """Records the command line the results of this process come from (``hpso`` calls it
    with its arguments, so that :func:`hpso_cpp.cli.main` called from Python records them
    too)."""
    global _COMMAND_LINE
    _COMMAND_LINE = [str(a) for a in argv]


def command_line() -> list[str]:
    """The command line set by :func:`set_command_line`, else ``sys.argv``."""
    return list(_COMMAND_LINE) if _COMMAND_LINE is not None else list(sys.argv)


def plain(value: Any) -> Any:
    """``value`` as JSON-ready data: bound configuration structs as dicts
    (:func:`hpso_cpp.planning.config_to_dict`), dataclasses field by field, enums by name,
    mappings and sequences item by item, numpy scalars and arrays as numbers and lists."""
    from hpso_cpp.planning import _is_config, _is_enum, config_to_dict

    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if _is_config(value):
        return config_to_dict(value)
    if isinstance(value, ConfigDict):
        return value.to_dict()
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if _is_enum(value):
        return str(value.name)
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    if hasattr(value, "tolist"):
        return value.tolist()
    if isinstance(value, Path):
        return str(value)
    return repr(value)


def configs_to_dicts(configs: Mapping[str, Any]) -> dict[str, Any]:
    """Each named configuration as a plain dict (:func:`plain`)."""
    return {name: plain(config) for name, config in configs.items()}


def provenance(seed: int | None = None) -> dict[str, Any]:
    """The block a JSON result records about itself under ``"provenance"``; the result's
    configurations sit beside it in full (``"planner_config"``, ... from
    :func:`configs_to_dicts`).

    Parameters
    ----------
    seed
        The seed of the run (the first one of a series), when it has one.

    Returns
    -------
    dict
        ``hpso_cpp_version``, ``git_commit`` (None when unknown), ``command_line`` (a list of
        arguments), ``python``, ``platform`` and ``seed``.
    """
    return {
        "hpso_cpp_version": package_version(),
        "git_commit": git_commit(),
        "command_line": command_line(),
        "python": platform.python_version(),
        "platform": platform.platform(),
        "seed": seed,
    }
