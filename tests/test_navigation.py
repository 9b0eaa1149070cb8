"""The robot-frame navigator: import without the simulator, the local map under odometry,
finish-line detection, bad images, bad input, the IMU model, and simulated trials (replay,
crossing by heading, the referee)."""

from __future__ import annotations

import math
import subprocess
import sys
from dataclasses import replace

import numpy as np
import pytest

from hpso_cpp.fields import Field, FieldObstacle
from hpso_cpp.navigation import (
    CameraModel,
    Command,
    LocalMap,
    LocalMapConfig,
    Navigator,
    NavigatorConfig,
    fit_line,
)
from hpso_cpp.walking.imu import ImuConfig, YawGyro

START = (1.0, 2.8)
FINISH = ((0.0, 0.4), (2.0, 0.4))


def small_field(*obstacles: FieldObstacle, safety_width: float = 0.40) -> Field:
    """A 2 m x 3 m field: start at the bottom, finish line 0.4 m below the top."""
    return Field("nav-test", 2.0, 3.0, START, FINISH, safety_width, tuple(obstacles))


def box(kind: str, x0: float, y0: float, x1: float, y1: float) -> FieldObstacle:
    return FieldObstacle(kind, [[x0, y0], [x1, y0], [x1, y1], [x0, y1]])


def test_imports_without_pybullet_and_matplotlib() -> None:
    code = (
        "import sys\n"
        "sys.modules['pybullet'] = None\n"
        "sys.modules['matplotlib'] = None\n"
        "import hpso_cpp.navigation as n\n"
        "nav = n.Navigator('kid')\n"
        "print(type(nav).__name__)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "Navigator"


# --------------------------------------------------------------------------------------------
# the local map under odometry


def _wall_face(length: float = 1.0) -> np.ndarray:
    """Points of a wall face 1.5 m ahead, across the robot's path, robot frame."""
    y = np.linspace(-length / 2, length / 2, 51)
    return np.column_stack([np.full_like(y, 1.5), y])


def _in_frame(world_points: np.ndarray, x: float, y: float, yaw: float) -> np.ndarray:
    """World points seen from a robot at (x, y, yaw) (all robot-frame conventions)."""
    c, s = math.cos(yaw), math.sin(yaw)
    d = world_points - np.array([x, y])
    return np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]])


def test_local_map_keeps_a_wall_in_place_under_odometry() -> None:
    wall = _wall_face()
    local = LocalMap(LocalMapConfig(merge_m=1e-6))
    local.add(wall, np.ones(len(wall), dtype=np.uint8), np.zeros((0, 2)), 0.0)
    x = y = yaw = 0.0
    for _ in range(10):  # 1 m straight ahead in 10 steps
        local.move(0.1, 0.0, 0.0)
        x += 0.1
    for _ in range(9):  # then 90 degrees to the left in place
        local.move(0.0, 0.0, math.radians(10.0))
        yaw += math.radians(10.0)
    truth = _in_frame(wall, x, y, yaw)
    error = np.hypot(*(local.points - truth).T)
    assert error.max() <= 0.02
    # the wall now lies to the robot's right, 0.5 m away
    assert np.allclose(local.points[:, 1], -0.5, atol=0.02)


def test_local_map_forgets_by_distance_and_time() -> None:
    local = LocalMap(LocalMapConfig(memory_m=1.0, memory_s=5.0))
    wall = _wall_face()
    local.add(wall, np.ones(len(wall), dtype=np.uint8), np.zeros((0, 2)), 0.0)
    local.move(0.6, 0.0, 0.0)
    local.add(np.zeros((0, 2)), np.zeros(0, dtype=np.uint8), np.zeros((0, 2)), 1.0)
    assert len(local.points) == len(wall)
    local.move(0.6, 0.0, 0.0)
    local.add(np.zeros((0, 2)), np.zeros(0, dtype=np.uint8), np.zeros((0, 2)), 2.0)
    assert len(local.points) == 0
    local.add(wall, np.ones(len(wall), dtype=np.uint8), np.zeros((0, 2)), 3.0)
    local.add(np.zeros((0, 2)), np.zeros(0, dtype=np.uint8), np.zeros((0, 2)), 9.0)
    assert len(local.points) == 0


def test_local_map_clears_points_in_view_that_are_not_seen_again() -> None:
    local = LocalMap()
    ghost = np.array([[1.0, 0.0]])
    local.add(ghost, np.ones(1, dtype=np.uint8), np.zeros((0, 2)), 0.0)
    view = np.array([[0.5, -1.0], [2.0, -1.0], [2.0, 1.0], [0.5, 1.0]])
    local.add(np.zeros((0, 2)), np.zeros(0, dtype=np.uint8), view, 0.1)
    assert len(local.points) == 0


