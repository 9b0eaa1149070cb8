"""Straight lines of the local map: a side boundary or the finish line fitted through floor
points (principal components, a Hough transform when the points hold more than one line), and
lines and rays cut at the edge of a box."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import numpy.typing as npt


def fit_line(
    points: npt.NDArray[np.float64], min_points: int, min_length: float, max_width: float
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]] | None:
    """A straight line through floor points: (unit normal, centroid), or None when there are
    fewer than ``min_points`` on it, they extend less than ``min_length`` along it or their
    standard deviation across it exceeds ``max_width`` (metres). When the points do not form
    one line (another white mark in view), the longest straight run found by a Hough
    transform on a 2 cm raster of them is fitted instead."""
    fit = _pca_line(points, min_points, min_length, max_width)
    if fit is not None or len(points) < max(min_points, 3):
        return fit
    import cv2

    cell = 0.02
    low = points.min(axis=0)
    px = np.floor((points - low) / cell).astype(np.int64)
    size = px.max(axis=0) + 1
    if size[0] * size[1] > 4_000_000:
        return None
    image = np.zeros((int(size[1]), int(size[0])), dtype=np.uint8)
    image[px[:, 1], px[:, 0]] = 255
    length = max(2.0, min_length / cell)
    found = cv2.HoughLinesP(
        image, 1.0, math.pi / 360.0, threshold=int(length / 2), minLineLength=length, maxLineGap=5
    )
    if found is None:
        return None
    segments = found.reshape(-1, 4).astype(np.float64)
    if len(segments) == 0:
        return None
    longest = segments[
        int(np.argmax(np.hypot(segments[:, 2] - segments[:, 0], segments[:, 3] - segments[:, 1])))
    ]
    a = low + (longest[:2] + 0.5) * cell
    b = low + (longest[2:] + 0.5) * cell
    along = (b - a) / max(float(np.hypot(*(b - a))), 1e-12)
    normal = np.array([-along[1], along[0]])
    inliers = points[np.abs((points - a) @ normal) <= max_width]
    return _pca_line(inliers, min_points, min_length, max_width)


def _pca_line(
    points: npt.NDArray[np.float64], min_points: int, min_length: float, max_width: float
) -> tuple[npt.NDArray[np.float64], npt.NDArray[np.float64]] | None:
    if len(points) < max(min_points, 3):
        return None
    centre = points.mean(axis=0)
    values, vectors = np.linalg.eigh(np.cov((points - centre).T))
    along = vectors[:, 1]
    extent = float(np.ptp((points - centre) @ along))
    if extent < min_length or math.sqrt(max(float(values[0]), 0.0)) > max_width:
        return None
    return vectors[:, 0].copy(), centre


def clip_line(
    point: npt.NDArray[np.float64], direction: npt.NDArray[np.float64], low: Any, high: Any
) -> npt.NDArray[np.float64] | None:
    """The part of the line ``point + t direction`` inside the box ``low .. high``."""
    t0, t1 = -np.inf, np.inf
    for axis in range(2):
        if abs(direction[axis]) < 1e-12:
            if not low[axis] <= point[axis] <= high[axis]:
                return None
            continue
        a = (low[axis] - point[axis]) / direction[axis]
        b = (high[axis] - point[axis]) / direction[axis]
        t0, t1 = max(t0, min(a, b)), min(t1, max(a, b))
    if not t1 > t0:
        return None
    return np.array([point + t0 * direction, point + t1 * direction])


def ray_exit(direction: npt.NDArray[np.float64], low: Any, high: Any) -> float:
    """Distance from the origin along ``direction`` (unit) to the box's edge."""
    best = np.inf
    for axis in range(2):
        if direction[axis] > 1e-12:
            best = min(best, high[axis] / direction[axis])
        elif direction[axis] < -1e-12:
            best = min(best, low[axis] / direction[axis])
    return float(best)
