"""Tests of hpso_cpp.generator: FIRA rules on random fields, exact corridor checks, rendering,
segmentation, planning and the ``hpso field --random`` command line."""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
from functools import cache
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest
import shapely
from shapely.geometry import LineString, Point, Polygon

import hpso_cpp as h
from hpso_cpp import measures
from hpso_cpp.cli import main
from hpso_cpp.fields import CLASS_IDS, Field, FieldObstacle, field_from_dict
from hpso_cpp.generator import PRESETS, RASTER_MARGIN, FieldPreset, random_field
from hpso_cpp.measures import corridor_exists, direct_line_blocked, without_kinds

SEEDS = range(50)
GATE_ONLY_SEEDS = range(25)
TOL = 1e-3  # m: vertices are rounded to 0.1 mm, so lengths and thicknesses move by < 0.2 mm


@cache
def fields_of(preset: str, gate_only: bool = False) -> tuple[Field, ...]:
    seeds = GATE_ONLY_SEEDS if gate_only else SEEDS
    return tuple(random_field(seed, preset, gate_only=gate_only) for seed in seeds)


def polygon(obstacle: FieldObstacle) -> Any:
    return Polygon(obstacle.polygon)


def rect(x0: float, y0: float, x1: float, y1: float, kind: str = "wall") -> FieldObstacle:
    return FieldObstacle(kind, np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]]))


def adult_field(*obstacles: FieldObstacle) -> Field:
    """An empty adult-size field (3.5 x 4.8 m, start (1.75, 4.5), finish at y = 0.5)."""
    p = PRESETS["adult"]
    return Field("hand-made", p.width, p.height, p.start, p.finish, p.safety_width, obstacles)


def barrier_with_gap(gap_left: float, gap_right: float, y: float = 2.5) -> Field:
    """Two walls across the field at ``y`` leaving the gap ``[gap_left, gap_right]``."""
    return adult_field(rect(0.0, y, gap_left, y + 0.05), rect(gap_right, y, 3.5, y + 0.05))


def raster_passable(field: Field, width: float, resolution: float = 0.01) -> bool:
    """Pixel-centre check: a path of pixels with clearance > width / 2 joins start and finish."""
    bitmap, _ = field.rasterise(resolution)
    dist = cv2.distanceTransform((bitmap == 0).astype(np.uint8), cv2.DIST_L2, cv2.DIST_MASK_PRECISE)
    passable = (dist > width / resolution / 2).astype(np.uint8)
    _, labels = cv2.connectedComponents(passable, connectivity=8)
    col, row = np.rint(field.start_px(resolution)).astype(int)
    finish_row = int(round(field.finish_px(resolution)[0, 1]))
    return bool(labels[row, col] != 0 and (labels[: finish_row + 1] == labels[row, col]).any())


def iou(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.count_nonzero(a & b) / np.count_nonzero(a | b))


# --------------------------------------------------------------------------------------------
# presets


def test_presets_follow_the_rules_table() -> None:
    kid, adult = PRESETS["kid"], PRESETS["adult"]
    assert sorted(PRESETS) == ["adult", "kid"]
    assert (kid.length, kid.end_zone, kid.start_free_radius, kid.corridor) == (3.0, 0.3, 0.15, 0.4)
    assert (adult.length, adult.end_zone, adult.start_free_radius, adult.corridor) == (
        4.0,
        0.5,
        0.25,
        0.6,
    )
    assert kid.width > 2.0 and adult.width > 3.0
    assert adult.safety_width == h.fields.default_field().safety_width == 0.4
    assert kid.safety_width == 0.25
    for preset in (kid, adult):
        assert preset.safety_width < preset.corridor
        assert preset.wall_count[0] >= 5
        assert preset.wall_length[0] >= 0.40 and preset.v_arm_length[0] >= 0.40
        assert preset.gate_length[0] >= 0.50
        # Behind the start the map holds the start's free disc C and the disc of diameter S.
        behind = max(preset.start_free_radius, preset.corridor / 2)
        assert preset.behind_start == behind > preset.safety_width / 2
        assert preset.height == pytest.approx(preset.end_zone + preset.length + preset.behind_start)


