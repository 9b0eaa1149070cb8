"""Many generated rule fields, every planner variant on each, measured against the exact optimum.

The Table 5 harness (:mod:`hpso_cpp.experiments.table5`) runs many seeds on a few maps; a sweep runs
few seeds on many maps: ``count`` fields from :func:`hpso_cpp.generator.random_field`
(feasible by construction: an S-wide corridor exists, checked on the polygons), alternating
between the presets. On each it computes L* (the exact shortest path with clearance w / 2 on
the polygons, :func:`hpso_cpp._core.field_shortest_path`) and plans with every variant, a
variant being a method and a :class:`~hpso_cpp._core.PlannerConfig`. Each plan is scored by
its own collision-free verdict (the swarm's fitness check) and its length over L*.

L* is computed on the polygons, while every planner here sees only their raster: where the
shortest corridor is barely wider than the robot, the raster may close it, and no planner on
the bitmap can then reach L*. So each field also gets a second reference, ``optimum_map``:
the shortest path on the raster itself (:func:`hpso_cpp._core.map_shortest_path`, the tangent
graph on the obstacles' pixel outlines) at the clearance
:func:`hpso_cpp.measures.map_cover_margin` below w / 2, which no path that is collision free on
the raster can beat. ``ratio_map`` tells a planner's
own excess from the raster's.

That bound still passes gaps whose two sides' pixel centres lie exactly w apart, which the
fitness check closes (it counts a pixel centre at exactly w / 2 as touching); with the kid
robot's w = 25 px such ties are common (7-24-25 and 15-20-25 triangles). A third reference,
``optimum_open``, is the same tangent graph at
:data:`hpso_cpp.measures.OPEN_GAP_MARGIN` above w / 2: the
raster's optimum through the gaps the check leaves open. It is not a strict bound (a path may
cut the few hundredths of a pixel the outline polygons add between pixel centres), so the
summary gives its minimum ratio too.

Neither raster reference is exact. Two more come from the polygons, at the margins within
which the rasteriser is proven to place obstacle pixels (``hpso/optimal.hpp``, "Raster
margins"): ``optimum_floor``, L* with clearance w / 2 - :data:`~hpso_cpp._core.RASTER_COVER_BOUND`,
which no collision-free plan on the raster can beat, and ``optimum_safe``, L* with clearance
w / 2 + :data:`~hpso_cpp._core.RASTER_SAFE_MARGIN`, whose path is collision free on the raster
(the sweep checks it on every field, ``optimum_safe_free``), so a planner can always reach it.
Every collision-free plan's L* ratio thus has a floor the raster sets, and ``ratio_safe``
measures it against a path the planner could have found on its bitmap. Over 1 000 rule fields
(BENCHMARKS.md) plans range from 0.958 L* (kid field 494, through a gap the raster opens,
0.7 mm narrower than the robot) to 1.061 L* (kid field 636, round a gap it closes, 5 mm wider
than the robot). Each record also carries the plan's exact clearance on the polygons beyond
w / 2 (``clearance_margin``, pixels, :func:`hpso_cpp.measures.polygon_margin`): what the
robot really keeps from the obstacles, above ``-RASTER_COVER_BOUND`` for every collision-free
plan.

Fields are generated and planned inside the workers, so a sweep ships only seeds to them.
Plan times are the core's wall times (``PlanResult.wall_ms``), measured in a worker process
while other workers run on the other cores. The first plan on a field pays for its cold caches,
so the variants take turns at going first: with P presets and V variants, the field at
position ``i`` of the sweep starts with variant ``(i // P) mod V``, so each variant goes
first equally often on each preset.

Example::

    from hpso_cpp.experiments import sweep
    records = sweep.sweep_fields(1000)
    print(sweep.markdown(sweep.summarise(records)))
"""

from __future__ import annotations

import concurrent.futures
import csv
import json
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np

from hpso_cpp import _checks, _core, _runner, measures
from hpso_cpp.measures import OPEN_GAP_MARGIN, map_cover_margin, polygon_bracket

__all__ = [
    "DEFAULT_VARIANTS",
    "LITERAL_DRAWS",
    "RANDOM_RESTARTS",
    "SweepRecord",
    "Variant",
    "VariantSummary",
    "edge_repulsion_variant",
    "extra_variants",
    "markdown",
    "summarise",
    "sweep_fields",
    "write_csv",
    "write_summary",
]

