"""OMPL's sampling-based planners against H-PSO on the same fields, judged by our check and L*
(the benchmark behind ``tools/bench_peers.py``; its docstring says what is printed).

Every map is the built-in default field or a generated FIRA field
(:func:`hpso_cpp.experiments.table5.table5_maps`), rasterised at 1 cm per pixel; L* is the
exact shortest path with clearance w / 2 on its polygons. Each OMPL planner
(:data:`hpso_cpp.experiments.peers.PLANNERS`) runs at every time budget with every seed; the
H-PSO variants of :func:`hpso_variants` run with the same seeds. A run succeeds when the
planner returned a path that ends on the finish line and that our fitness check finds
collision free. Runs go one at a time: OMPL's time budgets make its results depend on the
machine's load, which the report records.
"""

from __future__ import annotations

import csv
import json
import logging
import math
import os
import platform
import statistics
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from hpso_cpp import _core, _runner, measures, planning
from hpso_cpp.experiments import peers, peers_ompl
from hpso_cpp.experiments.peers_ompl import _FinishDistance
from hpso_cpp.experiments.table5 import EvalMap, table5_maps
from hpso_cpp.problems import problem_from_field

_log = logging.getLogger(__name__)

__all__ = [
    "DEFAULT_BUDGETS",
    "check_rates",
    "configured",
    "hpso_quality_curve",
    "hpso_variants",
    "markdown",
    "quality_rows",
    "run",
    "summary_rows",
    "write_outputs",
]

DEFAULT_BUDGETS = (0.02, 0.05, 0.2, 1.0)

_TRUE_WORDS = ("1", "true", "yes", "on")


def load() -> str:
    """The 1, 5 and 15 minute load averages."""
    one, five, fifteen = os.getloadavg()
    return f"{one:.2f} {five:.2f} {fifteen:.2f}"


def hpso_variants(overrides: Sequence[str] = ()) -> list[tuple[str, str, _core.PlannerConfig]]:
    """(label, method, config) of H-PSO at the paper's budget, with the refinement stage after
    the full E iterations, with it after a swarm stalled for 10 iterations (the sweep's
    refined variant), that with the corridor search seeding the swarm, that with the other
    particles starting 5 px around the seed (stalled after 10 or after 5 iterations), and the
    corridor search with the refinement stage alone (one particle, no iterations)."""

    base = configured(overrides)

    def variant(**settings: object) -> _core.PlannerConfig:
        return planning.config_from_dict(_core.PlannerConfig, settings, base=base)

    around = {"refine": True, "corridor_seed": True, "corridor_spread": 5.0}
    return [
        ("h-pso", "h-pso", variant()),
        ("h-pso-refined", "h-pso", variant(refine=True)),
        ("h-pso-refined-stall10", "h-pso", variant(refine=True, stall_iterations=10)),
        (
            "h-pso-corridor-refined-stall10",
            "h-pso",
            variant(refine=True, stall_iterations=10, corridor_seed=True),
        ),
        ("h-pso-around-corridor-refined-stall10", "h-pso", variant(**around, stall_iterations=10)),
        ("h-pso-around-corridor-refined-stall5", "h-pso", variant(**around, stall_iterations=5)),
        (
            "corridor-refined",
            "h-pso",
            variant(refine=True, corridor_seed=True, particles=1, iterations=0, max_restarts=0),
        ),
    ]


def configured(overrides: Sequence[str]) -> _core.PlannerConfig:
    """``PlannerConfig()`` with its history on (the quality curve reads it) and NAME=VALUE
    overrides of its number and flag fields (a flag is true for 1, true, yes or on)."""
    defaults = planning.config_to_dict(_core.PlannerConfig())
    values: dict[str, object] = {}
    for item in overrides:
        name, _, text = item.partition("=")
        current = defaults.get(name)
        if not text or not isinstance(current, (bool, int, float)):
            raise ValueError(f"--hpso-set {item!r}: expected NAME=VALUE of a number field")
        values[name] = text.lower() in _TRUE_WORDS if isinstance(current, bool) else float(text)
    with_history = _core.PlannerConfig(record_history=True)
    return planning.config_from_dict(_core.PlannerConfig, values, base=with_history)


