"""Footstep sequences from the gait limits: straight, turning, and along a planned path."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hpso_cpp.walking.dynamic.footsteps import (
    feet_from_steps,
    path_steps,
    straight_steps,
    turn_steps,
)
from hpso_cpp.walking.gait import GAIT_PRESETS, Pose2D, StepCommand

ADULT = GAIT_PRESETS["adult"]


def end_pose(start: Pose2D, steps: list[StepCommand]) -> Pose2D:
    pose = start
    for cmd in steps:
        pose = pose.compose(cmd)
    return pose


@pytest.mark.parametrize("size", ["adult", "kid"])
def test_straight_steps_cover_the_distance_within_the_limits(size: str) -> None:
    preset = GAIT_PRESETS[size]
    steps = straight_steps(3.0, preset)
    assert all(preset.limits.violation(s) is None for s in steps)
    assert end_pose(Pose2D(0, 0, 0), steps).x == pytest.approx(3.0)


def test_turn_steps_turn_in_place_what_the_walking_limit_does_not_allow() -> None:
    steps = turn_steps(math.radians(90.0), 1.0, ADULT)
    assert all(ADULT.limits.violation(s) is None for s in steps)
    end = end_pose(Pose2D(0, 0, 0), steps)
    assert end.heading == pytest.approx(math.radians(90.0))
    in_place = [s for s in steps if s.in_place]
    assert in_place, "90 deg over 1 m exceeds 10 deg per step: some turning must be in place"
    assert sum(s.forward for s in steps) == pytest.approx(1.0)


def test_feet_alternate_and_sit_beside_the_body() -> None:
    steps = straight_steps(0.5, ADULT)
    feet = feet_from_steps(Pose2D(0, 0, 0), steps, 0.2)
    assert [f.side for f in feet[:3]] == ["left", "right", "left"]
    assert len(feet) == len(steps) + 1
    assert feet[0].y == pytest.approx(0.1) and feet[1].y == pytest.approx(-0.1)
    assert feet[-1].x == pytest.approx(feet[-2].x)  # the closing step brings the feet together
    with pytest.raises(ValueError, match="first"):
        feet_from_steps(Pose2D(0, 0, 0), steps, 0.2, first="middle")


def test_path_with_a_sharp_corner_is_walked_with_a_turn_in_place() -> None:
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    steps = path_steps(path, Pose2D(0.0, 0.0, 0.0), ADULT)
    assert all(ADULT.limits.violation(s) is None for s in steps)
    assert any(s.in_place for s in steps)
    end = end_pose(Pose2D(0, 0, 0), steps)
    assert math.hypot(end.x - 1.0, end.y - 1.0) <= 0.25 * ADULT.limits.forward_max + 1e-9


def test_gentle_path_needs_no_turn_in_place() -> None:
    s = np.linspace(0.0, 2.0, 21)
    path = np.stack([s, 0.1 * np.sin(s)], axis=1)
    steps = path_steps(path, Pose2D(0.0, 0.0, 0.0), ADULT)
    assert not any(st.in_place for st in steps)
    with pytest.raises(ValueError, match="path"):
        path_steps(np.zeros((1, 2)), Pose2D(0, 0, 0), ADULT)


def test_the_body_turns_at_a_corner_instead_of_cutting_it() -> None:
    path = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]])
    steps = path_steps(path, Pose2D(0.0, 0.0, 0.0), ADULT)
    pose, first_turn = Pose2D(0.0, 0.0, 0.0), None
    inside = 0.0  # how far the walk cuts into the bend (below y = 0 is outside, x > 1 too)
    for cmd in steps:
        if cmd.in_place and first_turn is None:
            first_turn = pose
        pose = pose.compose(cmd)
        inside = max(inside, min(1.0 - pose.x, pose.y))
    assert first_turn is not None
    assert math.hypot(first_turn.x - 1.0, first_turn.y) <= 0.25 * ADULT.limits.forward_max + 1e-9
    assert inside <= 0.25 * ADULT.limits.forward_max + 1e-9
