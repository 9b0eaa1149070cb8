"""ZMP preview control of the linear inverted pendulum (cart-table model).

The centre of mass (CoM) moves at a constant height ``z_c``; its horizontal motion along one
axis is the state ``(c, c', c'')`` of a triple integrator driven by the CoM jerk, and the zero
moment point (ZMP) is the output ``p = c - (z_c / g) c''``. The controller is the
optimal-preview servo of Kajita et al. (2003): an integral of the ZMP tracking error is added
to the state, the discrete algebraic Riccati equation of the augmented system is solved once,
and each tick the jerk is a state feedback plus a weighted sum of the next ``N`` reference
ZMP values. Both horizontal axes share the gains and run independently.

Everything here is plain numpy; the physics simulation is elsewhere.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from hpso_cpp._checks import positive

__all__ = ["GRAVITY", "PreviewGains", "PreviewController", "preview_gains"]

#: Gravitational acceleration used by the pendulum model, m/s^2.
GRAVITY = 9.81

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class PreviewGains:
    """Gains of the preview servo for one CoM height and control period.

    Attributes
    ----------
    dt : float
        Control period, seconds.
    com_height : float
        CoM height ``z_c`` of the pendulum, metres.
    a, b, c : numpy.ndarray
        The cart-table model: ``x' = a x + b u``, ``p = c x``.
    integral_gain : float
        Gain on the accumulated ZMP error (``G_i``).
    state_gain : numpy.ndarray
        Gain on the state ``(c, c', c'')`` (``G_x``), shape ``(3,)``.
    preview_gains : numpy.ndarray
        Weights of the next ``N`` reference ZMP values (``G_d``), shape ``(N,)``.
    """

    dt: float
    com_height: float
    a: FloatArray
    b: FloatArray
    c: FloatArray
    integral_gain: float
    state_gain: FloatArray
    preview_gains: FloatArray

    @property
    def horizon(self) -> int:
        """Number of previewed reference samples ``N``."""
        return int(self.preview_gains.shape[0])


def preview_gains(
    dt: float,
    com_height: float,
    preview_time: float = 1.6,
    error_weight: float = 1.0,
    jerk_weight: float = 1e-6,
) -> PreviewGains:
    """Solve the preview servo for a control period and CoM height.

    Parameters
    ----------
    dt : float
        Control period, seconds (positive).
    com_height : float
        CoM height of the pendulum, metres (positive).
    preview_time : float
        Length of the preview window, seconds; at least one period.
    error_weight : float
        Weight ``Q_e`` of the squared ZMP tracking error.
    jerk_weight : float
        Weight ``R`` of the squared CoM jerk.

    Returns
    -------
    PreviewGains
        The model and the three gains.
    """
    dt = positive(dt, "dt")
    com_height = positive(com_height, "com_height")
    preview_time = positive(preview_time, "preview_time")
    error_weight = positive(error_weight, "error_weight")
    jerk_weight = positive(jerk_weight, "jerk_weight")
    horizon = int(round(preview_time / dt))
    if horizon < 1:
        raise ValueError(f"preview_time {preview_time} is shorter than one period dt={dt}")
    a = np.array([[1.0, dt, dt * dt / 2.0], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    b = np.array([dt**3 / 6.0, dt * dt / 2.0, dt])
    c = np.array([1.0, 0.0, -com_height / GRAVITY])
    # augmented system: state (e_sum, dx) with e = p - p_ref accumulated
    a_aug = np.zeros((4, 4))
    a_aug[0, 0] = 1.0
    a_aug[0, 1:] = c @ a
    a_aug[1:, 1:] = a
    b_aug = np.concatenate(([c @ b], b)).reshape(4, 1)
    i_aug = np.array([1.0, 0.0, 0.0, 0.0]).reshape(4, 1)
    q_aug = error_weight * (i_aug @ i_aug.T)
    p = q_aug.copy()
    for _ in range(10000):
        bp = b_aug.T @ p
        gain = np.linalg.solve(jerk_weight + bp @ b_aug, bp @ a_aug)
        p_next = a_aug.T @ p @ (a_aug - b_aug @ gain) + q_aug
        if np.max(np.abs(p_next - p)) <= 1e-12 * max(1.0, float(np.max(np.abs(p)))):
            p = p_next
            break
        p = p_next
    denom = float((jerk_weight + b_aug.T @ p @ b_aug)[0, 0])
    k = (b_aug.T @ p @ a_aug) / denom
    integral_gain = float(k[0, 0])
    state_gain = k[0, 1:].copy()
    closed = a_aug - b_aug @ k
    weights = np.empty(horizon)
    x_vec = -closed.T @ p @ i_aug
    weights[0] = -integral_gain
    for j in range(1, horizon):
        weights[j] = float((b_aug.T @ x_vec)[0, 0]) / denom
        x_vec = closed.T @ x_vec
    return PreviewGains(dt, com_height, a, b, c, integral_gain, state_gain, weights)


class PreviewController:
    """The preview servo for both horizontal axes, advanced one control period at a time.

    Parameters
    ----------
    gains : PreviewGains
        From :func:`preview_gains`.
    com_xy : array_like
        Initial CoM position ``(x, y)``, metres; it starts at rest.
    """

    def __init__(self, gains: PreviewGains, com_xy: npt.ArrayLike) -> None:
        if not isinstance(gains, PreviewGains):
            raise TypeError(f"gains must be a PreviewGains, got {type(gains).__name__}")
        start = np.asarray(com_xy, dtype=np.float64)
        if start.shape != (2,) or not np.all(np.isfinite(start)):
            raise ValueError(f"com_xy must be two finite numbers, got {com_xy!r}")
        self.gains = gains
        self.state = np.zeros((3, 2))
        self.state[0] = start
        self._error_sum = np.zeros(2)

    @property
    def com(self) -> FloatArray:
        """CoM position ``(x, y)``, metres."""
        return np.array(self.state[0], dtype=np.float64)

    @property
    def com_velocity(self) -> FloatArray:
        """CoM velocity ``(x', y')``, m/s."""
        return np.array(self.state[1], dtype=np.float64)

    @property
    def zmp(self) -> FloatArray:
        """ZMP of the current state, ``(x, y)`` metres."""
        return np.asarray(self.gains.c @ self.state, dtype=np.float64)

    def step(self, zmp_reference: npt.ArrayLike) -> FloatArray:
        """Advance one period tracking the previewed ZMP reference.

        Parameters
        ----------
        zmp_reference : array_like
            Reference ZMP for this tick and the following ones, shape ``(M, 2)`` with
            ``M >= 1``; fewer than ``horizon + 1`` rows are padded with the last.

        Returns
        -------
        numpy.ndarray
            The new CoM position ``(x, y)``.
        """
        ref = np.asarray(zmp_reference, dtype=np.float64)
        if ref.ndim != 2 or ref.shape[1] != 2 or ref.shape[0] < 1:
            raise ValueError(f"zmp_reference must have shape (M, 2), got {ref.shape}")
        g = self.gains
        n = g.horizon
        if ref.shape[0] < n + 1:
            ref = np.vstack((ref, np.repeat(ref[-1:], n + 1 - ref.shape[0], axis=0)))
        self._error_sum += g.c @ self.state - ref[0]
        jerk = (
            -g.integral_gain * self._error_sum
            - g.state_gain @ self.state
            - g.preview_gains @ ref[1 : n + 1]
        )
        self.state = g.a @ self.state + np.outer(g.b, jerk)
        return self.com
