"""Quaternions (x, y, z, w) as numpy arrays, vectorised over leading axes: the products, powers
and twists with which :mod:`hpso_cpp.walking.humanoid` blends the walk cycle's joint poses."""

from __future__ import annotations

import numpy as np
import numpy.typing as npt


def _qmul(a: npt.NDArray[np.float64], b: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack(
        [
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz,
        ],
        axis=-1,
    )


def _qpow(q: npt.NDArray[np.float64], power: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """``q ** power`` (rotation angle scaled by ``power``), the shorter way round."""
    q = np.where(q[..., 3:4] < 0.0, -q, q)
    vec = q[..., :3]
    norm = np.linalg.norm(vec, axis=-1)
    angle = 2.0 * np.arctan2(norm, q[..., 3])
    scaled = angle * power
    safe = np.where(norm > 1e-12, norm, 1.0)
    axis = vec / safe[..., None]
    out = np.empty_like(q)
    out[..., :3] = axis * np.sin(scaled / 2.0)[..., None]
    out[..., 3] = np.cos(scaled / 2.0)
    return out


def _twist_about_z(q: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    """The part of a rotation about the link's z axis (the clip's lateral axis): the swing
    in the walking plane, without the sideways components."""
    twist = np.zeros_like(q)
    twist[..., 2] = q[..., 2]
    twist[..., 3] = q[..., 3]
    return _normalised(twist)


def _qyaw(yaw: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    zeros = np.zeros_like(yaw)
    return np.stack([zeros, zeros, np.sin(yaw / 2.0), np.cos(yaw / 2.0)], axis=-1)


def _normalised(q: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    result: npt.NDArray[np.float64] = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return result