def hpso_quality_curve(
    result: _core.PlanResult, ctx: _core.PlanningContext, config: _core.PlannerConfig
) -> tuple[list[float], list[float]]:
    """Estimated (ms, best length) of an H-PSO run: the corridor search's path when it ran
    and found one, at the time the search took; the best collision-free length per history
    row from eq. 17 inverted, row k of K taken at k / K of the swarm's share of the wall time
    (after the search, before the refinement); and the returned path (refined or not) at the
    end of the run."""
    fitness = np.asarray(result.history["best_fitness"], dtype=np.float64)
    fitness_config = ctx.fitness_config
    sigma = fitness_config.sigma(int(config.vertices))
    lengths = np.full(len(fitness), math.inf)
    free = fitness > fitness_config.k_bias
    ratio = np.clip((fitness[free] - fitness_config.k_bias) / fitness_config.k_clear, 1e-300, 1)
    lengths[free] = np.sqrt(-2.0 * sigma * sigma * np.log(ratio))
    wall = float(result.wall_ms)
    searched = float(result.corridor_ms)
    swarm = max(0.0, wall - searched - float(result.refine_ms))
    times = (searched + (np.arange(len(lengths)) + 1) / max(1, len(lengths)) * swarm).tolist()
    if result.corridor_stats.found:
        times.insert(0, searched)
        lengths = np.concatenate(([float(result.corridor_stats.length)], lengths))
    best = np.minimum.accumulate(lengths).tolist()  # through restarts, too
    if result.collision_free:
        times.append(wall)
        best.append(min(best[-1] if best else math.inf, float(result.length)))
    return times, best


def check_rates(problem: _core.Problem, count: int = 20000) -> dict[str, float]:
    """Calls per second of the checkers behind OMPL's callbacks, called straight from Python
    (no OMPL) on random points and short random segments (up to 30 px) of the map."""
    evaluator = _core.FitnessEvaluator(problem.map, problem.safety_width)
    checks = peers_ompl._Checks(problem, evaluator)
    rng = np.random.default_rng(0)
    xs = rng.uniform(0, checks.max_x, count).tolist()
    ys = rng.uniform(0, checks.max_y, count).tolist()
    ends = rng.uniform(-30.0, 30.0, (count, 2))
    x1 = np.clip(np.asarray(xs) + ends[:, 0], 0, checks.max_x).tolist()
    y1 = np.clip(np.asarray(ys) + ends[:, 1], 0, checks.max_y).tolist()
    started = time.perf_counter()
    for x, y in zip(xs, ys):
        checks.point_free(x, y)
    point_s = time.perf_counter() - started
    started = time.perf_counter()
    for x, y, u, v in zip(xs, ys, x1, y1):
        checks.segment_free(x, y, u, v)
    segment_s = time.perf_counter() - started
    started = time.perf_counter()
    for x, y, u, v in zip(xs, ys, x1, y1):
        evaluator.evaluate(np.array(((x, y), (u, v))))
    exact_s = time.perf_counter() - started
    return {
        "point_checks_per_s": count / point_s,
        "segment_checks_per_s": count / segment_s,
        "exact_segment_evaluations_per_s": count / exact_s,
    }


def first_time(times: Sequence[float], lengths: Sequence[float], bound: float) -> float | None:
    for t, length in zip(times, lengths):
        if length <= bound:
            return float(t)
    return None


