"""Occupancy bitmaps from numpy arrays, plain images and ROS ``map_server`` maps.

Every loader returns a :class:`LoadedMap` whose ``bitmap`` follows the convention shared with
the C++ core: a C-contiguous ``uint8`` array of shape ``(H, W)`` with 0 for free cells and 1
for obstacles. Row 0 is the top row of the source image; pixel ``(col c, row r)`` is centred
at ``(x=c, y=r)`` in pixel units, x to the right and y down.

The loaders always return freshly allocated arrays; arrays passed in by the caller are never
modified or aliased.
"""

from __future__ import annotations

import contextlib
import math
import os
import struct
import tempfile
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, NamedTuple, Union

import cv2
import numpy as np
import numpy.typing as npt
import yaml

from hpso_cpp import _checks

__all__ = [
    "COLOUR_PALETTES",
    "MIN_ROS_RESOLUTION",
    "LoadedMap",
    "from_array",
    "load_colour_image",
    "load_image",
    "load_path",
    "load_ros_map",
]

PathLike = Union[str, "os.PathLike[str]"]

_ROS_MODES = ("trinary", "scale", "raw")

#: The finest resolution load_ros_map accepts, metres per pixel: finer ones (down to
#: denormals such as 1e-320) turn every distance in metres into infinity.
MIN_ROS_RESOLUTION = 1e-9


@dataclass(frozen=True, eq=False)
class LoadedMap:
    """An occupancy bitmap together with its scale and provenance.

    Attributes
    ----------
    bitmap : numpy.ndarray
        ``uint8`` array of shape ``(H, W)``, C-contiguous; 0 = free, 1 = obstacle.
    resolution : float
        Size of one pixel in metres (m/px).
    origin : tuple of float
        ROS origin ``(x, y, yaw)`` of the lower-left corner of the lower-left pixel in the
        world frame; ``(0, 0, 0)`` for maps that do not come from a ROS YAML file. ``bitmap``
        keeps image row order (row 0 is the top of the image); :class:`hpso_cpp.frames.MapFrame`
        converts between its pixels and the world frame.
    unknown : numpy.ndarray or None
        ``bool`` array of shape ``(H, W)`` marking cells the source declared unknown (ROS maps
        only); ``None`` for sources without an unknown state.
    source : str
        Path of the file the map was read from, or ``"array"``.
    classes : numpy.ndarray or None
        ``uint8`` array of shape ``(H, W)``: the obstacle kind the colour segmentation gave
        each pixel (0 none, then :data:`~hpso_cpp.fields.CLASS_IDS`: 1 wall, 2 gate, 3 hole),
        kinds left out of ``bitmap`` included (:func:`load_colour_image` only); ``None``
        for other sources.

    Notes
    -----
    Equality is identity (``eq=False``) because element-wise array comparison has no single
    truth value; compare ``bitmap`` with :func:`numpy.array_equal` instead.
    """

    bitmap: npt.NDArray[np.uint8]
    resolution: float
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)
    unknown: npt.NDArray[np.bool_] | None = None
    source: str = "array"
    classes: npt.NDArray[np.uint8] | None = None

    @property
    def shape(self) -> tuple[int, int]:
        """Bitmap shape ``(H, W)`` in pixels."""
        return (int(self.bitmap.shape[0]), int(self.bitmap.shape[1]))

    @property
    def obstacle_fraction(self) -> float:
        """Fraction of cells that are obstacles, in ``[0, 1]``."""
        return float(np.count_nonzero(self.bitmap)) / float(self.bitmap.size)


# --------------------------------------------------------------------------------------------
# argument checks


def _check_resolution(resolution: object, name: str = "resolution") -> float:
    """Return ``resolution`` as a positive finite float or raise."""
    return _checks.resolution(resolution, name)


def _check_threshold(threshold: object) -> float:
    """Return an image threshold as a finite float or raise."""
    if isinstance(threshold, bool) or not isinstance(threshold, (int, float, np.number)):
        raise TypeError(f"threshold must be a real number, got {type(threshold).__name__}")
    value = float(threshold)
    if not math.isfinite(value):
        raise ValueError(f"threshold must be finite, got {value!r}")
    return value


