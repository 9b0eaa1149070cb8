"""ObstacleMap: components and distance map against OpenCV and numpy; buffer handling."""

from __future__ import annotations

import gc
from collections.abc import Callable

import cv2
import numpy as np
import pytest

import hpso_cpp as h
from conftest import random_map


def brute_force_distance(bitmap: np.ndarray) -> np.ndarray:
    """Distance from every pixel centre to the nearest obstacle pixel centre (reference)."""
    height, width = bitmap.shape
    ys, xs = np.mgrid[0:height, 0:width]
    centres = np.stack([xs.ravel(), ys.ravel()], axis=1).astype(np.float64)
    obstacles = centres[bitmap.ravel() != 0]
    d2 = np.sum((centres[:, None, :] - obstacles[None, :, :]) ** 2, axis=2)
    return np.sqrt(d2.min(axis=1)).reshape(height, width)


def opencv_distance(bitmap: np.ndarray) -> np.ndarray:
    free = (bitmap == 0).astype(np.uint8)
    return np.asarray(cv2.distanceTransform(free, cv2.DIST_L2, cv2.DIST_MASK_PRECISE))


def seeded_maps(count: int, seed: int, max_side: int = 90) -> list[np.ndarray]:
    """Random maps of random sizes (1 to max_side), some with values other than 1."""
    rng = np.random.default_rng(seed)
    maps = []
    for i in range(count):
        height, width = int(rng.integers(1, max_side)), int(rng.integers(1, max_side))
        bitmap = random_map(rng, height, width, rects=int(rng.integers(1, 12)))
        if i % 3 == 0:
            bitmap = bitmap * rng.integers(1, 256, size=bitmap.shape).astype(np.uint8)
        maps.append(bitmap)
    return maps


def test_components_match_opencv() -> None:
    """Labels, areas, centroids and boxes equal cv2's 8-connected components."""
    checked_obstacles = 0
    for bitmap in seeded_maps(150, seed=101):
        obstacle_map = h.ObstacleMap(bitmap, 0.01, edge=h.MapEdge.FREE)
        count, labels, stats, centroids = cv2.connectedComponentsWithStats(
            (bitmap != 0).astype(np.uint8), connectivity=8, ltype=cv2.CV_32S
        )
        assert obstacle_map.labels.dtype == np.int32
        np.testing.assert_array_equal(obstacle_map.labels, labels)
        assert len(obstacle_map.obstacles) == count - 1
        for k, obstacle in enumerate(obstacle_map.obstacles, start=1):
            assert obstacle.label == k
            assert obstacle.area == stats[k, cv2.CC_STAT_AREA]
            np.testing.assert_allclose(obstacle.centroid, centroids[k], rtol=0, atol=1e-9)
            assert obstacle.bbox == tuple(
                int(v)
                for v in stats[
                    k, [cv2.CC_STAT_LEFT, cv2.CC_STAT_TOP, cv2.CC_STAT_WIDTH, cv2.CC_STAT_HEIGHT]
                ]
            )
            checked_obstacles += 1
        assert obstacle_map.obstacle_pixels == np.count_nonzero(bitmap)
    assert checked_obstacles > 500


def test_components_diagonal_touch_is_one_obstacle() -> None:
    """8-connectivity: pixels touching at a corner form one obstacle (hand-built)."""
    bitmap = np.zeros((5, 6), dtype=np.uint8)
    bitmap[0, 0] = bitmap[1, 1] = bitmap[2, 2] = 1  # one diagonal chain
    bitmap[4, 5] = 1  # a separate pixel
    obstacle_map = h.ObstacleMap(bitmap, edge=h.MapEdge.FREE)
    assert [o.area for o in obstacle_map.obstacles] == [3, 1]
    np.testing.assert_allclose(obstacle_map.obstacles[0].centroid, [1.0, 1.0])
    np.testing.assert_allclose(obstacle_map.obstacles[1].centroid, [5.0, 4.0])
    assert obstacle_map.obstacles[0].bbox == (0, 0, 3, 3)


def test_distance_matches_opencv() -> None:
    """Distance map equals cv2's exact L2 transform of the free mask (atol 1e-3)."""
    compared = 0
    for bitmap in seeded_maps(120, seed=202):
        if not bitmap.any():
            continue
        distance = h.ObstacleMap(bitmap, edge=h.MapEdge.FREE).distance
        assert distance.dtype == np.float32
        np.testing.assert_allclose(distance, opencv_distance(bitmap), rtol=0, atol=1e-3)
        assert np.all(distance[bitmap != 0] == 0.0)
        compared += 1
    assert compared > 100