def run(
    fields: int,
    presets: Sequence[str],
    first_seed: int,
    seeds: Sequence[int],
    budgets: Sequence[float],
    planners: Sequence[str],
    hpso_set: Sequence[str] = (),
    keep_paths: bool = False,
) -> dict[str, Any]:
    """Every H-PSO variant and every OMPL planner at every budget with every seed on the
    default field and ``fields`` generated fields per preset; a report for
    :func:`markdown` and :func:`write_outputs`."""
    maps = table5_maps(fields, tuple(presets), include_default=True, first_seed=first_seed)
    records: list[dict[str, Any]] = []
    skipped: list[str] = []
    load_before = load()
    started = time.perf_counter()
    variants = hpso_variants(hpso_set)
    rates: dict[str, float] = {}
    bar = _runner.progress_bar(len(maps), "peers")
    for eval_map in maps:
        bar.update(1)
        problem = problem_from_field(eval_map.field, eval_map.resolution)
        optimum = measures.optimum(eval_map.field.spec(), eval_map.resolution)
        if not optimum.feasible:
            skipped.append(eval_map.name)
            continue
        if not rates:
            rates = check_rates(problem)
        common = _map_common(eval_map, optimum)
        records += _hpso_records(problem, optimum, variants, seeds, common)
        records += _ompl_records(problem, optimum, planners, budgets, seeds, common, keep_paths)
        _log.info(
            "%s: L* = %.1f px (%.0f s)",
            eval_map.name, common["optimum"], time.perf_counter() - started,
        )  # fmt: skip
    bar.close()
    from hpso_cpp.provenance import provenance

    return {
        "provenance": provenance(first_seed),
        "machine": {
            "platform": platform.platform(),
            "processor": platform.processor() or platform.machine(),
            "cpus": os.cpu_count(),
            "python": sys.version.split()[0],
            "load_before": load_before,
            "load_after": load(),
        },
        "ompl_version": _ompl_version(),
        "maps": [m.name for m in maps if m.name not in skipped],
        "skipped_infeasible": skipped,
        "seeds": list(seeds),
        "budgets_s": list(budgets),
        "planners": list(planners),
        "hpso_methods": [label for label, _, _ in variants],
        "hpso_overrides": list(hpso_set),
        "check_rates": rates,
        "seconds": time.perf_counter() - started,
        "runs": records,
    }


def _map_common(eval_map: EvalMap, optimum: _core.OptimalPath) -> dict[str, Any]:
    """What every record of a map holds: its name, preset, L* and the raster's floor."""
    best = float(optimum.length)
    # No path that is collision free on the raster is shorter than L*floor.
    floor, _ = measures.polygon_bracket(eval_map.field.spec(), eval_map.resolution)
    return {
        "map": eval_map.name,
        "preset": eval_map.preset or "default",
        "optimum": best,
        "ratio_floor": float(floor.length) / best,
    }


def _hpso_records(
    problem: _core.Problem,
    optimum: _core.OptimalPath,
    variants: Sequence[tuple[str, str, _core.PlannerConfig]],
    seeds: Sequence[int],
    common: dict[str, Any],
) -> list[dict[str, Any]]:
    ctx = planning.context(problem)
    finish = _FinishDistance(problem.finish)
    records = []
    for label, method, config in variants:
        for seed in seeds:
            result = planning.plan(ctx, config, method, seed)
            times, lengths = hpso_quality_curve(result, ctx, config)
            on_finish = finish(*(float(v) for v in result.path[-1]))[0] <= 1e-6
            # Our check on the returned path, as for OMPL's (and the core's own flag).
            free = bool(ctx.evaluator.evaluate(result.path).collision_free)
            record = {
                **common,
                "planner": label,
                "budget_s": None,
                "iterations": int(config.iterations),
                "seed": seed,
                "success": free and on_finish,
                "collision_free": free,
                "core_collision_free": bool(result.collision_free),
                "on_finish": on_finish,
                "length": float(result.length),
                "ratio": float(_core.optimality_ratio(result.length, optimum)),
                "wall_ms": float(result.wall_ms),
                "solve_ms": float(result.wall_ms),
                "checks_per_second": None,
            }
            for level in peers.QUALITY_LEVELS:
                record[f"ttq_{level:g}"] = first_time(times, lengths, level * common["optimum"])
            records.append(record)
    return records


