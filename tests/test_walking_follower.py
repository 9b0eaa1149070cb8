"""The path follower and the follower + gait loop (no physics)."""

from __future__ import annotations

import dataclasses
import math
from typing import Any

import numpy as np
import pytest

from hpso_cpp.walking.follower import (
    FollowerConfig,
    PathFollower,
    default_overshoot,
    iter_steps,
    start_pose,
    walk,
    walk_steps,
)
from hpso_cpp.walking.gait import (
    GAIT_PRESETS,
    STAND_STILL,
    Gait,
    GaitPreset,
    Pose2D,
    StepOutcome,
)

hypothesis = pytest.importorskip("hypothesis")
st = hypothesis.strategies

#: Default adult field: start point at the bottom, finish line across y = 0.4 m.
START = (1.75, 4.4)
FINISH = ((0.0, 0.4), (3.5, 0.4))
STRAIGHT = np.array([START, [1.75, 0.4]])
L_PATH = np.array([[0.5, 4.0], [0.5, 2.0], [2.5, 2.0]])  # up the map, then a right angle
ZIGZAG = np.array([START, [1.0, 3.5], [2.5, 2.0], [1.5, 1.0], [1.75, 0.4]])


def quiet(name: str) -> GaitPreset:
    """A preset without noise, drift or hazard."""
    return dataclasses.replace(
        GAIT_PRESETS[name],
        forward_noise=0.0,
        side_noise=0.0,
        turn_noise=0.0,
        drift_heading_std=0.0,
        drift_side_std=0.0,
    )


def max_cross_track(follower: PathFollower, outcomes: list[StepOutcome]) -> float:
    return max(abs(follower.cross_track_error(o.pose_after)) for o in outcomes)


def distance_to_end(follower: PathFollower, pose: Pose2D) -> float:
    end = follower.extended_path[-1]
    return math.hypot(pose.x - end[0], pose.y - end[1])


# --------------------------------------------------------------------------------------------
# input validation


@pytest.mark.parametrize(
    ("path", "error"),
    [
        ([1.0, 2.0], ValueError),
        (np.zeros((3, 3)), ValueError),
        (np.zeros((1, 2)), ValueError),
        (np.zeros((0, 2)), ValueError),
        (np.zeros((2, 2, 1)), ValueError),
        ([[0.0, 0.0], [1.0, math.nan]], ValueError),
        ([[0.0, 0.0], [math.inf, 1.0]], ValueError),
        ([[1.0, 1.0], [1.0, 1.0], [1.0, 1.0]], ValueError),
        ("path", TypeError),
        ([["a", "b"], ["c", "d"]], TypeError),
        (np.array([[True, False], [False, True]]), TypeError),
        (np.array([[0, 0], [1, 1]], dtype=object), TypeError),
        ([[0.0, 0.0], [1.0]], TypeError),
        (np.array([[0, 0], [1, 1]], dtype=complex), TypeError),
    ],
)
def test_bad_paths_raise(path: Any, error: type[Exception]) -> None:
    with pytest.raises(error):
        PathFollower(path, "adult")
    with pytest.raises(error):
        walk_steps(path, "adult", 0)


def test_bad_arguments_raise() -> None:
    with pytest.raises(ValueError, match="unknown gait preset"):
        PathFollower(STRAIGHT, "giant")
    with pytest.raises(TypeError):
        PathFollower(STRAIGHT, "adult", config={"lookahead": 0.3})  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        PathFollower(STRAIGHT, "adult", overshoot=-0.1)
    with pytest.raises(ValueError):
        PathFollower(STRAIGHT, "adult", finish=((0.0, 0.4), (0.0, 0.4)))
    with pytest.raises(ValueError):
        PathFollower(STRAIGHT, "adult", finish=((0.0, 0.4), (1.0, 0.4), (2.0, 0.4)))  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        PathFollower(STRAIGHT, "adult").command((1.0, 2.0, 0.0))  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        FollowerConfig(lookahead=0.0)
    with pytest.raises(ValueError):
        FollowerConfig(cross_track_gain=-1.0)
    with pytest.raises(TypeError):
        FollowerConfig(slow_down_near_goal=1)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="localisation"):
        walk_steps(STRAIGHT, "adult", 0, localisation="gps")
    with pytest.raises(TypeError):
        walk_steps(STRAIGHT, "adult", 0, localisation=None)  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        walk_steps(STRAIGHT, "adult", 0, max_steps=-1)
    with pytest.raises(TypeError):
        walk_steps(STRAIGHT, "adult", 0, max_steps=2.5)  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        walk_steps(STRAIGHT, "adult", -3)
    with pytest.raises(TypeError):
        iter_steps(PathFollower(STRAIGHT, "adult"), "gait", Pose2D(0, 0, 0)).__next__()  # type: ignore[arg-type]


