"""Property tests over the bindings and loaders with generated inputs (hypothesis).

Invariants, whatever the input: no crash (a segfault or abort ends the run), no hang (the
process dumps its stacks and exits after HPSO_FUZZ_TIMEOUT_S seconds per test), an error is a
TypeError or ValueError (FileNotFoundError for a missing file) whose message names the
argument at fault, and every path reported collision free scores T = 0 under an independent
numpy count (conftest.exact_touch).

The default ("ci") profile is derandomised with each test's small example count, about 40 s
in all; ``tools/fuzz.sh`` selects the "fuzz" profile for long randomised runs.
"""

from __future__ import annotations

import faulthandler
import math
import os
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import hpso_cpp as h
from conftest import exact_touch
from hpso_cpp import _core, loaders

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from hypothesis.extra import numpy as hnp  # noqa: E402

FUZZING = os.environ.get("HPSO_HYPOTHESIS_PROFILE", "ci") != "ci"


def examples(count: int) -> int:
    """``count`` examples in CI, the profile's count when fuzzing."""
    return settings.default.max_examples if FUZZING else count


@pytest.fixture(autouse=True)
def hang_guard() -> Iterator[None]:
    """Ends the process with every thread's stack if one test runs past the timeout."""
    faulthandler.dump_traceback_later(float(os.environ.get("HPSO_FUZZ_TIMEOUT_S", "300")), True)
    yield
    faulthandler.cancel_dump_traceback_later()


def refused_naming(call: Callable[[], Any], *names: str) -> Any:
    """``call()``'s value, or None when it raised a TypeError or ValueError whose message
    names one of ``names``; any other exception fails the test."""
    try:
        return call()
    except (TypeError, ValueError) as error:
        message = str(error)
        assert any(name in message for name in names), (names, message)
        return None


# --------------------------------------------------------------------------------------------
# strategies

DTYPES = [np.uint8, np.bool_, np.int8, np.int32, np.int64, np.uint16, np.float32, np.float64]

#: Floats that stress a check: zero, denormals, huge, infinite, NaN, negative.
EDGE_FLOATS = st.sampled_from(
    [
        0.0,
        -0.0,
        5e-324,
        1e-310,
        1e-300,
        0.5,
        1.0,
        2.0,
        40.0,
        1e8,
        4.4e9,
        1e300,
        1.7e308,
        math.inf,
        -math.inf,
        math.nan,
        -1.0,
        -1e-300,
    ]
)
NUMBERS = EDGE_FLOATS | st.floats(-1e6, 1e6) | st.integers(-(2**40), 2**40)


@st.composite
def arrays_with_layouts(draw: st.DrawFn, dims: tuple[int, int] = (0, 3), side: int = 6) -> Any:
    """An array of any listed dtype and up to ``dims[1]`` dimensions, possibly transposed,
    strided or reversed (so neither C- nor F-contiguous)."""
    dtype = draw(st.sampled_from(DTYPES))
    shape = draw(hnp.array_shapes(min_dims=dims[0], max_dims=dims[1], min_side=0, max_side=side))
    array = draw(hnp.arrays(dtype, shape))
    layout = draw(st.sampled_from(["c", "transposed", "strided", "reversed", "fortran"]))
    if layout == "transposed":
        array = array.T
    elif layout == "strided" and array.ndim:
        array = np.repeat(array, 2, axis=0)[::2]
    elif layout == "reversed" and array.ndim:
        array = array[::-1]
    elif layout == "fortran":
        array = np.asfortranarray(array)
    return array


@st.composite
def small_maps(draw: st.DrawFn) -> np.ndarray:
    height, width = draw(st.integers(3, 24)), draw(st.integers(3, 24))
    density = draw(st.sampled_from([0.0, 0.05, 0.2, 0.5]))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    return (rng.random((height, width)) < density).astype(np.uint8)


def huge_view(shape: tuple[int, ...], dtype: type = np.uint8) -> np.ndarray:
    """A one-byte view claiming ``shape``: nothing of that size is allocated."""
    return np.lib.stride_tricks.as_strided(np.zeros(1, dtype), shape, (0,) * len(shape))