def _ompl_records(
    problem: _core.Problem,
    optimum: _core.OptimalPath,
    planners: Sequence[str],
    budgets: Sequence[float],
    seeds: Sequence[int],
    common: dict[str, Any],
    keep_paths: bool,
) -> list[dict[str, Any]]:
    records = []
    for planner in planners:
        for budget in budgets:
            for seed in seeds:
                peer = peers.plan_ompl(problem, planner, budget, seed, optimum=optimum)
                record = {
                    **common,
                    "planner": planner,
                    "budget_s": budget,
                    "seed": seed,
                    "success": peer.success,
                    "solved": peer.solved,
                    "exact": peer.exact,
                    "collision_free": peer.collision_free,
                    "on_finish": peer.on_finish,
                    "length": peer.length,
                    "ratio": peer.ratio,
                    "wall_ms": peer.wall_ms,
                    "solve_ms": peer.solve_ms,
                    "iterations": peer.iterations,
                    "state_checks": peer.state_checks,
                    "motion_checks": peer.motion_checks,
                    "checks_per_second": peer.checks_per_second,
                    "check_share": peer.check_ms / peer.wall_ms if peer.wall_ms > 0 else None,
                }
                for level, t in peer.time_to_quality().items():
                    record[f"ttq_{level:g}"] = t
                if keep_paths:
                    record["path"] = peer.path.tolist()
                records.append(record)
    return records


def _ompl_version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("ompl")
    except PackageNotFoundError:
        return "unknown"


def _median(values: Sequence[float]) -> float:
    return float(statistics.median(values)) if values else math.nan


def _fmt(value: float | None, pattern: str) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "—"
    return format(value, pattern)


