"""Benchmarks of planning through Python (pytest-benchmark).

Off in the normal suite (each body runs once as a smoke test); measure with

    .venv/bin/python -m pytest tests/benchmarks/test_bench_plan.py --benchmark-enable \
        --benchmark-columns=median,iqr,rounds

H-PSO at the paper's budget (M = 10, N = 8, E = 300, up to 3 restarts) on the default field,
20 fixed seeds: one plan at a time from Python, then the same 20 in one plan_batch call;
each with per-iteration history (every path scored exactly) and without (the default of
hpso_bench: the PSO family then skips exact scores that cannot change the plan).

When measuring, the session keeps freed buffers for reuse (tests/conftest.py), for
every benchmark alike.
"""

from __future__ import annotations

from typing import Any

import pytest

import hpso_cpp as h
from hpso_cpp import fields, planning

SEEDS = list(range(1, 21))


@pytest.fixture(scope="module")
def problem() -> h.Problem:
    return h.default_problem()


@pytest.fixture(scope="module")
def context(problem: h.Problem) -> h.PlanningContext:
    return planning.context(problem)


@pytest.fixture(scope="module", params=[True, False], ids=["history", "no-history"])
def config(request: pytest.FixtureRequest) -> h.PlannerConfig:
    return h.PlannerConfig(record_history=bool(request.param))


def test_planning_context(benchmark: Any, problem: h.Problem) -> None:
    """What plan() pays on every call when given a Problem instead of a context."""
    built = benchmark(planning.context, problem)
    assert built.problem.map.shape == problem.map.shape


#: The two fast planners of BENCHMARKS.md: the corridor search and the refinement alone, and
#: H-PSO around the corridor (stall 5, the headline planner); and the paper's H-PSO (its
#: defaults and budget). The rows without a suffix run PlannerConfig's defaults (no history;
#: these count for the one-shot targets); the swarms also with the per-iteration history,
#: which scores every path exactly (the plans are the same), or on a set number of swarm
#: threads.
ONE_SHOT = {
    "no-swarm": h.PlannerConfig(
        corridor_seed=True, refine=True, particles=1, iterations=0, max_restarts=0
    ),
    "around-corridor": h.PlannerConfig(
        corridor_seed=True, corridor_spread=5.0, refine=True, stall_iterations=5
    ),
    "around-corridor-history": h.PlannerConfig(
        corridor_seed=True,
        corridor_spread=5.0,
        refine=True,
        stall_iterations=5,
        record_history=True,
    ),
    "paper": h.PlannerConfig(),
    "paper-history": h.PlannerConfig(record_history=True),
    # The paper's H-PSO with its swarm on one thread and on two (the default decides itself).
    "paper-swarm-1": h.PlannerConfig(swarm_threads=1),
    "paper-swarm-2": h.PlannerConfig(swarm_threads=2),
}


@pytest.mark.parametrize("lazy", [False, True], ids=["eager-field", "lazy-field"])
@pytest.mark.parametrize("planner", list(ONE_SHOT))
def test_one_shot_from_a_bitmap(benchmark: Any, planner: str, lazy: bool) -> None:
    """A new bitmap, one plan: the obstacle map's analysis, the context and the plan, as a
    robot pays it on every fresh camera map. A lazy context skips the potential field when
    the plan does not apply it."""
    bitmap, _ = fields.default_field().rasterise(0.01)
    reference = h.default_problem()
    config = ONE_SHOT[planner]

    def run() -> h.PlanResult:
        problem = h.make_problem(
            h.ObstacleMap(bitmap, 0.01),
            start=reference.start,
            finish=reference.finish,
            safety_width=reference.safety_width,
        )
        return h.plan(planning.context(problem, lazy_field=lazy), config, "h-pso", 1)

    result = benchmark(run)
    assert result.collision_free


def test_plan_one_by_one(
    benchmark: Any, context: h.PlanningContext, config: h.PlannerConfig
) -> None:
    def run() -> list[h.PlanResult]:
        return [h.plan(context, config, "h-pso", seed) for seed in SEEDS]

    results = benchmark(run)
    assert sum(r.collision_free for r in results) >= len(SEEDS) // 2


@pytest.mark.parametrize("threads", [1, 2])
def test_plan_batch(
    benchmark: Any, context: h.PlanningContext, config: h.PlannerConfig, threads: int
) -> None:
    results = benchmark(h.plan_batch, context, SEEDS, config, "h-pso", threads=threads)
    assert [r.seed for r in results] == SEEDS
    assert sum(r.collision_free for r in results) >= len(SEEDS) // 2


#: Iterations of the numpy baseline per round: a full plan (E = 300) takes minutes.
NUMPY_ITERATIONS = 3


def test_numpy_pso_native_baseline(benchmark: Any, problem: h.Problem) -> None:
    """PSO-Native in plain numpy (hpso_cpp.baseline) on the same field: its cost per
    evaluation against the core's pso-native gives the "written in Python" speed ratio."""
    from hpso_cpp.baseline import numpy_pso_native

    bitmap = problem.map.bitmap
    start = (tuple(problem.start.a), tuple(problem.start.b))
    finish = (tuple(problem.finish.a), tuple(problem.finish.b))
    plan = benchmark.pedantic(
        numpy_pso_native,
        args=(bitmap, start, finish, problem.safety_width),
        kwargs={"iterations": NUMPY_ITERATIONS, "seed": 1},
        rounds=3,
        iterations=1,
    )
    assert plan.evaluations == 10 * (NUMPY_ITERATIONS + 1)


def test_core_pso_native(benchmark: Any, context: h.PlanningContext) -> None:
    """The core's pso-native at the same budget as the numpy baseline."""
    config = h.PlannerConfig(iterations=NUMPY_ITERATIONS, max_restarts=0, record_history=False)
    result = benchmark(h.plan, context, config, "pso-native", 1)
    assert result.evaluations == 10 * (NUMPY_ITERATIONS + 1)
