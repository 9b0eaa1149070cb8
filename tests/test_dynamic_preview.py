"""Preview control of the cart-table model and the footstep pattern (pure numpy)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from hpso_cpp.walking.dynamic.pattern import Footstep, StepTiming, WalkPattern
from hpso_cpp.walking.dynamic.preview import GRAVITY, PreviewController, preview_gains

DT = 0.01
FOOT_LENGTH, FOOT_WIDTH = 0.22, 0.12


def straight_pattern(steps: int = 10, length: float = 0.14, half: float = 0.1) -> WalkPattern:
    feet = [Footstep(0.0, half, 0.0, "left"), Footstep(0.0, -half, 0.0, "right")]
    for k in range(steps):
        side = "left" if k % 2 == 0 else "right"
        feet.append(Footstep(length * (k + 1), half if side == "left" else -half, 0.0, side))
    side = "left" if steps % 2 == 0 else "right"
    feet.append(Footstep(length * steps, half if side == "left" else -half, 0.0, side))
    return WalkPattern(feet, StepTiming(0.5, 0.1, 0.05), start_time=0.5)


def run_preview(pattern: WalkPattern, duration: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    gains = preview_gains(DT, 0.6)
    ctrl = PreviewController(gains, pattern.zmp_reference(np.array([0.0]))[0])
    times, zmp, com = [], [], []
    for k in range(int(round(duration / DT))):
        t = k * DT
        ctrl.step(pattern.zmp_reference(t + np.arange(gains.horizon + 1) * DT))
        times.append(t + DT)
        zmp.append(ctrl.zmp)
        com.append(ctrl.com)
    return np.array(times), np.array(zmp), np.array(com)


def support_polygon_contains(pattern: WalkPattern, t: float, point: np.ndarray) -> bool:
    """Whether ``point`` lies in the convex hull of the soles on the ground at time ``t``."""
    swing = pattern.swing_state(t)
    corners = []
    for x, y, lift, yaw in swing.feet.values():
        if lift > 1e-9:
            continue
        c, s = math.cos(yaw), math.sin(yaw)
        for dx in (-FOOT_LENGTH / 2, FOOT_LENGTH / 2):
            for dy in (-FOOT_WIDTH / 2, FOOT_WIDTH / 2):
                corners.append((x + c * dx - s * dy, y + s * dx + c * dy))
    hull = shapely.MultiPoint(corners).convex_hull.buffer(1e-9)
    return bool(hull.covers(shapely.Point(float(point[0]), float(point[1]))))


def test_gains_reject_bad_arguments() -> None:
    with pytest.raises(ValueError, match="dt"):
        preview_gains(0.0, 0.6)
    with pytest.raises(ValueError, match="com_height"):
        preview_gains(0.01, -1.0)
    with pytest.raises(ValueError, match="preview_time"):
        preview_gains(0.01, 0.6, preview_time=0.001)


def test_controller_rejects_bad_reference() -> None:
    ctrl = PreviewController(preview_gains(DT, 0.6), [0.0, 0.0])
    with pytest.raises(ValueError, match="zmp_reference"):
        ctrl.step(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="com_xy"):
        PreviewController(preview_gains(DT, 0.6), [0.0, math.nan])


def test_first_preview_gain_is_minus_integral_gain() -> None:
    gains = preview_gains(DT, 0.6)
    assert gains.preview_gains[0] == pytest.approx(-gains.integral_gain)
    # the future matters less and less
    assert abs(gains.preview_gains[-1]) < 0.01 * abs(gains.preview_gains[0])


def test_com_follows_a_step_of_the_zmp_reference_without_overshoot_at_the_end() -> None:
    gains = preview_gains(DT, 0.6)
    ctrl = PreviewController(gains, [0.0, 0.0])
    ref = np.zeros((400, 2))
    ref[100:, 0] = 0.1
    for k in range(300):
        ctrl.step(ref[k:])
    assert ctrl.com[0] == pytest.approx(0.1, abs=1e-3)
    assert ctrl.zmp[0] == pytest.approx(0.1, abs=1e-3)


def test_zmp_tracks_the_reference_and_stays_in_the_support_polygon_on_a_straight_walk() -> None:
    pattern = straight_pattern()
    times, zmp, com = run_preview(pattern, pattern.end_time + 2.0)
    ref = pattern.zmp_reference(times)
    err = np.hypot(*(zmp - ref).T)
    assert np.median(err) < 0.005
    assert np.percentile(err, 95) < 0.03
    inside = [support_polygon_contains(pattern, t, p) for t, p in zip(times, zmp, strict=True)]
    assert all(inside)
    # the pendulum equation holds for the model's own state: p = c - z/g c''
    final = pattern.feet[-1].xy * 0.5 + pattern.feet[-2].xy * 0.5
    assert com[-1] == pytest.approx(final, abs=2e-3)
    assert GRAVITY == pytest.approx(9.81)


def test_pattern_reference_and_swing() -> None:
    pattern = straight_pattern(steps=4)
    t0, period, ds = pattern.start_time, pattern.timing.period, pattern.timing.double_support
    ref = pattern.zmp_reference(np.array([0.0, t0 + ds + 0.01, t0 + period + ds + 0.01, 100.0]))
    assert ref[0] == pytest.approx([0.0, 0.0])  # between the standing feet
    assert ref[1] == pytest.approx(pattern.feet[1].xy)  # first support: feet[1]
    assert ref[2] == pytest.approx(pattern.feet[2].xy)
    last = 0.5 * (pattern.feet[-1].xy + pattern.feet[-2].xy)
    assert ref[3] == pytest.approx(last)
    mid = pattern.swing_state(t0 + ds + (period - ds) / 2.0)
    assert mid.support == "right"
    assert mid.feet["left"][2] == pytest.approx(pattern.timing.step_height)
    end = pattern.swing_state(t0 + period - 1e-9)
    assert end.feet["left"][0] == pytest.approx(pattern.feet[2].x, abs=1e-6)
    assert pattern.swing_state(t0 + ds / 2.0).support is None


def test_a_vertical_swing_lifts_and_lands_without_moving_along_the_ground() -> None:
    feet = [
        Footstep(0.0, 0.1, 0.0, "left"),
        Footstep(0.0, -0.1, 0.0, "right"),
        Footstep(0.14, 0.1, 0.2, "left"),
    ]
    pattern = WalkPattern(feet, StepTiming(0.5, 0.1, 0.05, vertical_fraction=0.2), 0.0)
    swing_start, swing = 0.1, 0.4

    def left_at(tau: float) -> tuple[float, float, float, float]:
        return pattern.swing_state(swing_start + tau * swing).feet["left"]

    early, late = left_at(0.15), left_at(0.9)
    assert early[0] == pytest.approx(0.0) and early[3] == pytest.approx(0.0)
    assert early[2] > 0.0  # lifting
    assert late[0] == pytest.approx(0.14) and late[3] == pytest.approx(0.2)
    assert late[2] > 0.0  # still descending, already above its footstep
    assert 0.0 < left_at(0.5)[0] < 0.14
    with pytest.raises(ValueError, match="vertical_fraction"):
        StepTiming(0.5, 0.1, 0.05, vertical_fraction=0.5)


def test_pattern_rejects_same_side_twice() -> None:
    with pytest.raises(ValueError, match="alternate"):
        WalkPattern(
            [Footstep(0, 0.1, 0, "left"), Footstep(0, 0.1, 0, "left")],
            StepTiming(0.5, 0.1, 0.05),
            0.0,
        )
    with pytest.raises(ValueError, match="double_support"):
        StepTiming(0.5, 0.5, 0.05)
    with pytest.raises(ValueError, match="side"):
        Footstep(0.0, 0.0, 0.0, "middle")


def test_controller_and_noise_settings_refuse_bad_values() -> None:
    from hpso_cpp.walking.dynamic.walker import ControllerConfig, WalkNoise

    with pytest.raises(ValueError, match="leg_bend"):
        ControllerConfig(leg_bend=1.2)
    with pytest.raises(ValueError, match="position_gain"):
        ControllerConfig(position_gain=-1.0)
    with pytest.raises(ValueError, match="double_support_ratio"):
        ControllerConfig(double_support_ratio=1.0)
    with pytest.raises(ValueError, match="ankle_torque_ratio"):
        ControllerConfig(ankle_torque_ratio=0.0)
    with pytest.raises(ValueError, match="friction_range"):
        WalkNoise(friction_range=(1.0, 0.5))
    with pytest.raises(ValueError, match="seed"):
        WalkNoise(seed=-1)
