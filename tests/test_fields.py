"""Tests of hpso_cpp.fields: the shipped FIRA field, rasteriser, renderer and validation."""

from __future__ import annotations

import copy
import json
import math
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import numpy.typing as npt
import pytest

from conftest import mutated, set_key, set_obstacle
from hpso_cpp import fields
from hpso_cpp.fields import CLASS_IDS, FIRA_COLOURS_BGR, Field, FieldObstacle

RES = 0.01  # m/px used for the property checks
CORRIDOR = 0.60  # m, the disc that must pass from start to finish (FIRA adult size)
START_FREE_RADIUS = 0.25  # m
DATA_FILE = Path(fields.__file__).with_name("data") / "default_field.json"


@pytest.fixture(scope="module")
def field() -> Field:
    return fields.default_field()


@pytest.fixture(scope="module")
def raster(field: Field) -> tuple[npt.NDArray[np.uint8], npt.NDArray[np.uint8]]:
    return field.rasterise(RES)


@pytest.fixture(scope="module")
def clearance(
    raster: tuple[npt.NDArray[np.uint8], npt.NDArray[np.uint8]],
) -> npt.NDArray[np.float32]:
    """Euclidean distance in pixels from every pixel centre to the nearest obstacle pixel."""
    bitmap, _ = raster
    free = (bitmap == 0).astype(np.uint8)
    dist = cv2.distanceTransform(free, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    return np.asarray(dist, dtype=np.float32)


def small_field(*obstacles: FieldObstacle, width: float = 0.3, height: float = 0.3) -> Field:
    return Field(
        name="small",
        width=width,
        height=height,
        start=(0.05, height - 0.05),
        finish=((0.0, 0.02), (width, 0.02)),
        safety_width=0.4,
        obstacles=tuple(obstacles),
    )


def square(x0: float, y0: float, x1: float, y1: float, kind: str = "wall") -> FieldObstacle:
    return FieldObstacle(kind, np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]]))


def inside_margin(
    polygon_px: npt.NDArray[np.float64], xs: npt.NDArray[np.float64], ys: npt.NDArray[np.float64]
) -> tuple[npt.NDArray[np.bool_], npt.NDArray[np.float64]]:
    """Even-odd point-in-polygon test and distance to the outline for points (xs, ys)."""
    inside = np.zeros(xs.shape, dtype=bool)
    dist = np.full(xs.shape, np.inf)
    n = len(polygon_px)
    for i in range(n):
        (x0, y0), (x1, y1) = polygon_px[i], polygon_px[(i + 1) % n]
        crosses = (y0 > ys) != (y1 > ys)
        with np.errstate(divide="ignore", invalid="ignore"):
            x_at = x0 + (ys - y0) * (x1 - x0) / (y1 - y0)
        inside ^= crosses & (xs < x_at)
        ex, ey = x1 - x0, y1 - y0
        t = np.clip(((xs - x0) * ex + (ys - y0) * ey) / (ex * ex + ey * ey), 0.0, 1.0)
        dist = np.minimum(dist, np.hypot(xs - (x0 + t * ex), ys - (y0 + t * ey)))
    return inside, dist


# --------------------------------------------------------------------------------------------
# constants and the shipped field's metadata


def test_constants() -> None:
    assert dict(CLASS_IDS) == {"wall": 1, "gate": 2, "hole": 3}
    assert FIRA_COLOURS_BGR["carpet"] == (40, 140, 40)
    assert FIRA_COLOURS_BGR["wall"] == (200, 80, 20)
    assert FIRA_COLOURS_BGR["gate"] == (30, 30, 200)
    assert FIRA_COLOURS_BGR["hole"] == (30, 220, 230)


def test_default_field_dimensions(field: Field) -> None:
    assert (field.width, field.height) == (3.5, 4.65)
    assert field.shape(RES) == (465, 350)
    assert field.shape(0.02) == (233, 175)  # 232.5 rounds up
    assert field.shape(0.03) == (155, 117)  # 116.67 rounds to 117
    assert field.finish == ((0.0, 0.4), (3.5, 0.4))
    assert field.start == (1.75, 4.4)
    assert field.safety_width == 0.4
    assert field.start[1] - field.finish[0][1] == pytest.approx(4.0)  # 400 cm, adult size


def test_default_field_obstacle_counts(field: Field) -> None:
    kinds = [o.kind for o in field.obstacles]
    assert kinds.count("wall") >= 5
    assert kinds.count("gate") == 1
    assert kinds.count("hole") == 1


