"""Potential field (eqs. 1-6, PAPER_NOTES.md) against hand-computed values and numpy."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

import hpso_cpp as h
from conftest import random_map
from hpso_cpp import _core

# No cutoff; tau and K_Decay small enough that both branches of eq. 5 occur on small maps.
SHAPE = {"tau": 8.0, "k_decay": 1.3, "q_robot": 1.2, "k_region": 1000.0, "cutoff": 0.0}
CENTROID = h.FieldConfig(repulsion=h.RepulsionForm.CENTROID, **SHAPE)
BOUNDARY = h.FieldConfig(repulsion=h.RepulsionForm.BOUNDARY, **SHAPE)
DEFAULT_NO_CUTOFF = h.FieldConfig(cutoff=0.0)


# --------------------------------------------------------------------------------------------
# numpy references


def pixel_centres(height: int, width: int) -> np.ndarray:
    """(H, W, 2) float64 array of pixel centres (x, y)."""
    ys, xs = np.mgrid[0:height, 0:width]
    return np.stack([xs, ys], axis=-1).astype(np.float64)


def ref_repulsion(offset: np.ndarray, charge: float, config: h.FieldConfig) -> np.ndarray:
    """Eq. 5 for offsets (..., 2): q_R q_I R_unit, decaying exp(-K (|R| - tau) / tau)."""
    distance = np.linalg.norm(offset, axis=-1, keepdims=True)
    decay = np.exp(-config.k_decay * (distance - config.tau) / config.tau)
    magnitude = config.q_robot * charge * np.where(distance > config.tau, decay, 1.0)
    safe = np.where(distance > 0, distance, 1.0)
    return np.where(distance > 0, magnitude * offset / safe, 0.0)


def ref_attraction(
    height: int, width: int, a: np.ndarray, b: np.ndarray, config: h.FieldConfig
) -> np.ndarray:
    """q_R q_L times the unit vector to the nearest point of the finish segment."""
    p = pixel_centres(height, width)
    d = b - a
    t = np.clip(((p - a) @ d) / float(d @ d), 0.0, 1.0)
    v = a + t[..., None] * d - p
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return config.q_robot * config.q_line * np.where(n > 0, v / np.where(n > 0, n, 1.0), 0.0)


def components(bitmap: np.ndarray) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    return cv2.connectedComponentsWithStats((bitmap != 0).astype(np.uint8), connectivity=8)


def ref_centroid_field(bitmap: np.ndarray, config: h.FieldConfig) -> np.ndarray:
    """Sum over obstacles of eq. 5 with R = pixel - centroid (eq. 1), no cutoff."""
    count, _, stats, centroids = components(bitmap)
    p = pixel_centres(*bitmap.shape)
    field = np.zeros(p.shape)
    for k in range(1, count):
        field += ref_repulsion(
            p - centroids[k], stats[k, cv2.CC_STAT_AREA] / config.k_region, config
        )
    return field


def ref_boundary_field(bitmap: np.ndarray, config: h.FieldConfig) -> tuple[np.ndarray, np.ndarray]:
    """Boundary form by brute force, no cutoff.

    Outside obstacle I: eq. 5 with R = pixel - nearest pixel of I. Inside I: q_R q_I towards
    the nearest pixel not in I. Also returns a mask of pixels where some nearest pixel is
    not unique (a tie, where any of the tied pixels is a correct answer).
    """
    height, width = bitmap.shape
    count, labels, stats, _ = components(bitmap)
    p = pixel_centres(height, width).reshape(-1, 2)
    flat = labels.ravel()
    field = np.zeros_like(p)
    tie = np.zeros(len(p), dtype=bool)
    for k in range(1, count):
        charge = stats[k, cv2.CC_STAT_AREA] / config.k_region
        mine = flat == k
        for inside, targets, sources in ((False, ~mine, p[mine]), (True, mine, p[~mine])):
            if not sources.size or not targets.any():
                continue
            d2 = np.sum((p[targets, None, :] - sources[None, :, :]) ** 2, axis=2)
            best = d2.min(axis=1)
            tie[targets] |= np.count_nonzero(d2 <= best[:, None] + 1e-9, axis=1) > 1
            nearest = sources[np.argmin(d2, axis=1)]
            if inside:
                out = nearest - p[targets]
                field[targets] += (
                    config.q_robot * charge * out / np.linalg.norm(out, axis=1, keepdims=True)
                )
            else:
                field[targets] += ref_repulsion(p[targets] - nearest, charge, config)
    return field.reshape(height, width, 2), tie.reshape(height, width)


def relative_error(got: np.ndarray, expected: np.ndarray) -> np.ndarray:
    """Per pixel |got - expected| / |expected| (vectors in the last axis)."""
    norm = np.linalg.norm(expected, axis=-1)
    return np.linalg.norm(got - expected, axis=-1) / np.maximum(norm, 1e-12)


def separated_rectangles(
    rng: np.random.Generator, height: int, width: int, count: int
) -> np.ndarray:
    """Axis-aligned rectangles at least 2 px apart (convex, one component each)."""
    bitmap = np.zeros((height, width), dtype=np.uint8)
    placed = 0
    while placed < count:
        w, hgt = int(rng.integers(1, width // 3)), int(rng.integers(1, height // 3))
        x, y = int(rng.integers(0, width - w)), int(rng.integers(0, height - hgt))
        if bitmap[max(0, y - 2) : y + hgt + 2, max(0, x - 2) : x + w + 2].any():
            continue
        bitmap[y : y + hgt, x : x + w] = 1
        placed += 1
    return bitmap


def top_edge(width: int) -> h.Segment:
    return h.Segment([0.0, 0.0], [width - 1.0, 0.0])


# --------------------------------------------------------------------------------------------
# eq. 5, attraction direction, influence radius


def test_repulsion_inside_tau_is_constant() -> None:
    config = h.FieldConfig(tau=10.0, k_decay=3.0, q_robot=1.5)
    np.testing.assert_allclose(h.repulsion([3.0, 4.0], 0.4, config), [0.36, 0.48], rtol=1e-12)
    np.testing.assert_allclose(h.repulsion([-0.3, 0.4], 0.4, config), [-0.36, 0.48], rtol=1e-12)
    # |R| = tau exactly is still the constant branch.
    np.testing.assert_allclose(h.repulsion([0.0, -10.0], 0.4, config), [0.0, -0.6], rtol=1e-12)


def test_repulsion_decays_beyond_tau() -> None:
    config = h.FieldConfig(tau=35.0, k_decay=2.0, q_robot=1.0)
    # |R| = 70: exp(-2 (70 - 35) / 35) = exp(-2).
    np.testing.assert_allclose(
        h.repulsion([0.0, -70.0], 0.5, config), [0.0, -0.5 * math.exp(-2.0)], rtol=1e-12
    )
    # |R| = 50 along (0.6, 0.8): exp(-2 * 15 / 35).
    expected = 0.5 * math.exp(-30.0 / 35.0) * np.array([0.6, 0.8])
    np.testing.assert_allclose(h.repulsion([30.0, 40.0], 0.5, config), expected, rtol=1e-12)
    # K_Decay = 0: no decay at all.
    flat = h.FieldConfig(tau=5.0, k_decay=0.0)
    np.testing.assert_allclose(h.repulsion([300.0, 0.0], 0.2, flat), [0.2, 0.0], rtol=1e-12)


def test_repulsion_at_zero_offset_is_zero() -> None:
    np.testing.assert_array_equal(h.repulsion([0.0, 0.0], 1.0), [0.0, 0.0])


def test_repulsion_matches_reference_on_random_offsets() -> None:
    rng = np.random.default_rng(11)
    config = h.FieldConfig(tau=20.0, k_decay=1.7, q_robot=0.8)
    offsets = rng.normal(0.0, 30.0, size=(300, 2))
    charges = rng.uniform(0.01, 2.0, size=300)
    for offset, charge in zip(offsets, charges):
        expected = ref_repulsion(offset, float(charge), config)
        np.testing.assert_allclose(
            h.repulsion(offset, float(charge), config), expected, rtol=1e-12, atol=1e-15
        )


def test_repulsion_default_config_argument() -> None:
    np.testing.assert_array_equal(
        h.repulsion([50.0, 0.0], 0.3), h.repulsion([50.0, 0.0], 0.3, h.FieldConfig())
    )
    np.testing.assert_allclose(
        h.repulsion([50.0, 0.0], 0.3), [0.3 * math.exp(-15.0 / 35.0), 0], rtol=1e-12
    )


@pytest.mark.parametrize(
    ("point", "expected"),
    [
        pytest.param((15.0, 4.0), (0.0, 1.0), id="A-above"),
        pytest.param((29.0, 0.0), (0.0, 1.0), id="A-on-normal-through-b"),
        pytest.param((12.0, 35.0), (0.0, -1.0), id="B-below"),
        pytest.param((10.0, 21.0), (0.0, -1.0), id="B-on-normal-through-a"),
        pytest.param((7.0, 16.0), (0.6, 0.8), id="C-left"),
        pytest.param((34.0, 23.0), (-0.8, -0.6), id="D-right"),
        pytest.param((22.0, 20.0), (0.0, 0.0), id="on-line"),
        pytest.param((10.0, 20.0), (0.0, 0.0), id="on-endpoint"),
        pytest.param((4.0, 20.0), (1.0, 0.0), id="C-on-the-line-extension"),
    ],
)
def test_attraction_direction_regions(
    point: tuple[float, float], expected: tuple[float, float]
) -> None:
    """Finish line from (10, 20) to (30, 20); hand-computed unit directions."""
    finish = h.Segment([10.0, 20.0], [30.0, 20.0])
    np.testing.assert_allclose(h.attraction_direction(finish, point), expected, atol=1e-12)


def test_attraction_direction_slanted_line() -> None:
    """Line from (0, 0) along (0.8, 0.6), length 5; normal (-0.6, 0.8)."""
    finish = h.Segment([0.0, 0.0], [4.0, 3.0])
    # a + 2.5 u + 5 n, between the normals: straight back along -n.
    np.testing.assert_allclose(h.attraction_direction(finish, [-1.0, 5.5]), [0.6, -0.8], atol=1e-12)
    # a + 2.5 u - 5 n, other side: along +n.
    np.testing.assert_allclose(h.attraction_direction(finish, [5.0, -2.5]), [-0.6, 0.8], atol=1e-12)
    # Behind a: radial to a.
    np.testing.assert_allclose(h.attraction_direction(finish, [-3.0, -4.0]), [0.6, 0.8], atol=1e-12)
    # Beyond b: radial to b = (4, 3) from (4, 8).
    np.testing.assert_allclose(h.attraction_direction(finish, [4.0, 8.0]), [0.0, -1.0], atol=1e-12)


def test_attraction_direction_point_finish() -> None:
    finish = h.Segment([5.0, 5.0])
    np.testing.assert_allclose(h.attraction_direction(finish, [8.0, 9.0]), [-0.6, -0.8], atol=1e-12)
    np.testing.assert_array_equal(h.attraction_direction(finish, [5.0, 5.0]), [0.0, 0.0])


def test_influence_radius_formula() -> None:
    """tau (1 + ln(q_R q_I / (cutoff q_R q_L)) / K_Decay), where eq. 5 equals the cutoff."""
    config = h.FieldConfig(tau=35.0, k_decay=1.5, q_robot=2.0, q_line=0.1, cutoff=1e-3)
    charge = 0.4
    expected = 35.0 * (1.0 + math.log(2.0 * 0.4 / (1e-3 * 2.0 * 0.1)) / 1.5)
    radius = h.influence_radius(charge, config)
    assert radius == pytest.approx(expected, rel=1e-12)
    at_radius = np.linalg.norm(h.repulsion([radius, 0.0], charge, config))
    assert at_radius == pytest.approx(1e-3 * 2.0 * 0.1, rel=1e-9)
    assert h.influence_radius(0.4) == pytest.approx(
        35.0 * (1.0 + math.log(0.4 / (1e-3 * 0.1))), rel=1e-12
    )


def test_influence_radius_is_infinite_without_cutoff_or_decay() -> None:
    assert math.isinf(h.influence_radius(0.3, h.FieldConfig(cutoff=0.0)))
    assert math.isinf(h.influence_radius(0.3, h.FieldConfig(k_decay=0.0)))


def test_obstacle_weaker_than_cutoff_exerts_nothing() -> None:
    config = h.FieldConfig(cutoff=0.1, q_line=0.1)  # threshold 1e-2
    bitmap = np.zeros((40, 40), dtype=np.uint8)
    bitmap[20, 20] = 1  # q_I = 1 / 2500 = 4e-4 < 1e-2
    field = h.compute_potential_field(h.ObstacleMap(bitmap), top_edge(40), config)
    assert np.count_nonzero(field.repulsion) == 0


def test_default_config_pins_table_4() -> None:
    config = h.FieldConfig()
    assert config.k_region == 2500.0
    assert config.tau == 35.0
    assert config.repulsion == h.RepulsionForm.BOUNDARY


# --------------------------------------------------------------------------------------------
# whole fields


def test_centroid_form_matches_numpy_reference() -> None:
    rng = np.random.default_rng(21)
    for _ in range(6):
        height, width = int(rng.integers(15, 50)), int(rng.integers(15, 50))
        bitmap = random_map(rng, height, width, rects=5)
        a = np.array([rng.uniform(0, width - 1), 0.0])
        b = np.array([rng.uniform(0, width - 1), rng.uniform(0, 3)])
        field = h.compute_potential_field(h.ObstacleMap(bitmap), h.Segment(a, b), CENTROID)
        repulsion = ref_centroid_field(bitmap, CENTROID)
        attraction = ref_attraction(height, width, a, b, CENTROID)
        total = repulsion + attraction
        norm = np.linalg.norm(total, axis=-1, keepdims=True)
        net = np.where(norm > 0, total / np.where(norm > 0, norm, 1.0), 0.0)
        for array in (field.repulsion, field.attraction, field.net):
            assert array.dtype == np.float32 and array.shape == (height, width, 2)
        np.testing.assert_allclose(field.repulsion, repulsion, rtol=1e-5, atol=1e-8)
        np.testing.assert_allclose(field.attraction, attraction, rtol=1e-5, atol=1e-8)
        np.testing.assert_allclose(field.net, net, rtol=1e-5, atol=1e-5)


def test_centroid_form_hand_computed() -> None:
    """A 3 x 3 square with centroid (10, 10): q_I = 9 / 2500."""
    bitmap = np.zeros((30, 60), dtype=np.uint8)
    bitmap[9:12, 9:12] = 1
    config = h.FieldConfig(repulsion=h.RepulsionForm.CENTROID, cutoff=0.0)
    field = h.compute_potential_field(h.ObstacleMap(bitmap), top_edge(60), config)
    q = 9.0 / 2500.0
    np.testing.assert_allclose(field.repulsion[10, 13], [q, 0.0], rtol=1e-6)  # |R| = 3
    np.testing.assert_allclose(
        field.repulsion[10, 55], [q * math.exp(-10.0 / 35.0), 0.0], rtol=1e-6
    )  # |R| = 45
    np.testing.assert_array_equal(field.repulsion[10, 10], [0.0, 0.0])  # at the centroid


def test_boundary_form_matches_brute_force_on_separated_rectangles() -> None:
    """Convex obstacles: exact wherever the nearest pixel is unique.

    Tolerance: 1e-3 relative per pixel for every pixel without a tie (measured: all match
    to < 1e-6); tie pixels (two equally near obstacle pixels, e.g. inside a rectangle's
    centre) may take either direction, but there the magnitude of a single obstacle's push
    is unchanged, so >= 98% of all pixels must match (measured 99.4%).
    """
    rng = np.random.default_rng(31)
    matched = total = 0
    for _ in range(8):
        height, width = int(rng.integers(20, 45)), int(rng.integers(20, 45))
        bitmap = separated_rectangles(rng, height, width, 4)
        field = h.compute_potential_field(h.ObstacleMap(bitmap), top_edge(width), BOUNDARY)
        expected, tie = ref_boundary_field(bitmap, BOUNDARY)
        error = relative_error(field.repulsion, expected)
        assert error[~tie].max() <= 1e-3
        matched += np.count_nonzero(error <= 1e-3)
        total += error.size
    assert matched / total >= 0.98


def test_boundary_form_on_random_maps_is_exact_away_from_ties() -> None:
    """Random overlapping rectangles: non-convex obstacles, exact nearest pixels.

    The core finds each obstacle's nearest pixel with an exact Euclidean feature transform,
    so the field equals the brute force wherever the nearest pixel is unique; where two are
    equally near (ties, common on the pixel grid) either is right and only the direction may
    differ. With a single obstacle, eq. 5 is inverted to recover the distance the core used
    outside tau: it is the true distance to the nearest pixel (float32 field: 1e-3).
    """
    rng = np.random.default_rng(20261213)
    decayed = 0
    for _ in range(12):
        height, width = int(rng.integers(15, 45)), int(rng.integers(15, 45))
        bitmap = random_map(rng, height, width, rects=5)
        field = h.compute_potential_field(h.ObstacleMap(bitmap), top_edge(width), BOUNDARY)
        expected, tie = ref_boundary_field(bitmap, BOUNDARY)
        error = relative_error(field.repulsion, expected)
        assert np.all(error[~tie] <= 1e-3)
        count, labels, stats, _ = components(bitmap)
        for k in range(1, count):
            single = (labels == k).astype(np.uint8)
            peak = BOUNDARY.q_robot * stats[k, cv2.CC_STAT_AREA] / BOUNDARY.k_region
            one = h.compute_potential_field(h.ObstacleMap(single), top_edge(width), BOUNDARY)
            magnitude = np.linalg.norm(one.repulsion.astype(np.float64), axis=-1)
            free = single == 0
            true = np.asarray(
                cv2.distanceTransform(free.astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE),
                dtype=np.float64,
            )
            far = free & (magnitude < peak * (1.0 - 1e-5))
            used = BOUNDARY.tau * (1.0 - np.log(magnitude[far] / peak) / BOUNDARY.k_decay)
            np.testing.assert_allclose(used, true[far], atol=1e-3)
            assert np.all(true[free & ~far] <= BOUNDARY.tau + 1e-3)
            decayed += np.count_nonzero(far)
    assert decayed > 1000


def test_boundary_form_hand_computed_outside() -> None:
    """Rectangle columns 20-29, rows 20-24 (q_I = 50 / 2500): nearest pixel by projection."""
    bitmap = np.zeros((100, 100), dtype=np.uint8)
    bitmap[20:25, 20:30] = 1
    q = 50.0 / 2500.0
    decay = math.exp(-(50.0 - 35.0) / 35.0)
    field = h.compute_potential_field(h.ObstacleMap(bitmap), top_edge(100), DEFAULT_NO_CUTOFF)
    np.testing.assert_allclose(field.repulsion[10, 25], [0.0, -q], rtol=1e-6)  # from (25, 20)
    np.testing.assert_allclose(field.repulsion[22, 59], [q, 0.0], rtol=1e-6)  # from (29, 22)
    np.testing.assert_allclose(field.repulsion[74, 25], [0.0, q * decay], rtol=1e-6)  # 50 below
    np.testing.assert_allclose(
        field.repulsion[64, 59], q * decay * np.array([0.6, 0.8]), rtol=1e-6
    )  # (30, 40) from the corner (29, 24)
    np.testing.assert_allclose(
        field.repulsion[4, 8], q * np.array([-0.6, -0.8]), rtol=1e-6
    )  # (-12, -16) from the corner (20, 20)


def test_inside_obstacle_pushes_towards_the_nearest_side() -> None:
    """Thick rectangle columns 10-49, rows 20-39: push q_R q_I out through the nearest side."""
    bitmap = np.zeros((60, 70), dtype=np.uint8)
    bitmap[20:40, 10:50] = 1
    config = h.FieldConfig(cutoff=0.0, q_robot=1.3)
    field = h.compute_potential_field(h.ObstacleMap(bitmap), top_edge(70), config)
    push = 1.3 * 800.0 / 2500.0
    checked = 0
    for y in range(20, 40):
        for x in range(10, 50):
            # Distance to the first free pixel through each side: up, down, left, right.
            sides = {
                (0.0, -1.0): y - 19,
                (0.0, 1.0): 40 - y,
                (-1.0, 0.0): x - 9,
                (1.0, 0.0): 50 - x,
            }
            vector = field.repulsion[y, x]
            assert np.linalg.norm(vector) == pytest.approx(push, rel=1e-5)
            best = min(sides.values())
            winners = [d for d, v in sides.items() if v == best]
            if len(winners) == 1:
                np.testing.assert_allclose(vector / push, winners[0], atol=1e-5)
                checked += 1
    assert checked > 600


def test_full_obstacle_map_has_no_repulsion() -> None:
    """Nowhere to push: the repulsion is zero and the net field follows the attraction."""
    obstacle_map = h.ObstacleMap(np.ones((5, 7), dtype=np.uint8))
    field = h.compute_potential_field(obstacle_map, h.Segment([0.0, 0.0], [6.0, 0.0]), BOUNDARY)
    np.testing.assert_array_equal(field.repulsion, 0.0)
    np.testing.assert_allclose(field.net[1:], np.broadcast_to([0.0, -1.0], (4, 7, 2)))


@pytest.mark.parametrize("config", [CENTROID, BOUNDARY, h.FieldConfig()], ids=lambda c: repr(c))
def test_net_is_unit_or_zero_and_attraction_magnitude(config: h.FieldConfig) -> None:
    rng = np.random.default_rng(41)
    bitmap = random_map(rng, 50, 40, rects=6)
    finish = h.Segment([5.0, 0.0], [30.0, 0.0])
    field = h.compute_potential_field(h.ObstacleMap(bitmap), finish, config)
    norm = np.linalg.norm(field.net.astype(np.float64), axis=-1)
    assert np.all((np.abs(norm - 1.0) < 1e-6) | (norm == 0.0))
    attraction = np.linalg.norm(field.attraction.astype(np.float64), axis=-1)
    on_line = np.zeros((50, 40), dtype=bool)
    on_line[0, 5:31] = True
    np.testing.assert_allclose(attraction[~on_line], config.q_robot * config.q_line, rtol=1e-6)
    np.testing.assert_array_equal(attraction[on_line], 0.0)
    # Net is the normalised sum of the two returned parts (eq. 6).
    total = field.attraction.astype(np.float64) + field.repulsion.astype(np.float64)
    total_norm = np.linalg.norm(total, axis=-1, keepdims=True)
    expected = np.where(total_norm > 0, total / np.where(total_norm > 0, total_norm, 1), 0)
    np.testing.assert_allclose(field.net, expected, atol=1e-6)


def test_net_far_from_obstacles_points_to_the_finish() -> None:
    bitmap = np.zeros((200, 60), dtype=np.uint8)
    bitmap[190:195, 5:10] = 1  # small and far below
    config = h.FieldConfig(cutoff=0.05)
    assert h.influence_radius(25.0 / 2500.0, config) < 100.0  # (30, 50) is out of reach
    field = h.compute_potential_field(h.ObstacleMap(bitmap), top_edge(60), config)
    np.testing.assert_array_equal(field.repulsion[:60], 0.0)
    np.testing.assert_allclose(field.net[50, 30], [0.0, -1.0], atol=1e-6)
    np.testing.assert_allclose(field.sample([30.2, 49.6]), field.net[50, 30])


def test_centroid_cutoff_bounds_the_influence_region() -> None:
    config = h.FieldConfig(
        repulsion=h.RepulsionForm.CENTROID, tau=5.0, k_decay=1.0, cutoff=0.01, q_line=0.1
    )
    bitmap = np.zeros((80, 90), dtype=np.uint8)
    bitmap[30:40, 40:50] = 1  # centroid (44.5, 34.5), q_I = 0.04
    radius = h.influence_radius(100.0 / 2500.0, config)
    assert radius == pytest.approx(5.0 * (1.0 + math.log(0.04 / 1e-3)), rel=1e-12)
    field = h.compute_potential_field(h.ObstacleMap(bitmap), top_edge(90), config)
    distance = np.linalg.norm(pixel_centres(80, 90) - [44.5, 34.5], axis=-1)
    magnitude = np.linalg.norm(field.repulsion, axis=-1)
    assert np.all(magnitude[distance > radius] == 0.0)
    assert np.all(magnitude[distance <= radius] > 0.0)
    inside = distance <= radius
    reference = ref_repulsion(pixel_centres(80, 90) - [44.5, 34.5], 0.04, config)
    np.testing.assert_allclose(field.repulsion[inside], reference[inside], rtol=1e-5)


def test_boundary_cutoff_bounds_the_influence_region() -> None:
    """Zero beyond the radius from the obstacle's nearest pixel (1 px slack for the mask)."""
    config = h.FieldConfig(tau=5.0, k_decay=1.0, cutoff=0.01, q_line=0.1)
    bitmap = np.zeros((90, 100), dtype=np.uint8)
    bitmap[40:50, 45:55] = 1
    bitmap[44:46, 30:70] = 1  # a cross: non-convex
    area = int(np.count_nonzero(bitmap))
    radius = h.influence_radius(area / 2500.0, config)
    field = h.compute_potential_field(h.ObstacleMap(bitmap), top_edge(100), config)
    distance = np.asarray(
        cv2.distanceTransform((bitmap == 0).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    )
    magnitude = np.linalg.norm(field.repulsion, axis=-1)
    assert radius < 35.0  # the region ends inside the map
    assert np.all(magnitude[distance > radius + 1.0] == 0.0)
    assert np.all(magnitude[distance < radius - 1.0] > 0.0)
    assert np.count_nonzero(distance > radius + 1.0) > 1000


def test_field_arrays_are_read_only() -> None:
    bitmap = np.zeros((10, 10), dtype=np.uint8)
    bitmap[4, 4] = 1
    field = h.compute_potential_field(h.ObstacleMap(bitmap), top_edge(10))
    for array in (field.net, field.attraction, field.repulsion):
        assert not array.flags.writeable


# --------------------------------------------------------------------------------------------
# The fast field against the per-obstacle reference implementation, bit for bit


def seeded_bitmap(seed: int) -> np.ndarray:
    """Walls and rectangles, random noise, a room grid with doors, or specks (by seed)."""
    rng = np.random.default_rng(seed)
    height, width = int(rng.integers(6, 140)), int(rng.integers(6, 140))
    kind = seed % 4
    if kind == 0:
        return random_map(rng, height, width, rects=int(rng.integers(1, 12)))
    if kind == 1:
        return (rng.random((height, width)) < rng.uniform(0.02, 0.2)).astype(np.uint8)
    if kind == 2:
        room = int(rng.integers(6, 20))
        bitmap = np.zeros((height, width), dtype=np.uint8)
        bitmap[::room, :] = 1
        bitmap[:, ::room] = 1
        for y in range(0, height, room):
            for x in range(0, width, room):
                door = int(rng.integers(1, room - 1))
                bitmap[y, x + door : x + door + room // 3] = 0
                bitmap[y + door : y + door + room // 3, x] = 0
        return bitmap
    bitmap = np.zeros((height, width), dtype=np.uint8)
    bitmap[rng.integers(0, height, 60), rng.integers(0, width, 60)] = 1
    return bitmap


def seeded_config(seed: int, form: h.RepulsionForm) -> h.FieldConfig:
    rng = np.random.default_rng(seed + 1000)
    if seed % 3 == 0:
        return h.FieldConfig(repulsion=form, exact=True)
    return h.FieldConfig(
        exact=True,
        k_region=float(rng.uniform(20.0, 3000.0)),
        tau=float(rng.uniform(1.0, 40.0)),
        k_decay=0.0 if seed % 7 == 1 else float(rng.uniform(0.2, 3.0)),
        q_robot=float(rng.uniform(0.5, 2.0)),
        q_line=float(rng.choice([0.0, rng.uniform(0.01, 0.5)])),
        repulsion=form,
        cutoff=0.0 if seed % 5 == 2 else float(10.0 ** rng.uniform(-6.0, -1.0)),
    )


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.shape == b.shape and a.tobytes() == b.tobytes()


@pytest.mark.parametrize("form", [h.RepulsionForm.BOUNDARY, h.RepulsionForm.CENTROID])
def test_fast_field_equals_the_reference_bit_for_bit(form: h.RepulsionForm) -> None:
    """Attraction, repulsion and net field on seeded maps of every kind and random configs."""
    seeds = range(60) if form == h.RepulsionForm.BOUNDARY else range(0, 60, 4)
    components = 0
    for seed in seeds:
        bitmap = seeded_bitmap(seed)
        rng = np.random.default_rng(seed + 7)
        height, width = bitmap.shape
        a = (float(rng.uniform(0, width - 1)), float(rng.uniform(-3, 3)))
        b = (
            a
            if seed % 5 == 3
            else (float(rng.uniform(0, width - 1)), float(rng.uniform(0, height)))
        )
        obstacle_map = h.ObstacleMap(bitmap)
        finish = h.Segment(a, b)
        config = seeded_config(seed, form)
        fast = h.compute_potential_field(obstacle_map, finish, config)
        reference = _core.compute_potential_field_reference(obstacle_map, finish, config)
        for name in ("attraction", "repulsion", "net"):
            assert same_bits(getattr(fast, name), getattr(reference, name)), (seed, name)
        components += len(obstacle_map.obstacles)
    assert components > (500 if form == h.RepulsionForm.BOUNDARY else 100)  # many kinds met


def deviation(field: h.PotentialField, reference: h.PotentialField) -> tuple[float, float, float]:
    """Largest repulsion error in units of q_R q_L (defaults), net angle p99 and mean (deg)."""
    error = np.linalg.norm(field.repulsion - reference.repulsion, axis=2) / (1.0 * 0.1)
    cos = np.clip(np.sum(field.net * reference.net, axis=2), -1.0, 1.0)
    angle = np.degrees(np.arccos(cos))
    return float(error.max()), float(np.percentile(angle, 99)), float(angle.mean())


def test_fast_field_equals_the_reference_on_the_default_and_generated_fields() -> None:
    """The fields the planners and the sweeps use: the default field and FIRA rule fields.

    exact=True gives the reference's floats; the default stays within the stated tolerance.
    """
    from hpso_cpp import generator

    problems = [h.default_problem()]
    problems += [h.problem_from_field(generator.random_field(seed, "adult")) for seed in (3, 11)]
    for problem in problems:
        reference = _core.compute_potential_field_reference(problem.map, problem.finish)
        exact = h.compute_potential_field(problem.map, problem.finish, h.FieldConfig(exact=True))
        assert same_bits(exact.net, reference.net)
        assert same_bits(exact.repulsion, reference.repulsion)
        largest, angle_p99, angle_mean = deviation(
            h.compute_potential_field(problem.map, problem.finish), reference
        )
        assert largest <= 0.06
        assert angle_p99 <= 3.0
        assert angle_mean <= 0.4


def test_many_small_obstacles_take_the_coarse_far_field_unless_exact_is_asked() -> None:
    """A noise map: the default field approximates, within the C++ tests' tolerance."""
    rng = np.random.default_rng(5)
    bitmap = (rng.random((120, 140)) < 0.1).astype(np.uint8)
    obstacle_map = h.ObstacleMap(bitmap)
    finish = h.Segment((0.0, 0.0), (139.0, 0.0))
    reference = _core.compute_potential_field_reference(obstacle_map, finish, h.FieldConfig())
    exact = h.compute_potential_field(obstacle_map, finish, h.FieldConfig(exact=True))
    assert same_bits(exact.repulsion, reference.repulsion)
    coarse = h.compute_potential_field(obstacle_map, finish)
    assert not same_bits(coarse.repulsion, reference.repulsion)
    largest, angle_p99, angle_mean = deviation(coarse, reference)
    assert largest <= 0.06
    assert angle_p99 <= 3.0
    assert angle_mean <= 0.4


# --------------------------------------------------------------------------------------------
# the map's sides (FieldConfig.edge_repulsion)


def ref_side_repulsion(height: int, width: int, config: h.FieldConfig) -> np.ndarray:
    """The four sides as straight obstacles just beyond the map (column -1 and W, row -1 and
    H), each of charge length x edge_strip / K_Region, from the foot of the perpendicular."""
    p = pixel_centres(height, width)
    total = np.zeros_like(p)
    sides = (  # (offset from the side's nearest point, side length)
        (p - np.stack([np.full_like(p[..., 0], -1.0), p[..., 1]], axis=-1), height),
        (p - np.stack([np.full_like(p[..., 0], width), p[..., 1]], axis=-1), height),
        (p - np.stack([p[..., 0], np.full_like(p[..., 1], -1.0)], axis=-1), width),
        (p - np.stack([p[..., 0], np.full_like(p[..., 1], height)], axis=-1), width),
    )
    for offset, length in sides:
        charge = length * config.edge_strip / config.k_region
        near = np.linalg.norm(offset, axis=-1, keepdims=True) <= h.influence_radius(charge, config)
        total += np.where(near, ref_repulsion(offset, charge, config), 0.0)
    return total


@pytest.mark.parametrize("strip", [1.0, 7.5])
def test_sides_repel_inwards_when_the_edge_is_an_obstacle(strip: float) -> None:
    """The sides add their eq. 5 pushes to the obstacles' repulsion; near a side the net field
    turns inwards, where without them it points straight at the finish."""
    bitmap = np.zeros((60, 80), dtype=np.uint8)
    bitmap[25:35, 30:45] = 1
    obstacle_map = h.ObstacleMap(bitmap)
    shape = {"tau": 8.0, "k_region": 400.0}
    off = h.FieldConfig(**shape)
    on = h.FieldConfig(**shape, edge_repulsion=True, edge_strip=strip)
    without = h.compute_potential_field(obstacle_map, top_edge(80), off)
    with_sides = h.compute_potential_field(obstacle_map, top_edge(80), on)
    np.testing.assert_allclose(
        with_sides.repulsion - without.repulsion, ref_side_repulsion(60, 80, on), atol=2e-6
    )
    assert np.all(with_sides.net[:, 0, 0] > without.net[:, 0, 0])  # left side: pushed right
    assert np.all(with_sides.net[:, 79, 0] < without.net[:, 79, 0])  # right side: pushed left
    pushes = with_sides.repulsion - without.repulsion
    assert np.all(pushes[0, :, 1] > 0.0) and np.all(pushes[59, :, 1] < 0.0)  # top down, bottom up
    empty = h.ObstacleMap(np.zeros((60, 80), dtype=np.uint8))
    up = h.compute_potential_field(empty, top_edge(80), off).net
    turned = h.compute_potential_field(empty, top_edge(80), on).net
    assert np.all(up[5:, 0, 0] == 0.0) and np.all(turned[5:, 0, 0] > 0.0)  # inwards
    assert np.all(up[5:, 79, 0] == 0.0) and np.all(turned[5:, 79, 0] < 0.0)
    for form in (h.RepulsionForm.BOUNDARY, h.RepulsionForm.CENTROID):
        config = h.FieldConfig(
            **shape, edge_repulsion=True, edge_strip=strip, repulsion=form, exact=True
        )
        reference = _core.compute_potential_field_reference(obstacle_map, top_edge(80), config)
        fast = h.compute_potential_field(obstacle_map, top_edge(80), config)
        assert same_bits(fast.repulsion, reference.repulsion)
        assert same_bits(fast.net, reference.net)


def test_sides_leave_the_field_unchanged_when_off_or_when_the_edge_is_free() -> None:
    bitmap = random_map(np.random.default_rng(4), 70, 90)
    obstacle_map = h.ObstacleMap(bitmap)
    finish = top_edge(90)
    default = h.compute_potential_field(obstacle_map, finish)
    assert not h.FieldConfig().edge_repulsion
    off = h.compute_potential_field(obstacle_map, finish, h.FieldConfig(edge_repulsion=False))
    assert same_bits(off.repulsion, default.repulsion) and same_bits(off.net, default.net)
    free_map = obstacle_map.with_edge(h.MapEdge.FREE)
    free_off = h.compute_potential_field(free_map, finish)
    free_on = h.compute_potential_field(free_map, finish, h.FieldConfig(edge_repulsion=True))
    assert same_bits(free_on.repulsion, free_off.repulsion)
    assert same_bits(free_on.net, free_off.net)
    on = h.compute_potential_field(obstacle_map, finish, h.FieldConfig(edge_repulsion=True))
    assert not same_bits(on.repulsion, default.repulsion)


def test_edge_strip_must_be_positive() -> None:
    with pytest.raises(ValueError, match="edge_strip"):
        h.compute_potential_field(
            h.ObstacleMap(np.zeros((10, 10), np.uint8)), top_edge(10), h.FieldConfig(edge_strip=0.0)
        )
