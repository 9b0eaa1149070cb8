"""The numpy PSO-Native baseline: same fitness as the core, a working optimiser."""

from __future__ import annotations

import numpy as np
import pytest

import hpso_cpp as h
from conftest import random_map
from hpso_cpp.baseline import numpy_fitness, numpy_pso_native


def test_numpy_fitness_equals_the_core_on_random_paths() -> None:
    rng = np.random.default_rng(11)
    checked = 0
    for _ in range(20):
        bitmap = random_map(rng, int(rng.integers(30, 70)), int(rng.integers(30, 70)), rects=6)
        height, width = bitmap.shape
        problem = h.make_problem(bitmap, safety_width=float(rng.uniform(2.0, 14.0)), edge="free")
        for _ in range(8):
            n = int(rng.integers(2, 9))
            path = np.stack([rng.uniform(0, width - 1, n), rng.uniform(0, height - 1, n)], 1)
            ours = numpy_fitness(bitmap, path, problem.safety_width)
            core = h.path_fitness(problem, path)
            assert ours.touch == core.touch
            assert ours.length == pytest.approx(core.length, rel=1e-12)
            assert ours.fitness == pytest.approx(core.fitness, rel=1e-12)
            assert ours.collision_free == core.collision_free
            checked += 1
    assert checked == 160


def test_numpy_pso_native_finds_a_path_on_an_easy_map() -> None:
    bitmap = np.zeros((80, 60), np.uint8)
    bitmap[38:42, 20:40] = 1
    start, finish = ((30.0, 78.0), (30.0, 78.0)), ((0.0, 2.0), (59.0, 2.0))
    plan = numpy_pso_native(bitmap, start, finish, 8.0, iterations=40, seed=3)
    assert plan.score.collision_free
    assert plan.evaluations == 10 * 41
    assert plan.path[0] == pytest.approx(start[0])
    assert plan.path[-1][1] == pytest.approx(2.0)
    again = numpy_pso_native(bitmap, start, finish, 8.0, iterations=40, seed=3)
    assert np.array_equal(plan.path, again.path)
    problem = h.make_problem(bitmap, start=start[0], finish=finish, safety_width=8.0, edge="free")
    assert h.path_fitness(problem, plan.path).fitness == pytest.approx(plan.score.fitness)


def test_numpy_pso_native_rejects_bad_sizes() -> None:
    bitmap = np.zeros((10, 10), np.uint8)
    with pytest.raises(ValueError, match="particles"):
        numpy_pso_native(bitmap, ((5, 9), (5, 9)), ((0, 0), (9, 0)), 2.0, particles=0)