@pytest.mark.parametrize(
    ("change", "error"),
    [
        ({"safety_width": 0.6}, ValueError),
        ({"length": -1.0}, ValueError),
        ({"corridor": 4.0}, ValueError),
        ({"wall_count": (5, 4)}, ValueError),
        ({"wall_count": (4.5, 6)}, ValueError),
        ({"wall_length": ("a", 1.0)}, TypeError),
        ({"wall_length": [0.4, 0.8]}, TypeError),
        ({"v_wall_probability": 1.5}, ValueError),
        ({"width": float("nan")}, ValueError),
        ({"min_gap": True}, TypeError),
        ({"name": ""}, TypeError),
    ],
)
def test_preset_validation(change: dict[str, Any], error: type) -> None:
    with pytest.raises(error):
        dataclasses.replace(PRESETS["adult"], **change)


# --------------------------------------------------------------------------------------------
# FIRA rules on generated fields


def check_rules(field: Field, preset: FieldPreset) -> None:
    """Every rule the generator promises, on one field; the message names the field."""
    name = field.name
    # layout mirrors the default field: x across, y down, finish across the top
    assert (field.width, field.height) == (preset.width, pytest.approx(preset.height)), name
    assert field.start == preset.start and field.finish == preset.finish, name
    assert field.start[1] - field.finish[0][1] == pytest.approx(preset.length), name
    assert field.safety_width == preset.safety_width, name

    kinds = [o.kind for o in field.obstacles]
    assert kinds.count("wall") >= 5 and kinds.count("gate") == 1 and kinds.count("hole") == 1
    assert set(kinds) == {"wall", "gate", "hole"}, name

    polygons = [polygon(o) for o in field.obstacles]
    for obstacle, poly in zip(field.obstacles, polygons):
        assert poly.is_valid and poly.area > 0.0, name
        xs, ys = obstacle.polygon[:, 0], obstacle.polygon[:, 1]
        # inside the field, between the finish line (end zone empty) and the start point
        assert xs.min() >= 0.0 and xs.max() <= preset.width, name
        assert ys.min() > preset.end_zone and ys.max() <= preset.start[1], name
        if obstacle.kind == "wall" and len(obstacle.polygon) == 4:
            (_, _), (a, b), _ = cv2.minAreaRect(obstacle.polygon.astype(np.float32))
            assert min(a, b) == pytest.approx(preset.wall_thickness, abs=TOL), name
            assert preset.wall_length[0] - TOL <= max(a, b) <= preset.wall_length[1] + TOL
            assert poly.area == pytest.approx(min(a, b) * max(a, b), rel=5e-3), name
        elif obstacle.kind == "wall":
            check_v_wall(obstacle.polygon, preset, name)
        elif obstacle.kind == "gate":
            assert len(obstacle.polygon) == 4, name
            (_, _), (a, b), _ = cv2.minAreaRect(obstacle.polygon.astype(np.float32))
            assert min(a, b) == pytest.approx(preset.gate_thickness, abs=TOL), name
            assert 0.05 <= min(a, b) <= 0.10 and max(a, b) >= 0.50 - TOL, name
        else:
            assert len(obstacle.polygon) >= 5, name
            assert poly.convex_hull.area == pytest.approx(poly.area, rel=1e-6), name
            extent = obstacle.polygon.max(axis=0) - obstacle.polygon.min(axis=0)
            assert 0.1 <= extent.min() and extent.max() <= 0.5, name
            assert 0.02 <= poly.area <= 0.2, name

    # obstacles apart from each other (separate components), start disc free
    for i, a in enumerate(polygons):
        for b in polygons[i + 1 :]:
            assert a.distance(b) >= preset.min_gap - 1e-9, name
        assert a.distance(Point(field.start)) > preset.start_free_radius, name

    # an obstacle on the direct line, checked independently of direct_line_blocked
    line = LineString([field.start, (field.start[0], field.finish[0][1])])
    assert any(line.intersects(p) for p in polygons), name
    assert direct_line_blocked(field), name


