"""The PyBullet field world and the kinematic humanoid: bodies, sizes, walk cycle, reach."""

from __future__ import annotations

import json

import numpy as np
import pytest

pybullet = pytest.importorskip("pybullet")

from hpso_cpp.fields import Field, default_field  # noqa: E402
from hpso_cpp.generator import PRESETS  # noqa: E402
from hpso_cpp.walking import (  # noqa: E402
    BODY_HEIGHTS,
    GAIT_PRESETS,
    FieldWorld,
    Humanoid,
    WalkingSession,
    load_walk_cycle,
    trial_motion,
)
from hpso_cpp.walking.humanoid import MIN_AMPLITUDE  # noqa: E402
from hpso_cpp.walking.world import OBSTACLE_HEIGHTS, convex_pieces, field_to_world  # noqa: E402

#: Margin (metres) by which the planner's half safety width must exceed the body's reach.
REACH_MARGIN = 0.01


def polygon_area(poly: np.ndarray) -> float:
    x, y = poly[:, 0], poly[:, 1]
    return 0.5 * abs(float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y)))


@pytest.fixture(scope="module")
def world():
    with FieldWorld(default_field()) as built:
        yield built


def test_convex_pieces_cover_the_polygon():
    v_wall = default_field().obstacles[0].polygon  # the V-shaped wall
    pieces = convex_pieces(v_wall)
    assert len(pieces) == 4
    assert sum(polygon_area(p) for p in pieces) == pytest.approx(polygon_area(v_wall), rel=1e-9)
    square = np.array([[0, 0], [1, 0], [1, 1], [0, 1]], dtype=float)
    assert len(convex_pieces(square[::-1])) == 1
    with pytest.raises(ValueError):
        convex_pieces([[0, 0], [1, 1], [2, 2]])  # zero area
    with pytest.raises(ValueError):
        convex_pieces([[0, 0], [1, 1]])


def test_world_builds_every_obstacle_at_its_height(world):
    field = world.field
    assert {b.obstacle_index for b in world.obstacles} == set(range(len(field.obstacles)))
    p = world.p
    for body in world.obstacles:
        low, high = p.getAABB(body.body_id, -1, physicsClientId=world.client)
        assert high[2] == pytest.approx(OBSTACLE_HEIGHTS[body.kind], abs=0.005)
        assert low[2] == pytest.approx(0.0, abs=0.005)
        polygon = field_to_world(field.obstacles[body.obstacle_index].polygon)
        assert low[0] >= polygon[:, 0].min() - 0.005 and high[0] <= polygon[:, 0].max() + 0.005
        assert low[1] >= polygon[:, 1].min() - 0.005 and high[1] <= polygon[:, 1].max() + 0.005
    assert world.obstacle_of(world.plane_id) is None
    assert OBSTACLE_HEIGHTS["hole"] < 0.02 < OBSTACLE_HEIGHTS["wall"]


def test_worlds_are_independent_and_close():
    first = FieldWorld(default_field(), visuals=False)
    with FieldWorld(default_field(), visuals=False) as second:
        assert first.client != second.client
        assert pybullet.isConnected(physicsClientId=second.client)
    assert not pybullet.isConnected(physicsClientId=second.client)
    assert pybullet.isConnected(physicsClientId=first.client)
    first.close()
    first.close()  # idempotent
    with pytest.raises(TypeError):
        FieldWorld("field")  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        FieldWorld(default_field(), obstacle_heights={"wall": -1.0})


def test_walk_cycle_parses(tmp_path):
    cycle = load_walk_cycle()
    assert cycle.frames == 39
    assert cycle.period == pytest.approx(38 / 30, rel=1e-3)
    assert cycle.stride > 1.0  # the captured person walks about 1.24 m per cycle
    for rotation in cycle.rotations.values():
        np.testing.assert_allclose(np.linalg.norm(rotation, axis=1), 1.0, atol=1e-9)
    sample = cycle.sample([0.0, 0.5, 1.0])
    np.testing.assert_allclose(sample["right_hip"][0], sample["right_hip"][2], atol=1e-12)
    bad = tmp_path / "bad.txt"
    bad.write_text(json.dumps({"Loop": "wrap", "Frames": [[0.1, 1.0]] * 5}))
    with pytest.raises(ValueError):
        load_walk_cycle(bad)
    with pytest.raises(FileNotFoundError):
        load_walk_cycle(tmp_path / "missing.txt")