HUGE_SHAPES = st.sampled_from(
    [(1, 2**32 + 10), (2**32 + 10, 1), (2**31 + 3, 1), (2**16, 2**16), (2**13, 2**13 + 1)]
)


def free_under_a_recount(bitmap: np.ndarray, path: Any, safety_width: float) -> None:
    hypothesis.event("a path called collision free, recounted")
    points = np.asarray(path, dtype=np.float64)
    assert exact_touch(bitmap, points, safety_width) == 0.0, (points.tolist(), safety_width)


# --------------------------------------------------------------------------------------------
# maps and problems


@settings(max_examples=examples(150))
@given(bitmap=arrays_with_layouts())
def test_obstacle_map_takes_or_names_any_array(bitmap: np.ndarray) -> None:
    obstacle_map = refused_naming(lambda: h.ObstacleMap(bitmap), "bitmap")
    if obstacle_map is not None:
        assert obstacle_map.shape == bitmap.shape
        assert np.array_equal(np.asarray(obstacle_map.bitmap) != 0, bitmap != 0)


@settings(max_examples=examples(20))
@given(shape=HUGE_SHAPES, dtype=st.sampled_from([np.uint8, np.bool_]))
def test_huge_maps_are_refused_before_any_copy(shape: tuple[int, int], dtype: type) -> None:
    assert refused_naming(lambda: h.ObstacleMap(huge_view(shape, dtype)), "bitmap") is None
    image = huge_view((*shape, 3))
    assert refused_naming(lambda: h.segment_colours(image), "image") is None


@settings(max_examples=examples(150))
@given(
    bitmap=small_maps(),
    start=st.tuples(NUMBERS, NUMBERS) | st.none(),
    finish=st.tuples(st.tuples(NUMBERS, NUMBERS), st.tuples(NUMBERS, NUMBERS)) | st.none(),
    safety_width=NUMBERS,
)
def test_make_problem_takes_or_names_coordinates_and_widths(
    bitmap: np.ndarray, start: Any, finish: Any, safety_width: Any
) -> None:
    problem = refused_naming(
        lambda: h.make_problem(bitmap, start=start, finish=finish, safety_width=safety_width),
        "start",
        "finish",
        "safety_width",
    )
    if problem is not None:
        assert problem.safety_width == float(safety_width)


# --------------------------------------------------------------------------------------------
# fitness


@st.composite
def paths_on(draw: st.DrawFn, bitmap: np.ndarray) -> np.ndarray:
    height, width = bitmap.shape
    count = draw(st.integers(2, 8))
    step = draw(st.sampled_from([1.0, 0.5, 0.25, 0.0]))
    points = []
    for _ in range(count):
        x = draw(st.floats(0.0, width - 1.0))
        y = draw(st.floats(0.0, height - 1.0))
        if step:
            x, y = round(x / step) * step, round(y / step) * step
        points.append((min(x, width - 1.0), min(y, height - 1.0)))
    return np.array(points)


@settings(max_examples=examples(200))
@given(data=st.data(), bitmap=small_maps(), width=EDGE_FLOATS | st.floats(0.0, 12.0))
def test_a_path_called_collision_free_recounts_free(
    data: st.DataObject, bitmap: np.ndarray, width: float
) -> None:
    path = data.draw(paths_on(bitmap))
    problem = refused_naming(
        lambda: h.make_problem(bitmap, start=tuple(path[0]), safety_width=width), "safety_width"
    )
    if problem is None:
        return
    result = h.path_fitness(problem, path)
    if result.collision_free:
        free_under_a_recount(bitmap, path, width)
    batch = h.batch_fitness(problem, path[None])
    assert bool(np.asarray(batch["collision_free"])[0]) == result.collision_free


@settings(max_examples=examples(150))
@given(path=arrays_with_layouts(dims=(0, 3), side=5) | st.lists(st.lists(NUMBERS, max_size=3)))
def test_path_fitness_takes_or_names_any_path(path: Any) -> None:
    problem = h.make_problem(np.zeros((10, 12), np.uint8), safety_width=2.0)
    refused_naming(lambda: h.path_fitness(problem, path), "path")
    refused_naming(lambda: h.batch_fitness(problem, path), "paths", "path")


# --------------------------------------------------------------------------------------------
# configs and planning

