"""Tests of hpso_cpp.loaders: numpy arrays, plain images and ROS map_server maps."""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import numpy.typing as npt
import pytest
import yaml

from hpso_cpp import loaders
from hpso_cpp.loaders import LoadedMap

ROS_MAPS = Path("/work/shared/data/ros_maps")
GOOD_ROS_MAPS = [
    "nav2/depot.yaml",
    "nav2/map_circular.yaml",
    "nav2/smoothers_world.yaml",
    "nav2/tb3_sandbox.yaml",
    "turtlebot3/map.yaml",
]


def ros_file(relative: str) -> Path:
    """Return a file of the shared ROS map collection, skipping when it is absent."""
    if not ROS_MAPS.is_dir():
        pytest.skip(f"ROS map collection {ROS_MAPS} is not available")
    path = ROS_MAPS / relative
    if not path.is_file():
        pytest.skip(f"{path} is not available")
    return path


def read_meta(yaml_file: Path) -> dict[str, Any]:
    meta = yaml.safe_load(yaml_file.read_text(encoding="utf-8"))
    assert isinstance(meta, dict)
    return meta


def read_grey(path: Path) -> npt.NDArray[np.uint8]:
    """Read an 8-bit single-channel image as stored, failing the test if that is impossible."""
    image = cv2.imread(str(path), cv2.IMREAD_UNCHANGED)
    assert image is not None and image.dtype == np.uint8 and image.ndim == 2, path
    return np.asarray(image, dtype=np.uint8)


def write_yaml(path: Path, meta: dict[str, Any]) -> Path:
    path.write_text(yaml.safe_dump(meta), encoding="utf-8")
    return path


def expected_trinary(
    raw: npt.NDArray[Any], meta: dict[str, Any]
) -> tuple[npt.NDArray[np.bool_], npt.NDArray[np.bool_]]:
    """Independent map_server classification of an 8-bit grey image: (occupied, unknown)."""
    value = raw.astype(np.float64)
    p = value / 255.0 if meta.get("negate", 0) else (255.0 - value) / 255.0
    occupied = p > float(meta["occupied_thresh"])
    free = p < float(meta["free_thresh"])
    return occupied, ~(occupied | free)


def assert_bitmap(m: LoadedMap) -> None:
    assert m.bitmap.dtype == np.uint8
    assert m.bitmap.ndim == 2
    assert m.bitmap.flags.c_contiguous
    assert set(np.unique(m.bitmap).tolist()) <= {0, 1}


# --------------------------------------------------------------------------------------------
# from_array


@pytest.mark.parametrize(
    "array",
    [
        np.array([[0, 1, 0], [2, 0, -3]], dtype=np.int64),
        np.array([[0, 1, 0], [2, 0, 250]], dtype=np.uint8),
        np.array([[0.0, 0.5, 0.0], [1e-9, 0.0, -np.inf]]),
        np.array([[False, True, False], [True, False, True]]),
        [[0, 1, 0], [1, 0, 1]],
    ],
)
def test_from_array_nonzero_is_obstacle(array: Any) -> None:
    m = loaders.from_array(array, resolution=0.05)
    assert_bitmap(m)
    np.testing.assert_array_equal(m.bitmap, [[0, 1, 0], [1, 0, 1]])
    assert m.resolution == 0.05
    assert m.origin == (0.0, 0.0, 0.0)
    assert m.unknown is None
    assert m.source == "array"
    assert m.shape == (2, 3)
    assert m.obstacle_fraction == pytest.approx(0.5)


def test_from_array_default_resolution() -> None:
    assert loaders.from_array(np.zeros((2, 2))).resolution == 0.01


def test_from_array_copies_and_leaves_input_untouched() -> None:
    src = np.array([[0, 1], [1, 0]], dtype=np.uint8)
    before = src.copy()
    m = loaders.from_array(src)
    assert not np.shares_memory(m.bitmap, src)
    np.testing.assert_array_equal(src, before)
    src[0, 0] = 1
    assert m.bitmap[0, 0] == 0
    m.bitmap[1, 1] = 1
    np.testing.assert_array_equal(src, [[1, 1], [1, 0]])


def test_from_array_non_contiguous_input() -> None:
    base = np.zeros((6, 8), dtype=np.float32)
    base[::2, 1::3] = 1.0
    view = base[::2, ::-1]
    m = loaders.from_array(view)
    assert m.bitmap.flags.c_contiguous
    np.testing.assert_array_equal(m.bitmap, (view != 0).astype(np.uint8))


