"""Planning from Python: argument checks around the compiled planners, and plain records.

The compiled planners (:func:`hpso_cpp._core.plan`, :func:`hpso_cpp._core.plan_batch`) take a
:class:`PlanningContext`, which holds a problem together with its potential field and fitness
evaluator. The functions here also accept a bare :class:`Problem` and build the context, check
every argument before any work starts, and turn results into plain dicts.

:func:`config_to_dict` and :func:`config_from_dict` are the one conversion between the bound
configuration structs (:class:`PlannerConfig`, :class:`FieldConfig`, ...) and plain dicts, for
JSON records, for command-line overrides and for sending a configuration to a worker process.
They read the structs' read-write properties, so a field added in C++ and bound is carried
without a change here.
"""

from __future__ import annotations

import copy
from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import Any, SupportsIndex, TypeVar, Union

from hpso_cpp import _checks, _core
from hpso_cpp.frames import MapFrame

#: What the planning functions plan on: a problem, or a problem with its field precomputed.
ProblemLike = Union[_core.Problem, _core.PlanningContext]

#: The largest seed the planners take (seeds are unsigned 64-bit integers).
MAX_SEED = _checks.SEED_LIMIT - 1

_ConfigT = TypeVar("_ConfigT")


def context(
    problem: _core.Problem,
    field_config: _core.FieldConfig | None = None,
    fitness_config: _core.FitnessConfig | None = None,
    *,
    lazy_field: bool = False,
) -> _core.PlanningContext:
    """Precomputes what plans on ``problem`` share: its potential field and fitness evaluator.

    Building a context computes the potential field over the whole map, which takes
    milliseconds (about 10-25 ms on the 450 x 350 px default field on a loaded 2-core host,
    BENCHMARKS.md), more than one H-PSO plan at the paper's budget there. Build it once and
    pass it to every :func:`plan` on the same problem; a context is immutable, so threads
    may share it.

    With ``lazy_field=True`` the field is computed by the first plan that needs it (a
    method that applies the field and runs iterations), before that plan's clock starts, so
    its ``wall_ms`` and budgets exclude it as with an eager context; or on the first read of
    ``context.field``; once, thread safe. Plans that never need it, the native methods and
    the corridor search without iterations, skip it altogether; every result is the same as
    with an eager context.

    Parameters
    ----------
    problem
        The planning problem (pixels).
    field_config
        Potential-field constants; default ``FieldConfig()``.
    fitness_config
        Fitness constants (K_Bias, K_Clear, ...); default ``FitnessConfig()``.
    lazy_field
        Compute the potential field on first use instead of here.

    Raises
    ------
    TypeError
        If an argument has the wrong type.
    ValueError
        If the problem or a configuration holds bad values.
    """
    if not isinstance(problem, _core.Problem):
        raise TypeError(f"problem must be a Problem, got {type(problem).__name__}")
    if field_config is None:
        field_config = _core.FieldConfig()
    elif not isinstance(field_config, _core.FieldConfig):
        raise TypeError(f"field_config must be a FieldConfig, got {type(field_config).__name__}")
    if fitness_config is None:
        fitness_config = _core.FitnessConfig()
    elif not isinstance(fitness_config, _core.FitnessConfig):
        raise TypeError(
            f"fitness_config must be a FitnessConfig, got {type(fitness_config).__name__}"
        )
    if not isinstance(lazy_field, bool):
        raise TypeError(f"lazy_field must be a bool, got {type(lazy_field).__name__}")
    return _core.PlanningContext(problem, field_config, fitness_config, lazy_field=lazy_field)