def test_distance_matches_brute_force_on_small_maps() -> None:
    """Distance map equals the nearest obstacle pixel centre found by brute force."""
    for bitmap in seeded_maps(60, seed=303, max_side=30):
        if not bitmap.any():
            continue
        distance = h.ObstacleMap(bitmap, edge=h.MapEdge.FREE).distance
        np.testing.assert_allclose(distance, brute_force_distance(bitmap), rtol=1e-6, atol=1e-4)


def test_distance_hand_computed() -> None:
    """One obstacle pixel at (x=1, y=2): distance is the Euclidean norm of the offset."""
    bitmap = np.zeros((4, 5), dtype=np.uint8)
    bitmap[2, 1] = 1
    distance = h.ObstacleMap(bitmap, edge=h.MapEdge.FREE).distance
    assert distance[2, 1] == 0.0
    assert distance[2, 4] == pytest.approx(3.0, abs=1e-3)
    assert distance[0, 0] == pytest.approx(np.sqrt(5.0), abs=1e-3)
    assert distance[0, 4] == pytest.approx(np.sqrt(13.0), abs=1e-3)


def test_map_without_obstacles_is_inf_everywhere() -> None:
    obstacle_map = h.ObstacleMap(np.zeros((7, 9), dtype=np.uint8), edge=h.MapEdge.FREE)
    assert obstacle_map.obstacles == []
    assert obstacle_map.obstacle_pixels == 0
    assert np.all(np.isposinf(obstacle_map.distance))
    assert np.all(obstacle_map.labels == 0)


def test_properties_and_occupied() -> None:
    rng = np.random.default_rng(404)
    bitmap = random_map(rng, 23, 31)
    obstacle_map = h.ObstacleMap(bitmap, 0.02, edge=h.MapEdge.FREE)
    assert obstacle_map.shape == (23, 31)
    assert (obstacle_map.height, obstacle_map.width) == (23, 31)
    assert obstacle_map.resolution == 0.02
    occupied = np.array([[obstacle_map.occupied(x, y) for x in range(31)] for y in range(23)])
    np.testing.assert_array_equal(occupied, bitmap != 0)
    assert not obstacle_map.occupied(-1, 0) and not obstacle_map.occupied(31, 0)
    assert not obstacle_map.occupied(0, 23)


def test_contiguous_uint8_is_not_copied() -> None:
    bitmap = np.zeros((12, 17), dtype=np.uint8)
    bitmap[3:6, 4:9] = 1
    obstacle_map = h.ObstacleMap(bitmap, edge=h.MapEdge.FREE)
    assert np.shares_memory(obstacle_map.bitmap, bitmap)
    np.testing.assert_array_equal(obstacle_map.bitmap, bitmap)


@pytest.mark.parametrize(
    "make_view",
    [
        pytest.param(lambda a: a.T, id="transposed"),
        pytest.param(lambda a: a[::2, ::3], id="strided"),
        pytest.param(lambda a: a[::-1, 1:], id="reversed"),
        pytest.param(lambda a: np.asfortranarray(a), id="fortran"),
        pytest.param(lambda a: a != 0, id="bool"),
        pytest.param(lambda a: (a != 0).T, id="bool-transposed"),
    ],
)
def test_other_layouts_equal_a_contiguous_copy(
    make_view: Callable[[np.ndarray], np.ndarray],
) -> None:
    rng = np.random.default_rng(505)
    base = random_map(rng, 40, 50, rects=10) * np.uint8(3)
    view = make_view(base)
    before = view.copy()
    reference = h.ObstacleMap(np.ascontiguousarray(view, dtype=np.uint8), edge=h.MapEdge.FREE)
    obstacle_map = h.ObstacleMap(view, edge=h.MapEdge.FREE)
    assert obstacle_map.shape == view.shape
    np.testing.assert_array_equal(obstacle_map.bitmap != 0, view != 0)
    np.testing.assert_array_equal(obstacle_map.labels, reference.labels)
    np.testing.assert_array_equal(obstacle_map.distance, reference.distance)
    assert [o.area for o in obstacle_map.obstacles] == [o.area for o in reference.obstacles]
    np.testing.assert_array_equal(view, before)  # the caller's array is untouched


