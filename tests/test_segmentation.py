"""Colour segmentation against the rasterised default field and a cv2 re-implementation."""

from __future__ import annotations

from collections.abc import Callable

import cv2
import numpy as np
import numpy.typing as npt
import pytest

import hpso_cpp as h
from hpso_cpp.fields import CLASS_IDS, FIRA_COLOURS_BGR, Field, default_field

NOISE_SEED = 7

#: Lower bounds of the IoU with the rasterised field, per resolution (m/px): (mask, class).
#: Measured over seeds 0-7 and noise 0 / 8 / 15: mask >= 0.988 and class >= 0.980 at 0.01,
#: mask >= 0.968 and class >= 0.951 at 0.02 (the 2 px closing rounds corners of obstacles
#: only 2-4 px thick). The bounds leave about 0.02 of margin.
IOU_BOUNDS = {0.01: (0.97, 0.96), 0.02: (0.94, 0.93)}


@pytest.fixture(scope="module")
def field() -> Field:
    return default_field()


def iou(a: np.ndarray, b: np.ndarray) -> float:
    a, b = a.astype(bool), b.astype(bool)
    return float(np.count_nonzero(a & b) / np.count_nonzero(a | b))


def cv2_segmentation(image: np.ndarray, config: h.SegmentationConfig) -> npt.NDArray[np.uint8]:
    """The documented pipeline with cv2: HSV boxes, open then close, first class wins."""
    hsv = cv2.cvtColor(np.ascontiguousarray(image), cv2.COLOR_BGR2HSV)
    class_map = np.zeros(image.shape[:2], dtype=np.uint8)

    def kernel(radius: int) -> np.ndarray:
        return cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (2 * radius + 1, 2 * radius + 1))

    for colour_class in config.classes:
        selected = np.zeros(image.shape[:2], dtype=np.uint8)
        for r in colour_class.ranges:
            selected |= cv2.inRange(hsv, (r.h_lo, r.s_lo, r.v_lo), (r.h_hi, r.s_hi, r.v_hi))
        if config.open_radius > 0:
            selected = cv2.morphologyEx(selected, cv2.MORPH_OPEN, kernel(config.open_radius))
        if config.close_radius > 0:
            selected = cv2.morphologyEx(selected, cv2.MORPH_CLOSE, kernel(config.close_radius))
        selected[class_map != 0] = 0
        class_map[selected != 0] = int(colour_class.id)
    return class_map


def majority_field_class(field_classes: np.ndarray, labels: np.ndarray, label: int) -> int:
    """The field class covering most of the pixels of component ``label``."""
    votes = np.bincount(field_classes[labels == label], minlength=4)
    return int(np.argmax(votes[1:]) + 1)


def radii(open_radius: int, close_radius: int, min_area: int = 0) -> h.SegmentationConfig:
    config = h.SegmentationConfig()
    config.open_radius, config.close_radius, config.min_area = open_radius, close_radius, min_area
    return config


def test_class_ids_agree_with_the_field() -> None:
    assert int(h.ObstacleClass.WALL) == CLASS_IDS["wall"] == 1
    assert int(h.ObstacleClass.GATE) == CLASS_IDS["gate"] == 2
    assert int(h.ObstacleClass.HOLE) == CLASS_IDS["hole"] == 3
    assert int(h.ObstacleClass.NONE) == 0


@pytest.mark.parametrize("resolution", [0.01, 0.02])
@pytest.mark.parametrize("noise_sigma", [0.0, 8.0, 15.0])
def test_iou_with_the_rasterised_field(field: Field, resolution: float, noise_sigma: float) -> None:
    bitmap, field_classes = field.rasterise(resolution)
    image = field.render_bgr(resolution, noise_sigma=noise_sigma, seed=NOISE_SEED)
    result = h.segment_colours(image)
    assert result.mask.dtype == np.uint8 and result.class_map.dtype == np.uint8
    assert result.mask.shape == result.class_map.shape == bitmap.shape
    np.testing.assert_array_equal(result.mask, (result.class_map != 0).astype(np.uint8))
    mask_bound, class_bound = IOU_BOUNDS[resolution]
    assert iou(result.mask, bitmap) >= mask_bound
    for class_id in CLASS_IDS.values():
        assert iou(result.class_map == class_id, field_classes == class_id) >= class_bound


@pytest.mark.parametrize("noise_sigma", [0.0, 8.0, 15.0])
def test_obstacles_and_classes_match_the_field_at_1cm(field: Field, noise_sigma: float) -> None:
    _, field_classes = field.rasterise(0.01)
    field_map = h.ObstacleMap(field.rasterise(0.01)[0])
    assert len(field_map.obstacles) == len(field.obstacles) == 8
    result = h.segment_colours(field.render_bgr(0.01, noise_sigma=noise_sigma, seed=NOISE_SEED))
    found = h.ObstacleMap(result.mask)
    assert len(found.obstacles) == len(field_map.obstacles)
    assert len(result.obstacle_classes) == len(found.obstacles)
    for obstacle, found_class in zip(found.obstacles, result.obstacle_classes):
        # Each segmented obstacle covers exactly one field obstacle, of the same class.
        covered = set(np.unique(field_map.labels[found.labels == obstacle.label])) - {0}
        assert len(covered) == 1
        assert int(found_class) == majority_field_class(field_classes, found.labels, obstacle.label)