INT_FIELDS = ["particles", "vertices", "iterations", "max_restarts", "stall_iterations"]
INTS = st.sampled_from([-(2**63), -(2**31), -1, 0, 1, 2, 3, 2**20 + 1, 2**31 - 1, 2**31, 10**30])


@settings(max_examples=examples(150))
@given(
    field=st.sampled_from(INT_FIELDS + ["velocity_limit", "time_budget_ms", "fixed_w_field"]),
    value=INTS | NUMBERS | st.booleans() | st.text(max_size=3) | st.none(),
)
def test_planner_config_takes_or_names_any_field_value(field: str, value: Any) -> None:
    def build() -> h.PlannerConfig:
        config = h.PlannerConfig(**{field: value})
        config.validate()
        return config

    refused_naming(build, field, "M x N", "history rows", "snapshot")


@settings(max_examples=examples(40))
@given(
    bitmap=small_maps(),
    particles=st.integers(1, 12),
    vertices=st.integers(2, 7),
    iterations=st.integers(0, 15),
    method=st.sampled_from(["h-pso", "pso-pfn", "pso-native", "h-gsa", "ga-native", "fpso"]),
    width=st.sampled_from([0.0, 5e-324, 0.5, 1.0, 2.5, 4.0]),
    seed=st.integers(0, 2**64 - 1),
)
def test_plans_called_collision_free_recount_free(
    bitmap: np.ndarray,
    particles: int,
    vertices: int,
    iterations: int,
    method: str,
    width: float,
    seed: int,
) -> None:
    height, w = bitmap.shape
    bitmap[height - 1, w // 2] = 0
    problem = h.make_problem(bitmap, start=(w // 2, height - 1), safety_width=width)
    config = h.PlannerConfig(
        particles=particles, vertices=vertices, iterations=iterations, time_budget_ms=2000
    )
    result = refused_naming(lambda: h.plan(problem, config, method, seed=seed), "method")
    if result is None:
        return
    if result.collision_free:
        free_under_a_recount(bitmap, result.path, width)


@settings(max_examples=examples(40))
@given(bitmap=small_maps(), width=st.sampled_from([0.0, 5e-324, 0.7, 1.0, 3.0]))
def test_shortest_paths_and_refinements_called_free_recount_free(
    bitmap: np.ndarray, width: float
) -> None:
    height, w = bitmap.shape
    bitmap[height - 1, 0] = 0
    problem = h.make_problem(bitmap, start=(0.0, height - 1.0), safety_width=width)
    optimum = _core.map_shortest_path(problem)
    if not optimum.feasible:
        return
    free_under_a_recount(bitmap, optimum.points, width)
    refined, _ = h.refine_path(h.PlanningContext(problem), optimum.points)
    if h.path_fitness(problem, refined).collision_free:
        free_under_a_recount(bitmap, refined, width)


@settings(max_examples=examples(80))
@given(
    name=st.sampled_from(["sample_spacing", "max_rounds", "bisection_steps", "max_vertices"]),
    value=INTS | NUMBERS,
)
def test_refine_config_takes_or_names_any_value(name: str, value: Any) -> None:
    problem = h.make_problem(np.zeros((20, 16), np.uint8), start=(8.0, 19.0), safety_width=2.0)
    context = h.PlanningContext(problem)
    path = np.array([[8.0, 19.0], [3.0, 10.0], [8.0, 0.0]])

    def refine() -> Any:
        config = h.RefineConfig(**{name: value})
        return h.refine_path(context, path, config)

    refused_naming(refine, name, "refinement's samples")


@settings(max_examples=examples(100))
@given(
    name=st.sampled_from(["k_region", "q_robot", "q_line"]),
    value=NUMBERS,
    finish_x=NUMBERS,
)
def test_field_configs_give_finite_fields_or_name_the_value(
    name: str, value: Any, finish_x: Any
) -> None:
    obstacle_map = h.ObstacleMap(np.eye(12, dtype=np.uint8))

    def field() -> Any:
        finish = h.Segment((0.0, 0.0), (finish_x, 0.0))
        return h.compute_potential_field(obstacle_map, finish, h.FieldConfig(**{name: value}))

    result = refused_naming(field, name, "finish", "q_robot", "k_region")
    if result is not None:
        assert np.isfinite(np.asarray(result.net)).all()


@settings(max_examples=examples(100))
@given(image=arrays_with_layouts(dims=(0, 4), side=5))
def test_segment_colours_takes_or_names_any_image(image: np.ndarray) -> None:
    result = refused_naming(lambda: h.segment_colours(image), "image")
    if result is not None:
        assert np.asarray(result.mask).shape == image.shape[:2]


# --------------------------------------------------------------------------------------------
# loaders: ROS YAML and PGM, plain images

YAML_VALUES = (
    NUMBERS
    | st.booleans()
    | st.none()
    | st.text(max_size=6)
    | st.lists(NUMBERS, max_size=4)
    | st.sampled_from(["map.pgm", "missing.pgm", "trinary", "scale", "raw", "1e-320"])
)
ROS_KEYS = ["image", "resolution", "origin", "occupied_thresh", "free_thresh", "negate", "mode"]


def _pgm(width: int, height: int, maxval: int, payload: bytes) -> bytes:
    return f"P5\n{width} {height}\n{maxval}\n".encode() + payload


@settings(max_examples=examples(120))
@given(
    edits=st.dictionaries(st.sampled_from(ROS_KEYS), YAML_VALUES, max_size=3),
    dropped=st.sets(st.sampled_from(ROS_KEYS), max_size=2),
    header=st.tuples(
        st.sampled_from([0, 1, 7, 100000, 2**31]),
        st.sampled_from([0, 1, 5, 100000]),
        st.sampled_from([0, 1, 255, 65535, 70000]),
    ),
    payload=st.binary(max_size=64),
)
def test_load_ros_map_takes_or_names_any_yaml_and_pgm(
    tmp_path_factory: pytest.TempPathFactory,
    edits: dict[str, Any],
    dropped: set[str],
    header: tuple[int, int, int],
    payload: bytes,
) -> None:
    import yaml

    folder = tmp_path_factory.mktemp("ros")
    (folder / "map.pgm").write_bytes(_pgm(*header, payload))
    meta: dict[str, Any] = {
        "image": "map.pgm",
        "resolution": 0.05,
        "origin": [0.0, 0.0, 0.0],
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
        "negate": 0,
    }
    meta.update(edits)
    for key in dropped:
        meta.pop(key, None)
    (folder / "map.yaml").write_text(yaml.safe_dump(meta))
    try:
        loaded = loaders.load_ros_map(folder / "map.yaml")
    except FileNotFoundError as error:
        assert "map image" in str(error)
        return
    except (TypeError, ValueError) as error:
        assert "ROS map YAML" in str(error) or "map image" in str(error), str(error)
        return
    width, height, _ = header
    assert loaded.bitmap.shape == (height, width)


@settings(max_examples=examples(80))
@given(
    kind=st.sampled_from(["png", "pgm", "bmp", "jpg", "junk"]),
    cut=st.integers(0, 400),
    flips=st.lists(st.tuples(st.integers(0, 399), st.integers(0, 255)), max_size=4),
)
def test_load_image_takes_or_names_damaged_files(
    tmp_path_factory: pytest.TempPathFactory, kind: str, cut: int, flips: list[tuple[int, int]]
) -> None:
    import cv2

    folder = tmp_path_factory.mktemp("image")
    picture = np.zeros((20, 30), np.uint8)
    picture[5:9, 3:20] = 255
    file = folder / f"map.{'png' if kind == 'junk' else kind}"
    if kind == "junk":
        data = bytearray(b"not an image at all" * 10)
    else:
        cv2.imwrite(str(file), picture)
        data = bytearray(file.read_bytes())
    for at, byte in flips:
        if at < len(data):
            data[at] = byte
    file.write_bytes(bytes(data[: max(cut, 1)] if cut < len(data) else data))
    loaded = refused_naming(lambda: loaders.load_image(file), "image file")
    if loaded is not None:
        assert loaded.bitmap.ndim == 2


def test_the_fuzz_profile_is_selected_by_the_environment() -> None:
    expected = os.environ.get("HPSO_HYPOTHESIS_PROFILE", "ci")
    assert settings.default.derandomize == (expected == "ci")


def test_a_missing_file_is_named(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="image file"):
        loaders.load_image(tmp_path / "none.png")
