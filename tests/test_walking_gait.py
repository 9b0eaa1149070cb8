"""The step-based gait: pose algebra, limits, presets, noise, drift, falls, dead reckoning."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from hpso_cpp.walking.gait import (
    GAIT_PRESETS,
    STAND_STILL,
    DeadReckoning,
    Gait,
    GaitLimits,
    GaitPreset,
    Pose2D,
    StepCommand,
    gait_preset,
    wrap_angle,
)

hypothesis = pytest.importorskip("hypothesis")
st = hypothesis.strategies

DEG = math.pi / 180.0


def quiet(preset: GaitPreset, **changes: float) -> GaitPreset:
    """The preset without noise, drift or hazard."""
    zero = dict(
        forward_noise=0.0,
        side_noise=0.0,
        turn_noise=0.0,
        drift_heading_std=0.0,
        drift_side_std=0.0,
        fall_hazard=0.0,
    )
    zero.update(changes)
    return dataclasses.replace(preset, **zero)


def close(a: Pose2D, b: Pose2D, tol: float = 1e-12) -> bool:
    return (
        abs(a.x - b.x) < tol
        and abs(a.y - b.y) < tol
        and abs(wrap_angle(a.heading - b.heading)) < tol
    )


# --------------------------------------------------------------------------------------------
# angles and poses


@pytest.mark.parametrize(
    ("angle", "wrapped"),
    [
        (0.0, 0.0),
        (math.pi, math.pi),
        (-math.pi, math.pi),
        (3 * math.pi, math.pi),
        (-3 * math.pi, math.pi),
        (2 * math.pi + 0.25, 0.25),
        (-2 * math.pi - 0.25, -0.25),
        (1.5 * math.pi, -0.5 * math.pi),
    ],
)
def test_wrap_angle_to_half_open_interval(angle: float, wrapped: float) -> None:
    assert wrap_angle(angle) == pytest.approx(wrapped, abs=1e-12)
    assert -math.pi < wrap_angle(angle) <= math.pi


def test_pose_wraps_heading_on_construction() -> None:
    assert Pose2D(0.0, 0.0, -math.pi).heading == math.pi
    assert Pose2D(0.0, 0.0, 7.0).heading == pytest.approx(7.0 - 2 * math.pi)


@pytest.mark.parametrize(
    ("pose", "step", "expected"),
    [
        # facing +x: forward goes +x, side goes +y (down the map), turn after the translation
        ((1.0, 2.0, 0.0), (0.1, 0.0, 0.0), (1.1, 2.0, 0.0)),
        ((1.0, 2.0, 0.0), (0.0, 0.05, 0.0), (1.0, 2.05, 0.0)),
        ((1.0, 2.0, 0.0), (0.1, 0.0, math.pi / 2), (1.1, 2.0, math.pi / 2)),
        # facing +y: forward goes +y, side (+90 deg, direction (-sin, cos)) goes -x
        ((0.0, 0.0, math.pi / 2), (0.1, 0.0, 0.0), (0.0, 0.1, math.pi / 2)),
        ((0.0, 0.0, math.pi / 2), (0.0, 0.05, 0.0), (-0.05, 0.0, math.pi / 2)),
        # facing -y (up the map, towards a finish line at small y): side goes +x
        ((1.75, 4.4, -math.pi / 2), (0.14, 0.05, 0.1), (1.80, 4.26, -math.pi / 2 + 0.1)),
        # 30 degrees: forward (cos, sin), side (-sin, cos)
        (
            (0.0, 0.0, math.pi / 6),
            (0.2, 0.1, -0.2),
            (
                0.2 * math.sqrt(3) / 2 - 0.1 * 0.5,
                0.2 * 0.5 + 0.1 * math.sqrt(3) / 2,
                math.pi / 6 - 0.2,
            ),
        ),
        # heading wraps across pi
        ((0.0, 0.0, 3.0), (0.0, 0.0, 0.5), (0.0, 0.0, 3.5 - 2 * math.pi)),
        ((0.0, 0.0, -3.0), (0.0, 0.0, -0.5), (0.0, 0.0, 2 * math.pi - 3.5)),
    ],
)
def test_compose_hand_computed(
    pose: tuple[float, float, float],
    step: tuple[float, float, float],
    expected: tuple[float, float, float],
) -> None:
    after = Pose2D(*pose).compose(StepCommand(*step))
    assert after.x == pytest.approx(expected[0], abs=1e-12)
    assert after.y == pytest.approx(expected[1], abs=1e-12)
    assert after.heading == pytest.approx(expected[2], abs=1e-12)
    assert -math.pi < after.heading <= math.pi


def test_compose_is_associative_with_between_as_inverse() -> None:
    rng = np.random.default_rng(3)
    for _ in range(50):
        pose = Pose2D(*rng.uniform(-3, 3, 2), rng.uniform(-4, 4))
        a = StepCommand(*rng.uniform(-0.2, 0.2, 2), rng.uniform(-1, 1))
        b = StepCommand(*rng.uniform(-0.2, 0.2, 2), rng.uniform(-1, 1))
        # the step "a then b" seen from the start pose
        ab = pose.between(pose.compose(a).compose(b))
        assert close(pose.compose(ab), pose.compose(a).compose(b), 1e-12)
        assert close(pose.compose(pose.between(Pose2D(1.0, -2.0, 0.3))), Pose2D(1.0, -2.0, 0.3))
        assert pose.between(pose).forward == 0.0


@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_pose_and_step_reject_non_finite(bad: float) -> None:
    with pytest.raises(ValueError, match="finite"):
        Pose2D(bad, 0.0, 0.0)
    with pytest.raises(ValueError, match="finite"):
        Pose2D(0.0, 0.0, bad)
    with pytest.raises(ValueError, match="finite"):
        StepCommand(0.0, bad, 0.0)


@pytest.mark.parametrize("bad", ["1", None, True, [1.0], 1j])
def test_pose_and_step_reject_non_numbers(bad: object) -> None:
    with pytest.raises(TypeError):
        Pose2D(bad, 0.0, 0.0)  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        StepCommand(0.0, 0.0, bad)  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        Pose2D(0.0, 0.0, 0.0).compose((0.1, 0.0, 0.0))  # type: ignore[arg-type]


def test_numpy_scalars_become_floats() -> None:
    pose = Pose2D(np.float32(1.5), np.int64(2), np.float64(0.5))
    assert type(pose.x) is float and type(pose.y) is float
    assert pose.as_array().tolist() == [1.5, 2.0, 0.5]


# --------------------------------------------------------------------------------------------
# limits


def test_default_limits_are_the_issue_figures() -> None:
    limits = GaitLimits()
    assert (limits.forward_min, limits.forward_max, limits.side_max) == (-0.06, 0.14, 0.05)
    assert limits.turn_max_walking == pytest.approx(10 * DEG)
    assert limits.turn_max_in_place == pytest.approx(20 * DEG)


@pytest.mark.parametrize(
    ("cmd", "clamped"),
    [
        ((0.10, 0.02, 0.05), (0.10, 0.02, 0.05)),
        ((0.30, 0.0, 0.0), (0.14, 0.0, 0.0)),
        ((-0.30, 0.0, 0.0), (-0.06, 0.0, 0.0)),
        ((0.0, -0.2, 0.0), (0.0, -0.05, 0.0)),
        ((0.1, 0.0, 30 * DEG), (0.1, 0.0, 10 * DEG)),  # walking: 10 degrees
        ((0.0, 0.0, 15 * DEG), (0.0, 0.0, 15 * DEG)),  # in place: up to 20 degrees
        ((0.0, 0.0, -40 * DEG), (0.0, 0.0, -20 * DEG)),
        ((0.0, 0.01, -40 * DEG), (0.0, 0.01, -10 * DEG)),  # a side step is walking
    ],
)
def test_clamp(cmd: tuple[float, float, float], clamped: tuple[float, float, float]) -> None:
    result = GaitLimits().clamp(StepCommand(*cmd))
    assert (result.forward, result.side, result.turn) == pytest.approx(clamped, abs=1e-15)
    assert GaitLimits().violation(result) is None


@pytest.mark.parametrize(
    ("cmd", "reason"),
    [
        ((0.2, 0.0, 0.0), "forward 0.2 m exceeds limit 0.14 m"),
        ((-0.1, 0.0, 0.0), "forward -0.1 m below limit -0.06 m"),
        ((0.1, 0.06, 0.0), "side 0.06 m exceeds"),
        ((0.1, -0.06, 0.0), "side -0.06 m exceeds"),
        ((0.1, 0.0, 12 * DEG), "turn 12 deg exceeds limit +-10 deg while walking"),
        ((0.0, 0.0, -25 * DEG), "turn -25 deg exceeds limit +-20 deg in place"),
    ],
)
def test_violation_names_the_limit(cmd: tuple[float, float, float], reason: str) -> None:
    message = GaitLimits().violation(StepCommand(*cmd))
    assert message is not None and message.startswith(reason)


def test_violation_in_place_versus_walking_turn() -> None:
    limits = GaitLimits()
    assert limits.violation(StepCommand(0.0, 0.0, 15 * DEG)) is None
    assert limits.violation(StepCommand(0.01, 0.0, 15 * DEG)) is not None
    assert limits.violation(StepCommand(0.14, 0.05, -10 * DEG)) is None  # exactly at the limits


@hypothesis.settings(max_examples=300, deadline=None)
@hypothesis.given(
    st.floats(-1, 1),
    st.floats(-1, 1),
    st.floats(-4, 4),
    st.sampled_from([0.0, 1.0]),
)
def test_clamp_always_passes_and_is_identity_on_allowed(
    forward: float, side: float, turn: float, translate: float
) -> None:
    limits = GAIT_PRESETS["kid"].limits
    cmd = StepCommand(forward * translate, side * translate, turn)
    clamped = limits.clamp(cmd)
    assert limits.violation(clamped) is None
    assert limits.clamp(clamped) == clamped
    assert (limits.violation(cmd) is None) == (clamped == cmd)


@pytest.mark.parametrize(
    "kwargs",
    [
        {"forward_min": 0.01},
        {"forward_max": -0.01},
        {"side_max": -0.01},
        {"turn_max_walking": -0.1},
        {"turn_max_in_place": math.nan},
    ],
)
def test_limits_reject_bad_values(kwargs: dict[str, float]) -> None:
    with pytest.raises(ValueError):
        GaitLimits(**kwargs)


# --------------------------------------------------------------------------------------------
# presets


def test_presets_are_scaled_and_in_radians() -> None:
    adult, kid = GAIT_PRESETS["adult"], GAIT_PRESETS["kid"]
    assert adult.limits == GaitLimits()  # the issue's example limits are the adult's
    assert kid.limits.forward_max < adult.limits.forward_max
    assert kid.limits.side_max < adult.limits.side_max
    assert kid.limits.forward_min > adult.limits.forward_min
    assert kid.step_period < adult.step_period
    assert kid.foot_separation < adult.foot_separation and kid.foot_length <= 0.12
    assert adult.foot_length <= 0.32  # rules' foot length bounds
    for preset in (adult, kid):
        assert preset.limits.turn_max_walking == pytest.approx(10 * DEG)
        assert 0 < preset.turn_in_place_threshold < math.pi / 2
        assert preset.fall_hazard == 0.0
        assert 0.1 < preset.max_speed < 0.5  # m/s
    assert gait_preset("kid") is kid and gait_preset(adult) is adult


def test_preset_lookup_and_validation() -> None:
    with pytest.raises(ValueError, match="unknown gait preset"):
        gait_preset("giant")
    with pytest.raises(TypeError):
        gait_preset(3)  # type: ignore[arg-type]
    adult = GAIT_PRESETS["adult"]
    with pytest.raises(ValueError):
        dataclasses.replace(adult, forward_noise=-0.1)
    with pytest.raises(ValueError):
        dataclasses.replace(adult, fall_hazard=1.5)
    with pytest.raises(ValueError):
        dataclasses.replace(adult, step_period=0.0)
    with pytest.raises(TypeError):
        dataclasses.replace(adult, limits=(0.1, 0.1))
    with pytest.raises(TypeError):
        dataclasses.replace(adult, name=5)


# --------------------------------------------------------------------------------------------
# the gait


def test_quiet_gait_executes_the_command() -> None:
    gait = Gait(quiet(GAIT_PRESETS["adult"]), seed=1)
    pose = Pose2D(1.0, 1.0, 0.3)
    cmd = StepCommand(0.1, -0.02, 0.05)
    outcome = gait.step(pose, cmd)
    assert outcome.fall is None and outcome.executed == cmd and outcome.commanded == cmd
    assert outcome.pose_before == pose and outcome.pose_after == pose.compose(cmd)
    assert outcome.estimate is None


def test_limit_violation_is_a_fall_and_the_body_stays() -> None:
    gait = Gait(GAIT_PRESETS["adult"], seed=2)
    pose = Pose2D(1.0, 1.0, 0.3)
    outcome = gait.step(pose, StepCommand(0.2, 0.0, 0.0))
    assert outcome.fall == "forward 0.2 m exceeds limit 0.14 m"
    assert outcome.pose_after == pose and outcome.executed == STAND_STILL
    kid = Gait("kid", seed=2).step(pose, StepCommand(0.1, 0.0, 0.0))  # fine for the adult
    assert kid.fall is not None and kid.fall.startswith("forward")


def test_fall_hazard() -> None:
    cmd, pose = StepCommand(0.1, 0.0, 0.0), Pose2D(0.0, 0.0, 0.0)
    always = Gait(dataclasses.replace(GAIT_PRESETS["adult"], fall_hazard=1.0), seed=3)
    assert all(always.step(pose, cmd).fall == "hazard" for _ in range(20))
    never = Gait(GAIT_PRESETS["adult"], seed=3)
    assert all(never.step(pose, cmd).fall is None for _ in range(500))
    some = Gait(dataclasses.replace(GAIT_PRESETS["adult"], fall_hazard=0.1), seed=3)
    falls = sum(some.step(pose, cmd).fall == "hazard" for _ in range(3000))
    assert 220 < falls < 380  # binomial(3000, 0.1): mean 300, std 16.4


def test_noise_is_proportional_to_the_command() -> None:
    preset = quiet(GAIT_PRESETS["adult"], forward_noise=0.1, side_noise=0.2, turn_noise=0.3)
    gait = Gait(preset, seed=4)
    pose = Pose2D(0.0, 0.0, 0.0)
    assert all(gait.step(pose, STAND_STILL).executed == STAND_STILL for _ in range(20))
    cmd = StepCommand(0.1, 0.04, 0.1)
    executed = np.array(
        [[e.forward, e.side, e.turn] for e in (gait.step(pose, cmd).executed for _ in range(4000))]
    )
    commanded = np.array([cmd.forward, cmd.side, cmd.turn])
    relative = executed / commanded - 1.0
    np.testing.assert_allclose(relative.mean(axis=0), 0.0, atol=0.015)
    np.testing.assert_allclose(relative.std(axis=0), [0.1, 0.2, 0.3], rtol=0.06)
    assert abs(np.corrcoef(relative.T)[0, 1]) < 0.06  # independent components


def test_drift_is_constant_per_trial_and_seeded() -> None:
    preset = quiet(GAIT_PRESETS["adult"], drift_heading_std=0.01, drift_side_std=0.003)
    pose, cmd = Pose2D(0.0, 0.0, 0.0), StepCommand(0.1, 0.0, 0.0)
    gait = Gait(preset, seed=5)
    assert gait.drift_heading != 0.0 and gait.drift_side != 0.0
    for _ in range(10):
        executed = gait.step(pose, cmd).executed
        assert executed.turn == gait.drift_heading and executed.side == gait.drift_side
        assert executed.forward == cmd.forward
    drifts = np.array(
        [[Gait(preset, s).drift_heading, Gait(preset, s).drift_side] for s in range(2000)]
    )
    np.testing.assert_allclose(drifts.std(axis=0), [0.01, 0.003], rtol=0.07)
    assert Gait(preset, 5).drift_heading == gait.drift_heading
    assert Gait(preset, 6).drift_heading != gait.drift_heading


def test_same_seed_same_outcomes_different_seed_different() -> None:
    def run(seed: int) -> list[object]:
        gait = Gait(dataclasses.replace(GAIT_PRESETS["kid"], fall_hazard=0.02), seed)
        pose, outcomes = Pose2D(1.0, 3.0, -math.pi / 2), []
        for k in range(60):
            outcome = gait.step(pose, StepCommand(0.05, 0.01 * (k % 3 - 1), 0.02))
            outcomes.append(outcome)
            pose = outcome.pose_after
        return outcomes

    assert run(11) == run(11)
    assert run(11) != run(12)


def test_seed_validation_and_none() -> None:
    with pytest.raises(ValueError):
        Gait("adult", -1)
    with pytest.raises(TypeError):
        Gait("adult", 1.5)  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        Gait("adult", True)
    drawn = Gait("adult", None)
    assert isinstance(drawn.seed, int) and drawn.seed >= 0
    assert Gait("adult", drawn.seed).drift_heading == drawn.drift_heading
    with pytest.raises(TypeError):
        Gait("adult", 1).step((0.0, 0.0, 0.0), STAND_STILL)  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        Gait("adult", 1).step(Pose2D(0.0, 0.0, 0.0), (0.1, 0.0, 0.0))  # type: ignore[arg-type]


# --------------------------------------------------------------------------------------------
# dead reckoning


def test_dead_reckoning_integrates_commands_and_drifts_from_truth() -> None:
    start = Pose2D(1.75, 4.4, -math.pi / 2)
    cmd = StepCommand(0.12, 0.0, 0.0)
    errors = np.zeros((30, 40))  # trial, step: distance true pose - odometry estimate
    for trial in range(len(errors)):
        odometry = DeadReckoning(start)
        assert odometry.pose == start
        gait, truth, expected = Gait(GAIT_PRESETS["adult"], seed=trial), start, start
        for k in range(errors.shape[1]):
            truth = gait.step(truth, cmd).pose_after
            expected = expected.compose(cmd)
            assert odometry.update(cmd) == expected
            errors[trial, k] = math.hypot(truth.x - odometry.pose.x, truth.y - odometry.pose.y)
        assert odometry.pose.y == pytest.approx(4.4 - 40 * 0.12)
    mean = errors.mean(axis=0)
    # the error accumulates: after 40 steps far above after 10, and above 5 cm on average
    assert mean[39] > 2.5 * mean[9] and mean[39] > 0.05
    with pytest.raises(TypeError):
        DeadReckoning((0.0, 0.0, 0.0))  # type: ignore[arg-type]


def test_dead_reckoning_equals_truth_without_noise_or_drift() -> None:
    start = Pose2D(1.0, 2.0, 0.5)
    odometry, gait, truth = DeadReckoning(start), Gait(quiet(GAIT_PRESETS["kid"]), 0), start
    for k in range(30):
        cmd = StepCommand(0.05, 0.01 * math.sin(k), 0.1 * math.cos(k))
        truth = gait.step(truth, cmd).pose_after
        assert odometry.update(cmd) == truth