@pytest.mark.parametrize("noise_sigma", [0.0, 8.0, 15.0])
def test_obstacles_match_the_field_at_2cm_without_closing(field: Field, noise_sigma: float) -> None:
    _, field_classes = field.rasterise(0.02)
    field_map = h.ObstacleMap(field.rasterise(0.02)[0])
    image = field.render_bgr(0.02, noise_sigma=noise_sigma, seed=NOISE_SEED)
    result = h.segment_colours(image, radii(1, 0))
    found = h.ObstacleMap(result.mask)
    assert len(found.obstacles) == len(field_map.obstacles) == 8
    for obstacle, found_class in zip(found.obstacles, result.obstacle_classes):
        assert int(found_class) == majority_field_class(field_classes, found.labels, obstacle.label)


def test_default_closing_merges_walls_2px_apart_at_2cm(field: Field) -> None:
    """Documented behaviour, not a bug: the radii are pixels, not metres.

    At 0.02 m/px two walls are 2 px (4 cm) apart; the 5 x 5 closing of the default config
    bridges the gap, so 7 obstacles are found instead of the field's 8.
    """
    field_map = h.ObstacleMap(field.rasterise(0.02)[0])
    result = h.segment_colours(field.render_bgr(0.02))
    found = h.ObstacleMap(result.mask)
    assert len(found.obstacles) == 7
    merged = []
    for obstacle in found.obstacles:
        covered = sorted(set(np.unique(field_map.labels[found.labels == obstacle.label])) - {0})
        if len(covered) > 1:
            merged.append(covered)
    assert len(merged) == 1 and len(merged[0]) == 2
    a, b = (np.argwhere(field_map.labels == label) for label in merged[0])
    gap = np.sqrt(np.min(np.sum((a[:, None, :] - b[None, :, :]) ** 2, axis=2)))
    assert gap == 2.0
    _, field_classes = field.rasterise(0.02)  # both merged obstacles are walls
    assert {int(field_classes[field_map.labels == label][0]) for label in merged[0]} == {1}


@pytest.mark.parametrize("resolution", [0.01, 0.02])
@pytest.mark.parametrize("noise_sigma", [0.0, 8.0, 15.0])
def test_class_map_equals_cv2_pipeline(field: Field, resolution: float, noise_sigma: float) -> None:
    """Identical class maps (measured: 0 differing pixels between OpenCV 4.6 and cv2 5.x)."""
    image = field.render_bgr(resolution, noise_sigma=noise_sigma, seed=NOISE_SEED)
    config = h.SegmentationConfig()
    np.testing.assert_array_equal(
        h.segment_colours(image, config).class_map, cv2_segmentation(image, config)
    )


@pytest.mark.parametrize(("open_radius", "close_radius"), [(0, 0), (2, 0), (0, 3), (3, 1)])
def test_class_map_equals_cv2_pipeline_other_radii(
    field: Field, open_radius: int, close_radius: int
) -> None:
    image = field.render_bgr(0.02, noise_sigma=25.0, seed=3)
    config = radii(open_radius, close_radius)
    np.testing.assert_array_equal(
        h.segment_colours(image, config).class_map, cv2_segmentation(image, config)
    )


@pytest.mark.parametrize("resolution", [0.01, 0.02])
def test_exact_colours_without_clean_up_reproduce_the_raster(
    field: Field, resolution: float
) -> None:
    """Noise-free rendering and radii 0: the class map is the rasterised class map."""
    _, field_classes = field.rasterise(resolution)
    result = h.segment_colours(field.render_bgr(resolution), radii(0, 0))
    np.testing.assert_array_equal(result.class_map, field_classes)


def test_custom_single_class_config(field: Field) -> None:
    """One class (HOLE) with a custom box around the green carpet (H 60, S 182, V 140)."""
    config = radii(0, 0)
    config.classes = [h.ColourClass(h.ObstacleClass.HOLE, [h.HsvRange(50, 70, 100, 255, 50, 255)])]
    _, field_classes = field.rasterise(0.02)
    result = h.segment_colours(field.render_bgr(0.02), config)
    np.testing.assert_array_equal(result.class_map, np.where(field_classes == 0, 3, 0))
    assert set(result.obstacle_classes) == {h.ObstacleClass.HOLE}
    noisy = field.render_bgr(0.02, noise_sigma=20.0, seed=5)
    config.open_radius, config.close_radius = 1, 2
    np.testing.assert_array_equal(
        h.segment_colours(noisy, config).class_map, cv2_segmentation(noisy, config)
    )