def check_v_wall(vertices: np.ndarray, preset: FieldPreset, name: str) -> None:
    """Six vertices: arm end, outer apex, arm end, arm end, inner apex, arm end."""
    assert len(vertices) == 6, name
    apex = (vertices[1] + vertices[4]) / 2
    ends = ((vertices[0] + vertices[5]) / 2, (vertices[2] + vertices[3]) / 2)
    assert np.linalg.norm(vertices[0] - vertices[5]) == pytest.approx(
        preset.wall_thickness, abs=TOL
    )
    assert np.linalg.norm(vertices[2] - vertices[3]) == pytest.approx(
        preset.wall_thickness, abs=TOL
    )
    arms = [float(np.linalg.norm(end - apex)) for end in ends]
    for arm in arms:
        assert preset.v_arm_length[0] - TOL <= arm <= preset.v_arm_length[1] + TOL, name
    # area / thickness is the centre-line length of both arms together
    assert Polygon(vertices).area / preset.wall_thickness == pytest.approx(sum(arms), abs=2 * TOL)
    assert not cv2.isContourConvex(vertices.astype(np.float32)), name
    opening = math.degrees(math.acos(np.dot(ends[0] - apex, ends[1] - apex) / (arms[0] * arms[1])))
    assert 60.0 - 0.5 <= opening <= 120.0 + 0.5, name


@pytest.mark.parametrize("preset", ["adult", "kid"])
def test_rules_hold(preset: str) -> None:
    fields = fields_of(preset)
    for field in fields:
        check_rules(field, PRESETS[preset])
        assert corridor_exists(field, PRESETS[preset].corridor), field.name
        # the planner's own width passes on the 1 cm raster too (pixel-centre clearance)
        assert raster_passable(field, field.safety_width), field.name
    # the generator uses its freedom: both wall shapes, varying counts
    shapes = {len(o.polygon) for f in fields for o in f.obstacles if o.kind == "wall"}
    assert shapes == {4, 6}
    assert len({sum(o.kind == "wall" for o in f.obstacles) for f in fields}) == 3


@pytest.mark.parametrize("preset", ["adult", "kid"])
def test_gate_only_fields(preset: str) -> None:
    p = PRESETS[preset]
    for field in fields_of(preset, gate_only=True):
        check_rules(field, p)
        assert field.name.endswith("-gate-only")
        # with the gate as an obstacle no S-wide way exists; without it one does
        assert not corridor_exists(field, p.corridor), field.name
        assert corridor_exists(field, p.corridor, ignore_kinds=("gate",)), field.name
        assert corridor_exists(without_kinds(field, ["gate"]), p.corridor), field.name
        # nor does a way as wide as the robot (less the raster margin), even along the sides
        assert not corridor_exists(field, p.safety_width - RASTER_MARGIN, side_clearance=0.0), (
            field.name
        )
        assert not raster_passable(field, field.safety_width), field.name
        assert raster_passable(without_kinds(field, ["gate"]), field.safety_width), field.name


def test_kinds_only_in_gate_only_mode_differ() -> None:
    normal, gate_only = random_field(4), random_field(4, gate_only=True)
    assert normal != gate_only
    assert corridor_exists(normal, 0.6) and not corridor_exists(gate_only, 0.6)


# --------------------------------------------------------------------------------------------
# determinism


def field_digest(field: Field) -> str:
    return hashlib.sha256(json.dumps(field.to_dict(), sort_keys=True).encode()).hexdigest()


def test_same_seed_same_field() -> None:
    for preset in ("adult", "kid"):
        for seed in (0, 7, 2**40):
            a = random_field(seed, preset)
            np.random.seed(12345)  # noqa: NPY002 - the global numpy state plays no part
            b = random_field(seed, preset)
            assert a == b and a.to_dict() == b.to_dict()
            assert random_field(np.int64(seed), preset) == a
    assert random_field(3, PRESETS["kid"]) == random_field(3, "kid")
    assert random_field(3, gate_only=True) == random_field(3, gate_only=True)