def test_fit_line_rejects_blobs_and_fits_lines() -> None:
    rng = np.random.default_rng(0)
    x = rng.uniform(-1, 1, 200)
    line = np.column_stack([x, 2.0 + 0.01 * rng.standard_normal(200)])
    fit = fit_line(line, 40, 0.4, 0.06)
    assert fit is not None
    normal, centre = fit
    assert abs(abs(normal[1]) - 1.0) < 1e-3
    assert abs(centre[1] - 2.0) < 0.01
    blob = rng.normal(0.0, 0.3, (200, 2))
    assert fit_line(blob, 40, 0.4, 0.06) is None
    assert fit_line(line[:10], 40, 0.4, 0.06) is None


# --------------------------------------------------------------------------------------------
# bad images and bad input


def _textured(rng: np.random.Generator, model: CameraModel) -> np.ndarray:
    image = np.zeros((model.height, model.width, 3), dtype=np.uint8)
    image[:] = (40, 140, 40)
    image += rng.integers(0, 10, image.shape, dtype=np.uint8)
    return image


@pytest.mark.parametrize("level", ["blank", "black", "white"])
def test_bad_images_stop_and_never_walk(level: str) -> None:
    navigator = Navigator("adult")
    model = navigator.camera
    good = _textured(np.random.default_rng(1), model)
    command, _ = navigator.tick(good, 0.0, (0.0, 0.0, 0.0), 0.0)
    assert command.kind == "look"  # the floor ahead of the feet first
    command, _ = navigator.tick(good, 0.0, (0.0, 0.0, 0.0), 0.3, head_pitch=command.head_pitch)
    assert command.kind == "walk"  # an empty green field: walk towards the finish
    value = {"blank": 128, "black": 0, "white": 255}[level]
    bad = np.full((model.height, model.width, 3), value, dtype=np.uint8)
    for tick in range(1, 4):
        command, debug = navigator.tick(bad, 0.0, (0.05, 0.0, 0.0), 0.6 * tick)
        assert command.kind in ("stop", "turn_in_place")
        assert command.forward == 0.0 and command.lateral == 0.0
        assert command.reason == "bad_image"
        assert debug.note == "bad_image"


def test_the_navigator_looks_down_before_the_first_step_and_after_turning() -> None:
    navigator = Navigator("adult")
    rng = np.random.default_rng(3)
    model = navigator.camera
    tilt = math.radians(navigator.config.look_down_deg or 0.0)
    assert tilt > 0.0
    command, debug = navigator.tick(_textured(rng, model), 0.0)
    assert command.kind == "look" and command.head_pitch == pytest.approx(tilt)
    assert (command.forward, command.lateral, command.turn) == (0.0, 0.0, 0.0)
    assert "look down" in debug.note
    command, _ = navigator.tick(_textured(rng, model), 0.0, timestamp=0.6, head_pitch=tilt)
    assert command.kind == "walk" and command.head_pitch == 0.0
    # a level frame does not count as a look: with the IMU turned by 90 degrees the robot
    # turns in place back towards the finish, then looks down again before it walks on
    yaw, kinds = math.pi / 2, []
    odometry = (command.forward, command.lateral, 0.0)
    for tick in range(2, 12):
        command, _ = navigator.tick(_textured(rng, model), yaw, odometry, 0.6 * tick)
        kinds.append(command.kind)
        if command.kind != "turn_in_place":
            break
        yaw += command.turn
        odometry = (0.0, 0.0, command.turn)
    assert kinds[0] == "turn_in_place" and kinds[-1] == "look", kinds
    # never, when switched off
    quiet = Navigator("adult", config=NavigatorConfig(look_down_deg=None))
    assert quiet.tick(_textured(rng, model), 0.0)[0].kind == "walk"
    with pytest.raises(ValueError, match="look_down_deg"):
        NavigatorConfig(look_down_deg=95.0)
    with pytest.raises(ValueError, match="look_turn_deg"):
        NavigatorConfig(look_turn_deg=0.0)


