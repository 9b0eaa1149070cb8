"""Head camera, segmentation + inverse perspective mapping and the accumulated ground map."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import numpy.typing as npt
import pytest

pytest.importorskip("pybullet")

from hpso_cpp import _core  # noqa: E402
from hpso_cpp.fields import CLASS_IDS, Field, FieldObstacle, default_field  # noqa: E402
from hpso_cpp.walking import Pose2D  # noqa: E402
from hpso_cpp.walking.camera import CameraConfig, CameraPose, Frame, HeadCamera  # noqa: E402
from hpso_cpp.walking.ground_map import GroundMap  # noqa: E402
from hpso_cpp.walking.perception import PerceptionConfig, perceive  # noqa: E402
from hpso_cpp.walking.world import FieldWorld  # noqa: E402

#: The robot stands here facing up the field (-y); the camera is 8 cm ahead of it.
ROBOT = Pose2D(1.75, 5.5, -math.pi / 2)
CAMERA_Y = ROBOT.y - 0.08
WALL = CLASS_IDS["wall"]
HOLE = CLASS_IDS["hole"]

#: IPM error bounds (metres) per distance of the wall's near face from the camera, measured
#: with the default camera (320 x 240, 60 deg, pitch 35 deg, 1.116 m high) on TinyRenderer:
#: median |error| 0.0001 / 0.0055 / 0.017 m and largest 0.028 / 0.051 / 0.085 m (about one
#: pixel's footprint; the worst are the wall's corner pixels) at 1 / 2 / 4 m, i.e. 2.8 / 2.6
#: / 2.1 % of the range. Bounds: median <= 1 % of the range, every contact within 3.5 %.
MEDIAN_BOUND = 0.01
MAX_BOUND = 0.035

#: Accumulated map on the default field after the posed walk below: IoU 0.62 inside the seen
#: area (recall 1.00, precision 0.62: the 2 cm contact lines widen 5 cm walls) with 39
#: frames; the shorter walk of the test measured 0.6x. Bound with margin:
IOU_BOUND = 0.5


def corridor(obstacles: list[tuple[str, list[list[float]]]]) -> Field:
    """A 3.5 x 6 m field with the given obstacles."""
    return Field(
        name="test",
        width=3.5,
        height=6.0,
        start=(1.75, 5.9),
        finish=((0.0, 0.2), (3.5, 0.2)),
        safety_width=0.4,
        obstacles=tuple(FieldObstacle(kind, np.array(poly, float)) for kind, poly in obstacles),
    )


def wall_at(distance: float) -> tuple[Field, float]:
    """A 1.5 m wall whose near face is ``distance`` metres in front of the camera."""
    y = CAMERA_Y - distance
    return corridor([("wall", [[1.0, y - 0.05], [2.5, y - 0.05], [2.5, y], [1.0, y]])]), y


def render_once(field: Field, pose: Pose2D = ROBOT, **camera: object) -> object:
    with FieldWorld(field, visuals=False) as world:
        cam = HeadCamera(world, CameraConfig(renderer="tiny", **camera))  # type: ignore[arg-type]
        return cam.render(pose)


# --------------------------------------------------------------------------------------------
# camera model


def test_projection_and_back_projection_agree() -> None:
    config = CameraConfig(height_m=1.1)
    camera = CameraPose.from_pose(config, Pose2D(1.0, 2.0, 0.3), 35.0)
    rng = np.random.default_rng(0)
    u = rng.uniform(0, config.width, 50)
    v = rng.uniform(config.height * 0.5, config.height, 50)  # below the horizon
    floor, hit = camera.intersect(u, v, 0.0)
    assert hit.all()
    pixels, ahead = camera.project(floor, 0.0)
    assert ahead.all()
    np.testing.assert_allclose(pixels, np.column_stack([u, v]), atol=1e-9)
    # The image centre looks along the heading, pitch degrees down.
    centre, _ = camera.intersect(config.width / 2, config.height / 2, 0.0)
    distance = 1.1 / math.tan(math.radians(35.0))
    x0 = 1.0 + config.forward_m * math.cos(0.3)
    y0 = 2.0 + config.forward_m * math.sin(0.3)
    np.testing.assert_allclose(
        centre, [x0 + distance * math.cos(0.3), y0 + distance * math.sin(0.3)], atol=1e-9
    )


@pytest.mark.parametrize("distance", [1.0, 2.0, 4.0])
def test_floor_point_of_a_flat_patch(distance: float) -> None:
    """Every pixel of a flat yellow square (side 10 % of the range, so that the segmentation's
    opening keeps it) projects; its centre comes back."""
    y, half = CAMERA_Y - distance, 0.05 * distance
    patch = [[1.75 - half, y - half], [1.75 + half, y - half], [1.75 + half, y + half],
             [1.75 - half, y + half]]  # fmt: skip
    frame = render_once(corridor([("hole", patch)]))
    observation = perceive(frame, ROBOT, PerceptionConfig(max_range_m=5.0))  # type: ignore[arg-type]
    points = observation.contacts[observation.classes == HOLE]
    assert len(points) >= 4
    centre = 0.5 * (points.min(axis=0) + points.max(axis=0))
    assert np.hypot(centre[0] - 1.75, centre[1] - y) <= MAX_BOUND * distance


@pytest.mark.parametrize("distance", [1.0, 2.0, 4.0])
def test_wall_contacts_lie_on_its_near_face(distance: float) -> None:
    field, y = wall_at(distance)
    frame = render_once(field)
    observation = perceive(frame, ROBOT, PerceptionConfig(max_range_m=5.0))  # type: ignore[arg-type]
    walls = observation.contacts[observation.classes == WALL]
    assert len(walls) > 40
    error = np.abs(walls[:, 1] - y)
    assert np.median(error) <= MEDIAN_BOUND * distance
    assert error.max() <= MAX_BOUND * distance
    # The contacts span the wall, not beyond its ends.
    assert walls[:, 0].min() >= 1.0 - MAX_BOUND * distance
    assert walls[:, 0].max() <= 2.5 + MAX_BOUND * distance
    assert walls[:, 0].max() - walls[:, 0].min() >= 1.4


def test_slanted_side_filter_removes_points_in_the_air() -> None:
    """Without the height check the leaning end edges of the wall give contacts far off."""
    field, y = wall_at(1.0)
    frame = render_once(field)
    kept = perceive(frame, ROBOT, PerceptionConfig())  # type: ignore[arg-type]
    unfiltered = perceive(frame, ROBOT, PerceptionConfig(min_run_fraction=0.0))  # type: ignore[arg-type]
    error_kept = np.abs(kept.contacts[kept.classes == WALL][:, 1] - y).max()
    error_all = np.abs(unfiltered.contacts[unfiltered.classes == WALL][:, 1] - y).max()
    assert kept.rejected > 0 and unfiltered.rejected == 0
    assert error_all > 0.1 > MAX_BOUND >= error_kept


def test_pitch_error_shifts_the_contacts() -> None:
    """A camera pitched 2 deg further down than believed sees the wall farther than it is."""
    field, y = wall_at(2.0)
    frame = render_once(field, pitch_error_deg=2.0)
    observation = perceive(frame, ROBOT)  # type: ignore[arg-type]
    walls = observation.contacts[observation.classes == WALL]
    assert y - np.median(walls[:, 1]) > 0.1  # y decreases away from the robot


def test_a_head_tilt_renders_as_the_camera_pitched_that_much_further() -> None:
    field, _ = wall_at(1.0)
    with FieldWorld(field, visuals=False) as world:
        tilted = HeadCamera(world, CameraConfig(renderer="tiny", pitch_error_deg=1.0))
        pitched = HeadCamera(
            world, CameraConfig(renderer="tiny", pitch_deg=55.0, pitch_error_deg=1.0)
        )
        frame, same = tilted.render(ROBOT, 20.0), pitched.render(ROBOT)
        assert np.array_equal(frame.rgb, same.rgb)
        assert frame.true_camera.pitch == pytest.approx(math.radians(56.0))
        assert frame.believed_camera.pitch == pytest.approx(math.radians(55.0))
        assert not np.array_equal(frame.rgb, tilted.render(ROBOT).rgb)
        with pytest.raises(ValueError, match="tilt"):
            tilted.render(ROBOT, 60.0)


# --------------------------------------------------------------------------------------------
# ground map


def posed_walk(field: Field) -> list[Pose2D]:
    x0, y0 = field.start
    return [
        Pose2D(x0 + 0.3 * math.sin(i), float(y), -math.pi / 2 + turn)
        for i, y in enumerate(np.arange(y0, 0.8, -0.6))
        for turn in (-0.5, 0.5)
    ]


def map_of(
    field: Field, noise: float, seed: int, frames_out: list[object] | None = None
) -> GroundMap:
    ground = GroundMap.for_field(field)
    rng = np.random.default_rng(seed)
    config = PerceptionConfig(noise_sigma=noise, lighting_gain=0.9, lighting_offset=5.0)
    with FieldWorld(field) as world:
        camera = HeadCamera(world, CameraConfig(renderer="tiny"))
        for pose in posed_walk(field):
            frame = camera.render(pose)
            if frames_out is not None:
                frames_out.append(frame)
            ground.update(perceive(frame, pose, config, rng))
    return ground


@pytest.fixture(scope="module")
def default_map() -> tuple[GroundMap, list[object]]:
    frames: list[object] = []
    return map_of(default_field(), 8.0, 3, frames), frames


def test_accumulated_map_matches_the_field(default_map: tuple[GroundMap, list[object]]) -> None:
    ground, _ = default_map
    field = default_field()
    assert ground.iou(field) >= IOU_BOUND
    truth = field.rasterise(0.01)[0].astype(bool)
    seen = ground.seen()
    assert seen.mean() > 0.5
    # Nearly every true obstacle cell in the seen area is mapped (walls are remembered).
    mapped = ground.occupancy().astype(bool)
    assert np.count_nonzero(mapped & truth & seen) >= 0.9 * np.count_nonzero(truth & seen)
    # An empty map scores 0, a perfect one 1.
    assert GroundMap.for_field(field).iou(field) == 1.0  # nothing seen: nothing to compare


def test_same_seed_same_map(default_map: tuple[GroundMap, list[object]]) -> None:
    ground, frames = default_map
    field = default_field()
    again = GroundMap.for_field(field)
    rng = np.random.default_rng(3)
    config = PerceptionConfig(noise_sigma=8.0, lighting_gain=0.9, lighting_offset=5.0)
    for frame, pose in zip(frames, posed_walk(field)):
        again.update(perceive(frame, pose, config, rng))  # type: ignore[arg-type]
    np.testing.assert_array_equal(again.hits(), ground.hits())
    np.testing.assert_array_equal(again.seen(), ground.seen())
    other = GroundMap.for_field(field)
    rng = np.random.default_rng(4)
    for frame, pose in zip(frames, posed_walk(field)):
        other.update(perceive(frame, pose, config, rng))  # type: ignore[arg-type]
    assert not np.array_equal(other.hits(), ground.hits())  # the noise differs


def test_unseen_ground_policies_and_change_flag() -> None:
    field, _ = wall_at(1.5)
    frame = render_once(field)
    observation = perceive(frame, ROBOT)  # type: ignore[arg-type]
    free = GroundMap.for_field(field)
    cautious = GroundMap.for_field(field, unseen="obstacle", blind_radius_m=0.4)
    assert free.occupancy().sum() == 0
    before = cautious.occupancy(ROBOT)
    assert before.mean() > 0.95  # all unknown except the blind zone around the feet
    rows, cols = np.nonzero(before == 0)
    centres = np.column_stack([(cols + 0.5) * 0.01, (rows + 0.5) * 0.01])
    assert np.hypot(*(centres - [ROBOT.x, ROBOT.y]).T).max() <= 0.4 + 1e-9
    assert free.update(observation) is True
    assert free.update(observation) is False  # the same sighting again changes nothing
    assert cautious.update(observation) is True
    seen = cautious.seen()
    after = cautious.occupancy(ROBOT)
    assert np.array_equal(after[seen].astype(bool), free.occupancy()[seen].astype(bool))
    # The blind zone right in front of the feet is outside the footprint.
    row, col = round((ROBOT.y - 0.3) / 0.01), round(ROBOT.x / 0.01)
    assert not seen[row, col]
    assert seen[round((CAMERA_Y - 1.0) / 0.01), col]


def test_the_body_is_never_mapped() -> None:
    from hpso_cpp.walking.trial import WalkingSession

    field = corridor([])
    pose = Pose2D(1.75, 3.0, -math.pi / 2)
    with WalkingSession(field, visuals=True) as session:
        session.humanoid.pose([pose.x, pose.y], pose.heading, 0.25, 1.0)
        # Pitched steeply and placed behind the body's centre, the camera sees the body.
        config = CameraConfig(renderer="auto", pitch_deg=70.0, fov_deg=80.0, forward_m=-0.05)
        with HeadCamera(session, config) as camera:
            auto = camera.render(pose)
        tiny = HeadCamera(session, replace(config, renderer="tiny")).render(pose)
    assert tiny.renderer == "tiny"
    assert_body_not_mapped(field, pose, tiny)
    if auto.renderer == "egl":  # the mirrored body covers the same pixels
        assert_body_not_mapped(field, pose, auto)
        assert np.mean(auto.body_mask == tiny.body_mask) > 0.99


def assert_body_not_mapped(field: Field, pose: Pose2D, frame: Frame) -> None:
    assert frame.body_mask.mean() > 0.05
    # The body's colours are never an obstacle class ...
    classes = np.asarray(_core.segment_colours(frame.bgr).class_map)
    assert np.count_nonzero(classes[frame.body_mask]) <= 0.01 * frame.body_mask.sum()
    # ... and, masked, nothing of it reaches the map.
    ground = GroundMap.for_field(field)
    ground.update(
        perceive(frame, pose, PerceptionConfig(noise_sigma=20.0), np.random.default_rng(0))
    )
    assert ground.occupancy().sum() == 0


# --------------------------------------------------------------------------------------------
# renderers and bad input


def test_egl_or_its_fallback_sees_what_tiny_sees() -> None:
    field, y = wall_at(2.0)
    with FieldWorld(field, visuals=False) as world:
        forced = HeadCamera(world, CameraConfig(renderer="tiny"))
        assert forced.renderer == "tiny" and forced.egl_problem is None
        reference = forced.render(ROBOT)
        auto = HeadCamera(world, CameraConfig(renderer="auto"))
        frame = auto.render(ROBOT)
        assert frame.renderer == auto.renderer in ("egl", "tiny")
        if auto.renderer == "tiny":
            assert isinstance(auto.egl_problem, str)
            np.testing.assert_array_equal(frame.rgb, reference.rgb)
            with pytest.raises(RuntimeError):
                HeadCamera(world, CameraConfig(renderer="egl"))
        else:
            assert auto.egl_problem is None
            classes = [
                np.asarray(_core.segment_colours(f.bgr).class_map) for f in (frame, reference)
            ]
            assert np.mean(classes[0] == classes[1]) > 0.99
            walls = perceive(frame, ROBOT).contacts
            assert np.abs(walls[:, 1] - y).max() <= MAX_BOUND * 2.0
            # A newer camera takes EGL over; the older one goes on with TinyRenderer.
            newer = HeadCamera(world, CameraConfig(renderer="auto"))
            assert newer.renderer == "egl" and auto.renderer == "tiny"
            assert isinstance(auto.egl_problem, str)
            newer.close()
        auto.close()
        # The world itself still renders the same with TinyRenderer after all this.
        np.testing.assert_array_equal(forced.render(ROBOT).rgb, reference.rgb)
    assert reference.render_ms > 0.0 and reference.rgb.shape == (240, 320, 3)


@pytest.mark.parametrize(
    "kwargs, error",
    [
        ({"width": 0}, ValueError),
        ({"width": 320.0}, TypeError),
        ({"fov_deg": 180.0}, ValueError),
        ({"pitch_deg": 95.0}, ValueError),
        ({"height_m": -1.0}, ValueError),
        ({"near": 1.0, "far": 0.5}, ValueError),
        ({"renderer": "opengl"}, ValueError),
    ],
)
def test_bad_camera_config(kwargs: dict[str, object], error: type[Exception]) -> None:
    with pytest.raises(error):
        CameraConfig(**kwargs)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    "kwargs, error",
    [
        ({"noise_sigma": -1.0}, ValueError),
        ({"lighting_gain": 0.0}, ValueError),
        ({"max_range_m": 0.0}, ValueError),
        ({"min_run_fraction": 1.5}, ValueError),
        ({"obstacle_heights": {"tree": 1.0}}, ValueError),
        ({"noise_sigma": "loud"}, TypeError),
        ({"segmentation": "fira"}, TypeError),
    ],
)
def test_bad_perception_config(kwargs: dict[str, object], error: type[Exception]) -> None:
    with pytest.raises(error):
        PerceptionConfig(**kwargs)  # type: ignore[arg-type]


def test_bad_calls() -> None:
    field, _ = wall_at(1.0)
    frame = render_once(field)
    rgb_before: npt.NDArray[np.uint8] = frame.rgb.copy()  # type: ignore[attr-defined]
    with pytest.raises(ValueError):
        perceive(frame, ROBOT, PerceptionConfig(noise_sigma=5.0))  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        perceive("frame", ROBOT)  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        perceive(frame, (1.0, 2.0, 0.0))  # type: ignore[arg-type]
    perceive(frame, ROBOT, PerceptionConfig(noise_sigma=30.0), np.random.default_rng(1))  # type: ignore[arg-type]
    np.testing.assert_array_equal(frame.rgb, rgb_before)  # type: ignore[attr-defined]
    with pytest.raises(ValueError):
        GroundMap(0.0, 4.0)
    with pytest.raises(ValueError):
        GroundMap(3.5, 4.0, unseen="maybe")
    with pytest.raises(TypeError):
        GroundMap(3.5, 4.0, min_hits=1.5)  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        GroundMap(3.5, 4.0).update("seen")  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        GroundMap(3.5, 4.0).iou(field)  # 3.5 x 6 m field, 3.5 x 4 m map
    with pytest.raises(TypeError):
        HeadCamera("world")
    with FieldWorld(field, visuals=False) as world, pytest.raises(TypeError):
        HeadCamera(world, CameraConfig(renderer="tiny")).render((1.0, 2.0, 0.0))  # type: ignore[arg-type]