def test_different_seeds_differ() -> None:
    for preset in ("adult", "kid"):
        fields = fields_of(preset)
        assert len({field_digest(f) for f in fields}) == len(fields)
        assert len({f.name for f in fields}) == len(fields)
    assert random_field(5, "adult").obstacles != random_field(5, "kid").obstacles


def test_generated_fields_are_pinned() -> None:
    """Fixed digests: the same seed must give these fields on any machine and numpy build.

    Changing the generator changes them; update the digests only on purpose.
    """
    assert random_field(0).name == "fira-adult-random-0"
    assert random_field(0, "kid", gate_only=True).name == "fira-kid-random-0-gate-only"
    digests = {
        ("adult", False): field_digest(random_field(0, "adult")),
        ("kid", False): field_digest(random_field(0, "kid")),
        ("adult", True): field_digest(random_field(0, "adult", gate_only=True)),
    }
    assert digests == PINNED_DIGESTS


#: sha256 of the sorted-key JSON of seed 0's fields.
PINNED_DIGESTS = {
    ("adult", False): "85455e706cf146dd948de4ca3a0b5ccda620f5e04c6ba3dfdae9142fa9634857",
    ("kid", False): "507d0892c9454b3d8278ae46a5dbfa553f046f273cd16070502bc49b68075678",
    ("adult", True): "94e1f999f4d2724ede1374c1b31c4e3f4d88005e756eb1fb1a75af59cee100b4",
}


def test_round_trip_through_json() -> None:
    field = random_field(11, "kid", gate_only=True)
    again = field_from_dict(json.loads(json.dumps(field.to_dict())))
    assert again == field


# --------------------------------------------------------------------------------------------
# bad arguments


@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        ({"seed": -1}, ValueError),
        ({"seed": True}, TypeError),
        ({"seed": 1.0}, TypeError),
        ({"seed": "1"}, TypeError),
        ({"seed": None}, TypeError),
        ({"seed": 1, "preset": "giant"}, ValueError),
        ({"seed": 1, "preset": 3}, TypeError),
        ({"seed": 1, "max_tries": 0}, ValueError),
        ({"seed": 1, "max_tries": 2.0}, TypeError),
        ({"seed": 1, "max_tries": True}, TypeError),
        ({"seed": 1, "gate_only": "yes"}, TypeError),
    ],
)
def test_random_field_rejects_bad_arguments(kwargs: dict[str, Any], error: type) -> None:
    with pytest.raises(error):
        random_field(**kwargs)


def test_random_field_gives_up_with_a_clear_error() -> None:
    crowded = dataclasses.replace(PRESETS["kid"], name="crowded", wall_count=(40, 40))
    with pytest.raises(RuntimeError, match="no valid crowded field found for seed 2 in 3"):
        random_field(2, crowded, max_tries=3)


@pytest.mark.parametrize(
    ("args", "kwargs", "error"),
    [
        ((0.0,), {}, ValueError),
        ((-0.6,), {}, ValueError),
        ((float("nan"),), {}, ValueError),
        (("0.6",), {}, TypeError),
        ((True,), {}, TypeError),
        ((0.6,), {"side_clearance": -0.1}, ValueError),
        ((0.6,), {"side_clearance": float("inf")}, ValueError),
        ((0.6,), {"ignore_kinds": "gate"}, TypeError),
        ((0.6,), {"ignore_kinds": ["tree"]}, ValueError),
    ],
)
def test_corridor_exists_rejects_bad_arguments(
    args: tuple[Any, ...], kwargs: dict[str, Any], error: type
) -> None:
    with pytest.raises(error):
        corridor_exists(adult_field(), *args, **kwargs)