def test_bad_input_raises_clear_errors() -> None:
    navigator = Navigator("kid")
    model = navigator.camera
    with pytest.raises(ValueError, match="shape"):
        navigator.tick(np.zeros((10, 10, 3), np.uint8), 0.0)
    with pytest.raises(TypeError, match="uint8"):
        navigator.tick(np.zeros((model.height, model.width, 3), np.float32), 0.0)
    good = _textured(np.random.default_rng(2), model)
    navigator.tick(good, 0.0, timestamp=1.0)
    with pytest.raises(ValueError, match="timestamp"):
        navigator.tick(good, 0.0, timestamp=0.5)
    with pytest.raises(TypeError):
        navigator.tick(good, "north", timestamp=2.0)  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        Navigator("adult", safety_width=-1.0)
    with pytest.raises(ValueError):
        Navigator("giant")
    with pytest.raises(ValueError):
        NavigatorConfig(replan_every=0)
    with pytest.raises(ValueError):
        CameraModel(pixel_convention="corner")
    with pytest.raises(ValueError, match="self_mask"):
        CameraModel(self_mask=np.zeros((2, 2), dtype=bool))


def test_command_step_points_right_in_the_field_frame() -> None:
    step = Command("walk", 0.1, 0.02, 0.1).step()
    assert (step.forward, step.side, step.turn) == (0.1, -0.02, -0.1)


# --------------------------------------------------------------------------------------------
# the IMU model


def test_gyro_is_seeded_and_drifts_as_configured() -> None:
    def run(seed: int, config: ImuConfig) -> float:
        gyro = YawGyro(config, np.random.default_rng(seed), 0.0)
        for _ in range(300):  # 180 s of steps
            gyro.update(0.01, 0.6)
        return gyro.yaw - 3.0

    assert run(3, ImuConfig()) == run(3, ImuConfig())
    assert run(3, ImuConfig(0.0, 0.0)) == pytest.approx(0.0, abs=1e-12)
    errors = np.array([run(seed, ImuConfig(bias_deg_per_hour=0.0)) for seed in range(200)])
    # angle random walk: 0.014 deg/s/sqrt(Hz) over 180 s gives 0.19 deg
    expected = math.radians(0.014) * math.sqrt(180.0)
    assert np.std(errors) == pytest.approx(expected, rel=0.2)
    with pytest.raises(ValueError):
        ImuConfig(noise_density=-1.0)


# --------------------------------------------------------------------------------------------
# rendered frames and simulated trials


pybullet = pytest.importorskip("pybullet")

from hpso_cpp.navigation.camera import observe  # noqa: E402
from hpso_cpp.walking.camera import CameraConfig, HeadCamera  # noqa: E402
from hpso_cpp.walking.gait import Pose2D  # noqa: E402
from hpso_cpp.walking.navigator_loop import (  # noqa: E402
    NavigatorTrialConfig,
    run_navigator_trial,
)
from hpso_cpp.walking.perception import PerceptionConfig  # noqa: E402
from hpso_cpp.walking.trial import WalkingSession  # noqa: E402


@pytest.fixture(scope="module")
def empty_session():
    with WalkingSession(small_field(), "adult", visuals=True) as session:
        yield session


def _frame(session: WalkingSession, pose: Pose2D, pitch_deg: float):  # type: ignore[no-untyped-def]
    humanoid = session.humanoid
    humanoid.pose(
        (pose.x, pose.y), pose.heading, humanoid.cycle.step_start_phase,
        float(humanoid.amplitudes([0.0])[0]),
    )  # fmt: skip
    config = CameraConfig(height_m=0.93 * humanoid.height, pitch_deg=pitch_deg, renderer="tiny")
    with HeadCamera(session, config) as camera:
        return camera.render(pose), camera.config


@pytest.mark.parametrize("distance", [0.5, 1.0, 2.0, 3.0])
def test_finish_line_detected_at_half_a_metre_to_three(empty_session, distance: float) -> None:
    # the finish line is at y = 0.4; face it (heading -pi/2 in the field frame) from below
    pitch = 55.0 if distance < 0.8 else 35.0  # the head tilts down to see the line at its feet
    pose = Pose2D(1.0, 0.4 + distance, -math.pi / 2)
    frame, config = _frame(empty_session, pose, pitch)
    model = CameraModel.from_config(config, self_mask=frame.body_mask)
    view = observe(frame.bgr, model, PerceptionConfig())
    fit = fit_line(view.finish_points, 40, 0.4, 0.06)
    assert fit is not None
    normal, centre = fit
    normal = normal if normal[0] > 0 else -normal
    offset = float(normal @ centre)
    assert abs(normal[1]) < math.sin(math.radians(3.0))
    assert offset == pytest.approx(distance, abs=max(0.03, 0.03 * distance))