#: Length / L* bounds whose shares the summary reports.
RATIO_BOUNDS = (1.005, 1.02)


@dataclass(frozen=True)
class Variant:
    """One planner setting of a sweep.

    Attributes
    ----------
    label : str
        Name in tables, e.g. ``"H-PSO + refine"``.
    method : str
        A method name of :func:`hpso_cpp._core.parse_method` (``"h-pso"``, ...).
    config : Mapping
        :class:`~hpso_cpp._core.PlannerConfig` keyword arguments; ``record_history`` is
        always False (it slows plans down and a sweep keeps no curves). ``refinement`` and
        ``corridor`` may be given as mappings of their configs' keyword arguments, which
        keeps a variant picklable for worker processes.
    field_config : Mapping
        :class:`~hpso_cpp._core.FieldConfig` keyword arguments of the potential field the
        variant plans with (empty: the defaults).
    """

    label: str
    method: str
    config: Mapping[str, Any] = field(default_factory=dict)
    field_config: Mapping[str, Any] = field(default_factory=dict)

    def planner_config(self) -> _core.PlannerConfig:
        """The variant's PlannerConfig; raises ValueError/TypeError for bad settings."""
        if "record_history" in self.config:
            raise ValueError(f"variant {self.label!r}: record_history is fixed to False")
        kwargs = dict(self.config)
        for key, config_type in (
            ("refinement", _core.RefineConfig),
            ("corridor", _core.CorridorConfig),
        ):
            if isinstance(kwargs.get(key), Mapping):
                kwargs[key] = config_type(**kwargs[key])
        return _core.PlannerConfig(record_history=False, **kwargs)


#: The paper's H-PSO (E = 300, 3 restarts); the same with the refinement stage after a
#: swarm that has stalled for 10 iterations; that with the corridor search seeding one
#: particle (the others at random); that with the other particles 5 px (standard deviation)
#: around the seed, so the swarm searches near the corridor, stalling after 10 or after 5
#: iterations; and the corridor search with the refinement stage alone (one particle, the
#: corridor's, and no iterations). ``tools/sweep_fields.py`` adds other cell sizes.
DEFAULT_VARIANTS: tuple[Variant, ...] = (
    Variant("H-PSO (paper)", "h-pso"),
    Variant("H-PSO + refine", "h-pso", {"refine": True, "stall_iterations": 10}),
    Variant(
        "H-PSO + corridor + refine",
        "h-pso",
        {"refine": True, "stall_iterations": 10, "corridor_seed": True},
    ),
    Variant(
        "H-PSO around corridor + refine",
        "h-pso",
        {"refine": True, "stall_iterations": 10, "corridor_seed": True, "corridor_spread": 5.0},
    ),
    Variant(
        "H-PSO around corridor + refine, stall 5",
        "h-pso",
        {"refine": True, "stall_iterations": 5, "corridor_seed": True, "corridor_spread": 5.0},
    ),
    Variant(
        "corridor + refine, no swarm",
        "h-pso",
        {"refine": True, "corridor_seed": True, "particles": 1, "iterations": 0, "max_restarts": 0},
    ),
)


@dataclass(frozen=True)
class SweepRecord:
    """One plan of a sweep (lengths in pixels, times in milliseconds)."""

    field_seed: int
    preset: str
    variant: str
    plan_seed: int
    collision_free: bool
    length: float
    optimum: float
    ratio: float  #: length / L*; NaN when the plan is not collision free
    optimum_map: float  #: the raster's own optimum (module docstring), pixels
    ratio_map: float  #: length / optimum_map; NaN when the plan is not collision free
    optimum_open: float  #: the raster's optimum through open gaps (module docstring), pixels
    ratio_open: float  #: length / optimum_open; NaN when the plan is not collision free
    optimum_floor: float  #: L* at clearance w / 2 - RASTER_COVER_BOUND, pixels
    ratio_floor: float  #: length / optimum_floor (>= 1); NaN when not collision free
    optimum_safe: float  #: L* at clearance w / 2 + RASTER_SAFE_MARGIN, pixels
    optimum_safe_free: bool  #: whether that path is collision free on the raster
    ratio_safe: float  #: length / optimum_safe; NaN when the plan is not collision free
    clearance_margin: float  #: the path's clearance on the polygons minus w / 2, pixels
    wall_ms: float
    first_free_ms: float  #: -1 when never
    refine_ms: float
    corridor_ms: float
    iterations: int
    restarts: int


