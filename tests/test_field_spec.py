"""The C++ reading of field JSON (hpso/field_spec.hpp) against hpso_cpp.fields and api.

The C++ side must accept the same descriptions, draw the same pixels and build the same
planning problem as Python, so that ``hpso_bench`` plans on the fields Python plans on.
"""

from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest

import hpso_cpp
from conftest import mutated, set_key, set_obstacle
from hpso_cpp import _core, fields
from hpso_cpp.fields import CLASS_IDS, Field, FieldObstacle
from hpso_cpp.problems import make_problem, problem_from_field

#: Resolutions checked, m/px; 2^-7 is exact in binary, so vertices can be put on the
#: rounding ties of the fixed-point conversion (see tie_vertex).
RESOLUTIONS = (0.01, 0.02, 0.005, 2.0**-7)
RANDOM_FIELDS = 20
DATA_FILE = Path(fields.__file__).with_name("data") / "default_field.json"


# --------------------------------------------------------------------------------------------
# random fields


def tie_vertex(rng: np.random.Generator, width: float, height: float) -> list[float]:
    """A vertex whose fixed-point coordinates at 2^-7 m/px are exact halves (rint ties)."""
    res = 2.0**-7
    scale = 1 << fields.SUBPIXEL_SHIFT
    point = []
    for size in (width, height):
        limit = int((size / res - 1.0) * scale)
        fixed = int(rng.integers(0, max(1, limit))) + 0.5
        point.append((fixed / scale + 0.5) * res)
    return point


def random_polygon(rng: np.random.Generator, width: float, height: float) -> np.ndarray:
    """One polygon of a random style: box, thin rotated wall, star, scribble or tie points."""
    style = rng.integers(0, 6)
    cx, cy = rng.uniform(0.0, width), rng.uniform(0.0, height)
    if style == 0:  # axis-aligned box, corners on a 2.5 mm grid (pixel edges and centres)
        x0, x1 = sorted(np.round(rng.uniform(0.0, width, 2) / 0.0025) * 0.0025)
        y0, y1 = sorted(np.round(rng.uniform(0.0, height, 2) / 0.0025) * 0.0025)
        poly = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])
    elif style == 1:  # thin wall, 1-6 cm thick, any angle
        length, thick = rng.uniform(0.05, 1.0), rng.uniform(0.01, 0.06)
        angle = rng.uniform(0.0, math.pi)
        u = np.array([math.cos(angle), math.sin(angle)])
        n = np.array([-u[1], u[0]])
        c = np.array([cx, cy])
        poly = np.array(
            [
                c - 0.5 * length * u - 0.5 * thick * n,
                c + 0.5 * length * u - 0.5 * thick * n,
                c + 0.5 * length * u + 0.5 * thick * n,
                c - 0.5 * length * u + 0.5 * thick * n,
            ]
        )
    elif style == 2:  # star-shaped, possibly concave
        k = int(rng.integers(3, 13))
        angles = np.sort(rng.uniform(0.0, 2.0 * math.pi, k))
        radii = rng.uniform(0.005, 0.4, k)
        poly = np.stack([cx + radii * np.cos(angles), cy + radii * np.sin(angles)], axis=1)
    elif style == 3:  # arbitrary points: self-intersecting outlines
        k = int(rng.integers(3, 9))
        poly = np.stack([rng.uniform(0.0, width, k), rng.uniform(0.0, height, k)], axis=1)
    elif style == 4:  # touching the map's border
        k = int(rng.integers(3, 7))
        poly = np.stack([rng.uniform(0.0, width, k), rng.uniform(0.0, height, k)], axis=1)
        poly[0, 0], poly[1, 1] = 0.0, height
        poly[2, 0] = width
    else:  # rounding ties at 2^-7 m/px
        k = int(rng.integers(3, 7))
        poly = np.array([tie_vertex(rng, width, height) for _ in range(k)])
    return np.clip(poly, 0.0, [width, height])