def test_non_fields_are_rejected() -> None:
    with pytest.raises(TypeError):
        corridor_exists({"width": 3.5}, 0.6)  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        direct_line_blocked(None)  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        without_kinds("field", ["gate"])  # type: ignore[arg-type]


# --------------------------------------------------------------------------------------------
# corridor_exists and direct_line_blocked on hand-made fields


S = 0.60


@pytest.mark.parametrize(("gap", "expected"), [(S + 0.002, True), (S - 0.002, False)])
def test_gap_in_a_wall(gap: float, expected: bool) -> None:
    field = barrier_with_gap(1.0, 1.0 + gap)
    assert corridor_exists(field, S) is expected
    assert corridor_exists(field, gap - 0.01)  # a thinner disc passes either way
    assert not corridor_exists(field, gap + 0.01)


@pytest.mark.parametrize(("gap", "expected"), [(S + 0.002, True), (S - 0.002, False)])
def test_gap_at_the_side_line(gap: float, expected: bool) -> None:
    """The disc stays between the side lines: a gap at a side line must be S wide."""
    field = adult_field(rect(gap, 2.5, 3.5, 2.55))
    assert corridor_exists(field, S) is expected
    mirrored = adult_field(rect(0.0, 2.5, 3.5 - gap, 2.55))
    assert corridor_exists(mirrored, S) is expected


@pytest.mark.parametrize(("gap", "expected"), [(S / 2 + 0.002, True), (S / 2 - 0.002, False)])
def test_side_clearance_zero_lets_the_centre_run_along_the_side(gap: float, expected: bool) -> None:
    field = adult_field(rect(gap, 2.5, 3.5, 2.55))
    assert corridor_exists(field, S, side_clearance=0.0) is expected
    assert not corridor_exists(field, S)


def test_corridor_simple_cases() -> None:
    assert corridor_exists(adult_field(), S)
    assert not corridor_exists(adult_field(), 3.5)  # no room between the side lines
    # 0.30 m of map behind the start point: a disc up to 0.60 m wide fits there, no wider.
    assert corridor_exists(adult_field(), 0.60)
    assert not corridor_exists(adult_field(), 0.61)
    # a wall across the whole field
    assert not corridor_exists(adult_field(rect(0.0, 2.0, 3.5, 2.05)), 0.01)
    # the start disc touches a wall: the disc cannot even start
    near_start = adult_field(rect(1.0, 4.16, 2.5, 4.21))
    assert not corridor_exists(near_start, S)  # 0.29 m ahead of the start, S / 2 = 0.30
    assert corridor_exists(near_start, 0.55)
    # a gate across the field: crawling robots (ignore_kinds) get through
    gated = adult_field(rect(0.0, 2.0, 3.5, 2.08, "gate"))
    assert not corridor_exists(gated, S)
    assert corridor_exists(gated, S, ignore_kinds=("gate",))
    assert corridor_exists(without_kinds(gated, {"gate"}), S)
    assert without_kinds(gated, ["hole"]) == gated


def test_corridor_pocket_around_the_start() -> None:
    """A U of walls open towards the bottom: the disc must go down and around."""
    u_shape = [
        rect(1.0, 3.6, 2.5, 3.65),  # across, above the start
        rect(1.0, 3.6, 1.05, 4.6),  # left arm down to the map's edge
        rect(2.45, 3.6, 2.5, 4.6),  # right arm
    ]
    assert not corridor_exists(adult_field(*u_shape), S)
    shorter = [u_shape[0], rect(1.0, 3.6, 1.05, 3.9), rect(2.45, 3.6, 2.5, 3.9)]
    assert corridor_exists(adult_field(*shorter), S)  # around the arms' lower ends


def test_finish_line_partly_blocked() -> None:
    # an obstacle right at the finish line leaves only a strip at the right side line
    field = adult_field(rect(0.0, 0.55, 2.8, 0.6))
    assert corridor_exists(field, S)
    assert not corridor_exists(adult_field(rect(0.0, 0.55, 3.0, 0.6)), S)