def test_callers_path_is_copied_and_not_modified() -> None:
    path = ZIGZAG.copy()
    before = path.copy()
    follower = PathFollower(path, "adult", finish=FINISH)
    walk_steps(path, "adult", 1, finish=FINISH)
    np.testing.assert_array_equal(path, before)
    assert path.flags.writeable
    path[1] = [0.0, 0.0]  # changing the caller's array afterwards does not reach the follower
    np.testing.assert_array_equal(follower.path, before)
    assert not np.shares_memory(follower.path, path)
    with pytest.raises(ValueError):
        follower.path[0, 0] = 5.0  # read-only view of the follower's own copy
    # non-contiguous, integer and list input are accepted
    wide = np.zeros((3, 4))
    wide[:, ::2] = [[0, 0], [0, 2], [2, 2]]
    np.testing.assert_array_equal(PathFollower(wide[:, ::2], "kid").path, [[0, 0], [0, 2], [2, 2]])
    assert PathFollower([[0, 0], [3, 4]], "kid").length == 5.0


def test_repeated_vertices_are_dropped() -> None:
    follower = PathFollower([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [1.0, 0.0]], "adult", overshoot=0)
    np.testing.assert_array_equal(follower.path, [[0.0, 0.0], [1.0, 0.0]])
    assert follower.extended_length == 1.0
    # points a subnormal distance apart (their distance underflows) are merged as well
    tiny = PathFollower([[0.0, 0.0], [0.0, 4e-171], [0.0, 1.0], [1e-300, 1.0]], "adult")
    np.testing.assert_array_equal(tiny.path, [[0.0, 0.0], [0.0, 1.0]])
    with pytest.raises(ValueError, match="all points equal"):
        PathFollower([[1.0, 1.0], [1.0, 1.0 + 1e-12]], "adult")


# --------------------------------------------------------------------------------------------
# geometry


def test_extension_without_finish_follows_the_last_segment() -> None:
    follower = PathFollower(L_PATH, "adult", overshoot=0.3)
    np.testing.assert_allclose(follower.extended_path[-1], [2.8, 2.0])
    assert follower.length == pytest.approx(4.0)
    assert follower.extended_length == pytest.approx(4.3)


def test_extension_with_finish_crosses_the_line_perpendicularly() -> None:
    oblique = np.array([START, [2.5, 2.0], [2.0, 0.4]])
    follower = PathFollower(oblique, "adult", finish=FINISH, overshoot=0.25)
    np.testing.assert_allclose(follower.extended_path[-1], [2.0, 0.15])
    # a path that stops 0.2 m short of the line is first extended to it
    short = PathFollower(np.array([START, [1.75, 0.6]]), "adult", finish=FINISH, overshoot=0.25)
    np.testing.assert_allclose(short.extended_path[-1], [1.75, 0.15])
    # the finish line's orientation does not matter
    flipped = PathFollower(oblique, "adult", finish=(FINISH[1], FINISH[0]), overshoot=0.25)
    np.testing.assert_allclose(flipped.extended_path[-1], [2.0, 0.15])
    assert PathFollower(oblique, "adult", finish=FINISH).overshoot == default_overshoot("adult")