@pytest.mark.parametrize("preset", ["adult", "kid"])
def test_body_height_and_feet_on_the_floor(world, preset):
    body = Humanoid(world.client, BODY_HEIGHTS[preset], ignore_bodies=[world.plane_id])
    boxes = body.link_aabbs()
    assert boxes[:, 1, 2].max() - boxes[:, 0, 2].min() == pytest.approx(
        BODY_HEIGHTS[preset], rel=0.03
    )
    lowest = []
    for phase in np.linspace(0.0, 1.0, 20, endpoint=False):
        for amplitude in (MIN_AMPLITUDE, 1.0):
            body.pose([1.0, 2.0], 0.3, phase, amplitude)
            lowest.append(body.foot_corners()[..., 2].min())
    assert np.max(np.abs(lowest)) < 0.01  # the lower sole rests on the floor
    world.p.removeBody(body.body_id, physicsClientId=world.client)


@pytest.mark.parametrize("preset", ["adult", "kid"])
def test_planner_safety_width_covers_the_body_reach(world, preset, record_property):
    """The body's largest distance from its centre line while walking (arms swinging, feet
    apart, full captured amplitude) must lie inside the planner's half safety width with a
    margin. Measured: adult 1.20 m body 0.189 m vs 0.20 m; kid 0.60 m body 0.094 m vs
    0.125 m."""
    body = Humanoid(
        world.client,
        BODY_HEIGHTS[preset],
        ignore_bodies=[world.plane_id],
        foot_separation=GAIT_PRESETS[preset].foot_separation,
    )
    reach = body.reach((MIN_AMPLITUDE, 0.5, 1.0))
    world.p.removeBody(body.body_id, physicsClientId=world.client)
    half_width = PRESETS[preset].safety_width / 2.0
    record_property("lateral_reach_m", reach["lateral"])
    record_property("half_safety_width_m", half_width)
    assert reach["lateral"] > 0.05  # measured something
    assert reach["lateral"] + REACH_MARGIN <= half_width
    if preset == "adult":
        assert reach["lateral"] + REACH_MARGIN <= default_field().safety_width / 2.0


@pytest.mark.parametrize("preset", ["adult", "kid"])
def test_feet_land_near_the_step_foot_positions(preset):
    """At the end of every step the feet stand half the preset's foot separation to either
    side of the body's centre line (within 2 cm) and no further ahead or behind than one
    maximal step."""
    field = Field("empty", 2.0, 3.0, (1.0, 2.8), ((0.0, 0.4), (2.0, 0.4)), 0.4, ())
    with WalkingSession(field, preset) as session:
        gait = session.preset
        path = np.array([(1.0, 2.8), (0.6, 2.0), (0.6, 0.4)])
        motion = trial_motion(session, path, 1, "truth", 30.0, 180.0)
        times = motion.trajectory.times[: motion.count]
        lateral, along = [], []
        for k, outcome in enumerate(motion.walk.outcomes):
            tick = int(np.argmin(np.abs(times - (k + 1) * gait.step_period)))
            session.humanoid.apply(motion.poses, tick)
            feet = session.humanoid.foot_corners().mean(axis=1)[:, :2] * [1.0, -1.0]
            pose = outcome.pose_after
            forward = np.array([np.cos(pose.heading), np.sin(pose.heading)])
            side = np.array([-forward[1], forward[0]])
            offsets = feet - [pose.x, pose.y]
            lateral += list(np.abs(offsets @ side))
            along += list(offsets @ forward)
    assert len(lateral) > 20
    np.testing.assert_allclose(lateral, gait.foot_separation / 2.0, atol=0.02)
    assert np.max(np.abs(along)) <= gait.limits.forward_max