def test_earlier_classes_keep_their_pixels(field: Field) -> None:
    """A first class whose box holds every colour claims every pixel."""
    config = radii(0, 0)
    config.classes = [
        h.ColourClass(h.ObstacleClass.GATE, [h.HsvRange(0, 179, 0, 255, 0, 255)]),
        *h.SegmentationConfig.fira_colours(),
    ]
    result = h.segment_colours(field.render_bgr(0.02, noise_sigma=8.0, seed=1), config)
    assert np.all(result.class_map == 2)
    assert list(result.obstacle_classes) == [h.ObstacleClass.GATE]


def test_fira_colours_match_the_renderer_palette() -> None:
    """Each rendered FIRA colour falls in exactly its own class's boxes; carpet in none."""
    classes = {int(c.id): c.ranges for c in h.SegmentationConfig.fira_colours()}
    for kind, bgr in FIRA_COLOURS_BGR.items():
        hue, sat, val = cv2.cvtColor(np.array([[bgr]], dtype=np.uint8), cv2.COLOR_BGR2HSV)[0, 0]
        claimed = {
            class_id
            for class_id, ranges in classes.items()
            for r in ranges
            if r.h_lo <= hue <= r.h_hi and r.s_lo <= sat <= r.s_hi and r.v_lo <= val <= r.v_hi
        }
        assert claimed == (set() if kind == "carpet" else {CLASS_IDS[kind]})


def test_min_area_drops_small_specks(field: Field) -> None:
    """Wall-coloured specks of 4 and 9 px on the carpet; min_area 6 keeps only the 9 px."""
    image = field.render_bgr(0.01).copy()
    _, field_classes = field.rasterise(0.01)
    free = np.argwhere(cv2.erode((field_classes == 0).astype(np.uint8), np.ones((9, 9))) != 0)
    height, width = field_classes.shape
    free = free[
        (free[:, 0] >= 5) & (free[:, 0] < height - 5) & (free[:, 1] >= 5) & (free[:, 1] < width - 5)
    ]
    rng = np.random.default_rng(17)
    expected = field_classes.copy()
    spots = free[rng.choice(len(free), size=40, replace=False)]
    small = big = 0
    occupied = np.zeros_like(field_classes, dtype=bool)
    for y, x in spots:
        if occupied[y - 4 : y + 5, x - 4 : x + 5].any():
            continue
        size = 2 if (small + big) % 2 == 0 else 3
        image[y : y + size, x : x + size] = FIRA_COLOURS_BGR["wall"]
        occupied[y - 1 : y + size + 1, x - 1 : x + size + 1] = True
        if size == 3:
            expected[y : y + 3, x : x + 3] = CLASS_IDS["wall"]
            big += 1
        else:
            small += 1
    assert small >= 5 and big >= 5
    kept = h.segment_colours(image, radii(0, 0, min_area=6))
    np.testing.assert_array_equal(kept.class_map, expected)
    assert len(h.ObstacleMap(kept.mask).obstacles) == 8 + big
    assert len(kept.obstacle_classes) == 8 + big
    everything = h.segment_colours(image, radii(0, 0, min_area=0))
    assert len(h.ObstacleMap(everything.mask).obstacles) == 8 + big + small
    only_field = h.segment_colours(image, radii(0, 0, min_area=10))
    np.testing.assert_array_equal(only_field.class_map, field_classes)


@pytest.mark.parametrize(
    "make_view",
    [
        pytest.param(lambda a: a[::-1], id="flipped-rows"),
        pytest.param(lambda a: a[:, ::-1], id="flipped-columns"),
        pytest.param(lambda a: a[::2, 1::3], id="strided"),
        pytest.param(lambda a: np.asfortranarray(a), id="fortran"),
        pytest.param(lambda a: a.transpose(1, 0, 2), id="transposed"),
        pytest.param(lambda a: np.concatenate([a, a[..., :1]], axis=2)[..., :3], id="bgrx-slice"),
        pytest.param(lambda a: a[..., ::-1][..., ::-1], id="double-reversed-channels"),
    ],
)
def test_non_contiguous_images_equal_a_contiguous_copy(
    field: Field, make_view: Callable[[np.ndarray], np.ndarray]
) -> None:
    image = make_view(field.render_bgr(0.02, noise_sigma=10.0, seed=2))
    before = image.copy()
    result = h.segment_colours(image)
    reference = h.segment_colours(np.ascontiguousarray(image))
    np.testing.assert_array_equal(result.class_map, reference.class_map)
    assert list(result.obstacle_classes) == list(reference.obstacle_classes)
    np.testing.assert_array_equal(result.class_map, cv2_segmentation(image, h.SegmentationConfig()))
    np.testing.assert_array_equal(image, before)


def test_result_arrays_are_read_only_and_image_untouched(field: Field) -> None:
    image = field.render_bgr(0.02, noise_sigma=5.0, seed=4)
    before = image.copy()
    result = h.segment_colours(image)
    for array in (result.mask, result.class_map):
        assert not array.flags.writeable
        with pytest.raises(ValueError, match="read-only"):
            array[0, 0] = 1
    np.testing.assert_array_equal(image, before)


def test_default_config_values() -> None:
    config = h.SegmentationConfig()
    assert (config.open_radius, config.close_radius, config.min_area) == (1, 2, 0)
    assert [int(c.id) for c in config.classes] == [1, 2, 3]