def test_default_field_matches_shipped_json(field: Field) -> None:
    data = json.loads(DATA_FILE.read_text(encoding="utf-8"))
    assert fields.field_from_dict(data) == field
    assert field.to_dict() == data


# --------------------------------------------------------------------------------------------
# obstacle geometry of the shipped field


def test_straight_walls_are_thin_and_of_legal_length(field: Field) -> None:
    straight = [o for o in field.obstacles if o.kind == "wall" and len(o.polygon) == 4]
    assert len(straight) >= 4
    for wall in straight:
        (_, _), (w, h), _ = cv2.minAreaRect(wall.polygon.astype(np.float32))
        assert min(w, h) == pytest.approx(0.05, abs=1e-3)
        assert 0.40 - 1e-6 <= max(w, h) <= 0.80 + 1e-6


def test_v_shaped_wall(field: Field) -> None:
    bent = [
        o
        for o in field.obstacles
        if o.kind == "wall" and not cv2.isContourConvex(o.polygon.astype(np.float32))
    ]
    assert len(bent) >= 1
    for wall in bent:
        # two thin arms: area / thickness is the centreline length of both arms together
        arms_length = cv2.contourArea(wall.polygon.astype(np.float32)) / 0.05
        assert 2 * 0.40 <= arms_length <= 2 * 0.80


def test_gate_and_hole_geometry(field: Field) -> None:
    (gate,) = [o for o in field.obstacles if o.kind == "gate"]
    (_, _), (w, h), _ = cv2.minAreaRect(gate.polygon.astype(np.float32))
    assert 0.05 - 1e-6 <= min(w, h) <= 0.10 + 1e-6
    assert max(w, h) >= 0.50 - 1e-6
    (hole,) = [o for o in field.obstacles if o.kind == "hole"]
    assert len(hole.polygon) >= 5  # irregular, not a rectangle
    extent = hole.polygon.max(axis=0) - hole.polygon.min(axis=0)
    assert 0.3 <= extent[0] <= 0.5
    assert 0.2 <= extent[1] <= 0.4


