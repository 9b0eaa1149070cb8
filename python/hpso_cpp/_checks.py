"""Argument checks shared by the Python modules: numbers in, clear TypeError / ValueError out."""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

__all__ = ["non_negative", "polyline", "positive", "real"]


def real(value: object, name: str) -> float:
    """Return ``value`` as a finite float, raising TypeError / ValueError naming ``name``.

    Python and numpy integers and floats are accepted; bool is not (it is almost always a
    mistake where a number is wanted).
    """
    if type(value) is float and math.isfinite(value):  # the common case, fast
        return value
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__}")
    number = float(value)
    if not math.isfinite(number):
        raise ValueError(f"{name} must be finite, got {number!r}")
    return number


def non_negative(value: object, name: str) -> float:
    """Return ``value`` as a finite float >= 0, or raise naming ``name``."""
    number = real(value, name)
    if number < 0.0:
        raise ValueError(f"{name} must be non-negative, got {number!r}")
    return number


def positive(value: object, name: str) -> float:
    """Return ``value`` as a finite float > 0, or raise naming ``name``."""
    number = real(value, name)
    if number <= 0.0:
        raise ValueError(f"{name} must be positive, got {number!r}")
    return number


def polyline(value: npt.ArrayLike, name: str, min_points: int) -> npt.NDArray[np.float64]:
    """Return ``value`` as a new ``(K, 2)`` float64 array of finite numbers with ``K >=
    min_points``: TypeError when it holds no numbers, ValueError for its shape or NaN/inf."""
    try:
        points = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise TypeError(f"{name} must be a (K, 2) array of numbers: {error}") from error
    if points.ndim != 2 or points.shape[1] != 2 or points.shape[0] < min_points:
        raise ValueError(
            f"{name} must have shape (K, 2) with K >= {min_points}, got {points.shape}"
        )
    if not np.isfinite(points).all():
        raise ValueError(f"{name} must be finite")
    return points