def test_from_array_rejects_nan() -> None:
    with pytest.raises(ValueError, match="NaN"):
        loaders.from_array(np.array([[0.0, np.nan]]))


@pytest.mark.parametrize("shape", [(4,), (2, 2, 2), ()])
def test_from_array_rejects_wrong_ndim(shape: tuple[int, ...]) -> None:
    with pytest.raises(ValueError, match="array"):
        loaders.from_array(np.zeros(shape))


@pytest.mark.parametrize("shape", [(0, 3), (3, 0)])
def test_from_array_rejects_empty(shape: tuple[int, int]) -> None:
    with pytest.raises(ValueError, match="empty"):
        loaders.from_array(np.zeros(shape))


@pytest.mark.parametrize("array", [np.array([[1 + 2j]]), np.array([["a", "b"]])])
def test_from_array_rejects_non_numeric(array: npt.NDArray[Any]) -> None:
    with pytest.raises(TypeError, match="array"):
        loaders.from_array(array)


@pytest.mark.parametrize("resolution", [0.0, -0.01, float("inf"), float("nan")])
def test_from_array_rejects_bad_resolution(resolution: float) -> None:
    with pytest.raises(ValueError, match="resolution"):
        loaders.from_array(np.zeros((2, 2)), resolution=resolution)


@pytest.mark.parametrize("resolution", ["0.01", None, True])
def test_from_array_rejects_non_numeric_resolution(resolution: Any) -> None:
    with pytest.raises(TypeError, match="resolution"):
        loaders.from_array(np.zeros((2, 2)), resolution=resolution)


# --------------------------------------------------------------------------------------------
# load_image


@pytest.fixture()
def gradient_png(tmp_path: Path) -> tuple[Path, npt.NDArray[np.uint8]]:
    grey = np.tile(np.arange(0, 256, 16, dtype=np.uint8), (3, 1))
    grey[1] = grey[1][::-1]
    path = tmp_path / "gradient.png"
    assert cv2.imwrite(str(path), grey)
    return path, grey


def test_load_image_dark_obstacles(gradient_png: tuple[Path, npt.NDArray[np.uint8]]) -> None:
    path, grey = gradient_png
    m = loaders.load_image(path, resolution=0.02)
    assert_bitmap(m)
    np.testing.assert_array_equal(m.bitmap, (grey < 128).astype(np.uint8))
    assert m.resolution == 0.02
    assert m.source == str(path)
    assert m.unknown is None
    assert m.origin == (0.0, 0.0, 0.0)


def test_load_image_bright_obstacles_are_the_complement(
    gradient_png: tuple[Path, npt.NDArray[np.uint8]],
) -> None:
    path, grey = gradient_png
    dark = loaders.load_image(path, threshold=100)
    bright = loaders.load_image(path, threshold=100, obstacle_dark=False)
    np.testing.assert_array_equal(bright.bitmap, (grey >= 100).astype(np.uint8))
    np.testing.assert_array_equal(dark.bitmap + bright.bitmap, np.ones_like(grey))


def test_load_image_converts_colour_to_grey(tmp_path: Path) -> None:
    bgr = np.zeros((2, 2, 3), dtype=np.uint8)
    bgr[0, 0] = (255, 255, 255)
    bgr[0, 1] = (0, 0, 255)  # pure red is dark in grey (about 76)
    bgr[1, 0] = (200, 200, 200)
    path = tmp_path / "colour.png"
    assert cv2.imwrite(str(path), bgr)
    m = loaders.load_image(path)
    np.testing.assert_array_equal(m.bitmap, [[0, 1], [0, 1]])


def test_load_image_missing_file(tmp_path: Path) -> None:
    missing = tmp_path / "nope.png"
    with pytest.raises(FileNotFoundError, match="nope.png"):
        loaders.load_image(missing)


def test_load_image_undecodable_file(tmp_path: Path) -> None:
    bogus = tmp_path / "bogus.png"
    bogus.write_text("this is not an image", encoding="utf-8")
    with pytest.raises(ValueError, match="bogus.png"):
        loaders.load_image(bogus)


def test_load_image_directory(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="not a regular file"):
        loaders.load_image(tmp_path)


def test_load_image_bad_arguments(gradient_png: tuple[Path, npt.NDArray[np.uint8]]) -> None:
    path, _ = gradient_png
    with pytest.raises(TypeError, match="threshold"):
        loaders.load_image(path, threshold="128")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="threshold"):
        loaders.load_image(path, threshold=float("nan"))
    with pytest.raises(ValueError, match="resolution"):
        loaders.load_image(path, resolution=0.0)