def test_walls_are_thin_in_the_raster(
    raster: tuple[npt.NDArray[np.uint8], npt.NDArray[np.uint8]],
) -> None:
    _, class_map = raster
    walls = (class_map == CLASS_IDS["wall"]).astype(np.uint8)
    n, labels = cv2.connectedComponents(walls, connectivity=8)
    for label in range(1, n):
        component = (labels == label).astype(np.uint8)
        half_thickness = cv2.distanceTransform(component, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
        # 2.5 px for a 5 px wall, plus the rasteriser's outline and the V's wider apex
        assert half_thickness.max() <= 0.05 / RES / 2 + 1.5


def test_component_count_per_kind(
    field: Field, raster: tuple[npt.NDArray[np.uint8], npt.NDArray[np.uint8]]
) -> None:
    _, class_map = raster
    for kind, class_id in CLASS_IDS.items():
        n, _ = cv2.connectedComponents((class_map == class_id).astype(np.uint8), connectivity=8)
        assert n - 1 == sum(o.kind == kind for o in field.obstacles), kind


# --------------------------------------------------------------------------------------------
# FIRA layout rules, checked on the 0.01 m/px raster


def test_start_disc_is_free(field: Field, clearance: npt.NDArray[np.float32]) -> None:
    col, row = np.rint(field.start_px(RES)).astype(int)
    # the pixel nearest the start is 0.5 px off the exact point in each axis
    assert clearance[row, col] > START_FREE_RADIUS / RES + math.sqrt(0.5)
    for obstacle in field.obstacles:
        px = field.to_pixels(obstacle.polygon, RES)
        inside, dist = inside_margin(px, *field.start_px(RES)[:, None])
        assert not inside.any()
        assert dist.min() > START_FREE_RADIUS / RES


def test_end_zone_is_empty(
    field: Field, raster: tuple[npt.NDArray[np.uint8], npt.NDArray[np.uint8]]
) -> None:
    bitmap, _ = raster
    finish_y = field.finish[0][1]
    rows_in_end_zone = int(round(finish_y / RES))  # pixel rows with centres above the line
    assert not bitmap[:rows_in_end_zone].any()
    for obstacle in field.obstacles:
        assert obstacle.polygon[:, 1].min() > finish_y


def test_direct_line_is_blocked(
    field: Field, raster: tuple[npt.NDArray[np.uint8], npt.NDArray[np.uint8]]
) -> None:
    bitmap, _ = raster
    x_px = field.start_px(RES)[0]  # 174.5: the line runs between columns 174 and 175
    top = int(round(field.finish_px(RES)[0, 1]))
    bottom = int(round(field.start_px(RES)[1]))
    for col in (math.floor(x_px), math.ceil(x_px)):
        assert bitmap[top:bottom, col].any()


def test_no_straight_corridor(field: Field, clearance: npt.NDArray[np.float32]) -> None:
    # every straight path from the start to a point of the finish line passes closer to an
    # obstacle than half the corridor width
    start = field.start_px(RES)
    h, w = clearance.shape
    for t in np.linspace(0.0, 1.0, 71):
        end_m = (1 - t) * np.array(field.finish[0]) + t * np.array(field.finish[1])
        end = field.to_pixels(end_m, RES)
        steps = int(np.hypot(*(end - start))) * 2
        pts = np.rint(start + np.linspace(0.0, 1.0, steps)[:, None] * (end - start)).astype(int)
        cols, rows = np.clip(pts[:, 0], 0, w - 1), np.clip(pts[:, 1], 0, h - 1)
        assert clearance[rows, cols].min() <= CORRIDOR / 2 / RES


@pytest.mark.parametrize("side_lines_are_walls", [False, True])
def test_corridor_from_start_to_finish(
    field: Field,
    raster: tuple[npt.NDArray[np.uint8], npt.NDArray[np.uint8]],
    side_lines_are_walls: bool,
) -> None:
    bitmap, _ = raster
    free = (bitmap == 0).astype(np.uint8)
    if side_lines_are_walls:  # the disc must also stay between the left and right lines
        free = np.pad(free, ((0, 0), (1, 1)))
    dist = cv2.distanceTransform(free, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    if side_lines_are_walls:
        dist = dist[:, 1:-1]
    passable = (dist > CORRIDOR / 2 / RES).astype(np.uint8)
    _, labels = cv2.connectedComponents(passable, connectivity=8)
    col, row = np.rint(field.start_px(RES)).astype(int)
    start_label = labels[row, col]
    assert start_label != 0
    finish_row = int(round(field.finish_px(RES)[0, 1]))
    assert (labels[: finish_row + 1] == start_label).any()


# --------------------------------------------------------------------------------------------
# coordinates and rasterisation


def test_to_pixels(field: Field) -> None:
    np.testing.assert_allclose(field.start_px(RES), [174.5, 439.5])
    np.testing.assert_allclose(field.finish_px(RES), [[-0.5, 39.5], [349.5, 39.5]])
    assert field.finish_px(RES).shape == (2, 2)
    points = np.array([[[0.0, 0.0], [0.01, 0.02]]])
    before = points.copy()
    out = field.to_pixels(points, 0.01)
    assert out.shape == points.shape and out.dtype == np.float64
    np.testing.assert_allclose(out, [[[-0.5, -0.5], [0.5, 1.5]]])
    np.testing.assert_array_equal(points, before)
    assert not np.shares_memory(out, points)


@pytest.mark.parametrize("points", [np.zeros(3), np.zeros((2, 3)), 1.0, [[np.nan, 0.0]]])
def test_to_pixels_rejects_bad_points(field: Field, points: Any) -> None:
    with pytest.raises(ValueError, match="points_m"):
        field.to_pixels(points, RES)


@pytest.mark.parametrize("resolution", [0.0, -0.01, float("nan"), 10.0])
def test_bad_resolution(field: Field, resolution: float) -> None:
    with pytest.raises(ValueError, match="resolution"):
        field.rasterise(resolution)


def test_rasterise_types(raster: tuple[npt.NDArray[np.uint8], npt.NDArray[np.uint8]]) -> None:
    bitmap, class_map = raster
    assert bitmap.shape == class_map.shape == (465, 350)
    assert bitmap.dtype == class_map.dtype == np.uint8
    assert bitmap.flags.c_contiguous and class_map.flags.c_contiguous
    np.testing.assert_array_equal(bitmap, (class_map != 0).astype(np.uint8))
    assert set(np.unique(class_map).tolist()) == {0, 1, 2, 3}


def test_rasterise_pixel_convention() -> None:
    # 0.103 .. 0.197 m covers pixel centres 10 .. 19 (px = m / res - 0.5 = 9.8 .. 19.2)
    bitmap, class_map = small_field(square(0.103, 0.103, 0.197, 0.197, "gate")).rasterise(0.01)
    expected = np.zeros((30, 30), dtype=np.uint8)
    expected[10:20, 10:20] = 1
    np.testing.assert_array_equal(bitmap, expected)
    np.testing.assert_array_equal(class_map, expected * CLASS_IDS["gate"])


def test_rasterise_later_obstacle_wins() -> None:
    f = small_field(square(0.05, 0.05, 0.2, 0.2, "hole"), square(0.1, 0.1, 0.25, 0.25, "wall"))
    _, class_map = f.rasterise(0.01)
    assert class_map[15, 15] == CLASS_IDS["wall"]
    assert class_map[7, 7] == CLASS_IDS["hole"]


@pytest.mark.parametrize("resolution", [0.01, 0.02])
def test_rasterise_agrees_with_point_in_polygon(field: Field, resolution: float) -> None:
    _, class_map = field.rasterise(resolution)
    h, w = class_map.shape
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float64)
    near_any = np.zeros((h, w), dtype=bool)
    for obstacle in field.obstacles:
        inside, dist = inside_margin(field.to_pixels(obstacle.polygon, resolution), xs, ys)
        # OpenCV also sets pixels the outline passes through, up to about 1.1 px from it
        near = dist <= 1.5
        assert (class_map[inside & ~near] == obstacle.class_id).all(), obstacle.kind
        near_any |= inside | near
    assert not class_map[~near_any].any()


def test_rasterise_coarse_resolution_keeps_thin_walls(field: Field) -> None:
    _, class_map = field.rasterise(0.05)
    for kind, class_id in CLASS_IDS.items():
        n, _ = cv2.connectedComponents((class_map == class_id).astype(np.uint8), connectivity=8)
        assert n - 1 >= 1, kind


# --------------------------------------------------------------------------------------------
# rendering


def test_render_colours(field: Field) -> None:
    image = field.render_bgr(RES)
    _, class_map = field.rasterise(RES)
    assert image.shape == (465, 350, 3) and image.dtype == np.uint8
    assert image.flags.c_contiguous
    np.testing.assert_array_equal(image[class_map == 0][0], FIRA_COLOURS_BGR["carpet"])
    assert (image[class_map == 0] == FIRA_COLOURS_BGR["carpet"]).all()
    for kind, class_id in CLASS_IDS.items():
        assert (image[class_map == class_id] == FIRA_COLOURS_BGR[kind]).all(), kind


def test_render_colour_at_obstacle_centres(field: Field) -> None:
    image = field.render_bgr(RES)
    h, w = field.shape(RES)
    for obstacle in field.obstacles:
        alone = small_field(obstacle, width=field.width, height=field.height)
        mask, _ = alone.rasterise(RES)
        depth = cv2.distanceTransform(mask, cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
        row, col = np.unravel_index(int(np.argmax(depth)), (h, w))
        assert tuple(image[row, col]) == FIRA_COLOURS_BGR[obstacle.kind], obstacle.kind


def test_render_noise_is_seeded(field: Field) -> None:
    clean = field.render_bgr(0.02)
    a = field.render_bgr(0.02, noise_sigma=5.0, seed=7)
    b = field.render_bgr(0.02, noise_sigma=5.0, seed=7)
    c = field.render_bgr(0.02, noise_sigma=5.0, seed=8)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    assert not np.array_equal(a, clean)
    np.testing.assert_array_equal(field.render_bgr(0.02, noise_sigma=0.0, seed=7), clean)
    _, class_map = field.rasterise(0.02)
    carpet = class_map == 0  # 40 / 140 / 40 are far from the clipping limits
    diff = a[carpet].astype(np.float64) - clean[carpet]
    assert abs(diff.mean()) < 0.1
    assert diff.std() == pytest.approx(5.0, rel=0.05)


def test_render_noise_without_seed(field: Field) -> None:
    image = field.render_bgr(0.05, noise_sigma=3.0)
    assert image.shape == (93, 70, 3) and image.dtype == np.uint8


def test_render_noise_clips() -> None:
    f = small_field(square(0.05, 0.05, 0.25, 0.25, "hole"))
    image = f.render_bgr(0.01, noise_sigma=200.0, seed=1)
    assert image.min() == 0 and image.max() == 255


@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        ({"noise_sigma": -1.0}, ValueError),
        ({"noise_sigma": float("inf")}, ValueError),
        ({"noise_sigma": "1"}, TypeError),
        ({"noise_sigma": 1.0, "seed": -3}, ValueError),
        ({"noise_sigma": 1.0, "seed": 1.5}, TypeError),
        ({"noise_sigma": 1.0, "seed": True}, TypeError),
    ],
)
def test_render_bad_arguments(field: Field, kwargs: dict[str, Any], error: type) -> None:
    with pytest.raises(error, match="noise_sigma|seed"):
        field.render_bgr(0.05, **kwargs)