def _to_bitmap(obstacle: npt.NDArray[np.bool_]) -> npt.NDArray[np.uint8]:
    """Turn a boolean obstacle mask into a new C-contiguous 0/1 ``uint8`` array."""
    return np.ascontiguousarray(obstacle, dtype=np.uint8)


# --------------------------------------------------------------------------------------------
# numpy arrays


def from_array(array: npt.ArrayLike, resolution: float = 0.01) -> LoadedMap:
    """Build a map from a 2-D array in which every nonzero entry is an obstacle.

    Parameters
    ----------
    array : array_like
        Two-dimensional array of booleans, integers or floats, shape ``(H, W)``; row 0 is
        the top row. Any nonzero value marks an obstacle. The input is copied.
    resolution : float, default 0.01
        Metres per pixel; positive and finite.

    Returns
    -------
    LoadedMap
        With ``origin=(0, 0, 0)``, ``unknown=None`` and ``source="array"``.

    Raises
    ------
    TypeError
        If ``array`` has a non-numeric dtype (complex, string, object) or ``resolution`` is
        not a real number.
    ValueError
        If ``array`` is not 2-D, is empty or contains NaN, or ``resolution`` is not positive
        and finite.
    """
    res = _check_resolution(resolution)
    try:
        arr = np.asarray(array)
    except (ValueError, TypeError) as exc:
        raise ValueError(f"array could not be converted to a numpy array: {exc}") from exc
    if arr.dtype == np.bool_:
        pass
    elif np.issubdtype(arr.dtype, np.integer):
        pass
    elif np.issubdtype(arr.dtype, np.floating):
        if np.isnan(arr).any():
            raise ValueError("array contains NaN; obstacle maps must be NaN-free")
    else:
        raise TypeError(f"array must hold booleans, integers or floats, got dtype {arr.dtype}")
    if arr.ndim != 2:
        raise ValueError(f"array must be 2-D (H x W), got {arr.ndim} dimension(s)")
    if arr.size == 0:
        raise ValueError(f"array must not be empty, got shape {arr.shape}")
    return LoadedMap(bitmap=_to_bitmap(arr != 0), resolution=res)


# --------------------------------------------------------------------------------------------
# decoding image files


def _pnm_size(head: bytes) -> tuple[int, int] | None:
    """(height, width) from a PBM/PGM/PPM header (P1-P6), comments allowed."""
    tokens: list[bytes] = []
    for line in head[2:].split(b"\n"):
        tokens += line.split(b"#", 1)[0].split()
        if len(tokens) >= 2:
            break
    if len(tokens) < 2 or not (tokens[0].isdigit() and tokens[1].isdigit()):
        return None
    return int(tokens[1]), int(tokens[0])


def _jpeg_size(head: bytes) -> tuple[int, int] | None:
    """(height, width) from the first start-of-frame marker within ``head``."""
    at = 2
    while at + 9 <= len(head) and head[at] == 0xFF:
        marker = head[at + 1]
        if 0xC0 <= marker <= 0xCF and marker not in (0xC4, 0xC8, 0xCC):
            height, width = struct.unpack(">HH", head[at + 5 : at + 9])
            return height, width
        at += 2 + struct.unpack(">H", head[at + 2 : at + 4])[0]
    return None


def image_header_size(file: Path) -> tuple[int, int] | None:
    """The (height, width) an image file's header declares, read without decoding it: PNG,
    PBM/PGM/PPM, BMP and JPEG; None for another format or a header that cannot be read."""
    with open(file, "rb") as stream:
        head = stream.read(1 << 16)
    if head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR":
        width, height = struct.unpack(">II", head[16:24])
        return height, width
    if len(head) >= 2 and head[:1] == b"P" and head[1:2] in b"123456":
        return _pnm_size(head)
    if head[:2] == b"BM" and len(head) >= 26:
        width, height = struct.unpack("<ii", head[18:26])
        return abs(height), abs(width)
    if head[:2] == b"\xff\xd8":
        return _jpeg_size(head)
    return None