# --------------------------------------------------------------------------------------------
# load_ros_map on the shared map collection


@pytest.mark.parametrize("name", GOOD_ROS_MAPS)
def test_ros_map_matches_independent_classification(name: str) -> None:
    yaml_file = ros_file(name)
    meta = read_meta(yaml_file)
    raw = read_grey(yaml_file.parent / meta["image"])
    occupied, unknown = expected_trinary(raw, meta)

    with_unknown = loaders.load_ros_map(yaml_file)
    without_unknown = loaders.load_ros_map(yaml_file, unknown_is_obstacle=False)
    for m in (with_unknown, without_unknown):
        assert_bitmap(m)
        assert m.bitmap.shape == raw.shape
        assert m.resolution == pytest.approx(float(meta["resolution"]))
        assert m.origin == pytest.approx(tuple(float(v) for v in meta["origin"]))
        assert m.source == str(yaml_file)
        assert m.unknown is not None and m.unknown.dtype == np.bool_
        np.testing.assert_array_equal(m.unknown, unknown)
    np.testing.assert_array_equal(without_unknown.bitmap, occupied.astype(np.uint8))
    np.testing.assert_array_equal(with_unknown.bitmap, (occupied | unknown).astype(np.uint8))
    # black pixels are walls, the brightest grey is free space, in image row order
    assert (without_unknown.bitmap[raw == 0] == 1).all()
    assert (with_unknown.bitmap[raw >= 250] == 0).all()


@pytest.mark.parametrize("name", GOOD_ROS_MAPS)
def test_ros_map_obstacle_fraction_is_plausible(name: str) -> None:
    yaml_file = ros_file(name)
    occupied = loaders.load_ros_map(yaml_file, unknown_is_obstacle=False)
    blocked = loaders.load_ros_map(yaml_file, unknown_is_obstacle=True)
    assert 0.001 < occupied.obstacle_fraction < 0.3
    assert blocked.obstacle_fraction >= occupied.obstacle_fraction
    assert blocked.obstacle_fraction < 1.0


def test_ros_map_unknown_flag_switches() -> None:
    # tb3_sandbox marks most of its area unknown (grey 205, p = 0.196 > free_thresh 0.196)
    m_true = loaders.load_ros_map(ros_file("nav2/tb3_sandbox.yaml"))
    m_false = loaders.load_ros_map(ros_file("nav2/tb3_sandbox.yaml"), unknown_is_obstacle=False)
    assert m_true.unknown is not None
    assert m_true.unknown.mean() > 0.5
    assert m_true.obstacle_fraction > 0.9
    assert m_false.obstacle_fraction < 0.02
    assert not m_false.bitmap[m_true.unknown].any()
    assert m_true.bitmap[m_true.unknown].all()


def test_ros_map_free_thresh_decides_grey() -> None:
    # depot uses free_thresh 0.25: its grey 205 cells (p = 0.196) count as free, not unknown
    yaml_file = ros_file("nav2/depot.yaml")
    raw = read_grey(yaml_file.with_suffix(".pgm"))
    m = loaders.load_ros_map(yaml_file)
    assert m.unknown is not None and not m.unknown.any()
    assert (raw == 205).any()
    assert not m.bitmap[raw == 205].any()


def test_ros_map_negate_inverts(tmp_path: Path) -> None:
    yaml_file = ros_file("nav2/depot.yaml")
    meta = read_meta(yaml_file)
    image_file = (yaml_file.parent / meta["image"]).resolve()
    meta["image"] = str(image_file)  # absolute path, used as is
    meta["negate"] = 1
    negated_yaml = write_yaml(tmp_path / "depot_negated.yaml", meta)
    raw = read_grey(image_file)

    plain = loaders.load_ros_map(yaml_file)
    negated = loaders.load_ros_map(negated_yaml)
    occupied, unknown = expected_trinary(raw, meta)
    np.testing.assert_array_equal(negated.bitmap, (occupied | unknown).astype(np.uint8))
    assert (plain.bitmap[raw == 0] == 1).all() and (negated.bitmap[raw == 0] == 0).all()
    assert (plain.bitmap[raw == 254] == 0).all() and (negated.bitmap[raw == 254] == 1).all()


