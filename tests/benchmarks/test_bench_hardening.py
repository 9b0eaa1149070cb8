"""Benchmarks of inputs the hardening work made tractable (pytest-benchmark).

Off in the normal suite (each body runs once as a smoke test); measure with

    .venv/bin/python -m pytest tests/benchmarks/test_bench_hardening.py --benchmark-enable \
        --benchmark-columns=median,iqr,rounds
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

import hpso_cpp as h


def obstacle_walk(vertices: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """A 450 x 350 map with one 250 x 250 obstacle and a random walk of short hops (up to
    1.5 px per axis) inside it: every vertex lies on an obstacle pixel."""
    bitmap = np.zeros((450, 350), np.uint8)
    bitmap[100:350, 50:300] = 1
    rng = np.random.default_rng(seed)
    walk = np.cumsum(rng.uniform(-1.5, 1.5, (vertices, 2)), axis=0)
    lo, span = np.array([52.0, 102.0]), np.array([245.0, 245.0])
    folded = np.abs(np.mod(walk, 2.0 * span) - span)  # a triangle wave stays in [0, span]
    return bitmap, lo + folded


@pytest.mark.parametrize("vertices", [20_000, 200_000])
@pytest.mark.parametrize("safety_width", [40.0, 1.0])
def test_path_fitness_many_vertices_on_obstacles(
    benchmark: Any, safety_width: float, vertices: int
) -> None:
    bitmap, path = obstacle_walk(vertices)
    problem = h.make_problem(
        bitmap,
        start=tuple(path[0]),
        finish=(tuple(path[-1]), tuple(path[-1])),
        safety_width=safety_width,
    )
    result = benchmark(h.path_fitness, problem, path)
    assert result.touch >= 1000.0 * 100  # the walk visits hundreds of pixels, each 1000