def random_field(seed: int) -> Field:
    """A valid field of random size and obstacles, built with the Python Field API."""
    rng = np.random.default_rng(seed)
    width = float(rng.uniform(0.3, 4.0))
    height = float(rng.uniform(0.3, 4.5))
    if seed % 4 == 0:  # sizes on the centimetre grid, like real fields
        width, height = round(width, 2), round(height, 2)
    kinds = sorted(CLASS_IDS)
    obstacles = tuple(
        FieldObstacle(kinds[int(rng.integers(0, len(kinds)))], random_polygon(rng, width, height))
        for _ in range(int(rng.integers(0, 12)))
    )
    start_y = height if seed % 3 == 0 else float(rng.uniform(0.0, height))  # on the edge
    start = (float(rng.uniform(0.0, width)), start_y)
    if seed % 2 == 0:
        y = float(rng.uniform(0.0, height))
        finish = ((0.0, y), (width, y))
    else:
        finish = (
            (float(rng.uniform(0.0, width)), float(rng.uniform(0.0, height))),
            (float(rng.uniform(0.0, width)), float(rng.uniform(0.0, height))),
        )
    return Field(
        name=f"random-{seed}",
        width=width,
        height=height,
        start=start,
        finish=finish,
        safety_width=float(rng.uniform(0.05, 0.6)),
        obstacles=obstacles,
    )


def all_fields() -> list[Field]:
    return [fields.default_field()] + [random_field(seed) for seed in range(RANDOM_FIELDS)]


def spec_of(field: Field) -> _core.FieldSpec:
    return _core.parse_field_spec(json.dumps(field.to_dict()))


# --------------------------------------------------------------------------------------------
# parsing


def test_default_field_file_matches_python() -> None:
    spec = _core.load_field_spec(DATA_FILE)
    field = fields.default_field()
    assert_same_description(spec, field)
    assert _core.load_field_spec(str(DATA_FILE)).name == "fira-adult-default"


def assert_same_description(spec: _core.FieldSpec, field: Field) -> None:
    assert spec.name == field.name
    assert spec.width == field.width
    assert spec.height == field.height
    assert spec.start == field.start
    assert spec.finish == field.finish
    assert spec.safety_width == field.safety_width
    assert len(spec.obstacles) == len(field.obstacles)
    for ours, theirs in zip(spec.obstacles, field.obstacles):
        assert ours.kind == theirs.kind
        assert ours.class_id == theirs.class_id
        assert ours.polygon.dtype == np.float64
        assert np.array_equal(ours.polygon, theirs.polygon)


@pytest.mark.parametrize("seed", range(RANDOM_FIELDS))
def test_random_field_round_trips_through_a_file(seed: int, tmp_path: Path) -> None:
    field = random_field(seed)
    path = tmp_path / "field.json"
    path.write_text(json.dumps(field.to_dict(), indent=2), encoding="utf-8")
    assert_same_description(_core.load_field_spec(path), field)
    assert_same_description(spec_of(field), field)


def test_spec_is_read_only() -> None:
    spec = _core.load_field_spec(DATA_FILE)
    with pytest.raises(AttributeError):
        spec.width = 1.0  # type: ignore[misc]
    polygon = spec.obstacles[0].polygon
    with pytest.raises(ValueError):
        polygon[0, 0] = 1.0
    assert not polygon.flags.writeable
    assert "fira-adult-default" in repr(spec)


# --------------------------------------------------------------------------------------------
# raster and problem


def opencv_raster(field: Field, resolution: float) -> np.ndarray:
    """The class map as ``cv2.fillPoly`` (LINE_8, SUBPIXEL_SHIFT bits) draws it: the
    independent reference for the core's rasteriser."""
    class_map = np.zeros(field.shape(resolution), dtype=np.uint8)
    scale = float(1 << fields.SUBPIXEL_SHIFT)
    for obstacle in field.obstacles:
        fixed = np.rint(field.to_pixels(obstacle.polygon, resolution) * scale)
        cv2.fillPoly(
            class_map,
            [fixed.astype(np.int32).reshape(-1, 1, 2)],
            color=int(obstacle.class_id),
            lineType=cv2.LINE_8,
            shift=fields.SUBPIXEL_SHIFT,
        )
    return class_map


#: OpenCV changed fillPoly's rule in 4.7 and 4.11; the core follows the current one.
OPENCV_FILL_RULE = tuple(int(part) for part in cv2.__version__.split(".")[:2]) >= (4, 11)