def test_a_seen_wall_stays_in_place_after_walking_and_turning() -> None:
    wall = box("wall", 0.6, 1.25, 1.4, 1.30)
    field = small_field(wall)
    with WalkingSession(field, "adult", visuals=True) as session:
        pose = Pose2D(1.0, 2.8, -math.pi / 2)
        frame, config = _frame(session, pose, 35.0)
    model = CameraModel.from_config(config, self_mask=frame.body_mask)
    view = observe(frame.bgr, model, PerceptionConfig())
    walls = view.points[view.classes == 1]
    # the wall's near face, y = 1.30 in the field, is 1.5 m ahead of the robot
    contacts = np.unique(walls[np.abs(walls[:, 0] - 1.5) < 0.1], axis=0)
    assert len(contacts) > 50
    local = LocalMap(LocalMapConfig(merge_m=1e-6))
    local.add(contacts, np.ones(len(contacts), np.uint8), np.zeros((0, 2)), 0.0)
    for _ in range(10):
        local.move(0.1, 0.0, 0.0)
    for _ in range(9):
        local.move(0.0, 0.0, math.radians(10.0))
    truth = _in_frame(contacts, 1.0, 0.0, math.pi / 2)
    # each contact is where the world has it (within 2 cm), seen from the new pose
    assert np.hypot(*(local.points - truth).T).max() <= 0.02
    # and where the wall truly is: it fills y = -0.55 .. -0.50 on the robot's right now
    outside = np.maximum(0.0, np.abs(local.points[:, 1] + 0.525) - 0.025)
    assert np.median(outside) <= 0.02


def _quick(**changes: object) -> NavigatorTrialConfig:
    options: dict[str, object] = {
        "navigator": NavigatorConfig(local_map=LocalMapConfig(resolution=0.03)),
        "time_limit": 60.0,
    }
    options.update(changes)
    return NavigatorTrialConfig(**options)  # type: ignore[arg-type]


def test_a_trial_replays_bit_identically_from_its_seed() -> None:
    field = small_field(box("wall", 0.55, 1.5, 1.3, 1.55))
    config = _quick(noise_sigma=8.0, lighting_gain=0.8, pitch_error_deg=1.0)
    with WalkingSession(field, "adult", visuals=True) as session:
        first = run_navigator_trial(session, config, seed=7)
        second = run_navigator_trial(session, config, seed=7)
    assert first.trial.to_dict(True) == second.trial.to_dict(True)
    assert first.status == second.status and first.plans == second.plans
    assert first.ticks == second.ticks > 5


def test_the_finish_is_crossed_by_heading_when_the_line_is_never_seen(empty_session) -> None:
    blind = NavigatorConfig(local_map=LocalMapConfig(resolution=0.03), finish_min_points=10**9)
    # with image noise: a noise-free render of the plain floor beyond the field is a constant
    # image, which the navigator takes for a failed camera (and stops)
    config = _quick(navigator=blind, noise_sigma=8.0, lighting_gain=0.8)
    result = run_navigator_trial(empty_session, config, seed=3)
    assert not result.finish_seen
    assert result.status == "crossed"
    assert result.success, result.trial.detail


def test_a_noise_free_view_of_the_floor_beyond_the_field_does_not_stop_short_of_the_line(
    empty_session,
) -> None:
    # Without image noise the last frames before the finish line show only the plain floor
    # beyond the field, a constant image. With the line tracked and nearer than the camera's
    # blind zone, the navigator keeps to its path instead of stopping as for a failed camera.
    result = run_navigator_trial(empty_session, _quick(keep_ticks=True), seed=3)
    assert result.finish_seen
    assert any("blind zone: on the path" in t.debug.note for t in result.debug)
    assert result.success, result.trial.detail


def test_the_referee_catches_a_clipped_wall() -> None:
    # a planner told the robot is 4 cm wide walks past the wall's corner with the body's
    # 19 cm reach: the referee must see the contact whatever the navigator believes
    wall = box("wall", 1.04, 1.4, 1.9, 1.45)
    field = small_field(wall, safety_width=0.04)
    result = run_navigator_trial(field, _quick(imu=None), preset="adult", seed=1)
    assert result.reason == "contact", result.trial.detail


