"""A planned path in the map's world frame, written for other tools and read back: CSV (x, y,
yaw per vertex) and a message shaped like ROS ``nav_msgs/Path`` (JSON or YAML), whose poses
carry the path's heading as a quaternion about z.

:func:`read_path` reads what :func:`write_path` writes, the JSON records of ``hpso plan`` and
``hpso validate`` (``path_m`` in metres, ``path`` in pixels), and plain vertex lists
``[[x, y], ...]`` or CSV rows ``x,y``, whose unit the caller names. A file that says its unit
(a ``x_m`` or ``x_px`` CSV header, a nav_msgs/Path, a record's key) is read in that unit only,
so metres are never taken for pixels.
"""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from hpso_cpp import _checks
from hpso_cpp.frames import MapFrame

__all__ = [
    "PATH_FORMATS",
    "PathFile",
    "nav_path",
    "path_csv",
    "path_format",
    "read_path",
    "write_path",
]

#: The formats of :func:`write_path`, chosen by the file's suffix.
PATH_FORMATS = {".csv": "csv", ".json": "nav_path JSON", ".yaml": "nav_path YAML"}


def _poses(frame: MapFrame, path_m: npt.ArrayLike) -> tuple[npt.NDArray[np.float64], Any]:
    points = np.asarray(path_m, dtype=np.float64).reshape(-1, 2)
    return points, frame.heading(points)


def path_csv(frame: MapFrame, path_m: npt.ArrayLike) -> str:
    """The vertices as CSV with a header line: ``x_m,y_m,yaw_rad`` in ``frame`` (the yaw is
    the direction of the segment leaving a vertex; the last vertex keeps the one reaching it)."""
    points, yaw = _poses(frame, path_m)
    out = io.StringIO()
    out.write("x_m,y_m,yaw_rad\n")
    for (x, y), angle in zip(points, yaw):
        out.write(f"{x:.6f},{y:.6f},{angle:.6f}\n")
    return out.getvalue()


def nav_path(frame: MapFrame, path_m: npt.ArrayLike, stamp_s: float = 0.0) -> dict[str, Any]:
    """A dict with the fields of ROS ``nav_msgs/Path``: ``header`` (``frame_id`` the map's,
    ``stamp`` from ``stamp_s``) and one ``geometry_msgs/PoseStamped`` per vertex, z = 0, the
    orientation a rotation about z by the path's heading there."""
    if not math.isfinite(stamp_s) or stamp_s < 0.0:
        raise ValueError(f"stamp_s must be a finite time >= 0, got {stamp_s!r}")
    points, yaw = _poses(frame, path_m)
    seconds = int(stamp_s)
    header = {
        "frame_id": frame.frame_id,
        "stamp": {"sec": seconds, "nanosec": int(round((stamp_s - seconds) * 1e9))},
    }
    poses = [
        {
            "header": header,
            "pose": {
                "position": {"x": float(x), "y": float(y), "z": 0.0},
                "orientation": {
                    "x": 0.0,
                    "y": 0.0,
                    "z": math.sin(angle / 2.0),
                    "w": math.cos(angle / 2.0),
                },
            },
        }
        for (x, y), angle in zip(points, yaw)
    ]
    return {"header": header, "poses": poses}


def path_format(file: str | Path) -> str:
    """The format :func:`write_path` picks for ``file`` (``.yml`` counts as ``.yaml``);
    ValueError naming the suffixes it knows otherwise."""
    suffix = Path(file).suffix.lower()
    suffix = ".yaml" if suffix == ".yml" else suffix
    if suffix not in PATH_FORMATS:
        known = ", ".join(sorted(PATH_FORMATS))
        raise ValueError(f"path file {str(file)!r}: unknown format; the suffix must be {known}")
    return PATH_FORMATS[suffix]


def write_path(file: str | Path, frame: MapFrame, path_m: npt.ArrayLike) -> str:
    """Writes the path to ``file`` in the format of its suffix (:data:`PATH_FORMATS`),
    creating its folder; returns the format's name."""
    kind = path_format(file)
    if kind == "csv":
        text = path_csv(frame, path_m)
    elif kind == "nav_path JSON":
        text = json.dumps(nav_path(frame, path_m), indent=2) + "\n"
    else:
        import yaml

        text = yaml.safe_dump(nav_path(frame, path_m), sort_keys=False)
    target = Path(file)
    target.parent.mkdir(parents=True, exist_ok=True)
    target.write_text(text)
    return kind


#: Units of a path file: metres in the map's world frame, or pixels (column, row from the top).
PATH_UNITS = ("m", "px")


@dataclass(frozen=True)
class PathFile:
    """A path read by :func:`read_path`.

    Attributes
    ----------
    points : numpy.ndarray
        The vertices ``(K, 2)`` in ``units``.
    units : str
        ``"m"`` (the map's world frame) or ``"px"``.
    layout : str
        What the file held: ``"csv"``, ``"nav_path"``, ``"record"`` (a plan's or a
        validation's JSON) or ``"list"``.
    frame : dict or None
        The ``frame`` entry of a record (:meth:`MapFrame.to_dict`), the ``frame_id`` of a
        nav_msgs/Path as ``{"frame_id": ...}``, else None.
    """

    points: np.ndarray
    units: str
    layout: str
    frame: dict[str, Any] | None