@pytest.mark.skipif(not OPENCV_FILL_RULE, reason="cv2 < 4.11 fills polygons differently")
@pytest.mark.parametrize("resolution", RESOLUTIONS)
@pytest.mark.parametrize("index", range(RANDOM_FIELDS + 1))
def test_raster_equals_opencv(index: int, resolution: float) -> None:
    field = fields.default_field() if index == 0 else random_field(index - 1)
    spec = spec_of(field)
    class_map = opencv_raster(field, resolution)
    ours = _core.rasterise_field(spec, resolution)
    assert ours.dtype == np.uint8
    assert ours.shape == class_map.shape
    assert np.array_equal(ours, (class_map != 0).astype(np.uint8))
    assert np.array_equal(_core.rasterise_field_classes(spec, resolution), class_map)
    bitmap, python_classes = field.rasterise(resolution)
    assert np.array_equal(python_classes, class_map)
    assert np.array_equal(bitmap, ours)


def python_problem(field: Field, resolution: float) -> _core.Problem:
    """The problem of a field built on the Python side: its raster, start and finish in pixels
    clipped to the outermost pixel centres, and its safety width in pixels."""
    bitmap, _ = field.rasterise(resolution)
    height, width = bitmap.shape
    upper = np.array([width - 1.0, height - 1.0])
    return make_problem(
        _core.ObstacleMap(bitmap, resolution),
        start=np.clip(field.start_px(resolution), 0.0, upper),
        finish=np.clip(field.finish_px(resolution), 0.0, upper),
        safety_width=field.safety_width / resolution,
    )


@pytest.mark.parametrize("resolution", RESOLUTIONS)
@pytest.mark.parametrize("index", range(RANDOM_FIELDS + 1))
def test_problem_equals_python(index: int, resolution: float) -> None:
    field = fields.default_field() if index == 0 else random_field(index - 1)
    ours = _core.field_problem(spec_of(field), resolution)
    theirs = python_problem(field, resolution)
    assert ours.map.shape == theirs.map.shape
    assert ours.map.resolution == theirs.map.resolution
    assert np.array_equal(ours.map.bitmap, theirs.map.bitmap)
    for name in ("start", "finish"):
        ours_segment, theirs_segment = getattr(ours, name), getattr(theirs, name)
        assert np.array_equal(ours_segment.a, theirs_segment.a), name
        assert np.array_equal(ours_segment.b, theirs_segment.b), name
    assert ours.safety_width == theirs.safety_width


def test_tie_vertices_are_exact_halves() -> None:
    """The tie style really produces .5 fixed-point values (else the tie check is vacuous)."""
    rng = np.random.default_rng(0)
    field = fields.default_field()
    res = 2.0**-7
    for _ in range(10):
        px = field.to_pixels(tie_vertex(rng, 3.0, 3.0), res) * (1 << fields.SUBPIXEL_SHIFT)
        assert np.all(px - np.floor(px) == 0.5)


# --------------------------------------------------------------------------------------------
# bad input


BAD_DESCRIPTIONS = [
    # (change, a part of the C++ message naming the key)
    (set_obstacle("kind", "tree"), "obstacles[0].kind"),
    (set_obstacle("kind", 1), "obstacles[0].kind"),
    (set_obstacle("polygon", [[1.0, 1.0], [1.2, 1.0]]), "at least 3"),
    (set_obstacle("polygon", [[1.0, 1.0, 0.0]] * 3), "obstacles[0].polygon[0]"),
    (set_obstacle("polygon", [[1.0, 1.0], [3.6, 1.0], [1.0, 1.2]]), "outside"),
    (set_obstacle("polygon", [[1.0, -0.1], [1.2, 1.0], [1.0, 1.2]]), "outside"),
    (set_obstacle("polygon", [[1.0, 1.0], [1.2], [1.0, 1.2]]), "obstacles[0].polygon[1]"),
    (set_obstacle("polygon", "square"), "obstacles[0].polygon"),
    (set_obstacle("colour", "blue"), "obstacles[0] must have exactly the keys"),
    (lambda d: d["obstacles"][0].pop("kind"), "obstacles[0] must have exactly the keys"),
    (set_key("height", -4.5), "height"),
    (set_key("width", "3.5"), "width"),
    (set_key("width", True), "width"),
    (set_key("safety_width", 0.0), "safety_width"),
    (set_key("name", 3), "name"),
    (set_key("start", [1.75, 4.7]), "start"),
    (set_key("start", [1.75]), "start"),
    (set_key("start", [1.75, None]), "start[1]"),
    (set_key("finish", [[0.0, 0.4]]), "finish"),
    (set_key("finish", [[0.0, 0.4], [0.0, 0.4]]), "finish"),
    (set_key("finish", [[0.0, 0.4], [3.6, 0.4]]), "finish[1]"),
    (set_key("extra", 1), "unknown key(s) ['extra']"),
    (set_key("obstacles", "walls"), "obstacles"),
    (set_key("obstacles", [["wall"]]), "obstacles[0]"),
    (lambda d: d.pop("obstacles"), "lacks the key(s) ['obstacles']"),
    (lambda d: d.pop("start"), "lacks the key(s) ['start']"),
]