def test_a_wall_in_the_blind_zone_at_the_start_is_seen_by_looking_down() -> None:
    # 0.35-0.40 m ahead of the start: below the image's bottom edge at the mounting pitch
    # (the adult camera's floor view begins about 0.6 m ahead), so a level frame never shows it
    field = small_field(box("wall", 0.85, 2.40, 1.35, 2.45))
    looking = _quick(noise_sigma=8.0, lighting_gain=0.8, keep_ticks=True)
    with WalkingSession(field, "adult", visuals=True) as session:
        first = run_navigator_trial(session, looking, seed=3)
        level = NavigatorConfig(local_map=LocalMapConfig(resolution=0.03), look_down_deg=None)
        blind = run_navigator_trial(session, replace(looking, navigator=level), seed=3)
    assert first.debug[0].debug.note.startswith("look down")
    assert first.debug[1].head_pitch > 0.0 and first.debug[1].true_pose == first.debug[0].true_pose
    assert first.success, first.trial.detail
    assert blind.reason == "contact", blind.trial.detail


def test_a_wall_across_the_field_gives_no_way_without_a_touch() -> None:
    field = small_field(box("wall", 0.0, 1.5, 2.0, 1.55))
    config = _quick(noise_sigma=8.0, lighting_gain=0.8)
    result = run_navigator_trial(field, config, preset="adult", seed=2)
    assert result.status == "no_way"
    assert result.trial.contact is None and result.reason != "contact"


def _wall_map(nav: Navigator, gap_m: float | None) -> object:
    """The navigator's planning map with a wall 0.5 m ahead across the whole map, open in a
    gap ``gap_m`` wide straight ahead (None: closed), as the tick frames it."""
    from hpso_cpp import _core

    g = nav.map.geometry
    occupancy = np.zeros((g.rows, g.cols), dtype=np.uint8)
    col = int(round(g.to_grid(np.array([0.5, 0.0]))[0]))
    occupancy[:, col : col + 3] = 1
    if gap_m is not None:
        ends = g.to_grid(np.array([[0.5, gap_m / 2], [0.5, -gap_m / 2]]))
        high, low = (int(round(v)) for v in ends[:, 1])
        occupancy[high + 1 : low, col : col + 3] = 0
    occupancy[[0, -1], :] = 1
    occupancy[:, [0, -1]] = 1
    return _core.ObstacleMap(occupancy, g.resolution)


def test_a_gap_open_only_at_the_plain_safety_width_is_planned_through() -> None:
    # kid: safety width 0.25 m, planning width 0.33 m; a 0.29 m gap is open only without
    # the margin
    nav = Navigator("kid")
    assert nav.plan_widths() == pytest.approx((0.33, 0.25))
    note = nav._replan(_wall_map(nav, 0.29), "initial")
    assert "narrower width 0.25" in note
    path = nav._current_robot_path()
    assert path is not None and path[-1, 0] > 0.6  # through the wall's gap
    at_wall = path[np.argmin(np.abs(path[:, 0] - 0.5))]
    assert abs(at_wall[1]) < 0.1
    # without the second try the same map has no corridor
    strict = Navigator("kid", config=NavigatorConfig(fallback_margin_m=None))
    assert strict.plan_widths() == pytest.approx((0.33,))
    assert strict._replan(_wall_map(strict, 0.29), "initial") == "no corridor open"


def test_a_closed_wall_still_gives_no_way_with_the_narrower_try() -> None:
    nav = Navigator("kid")
    closed = _wall_map(nav, None)
    for _ in range(nav.config.no_way_plans):
        assert nav._replan(closed, "no_path") == "no corridor open"
    assert nav._no_way
    # a gap narrower than the plain safety width stays closed too
    narrow = Navigator("kid")
    assert narrow._replan(_wall_map(narrow, 0.20), "initial") == "no corridor open"
    with pytest.raises(ValueError, match="fallback_margin_m"):
        NavigatorConfig(fallback_margin_m=0.05)


def test_cli_validate_navigator(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    import json

    from hpso_cpp.cli import main

    path = tmp_path / "field.json"
    path.write_text(json.dumps(small_field().to_dict()))
    out = tmp_path / "nav.json"
    gif = tmp_path / "view.gif"
    status = main(
        [
            "validate", str(path), "--vision", "--navigator", "--trials", "1",
            "--modes", "navigator", "--workers", "1", "--no-progress", "--seed", "4",
            "--noise", "8", "--json", str(out), "--gif", str(gif), "--min-success", "0",
        ]
    )  # fmt: skip
    printed = capsys.readouterr().out
    assert status == 0
    assert "navigator: " in printed and "/1 trials succeeded" in printed
    assert json.loads(out.read_text())["navigator"]["trials"][0]["seed"] == 4
    assert gif.stat().st_size > 0
    assert main(["validate", "--vision", "--navigator", "--modes", "bogus"]) == 2
