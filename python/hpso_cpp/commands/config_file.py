"""``hpso plan --config FILE`` and ``--print-config``: a plan's settings as a TOML (or JSON)
file, read back the same way.

The file has three top-level keys and four tables::

    method = "h-pso"
    seed = 1                 # optional
    time_budget = 2.0        # optional: the OMPL methods' budget, seconds

    [map]                    # what the map options say (all optional)
    file = "/maps/map.yaml"  # the map (relative: to the config file's folder)
    start = [2.28, 0.53]     # metres in the map's frame (pixels with pixels = true)
    goal = [-2.42, 0.03]     # or finish = [x0, y0, x1, y1]
    edge = "obstacle"
    margin = 0.0
    gate = "obstacle"
    unknown_free = false
    pixels = false           # also colours, resolution, safety_width

    [planner]                # PlannerConfig fields (nested structs as sub-tables)
    iterations = 300
    [planner.fuzzy]
    w_big = 0.8

    [field]                  # FieldConfig
    repulsion = "BOUNDARY"

    [fitness]                # FitnessConfig

Every key is optional (the structs' and the options' defaults fill the rest); a key the
structs or the map options do not have, or a map value the option would refuse, is refused by
name. Options given on the command line override the file.

``[planner] record_history`` is kept as the file gives it: without it ``--json``, ``--curve``
and ``--convergence`` turn the per-iteration history on; with ``record_history = false``
``--json`` writes ``"history": null`` and ``--curve`` and ``--convergence`` are refused.
``--print-config`` prints it only when the file sets it.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from dataclasses import field as dataclass_field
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
VALUES = ("method", "seed", "time_budget")
#: The ``[map]`` table: key -> the argparse dest of its map option (the positional map is
#: ``file``).
MAP_KEYS: dict[str, str] = {
    "file": "map",
    "resolution": "resolution",
    "safety_width": "safety_width",
    "start": "start",
    "goal": "goal",
    "finish": "finish",
    "pixels": "pixels",
    "unknown_free": "unknown_free",
    "colours": "colours",
    "gate": "gate",
    "edge": "edge",
    "margin": "margin",
}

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
    """What ``hpso plan`` runs: the method, the seed (None: drawn), its three configs, the
    OMPL budget in seconds (None: the default), the map options (``[map]``'s keys, None
    where unset) and whether the file sets ``[planner] record_history`` (then ``hpso plan``
    keeps it; else the outputs that need the history turn it on)."""

    method: str
    seed: int | None
    planner: _core.PlannerConfig
    field: _core.FieldConfig
    fitness: _core.FitnessConfig
    time_budget: float | None = None
    map: dict[str, Any] = dataclass_field(default_factory=dict)
    history_given: bool = False

    def apply(self, args: argparse.Namespace) -> argparse.Namespace:
        """A copy of ``args`` with the map options and the OMPL budget of these settings
        (``args`` itself is left as the user gave it)."""
        merged = argparse.Namespace(**vars(args))
        for key, dest in MAP_KEYS.items():
            setattr(merged, dest, self.map.get(key))
        merged.time_budget = self.time_budget
        return merged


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
    known = (*VALUES, "map", *TABLES)
    for key, value in values.items():
        if key not in known:
            raise ValueError(
                f"config file {str(source)!r}: unknown key {key!r}; known: {', '.join(known)}"
            )
        if (key in TABLES or key == "map") and not isinstance(value, dict):
            raise ValueError(f"config file {str(source)!r}: {key!r} must be a table")
    for key, value in values.get("map", {}).items():
        if key not in MAP_KEYS:
            raise ValueError(
                f"config file {str(source)!r}: unknown key {key!r} in [map]; known: "
                + ", ".join(MAP_KEYS)
            )
        values["map"][key] = _map_value(key, value, f"config file {str(source)!r}: map.{key}")
    if "file" in values.get("map", {}):
        values["map"]["file"] = str(source.parent / values["map"]["file"])
    return values


def _map_value(key: str, value: Any, where: str) -> Any:
    """A ``[map]`` value checked as its option would check it; ValueError naming ``where``."""
    from hpso_cpp.loaders import COLOUR_PALETTES
    from hpso_cpp.problems import EDGES, GATE_POLICIES

    choices = {"edge": tuple(EDGES), "gate": GATE_POLICIES, "colours": COLOUR_PALETTES}
    if key in choices:
        if value not in choices[key]:
            raise ValueError(f"{where} must be one of {', '.join(choices[key])}, got {value!r}")
        return value
    if key in ("pixels", "unknown_free"):
        if not isinstance(value, bool):
            raise ValueError(f"{where} must be true or false, got {value!r}")
        return value
    if key == "file":
        if not isinstance(value, str) or not value:
            raise ValueError(f"{where} must be a file name, got {value!r}")
        return value
    numbers = value if key in ("start", "goal", "finish") else [value]
    if (
        not isinstance(numbers, list)
        or not numbers
        or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in numbers)
    ):
        what = "a list of numbers" if key in ("start", "goal", "finish") else "a number"
        raise ValueError(f"{where} must be {what}, got {value!r}")
    if key in ("start", "goal", "finish"):
        return [float(v) for v in value]
    return float(value)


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
    time_budget = values.get("time_budget")
    if chosen("time_budget"):
        time_budget = args.time_budget
    if time_budget is not None and (
        isinstance(time_budget, bool) or not isinstance(time_budget, (int, float))
    ):
        raise ValueError(f"time_budget must be a number of seconds, got {time_budget!r}")
    from_file = values.get("map", {})
    map_options = {
        key: getattr(args, dest) if chosen(dest) or key not in from_file else from_file[key]
        for key, dest in MAP_KEYS.items()
    }
    if chosen("goal") and args.goal is not None:
        map_options["finish"] = None  # the options' goal and finish exclude each other
    if chosen("finish") and args.finish is not None:
        map_options["goal"] = None
    if map_options["goal"] is not None and map_options["finish"] is not None:
        raise ValueError("the [map] table gives both goal and finish; keep one")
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
        time_budget=None if time_budget is None else float(time_budget),
        map=map_options,
        history_given="record_history" in tables["planner"],
    )


def settings_to_dict(settings: PlanSettings) -> dict[str, Any]:
    """The settings in the layout :func:`read_config_file` reads (the seed only when set,
    ``record_history`` only when the file set it)."""
    from hpso_cpp.planning import config_to_dict

    record: dict[str, Any] = {"method": settings.method}
    if settings.seed is not None:
        record["seed"] = settings.seed
    if settings.time_budget is not None:
        record["time_budget"] = settings.time_budget
    options = {key: value for key, value in settings.map.items() if value is not None}
    if "file" in options:  # absolute, so that the file reads the same from any folder
        options["file"] = str(Path(options["file"]).resolve())
    record["map"] = options
    record["planner"] = config_to_dict(settings.planner)
    if not settings.history_given:  # left to the outputs, as when the file was read
        del record["planner"]["record_history"]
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
