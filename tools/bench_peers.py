"""OMPL's sampling-based planners against H-PSO on the same fields, judged by our check and L*.

Every map is the built-in default field or a generated FIRA field (``random_field(seed,
preset)``, adult and kid), rasterised at 1 cm per pixel; L* is the exact shortest path with
clearance w / 2 on its polygons (``field_shortest_path``, margin 0). Each OMPL planner
(:data:`hpso_cpp.peers.PLANNERS`) runs at every time budget with every seed; H-PSO runs with
the paper's budget (``PlannerConfig()``) and the same seeds, and so does H-PSO with the
refinement stage (after E iterations, and after a swarm stalled for 10). A run succeeds when
the planner returned a path that ends on the finish line and that our fitness check finds
collision free (for OMPL also: OMPL calls it an exact solution).

Printed (Markdown): success, median and maximum length / L* over the successful runs, the
median wall time of a call, and for OMPL the median validity checks per second; then the
time-to-quality: when the best cost first came within 10 %, 5 %, 2 %, 0.5 % of L* (from the
runs at the largest budget; H-PSO's estimated from its per-iteration best fitness, assuming
equally long iterations). Runs one plan at a time; the machine's load is printed with the
results because OMPL's time budgets make its results depend on it.

    python tools/bench_peers.py --quick                      # default + 2 fields, 2 seeds
    python tools/bench_peers.py --fields 5 --seeds 5 --out out/peers
"""

from __future__ import annotations

import argparse
import csv
import json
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

from hpso_cpp import _core, evaluation, peers, planning
from hpso_cpp.api import problem_from_field

DEFAULT_BUDGETS = (0.02, 0.05, 0.2, 1.0)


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

    def variant(**settings: object) -> _core.PlannerConfig:
        config = configured(overrides)
        for name, value in settings.items():
            setattr(config, name, value)
        return config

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
    """``PlannerConfig()`` with NAME=VALUE overrides of its number and bool fields."""
    config = _core.PlannerConfig()
    for item in overrides:
        name, _, text = item.partition("=")
        current = getattr(config, name, None)
        if name.startswith("_") or not text or not isinstance(current, (bool, int, float)):
            raise ValueError(f"--hpso-set {item!r}: expected NAME=VALUE of a number field")
        if isinstance(current, bool):
            value: object = text.lower() in ("1", "true", "yes", "on")
        else:
            value = type(current)(float(text)) if isinstance(current, int) else float(text)
        setattr(config, name, value)
    config.validate()
    return config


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
    checks = peers._Checks(problem, evaluator)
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


def finish_distance(problem: _core.Problem, point: Any) -> float:
    """Distance (px) from a point to the problem's finish segment."""
    a = np.asarray(problem.finish.a, dtype=np.float64).ravel()
    d = np.asarray(problem.finish.b, dtype=np.float64).ravel() - a
    q = np.asarray(point, dtype=np.float64).ravel() - a
    t = float(np.clip(q @ d / (d @ d), 0.0, 1.0)) if d @ d > 0 else 0.0
    return float(np.hypot(*(q - t * d)))


def first_time(times: Sequence[float], lengths: Sequence[float], bound: float) -> float | None:
    for t, length in zip(times, lengths):
        if length <= bound:
            return float(t)
    return None


