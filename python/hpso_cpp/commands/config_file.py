"""``hpso plan --config FILE`` and ``--print-config``: a plan's settings as a TOML (or JSON)
file, read back the same way.

The file has two top-level keys and three tables::

    method = "h-pso"
    seed = 1                 # optional

    [planner]                # PlannerConfig fields (nested structs as sub-tables)
    iterations = 300
    [planner.fuzzy]
    w_big = 0.8

    [field]                  # FieldConfig
    repulsion = "BOUNDARY"

    [fitness]                # FitnessConfig

Every key is optional (the structs' defaults fill the rest); a key the structs do not have is
refused by name. Options given on the command line override the file.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hpso_cpp import _core

__all__ = ["PlanSettings", "plan_settings", "read_config_file", "settings_to_dict", "to_toml"]

#: The tables of a plan's config file and the struct each fills.
TABLES: dict[str, type] = {
    "planner": _core.PlannerConfig,
    "field": _core.FieldConfig,
    "fitness": _core.FitnessConfig,
}
#: The top-level values of a plan's config file.
VALUES = ("method", "seed")

#: Command-line option (argparse dest) -> (table, dotted field) it sets.
OPTION_FIELDS: dict[str, tuple[str, str]] = {
    "iterations": ("planner", "iterations"),
    "particles": ("planner", "particles"),
    "vertices": ("planner", "vertices"),
    "restarts": ("planner", "max_restarts"),
    "w_big": ("planner", "fuzzy.w_big"),
    "time_budget_ms": ("planner", "time_budget_ms"),
    "stall": ("planner", "stall_iterations"),
    "refine": ("planner", "refine"),
    "corridor": ("planner", "corridor_seed"),
    "corridor_cell": ("planner", "corridor.cell"),
    "corridor_spread": ("planner", "corridor_spread"),
    "repulsion": ("field", "repulsion"),
}


@dataclass
class PlanSettings:
    """What ``hpso plan`` runs: the method, the seed (None: drawn) and its three configs."""

    method: str
    seed: int | None
    planner: _core.PlannerConfig
    field: _core.FieldConfig
    fitness: _core.FitnessConfig


def read_config_file(path: str | Path) -> dict[str, Any]:
    """The settings of a TOML file (``.json``: a JSON file of the same layout).

    Raises
    ------
    ValueError
        For a file that does not parse, or a top-level key outside ``method``, ``seed``,
        ``planner``, ``field`` and ``fitness``.
    FileNotFoundError
        For a missing file.
    """
    source = Path(path)
    if not source.is_file():
        raise FileNotFoundError(f"config file {str(source)!r} does not exist")
    text = source.read_text()
    try:
        if source.suffix.lower() == ".json":
            values = json.loads(text)
        else:
            if sys.version_info >= (3, 11):
                import tomllib
            else:  # pragma: no cover
                import tomli as tomllib
            values = tomllib.loads(text)
    except ValueError as error:  # JSONDecodeError and TOMLDecodeError both are
        raise ValueError(f"config file {str(source)!r}: {error}") from error
    if not isinstance(values, dict):
        raise ValueError(f"config file {str(source)!r} must hold a table of settings")
    known = (*VALUES, *TABLES)
    for key, value in values.items():
        if key not in known:
            raise ValueError(
                f"config file {str(source)!r}: unknown key {key!r}; known: {', '.join(known)}"
            )
        if key in TABLES and not isinstance(value, dict):
            raise ValueError(f"config file {str(source)!r}: {key!r} must be a table")
    return values


def _set_dotted(target: dict[str, Any], dotted: str, value: Any) -> None:
    *parents, leaf = dotted.split(".")
    for part in parents:
        target = target.setdefault(part, {})
    target[leaf] = value


def _option_value(dest: str, value: Any) -> Any:
    if dest == "repulsion":
        return str(value).upper()
    return value


def plan_settings(args: argparse.Namespace, given: set[str] | None = None) -> PlanSettings:
    """The settings of ``hpso plan``: the ``--config`` file's (if any), then each option
    given on the command line (``given``: their argparse dests; None: every option, as
    without a file the options' defaults are the structs' defaults)."""
    from hpso_cpp.planning import config_from_dict

    values: dict[str, Any] = read_config_file(args.config) if args.config else {}
    tables: dict[str, dict[str, Any]] = {name: dict(values.get(name, {})) for name in TABLES}
    method = values.get("method", "h-pso")
    seed = values.get("seed")

    def chosen(dest: str) -> bool:
        return given is None or dest in given

    for dest, (table, dotted) in OPTION_FIELDS.items():
        if chosen(dest):
            _set_dotted(tables[table], dotted, _option_value(dest, getattr(args, dest)))
    if chosen("method"):
        method = args.method
    if chosen("seed"):
        seed = args.seed
    if not isinstance(method, str):
        raise ValueError(f"method must be a string, got {method!r}")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int)):
        raise ValueError(f"seed must be an integer, got {seed!r}")
    return PlanSettings(
        method=method,
        seed=seed,
        planner=config_from_dict(_core.PlannerConfig, tables["planner"]),
        field=config_from_dict(_core.FieldConfig, tables["field"]),
        fitness=config_from_dict(_core.FitnessConfig, tables["fitness"]),
    )


def settings_to_dict(settings: PlanSettings) -> dict[str, Any]:
    """The settings in the layout :func:`read_config_file` reads (the seed only when set)."""
    from hpso_cpp.planning import config_to_dict

    record: dict[str, Any] = {"method": settings.method}
    if settings.seed is not None:
        record["seed"] = settings.seed
    record["planner"] = config_to_dict(settings.planner)
    record["field"] = config_to_dict(settings.field)
    record["fitness"] = config_to_dict(settings.fitness)
    return record


def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    raise TypeError(f"no TOML form for {type(value).__name__}")


def to_toml(values: Mapping[str, Any], prefix: str = "") -> str:
    """Nested dicts of numbers, booleans, strings and lists as TOML text (tables after the
    plain keys, sub-tables as ``[parent.child]``)."""
    lines = [f"{key} = {_toml_value(v)}" for key, v in values.items() if not isinstance(v, Mapping)]
    for key, value in values.items():
        if isinstance(value, Mapping):
            name = f"{prefix}{key}"
            lines.append("")
            lines.append(f"[{name}]")
            body = to_toml(value, name + ".")
            if body:
                lines.append(body)
    return "\n".join(lines).strip("\n")