def test_bool_bitmap_becomes_zero_one() -> None:
    bitmap = np.zeros((6, 6), dtype=bool)
    bitmap[1:3, 2:5] = True
    obstacle_map = h.ObstacleMap(bitmap, edge=h.MapEdge.FREE)
    assert obstacle_map.bitmap.dtype == np.uint8
    np.testing.assert_array_equal(obstacle_map.bitmap, bitmap.astype(np.uint8))
    assert obstacle_map.obstacles[0].area == 6


def test_returned_arrays_are_read_only() -> None:
    bitmap = np.zeros((8, 8), dtype=np.uint8)
    bitmap[2:4, 2:4] = 1
    obstacle_map = h.ObstacleMap(bitmap, edge=h.MapEdge.FREE)
    for array in (obstacle_map.bitmap, obstacle_map.labels, obstacle_map.distance):
        assert not array.flags.writeable
        with pytest.raises(ValueError, match="read-only"):
            array[0, 0] = 1


def test_user_array_is_never_modified() -> None:
    """Values other than 0/1 stay as given; nothing is written into the buffer."""
    rng = np.random.default_rng(606)
    bitmap = random_map(rng, 30, 30) * rng.integers(1, 256, size=(30, 30)).astype(np.uint8)
    before = bitmap.copy()
    obstacle_map = h.ObstacleMap(bitmap, edge=h.MapEdge.FREE)
    _ = (obstacle_map.labels, obstacle_map.distance, obstacle_map.obstacles)
    h.compute_potential_field(obstacle_map, h.Segment([0.0, 0.0], [29.0, 0.0]))
    np.testing.assert_array_equal(bitmap, before)
    np.testing.assert_array_equal(obstacle_map.bitmap, before)


@pytest.mark.parametrize("value", [0, 1, 255])
def test_one_by_one_maps(value: int) -> None:
    obstacle_map = h.ObstacleMap(np.full((1, 1), value, dtype=np.uint8), edge=h.MapEdge.FREE)
    assert obstacle_map.shape == (1, 1)
    if value:
        assert len(obstacle_map.obstacles) == 1
        obstacle = obstacle_map.obstacles[0]
        assert (obstacle.area, obstacle.bbox) == (1, (0, 0, 1, 1))
        np.testing.assert_array_equal(obstacle.centroid, [0.0, 0.0])
        assert obstacle_map.labels[0, 0] == 1 and obstacle_map.distance[0, 0] == 0.0
    else:
        assert obstacle_map.obstacles == []
        assert np.isposinf(obstacle_map.distance[0, 0]) and obstacle_map.labels[0, 0] == 0


def test_map_keeps_the_buffer_alive() -> None:
    rng = np.random.default_rng(707)
    bitmap = random_map(rng, 64, 48) * np.uint8(9)
    expected = bitmap.copy()
    obstacle_map = h.ObstacleMap(bitmap, edge=h.MapEdge.FREE)
    del bitmap
    gc.collect()
    np.testing.assert_array_equal(obstacle_map.bitmap, expected)
    # Derived data still matches the original content.
    np.testing.assert_allclose(obstacle_map.distance, opencv_distance(expected), atol=1e-3)


def test_views_keep_the_map_alive() -> None:
    bitmap = np.zeros((20, 20), dtype=np.uint8)
    bitmap[5:10, 5:10] = 1
    labels = h.ObstacleMap(bitmap.copy(), edge=h.MapEdge.FREE).labels
    distance = h.ObstacleMap(bitmap.copy(), edge=h.MapEdge.FREE).distance
    gc.collect()
    np.testing.assert_array_equal(labels, bitmap.astype(np.int32))
    np.testing.assert_allclose(distance, opencv_distance(bitmap), atol=1e-3)


def test_writes_to_the_viewed_array_do_not_change_the_map() -> None:
    bitmap = np.zeros((60, 40), np.uint8)
    problem = h.make_problem(
        bitmap, start=(20, 59), finish=((0, 0), (39, 0)), safety_width=6, edge="free"
    )
    path = np.array([[20.0, 59.0], [20.0, 30.0], [20.0, 0.0]])
    before = h.path_fitness(problem, path)
    bitmap[25:35, 10:30] = 1  # a wall across the path, after the map was built
    after = h.path_fitness(problem, path)
    assert (after.fitness, after.touch) == (before.fitness, before.touch)
    assert problem.map.obstacle_pixels == 0
    rebuilt = h.make_problem(
        bitmap, start=(20, 59), finish=((0, 0), (39, 0)), safety_width=6, edge="free"
    )
    assert h.path_fitness(rebuilt, path).touch > 0
