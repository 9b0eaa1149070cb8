"""Walking under physics: short straight walks with seeded noise, replayed seeds."""

from __future__ import annotations

import math

import pytest

pytest.importorskip("pybullet")

from hpso_cpp.walking.dynamic.footsteps import straight_steps  # noqa: E402
from hpso_cpp.walking.dynamic.trials import walk_steps  # noqa: E402
from hpso_cpp.walking.gait import GAIT_PRESETS  # noqa: E402


def test_adult_walks_one_metre_straight_and_places_its_feet() -> None:
    steps = straight_steps(1.0, GAIT_PRESETS["adult"])
    summary = walk_steps(steps, "adult", seed=0)
    assert not summary.fell
    assert summary.steps_landed == summary.steps_planned
    assert summary.median_step_error <= 0.02
    assert summary.median_step_yaw_error <= math.radians(5.0)
    assert summary.end_error <= 0.10
    # leg odometry and the IMU: the estimate stays near the true pose over a metre
    assert summary.estimate_error <= 0.05
    assert summary.estimate_yaw_error <= math.radians(3.0)


def test_a_seed_replays_exactly() -> None:
    steps = straight_steps(0.3, GAIT_PRESETS["adult"])
    first = walk_steps(steps, "adult", seed=7)
    second = walk_steps(steps, "adult", seed=7)
    assert first.end_error == second.end_error
    assert first.median_step_error == second.median_step_error
    other = walk_steps(steps, "adult", seed=8)
    assert other.end_error != first.end_error