@contextlib.contextmanager
def _quiet_decoder() -> Iterator[list[str]]:
    """OpenCV's log silenced and the process's stderr (where libpng and libtiff print)
    captured while the block runs; the list yields the captured text afterwards."""
    captured: list[str] = []
    level = cv2.utils.logging.getLogLevel()
    cv2.utils.logging.setLogLevel(cv2.utils.logging.LOG_LEVEL_SILENT)
    with tempfile.TemporaryFile() as sink:
        saved = os.dup(2)
        os.dup2(sink.fileno(), 2)
        try:
            yield captured
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            cv2.utils.logging.setLogLevel(level)
            sink.seek(0)
            captured.append(sink.read().decode("utf-8", "replace").strip())


def read_image(file: Path, flags: int, what: str) -> npt.NDArray[Any]:
    """The image file decoded by OpenCV with ``flags``, after checking the size its header
    declares against the map limit (``_core.MAX_MAP_PIXELS``); ValueError starting with
    ``what`` when the size is beyond the limit or the file cannot be decoded, with the
    decoder's own message. Nothing is printed."""
    from hpso_cpp import _core

    size = image_header_size(file)
    if size is not None and size[0] * size[1] > _core.MAX_MAP_PIXELS:
        raise ValueError(
            f"{what} declares {size[0]} x {size[1]} pixels, above the map limit of "
            f"{_core.MAX_MAP_PIXELS} pixels (kMaxMapPixels in hpso/limits.hpp; use a smaller "
            "image, or raise the limit and rebuild)"
        )
    image: npt.NDArray[Any] | None = None
    reason = ""
    with _quiet_decoder() as messages:
        try:
            image = cv2.imread(str(file), flags)
        except cv2.error as error:
            reason = str(error).strip()
    detail = "; ".join(text for text in [*messages, reason] if text)
    if image is None:
        raise ValueError(
            f"{what} could not be decoded by OpenCV" + (f" ({detail})" if detail else "")
        )
    return image


# --------------------------------------------------------------------------------------------
# plain images


def load_image(
    path: PathLike,
    *,
    resolution: float = 0.01,
    threshold: float = 128,
    obstacle_dark: bool = True,
) -> LoadedMap:
    """Read an image file as a binary occupancy map by thresholding its grey level.

    Parameters
    ----------
    path : str or os.PathLike
        Any image format OpenCV can decode; colour images are converted to grey
        (``cv2.IMREAD_GRAYSCALE``, 8 bit).
    resolution : float, default 0.01
        Metres per pixel; positive and finite.
    threshold : float, default 128
        Grey level in ``0 .. 255`` that separates dark from bright.
    obstacle_dark : bool, default True
        If true, pixels with ``value < threshold`` are obstacles; otherwise pixels with
        ``value >= threshold`` are. The two settings are exact complements.

    Returns
    -------
    LoadedMap
        With ``origin=(0, 0, 0)``, ``unknown=None`` and ``source`` set to ``str(path)``.

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    ValueError
        If ``path`` is not a regular file or cannot be decoded as an image, or an argument
        is out of range.
    TypeError
        If ``resolution`` or ``threshold`` is not a real number.
    """
    res = _check_resolution(resolution)
    thr = _check_threshold(threshold)
    file = _checks.existing_file(path, "image file")
    grey = read_image(file, cv2.IMREAD_GRAYSCALE, f"image file {str(file)!r}")
    obstacle = grey < thr if obstacle_dark else grey >= thr
    return LoadedMap(bitmap=_to_bitmap(obstacle), resolution=res, source=str(file))


#: Colour palettes :func:`load_colour_image` segments by: ``fira`` is the FIRA field's
#: (blue walls, red gate, yellow hole on green carpet, the colours of
#: :meth:`~hpso_cpp.fields.Field.render_bgr`), the compiled core's default HSV boxes.
COLOUR_PALETTES = ("fira",)


