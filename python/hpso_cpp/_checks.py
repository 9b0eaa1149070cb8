"""Argument checks shared by the Python modules: values in, clear TypeError / ValueError out.

Every public function of the package checks its arguments with these before any work starts,
so that a bad value is reported under the caller's own name for it (``name``).
"""

from __future__ import annotations

import math
import operator
from os import PathLike
from pathlib import Path
from typing import SupportsIndex

import numpy as np
import numpy.typing as npt

__all__ = [
    "SEED_LIMIT",
    "count",
    "draw_seed",
    "existing_file",
    "non_negative",
    "polyline",
    "positive",
    "real",
    "required_seed",
    "resolution",
    "seed",
]

#: Seeds are unsigned 64-bit integers: every seed lies in [0, SEED_LIMIT).
SEED_LIMIT = 2**64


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


def resolution(value: object, name: str = "resolution") -> float:
    """Return a resolution (metres per pixel) as a positive finite float, or raise."""
    return positive(value, name)


def count(value: object, name: str, low: int = 0) -> int:
    """Return ``value`` as an int >= ``low`` (Python or numpy integer, not bool), or raise
    TypeError for another type and ValueError below ``low``."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name} must be an int, got {type(value).__name__}")
    if value < low:
        raise ValueError(f"{name} must be >= {low}, got {value}")
    return int(value)


def seed(value: object, name: str = "seed", *, limit: int = SEED_LIMIT) -> int | None:
    """Return a seed in [0, ``limit``) as an int, None for None; TypeError for a non-integer
    (bool included), ValueError outside the range. Anything with ``__index__`` is an
    integer."""
    if value is None:
        return None
    return _seed(value, name, limit, "an integer or None")


def required_seed(value: object, name: str = "seed", *, limit: int = SEED_LIMIT) -> int:
    """:func:`seed` where None is refused (TypeError)."""
    return _seed(value, name, limit, "an integer")


def _seed(value: object, name: str, limit: int, kind: str) -> int:
    if isinstance(value, bool) or not isinstance(value, SupportsIndex):
        raise TypeError(f"{name} must be {kind}, got {type(value).__name__}")
    number = operator.index(value)
    if not 0 <= number < limit:
        bound = f"2**{limit.bit_length() - 1}" if limit & (limit - 1) == 0 else str(limit)
        sign = f" ({name} must be non-negative)" if number < 0 else ""
        raise ValueError(f"{name} must be in [0, {bound}), got {number}{sign}")
    return number


def draw_seed(value: object, name: str = "seed", *, limit: int = SEED_LIMIT) -> int:
    """:func:`seed`, drawing one from the operating system's entropy when ``value`` is None
    (below 2**31, short enough to print and type again)."""
    checked = seed(value, name, limit=limit)
    if checked is None:
        return int(np.random.default_rng().integers(min(limit, 2**31)))
    return checked


def existing_file(path: str | PathLike[str], what: str) -> Path:
    """``path`` as a Path after checking that it names a regular file: FileNotFoundError
    naming ``what`` when nothing is there, ValueError for a directory or the like."""
    checked = Path(path)
    if not checked.exists():
        raise FileNotFoundError(f"{what} not found: {str(checked)!r}")
    if not checked.is_file():
        raise ValueError(f"{what} is not a regular file: {str(checked)!r}")
    return checked


def float_array(value: npt.ArrayLike, name: str) -> npt.NDArray[np.float64]:
    """``value`` as a float64 array (no copy when it is one already); TypeError naming
    ``name`` when numpy cannot read it as numbers (a ragged list, strings)."""
    try:
        return np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError) as error:
        raise TypeError(f"{name} must be an array of numbers: {error}") from error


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
