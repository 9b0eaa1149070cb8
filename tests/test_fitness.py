"""Fitness (eqs. 15-17) against an independent numpy brute force."""

from __future__ import annotations

import numpy as np
import pytest

import hpso_cpp as h
from conftest import brute_force_touch, random_map, reference_fitness


def random_path(rng: np.random.Generator, height: int, width: int, vertices: int) -> np.ndarray:
    path = np.column_stack(
        [rng.uniform(0, width - 1, vertices), rng.uniform(0, height - 1, vertices)]
    )
    # Some vertices on the map's edges and on exact pixel centres.
    if vertices > 2 and rng.random() < 0.5:
        path[1] = [0.0, rng.integers(0, height)]
    if rng.random() < 0.3:
        path[-1] = [rng.integers(0, width), height - 1.0]
    return path


def test_matches_brute_force_on_random_maps(rng: np.random.Generator) -> None:
    cases = 0
    on_obstacle_vertices = 0
    for _ in range(40):
        height, width = int(rng.integers(15, 90)), int(rng.integers(15, 90))
        bitmap = random_map(rng, height, width)
        problem = h.make_problem(bitmap, edge="free")
        for _ in range(8):
            vertices = int(rng.integers(2, 10))
            safety_width = float(rng.uniform(0.0, 15.0))
            path = random_path(rng, height, width, vertices)
            evaluator = h.FitnessEvaluator(problem.map, safety_width)
            result = evaluator.evaluate(path)
            expected_touch = brute_force_touch(bitmap, path, safety_width)
            length = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
            assert result.touch == expected_touch
            assert result.length == pytest.approx(length, rel=1e-12)
            assert result.collision_free == (expected_touch == 0)
            assert result.fitness == pytest.approx(
                reference_fitness(expected_touch, length, vertices)
            )
            on_obstacle_vertices += any(
                bitmap[int(np.floor(y + 0.5)), int(np.floor(x + 0.5))] for x, y in path
            )
            cases += 1
    assert cases == 320
    assert on_obstacle_vertices > 20  # the vertex weight was exercised


def test_fitness_above_k_bias_iff_collision_free(rng: np.random.Generator) -> None:
    bitmap = np.zeros((60, 60), dtype=np.uint8)
    bitmap[25:35, 20:40] = 1
    problem = h.make_problem(bitmap, safety_width=6.0, edge="free")
    paths = np.stack([random_path(rng, 60, 60, 3) for _ in range(300)])
    out = h.batch_fitness(problem, paths)
    assert out["collision_free"].any() and not out["collision_free"].all()
    np.testing.assert_array_equal(out["fitness"] > 400.0, out["collision_free"])


def test_batch_equals_single_on_any_thread_count(rng: np.random.Generator) -> None:
    bitmap = random_map(rng, 120, 100, rects=12)
    problem = h.make_problem(bitmap, safety_width=9.0, edge="free")
    paths = np.stack([random_path(rng, 120, 100, 8) for _ in range(500)])
    one = h.batch_fitness(problem, paths, threads=1)
    two = h.batch_fitness(problem, paths, threads=2)
    many = h.batch_fitness(problem, paths, threads=7)
    for key in ("fitness", "touch", "length", "collision_free"):
        np.testing.assert_array_equal(one[key], two[key])
        np.testing.assert_array_equal(one[key], many[key])
    singles = [h.path_fitness(problem, p).fitness for p in paths[:50]]
    np.testing.assert_array_equal(one["fitness"][:50], singles)


def test_hand_computed_wall_overlap() -> None:
    bitmap = np.zeros((100, 100), dtype=np.uint8)
    bitmap[:, 70:80] = 1
    problem = h.make_problem(bitmap, safety_width=10.0, edge="free")
    # The band around x = 66 reaches x <= 71: columns 70 and 71 of every row, once each
    # although the path revisits the rows.
    path = [[66, 99], [66, 20], [66, 60], [66, 0]]
    result = h.path_fitness(problem, path)
    assert result.touch == 200.0
    assert result.length == pytest.approx(79 + 40 + 60)
    clear = h.path_fitness(problem, [[20, 99], [20, 0]])
    assert clear.collision_free and clear.touch == 0.0
    assert clear.fitness == pytest.approx(reference_fitness(0.0, 99.0, 2))


def test_paper_constants_are_the_defaults() -> None:
    config = h.FitnessConfig()
    assert (config.k_touch, config.k_clear, config.k_bias) == (100.0, 100.0, 400.0)
    assert config.vertex_weight == 1000.0
    assert config.sigma(8) == pytest.approx(800.0 * 7 / 3)


def test_evaluator_keeps_the_map_alive() -> None:
    bitmap = np.zeros((30, 30), dtype=np.uint8)
    bitmap[10:20, 10:20] = 1
    evaluator = h.FitnessEvaluator(h.ObstacleMap(bitmap, edge=h.MapEdge.FREE), 2.0)
    del bitmap
    import gc

    gc.collect()
    assert evaluator.evaluate([[15, 29], [15, 0]]).touch == brute_force_touch(
        np.pad(np.ones((10, 10), np.uint8), 10), np.array([[15.0, 29], [15, 0]]), 2.0
    )