def load_colour_image(
    path: PathLike,
    *,
    resolution: float = 0.01,
    colours: str = "fira",
    ignore_kinds: Sequence[str] = (),
) -> LoadedMap:
    """Read a top-down colour image as an occupancy map by segmenting its colours.

    The compiled core's HSV segmentation (:func:`hpso_cpp._core.segment_colours`) gives each
    pixel an obstacle kind; every segmented pixel is an obstacle unless its kind is in
    ``ignore_kinds`` (``("gate",)`` for a robot that crawls under the gate). The
    segmentation's morphological clean-up (meant for camera images) is off: every pixel of
    an obstacle colour counts, so a thin wall or a sharp corner is never erased, and the
    render of a field reads back as exactly its raster.

    Parameters
    ----------
    path : str or os.PathLike
        Any image format OpenCV can decode, read as 8-bit BGR.
    resolution : float, default 0.01
        Metres per pixel; positive and finite.
    colours : str, default "fira"
        The palette (:data:`COLOUR_PALETTES`).
    ignore_kinds : sequence of str, default ()
        Obstacle kinds (keys of :data:`~hpso_cpp.fields.CLASS_IDS`) left free in ``bitmap``.

    Returns
    -------
    LoadedMap
        With ``classes`` the kind of every pixel (ignored kinds included), ``origin=(0, 0, 0)``,
        ``unknown=None`` and ``source`` set to ``str(path)``.

    Raises
    ------
    FileNotFoundError
        If ``path`` does not exist.
    ValueError
        If the file cannot be decoded, the palette or a kind is unknown, or ``resolution``
        is not positive and finite.
    """
    from hpso_cpp import _core
    from hpso_cpp.fields import CLASS_IDS

    res = _check_resolution(resolution)
    if colours not in COLOUR_PALETTES:
        raise ValueError(f"colours must be one of {COLOUR_PALETTES}, got {colours!r}")
    if isinstance(ignore_kinds, str):
        raise TypeError("ignore_kinds must be a sequence of kinds such as ('gate',)")
    unknown_kinds = sorted(set(ignore_kinds) - set(CLASS_IDS))
    if unknown_kinds:
        raise ValueError(f"unknown obstacle kind(s) {unknown_kinds}; known: {sorted(CLASS_IDS)}")
    file = _checks.existing_file(path, "image file")
    image = read_image(file, cv2.IMREAD_COLOR, f"image file {str(file)!r}")
    config = _core.SegmentationConfig()
    config.open_radius = 0  # no clean-up: an opening would erase thin walls and sharp tips
    config.close_radius = 0
    segmented = _core.segment_colours(np.ascontiguousarray(image), config)
    classes = np.ascontiguousarray(segmented.class_map, dtype=np.uint8)
    obstacle = np.asarray(segmented.mask) != 0
    for kind in ignore_kinds:
        obstacle &= classes != CLASS_IDS[kind]
    return LoadedMap(bitmap=_to_bitmap(obstacle), resolution=res, source=str(file), classes=classes)


# --------------------------------------------------------------------------------------------
# ROS map_server maps


def _require(meta: dict[str, Any], key: str, yaml_file: Path) -> Any:
    """Return ``meta[key]`` or raise a ValueError naming the key and the YAML file."""
    if key not in meta:
        raise ValueError(f"ROS map YAML {str(yaml_file)!r} lacks the required key {key!r}")
    return meta[key]


