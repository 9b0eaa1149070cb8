"""Walking under physics: short walks with seeded noise, the ZMP, a turn in place, replayed
seeds."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

pytest.importorskip("pybullet")

from hpso_cpp.walking.dynamic.biped import BipedSize  # noqa: E402
from hpso_cpp.walking.dynamic.footsteps import (  # noqa: E402
    feet_from_steps,
    path_steps,
    straight_steps,
)
from hpso_cpp.walking.dynamic.pattern import Footstep  # noqa: E402
from hpso_cpp.walking.dynamic.trials import walk_steps  # noqa: E402
from hpso_cpp.walking.dynamic.walker import (  # noqa: E402
    ControllerConfig,
    Walker,
    WalkNoise,
    hull_depth,
)
from hpso_cpp.walking.gait import GAIT_PRESETS, Pose2D  # noqa: E402


def test_adult_walks_one_metre_straight_and_places_its_feet() -> None:
    steps = straight_steps(1.0, GAIT_PRESETS["adult"])
    summary = walk_steps(steps, "adult", seed=0)
    assert not summary.fell
    assert summary.steps_landed == summary.steps_planned
    assert summary.median_step_error <= 0.02
    assert summary.median_step_yaw_error <= math.radians(5.0)
    assert summary.median_position_error <= 0.02
    assert summary.median_yaw_error <= math.radians(5.0)
    assert summary.end_error <= 0.10
    # leg odometry and the IMU: the estimate stays near the true pose over a metre
    assert summary.estimate_error <= 0.05
    assert summary.estimate_yaw_error <= math.radians(3.0)


def test_the_follower_keeps_the_feet_on_their_planned_places_on_the_ground() -> None:
    # seed 2 turns on its soles: walked as planned relative to one another its feet land
    # 2.6 cm and 2.0 deg (medians) off their planned places over 1.5 m, every step adding
    # to the heading error; re-targeted from the estimate they stay near them
    # (the sideways capture step off: it moves the feet off their places on purpose)
    steps = straight_steps(1.5, GAIT_PRESETS["adult"])
    config = replace(ControllerConfig.for_size("adult"), capture_gain=0.0)
    summary = walk_steps(steps, "adult", seed=2, config=config)
    assert not summary.fell
    assert summary.median_position_error <= 0.015
    assert summary.median_yaw_error <= math.radians(1.0)


def test_retarget_places_the_plan_from_the_estimated_pose_of_the_landed_foot() -> None:
    with Walker("adult", noise=WalkNoise(seed=0)) as walker:
        with pytest.raises(ValueError, match="start_walk"):
            walker.retarget(2, [])
        steps = straight_steps(0.6, GAIT_PRESETS["adult"])
        plan = feet_from_steps(Pose2D(0, 0, 0), steps, walker.size.hip_width)
        pattern = walker.start_walk(plan)
        support = pattern.feet[1]
        # the estimate puts the support foot 2 cm to its left and turned by 3 degrees
        turn = math.radians(3.0)
        walker.foot_estimates[support.side] = (support.x, support.y + 0.02, support.yaw + turn)
        walker.retarget(2, plan)
        estimated = Pose2D(support.x, support.y + 0.02, support.yaw + turn)
        commanded = Pose2D(support.x, support.y, support.yaw)
        for planned, mapped in zip(plan, pattern.feet[2:], strict=True):
            rel = commanded.between(Pose2D(mapped.x, mapped.y, mapped.yaw))
            again = estimated.compose(rel)
            assert (again.x, again.y) == pytest.approx((planned.x, planned.y), abs=1e-9)
            assert again.heading == pytest.approx(planned.yaw, abs=1e-9)
            assert mapped.side == planned.side
        # a foot estimated to the left and turned left is sent to the right of the plan
        assert pattern.feet[2].y < plan[0].y
        for bad in (1, len(pattern.feet) + 1):
            with pytest.raises(ValueError, match="index"):
                walker.retarget(bad, [])


def test_the_swing_footstep_moves_sideways_under_a_com_that_left_its_pattern() -> None:
    with Walker("adult", noise=WalkNoise(seed=0)) as walker:
        walker.run(0.2)
        steps = straight_steps(0.6, GAIT_PRESETS["adult"])
        plan = feet_from_steps(Pose2D(0, 0, 0), steps, walker.size.hip_width)
        pattern = walker.start_walk(plan, delay=0.0)
        timing = walker.timing
        swinging = pattern.step_start(2) + timing.double_support + 0.1 * timing.period
        support = pattern.feet[1]
        foot_pos, _ = walker.body.foot_pose(support.side)
        standing = walker.preview.com - support.xy + foot_pos[:2]
        first = pattern.feet[2]
        outward = 1.0 if first.side == "left" else -1.0
        hip = walker.size.hip_width
        # the CoM 3 cm off its pattern towards the swing side: the footstep follows it
        walker._com_seen = standing + np.array([0.0, 0.03 * outward])
        assert walker._capture_step(pattern, 2, swinging)
        assert pattern.feet[2].y - first.y == pytest.approx(0.03 * outward, abs=1e-4)
        assert pattern.feet[2].x == pytest.approx(first.x, abs=1e-4)
        assert pattern.feet[3:] == plan[1:]
        # far off: outwards by at most the limit, inwards by half the gap between the soles
        walker._com_seen = standing + np.array([0.0, 0.5 * outward])
        walker._capture_step(pattern, 2, swinging)
        limit = walker.config.capture_limit * hip
        assert pattern.feet[2].y - first.y == pytest.approx(limit * outward, abs=1e-4)
        walker._com_seen = standing - np.array([0.0, 0.5 * outward])
        walker._capture_step(pattern, 2, swinging)
        half_gap = 0.5 * (hip - walker.size.foot_width)
        assert pattern.feet[2].y - first.y == pytest.approx(-half_gap * outward, abs=1e-4)
        # landing vertically: the footstep no longer moves
        landing = pattern.step_start(3) - 0.05 * timing.period
        assert not walker._capture_step(pattern, 2, landing)


def test_a_seed_replays_exactly() -> None:
    steps = straight_steps(0.3, GAIT_PRESETS["adult"])
    first = walk_steps(steps, "adult", seed=7)
    second = walk_steps(steps, "adult", seed=7)
    assert first.end_error == second.end_error
    assert first.median_step_error == second.median_step_error
    other = walk_steps(steps, "adult", seed=8)
    assert other.end_error != first.end_error


def _sole_corners(foot: Footstep, size: BipedSize) -> np.ndarray:
    half = np.array([size.foot_length, size.foot_width]) / 2.0
    c, s = math.cos(foot.yaw), math.sin(foot.yaw)
    local = np.array([[sx * half[0], sy * half[1]] for sx in (-1, 1) for sy in (-1, 1)])
    return foot.xy + local @ np.array([[c, s], [-s, c]])


def test_the_measured_zmp_stays_inside_the_planned_support_polygon_on_a_straight_walk() -> None:
    with Walker("adult", noise=WalkNoise(seed=0)) as walker:
        walker.run(0.5)
        steps = straight_steps(0.6, GAIT_PRESETS["adult"])
        pattern = walker.start_walk(feet_from_steps(Pose2D(0, 0, 0), steps, 0.2))
        log = walker.run(pattern.end_time - walker.time + 0.3)
        assert not log.fell
        depths = []
        for t, x, y, _ in log.zmp:
            state = pattern.swing_state(t - walker.config.control_dt)  # the tick's start
            j = state.step
            if j < 2 or j >= len(pattern.feet):
                on_ground = pattern.feet[:2] if j < 2 else pattern.feet[-2:]
            elif state.support is None:
                on_ground = [pattern.feet[j - 2], pattern.feet[j - 1]]
            else:
                on_ground = [pattern.feet[j - 1]]
            corners = np.vstack([_sole_corners(f, walker.size) for f in on_ground])
            depths.append(hull_depth(corners, np.array([x, y])))
    depths_arr = np.array(depths)
    assert len(depths_arr) > 200
    # The planned soles, not the contacts (the centre of pressure of the contacts is always
    # inside their hull): a slipped or tipping foot takes it out of them. About a tenth of
    # the ticks miss, at the ends of the double support, where the body's weight moves
    # from foot to foot up to 0.05 s later than planned.
    assert np.mean(depths_arr > -0.005) >= 0.85
    assert np.median(depths_arr) > 0.01


def test_a_sharp_corner_is_walked_under_physics_with_a_turn_in_place() -> None:
    path = np.array([[0.0, 0.0], [0.35, 0.0], [0.35, 0.7]])
    preset = GAIT_PRESETS["adult"]
    steps = path_steps(path, Pose2D(0.0, 0.0, 0.0), preset)
    assert any(s.in_place for s in steps)
    with Walker("adult", noise=WalkNoise(seed=0)) as walker:
        walker.run(0.5)
        log = walker.walk(feet_from_steps(Pose2D(0, 0, 0), steps, walker.size.hip_width))
        assert not log.fell
        pos, rot = walker.body.base_pose()
    assert math.hypot(pos[0] - 0.35, pos[1] - 0.7) < 0.06
    assert abs(math.degrees(math.atan2(rot[1, 0], rot[0, 0])) - 90.0) < 8.0
    in_place = [td for td in log.touchdowns if td.index >= 2]
    assert len(in_place) == len(steps) + 1


def test_hull_depth_is_signed() -> None:
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    assert hull_depth(square, np.array([0.5, 0.5])) == pytest.approx(0.5)
    assert hull_depth(square, np.array([0.5, -0.25])) == pytest.approx(-0.25)
    assert hull_depth(square[:2], np.array([0.5, 0.0])) == -math.inf
