"""Bad input raises ValueError or TypeError naming the argument; the interpreter survives."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest

import hpso_cpp as h

NAN = math.nan
INF = math.inf


@pytest.fixture(scope="module")
def bitmap() -> np.ndarray:
    array = np.zeros((20, 30), dtype=np.uint8)
    array[5:8, 5:8] = 1
    return array


@pytest.fixture(scope="module")
def obstacle_map(bitmap: np.ndarray) -> h.ObstacleMap:
    return h.ObstacleMap(bitmap, edge=h.MapEdge.FREE)


@pytest.fixture(scope="module")
def evaluator(obstacle_map: h.ObstacleMap) -> h.FitnessEvaluator:
    return h.FitnessEvaluator(obstacle_map, 3.0)


def image() -> np.ndarray:
    return np.zeros((10, 12, 3), dtype=np.uint8)


# --------------------------------------------------------------------------------------------
# ObstacleMap


@pytest.mark.parametrize("dtype", [np.float64, np.int32, np.uint16, np.int8])
def test_map_rejects_other_dtypes(dtype: Any) -> None:
    with pytest.raises(TypeError, match=r"bitmap must have dtype uint8"):
        h.ObstacleMap(np.zeros((4, 4), dtype=dtype), edge=h.MapEdge.FREE)


@pytest.mark.parametrize("shape", [(5,), (2, 3, 4), ()])
def test_map_rejects_wrong_dimensions(shape: tuple[int, ...]) -> None:
    with pytest.raises(ValueError, match=r"bitmap must be 2-D, got \d-D"):
        h.ObstacleMap(np.zeros(shape, dtype=np.uint8), edge=h.MapEdge.FREE)


@pytest.mark.parametrize("shape", [(0, 5), (5, 0), (0, 0)])
def test_map_rejects_empty_arrays(shape: tuple[int, int]) -> None:
    with pytest.raises(ValueError, match=r"bitmap must not be empty"):
        h.ObstacleMap(np.zeros(shape, dtype=np.uint8), edge=h.MapEdge.FREE)


@pytest.mark.parametrize("resolution", [0.0, -1.0, NAN, INF, -INF])
def test_map_rejects_bad_resolution(bitmap: np.ndarray, resolution: float) -> None:
    with pytest.raises(ValueError, match=r"resolution must be"):
        h.ObstacleMap(bitmap, resolution, edge=h.MapEdge.FREE)


def test_make_problem_rejects_bad_resolution(bitmap: np.ndarray) -> None:
    with pytest.raises(ValueError, match=r"resolution must be"):
        h.make_problem(bitmap, resolution=0.0, edge="free")


# --------------------------------------------------------------------------------------------
# Problem


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        pytest.param({"start": (40.0, 5.0)}, r"start endpoint .* outside the map", id="start-x"),
        pytest.param({"start": (3.0, 19.5)}, r"start endpoint .* outside the map", id="start-y"),
        pytest.param(
            {"finish": [(0.0, -1.0), (5.0, 0.0)]}, r"finish endpoint .* outside", id="finish"
        ),
        pytest.param({"start": (NAN, 5.0)}, r"start must be finite", id="start-nan"),
        pytest.param(
            {"finish": [(0.0, 0.0), (NAN, 0.0)]}, r"finish(\.a)? must be finite", id="finish-nan"
        ),
        pytest.param({"start": (INF, 0.0)}, r"start must be finite", id="start-inf"),
        pytest.param({"start": (1.0, 2.0, 3.0)}, r"start must be a point \(2,\)", id="start-3"),
        pytest.param(
            {"finish": np.zeros((3, 2))}, r"finish must be a point .* got \(3, 2\)", id="finish-3x2"
        ),
        pytest.param({"start": np.zeros((2, 2, 2))}, r"start must be a point", id="start-3d"),
        pytest.param({"safety_width": -1.0}, r"safety_width must be >= 0", id="safety-neg"),
        pytest.param({"safety_width": NAN}, r"safety_width must be finite", id="safety-nan"),
        pytest.param({"safety_width": INF}, r"safety_width must be finite", id="safety-inf"),
    ],
)
def test_make_problem_rejects_bad_values(
    bitmap: np.ndarray, kwargs: dict[str, Any], pattern: str
) -> None:
    with pytest.raises(ValueError, match=pattern):
        h.make_problem(bitmap, **kwargs, edge="free")


@pytest.mark.parametrize("start", ["ab", ["a", "b"], [None, object()]])
def test_make_problem_rejects_non_numbers(bitmap: np.ndarray, start: Any) -> None:
    with pytest.raises(TypeError, match=r"start must be a point"):
        h.make_problem(bitmap, start=start, edge="free")


def test_problem_validates_on_construction(obstacle_map: h.ObstacleMap) -> None:
    inside = h.Segment([0.0, 0.0], [29.0, 0.0])
    with pytest.raises(ValueError, match=r"finish endpoint \(100\.0+, 0\.0+\) lies outside"):
        h.Problem(obstacle_map, h.Segment([1.0, 19.0]), h.Segment([100.0, 0.0], [0.0, 0.0]), 3.0)
    with pytest.raises(ValueError, match=r"start\.a\.x must be finite, got nan"):
        h.Problem(obstacle_map, h.Segment([NAN, 0.0]), inside, 3.0)
    with pytest.raises(ValueError, match=r"start\.b\.y must be finite"):
        h.Problem(obstacle_map, h.Segment([0.0, 0.0], [0.0, INF]), inside, 3.0)
    with pytest.raises(ValueError, match=r"safety_width must be >= 0, got -2"):
        h.Problem(obstacle_map, h.Segment([0.0, 19.0]), inside, -2.0)
    with pytest.raises(ValueError, match=r"safety_width must be finite"):
        h.Problem(obstacle_map, h.Segment([0.0, 19.0]), inside, NAN)


def test_problem_and_segment_reject_wrong_shapes(obstacle_map: h.ObstacleMap) -> None:
    inside = h.Segment([0.0, 0.0], [29.0, 0.0])
    with pytest.raises(TypeError, match=r"incompatible constructor arguments"):
        h.Problem(obstacle_map, (1.0, 2.0, 3.0), inside, 3.0)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match=r"incompatible constructor arguments"):
        h.Segment([1.0, 2.0, 3.0])


# --------------------------------------------------------------------------------------------
# fitness


@pytest.mark.parametrize("safety_width", [-1.0, NAN, INF])
def test_evaluator_rejects_bad_safety_width(
    obstacle_map: h.ObstacleMap, safety_width: float
) -> None:
    with pytest.raises(ValueError, match=r"safety_width must be"):
        h.FitnessEvaluator(obstacle_map, safety_width)


@pytest.mark.parametrize(
    ("path", "pattern"),
    [
        pytest.param([[1.0, 1.0]], r"path must have at least 2 vertices, got 1", id="N=1"),
        pytest.param(np.zeros((0, 2)), r"path must have at least 2 vertices, got 0", id="N=0"),
        pytest.param([[1.0, 1.0], [NAN, 2.0]], r"path vertex 1 is not finite", id="nan"),
        pytest.param([[1.0, 1.0], [2.0, INF]], r"path vertex 1 is not finite", id="inf"),
        pytest.param([[1.0, 1.0], [100.0, 2.0]], r"path vertex 1 .* outside the map", id="outside"),
        pytest.param([[-0.6, 1.0], [1.0, 2.0]], r"path vertex 0 .* outside the map", id="negative"),
        pytest.param(np.zeros((4, 3)), r"path must have shape \(N, 2\)", id="N-by-3"),
        pytest.param([1.0, 2.0], r"path must have shape \(N, 2\)", id="1-D"),
        pytest.param(np.zeros((2, 2, 2)), r"path must have shape \(N, 2\)", id="3-D"),
    ],
)
def test_evaluate_rejects_bad_paths(evaluator: h.FitnessEvaluator, path: Any, pattern: str) -> None:
    with pytest.raises(ValueError, match=pattern):
        evaluator.evaluate(path)


@pytest.mark.parametrize("path", [["a", "b"], [["a", "b"], ["c", "d"]], [[1.0, {}]]])
def test_evaluate_rejects_non_numbers(evaluator: h.FitnessEvaluator, path: Any) -> None:
    with pytest.raises(TypeError, match=r"path must be an array of numbers"):
        evaluator.evaluate(path)


def test_evaluate_shape_error_shows_the_shape(evaluator: h.FitnessEvaluator) -> None:
    with pytest.raises(ValueError, match=r"\(4, 3\)"):
        evaluator.evaluate(np.zeros((4, 3)))


def test_evaluate_batch_shape_error_shows_the_shape(evaluator: h.FitnessEvaluator) -> None:
    with pytest.raises(ValueError, match=r"\(2, 3, 3\)"):
        evaluator.evaluate_batch(np.zeros((2, 3, 3)))


@pytest.mark.parametrize(
    ("paths", "threads", "pattern"),
    [
        pytest.param(np.zeros((4, 2)), 0, r"paths must have shape \(K, N, 2\)", id="2-D"),
        pytest.param(np.zeros((4, 3, 3)), 0, r"paths must have shape \(K, N, 2\)", id="K-N-3"),
        pytest.param(np.ones((4, 3, 2)), -1, r"threads must be >= 0", id="threads-neg"),
        pytest.param(np.ones((4, 1, 2)), 0, r"paths must have at least 2 vertices", id="N=1"),
        pytest.param(
            np.full((2, 3, 2), NAN), 0, r"paths\[0\]: path vertex 0 is not finite", id="nan"
        ),
        pytest.param(
            np.full((2, 3, 2), 1000.0), 0, r"paths\[0\]: path vertex 0 .* outside", id="outside"
        ),
    ],
)
def test_evaluate_batch_rejects_bad_input(
    evaluator: h.FitnessEvaluator, paths: np.ndarray, threads: int, pattern: str
) -> None:
    with pytest.raises(ValueError, match=pattern):
        evaluator.evaluate_batch(paths, threads)


def test_evaluate_batch_bad_path_in_the_middle_is_named(evaluator: h.FitnessEvaluator) -> None:
    paths = np.ones((5, 3, 2))
    paths[3, 2] = [NAN, 1.0]
    with pytest.raises(ValueError, match=r"paths\[3\]: path vertex 2 is not finite"):
        evaluator.evaluate_batch(paths, 2)


def test_evaluate_batch_rejects_strings(evaluator: h.FitnessEvaluator) -> None:
    with pytest.raises(TypeError, match=r"paths must be an array of numbers"):
        evaluator.evaluate_batch([[["a", "b"], ["c", "d"]]])


def test_fitness_config_validation() -> None:
    with pytest.raises(ValueError, match=r"k_touch must be finite"):
        h.FitnessConfig(k_touch=NAN)
    with pytest.raises(ValueError, match=r"sigma_per_segment must be > 0"):
        h.FitnessConfig(sigma_per_segment=-1.0)


# --------------------------------------------------------------------------------------------
# potential field


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        pytest.param({"tau": -1.0}, r"tau must be > 0, got -1", id="tau-neg"),
        pytest.param({"tau": 0.0}, r"tau must be > 0", id="tau-zero"),
        pytest.param({"k_decay": NAN}, r"k_decay must be finite, got nan", id="k_decay-nan"),
        pytest.param({"k_decay": -0.5}, r"k_decay must be >= 0", id="k_decay-neg"),
        pytest.param({"k_region": 0.0}, r"k_region must be > 0, got 0", id="k_region-zero"),
        pytest.param({"q_robot": -1.0}, r"q_robot must be >= 0", id="q_robot-neg"),
        pytest.param({"q_line": INF}, r"q_line must be finite", id="q_line-inf"),
        pytest.param({"cutoff": -1e-3}, r"cutoff must be >= 0", id="cutoff-neg"),
    ],
)
def test_field_config_rejects_bad_values(kwargs: dict[str, float], pattern: str) -> None:
    with pytest.raises(ValueError, match=pattern):
        h.FieldConfig(**kwargs)


@pytest.mark.parametrize(
    ("name", "value"),
    [("tau", NAN), ("k_decay", NAN), ("k_region", 0.0), ("q_line", -1.0), ("cutoff", INF)],
)
def test_field_config_changed_after_construction_raises_at_use(
    obstacle_map: h.ObstacleMap, name: str, value: float
) -> None:
    config = h.FieldConfig()
    setattr(config, name, value)
    with pytest.raises(ValueError, match=rf"{name} must be"):
        config.validate()
    with pytest.raises(ValueError, match=rf"{name} must be"):
        h.compute_potential_field(obstacle_map, h.Segment([0.0, 0.0], [29.0, 0.0]), config)
    with pytest.raises(ValueError, match=rf"{name} must be"):
        h.repulsion([1.0, 1.0], 0.5, config)


def test_influence_radius_validates_its_config() -> None:
    config = h.FieldConfig()
    config.tau = NAN
    with pytest.raises(ValueError, match=r"tau must be finite"):
        h.influence_radius(0.5, config)


def test_nan_charge_is_rejected() -> None:
    with pytest.raises(ValueError, match=r"charge"):
        h.repulsion([1.0, 0.0], NAN)
    with pytest.raises(ValueError, match=r"charge"):
        h.influence_radius(NAN)


def test_potential_field_rejects_non_finite_finish(obstacle_map: h.ObstacleMap) -> None:
    with pytest.raises(ValueError, match=r"finish(\.a)? must be finite"):
        h.compute_potential_field(obstacle_map, h.Segment([NAN, 0.0], [29.0, 0.0]))


def test_sample_rejects_nan(obstacle_map: h.ObstacleMap) -> None:
    field = h.compute_potential_field(obstacle_map, h.Segment([0.0, 0.0], [29.0, 0.0]))
    with pytest.raises(ValueError, match=r"point"):
        field.sample([NAN, 0.0])


# --------------------------------------------------------------------------------------------
# segmentation


def test_segment_colours_rejects_a_grey_image() -> None:
    with pytest.raises(ValueError, match=r"image must be 3-D, got 2-D"):
        h.segment_colours(np.zeros((10, 12), dtype=np.uint8))


def test_segment_colours_rejects_four_channels() -> None:
    with pytest.raises(ValueError, match=r"image must have shape \(H, W, 3\).*got 4 channels"):
        h.segment_colours(np.zeros((10, 12, 4), dtype=np.uint8))


@pytest.mark.parametrize("dtype", [np.float32, np.float64, np.uint16])
def test_segment_colours_rejects_other_dtypes(dtype: Any) -> None:
    with pytest.raises(TypeError, match=r"image must have dtype uint8"):
        h.segment_colours(np.zeros((10, 12, 3), dtype=dtype))


@pytest.mark.parametrize("shape", [(0, 12, 3), (10, 0, 3)])
def test_segment_colours_rejects_empty_images(shape: tuple[int, int, int]) -> None:
    with pytest.raises(ValueError, match=r"image must not be empty"):
        h.segment_colours(np.zeros(shape, dtype=np.uint8))


@pytest.mark.parametrize(
    "box",
    [
        pytest.param((0, 200, 0, 255, 0, 255), id="h_hi-200"),
        pytest.param((10, 5, 0, 255, 0, 255), id="h_lo>h_hi"),
        pytest.param((0, 179, -1, 255, 0, 255), id="s_lo-neg"),
        pytest.param((0, 179, 0, 255, 0, 256), id="v_hi-256"),
    ],
)
def test_segment_colours_rejects_bad_hsv_ranges(box: tuple[int, ...]) -> None:
    config = h.SegmentationConfig()
    config.classes = [h.ColourClass(h.ObstacleClass.WALL, [h.HsvRange(*box)])]
    with pytest.raises(ValueError, match=r"classes: HSV range of wall must have"):
        h.segment_colours(image(), config)


def test_segment_colours_rejects_the_none_class() -> None:
    config = h.SegmentationConfig()
    config.classes = [h.ColourClass(h.ObstacleClass.NONE, [h.HsvRange()])]
    with pytest.raises(ValueError, match=r"classes: id None is reserved"):
        h.segment_colours(image(), config)


@pytest.mark.parametrize("name", ["open_radius", "close_radius", "min_area"])
def test_segmentation_config_changed_after_construction_raises_at_use(name: str) -> None:
    config = h.SegmentationConfig()
    setattr(config, name, -1)
    with pytest.raises(ValueError, match=rf"{name} must be (>= 0|in)"):
        h.segment_colours(image(), config)
    with pytest.raises(TypeError):
        setattr(config, name, NAN)  # an int field: NaN cannot even be stored


def test_huge_close_radius_is_a_value_error() -> None:
    config = h.SegmentationConfig()
    config.close_radius = 2**30
    with pytest.raises(ValueError, match=r"close_radius"):
        h.segment_colours(image(), config)


# --------------------------------------------------------------------------------------------
# after all of the above


def test_interpreter_still_works(bitmap: np.ndarray) -> None:
    problem = h.make_problem(bitmap, safety_width=2.0, edge="free")
    result = h.path_fitness(problem, [[20.0, 19.0], [20.0, 0.0]])
    assert result.collision_free and result.length == pytest.approx(19.0)
    assert (
        h.ObstacleMap(np.ones((1, 1), dtype=np.uint8), edge=h.MapEdge.FREE).obstacles[0].area == 1
    )