def test_default_overshoot_puts_the_rear_heel_past_the_line() -> None:
    for name in ("adult", "kid"):
        preset = GAIT_PRESETS[name]
        heel = default_overshoot(preset) - preset.foot_length / 2 - preset.limits.forward_max / 2
        assert heel > 0.02  # more than the goal tolerance
    assert default_overshoot("kid") < default_overshoot("adult")


def test_progress_and_signed_cross_track_error() -> None:
    # along +x: the +side is +y (direction (-sin 0, cos 0))
    follower = PathFollower([[0.0, 0.0], [2.0, 0.0]], "adult", overshoot=0.0)
    assert follower.progress(Pose2D(1.0, 0.1, 0.0)) == pytest.approx(1.0)
    assert follower.cross_track_error(Pose2D(1.0, 0.1, 0.0)) == pytest.approx(0.1)
    assert follower.cross_track_error(Pose2D(1.0, -0.2, 3.0)) == pytest.approx(-0.2)
    assert follower.progress(Pose2D(-1.0, 0.0, 0.0)) == 0.0
    assert follower.progress(Pose2D(5.0, 0.0, 0.0)) == pytest.approx(2.0)
    # up the map (-y): the +side is +x
    up = PathFollower(STRAIGHT, "adult")
    assert up.cross_track_error(Pose2D(1.85, 2.0, 0.0)) == pytest.approx(0.1)
    assert up.progress(Pose2D(1.85, 2.0, 0.0)) == pytest.approx(2.4)
    assert L_PATH.shape == (3, 2)
    corner = PathFollower(L_PATH, "adult")
    assert corner.progress(Pose2D(1.5, 2.1, 0.0)) == pytest.approx(3.0)
    assert corner.cross_track_error(Pose2D(1.5, 2.1, 0.0)) == pytest.approx(0.1)


def test_side_step_corrects_towards_the_path() -> None:
    follower = PathFollower([[0.0, 0.0], [3.0, 0.0]], "adult")
    right_of_path = follower.command(Pose2D(1.0, 0.03, 0.0))  # +y of a path along +x
    assert right_of_path.side < 0.0 and right_of_path.forward > 0.0
    follower.reset()
    left_of_path = follower.command(Pose2D(1.0, -0.03, 0.0))
    assert left_of_path.side > 0.0
    # facing -y (heading -pi/2) the side axis (-sin, cos) is +x; the path lies towards -x
    up = PathFollower(STRAIGHT, "adult")
    assert up.command(Pose2D(1.80, 3.0, -math.pi / 2)).side < 0.0


def test_turns_in_place_above_the_threshold() -> None:
    follower = PathFollower(STRAIGHT, "adult")
    limits = GAIT_PRESETS["adult"].limits
    backwards = follower.command(Pose2D(1.75, 4.4, math.pi / 2))  # facing away from the finish
    assert backwards.forward == 0.0 and backwards.side == 0.0
    assert abs(backwards.turn) == pytest.approx(limits.turn_max_in_place)
    slightly_off = follower.command(Pose2D(1.75, 4.4, -math.pi / 2 + math.radians(20)))
    assert slightly_off.forward > 0.0
    assert slightly_off.turn == pytest.approx(-limits.turn_max_walking)
    outcomes = walk_steps(STRAIGHT, quiet("adult"), 0, start_heading=math.pi / 2)
    turning = [o for o in outcomes if o.commanded.forward == 0.0 and o.commanded.side == 0.0]
    assert len(turning) >= 8  # 180 degrees less the threshold at 20 degrees per step
    assert outcomes[-1].fall is None


# --------------------------------------------------------------------------------------------
# commands always within the limits

coordinates = st.floats(0.0, 4.0, allow_nan=False)