def test_ros_map_scale_mode_equals_trinary(tmp_path: Path) -> None:
    yaml_file = ros_file("nav2/tb3_sandbox.yaml")
    meta = read_meta(yaml_file)
    meta["image"] = str((yaml_file.parent / meta["image"]).resolve())
    meta["mode"] = "scale"
    scaled = loaders.load_ros_map(write_yaml(tmp_path / "scale.yaml", meta))
    trinary = loaders.load_ros_map(yaml_file)
    np.testing.assert_array_equal(scaled.bitmap, trinary.bitmap)
    assert scaled.unknown is not None and trinary.unknown is not None
    np.testing.assert_array_equal(scaled.unknown, trinary.unknown)


def test_ros_map_broken_empty_room_names_missing_image() -> None:
    yaml_file = ros_file("nav2/empty_room.yaml")
    meta = read_meta(yaml_file)
    assert meta["image"] == "empty.pgm"
    assert not (yaml_file.parent / "empty.pgm").exists()
    with pytest.raises(FileNotFoundError) as info:
        loaders.load_ros_map(yaml_file)
    message = str(info.value)
    assert str(yaml_file.parent / "empty.pgm") in message
    assert str(yaml_file) in message


def test_ros_map_empty_room_with_corrected_image(tmp_path: Path) -> None:
    # the picture exists under the name empty_room.pgm: the outline of a 100 x 100 px room
    yaml_file = ros_file("nav2/empty_room.yaml")
    meta = read_meta(yaml_file)
    shutil.copy(yaml_file.parent / "empty_room.pgm", tmp_path / "empty_room.pgm")
    meta["image"] = "empty_room.pgm"  # relative to the new yaml's folder
    m = loaders.load_ros_map(write_yaml(tmp_path / "empty_room.yaml", meta))
    assert m.bitmap.shape == (200, 200)
    assert m.resolution == pytest.approx(0.1)
    assert m.origin == pytest.approx((-10.0, -10.0, 0.0))
    expected = np.zeros((200, 200), dtype=np.uint8)
    expected[50:150, 50:150] = 1
    expected[51:149, 51:149] = 0
    np.testing.assert_array_equal(m.bitmap, expected)
    assert m.unknown is not None and not m.unknown.any()


# --------------------------------------------------------------------------------------------
# load_ros_map on synthetic maps


def synthetic_meta(image_name: str, **extra: Any) -> dict[str, Any]:
    meta: dict[str, Any] = {
        "image": image_name,
        "resolution": 0.05,
        "origin": [1.0, -2.0, 0.5],
        "occupied_thresh": 0.65,
        "free_thresh": 0.196,
    }
    meta.update(extra)
    return meta


def test_ros_raw_mode(tmp_path: Path) -> None:
    values = np.array([[0, 50, 64, 65, 100, 101, 255]], dtype=np.uint8)
    assert cv2.imwrite(str(tmp_path / "raw.pgm"), values)
    # negate is ignored in raw mode, as in map_server
    yaml_file = write_yaml(tmp_path / "raw.yaml", synthetic_meta("raw.pgm", mode="raw", negate=1))
    m = loaders.load_ros_map(yaml_file)
    free_only = loaders.load_ros_map(yaml_file, unknown_is_obstacle=False)
    assert m.unknown is not None
    np.testing.assert_array_equal(m.unknown, [[0, 0, 0, 0, 0, 1, 1]])
    np.testing.assert_array_equal(free_only.bitmap, [[0, 0, 0, 1, 1, 0, 0]])
    np.testing.assert_array_equal(m.bitmap, [[0, 0, 0, 1, 1, 1, 1]])
    assert m.origin == (1.0, -2.0, 0.5)


def test_ros_trinary_thresholds_are_strict(tmp_path: Path) -> None:
    # grey values just either side of occupied_thresh (v = 89.25) and free_thresh (v = 191.25)
    values = np.array([[0, 89, 90, 191, 192, 255]], dtype=np.uint8)
    assert cv2.imwrite(str(tmp_path / "t.pgm"), values)
    yaml_file = write_yaml(tmp_path / "t.yaml", synthetic_meta("t.pgm", free_thresh=0.25))
    m = loaders.load_ros_map(yaml_file, unknown_is_obstacle=False)
    occupied, unknown = expected_trinary(values, synthetic_meta("t.pgm", free_thresh=0.25))
    np.testing.assert_array_equal(m.bitmap, occupied.astype(np.uint8))
    assert m.unknown is not None
    np.testing.assert_array_equal(m.unknown, unknown)
    np.testing.assert_array_equal(m.bitmap, [[1, 1, 0, 0, 0, 0]])
    np.testing.assert_array_equal(m.unknown, [[0, 0, 1, 1, 0, 0]])


