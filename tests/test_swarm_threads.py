"""One swarm's particles on two threads (PlannerConfig.swarm_threads): the same plans as on one,
in plan() and plan_batch(), through the config's dict and JSON forms, and bad values refused."""

from __future__ import annotations

import json
import os
import select
import signal
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import hpso_cpp as h
from hpso_cpp import _core, planning

PSO_FAMILY = ["pso-native", "pso-pfn", "h-pso"]


@pytest.fixture(scope="module")
def blocks() -> h.PlanningContext:
    """A 160 x 120 map with two blocks between the bottom edge and the top."""
    bitmap = np.zeros((160, 120), dtype=np.uint8)
    bitmap[60:75, 10:55] = 1
    bitmap[95:105, 65:115] = 1
    return planning.context(h.make_problem(bitmap, safety_width=12.0, edge="free"))


def outcome(result: _core.PlanResult) -> tuple[object, ...]:
    """Everything of a plan but its wall times."""
    history = result.history
    return (
        result.status,
        result.path.tobytes(),
        result.fitness,
        result.touch,
        result.length,
        result.evaluations,
        result.iterations,
        result.restarts,
        result.seed,
        result.best_restart,
        result.best_iteration,
        result.first_free_restart,
        result.first_free_iteration,
        None if history is None else {k: np.asarray(v).tobytes() for k, v in history.items()},
    )


@pytest.mark.parametrize("method", PSO_FAMILY)
@pytest.mark.parametrize("history", [False, True])
def test_two_swarm_threads_plan_as_one(
    blocks: h.PlanningContext, method: str, history: bool
) -> None:
    for seed in range(6):
        plans = [
            planning.plan(
                blocks,
                h.PlannerConfig(iterations=60, record_history=history, swarm_threads=threads),
                method,
                seed,
            )
            for threads in (1, 2, 0)
        ]
        assert outcome(plans[0]) == outcome(plans[1]) == outcome(plans[2]), seed


def test_two_swarm_threads_with_an_evaluation_budget(blocks: h.PlanningContext) -> None:
    one, two = (
        planning.plan(
            blocks, h.PlannerConfig(max_evaluations=333, swarm_threads=threads), "h-pso", 8
        )
        for threads in (1, 2)
    )
    assert one.status == _core.PlanStatus.BUDGET
    assert outcome(one) == outcome(two)


@pytest.mark.parametrize("method", PSO_FAMILY)
def test_two_swarm_threads_score_fresh_swarms_as_one(method: str) -> None:
    # A closed wall: every attempt fails, so each restart's fresh swarm is scored on two
    # threads; few iterations and many particles make those scores most of the plan.
    closed = np.zeros((160, 120), dtype=np.uint8)
    closed[75:85, :] = 1
    context = planning.context(h.make_problem(closed, safety_width=12.0, edge="free"))
    for seed in range(3):
        plans = [
            planning.plan(
                context,
                h.PlannerConfig(
                    iterations=2, particles=40, check_reachability=False, swarm_threads=threads
                ),
                method,
                seed,
            )
            for threads in (1, 2, 0)
        ]
        assert plans[0].restarts == 3
        assert outcome(plans[0]) == outcome(plans[1]) == outcome(plans[2]), seed


def test_plan_batch_with_swarm_threads_equals_single_plans(blocks: h.PlanningContext) -> None:
    config = h.PlannerConfig(iterations=50, swarm_threads=2)
    serial = h.PlannerConfig(iterations=50, swarm_threads=1)
    singles = [outcome(planning.plan(blocks, serial, "h-pso", seed)) for seed in range(4)]
    for threads in (1, 2):
        batch = planning.plan_batch(blocks, range(4), config, "h-pso", threads=threads)
        assert [outcome(r) for r in batch] == singles


def test_plans_on_python_threads_with_automatic_swarm_threads(blocks: h.PlanningContext) -> None:
    config = h.PlannerConfig(iterations=50)  # swarm_threads=0: automatic
    serial = h.PlannerConfig(iterations=50, swarm_threads=1)
    with ThreadPoolExecutor(2) as pool:
        results = list(
            pool.map(lambda seed: planning.plan(blocks, config, "h-pso", seed), range(4))
        )
    assert [outcome(r) for r in results] == [
        outcome(planning.plan(blocks, serial, "h-pso", seed)) for seed in range(4)
    ]


def test_plans_forced_onto_two_swarm_threads_on_python_threads(blocks: h.PlanningContext) -> None:
    config = h.PlannerConfig(iterations=40, swarm_threads=2)
    serial = h.PlannerConfig(iterations=40, swarm_threads=1)
    seeds = [0, 1, 2, 0, 1, 2]
    with ThreadPoolExecutor(3) as pool:
        results = list(pool.map(lambda seed: planning.plan(blocks, config, "h-pso", seed), seeds))
    assert [outcome(r) for r in results] == [
        outcome(planning.plan(blocks, serial, "h-pso", seed)) for seed in seeds
    ]


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs os.fork")
@pytest.mark.filterwarnings("ignore:.*fork.*:DeprecationWarning")
def test_a_forked_child_plans_on_two_swarm_threads(blocks: h.PlanningContext) -> None:
    # The parent's plan leaves its helper thread parked; the child, which has no such thread,
    # plans with two swarm threads and must get the same plan (and not hang).
    config = h.PlannerConfig(iterations=60, swarm_threads=2)
    parent = repr(outcome(planning.plan(blocks, config, "h-pso", 3)))
    read_end, write_end = os.pipe()
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child
        code = 1
        try:
            os.close(read_end)
            child = repr(outcome(planning.plan(blocks, config, "h-pso", 3)))
            with os.fdopen(write_end, "w") as out:
                out.write(child)
            code = 0
        finally:
            os._exit(code)
    os.close(write_end)
    chunks: list[bytes] = []
    try:
        while True:
            ready, _, _ = select.select([read_end], [], [], 60.0)
            if not ready:
                os.kill(pid, signal.SIGKILL)
                pytest.fail("the forked child did not finish its plan within 60 s")
            chunk = os.read(read_end, 1 << 16)
            if not chunk:
                break
            chunks.append(chunk)
    finally:
        os.close(read_end)
        _, status = os.waitpid(pid, 0)
    assert os.waitstatus_to_exitcode(status) == 0
    assert b"".join(chunks).decode() == parent


def test_swarm_threads_in_the_dict_and_json_forms() -> None:
    config = h.PlannerConfig(swarm_threads=2)
    record = planning.config_to_dict(config)
    assert record["swarm_threads"] == 2
    back = planning.config_from_dict(_core.PlannerConfig, json.loads(json.dumps(record)))
    assert back.swarm_threads == 2
    assert h.PlannerConfig().swarm_threads == 0


@pytest.mark.parametrize("bad", [-1, 3, 100])
def test_bad_swarm_threads_are_refused(blocks: h.PlanningContext, bad: int) -> None:
    with pytest.raises(ValueError, match="swarm_threads"):
        h.PlannerConfig(swarm_threads=bad)
    config = h.PlannerConfig()
    config.swarm_threads = bad  # a setter does not validate; plan() does
    with pytest.raises(ValueError, match="swarm_threads"):
        planning.plan(blocks, config, "h-pso", 1)
