"""Fingerprints of the planners' output, to show that a refactoring changes no result
(``tools/golden.py``).

:func:`collect` plans with every method of Table 3 and with the corridor and refinement
variants on the default field and six generated fields (adult and kid), several seeds each,
history on (and off for the PSO family, which then scores lazily), and records each plan's
path, fitness, status, counters and history arrays as hashes of their bytes (floats compared
bit for bit). It also runs the refinement stage and the corridor search on their own and
``hpso_bench plan`` (when the binary exists), whose JSON it keeps without the timing fields.
"""

from __future__ import annotations

import hashlib
import json
import subprocess
from pathlib import Path
from typing import Any

import numpy as np

import hpso_cpp as h
from hpso_cpp import generator

METHODS = ["h-pso", "pso-pfn", "pso-native", "h-gsa", "gsa-pfn", "gsa-native", "ga-native"]
SEEDS = [1, 2, 3]
FIELDS = [(7, "adult"), (11, "adult"), (23, "adult"), (5, "kid"), (13, "kid"), (29, "kid")]
TIME_KEYS = ("ms", "machine", "throughput")


def _digest(array: Any) -> str:
    data = np.ascontiguousarray(np.asarray(array))
    return f"{data.dtype.str}{data.shape}:" + hashlib.sha256(data.tobytes()).hexdigest()[:24]


def _variants() -> dict[str, tuple[Any, list[str]]]:
    # The goldens hold the per-iteration history, which these configurations ask for.
    corridor = h.PlannerConfig(record_history=True)
    corridor.corridor_seed = True
    corridor.corridor_spread = 5.0
    corridor.refine = True
    corridor.stall_iterations = 5
    refine = h.PlannerConfig(record_history=True)
    refine.refine = True
    refine.stall_iterations = 10
    lazy = h.PlannerConfig()  # no history: the PSO family's lazy scoring
    return {
        "table3": (h.PlannerConfig(record_history=True), METHODS),
        "no-history": (lazy, ["h-pso", "pso-native"]),
        "corridor-spread-refine-stall5": (corridor, ["h-pso"]),
        "refine-stall10": (refine, ["h-pso"]),
    }


def _plan_record(result: Any) -> dict[str, Any]:
    record: dict[str, Any] = {
        "status": str(result.status),
        "fitness": float(result.fitness).hex(),
        "length": float(result.length).hex(),
        "touch": float(result.touch).hex(),
        "iterations": result.iterations,
        "restarts": result.restarts,
        "evaluations": result.evaluations,
        "best": [result.best_restart, result.best_iteration],
        "first_free": [result.first_free_restart, result.first_free_iteration],
        "path": _digest(result.path),
        "unrefined_path": _digest(result.unrefined_path),
        "corridor_path": _digest(result.corridor_path),
        "corridor_seeded": result.corridor_seeded,
        "refine_candidates": result.refine_candidates,
        "refine_checks": result.refine_stats.segment_checks,
        "corridor_expanded": result.corridor_stats.expanded,
    }
    for key, values in sorted(result.history.items()):
        record["history." + key] = _digest(values)
    return record


def _problems() -> dict[str, Any]:
    problems = {"default": h.default_problem()}
    for seed, kind in FIELDS:
        problems[f"{kind}-{seed}"] = h.problem_from_field(generator.random_field(seed, kind))
    return problems


def _bench(bench: Path) -> dict[str, Any]:
    if not bench.is_file():
        return {}
    runs = {f"plan-{m}": ["--method", m, "--runs", "3", "--iterations", "40"] for m in METHODS}
    runs["plan-corridor"] = [
        "--runs",
        "3",
        "--refine",
        "--stall",
        "10",
        "--corridor",
        "5",
        "--spread",
        "5",
    ]
    runs["plan-generated"] = ["--generated", "4", "--runs", "2", "--refine", "--stall", "5"]
    out: dict[str, Any] = {}
    for name, args in runs.items():
        text = subprocess.run(
            [str(bench), "plan", *args, "--json"], check=True, capture_output=True, text=True
        ).stdout
        data = json.loads(text)
        out[name] = {k: v for k, v in data.items() if not any(t in k for t in TIME_KEYS)}
    return out


def collect(bench: Path, check_reachability: bool = True) -> dict[str, Any]:
    """Every fingerprint, keyed by problem, variant, method and seed; ``bench`` is the
    ``hpso_bench`` binary (its fingerprints are left out when it does not exist).
    ``check_reachability=False`` plans without the reachability check: on these problems,
    where a way exists, the fingerprints must not change."""
    out: dict[str, Any] = {}
    for pname, problem in _problems().items():
        context = h.PlanningContext(problem)
        for vname, (config, methods) in _variants().items():
            config.check_reachability = check_reachability
            for method in methods:
                for seed in SEEDS:
                    result = h.plan(context, config, method, seed=seed)
                    out[f"{pname}/{vname}/{method}/{seed}"] = _plan_record(result)
        swarm = h.plan(context, h.PlannerConfig(), "h-pso", seed=1)
        refined, stats = h.refine_path(context, swarm.path)
        out[f"{pname}/refine_path"] = [_digest(refined), stats.segment_checks, stats.rounds]
        corridor, cstats = h.corridor_path(context)
        out[f"{pname}/corridor_path"] = [
            None if corridor is None else _digest(corridor),
            cstats.expanded,
            cstats.sight_checks,
        ]
    out["bench"] = _bench(bench)
    return out


def differences(before: dict[str, Any], now: dict[str, Any]) -> list[str]:
    """The keys whose fingerprints differ between two collections, as read back from JSON."""
    return sorted(k for k in set(before) | set(now) if before.get(k) != now.get(k))