def _vertices(values: Any, where: str) -> np.ndarray:
    try:
        points = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{where}: expected a list of [x, y] vertices of numbers") from None
    if points.ndim != 2 or points.shape[1] != 2 or points.shape[0] == 0:
        raise ValueError(f"{where}: expected a list of [x, y] vertices, got shape {points.shape}")
    if not np.isfinite(points).all():
        raise ValueError(f"{where}: the vertices must be finite numbers")
    return points


def _unit_clash(where: str, holds: str, units: str) -> ValueError:
    other = "without --pixels" if units == "px" else "with --pixels"
    return ValueError(
        f"{where} holds {holds}, not {'pixels' if units == 'px' else 'metres'}; read it {other}"
    )


def _csv_path(text: str, where: str, units: str) -> PathFile:
    rows = [row for row in csv.reader(text.splitlines()) if row and row[0].strip()]
    if not rows:
        raise ValueError(f"{where}: no vertices")
    header = [cell.strip().lower() for cell in rows[0]]
    try:
        [float(cell) for cell in rows[0][:2]]
    except ValueError:
        rows = rows[1:]
        named = {"x_m": "m", "x_px": "px"}.get(header[0])
        if named is not None and named != units:
            holds = "metres (header x_m)" if named == "m" else "pixels (header x_px)"
            raise _unit_clash(where, holds, units) from None
    if any(len(row) < 2 for row in rows):
        raise ValueError(f"{where}: every row needs x and y")
    try:
        values = [[float(v) for v in row[:2]] for row in rows]
    except ValueError as error:
        raise ValueError(f"{where}: {error}") from None
    return PathFile(_vertices(values, where), units, "csv", None)


def _nav_path_points(message: dict[str, Any], where: str) -> np.ndarray:
    try:
        values = [
            [pose["pose"]["position"]["x"], pose["pose"]["position"]["y"]]
            for pose in message["poses"]
        ]
    except (KeyError, TypeError):
        raise ValueError(
            f"{where}: a nav_msgs/Path needs poses[i].pose.position.x and .y"
        ) from None
    return _vertices(values, where)


def _structured_path(data: Any, where: str, units: str) -> PathFile:
    if isinstance(data, list):
        return PathFile(_vertices(data, where), units, "list", None)
    if not isinstance(data, dict):
        raise ValueError(
            f"{where}: expected a list of [x, y] vertices, a nav_msgs/Path or a plan's JSON record"
        )
    if "poses" in data:
        if units != "m":
            raise _unit_clash(where, "a nav_msgs/Path (metres)", units)
        header = data.get("header")
        frame_id = header.get("frame_id") if isinstance(header, dict) else None
        frame = {"frame_id": frame_id} if isinstance(frame_id, str) else None
        return PathFile(_nav_path_points(data, where), "m", "nav_path", frame)
    key = "path_m" if units == "m" else "path"
    if key not in data:
        other = "path" if units == "m" else "path_m"
        if other in data:
            holds = "'path' (pixels) and no 'path_m'" if units == "m" else "'path_m' (metres)"
            raise _unit_clash(where, holds, units)
        raise ValueError(
            f"{where}: a JSON object needs 'path_m' (metres) or 'path' (pixels), "
            "or 'poses' (a nav_msgs/Path)"
        )
    frame = data.get("frame") if isinstance(data.get("frame"), dict) else None
    return PathFile(_vertices(data[key], f"{where}: {key!r}"), units, "record", frame)


def read_path(file: str | PathLike[str], *, units: str = "m") -> PathFile:
    """Reads a path file in ``units`` (``"m"``: metres in the map's world frame, the default;
    ``"px"``: pixels).

    By the suffix: ``.json`` and ``.yaml``/``.yml`` a list ``[[x, y], ...]``, a
    nav_msgs/Path (:func:`nav_path`, metres) or a record of ``hpso plan --json`` or ``hpso
    validate --json`` (``path_m`` metres, ``path`` pixels, and its ``frame``); any other
    suffix (``.csv``) rows ``x,y[,...]`` with an optional header (``x_m`` says metres, ``x_px``
    pixels).

    Raises
    ------
    FileNotFoundError
        When there is no such file.
    ValueError
        For no list of finite vertices, or a file whose stated unit is not ``units``.
    """
    if units not in PATH_UNITS:
        raise ValueError(f"units must be one of {PATH_UNITS}, got {units!r}")
    path = _checks.existing_file(file, "path file")
    suffix = path.suffix.lower()
    text = path.read_text()
    where = str(path)
    if suffix == ".json":
        try:
            data = json.loads(text)
        except ValueError as error:
            raise ValueError(f"{where}: not JSON: {error}") from None
        return _structured_path(data, where, units)
    if suffix in (".yaml", ".yml"):
        import yaml

        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError as error:
            raise ValueError(f"{where}: not YAML: {error}") from None
        return _structured_path(data, where, units)
    return _csv_path(text, where, units)