# --------------------------------------------------------------------------------------------
# serialisation and validation


def test_json_round_trip(field: Field) -> None:
    text = json.dumps(field.to_dict())
    again = fields.field_from_dict(json.loads(text))
    assert again == field
    assert hash(again) == hash(field)
    assert again.to_dict() == field.to_dict()


def test_obstacle_copies_and_freezes_polygon() -> None:
    vertices = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    obstacle = FieldObstacle("hole", vertices)
    vertices[0, 0] = 0.5
    assert obstacle.polygon[0, 0] == 0.0
    assert obstacle.polygon.dtype == np.float64
    with pytest.raises(ValueError):
        obstacle.polygon[0, 0] = 2.0


def test_field_accepts_integer_and_list_input() -> None:
    obstacle = FieldObstacle("wall", [[0, 0], [1, 0], [1, 1]])  # type: ignore[arg-type]
    f = Field("ints", 2, 3, [1, 2], [[0, 1], [2, 1]], 1, [obstacle])  # type: ignore[arg-type]
    assert f.width == 2.0 and isinstance(f.width, float)
    assert f.start == (1.0, 2.0)
    assert f.finish == ((0.0, 1.0), (2.0, 1.0))
    assert f.obstacles == (obstacle,)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (set_obstacle("kind", "tree"), "kind"),
        (set_obstacle("polygon", [[1.0, 1.0], [1.2, 1.0]]), "at least 3"),
        (set_obstacle("polygon", [[1.0, 1.0, 0.0]] * 3), r"polygon\[0\] must have exactly 2"),
        (set_obstacle("polygon", [[1.0, 1.0], [1.2, float("nan")], [1.0, 1.2]]), "finite"),
        (set_obstacle("polygon", [[1.0, 1.0], [3.6, 1.0], [1.0, 1.2]]), "outside"),
        (set_obstacle("polygon", [[1.0, -0.1], [1.2, 1.0], [1.0, 1.2]]), "outside"),
        (set_obstacle("polygon", [[1.0, 1.0], [1.2], [1.0, 1.2]]), "polygon"),
        (set_obstacle("colour", "blue"), "keys"),
        (lambda d: d["obstacles"][0].pop("kind"), "keys"),
        (set_key("width", float("inf")), "width"),
        (set_key("height", -4.5), "height"),
        (set_key("safety_width", 0.0), "safety_width"),
        (set_key("start", [1.75, 4.7]), "start"),
        (set_key("start", [1.75]), "start"),
        (set_key("finish", [[0.0, 0.4]]), "finish"),
        (set_key("finish", [[0.0, 0.4], [0.0, 0.4]]), "finish"),
        (set_key("finish", [[0.0, 0.4], [3.6, 0.4]]), "finish"),
        (set_key("extra", 1), "unknown key"),
        (lambda d: d.pop("obstacles"), "obstacles"),
    ],
)
def test_field_from_dict_rejects_bad_values(change: Any, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        fields.field_from_dict(mutated(change))


@pytest.mark.parametrize(
    "change",
    [
        set_key("name", 3),
        set_key("width", "3.5"),
        set_key("obstacles", "walls"),
        set_key("obstacles", [["wall"]]),
        set_obstacle("kind", 1),
    ],
)
def test_field_from_dict_rejects_bad_types(change: Any) -> None:
    with pytest.raises(TypeError):
        fields.field_from_dict(mutated(change))


def test_field_from_dict_rejects_non_mapping() -> None:
    with pytest.raises(TypeError, match="mapping"):
        fields.field_from_dict([("name", "x")])  # type: ignore[arg-type]


def test_field_from_dict_leaves_input_untouched() -> None:
    d = fields.default_field().to_dict()
    before = copy.deepcopy(d)
    fields.field_from_dict(d)
    assert d == before
