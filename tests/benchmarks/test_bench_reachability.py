"""Benchmarks of the reachability check and of the no-way answer (pytest-benchmark).

Off in the normal suite (each body runs once as a smoke test); measure with

    .venv/bin/python -m pytest tests/benchmarks/test_bench_reachability.py --benchmark-enable \
        --benchmark-columns=median,iqr,rounds

On the 512 x 512 maps of the plan scaling table (``experiments.plan_scaling``): the check
alone (``check_reachability``, a threshold and a connected-components pass; it should cost
milliseconds), and the headline planner on a fresh context of the closed noise map, where the
check answers "no way" before any search (issue 16: at most 100 ms on 512 x 512 maps).
"""

from __future__ import annotations

from typing import Any

import pytest

import hpso_cpp as h
from hpso_cpp import planning
from hpso_cpp.experiments import plan_scaling

MAPS = {
    "noise-512-closed": (plan_scaling.noise_bitmap, 40.0),
    "rooms-512-open": (plan_scaling.rooms_bitmap, 20.0),
}


@pytest.fixture(scope="module", params=sorted(MAPS))
def problem(request: pytest.FixtureRequest) -> h.Problem:
    make, width = MAPS[str(request.param)]
    return plan_scaling.problem_on(make(), width)


def test_check_reachability(benchmark: Any, problem: h.Problem) -> None:
    reach = benchmark(h.check_reachability, problem)
    assert isinstance(reach, h.Reach)


def test_headline_no_way_on_a_fresh_context(benchmark: Any) -> None:
    problem = plan_scaling.problem_on(plan_scaling.noise_bitmap(), 40.0)
    config = plan_scaling.headline_config()

    def fresh() -> h.PlanResult:
        return planning.plan(planning.context(problem, lazy_field=True), config, seed=1)

    result = benchmark(fresh)
    assert result.status == h.PlanStatus.NO_WAY