def test_ros_colour_png_averages_channels_and_ignores_alpha(tmp_path: Path) -> None:
    bgra = np.zeros((1, 3, 4), dtype=np.uint8)
    bgra[0, 0] = (0, 0, 30, 0)  # mean 10 -> p 0.96 -> occupied, although transparent
    bgra[0, 1] = (255, 255, 240, 255)  # mean 250 -> free
    bgra[0, 2] = (255, 0, 150, 128)  # mean 135 -> p 0.47 -> unknown
    assert cv2.imwrite(str(tmp_path / "c.png"), bgra)
    m = loaders.load_ros_map(write_yaml(tmp_path / "c.yaml", synthetic_meta("c.png")))
    assert m.unknown is not None
    np.testing.assert_array_equal(m.bitmap, [[1, 0, 1]])
    np.testing.assert_array_equal(m.unknown, [[False, False, True]])


def test_ros_16_bit_png(tmp_path: Path) -> None:
    values = np.array([[0, 65535, 30000]], dtype=np.uint16)
    assert cv2.imwrite(str(tmp_path / "w.png"), values)
    m = loaders.load_ros_map(write_yaml(tmp_path / "w.yaml", synthetic_meta("w.png")))
    assert m.unknown is not None
    np.testing.assert_array_equal(m.bitmap, [[1, 0, 1]])
    np.testing.assert_array_equal(m.unknown, [[False, False, True]])


def test_ros_image_relative_to_yaml_folder(tmp_path: Path) -> None:
    (tmp_path / "maps" / "img").mkdir(parents=True)
    assert cv2.imwrite(str(tmp_path / "maps" / "img" / "a.pgm"), np.full((2, 3), 254, np.uint8))
    yaml_file = write_yaml(tmp_path / "maps" / "a.yaml", synthetic_meta("img/a.pgm"))
    m = loaders.load_ros_map(yaml_file)
    assert m.bitmap.shape == (2, 3) and not m.bitmap.any()


@pytest.mark.parametrize("key", ["image", "resolution", "origin", "occupied_thresh", "free_thresh"])
def test_ros_missing_key(tmp_path: Path, key: str) -> None:
    assert cv2.imwrite(str(tmp_path / "a.pgm"), np.zeros((2, 2), np.uint8))
    meta = synthetic_meta("a.pgm")
    del meta[key]
    yaml_file = write_yaml(tmp_path / "a.yaml", meta)
    with pytest.raises(ValueError, match=key) as info:
        loaders.load_ros_map(yaml_file)
    assert str(yaml_file) in str(info.value)


@pytest.mark.parametrize(
    ("key", "value"),
    [
        ("mode", "fancy"),
        ("negate", 2),
        ("origin", [0.0, 0.0]),
        ("origin", "zero"),
        ("resolution", -1.0),
        ("resolution", "fine"),
        ("occupied_thresh", None),
        ("image", ""),
    ],
)
def test_ros_bad_values(tmp_path: Path, key: str, value: Any) -> None:
    assert cv2.imwrite(str(tmp_path / "a.pgm"), np.zeros((2, 2), np.uint8))
    yaml_file = write_yaml(tmp_path / "a.yaml", synthetic_meta("a.pgm", **{key: value}))
    with pytest.raises(ValueError, match=key):
        loaders.load_ros_map(yaml_file)


def test_ros_missing_yaml(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match="absent.yaml"):
        loaders.load_ros_map(tmp_path / "absent.yaml")


@pytest.mark.parametrize("text", ["image: [unclosed", "- just\n- a list\n"])
def test_ros_unparsable_yaml(tmp_path: Path, text: str) -> None:
    yaml_file = tmp_path / "bad.yaml"
    yaml_file.write_text(text, encoding="utf-8")
    with pytest.raises(ValueError, match="bad.yaml"):
        loaders.load_ros_map(yaml_file)


def test_ros_undecodable_image(tmp_path: Path) -> None:
    (tmp_path / "a.pgm").write_text("garbage", encoding="utf-8")
    yaml_file = write_yaml(tmp_path / "a.yaml", synthetic_meta("a.pgm"))
    with pytest.raises(ValueError, match="a.pgm"):
        loaders.load_ros_map(yaml_file)