def plan(
    problem: ProblemLike,
    config: _core.PlannerConfig | None = None,
    method: str | _core.Method = "h-pso",
    seed: SupportsIndex | None = None,
    *,
    field_config: _core.FieldConfig | None = None,
    fitness_config: _core.FitnessConfig | None = None,
    progress: Callable[[_core.PlanProgress], object] | None = None,
) -> _core.PlanResult:
    """Plans one path with ``method``; the GIL is released while the planner runs, and
    Ctrl-C stops it within milliseconds (KeyboardInterrupt).

    Parameters
    ----------
    problem
        A :class:`PlanningContext`, or a :class:`Problem` from which a lazy one is built
        for this call only: when the plan needs the potential field it computes it first
        (milliseconds on the default field, not counted in ``wall_ms``), so for
        repeated plans on one problem build the context once with :func:`context` and pass
        that.
    config
        Swarm size, path size, iterations, restarts, budgets; default ``PlannerConfig()``
        (the paper's Tables 2 and 4: M = 10, N = 8, E = 300).
    method
        A :class:`Method` or its name: ``'h-pso'``, ``'pso-pfn'``, ``'pso-native'``,
        ``'h-gsa'``, ``'gsa-pfn'``, ``'gsa-native'``, ``'ga-native'`` (case and ``_`` versus
        ``-`` do not matter).
    seed
        Seed of the planner's random numbers, an integer in [0, 2**64). ``None`` draws one
        below 2**31 from the operating system (:func:`hpso_cpp._checks.draw_seed`, as every
        command does); ``result.seed`` holds it either way, and planning again
        with it gives a bit-identical result (wall times aside, and unless a time budget
        stopped the search).
    field_config, fitness_config
        Used only to build the context when ``problem`` is a :class:`Problem`.
    progress
        Called with a :class:`PlanProgress` (attempt, iteration, evaluations, best fitness)
        about every 10 ms while the swarm iterates, in this thread; an exception it raises
        stops the plan and is raised here.

    Returns
    -------
    PlanResult
        The best path (N, 2) in pixels with its fitness, the status (found, not found,
        budget, or no way: the reachability check proved that no collision-free path exists,
        ``result.reach`` says why, and nothing was searched), counts, timings, per-iteration
        history and any swarm snapshots.

    Raises
    ------
    TypeError
        If an argument has the wrong type.
    ValueError
        For an unknown method name, a seed outside [0, 2**64), a bad configuration, or
        field/fitness configurations given together with a ready context.
    """
    checked_config = _as_config(config)
    checked_method = as_method(method)
    checked_seed = _checks.draw_seed(seed, "seed")
    planning_context = _as_context(problem, field_config, fitness_config, "problem")
    if progress is not None and not callable(progress):
        raise TypeError(f"progress must be callable or None, got {type(progress).__name__}")
    return _core.plan(
        planning_context, checked_config, checked_method, checked_seed, progress=progress
    )


def plan_batch(
    problems: ProblemLike | Sequence[ProblemLike],
    seeds: Iterable[SupportsIndex | None],
    config: _core.PlannerConfig | None = None,
    method: str | _core.Method = "h-pso",
    *,
    threads: int = 0,
    field_config: _core.FieldConfig | None = None,
    fitness_config: _core.FitnessConfig | None = None,
) -> list[_core.PlanResult]:
    """Runs many plans inside C++ on a pool of threads; results in input order.

    Result ``k`` is identical to ``plan(problems[k], config, method, seeds[k])``, whatever the
    number of threads.

    Parameters
    ----------
    problems
        One :class:`Problem` or :class:`PlanningContext` planned on with every seed, or a
        sequence of them as long as ``seeds``. A context is built once per distinct
        :class:`Problem` object (by identity: two equal problems built separately get two
        contexts), so repeating one object is cheap. Such contexts are lazy (see
        :func:`context`): the first plan that needs a field computes it before its clock
        starts, while plans on the same context wait for it.
    seeds
        One seed per plan (see :func:`plan`); ``None`` entries draw one each.
    config, method
        As for :func:`plan`, shared by all plans.
    threads
        Worker threads; 0 uses one per core.
    field_config, fitness_config
        Used only to build contexts for the :class:`Problem` entries.

    Raises
    ------
    TypeError
        If an argument or an entry has the wrong type.
    ValueError
        For bad values as in :func:`plan`, a negative thread count, or ``problems`` and
        ``seeds`` of different lengths.
    """
    checked_config = _as_config(config)
    checked_method = as_method(method)
    if isinstance(seeds, (str, bytes)) or not isinstance(seeds, Iterable):
        raise TypeError(f"seeds must be a sequence of integers or None, got {type(seeds).__name__}")
    seed_list = [_as_seed(seed, f"seeds[{k}]") for k, seed in enumerate(seeds)]
    if isinstance(threads, bool) or not isinstance(threads, int):
        raise TypeError(f"threads must be an int, got {type(threads).__name__}")
    if threads < 0:
        raise ValueError(f"threads must be >= 0 (0: one per core), got {threads}")

    if isinstance(problems, (_core.Problem, _core.PlanningContext)):
        items: list[Any] = [problems] * len(seed_list)
    elif isinstance(problems, Sequence):
        items = list(problems)
        if len(items) != len(seed_list):
            raise ValueError(
                f"problems and seeds must have the same length, got {len(items)} and "
                f"{len(seed_list)}"
            )
    else:
        raise TypeError(
            "problems must be a Problem, a PlanningContext or a sequence of them, got "
            f"{type(problems).__name__}"
        )
    built: dict[int, _core.PlanningContext] = {}
    contexts = []
    for k, item in enumerate(items):
        if id(item) not in built:
            built[id(item)] = _as_context(item, field_config, fitness_config, f"problems[{k}]")
        contexts.append(built[id(item)])
    return _core.plan_batch(contexts, seed_list, checked_config, checked_method, threads)