def _yaml_number(value: object, key: str, yaml_file: Path) -> float:
    """Return a finite float read from YAML or raise a ValueError naming key and file."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(
            f"ROS map YAML {str(yaml_file)!r}: {key!r} must be a number, got {value!r}"
        )
    number = float(value)
    if not math.isfinite(number):
        raise ValueError(f"ROS map YAML {str(yaml_file)!r}: {key!r} must be finite")
    return number


def _grey_level(image: npt.NDArray[Any], image_file: Path) -> tuple[npt.NDArray[np.float64], float]:
    """Return the grey values (colour channels averaged, alpha ignored) and the full scale."""
    if image.dtype == np.uint8:
        full_scale = 255.0
    elif image.dtype == np.uint16:
        full_scale = 65535.0
    else:
        raise ValueError(
            f"map image {str(image_file)!r} has unsupported pixel type {image.dtype}; "
            "expected 8- or 16-bit"
        )
    values = image.astype(np.float64)
    if values.ndim == 3:
        channels = values.shape[2]
        if channels in (3, 4):
            values = values[:, :, :3].mean(axis=2)
        elif channels in (1, 2):
            values = values[:, :, 0]
        else:
            raise ValueError(f"map image {str(image_file)!r} has {channels} channels")
    elif values.ndim != 2:
        raise ValueError(f"map image {str(image_file)!r} is not a 2-D image")
    return values, full_scale


class _RosMetadata(NamedTuple):
    """The keys of a ROS map YAML file, checked."""

    image_name: str
    resolution: float
    origin: tuple[float, float, float]
    occupied_thresh: float
    free_thresh: float
    negate: bool
    mode: str


def _ros_metadata(yaml_file: Path) -> _RosMetadata:
    """The checked keys of the ROS map YAML ``yaml_file`` (see :func:`load_ros_map`)."""
    try:
        meta = yaml.safe_load(yaml_file.read_text(encoding="utf-8"))
    except yaml.YAMLError as exc:
        raise ValueError(f"ROS map YAML {str(yaml_file)!r} could not be parsed: {exc}") from exc
    if not isinstance(meta, dict):
        raise ValueError(f"ROS map YAML {str(yaml_file)!r} does not hold a mapping of keys")

    image_name = _require(meta, "image", yaml_file)
    if not isinstance(image_name, str) or not image_name:
        raise ValueError(f"ROS map YAML {str(yaml_file)!r}: 'image' must be a non-empty string")
    resolution = _yaml_number(_require(meta, "resolution", yaml_file), "resolution", yaml_file)
    if not resolution >= MIN_ROS_RESOLUTION:
        raise ValueError(
            f"ROS map YAML {str(yaml_file)!r}: 'resolution' must be at least "
            f"{MIN_ROS_RESOLUTION:g} m/px, got {resolution:g}"
        )
    origin_raw = _require(meta, "origin", yaml_file)
    if not isinstance(origin_raw, (list, tuple)) or len(origin_raw) != 3:
        raise ValueError(
            f"ROS map YAML {str(yaml_file)!r}: 'origin' must be a list [x, y, yaw], "
            f"got {origin_raw!r}"
        )
    ox, oy, oyaw = (_yaml_number(v, "origin", yaml_file) for v in origin_raw)
    occupied_thresh = _yaml_number(
        _require(meta, "occupied_thresh", yaml_file), "occupied_thresh", yaml_file
    )
    free_thresh = _yaml_number(_require(meta, "free_thresh", yaml_file), "free_thresh", yaml_file)
    for key, threshold in (("occupied_thresh", occupied_thresh), ("free_thresh", free_thresh)):
        if not 0.0 <= threshold <= 1.0:
            raise ValueError(
                f"ROS map YAML {str(yaml_file)!r}: {key!r} is a probability and must lie in "
                f"[0, 1], got {threshold:g}"
            )
    if not free_thresh < occupied_thresh:
        raise ValueError(
            f"ROS map YAML {str(yaml_file)!r}: 'free_thresh' ({free_thresh:g}) must be below "
            f"'occupied_thresh' ({occupied_thresh:g}); between them a cell is unknown"
        )
    negate_raw = meta.get("negate", 0)
    if negate_raw not in (0, 1):  # also admits False / True
        raise ValueError(
            f"ROS map YAML {str(yaml_file)!r}: 'negate' must be 0 or 1, got {negate_raw!r}"
        )
    negate = bool(negate_raw)
    mode = meta.get("mode", "trinary")
    if not isinstance(mode, str) or mode.lower() not in _ROS_MODES:
        raise ValueError(
            f"ROS map YAML {str(yaml_file)!r}: 'mode' must be one of {_ROS_MODES}, got {mode!r}"
        )
    mode = mode.lower()
    return _RosMetadata(
        image_name, resolution, (ox, oy, oyaw), occupied_thresh, free_thresh, negate, mode
    )


def _ros_image(image_name: str, yaml_file: Path) -> tuple[npt.NDArray[np.float64], float]:
    """The grey levels and full scale of the image ``image_name`` of the ROS map YAML
    ``yaml_file`` (relative to its folder unless absolute)."""
    image_file = Path(image_name)
    if not image_file.is_absolute():
        image_file = yaml_file.parent / image_file
    if not image_file.is_file():
        raise FileNotFoundError(
            f"map image {str(image_file)!r} referred to by ROS map YAML {str(yaml_file)!r} "
            "does not exist"
        )
    image = read_image(
        image_file,
        cv2.IMREAD_UNCHANGED,
        f"map image {str(image_file)!r} referred to by ROS map YAML {str(yaml_file)!r}",
    )
    grey, full_scale = _grey_level(image, image_file)
    return grey, full_scale


def load_ros_map(yaml_path: PathLike, *, unknown_is_obstacle: bool = True) -> LoadedMap:
    """Read a ROS ``map_server`` map (YAML metadata plus PGM/PNG image).

    Parameters
    ----------
    yaml_path : str or os.PathLike
        The map's YAML file. Required keys: ``image`` (relative to the YAML file's folder
        unless absolute), ``resolution``, ``origin`` (``[x, y, yaw]``), ``occupied_thresh``
        and ``free_thresh``. Optional: ``negate`` (0/1 or boolean, default 0) and ``mode``
        (``trinary`` (default), ``scale`` or ``raw``). Other keys are ignored.
    unknown_is_obstacle : bool, default True
        Whether cells classified unknown are marked as obstacles in ``bitmap``.

    Returns
    -------
    LoadedMap
        ``bitmap`` in image row order (row 0 = top of the image), ``unknown`` the boolean
        mask of unknown cells, ``origin`` and ``resolution`` as in the YAML file and
        ``source`` the YAML path.

    Raises
    ------
    FileNotFoundError
        If the YAML file is missing, or the image it refers to is missing; the latter
        message names both the image path and the YAML file.
    ValueError
        If the YAML cannot be parsed, lacks a required key, holds an invalid value, or the
        image cannot be decoded.

    Notes
    -----
    The classification follows ``map_server``. Let ``g`` be a pixel's grey value (for
    colour images the mean of the colour channels; an alpha channel is ignored) and ``F``
    the full scale (255 for 8-bit, 65535 for 16-bit images). The occupancy probability is
    ``p = (F - g) / F`` when ``negate`` is 0 and ``p = g / F`` otherwise.

    ``trinary``
        ``p > occupied_thresh`` is occupied, ``p < free_thresh`` is free, anything else
        unknown.
    ``scale``
        Occupied and free as in ``trinary``. ``map_server`` keeps the values in between as
        graded costs; a binary bitmap cannot, so they are treated as unknown and this mode
        gives the same result as ``trinary`` here.
    ``raw``
        The value ``v = round(255 * g / F)`` is used directly, without ``negate``: ``0 .. 100``
        is an occupancy percentage, occupied when ``v / 100 >= occupied_thresh`` and free
        otherwise; values above 100 (such as 255, the unsigned form of -1) are unknown.
    """
    yaml_file = _checks.existing_file(yaml_path, "ROS map YAML file")
    meta = _ros_metadata(yaml_file)
    grey, full_scale = _ros_image(meta.image_name, yaml_file)
    occupied_thresh, free_thresh = meta.occupied_thresh, meta.free_thresh

    if meta.mode == "raw":
        value = np.rint(grey * (255.0 / full_scale))
        unknown = value > 100.0
        occupied = ~unknown & (value / 100.0 >= occupied_thresh)
    else:  # trinary and scale classify alike on a binary bitmap
        p = grey / full_scale if meta.negate else (full_scale - grey) / full_scale
        occupied = p > occupied_thresh
        free = p < free_thresh
        unknown = ~occupied & ~free

    obstacle = occupied | unknown if unknown_is_obstacle else occupied
    return LoadedMap(
        bitmap=_to_bitmap(obstacle),
        resolution=meta.resolution,
        origin=meta.origin,
        unknown=np.ascontiguousarray(unknown, dtype=np.bool_),
        source=str(yaml_file),
    )


# --------------------------------------------------------------------------------------------
# paths


def load_path(path_file: PathLike) -> npt.NDArray[np.float64]:
    """The vertices ``(K, 2)`` (pixels) of a path file: JSON or YAML ``[[x, y], ...]`` or an
    object with such a ``path`` (what ``hpso plan --json`` writes), or CSV rows ``x,y`` with an
    optional header row (:func:`hpso_cpp.path_export.read_path` in pixels; a file that says
    it holds metres is refused).

    Raises
    ------
    FileNotFoundError
        When there is no such file.
    ValueError
        When it holds no list of ``[x, y]`` vertices, or holds metres.
    """
    from hpso_cpp.path_export import read_path

    return read_path(path_file, units="px").points