@hypothesis.settings(max_examples=150, deadline=None)
@hypothesis.given(
    st.lists(st.tuples(coordinates, coordinates), min_size=2, max_size=6),
    st.lists(st.tuples(coordinates, coordinates, st.floats(-4.0, 4.0)), min_size=1, max_size=8),
    st.sampled_from(["adult", "kid"]),
    st.floats(0.05, 1.0),
)
def test_commands_never_exceed_the_limits(
    vertices: list[tuple[float, float]],
    poses: list[tuple[float, float, float]],
    preset_name: str,
    lookahead: float,
) -> None:
    path = np.array(vertices)
    hypothesis.assume(np.ptp(path, axis=0).max() > 1e-6)
    preset = GAIT_PRESETS[preset_name]
    config = FollowerConfig.for_preset(preset, lookahead=lookahead, cross_track_gain=2.0)
    follower = PathFollower(path, preset, config, finish=((0.0, 0.4), (3.5, 0.4)))
    limits = preset.limits
    for x, y, heading in poses:
        cmd = follower.command(Pose2D(x, y, heading))
        assert limits.violation(cmd) is None
        assert limits.forward_min <= cmd.forward <= limits.forward_max
        assert abs(cmd.side) <= limits.side_max
        assert abs(cmd.turn) <= limits.turn_limit(cmd)


@pytest.mark.parametrize("name", ["adult", "kid"])
def test_noisy_walks_never_fall_by_limits(name: str) -> None:
    for seed in range(5):
        outcomes = walk_steps(ZIGZAG, name, seed, "odometry", finish=FINISH)
        assert all(o.fall is None for o in outcomes)
        assert all(GAIT_PRESETS[name].limits.violation(o.commanded) is None for o in outcomes)


# --------------------------------------------------------------------------------------------
# following: bounds measured with this implementation (see the test names for the paths)


@pytest.mark.parametrize(
    ("name", "path", "bound"),
    [
        ("adult", STRAIGHT, 1e-9),
        ("kid", STRAIGHT, 1e-9),
        ("adult", L_PATH, 0.04),  # measured 0.027 m: the turn at the corner swings the body out
        ("kid", L_PATH, 0.02),  # measured 0.012 m
    ],
)
def test_noise_free_walk_reaches_the_end_close_to_the_path(
    name: str, path: np.ndarray, bound: float
) -> None:
    preset = quiet(name)
    follower = PathFollower(path, preset)
    result = walk(path, preset, 0)
    assert result.finished and result.fall is None
    assert len(result.outcomes) < 100
    assert max_cross_track(follower, list(result.outcomes)) <= bound
    assert distance_to_end(follower, result.final_pose) <= follower.config.goal_tolerance + 1e-9
    # the walk ends when the extended path ends: nothing past the last vertex plus overshoot
    assert follower.progress(result.final_pose) == pytest.approx(follower.extended_length, abs=0.03)


@pytest.mark.parametrize("name", ["adult", "kid"])
@pytest.mark.parametrize("path", [L_PATH, ZIGZAG], ids=["L", "zigzag"])
def test_noisy_walk_with_true_pose_reaches_the_end(name: str, path: np.ndarray) -> None:
    follower = PathFollower(path, name)
    for seed in range(8):
        result = walk(path, name, seed, "truth")
        assert result.finished and result.fall is None
        # measured over 20 seeds: at most 0.038 m (adult) / 0.022 m (kid) off the path
        assert max_cross_track(follower, list(result.outcomes)) <= 0.06
        assert distance_to_end(follower, result.final_pose) <= 0.05