def as_method(method: str | _core.Method) -> _core.Method:
    """The :class:`Method` given by itself or by name (``'h-pso'``, ``'H_PSO'``, ...).

    Raises
    ------
    TypeError
        If ``method`` is neither a string nor a Method.
    ValueError
        If no method has that name; the message lists the known names.
    """
    if isinstance(method, _core.Method):
        return method
    if not isinstance(method, str):
        raise TypeError(
            f"method must be a Method or a method name such as 'h-pso', got {type(method).__name__}"
        )
    return _core.parse_method(method.strip().lower().replace("_", "-"))


def _history_record(history: dict[str, Any]) -> dict[str, list[Any]] | None:
    """The history's columns as lists; None when no iteration was recorded."""
    if not any(len(values) for values in history.values()):
        return None
    return {name: values.tolist() for name, values in history.items()}


def result_to_dict(result: _core.PlanResult, frame: MapFrame | None = None) -> dict[str, Any]:
    """A JSON-ready record of a plan: labels, numbers, the path and the history as lists.

    Parameters
    ----------
    result
        The plan's result.
    frame
        The map's world frame (:class:`hpso_cpp.frames.MapFrame`, e.g.
        ``MapFrame.of_map(problem.map)``). When given, the record also holds the path in
        metres in that frame (``path_m``), its length in metres (``length_m``) and the
        frame's description (``frame``).

    Returns
    -------
    dict
        Keys ``method`` and ``status`` (labels such as ``'h-pso'``, ``'found'``), ``path``
        ([[x, y], ...] pixels), ``fitness``, ``touch`` (T), ``length`` (D, pixels),
        ``collision_free``, ``iterations``, ``restarts``, ``evaluations``, ``wall_ms``,
        ``seed``, ``first_free_iteration``, ``first_free_ms`` (-1: never), ``free_route``
        (what the restarts found of the free space's route: ``'not_needed'``, ``'found'``,
        ``'none'`` or ``'over_budget'``) and ``history``
        (a dict of lists, one entry per recorded iteration; None, JSON's null, when the plan
        recorded none: planned with ``record_history=False``, the default, or no swarm
        ran). Swarm snapshots are left out.
        With the refinement stage also ``refinement``: the swarm's ``unrefined_path`` and
        ``unrefined_length``, ``refine_ms``, ``segment_checks`` and the vertex counts. With
        the corridor search also ``corridor``: ``found``, ``seeded``, its ``path`` and
        ``length`` (pixels), ``corridor_ms`` and the search's counts.

    Raises
    ------
    TypeError
        If ``result`` is not a PlanResult.
        If ``frame`` is neither None nor a MapFrame.
    """
    if not isinstance(result, _core.PlanResult):
        raise TypeError(f"result must be a PlanResult, got {type(result).__name__}")
    path = result.path
    record: dict[str, Any] = {
        "method": result.method.label,
        "status": result.status.label,
        "path": path.tolist(),
        "fitness": result.fitness,
        "touch": result.touch,
        "length": result.length,
        "collision_free": result.collision_free,
        "iterations": result.iterations,
        "restarts": result.restarts,
        "evaluations": result.evaluations,
        "wall_ms": result.wall_ms,
        "seed": result.seed,
        "first_free_iteration": result.first_free_iteration,
        "first_free_ms": result.first_free_ms,
        "free_route": result.free_route.label,
        "history": _history_record(result.history),
    }
    if result.unrefined_path.shape[0] >= 2:
        stats = result.refine_stats
        record["refinement"] = {
            "refined": stats.refined,
            "unrefined_path": result.unrefined_path.tolist(),
            "unrefined_length": result.unrefined_length,
            "refine_ms": result.refine_ms,
            "segment_checks": stats.segment_checks,
            "vertices_before": stats.vertices_before,
            "vertices_after": stats.vertices_after,
        }
    corridor = result.corridor_stats
    if corridor.grid_width > 0:  # the search ran
        record["corridor"] = {
            "found": corridor.found,
            "seeded": result.corridor_seeded,
            "cell": corridor.cell,
            "path": result.corridor_path.tolist(),
            "length": corridor.length,
            "corridor_ms": result.corridor_ms,
            "grid": [corridor.grid_height, corridor.grid_width],
            "expanded": corridor.expanded,
            "sight_checks": corridor.sight_checks,
            "exact_checks": corridor.exact_checks,
        }
    if frame is not None:
        if not isinstance(frame, MapFrame):
            raise TypeError(f"frame must be a MapFrame, got {type(frame).__name__}")
        record["path_m"] = frame.to_world(path).tolist()
        record["length_m"] = result.length * frame.resolution
        record["frame"] = frame.to_dict()
    return record