@pytest.mark.parametrize(("change", "message"), BAD_DESCRIPTIONS)
def test_bad_description_raises_like_python(change: Any, message: str, tmp_path: Path) -> None:
    d = mutated(change)
    with pytest.raises((TypeError, ValueError)):
        fields.field_from_dict(d)
    text = json.dumps(d)
    with pytest.raises(ValueError) as error:
        _core.parse_field_spec(text)
    assert message in str(error.value)
    path = tmp_path / "bad.json"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ValueError) as error:
        _core.load_field_spec(path)
    assert message in str(error.value) and str(path) in str(error.value)


@pytest.mark.parametrize(
    "text",
    [
        "",
        "{",
        "not json",
        "[]",
        "null",
        '{"name": "x"} trailing',
        json.dumps(mutated(set_key("width", float("inf")))),  # Infinity: not JSON proper
        json.dumps(mutated(set_key("width", float("nan")))),
    ],
)
def test_malformed_json_raises_value_error(text: str) -> None:
    with pytest.raises(ValueError):
        _core.parse_field_spec(text)


def test_accepts_what_python_accepts() -> None:
    d = mutated(set_key("obstacles", []))
    d.update(width=4, height=5, start=[2, 5], safety_width=1)  # integers; start on the edge
    field = fields.field_from_dict(d)
    spec = _core.parse_field_spec(json.dumps(d))
    assert_same_description(spec, field)
    assert not _core.rasterise_field(spec, 0.05).any()


def test_file_errors(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="missing.json"):
        _core.load_field_spec(tmp_path / "missing.json")
    with pytest.raises(ValueError, match="directory"):
        _core.load_field_spec(tmp_path)


@pytest.mark.parametrize("resolution", [0.0, -0.01, math.nan, math.inf, 10.0])
def test_bad_resolution_raises_value_error(resolution: float) -> None:
    spec = _core.load_field_spec(DATA_FILE)
    with pytest.raises(ValueError, match="resolution"):
        _core.rasterise_field(spec, resolution)
    with pytest.raises(ValueError, match="resolution"):
        _core.rasterise_field_classes(spec, resolution)
    with pytest.raises(ValueError, match="resolution"):
        _core.field_problem(spec, resolution)


def test_wrong_argument_types_raise_type_error() -> None:
    spec = _core.load_field_spec(DATA_FILE)
    with pytest.raises(TypeError):
        _core.parse_field_spec(3)  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        _core.load_field_spec(None)  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        _core.rasterise_field(None, 0.01)  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        _core.field_problem(spec, "fine")  # type: ignore[arg-type]


# --------------------------------------------------------------------------------------------
# the benchmark binary shipped in the package