def summary_rows(report: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per (planner, budget): counts, success, L / L* and times."""
    groups: dict[tuple[str, Any], list[dict[str, Any]]] = {}
    for record in report["runs"]:
        groups.setdefault((record["planner"], record["budget_s"]), []).append(record)
    rows = []
    for (planner, budget), records in groups.items():
        good = [r for r in records if r["success"]]
        ratios = [r["ratio"] for r in good]
        rates = [r["checks_per_second"] for r in records if r["checks_per_second"]]
        shares = [r["check_share"] for r in records if r.get("check_share") is not None]
        rows.append(
            {
                "planner": planner,
                "budget_s": budget,
                "iterations": records[0].get("iterations") if budget is None else None,
                "runs": len(records),
                "success": len(good),
                "success_pct": 100.0 * len(good) / len(records),
                "median_ratio": _median(ratios),
                "max_ratio": max(ratios) if ratios else math.nan,
                "median_wall_ms": _median([r["wall_ms"] for r in records]),
                "max_wall_ms": max(r["wall_ms"] for r in records),
                "median_checks_per_s": _median(rates) if rates else None,
                "median_check_share": _median(shares) if shares else None,
            }
        )
    return rows


def quality_rows(report: dict[str, Any]) -> list[dict[str, Any]]:
    """Time-to-quality per planner: OMPL's anytime planners at the largest budget, H-PSO."""
    largest = max(report["budgets_s"])
    rows = []
    names = report["hpso_methods"] + [p for p in report["planners"]]
    for planner in names:
        records = [
            r
            for r in report["runs"]
            if r["planner"] == planner and r["budget_s"] in (None, largest)
        ]
        if not records:
            continue
        row: dict[str, Any] = {"planner": planner, "budget_s": records[0]["budget_s"]}
        for level in peers.QUALITY_LEVELS:
            times = [r[f"ttq_{level:g}"] for r in records]
            reached = [t for t in times if t is not None]
            # Runs that never reached the level count as infinitely late.
            row[f"reached_{level:g}"] = len(reached)
            row[f"median_ms_{level:g}"] = _median([math.inf if t is None else t for t in times])
        row["runs"] = len(records)
        rows.append(row)
    return rows


def markdown(report: dict[str, Any]) -> str:
    m = report["machine"]
    lines = [
        f"{len(report['maps'])} maps ({', '.join(report['maps'])}), seeds "
        f"{report['seeds'][0]}..{report['seeds'][-1]}; OMPL {report['ompl_version']}; "
        f"{m['processor']}, {m['cpus']} CPUs, Python {m['python']}; load average "
        f"{m['load_before']} before, {m['load_after']} after; {report['seconds']:.0f} s.",
    ]
    if report["hpso_overrides"]:
        lines.append(f"H-PSO with PlannerConfig overrides {', '.join(report['hpso_overrides'])}.")
    rates = report["check_rates"]
    if rates:
        lines.append(
            "Our checkers called straight from Python (no OMPL): "
            f"{rates['point_checks_per_s']:,.0f} point checks/s, "
            f"{rates['segment_checks_per_s']:,.0f} segment checks/s "
            f"({rates['exact_segment_evaluations_per_s']:,.0f}/s when every segment goes to "
            "the fitness evaluator)."
        )
    below = [r for r in report["runs"] if r["success"] and r["ratio"] < r["ratio_floor"] - 1e-9]
    lines.append(
        "Successful runs shorter than the raster bound (L* at margin -RASTER_COVER_BOUND, "
        f"{_core.RASTER_COVER_BOUND} px; must be 0): {len(below)}."
    )
    if report["skipped_infeasible"]:
        lines.append(f"Skipped (no feasible path): {', '.join(report['skipped_infeasible'])}.")
    lines += [
        "",
        "| planner | budget s | runs | success | median L/L* | max L/L* | median ms "
        "| max ms | checks/s (median) | time in our checks (median) |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for row in summary_rows(report):
        budget = f"E = {row['iterations']}" if row["budget_s"] is None else f"{row['budget_s']:g}"
        lines.append(
            f"| {row['planner']} | {budget} | {row['runs']} | {row['success_pct']:.1f} % "
            f"| {_fmt(row['median_ratio'], '.4f')} | {_fmt(row['max_ratio'], '.4f')} "
            f"| {_fmt(row['median_wall_ms'], '.2f')} | {_fmt(row['max_wall_ms'], '.1f')} "
            f"| {_fmt(row['median_checks_per_s'], ',.0f')} "
            f"| {_fmt(row['median_check_share'], '.0%')} |"
        )
    levels = peers.QUALITY_LEVELS
    lines += [
        "",
        "Time to quality, ms (median over all runs, a run that never got there counting as "
        "infinitely late; in brackets: runs that got there):",
        "",
        "| planner | budget s | " + " | ".join(f"L/L* <= {level:g}" for level in levels) + " |",
        "| --- | --- | " + " | ".join("---" for _ in levels) + " |",
    ]
    for row in quality_rows(report):
        budget = "run (est.)" if row["budget_s"] is None else f"{row['budget_s']:g}"
        cells = [
            f"{_fmt(row[f'median_ms_{level:g}'], '.2f')} ({row[f'reached_{level:g}']}/"
            f"{row['runs']})"
            for level in levels
        ]
        lines.append(f"| {row['planner']} | {budget} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def write_outputs(report: dict[str, Any], out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    document = {**report, "summary": summary_rows(report), "quality": quality_rows(report)}
    (out / "peers.json").write_text(json.dumps(_runner.json_safe(document), indent=1))
    columns: list[str] = []
    for record in report["runs"]:
        for key in record:
            if key != "path" and key not in columns:
                columns.append(key)
    with open(out / "peers_runs.csv", "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(report["runs"])
    (out / "peers.md").write_text(markdown(report) + "\n")