def _as_config(config: _core.PlannerConfig | None) -> _core.PlannerConfig:
    if config is None:
        return _core.PlannerConfig()
    if not isinstance(config, _core.PlannerConfig):
        raise TypeError(f"config must be a PlannerConfig, got {type(config).__name__}")
    config.validate()  # fields set after construction are checked before any field is built
    return config


def _as_seed(seed: object, name: str) -> int | None:
    return _checks.seed(seed, name)


def _as_context(
    problem: object,
    field_config: _core.FieldConfig | None,
    fitness_config: _core.FitnessConfig | None,
    name: str,
) -> _core.PlanningContext:
    if isinstance(problem, _core.PlanningContext):
        if field_config is not None or fitness_config is not None:
            raise ValueError(
                f"{name} is a PlanningContext, which already holds its field and fitness "
                "configurations; pass field_config/fitness_config only with a Problem"
            )
        return problem
    if not isinstance(problem, _core.Problem):
        raise TypeError(
            f"{name} must be a Problem or a PlanningContext, got {type(problem).__name__}"
        )
    return context(problem, field_config, fitness_config, lazy_field=True)


# --------------------------------------------------------------------------------------------
# configurations <-> dicts


def config_fields(config_type: type) -> tuple[str, ...]:
    """The read-write properties of a bound configuration struct, in name order."""
    return tuple(
        name
        for name in sorted(dir(config_type))
        if not name.startswith("_")
        and isinstance(getattr(config_type, name, None), property)
        and getattr(config_type, name).fset is not None
    )


def _is_config(value: object) -> bool:
    return type(value).__module__ == _core.__name__ and bool(config_fields(type(value)))


def _is_enum(value: object) -> bool:
    return hasattr(type(value), "__members__") and hasattr(value, "name")


def config_to_dict(config: object) -> dict[str, Any]:
    """Every field of a bound configuration struct as plain values (the struct's own
    ``to_dict``: nested structs as dicts, enums by label, in declaration order);
    :func:`config_from_dict` inverts it.

    Raises
    ------
    TypeError
        If ``config`` is not a configuration struct of the core.
    """
    if not _is_config(config) or not hasattr(config, "to_dict"):
        raise TypeError(f"config must be a configuration struct, got {type(config).__name__}")
    record: dict[str, Any] = config.to_dict()
    return record


def config_from_dict(
    config_type: type[_ConfigT],
    values: Mapping[str, Any],
    *,
    base: _ConfigT | None = None,
    validate: bool = True,
) -> _ConfigT:
    """A configuration struct with the fields of ``values`` set, the others from ``base``
    (default: the struct's defaults). Nested structs are given as dicts of their own fields
    (only the fields named change), enums by name or value; a whole number given as a float
    fills an integer field.

    Raises
    ------
    ValueError
        For a key that names no field (the message names the key and the struct), a bad
        enum name, or a value the struct's ``validate`` refuses.
    TypeError
        For a value of the wrong type.
    """
    if not isinstance(values, Mapping):
        raise TypeError(
            f"{config_type.__name__} values must be a mapping, got {type(values).__name__}"
        )
    config = config_type() if base is None else copy_config(base)
    known = config_fields(config_type)
    for name, value in values.items():
        if name not in known:
            raise ValueError(
                f"unknown {config_type.__name__} field {name!r}; known: {', '.join(known)}"
            )
        current = getattr(config, name)
        if _is_config(current):
            value = config_from_dict(type(current), value, base=current, validate=False)
        elif _is_enum(current) and isinstance(value, str):
            members = type(current).__members__
            if value.upper() not in members:
                raise ValueError(
                    f"{config_type.__name__}.{name} must be one of {', '.join(members)}"
                )
            value = members[value.upper()]
        elif (
            isinstance(current, int) and not isinstance(current, bool) and isinstance(value, float)
        ):
            if not value.is_integer():
                raise ValueError(
                    f"{config_type.__name__}.{name} must be a whole number, got {value!r}"
                )
            value = int(value)
        setattr(config, name, value)
    if validate and hasattr(config, "validate"):
        config.validate()
    return config


def copy_config(config: _ConfigT) -> _ConfigT:
    """An independent copy of a bound configuration struct."""
    return copy.deepcopy(config)


def nested(items: Mapping[str, Any]) -> dict[str, Any]:
    """Dotted names made nested dicts: ``{"pso.inertia": 0.5}`` -> ``{"pso": {"inertia":
    0.5}}``, the form :func:`config_from_dict` takes."""
    result: dict[str, Any] = {}
    for name, value in items.items():
        *parents, leaf = name.split(".")
        target = result
        for part in parents:
            target = target.setdefault(part, {})
            if not isinstance(target, dict):
                raise ValueError(f"{name!r} sets a field inside {part!r}, which is set whole")
        target[leaf] = value
    return result