def test_grown_obstacles_contain_the_true_offset() -> None:
    """Conservative: every point within r of an obstacle lies in the grown polygon."""
    for field in (*fields_of("adult")[:5], *fields_of("kid", gate_only=True)[:5]):
        for obstacle in field.obstacles:
            poly = polygon(obstacle)
            for radius in (0.2, 0.3):
                grown = measures._grow(poly, radius)
                assert grown.contains(poly)
                assert shapely.distance(poly, grown.boundary) >= radius - 1e-12
                # and not by much: no vertex of the grown outline is 0.1 mm too far out
                vertices = shapely.points(shapely.get_coordinates(grown.boundary))
                assert shapely.distance(vertices, poly).max() <= radius + 1e-4


def test_direct_line_blocked_hand_made() -> None:
    assert not direct_line_blocked(adult_field())
    assert not direct_line_blocked(adult_field(rect(0.0, 2.0, 1.7, 2.05)))
    assert direct_line_blocked(adult_field(rect(0.0, 2.0, 1.8, 2.05)))
    assert direct_line_blocked(adult_field(rect(1.75, 2.0, 2.5, 2.05)))  # touching counts
    assert direct_line_blocked(adult_field(rect(1.5, 2.0, 2.0, 2.08, "hole")))
    # beyond the finish line or behind the start does not count
    assert not direct_line_blocked(adult_field(rect(1.5, 0.1, 2.0, 0.4)))


# --------------------------------------------------------------------------------------------
# rasterising, rendering and segmentation


def test_rasterise_generated_fields() -> None:
    for field in (*fields_of("adult")[:5], *fields_of("kid", gate_only=True)[:5]):
        bitmap, class_map = field.rasterise(0.01)
        assert bitmap.shape == class_map.shape == field.shape(0.01)
        for kind, class_id in CLASS_IDS.items():
            n, _ = cv2.connectedComponents((class_map == class_id).astype(np.uint8), connectivity=8)
            assert n - 1 == sum(o.kind == kind for o in field.obstacles), (field.name, kind)


@pytest.mark.parametrize(
    ("render", "bound"),
    [({}, 0.9), ({"noise_sigma": 15.0, "illumination": 0.2}, 0.85)],
)
def test_segmentation_recovers_the_classes(render: dict[str, Any], bound: float) -> None:
    """Measured worst IoU over 80 fields: 0.974 noise free, 0.953 with noise and gradient."""
    for field in (*fields_of("adult")[:8], *fields_of("kid", gate_only=True)[:8]):
        _, class_map = field.rasterise(0.01)
        image = field.render_bgr(0.01, seed=5, **render)
        result = h.segment_colours(image)
        for class_id in CLASS_IDS.values():
            score = iou(result.class_map == class_id, class_map == class_id)
            assert score > bound, (field.name, class_id, score)
        assert len(h.ObstacleMap(result.mask).obstacles) == len(field.obstacles), field.name


def test_render_illumination() -> None:
    field = random_field(1)
    clean = field.render_bgr(0.02)
    lit = field.render_bgr(0.02, seed=3, illumination=0.15)
    np.testing.assert_array_equal(lit, field.render_bgr(0.02, seed=3, illumination=0.15))
    assert not np.array_equal(lit, field.render_bgr(0.02, seed=4, illumination=0.15))
    ratio = lit.astype(np.float64) / clean
    assert ratio.min() >= 0.85 - 0.02 and ratio.max() <= 1.15 + 0.02
    assert ratio.max() - ratio.min() > 0.25  # a real gradient across the image
    # without illumination the noise is what it always was; with 0 nothing changes
    np.testing.assert_array_equal(
        field.render_bgr(0.02, noise_sigma=5.0, seed=7),
        field.render_bgr(0.02, noise_sigma=5.0, seed=7, illumination=0.0),
    )
    np.testing.assert_array_equal(field.render_bgr(0.02, illumination=0.0, seed=1), clean)
    for bad in (-0.1, 1.0, float("nan")):
        with pytest.raises(ValueError, match="illumination"):
            field.render_bgr(0.02, illumination=bad)
    with pytest.raises(TypeError, match="illumination"):
        field.render_bgr(0.02, illumination="0.1")  # type: ignore[arg-type]


