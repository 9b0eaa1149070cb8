"""A planned path in the map's world frame, written for other tools: CSV (x, y, yaw per
vertex) and a message shaped like ROS ``nav_msgs/Path`` (JSON or YAML), whose poses carry the
path's heading as a quaternion about z."""

from __future__ import annotations

import io
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt

from hpso_cpp.frames import MapFrame

__all__ = ["PATH_FORMATS", "nav_path", "path_csv", "path_format", "write_path"]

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