def test_odometry_drift_accumulates() -> None:
    errors_mid, errors_end, truth_errors = [], [], []
    for seed in range(12):
        outcomes = walk_steps(ZIGZAG, "adult", seed, "odometry", finish=FINISH)
        follower = PathFollower(ZIGZAG, "adult", finish=FINISH)
        gaps = []
        for outcome in outcomes:
            assert outcome.estimate is not None
            gaps.append(
                math.hypot(
                    outcome.pose_before.x - outcome.estimate.x,
                    outcome.pose_before.y - outcome.estimate.y,
                )
            )
        errors_mid.append(gaps[len(gaps) // 2])
        errors_end.append(gaps[-1])
        end = outcomes[-1].pose_after
        truth_errors.append(distance_to_end(follower, end))
        truthful = walk_steps(ZIGZAG, "adult", seed, "truth", finish=FINISH)
        assert all(o.estimate == o.pose_before for o in truthful)
    # the estimate follows the path (it is what the follower steers) while the body does not
    assert np.median(errors_end) > 0.1
    assert np.median(errors_end) > 1.5 * np.median(errors_mid)
    assert np.median(truth_errors) > 0.1  # the true end misses the target by decimetres
    # without noise and drift the estimate is exact
    exact = walk_steps(ZIGZAG, quiet("adult"), 0, "odometry", finish=FINISH)
    assert all(o.estimate == o.pose_before for o in exact)


def test_finished_follower_stands_still() -> None:
    follower = PathFollower(STRAIGHT, "adult", overshoot=0.0)
    assert not follower.finished and follower.tracked_progress is None
    assert follower.command(Pose2D(1.75, 0.41, -math.pi / 2)) == STAND_STILL
    assert follower.finished
    assert follower.command(Pose2D(1.75, 4.4, -math.pi / 2)) == STAND_STILL  # stays finished
    follower.reset()
    assert not follower.finished
    assert follower.command(Pose2D(1.75, 4.4, -math.pi / 2)).forward > 0.0


# --------------------------------------------------------------------------------------------
# the loop


def test_same_seed_same_walk_different_seed_different() -> None:
    first = walk_steps(ZIGZAG, "kid", 21, "odometry", finish=FINISH)
    assert first == walk_steps(ZIGZAG, "kid", 21, "odometry", finish=FINISH)
    assert first != walk_steps(ZIGZAG, "kid", 22, "odometry", finish=FINISH)
    assert walk(ZIGZAG, "kid", 21).seed == 21
    drawn = walk(ZIGZAG, "kid", None)
    assert list(drawn.outcomes) == walk_steps(ZIGZAG, "kid", drawn.seed)


def test_step_budget_and_falls_end_the_walk() -> None:
    assert walk_steps(STRAIGHT, "adult", 0, max_steps=0) == []
    capped = walk(STRAIGHT, "adult", 0, max_steps=5)
    assert len(capped.outcomes) == 5 and not capped.finished and capped.fall is None
    hazard = dataclasses.replace(GAIT_PRESETS["adult"], fall_hazard=1.0)
    fallen = walk(STRAIGHT, hazard, 0)
    assert len(fallen.outcomes) == 1 and fallen.fall == "hazard" and not fallen.finished
    assert fallen.final_pose == fallen.start == start_pose(STRAIGHT)
    # exactly enough steps: the budget ending on the last step still reports finished
    full = walk(STRAIGHT, quiet("adult"), 0)
    again = walk(STRAIGHT, quiet("adult"), 0, max_steps=len(full.outcomes))
    assert again.finished and again.outcomes == full.outcomes
    again_odo = walk(STRAIGHT, quiet("adult"), 0, "odometry", max_steps=len(full.outcomes))
    assert again_odo.finished


def test_iter_steps_is_reusable_by_a_trial_loop() -> None:
    follower = PathFollower(L_PATH, "adult")
    gait = Gait("adult", 3)
    start = start_pose(L_PATH)
    assert start == Pose2D(0.5, 4.0, -math.pi / 2)
    poses = [start]
    for outcome in iter_steps(follower, gait, start, "truth"):
        assert outcome.pose_before == poses[-1]  # steps chain
        poses.append(outcome.pose_after)
    assert follower.finished and len(poses) > 20
    assert [o.pose_after for o in walk_steps(L_PATH, "adult", 3)] == poses[1:]


def test_walk_steps_speed(benchmark: Any) -> None:
    """Steps per second of the pure-Python loop (off by default; ``--benchmark-enable``)."""
    result = benchmark(walk_steps, ZIGZAG, "kid", 1, "truth", finish=FINISH)
    assert len(result) > 50
