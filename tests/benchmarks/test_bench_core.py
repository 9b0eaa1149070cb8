"""Benchmarks of the core through Python (pytest-benchmark).

Off in the normal suite (each body runs once as a smoke test); measure with

    .venv/bin/python -m pytest tests/benchmarks --benchmark-enable \
        --benchmark-columns=median,iqr,rounds
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import hpso_cpp as h

PATHS = 3000  # one H-PSO plan at the paper's budget: M = 10 particles x E = 300 iterations


@pytest.fixture(scope="module")
def problem() -> h.Problem:
    return h.default_problem()


def near_straight_paths(problem: h.Problem, count: int, vertices: int = 8) -> np.ndarray:
    """Bottom-to-top paths jittered around straight lines (a converging swarm)."""
    rng = np.random.default_rng(5)
    width, height = problem.map.width, problem.map.height
    s = np.linspace(0.0, 1.0, vertices)
    x0, x1 = rng.uniform(0, width - 1, (2, count, 1))
    xs = x0 + s * (x1 - x0) + rng.uniform(-0.02, 0.02, (count, vertices)) * width
    xs[:, [0, -1]] = np.c_[x0[:, 0], x1[:, 0]]
    ys = np.broadcast_to((height - 1) * (1 - s), (count, vertices))
    return np.stack([np.clip(xs, 0, width - 1), ys], axis=-1)


def random_paths(problem: h.Problem, count: int, vertices: int = 8) -> np.ndarray:
    """Bottom-to-top paths with interior vertices anywhere (a swarm's first iterations)."""
    rng = np.random.default_rng(6)
    width, height = problem.map.width, problem.map.height
    paths = np.stack(
        [
            rng.uniform(0, width - 1, (count, vertices)),
            rng.uniform(0, height - 1, (count, vertices)),
        ],
        axis=-1,
    )
    paths[:, 0, 1], paths[:, -1, 1] = height - 1, 0
    return paths


@pytest.mark.parametrize("kind", ["straight", "random"])
def test_fitness_one_call_per_path(benchmark: Any, problem: h.Problem, kind: str) -> None:
    paths = (near_straight_paths if kind == "straight" else random_paths)(problem, 300)
    evaluator = h.FitnessEvaluator(problem.map, problem.safety_width)

    def run() -> float:
        return sum(evaluator.evaluate(p).fitness for p in paths)

    assert benchmark(run) > 0


@pytest.mark.parametrize("threads", [1, 2])
@pytest.mark.parametrize("kind", ["straight", "random"])
def test_fitness_batch(benchmark: Any, problem: h.Problem, kind: str, threads: int) -> None:
    paths = (near_straight_paths if kind == "straight" else random_paths)(problem, PATHS)
    evaluator = h.FitnessEvaluator(problem.map, problem.safety_width)
    out = benchmark(evaluator.evaluate_batch, paths, threads)
    assert out["fitness"].shape == (PATHS,)


@pytest.mark.parametrize("form", ["BOUNDARY", "CENTROID"])
def test_potential_field(benchmark: Any, problem: h.Problem, form: str) -> None:
    config = h.FieldConfig(repulsion=getattr(h.RepulsionForm, form))
    field = benchmark(h.compute_potential_field, problem.map, problem.finish, config)
    assert np.asarray(field.net).shape == (problem.map.height, problem.map.width, 2)


def test_fitness_numpy_brute_force_baseline(benchmark: Any, problem: h.Problem) -> None:
    """The reference the tests check against: every pixel against every segment, in numpy.
    Measured beside the core so the speed-up is a same-run ratio."""
    from conftest import brute_force_touch

    paths = near_straight_paths(problem, 5)
    bitmap = np.asarray(problem.map.bitmap)

    def run() -> float:
        return sum(brute_force_touch(bitmap, p, problem.safety_width) for p in paths)

    # The brute force counts the map's own pixels: compare with nothing beyond its edge.
    unframed = h.problems.with_edge(problem, "free")
    expected = sum(h.path_fitness(unframed, p).touch for p in paths)
    assert benchmark(run) == expected
