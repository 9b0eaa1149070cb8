"""The PyBullet biped: sizes within the rules, leg IK against PyBullet's kinematics, standing."""

from __future__ import annotations

import numpy as np
import pytest

pb = pytest.importorskip("pybullet")

from hpso_cpp.walking.dynamic.biped import BIPED_SIZES, BipedBody, biped_size, leg_ik  # noqa: E402
from hpso_cpp.walking.dynamic.walker import ControllerConfig, Walker, WalkNoise  # noqa: E402


def test_sizes_are_inside_the_robot_limits_of_the_rules() -> None:
    kid, adult = BIPED_SIZES["kid"], BIPED_SIZES["adult"]
    assert kid.height <= 0.60 and kid.foot_length <= 0.12
    assert 0.80 <= adult.height <= 1.80 and adult.foot_length <= 0.32
    with pytest.raises(ValueError, match="unknown biped size"):
        biped_size("giant")


@pytest.mark.parametrize("size", ["adult", "kid"])
def test_leg_ik_inverts_pybullet_forward_kinematics(size: str) -> None:
    client = pb.connect(pb.DIRECT)
    try:
        sz = BIPED_SIZES[size]
        body = BipedBody(client, sz, (0.0, 0.0, 1.0), yaw=0.3)
        rng = np.random.default_rng(5)
        for _ in range(10):
            q = rng.uniform(-0.3, 0.3, 12)
            q[3], q[9] = rng.uniform(0.2, 1.2, 2)
            body.reset_joints(q)
            base_pos, base_rot = body.base_pose()
            for k, side in enumerate(("left", "right")):
                ankle, foot_rot = body.foot_pose(side)
                hip = base_pos + base_rot @ body.hip_offset(side)
                solved = leg_ik(hip, base_rot, ankle, foot_rot, sz.thigh, sz.shank)
                np.testing.assert_allclose(solved, q[6 * k : 6 * k + 6], atol=1e-5)
    finally:
        pb.disconnect(client)


@pytest.mark.parametrize("size", ["adult", "kid"])
def test_stands_still_for_ten_seconds_under_noise(size: str) -> None:
    with Walker(size, noise=WalkNoise(seed=3)) as walker:
        log = walker.run(10.0)
        assert not log.fell
        assert log.sim_time == pytest.approx(10.0)
        pos, _ = walker.body.base_pose()
        assert np.hypot(pos[0], pos[1]) < 0.05 * walker.size.scale / 0.45 + 0.05


def test_a_body_without_joint_torque_collapses_and_counts_as_fallen() -> None:
    with Walker("kid", noise=WalkNoise(seed=1), config=ControllerConfig()) as walker:
        assert not walker.fallen()
        for _ in range(800):
            pb.setJointMotorControlArray(
                walker.body.body_id,
                walker.body.all_joints,
                pb.VELOCITY_CONTROL,
                forces=[0.0] * 12,
                physicsClientId=walker.client,
            )
            pb.stepSimulation(physicsClientId=walker.client)
        assert walker.fallen()