def test_bench_plans_on_the_default_field() -> None:
    bench = Path(hpso_cpp.__file__).with_name("bin") / "hpso_bench"
    if not bench.is_file():
        pytest.skip("hpso_bench is not installed next to the package")
    result = subprocess.run(
        [str(bench), "plan", "--runs", "2", "--iterations", "20", "--json"],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    report = json.loads(result.stdout)
    problem = problem_from_field(fields.default_field())
    assert report["field"] == "fira-adult-default"
    assert (report["height"], report["width"]) == problem.map.shape
    assert report["safety_width"] == problem.safety_width


# --------------------------------------------------------------------------------------------
# One schema, one verdict: hpso_cpp.fields and the core accept exactly the same descriptions.

#: Values that are not coordinates, or are at the edge of being one.
SCHEMA_PROBES: tuple[Any, ...] = (
    False,
    True,
    "1.5",
    "",
    None,
    [],
    {},
    [1.0],
    [1.0, 2.0],
    0,
    1,
    -1.0,
    1.5,
    2**70,
    1e-320,
    "wall",
    "hole",
)


def leaf_paths(value: Any, path: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every key path into a parsed JSON value, the containers' own paths included."""
    found = [path] if path else []
    if isinstance(value, dict):
        for key, item in value.items():
            found += leaf_paths(item, path + (key,))
    elif isinstance(value, list):
        for index, item in enumerate(value):
            found += leaf_paths(item, path + (index,))
    return found


def replaced(d: dict[str, Any], path: tuple[Any, ...], value: Any) -> dict[str, Any]:
    copy = json.loads(json.dumps(d))
    target = copy
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    return copy


def verdicts(text: str) -> tuple[Field | None, _core.FieldSpec | None]:
    """What Python's field_from_dict (on the parsed text) and the core's parser make of it."""
    try:
        parsed = json.loads(text)
        python: Field | None = fields.field_from_dict(parsed)
    except (TypeError, ValueError):
        python = None
    try:
        core: _core.FieldSpec | None = _core.parse_field_spec(text)
    except ValueError:
        core = None
    return python, core


def assert_one_verdict(text: str) -> None:
    python, core = verdicts(text)
    assert (python is None) == (core is None), (text[:300], python, core)
    if python is not None and core is not None:
        assert_same_description(core, python)
    # field_from_json takes the core's verdict
    if core is None:
        with pytest.raises(ValueError, match="field JSON: "):
            fields.field_from_json(text)
    else:
        assert fields.field_from_json(text) == python


@pytest.mark.parametrize(
    ("path", "value"),
    [
        (("obstacles", 0, "polygon", 0, 0), False),
        (("obstacles", 0, "polygon", 0, 0), True),
        (("obstacles", 0, "polygon", 0, 0), "1.5"),
        (("obstacles", 0, "polygon", 2, 1), "1.5"),
        (("obstacles", 3, "polygon", 1, 1), False),
        (("obstacles", 0, "polygon", 0), ["1.5", "2.5"]),
        (("obstacles", 0, "polygon", 0), [True, False]),
        (("start", 0), "1.5"),
        (("finish", 1, 0), True),
    ],
)
def test_bool_or_string_coordinates_are_refused_by_both_parsers(
    path: tuple[Any, ...], value: Any
) -> None:
    d = replaced(fields.default_field().to_dict(), path, value)
    with pytest.raises(TypeError, match=r"must be a real number, got (bool|str)"):
        fields.field_from_dict(d)
    with pytest.raises(ValueError, match=r"must be a real number"):
        fields.field_from_json(json.dumps(d))
    with pytest.raises(ValueError):
        _core.parse_field_spec(json.dumps(d))
    assert_one_verdict(json.dumps(d))


def test_polygon_arrays_of_bools_or_strings_are_refused() -> None:
    for polygon in (np.ones((3, 2), bool), np.full((3, 2), "1.5")):
        with pytest.raises(TypeError, match=r"polygon must hold real numbers"):
            FieldObstacle("wall", polygon)
    assert FieldObstacle("wall", np.ones((3, 2), np.int16)).polygon.dtype == np.float64


def test_every_key_of_the_default_field_gets_one_verdict() -> None:
    """Each probe value at each key path of the default field's description."""
    base = fields.default_field().to_dict()
    for path in leaf_paths(base):
        for value in SCHEMA_PROBES:
            assert_one_verdict(json.dumps(replaced(base, path, value)))


def test_generated_descriptions_get_one_verdict() -> None:
    from hypothesis import given
    from hypothesis import strategies as st

    base = fields.default_field().to_dict()
    paths = leaf_paths(base)
    json_values = st.recursive(
        st.none()
        | st.booleans()
        | st.integers(-(2**80), 2**80)
        | st.floats(allow_nan=True, allow_infinity=True)
        | st.text(max_size=4)
        | st.sampled_from(["wall", "gate", "hole", "1.5", "nan"]),
        lambda children: (
            st.lists(children, max_size=4)
            | st.dictionaries(st.sampled_from(["kind", "polygon", "x"]), children, max_size=3)
        ),
        max_leaves=8,
    )
    edits = st.lists(st.tuples(st.sampled_from(paths), json_values), min_size=1, max_size=3)

    @given(edits=edits, drop=st.sampled_from([None, "name", "start", "obstacles", "extra"]))
    def check(edits: list[tuple[tuple[Any, ...], Any]], drop: str | None) -> None:
        d = base
        for path, value in edits:
            try:
                d = replaced(d, path, value)
            except (KeyError, IndexError, TypeError):
                continue  # an earlier edit replaced a container on this path
        if drop == "extra":
            d = {**d, "extra": 1}
        elif drop is not None:
            d = {k: v for k, v in d.items() if k != drop}
        assert_one_verdict(json.dumps(d))

    check()