def run(args: argparse.Namespace) -> dict[str, Any]:
    maps = evaluation.table5_maps(
        args.fields, tuple(args.presets), include_default=True, first_seed=args.first_seed
    )
    seeds = list(range(args.first_run_seed, args.first_run_seed + args.seeds))
    records: list[dict[str, Any]] = []
    skipped: list[str] = []
    load_before = load()
    started = time.perf_counter()
    variants = hpso_variants(args.hpso_set)
    rates: dict[str, float] = {}
    for index, eval_map in enumerate(maps):
        problem = problem_from_field(eval_map.field, eval_map.resolution)
        spec = _core.parse_field_spec(eval_map.field_json())
        optimum = _core.field_shortest_path(spec, eval_map.resolution, margin_px=0.0)
        if not optimum.feasible:
            skipped.append(eval_map.name)
            continue
        best = float(optimum.length)
        # No path that is collision free on the raster is shorter than L* at this margin.
        floor = _core.field_shortest_path(
            spec, eval_map.resolution, margin_px=-_core.RASTER_COVER_BOUND
        )
        ctx = planning.context(problem)
        if not rates:
            rates = check_rates(problem)
        common = {
            "map": eval_map.name,
            "preset": eval_map.preset or "default",
            "optimum": best,
            "ratio_floor": float(floor.length) / best,
        }
        for label, method, config in variants:
            for seed in seeds:
                result = planning.plan(ctx, config, method, seed)
                times, lengths = hpso_quality_curve(result, ctx, config)
                on_finish = finish_distance(problem, result.path[-1]) <= 1e-6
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
                    record[f"ttq_{level:g}"] = first_time(times, lengths, level * best)
                records.append(record)
        for planner in args.planners:
            for budget in args.budgets:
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
                    if args.paths:
                        record["path"] = peer.path.tolist()
                    records.append(record)
        print(
            f"[{index + 1}/{len(maps)}] {eval_map.name}: L* = {best:.1f} px "
            f"({time.perf_counter() - started:.0f} s)",
            file=sys.stderr,
        )
    return {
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
        "seeds": seeds,
        "budgets_s": list(args.budgets),
        "planners": list(args.planners),
        "hpso_methods": [label for label, _, _ in variants],
        "hpso_overrides": list(args.hpso_set),
        "check_rates": rates,
        "seconds": time.perf_counter() - started,
        "runs": records,
    }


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


def _json_safe(value: Any) -> Any:
    """The value with NaN and infinities as None (strict JSON)."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {key: _json_safe(item) for key, item in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(item) for item in value]
    return value


def write_outputs(report: dict[str, Any], out: Path) -> None:
    out.mkdir(parents=True, exist_ok=True)
    document = {**report, "summary": summary_rows(report), "quality": quality_rows(report)}
    (out / "peers.json").write_text(json.dumps(_json_safe(document), indent=1))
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


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--fields", type=int, default=5, help="generated fields per preset")
    parser.add_argument("--presets", nargs="+", default=["adult", "kid"])
    parser.add_argument("--first-seed", type=int, default=1, help="seed of the first field")
    parser.add_argument("--seeds", type=int, default=5, help="runs per planner, budget, map")
    parser.add_argument("--first-run-seed", type=int, default=0)
    parser.add_argument("--budgets", type=float, nargs="+", default=list(DEFAULT_BUDGETS))
    parser.add_argument("--planners", nargs="*", default=list(peers.PLANNERS))
    parser.add_argument(
        "--hpso-set",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="PlannerConfig override for the H-PSO rows (repeatable), e.g. iterations=60",
    )
    parser.add_argument("--quick", action="store_true", help="2 fields per preset, 2 seeds")
    parser.add_argument("--paths", action="store_true", help="keep OMPL's paths in the JSON")
    parser.add_argument("--out", type=Path, help="folder for peers.json, peers_runs.csv, .md")
    args = parser.parse_args(argv)
    if args.quick:
        args.fields, args.seeds = min(args.fields, 2), min(args.seeds, 2)
    for planner in args.planners:
        if planner not in peers.PLANNERS:
            parser.error(f"unknown planner {planner!r}; known: {', '.join(peers.PLANNERS)}")
    if args.fields < 0 or args.seeds < 1 or any(not b > 0 for b in args.budgets):
        parser.error("--fields must be >= 0, --seeds >= 1 and every budget > 0")
    peers.import_ompl()  # fail early with the install hint
    report = run(args)
    print(markdown(report))
    if args.out is not None:
        write_outputs(report, args.out)
        print(f"\nwritten: {args.out}/peers.json, peers_runs.csv, peers.md", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
