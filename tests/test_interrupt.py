"""Ctrl-C inside the core: each long call raises KeyboardInterrupt soon after SIGINT, and a
plan reports its progress to a callback.

Each call below would run far longer than the bound asserted (tens of seconds to minutes
uninterrupted), so a call that ignored the signal fails the test. The bounds are generous
for a loaded machine; the latency itself is measured by tools/bench_interrupt.py.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import hpso_cpp as h
from hpso_cpp import _core, _runner

#: How long after SIGINT a call may still run in these tests (the target is 100 ms).
BOUND_S = 5.0


@contextmanager
def sigint_after(delay: float) -> Iterator[list[float]]:
    """Sends SIGINT to this process `delay` seconds into the block; yields a list that then
    holds the time it was sent."""
    sent: list[float] = []

    def fire() -> None:
        time.sleep(delay)
        sent.append(time.perf_counter())
        os.kill(os.getpid(), signal.SIGINT)

    thread = threading.Thread(target=fire)
    thread.start()
    try:
        yield sent
    finally:
        thread.join()


def stops_soon(call: Callable[[], Any], delay: float = 0.5) -> float:
    """Runs `call` with SIGINT `delay` s in; asserts KeyboardInterrupt; returns the time
    from the signal to the exception."""
    returned = False
    with sigint_after(delay) as sent, pytest.raises(KeyboardInterrupt):
        call()
        returned = True
        time.sleep(BOUND_S + delay)  # the signal lands here, after the call
    assert sent and not returned, "the call ended before the signal"
    latency = time.perf_counter() - sent[0]
    assert latency < BOUND_S
    return latency


def _dotted_bitmap(size: int, spacing: int) -> np.ndarray:
    """A size x size map with a one-pixel obstacle every `spacing` pixels."""
    bitmap = np.zeros((size, size), np.uint8)
    bitmap[spacing // 2 :: spacing, spacing // 2 :: spacing] = 1
    return bitmap


def _squares_problem(count: int, size: int = 1000) -> h.Problem:
    rng = np.random.default_rng(1)
    bitmap = np.zeros((size, size), np.uint8)
    for x, y in rng.integers(5, size - 10, (count, 2)):
        bitmap[y : y + 3, x : x + 3] = 1
    return h.make_problem(
        bitmap,
        start=(0, size // 2),
        finish=((size - 1, 0), (size - 1, size - 1)),
        safety_width=4,
        edge="free",
    )


def test_a_long_plan_stops_on_sigint() -> None:
    context = h.PlanningContext(h.default_problem())
    config = _core.PlannerConfig(iterations=30_000_000, record_history=False, max_restarts=0)
    stops_soon(lambda: h.plan(context, config, seed=1))


def test_a_long_plan_batch_stops_on_sigint() -> None:
    contexts = [h.PlanningContext(h.default_problem())] * 6000
    stops_soon(lambda: h.plan_batch(contexts, range(6000), threads=2))


def test_a_plan_batch_stops_when_one_plan_runs_long() -> None:
    # With a stall limit the easy plans end at once and the blocked one runs on, on either
    # thread: the calling thread polls in its own plan or while it waits for the worker.
    bitmap = np.zeros((200, 160), np.uint8)
    bitmap[95:105, :] = 1
    blocked = h.PlanningContext(h.make_problem(bitmap, start=(80, 195), finish=((0, 5), (159, 5))))
    easy = h.PlanningContext(h.default_problem())
    config = _core.PlannerConfig(
        iterations=30_000_000,
        record_history=False,
        max_restarts=0,
        stall_iterations=20,
        check_reachability=False,  # else the blocked plan returns at once
    )
    contexts = [blocked] + [easy] * 10
    stops_soon(lambda: _core.plan_batch(contexts, list(range(11)), config, "h-pso", 2))


def test_a_long_optimum_stops_on_sigint() -> None:
    problem = _squares_problem(1500)  # about a minute uninterrupted, without the size limits
    stops_soon(lambda: _core.map_shortest_path(problem, max_outlines=0, max_outline_vertices=0))


def test_a_long_field_build_stops_on_sigint() -> None:
    bitmap = _dotted_bitmap(1000, 10)  # 10 000 obstacles, the per-obstacle field: minutes
    problem = h.make_problem(bitmap, start=(0, 500), finish=((999, 0), (999, 999)))
    config = _core.PotentialFieldConfig(repulsion=_core.RepulsionForm.CENTROID, exact=True)
    stops_soon(lambda: h.PlanningContext(problem, config))


def test_an_interrupted_plan_leaves_the_context_usable() -> None:
    context = h.PlanningContext(h.default_problem(), lazy_field=True)
    config = _core.PlannerConfig(iterations=30_000_000, record_history=False, max_restarts=0)
    stops_soon(lambda: h.plan(context, config, seed=1), delay=0.2)
    again = h.plan(context, _core.PlannerConfig(), seed=3)
    fresh = h.plan(h.PlanningContext(h.default_problem()), _core.PlannerConfig(), seed=3)
    np.testing.assert_array_equal(again.path, fresh.path)


def test_progress_reports_growing_iterations() -> None:
    seen: list[_core.PlanProgress] = []
    config = _core.PlannerConfig(iterations=20_000, record_history=False, max_restarts=0)
    result = h.plan(h.default_problem(), config, seed=1, progress=seen.append)
    assert seen, "no progress reported in a 20 000-iteration plan"
    iterations = [p.iteration for p in seen]
    assert iterations == sorted(iterations) and iterations[-1] <= result.iterations
    assert all(p.iterations == 20_000 and p.max_attempts == 1 for p in seen)
    assert seen[-1].evaluations <= result.evaluations
    # The callback changes nothing of the plan.
    np.testing.assert_array_equal(result.path, h.plan(h.default_problem(), config, seed=1).path)


def test_an_exception_in_the_progress_callback_stops_the_plan() -> None:
    class Stop(Exception):
        pass

    def stop(progress: _core.PlanProgress) -> None:
        raise Stop(progress.iteration)

    config = _core.PlannerConfig(iterations=30_000_000, record_history=False, max_restarts=0)
    started = time.perf_counter()
    with pytest.raises(Stop):
        h.plan(h.default_problem(), config, seed=1, progress=stop)
    assert time.perf_counter() - started < BOUND_S
    with pytest.raises(TypeError, match="progress"):
        h.plan(h.default_problem(), config, seed=1, progress=3)  # type: ignore[arg-type]


def _sleep_task(seconds: float) -> float:
    time.sleep(seconds)
    return seconds


def test_execute_on_a_pool_cancels_queued_work_on_sigint() -> None:
    tasks = [10.0] * 12  # a minute on two processes; the two running ones hold 9 s more
    started = time.perf_counter()
    stops_soon(lambda: _runner.execute(_sleep_task, tasks, workers=2, progress=False), delay=1.0)
    assert time.perf_counter() - started < 1.0 + BOUND_S


def test_cli_validate_with_a_pool_exits_130_soon_after_sigint(tmp_path: Path) -> None:
    env = dict(os.environ, PYTHONUNBUFFERED="1")
    command = [sys.executable, "-m", "hpso_cpp", "validate", "--trials", "200", "--workers", "2"]
    child = subprocess.Popen(
        [*command, "--verbose"], cwd=tmp_path, env=env, stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE, text=True,
    )  # fmt: skip
    assert child.stderr is not None
    lines: list[str] = []
    started = threading.Event()

    def read() -> None:
        assert child.stderr is not None
        for line in child.stderr:
            lines.append(line)
            if " tasks, ProcessPoolExecutor" in line:  # the pool's chunks are queued
                started.set()

    reader = threading.Thread(target=read)
    reader.start()
    try:
        assert started.wait(timeout=180), "".join(lines)
        time.sleep(1.0)
        sent = time.perf_counter()
        child.send_signal(signal.SIGINT)
        child.wait(timeout=60)
        stopped = time.perf_counter()
    finally:
        child.kill()
        reader.join()
        child.stderr.close()
    assert child.returncode == 130, "".join(lines)
    assert any("interrupted" in line for line in lines)
    assert stopped - sent < BOUND_S


def test_hpso_plan_shows_a_progress_bar_on_a_terminal(monkeypatch: pytest.MonkeyPatch) -> None:
    import io

    from hpso_cpp.cli import main

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    terminal = Terminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    main(["plan", "--seed", "1", "--iterations", "20000", "--restarts", "0", "--stall", "0"])
    shown = terminal.getvalue()
    assert "plan:" in shown and "/20000" in shown and "\r" in shown
    counts = [
        int(part.split("/20000")[0].split()[-1]) for part in shown.split("\r") if "/20000" in part
    ]
    assert len(counts) >= 2 and counts == sorted(counts)  # it moved while the plan ran


def test_plans_on_other_threads_match_and_hear_progress() -> None:
    import concurrent.futures

    context = h.PlanningContext(h.default_problem())
    config = _core.PlannerConfig(iterations=3000, record_history=False, max_restarts=0)
    here = h.plan(context, config, seed=5)
    seen: list[int] = []
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        quiet = pool.submit(h.plan, context, config, "h-pso", 5)
        heard = pool.submit(
            lambda: h.plan(context, config, seed=5, progress=lambda p: seen.append(p.iteration))
        )
        for result in (quiet.result(), heard.result()):
            np.testing.assert_array_equal(result.path, here.path)
    assert seen
