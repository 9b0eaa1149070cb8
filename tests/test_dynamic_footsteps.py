"""Footstep sequences from the gait limits: straight, turning, and along a planned path."""

from __future__ import annotations

import math

import numpy as np
import pytest
import shapely

from hpso_cpp.walking.dynamic.footsteps import (
    feet_clear_of_obstacles,
    feet_from_steps,
    foot_outline,
    path_steps,
    straight_steps,
    turn_steps,
)
from hpso_cpp.walking.dynamic.pattern import Footstep
from hpso_cpp.walking.gait import GAIT_PRESETS, Pose2D, StepCommand

SEPARATION, FOOT = 0.20, (0.22, 0.12)  # the adult biped's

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


def _wall(x0: float, x1: float, y0: float, y1: float) -> np.ndarray:
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]])


def _sole_gaps(feet: list[Footstep], walls: list[np.ndarray]) -> list[float]:
    return [min(foot_outline(f, *FOOT).distance(shapely.Polygon(w)) for w in walls) for f in feet]


def test_feet_keep_clear_of_a_wall_end_the_path_passes_at_the_safety_width() -> None:
    # the path runs along y = 0; a wall ends 0.20 m to its left (half the adult safety width)
    path = np.array([[0.0, 0.0], [2.0, 0.0]])
    start = Pose2D(0.0, 0.0, 0.0)
    feet = feet_from_steps(start, path_steps(path, start, ADULT), SEPARATION)
    walls = [_wall(0.9, 1.1, 0.20, 1.0)]
    clearance = 0.06
    assert min(_sole_gaps(feet, walls)) < clearance  # the left sole's edge is 0.16 m out
    kept = feet_clear_of_obstacles(feet, walls, FOOT, clearance, 0.05)
    assert min(_sole_gaps(kept, walls)) >= clearance - 1e-9
    moved = 0
    for a, b in zip(feet, kept, strict=True):
        assert (a.yaw, a.side) == (b.yaw, b.side)
        shift = math.hypot(b.x - a.x, b.y - a.y)
        assert shift <= 0.05 + 1e-12
        moved += shift > 0.0
        if shift > 0.0:
            assert b.side == "left" and b.y < a.y  # towards the body, away from the wall
    assert moved >= 1
    # feet already clear and a field without obstacles are left as they are
    assert feet_clear_of_obstacles(feet, [_wall(0.9, 1.1, 0.5, 1.0)], FOOT, clearance, 0.05) == feet
    assert feet_clear_of_obstacles(feet, [], FOOT, clearance, 0.05) == feet


def test_a_foot_between_two_walls_is_not_moved_nearer_either() -> None:
    foot = Footstep(1.0, 0.0, 0.0, "left")
    walls = [_wall(0.8, 1.2, 0.08, 0.5), _wall(0.8, 1.2, -0.5, -0.08)]  # 2 cm each side
    before = _sole_gaps([foot], walls)[0]
    after = _sole_gaps(feet_clear_of_obstacles([foot], walls, FOOT, 0.06, 0.05), walls)[0]
    assert after >= before - 1e-12


def test_feet_clear_of_obstacles_refuses_bad_settings() -> None:
    feet = [Footstep(0.0, 0.0, 0.0, "left")]
    walls = [_wall(0.9, 1.1, 0.2, 1.0)]
    with pytest.raises(ValueError, match="clearance"):
        feet_clear_of_obstacles(feet, walls, FOOT, -0.01, 0.05)
    with pytest.raises(ValueError, match="max_shift"):
        feet_clear_of_obstacles(feet, walls, FOOT, 0.06, math.nan)
    with pytest.raises(ValueError, match="foot_size"):
        feet_clear_of_obstacles(feet, walls, (0.0, 0.12), 0.06, 0.05)