# --------------------------------------------------------------------------------------------
# planning


def test_h_pso_plans_on_generated_adult_fields() -> None:
    """Measured: 39 of seeds 0-39 collision free at E = 150 with the default restarts."""
    config = h.PlannerConfig(iterations=150)
    found = 0
    for seed, field in enumerate(fields_of("adult")[:10]):
        result = h.plan(h.problem_from_field(field), config, "h-pso", seed)
        found += result.collision_free
        assert (result.status == h.PlanStatus.FOUND) == result.collision_free
    assert found >= 8


def test_h_pso_reports_gate_only_fields_infeasible() -> None:
    """Guaranteed by construction, not just likely.

    Gate-only fields block not only S but the robot itself: every gap of the barrier is
    narrower than ``safety_width - RASTER_MARGIN`` (the side gaps half that, because the
    planner's map ends at the side lines with nothing beyond), checked exactly by
    corridor_exists(..., side_clearance=0). Every point of a rasterised polygon is within
    about 1.12 px of a set pixel's centre, less than the 1.5 px margin per side at 1 cm/px,
    so every path crossing the barrier has an obstacle pixel centre within w / 2 and no plan
    can be collision free.
    """
    config = h.PlannerConfig(iterations=150)
    for field in (*fields_of("adult", gate_only=True)[:6], *fields_of("kid", gate_only=True)[:4]):
        result = h.plan(h.problem_from_field(field), config, "h-pso", 1)
        assert not result.collision_free, field.name
        assert result.status in (h.PlanStatus.NOT_FOUND, h.PlanStatus.NO_WAY), field.name


# --------------------------------------------------------------------------------------------
# command line


def test_cli_field_random(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out, saved = tmp_path / "out.json", tmp_path / "sub" / "field.json"
    argv = ["field", "--random", "3", "--preset", "kid", "--json", str(out)]
    assert main([*argv, "--save-field", str(saved)]) == 0
    summary = json.loads(out.read_text())
    expected = random_field(3, "kid")
    assert summary["shape"] == list(expected.shape(0.01))
    assert summary["generator"] == {"seed": 3, "preset": "kid", "gate_only": False}
    assert summary["source"] == "random field 'fira-kid-random-3'"
    assert len(summary["obstacles"]) == len(expected.obstacles)
    assert field_from_dict(json.loads(saved.read_text())) == expected
    assert "fira-kid-random-3" in capsys.readouterr().out

    assert main(["field", "--random", "3", "--gate-only", "--save-field", str(saved)]) == 0
    assert field_from_dict(json.loads(saved.read_text())) == random_field(3, gate_only=True)


def test_cli_save_field_of_the_built_in_field(tmp_path: Path) -> None:
    saved = tmp_path / "default.json"
    assert main(["field", "--save-field", str(saved)]) == 0
    assert field_from_dict(json.loads(saved.read_text())) == h.fields.default_field()


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--random", "-2"], "seed must be non-negative"),
        (["--preset", "kid"], "need --random"),
        (["--gate-only"], "need --random"),
        (["map.png", "--random", "1"], "do not also give a map"),
        (["map.png", "--save-field", "f.json"], "--save-field needs"),
    ],
)
def test_cli_field_random_bad_arguments(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["field", *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("hpso field: error: ") and message in err
    assert err.count("\n") == 1


def test_cli_field_unknown_preset(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as exit_info:
        main(["field", "--random", "1", "--preset", "giant"])
    assert exit_info.value.code == 2
    assert "invalid choice" in capsys.readouterr().err


def test_cli_accepts_every_preset() -> None:
    from hpso_cpp.cli import build_parser

    for name in PRESETS:
        args = build_parser().parse_args(["field", "--random", "1", "--preset", name])
        assert (args.random, args.preset) == (1, name)