@dataclass(frozen=True)
class _FieldTask:
    index: int  #: the field's position in the sweep
    field_seed: int
    preset: str
    presets_per_round: int
    resolution: float
    variants: tuple[Variant, ...]
    plan_seeds: tuple[int, ...]


def _run_field(task: _FieldTask) -> list[SweepRecord]:
    """Generates one field, computes L*, and plans on it with every variant and seed."""
    from hpso_cpp import generator
    from hpso_cpp.planning import context, plan
    from hpso_cpp.problems import path_fitness, problem_from_field

    field_ = generator.random_field(task.field_seed, preset=task.preset)
    spec = field_.spec()
    optimum = measures.optimum(spec, task.resolution)
    if not optimum.feasible:  # the generator guarantees a corridor; say so loudly if not
        raise RuntimeError(f"{task.preset} field {task.field_seed} has no feasible optimum")
    floor, safe = polygon_bracket(spec, task.resolution)
    problem = problem_from_field(field_, task.resolution)
    if not safe.feasible:  # the S-wide corridor leaves far more room than the margin
        raise RuntimeError(
            f"{task.preset} field {task.field_seed} has no optimum at the raster's safe margin"
        )
    safe_free = bool(path_fitness(problem, safe.points).collision_free)
    contexts: dict[tuple[tuple[str, Any], ...], _core.PlanningContext] = {}
    optimum_map, optimum_open = (
        _raster_optimum(problem, margin, task)
        for margin in (-map_cover_margin(0.5 * problem.safety_width), OPEN_GAP_MARGIN)
    )
    records = []
    # Fields alternate between the presets, so the turns advance once per round of presets:
    # each variant goes first equally often on every preset.
    turn = (task.index // task.presets_per_round) % len(task.variants)
    for variant in task.variants[turn:] + task.variants[:turn]:
        config = variant.planner_config()
        key = tuple(sorted(variant.field_config.items()))
        if key not in contexts:
            contexts[key] = context(problem, _core.FieldConfig(**variant.field_config))
        for seed in task.plan_seeds:
            result = plan(contexts[key], config, variant.method, seed)
            free = bool(result.collision_free)
            records.append(
                SweepRecord(
                    field_seed=task.field_seed,
                    preset=task.preset,
                    variant=variant.label,
                    plan_seed=seed,
                    collision_free=free,
                    length=float(result.length),
                    optimum=float(optimum.length),
                    ratio=float(result.length / optimum.length) if free else math.nan,
                    optimum_map=optimum_map,
                    ratio_map=float(result.length / optimum_map) if free else math.nan,
                    optimum_open=optimum_open,
                    ratio_open=float(result.length / optimum_open) if free else math.nan,
                    optimum_floor=float(floor.length),
                    ratio_floor=float(result.length / floor.length) if free else math.nan,
                    optimum_safe=float(safe.length),
                    optimum_safe_free=safe_free,
                    ratio_safe=float(result.length / safe.length) if free else math.nan,
                    clearance_margin=measures.polygon_margin(field_, result.path, task.resolution)
                    if result.path.shape[0] >= 1
                    else math.nan,
                    wall_ms=float(result.wall_ms),
                    first_free_ms=float(result.first_free_ms),
                    refine_ms=float(result.refine_ms),
                    corridor_ms=float(result.corridor_ms),
                    iterations=int(result.iterations),
                    restarts=int(result.restarts),
                )
            )
    order = {variant.label: k for k, variant in enumerate(task.variants)}
    records.sort(key=lambda record: order[record.variant])  # stable: seeds stay in order
    return records


def _raster_optimum(problem: _core.Problem, margin: float, task: _FieldTask) -> float:
    """map_shortest_path's length at ``margin``; RuntimeError when the raster has no path."""
    on_map = _core.map_shortest_path(problem, margin)
    if not on_map.feasible:  # the generator guarantees a corridor wider than the robot
        raise RuntimeError(
            f"{task.preset} field {task.field_seed} has no path on its raster at margin "
            f"{margin:g} px"
        )
    return float(on_map.length)


def sweep_fields(
    count: int,
    *,
    presets: Sequence[str] = ("adult", "kid"),
    first_seed: int = 1,
    variants: Sequence[Variant] = DEFAULT_VARIANTS,
    plans_per_field: int = 1,
    resolution: float = 0.01,
    executor: concurrent.futures.Executor | None = None,
    workers: int = 0,
    progress: bool = True,
) -> list[SweepRecord]:
    """Plans with every variant on ``count`` generated fields.

    Parameters
    ----------
    count
        Number of fields; field ``i`` has seed ``first_seed + i`` and preset
        ``presets[i % len(presets)]``.
    variants
        Planner settings; labels must be unique.
    plans_per_field
        Plans per variant and field, with plan seeds ``1 ... plans_per_field``.
    executor, workers, progress
        As for :func:`hpso_cpp.experiments.table5.run_table5`: any executor, else a local process
        pool of ``workers`` processes (0: one per core, 1: no pool), and a progress bar.

    Returns
    -------
    list of SweepRecord
        Ordered by field, variant and seed, whatever the executor.

    Raises
    ------
    ValueError, TypeError
        For bad counts, unknown presets or methods, duplicate labels or bad configs (all
        checked before any work starts).
    """
    from hpso_cpp.generator import check_presets

    _checks.count(count, "count", 1)
    _checks.count(first_seed, "first_seed")
    _checks.count(plans_per_field, "plans_per_field", 1)
    _checks.count(workers, "workers")
    check_presets(presets)
    chosen = tuple(variants)
    labels = [v.label for v in chosen]
    if not chosen or len(set(labels)) != len(labels):
        raise ValueError(f"variants need unique labels, got {labels}")
    for variant in chosen:
        if not isinstance(variant, Variant):
            raise TypeError(f"variants must hold Variant, got {type(variant).__name__}")
        variant.planner_config()
        _core.parse_method(variant.method)
    _checks.resolution(resolution)
    seeds = tuple(range(1, plans_per_field + 1))
    tasks = [
        _FieldTask(
            i,
            first_seed + i,
            presets[i % len(presets)],
            len(presets),
            float(resolution),
            chosen,
            seeds,
        )
        for i in range(count)
    ]
    outcomes = _runner.execute(_run_field, tasks, executor, workers, progress, "sweep")
    return [record for outcome in outcomes for record in outcome]


@dataclass(frozen=True)
class VariantSummary:
    """One variant's figures over a sweep (None where no plan was collision free)."""

    variant: str
    fields: int
    plans: int
    success_rate: float
    ratio_median: float | None
    ratio_p90: float | None
    ratio_max: float | None
    within: dict[float, float]  #: share of collision-free plans with length / L* <= bound
    ratio_map_max: float | None  #: max length / optimum_map
    within_map: dict[float, float]  #: the same shares against optimum_map
    ratio_open_min: float | None  #: min length / optimum_open (below 1: see the module doc)
    ratio_open_max: float | None  #: max length / optimum_open
    ratio_floor_min: float | None  #: min length / optimum_floor (>= 1 by the raster bound)
    ratio_safe_median: float | None  #: median length / optimum_safe
    ratio_safe_max: float | None  #: max length / optimum_safe
    safe_free_fields: int  #: fields whose optimum_safe path is collision free on the raster
    clearance_margin_min: float | None  #: min clearance_margin of collision-free plans, px
    clearance_margin_median: float | None  #: their median clearance_margin, pixels
    ms_median: float
    ms_p90: float
    first_free_ms_median: float | None
    refine_ms_median: float
    corridor_ms_median: float


def summarise(records: Sequence[SweepRecord]) -> list[VariantSummary]:
    """Per variant, in order of first appearance: success, length / L*, times."""
    by_variant: dict[str, list[SweepRecord]] = {}
    for record in records:
        by_variant.setdefault(record.variant, []).append(record)
    summaries = []
    for label, group in by_variant.items():
        ratios = np.array([r.ratio for r in group if r.collision_free], dtype=np.float64)
        map_ratios = np.array([r.ratio_map for r in group if r.collision_free], dtype=np.float64)
        open_ratios = np.array([r.ratio_open for r in group if r.collision_free], dtype=np.float64)
        floor_ratios = np.array([r.ratio_floor for r in group if r.collision_free])
        safe_ratios = np.array([r.ratio_safe for r in group if r.collision_free])
        margins = np.array([r.clearance_margin for r in group if r.collision_free])
        ms = np.array([r.wall_ms for r in group], dtype=np.float64)
        first = [r.first_free_ms for r in group if r.first_free_ms >= 0]
        have = ratios.size > 0
        summaries.append(
            VariantSummary(
                variant=label,
                fields=len({(r.preset, r.field_seed) for r in group}),
                plans=len(group),
                success_rate=float(ratios.size / len(group)),
                ratio_median=float(np.median(ratios)) if have else None,
                ratio_p90=float(np.percentile(ratios, 90)) if have else None,
                ratio_max=float(ratios.max()) if have else None,
                within={b: float(np.mean(ratios <= b)) if have else 0.0 for b in RATIO_BOUNDS},
                ratio_map_max=float(map_ratios.max()) if have else None,
                within_map={
                    b: float(np.mean(map_ratios <= b)) if have else 0.0 for b in RATIO_BOUNDS
                },
                ratio_open_min=float(open_ratios.min()) if have else None,
                ratio_open_max=float(open_ratios.max()) if have else None,
                ratio_floor_min=float(floor_ratios.min()) if have else None,
                ratio_safe_median=float(np.median(safe_ratios)) if have else None,
                ratio_safe_max=float(safe_ratios.max()) if have else None,
                safe_free_fields=len(
                    {(r.preset, r.field_seed) for r in group if r.optimum_safe_free}
                ),
                clearance_margin_min=float(margins.min()) if have else None,
                clearance_margin_median=float(np.median(margins)) if have else None,
                ms_median=float(np.median(ms)),
                ms_p90=float(np.percentile(ms, 90)),
                first_free_ms_median=float(np.median(first)) if first else None,
                refine_ms_median=float(np.median([r.refine_ms for r in group])),
                corridor_ms_median=float(np.median([r.corridor_ms for r in group])),
            )
        )
    return summaries


def _fmt(value: float | None, pattern: str) -> str:
    return "-" if value is None else format(value, pattern)


def markdown(summaries: Sequence[VariantSummary]) -> str:
    """A Markdown table of :func:`summarise`'s output."""
    bounds = " | ".join(f"<= {b:g} L*" for b in RATIO_BOUNDS)
    lines = [
        f"| variant | fields | plans | success | L/L* median | p90 | max | {bounds} | "
        "min / L*floor | median, max / L*safe | max / L*map | min, max / L*open | "
        "clearance - w/2 min, median (px) | ms median | ms p90 | first free ms | refine ms | "
        "corridor ms |",
        "|---" * (17 + len(RATIO_BOUNDS)) + "|",
    ]
    for s in summaries:
        shares = " | ".join(f"{100 * s.within[b]:.1f} %" for b in RATIO_BOUNDS)
        lines.append(
            f"| {s.variant} | {s.fields} | {s.plans} | {100 * s.success_rate:.1f} % | "
            f"{_fmt(s.ratio_median, '.4f')} | {_fmt(s.ratio_p90, '.4f')} | "
            f"{_fmt(s.ratio_max, '.4f')} | {shares} | {_fmt(s.ratio_floor_min, '.4f')} | "
            f"{_fmt(s.ratio_safe_median, '.4f')}, {_fmt(s.ratio_safe_max, '.4f')} | "
            f"{_fmt(s.ratio_map_max, '.4f')} | {_fmt(s.ratio_open_min, '.4f')}, "
            f"{_fmt(s.ratio_open_max, '.4f')} | {_fmt(s.clearance_margin_min, '.2f')}, "
            f"{_fmt(s.clearance_margin_median, '.2f')} | {s.ms_median:.2f} | {s.ms_p90:.2f} | "
            f"{_fmt(s.first_free_ms_median, '.2f')} | {s.refine_ms_median:.2f} | "
            f"{s.corridor_ms_median:.2f} |"
        )
    return "\n".join(lines)


def write_csv(records: Sequence[SweepRecord], path: str | os.PathLike[str]) -> None:
    """Every record as one CSV row, with a header of the field names."""
    names = [f.name for f in fields(SweepRecord)]
    with open(path, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(names)
        for record in records:
            row = asdict(record)
            writer.writerow([row[name] for name in names])


#: The paper's H-PSO with fresh swarms drawn uniformly in any order and particles stopped at
#: their box's walls: the choices that ``start_off_obstacles``, ``ordered_restarts`` and
#: ``reflect_at_box`` replace by default.
LITERAL_DRAWS = Variant(
    "H-PSO (paper), uniform draws, box walls stop",
    "h-pso",
    {"start_off_obstacles": False, "ordered_restarts": False, "reflect_at_box": False},
)


#: The paper's H-PSO with restarts drawn at random like its first swarm: the choice that
#: ``free_space_restarts`` (a restart's first particle on the free space's route) replaces.
RANDOM_RESTARTS = Variant("H-PSO (paper), random restarts", "h-pso", {"free_space_restarts": False})


def edge_repulsion_variant(strip: float = 1.0) -> Variant:
    """The paper's H-PSO on a potential field whose map sides repel (FieldConfig.edge_repulsion,
    with ``edge_strip=strip``; the edge must be an obstacle for it to act)."""
    return Variant(
        f"H-PSO (paper), the map's sides repel, strip {strip:g} px",
        "h-pso",
        field_config={"edge_repulsion": True, "edge_strip": strip},
    )


def extra_variants(
    candidates: int = 0,
    restarts: int = 0,
    corridor_cells: Sequence[int] = (),
    *,
    literal_draws: bool = False,
    random_restarts: bool = False,
    edge_strips: Sequence[float] = (),
) -> list[Variant]:
    """Variants beyond :data:`DEFAULT_VARIANTS` (``tools/sweep_fields.py`` offers them): the
    refined one with ``candidates`` refinement candidates (when more than 1), with
    ``restarts`` restarts allowed (when more than 0), the four corridor variants at each
    of ``corridor_cells`` (pixels), :data:`LITERAL_DRAWS` when ``literal_draws``,
    :data:`RANDOM_RESTARTS` when ``random_restarts`` and :func:`edge_repulsion_variant` for
    each of ``edge_strips``."""
    refined = DEFAULT_VARIANTS[1]
    variants = [LITERAL_DRAWS] if literal_draws else []
    variants += [RANDOM_RESTARTS] if random_restarts else []
    variants += [edge_repulsion_variant(strip) for strip in edge_strips]
    if candidates > 1:
        config = dict(refined.config, refine_candidates=candidates)
        variants.append(Variant(f"H-PSO + refine x{candidates}", "h-pso", config))
    if restarts > 0:
        config = dict(refined.config, max_restarts=restarts)
        variants.append(Variant(f"H-PSO + refine, {restarts} restarts", "h-pso", config))
    for cell in corridor_cells:
        for base in DEFAULT_VARIANTS[2:6]:
            config = dict(base.config, corridor={"cell": cell})
            variants.append(Variant(f"{base.label}, {cell} px cells", "h-pso", config))
    return variants


def write_summary(
    path: str | os.PathLike[str],
    variants: Sequence[Variant],
    summaries: Sequence[VariantSummary],
    wall_s: float,
    machine: str,
    *,
    first_seed: int | None = None,
) -> None:
    """The variants (each with its PlannerConfig in full), their summaries, the wall time,
    the machine and the provenance (:func:`hpso_cpp.provenance.provenance`, with the seed
    of the first field) as JSON."""
    from hpso_cpp.planning import config_to_dict
    from hpso_cpp.provenance import provenance

    summary = {
        "provenance": provenance(first_seed),
        "variants": [
            asdict(v) | {"planner_config": config_to_dict(v.planner_config())} for v in variants
        ],
        "summaries": [asdict(s) for s in summaries],
        "wall_s": wall_s,
        "machine": machine,
    }
    Path(path).write_text(json.dumps(summary, indent=2, default=str))
