"""``hpso validate MAP`` on bitmaps (images, ROS maps) with their obstacles as boxes, and
``--planner optimal``; the refusals of options validate cannot honour."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from conftest import VerdictProbe, random_map
from hpso_cpp import _core, fields
from hpso_cpp.cli import EXIT_NO_WAY, main
from hpso_cpp.commands.validate_map import START_SCAN
from hpso_cpp.problems import load_problem, make_problem
from hpso_cpp.walking.map_field import field_from_problem, merge_boxes


def _paint(boxes: list[tuple[int, int, int, int, int]], shape: tuple[int, int]) -> np.ndarray:
    painted = np.zeros(shape, dtype=np.int64)
    for col0, row0, col1, row1, value in boxes:
        assert np.all(painted[row0:row1, col0:col1] == 0)  # disjoint
        painted[row0:row1, col0:col1] = value
    return painted


@pytest.mark.parametrize("seed", range(4))
def test_boxes_cover_the_obstacle_pixels_exactly(seed: int) -> None:
    rng = np.random.default_rng(seed)
    kinds = random_map(rng, 60, 90, rects=10).astype(np.int64)
    kinds[kinds != 0] = rng.integers(1, 4, size=int(np.count_nonzero(kinds)))
    kinds[:20] = np.where(random_map(rng, 20, 90) != 0, 2, 0)  # a band of one kind
    boxes = merge_boxes(kinds)
    assert np.array_equal(_paint(boxes, kinds.shape), kinds)


def test_boxes_are_few_on_a_ros_map(shared_dir: Path) -> None:
    problem, _ = load_problem(shared_dir / "data/ros_maps/turtlebot3/map.yaml")
    bitmap = np.asarray(problem.map.bitmap)
    boxes = merge_boxes(bitmap)
    runs = int(np.count_nonzero(np.diff(bitmap.astype(np.int8), axis=1) == 1) + bitmap[:, 0].sum())
    assert np.array_equal(_paint(boxes, bitmap.shape) != 0, bitmap != 0)
    assert len(boxes) < runs / 2  # rows merged: well under one box per pixel run


def test_the_field_of_a_bitmap_problem_is_in_field_metres() -> None:
    bitmap = np.zeros((50, 40), dtype=np.uint8)
    bitmap[20:25, 5:30] = 1
    problem = make_problem(bitmap, (20.0, 45.0), (20.0, 3.0), safety_width=10.0, resolution=0.02)
    path = np.array([[20.0, 45.0], [35.0, 22.0], [20.0, 3.0]])
    field = field_from_problem(problem, path, name="test")
    assert (field.width, field.height) == pytest.approx((0.8, 1.0))
    assert field.safety_width_m == pytest.approx(0.2)
    assert field.start == pytest.approx((20.5 * 0.02, 45.5 * 0.02))
    (wall,) = field.obstacles
    assert wall.kind == "wall"
    assert wall.polygon.min(axis=0) == pytest.approx((0.1, 0.4))
    assert wall.polygon.max(axis=0) == pytest.approx((0.6, 0.5))
    (a, b) = np.asarray(field.finish)
    assert np.hypot(*(b - a)) == pytest.approx(0.2)  # a point finish: a line one width long
    assert (a + b) / 2 == pytest.approx((20.5 * 0.02, 3.5 * 0.02))


def _corridor_png(tmp_path: Path) -> Path:
    """A 2 m x 3 m PNG (1 cm/px): one wall across the middle with a gap on the left."""
    import cv2

    image = np.full((300, 200), 255, np.uint8)
    image[150:155, 80:200] = 0
    path = tmp_path / "corridor.png"
    cv2.imwrite(str(path), image)
    return path


ENDS = ["--pixels", "--start", "100", "270", "--finish", "0", "40", "199", "40"]


@pytest.mark.parametrize("planner", ["optimal", "h-pso"])
def test_validate_walks_a_plan_on_a_png(
    tmp_path: Path, planner: str, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("pybullet")
    out = tmp_path / "validate.json"
    argv = ["validate", str(_corridor_png(tmp_path)), *ENDS, "--planner", planner]
    argv += ["--trials", "2", "--workers", "1", "--seed", "3", "--no-progress"]
    code = main([*argv, "--json", str(out)])
    printed = capsys.readouterr().out
    record = json.loads(out.read_text())
    assert "boxes merged from the obstacle pixels" in printed
    assert record["plan"]["method"] == planner and record["plan"]["collision_free"]
    if planner != "optimal":
        assert record["plan"]["history"] is None  # validate plans without the history
    assert record["world_obstacles"] == 1
    assert record["walking"]["trials"] == 2
    assert code == (0 if record["walking"]["success_rate"] == 1.0 else 1)
    assert record["walking"]["success_rate"] == 1.0


@pytest.mark.parametrize("planner", [["--planner", "optimal"], ["--corridor", "--refine"]])
def test_validate_a_ros_map(shared_dir: Path, tmp_path: Path, planner: list[str]) -> None:
    pytest.importorskip("pybullet")
    out = tmp_path / "validate.json"
    yaml = shared_dir / "data/ros_maps/turtlebot3/map.yaml"
    # Pixels of the map (0.05 m/px): across the walled arena, between its pillars.
    argv = ["validate", str(yaml), "--pixels", "--start", "200", "220", "--finish", "200", "150"]
    # The kid's reach (0.09 m) and half a 5 cm cell's diagonal fit in the half width 0.15 m.
    argv += [*planner, "--safety-width", "0.3", "--preset", "kid", "--trials", "2"]
    code = main([*argv, "--workers", "1", "--seed", "1", "--no-progress", "--json", str(out)])
    record = json.loads(out.read_text())
    assert record["plan"]["collision_free"] and record["preset"] == "kid"
    assert 50 < record["world_obstacles"] < 300  # 147 456 pixels, a few hundred boxes
    assert record["walking"]["success_rate"] == 1.0 and code == 0


def test_validate_optimal_on_a_field(tmp_path: Path) -> None:
    pytest.importorskip("pybullet")
    out = tmp_path / "validate.json"
    argv = ["validate", "--planner", "optimal", "--trials", "1", "--workers", "1"]
    code = main([*argv, "--seed", "2", "--no-progress", "--json", str(out)])
    record = json.loads(out.read_text())
    assert record["plan"]["computed_on"] == "polygons" and record["plan"]["collision_free"]
    optimum = _core.field_shortest_path(fields.default_field().spec(), 0.01).length
    assert record["plan"]["length"] >= optimum - 1e-6  # at the raster's safe margin
    assert code == (0 if record["walking"]["success_rate"] == 1.0 else 1)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--vision", "--gif", "x.gif"], "--vision renders no pictures"),
        (["--vision", "--frames", "frames"], "--vision renders no pictures"),
        (["--gate", "crawl"], "does not crawl"),
        (["--start", "100", "400"], "a field carries its own start"),
        (["--vision", "--edge", "free"], "--edge free: the camera loop"),
        (["--vision", "--planner", "optimal"], "--planner optimal walks one exact"),
        (["--dynamics", "physics", "--margin", "0.1"], "--margin: the camera loop"),
    ],
)
def test_validate_refuses_what_it_cannot_honour(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["validate", *argv, "--trials", "1"]) == 2
    assert message in capsys.readouterr().err


def test_vision_on_a_bitmap_sees_its_boxes(tmp_path: Path) -> None:
    pytest.importorskip("pybullet")
    out = tmp_path / "vision.json"
    argv = ["validate", str(_corridor_png(tmp_path)), *ENDS, "--vision", "--trials", "1"]
    code = main([*argv, "--workers", "1", "--seed", "1", "--no-progress", "--json", str(out)])
    record = json.loads(out.read_text())
    assert record["source"].endswith("corridor.png") and record["world_obstacles"] == 1
    assert record["frame"]["resolution"] == 0.01
    truth, loop = record["rows"]
    assert truth["label"] == "ground-truth map" and truth["success_rate"] == 1.0
    # The head camera segments the boxes as walls: the loop's map holds the wall it passed,
    # seen from the start by the look round (so the first plan already goes round it).
    assert loop["label"] == "camera loop" and loop["trials"] == 1
    assert loop["map_iou"] > 0.3 and loop["success_rate"] == 1.0
    assert record["loop_config"]["start_scan"] == START_SCAN
    assert code == 0


def test_the_navigator_needs_a_fira_finish_line(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    argv = ["validate", str(_corridor_png(tmp_path)), *ENDS, "--vision", "--navigator"]
    assert main([*argv, "--trials", "1"]) == 2
    error = capsys.readouterr().err
    assert "navigator has no goal position" in error and "--vision without --navigator" in error


def test_plan_optimal_inside_walls_around_the_map(tmp_path: Path) -> None:
    import cv2

    image = np.full((120, 120), 255, np.uint8)
    image[:4], image[-4:], image[:, :4], image[:, -4:] = 0, 0, 0, 0  # one obstacle all round
    image[55:65, 30:90] = 0
    cv2.imwrite(str(tmp_path / "walled.png"), image)
    out = tmp_path / "plan.json"
    argv = [
        "plan",
        str(tmp_path / "walled.png"),
        "--method",
        "optimal",
        "--pixels",
        "--start",
        "60",
        "100",
    ]
    argv += ["--finish", "60", "20", "--safety-width", "0.1", "--json", str(out)]
    assert main(argv) == 0
    record = json.loads(out.read_text())
    assert record["collision_free"] and 80.0 < record["length"] < 120.0


def test_validate_leaves_the_users_resolution_as_given(monkeypatch: pytest.MonkeyPatch) -> None:
    from hpso_cpp.cli import build_parser
    from hpso_cpp.walking import batch

    seen: dict[str, object] = {}

    def record(field: object, **options: object) -> None:
        seen.update(options)
        raise KeyboardInterrupt  # stop before walking

    monkeypatch.setattr(batch, "validate_plan", record)
    args = build_parser().parse_args(["validate", "--trials", "1", "--no-progress"])
    with pytest.raises(KeyboardInterrupt):
        args.handler(args)
    assert seen["resolution"] == fields.DEFAULT_RESOLUTION
    assert args.resolution is None  # the default is the command's own, not written back


def test_validate_says_when_the_walk_past_a_point_goal_meets_an_obstacle(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("pybullet")
    import cv2

    image = np.full((300, 200), 255, np.uint8)
    image[20:30, 40:160] = 0  # a wall 0.31 m beyond the goal, straight ahead
    cv2.imwrite(str(tmp_path / "ahead.png"), image)
    out = tmp_path / "validate.json"
    argv = ["validate", str(tmp_path / "ahead.png"), "--pixels", "--start", "100", "270"]
    argv += ["--goal", "100", "60", "--trials", "1", "--workers", "1", "--seed", "1"]
    main([*argv, "--no-progress", "--json", str(out)])
    assert "comes within w/2 of an obstacle at (1.00" in capsys.readouterr().out
    past = json.loads(out.read_text())["past_the_goal"]
    assert past["clear"] is False and 0.3 < past["length_m"] < 0.4
    # The first point of the stretch within w/2 (0.2 m) of the wall, whose lowest cells are
    # centred at y = 2.705 m.
    assert past["obstacle_near_m"] == pytest.approx([1.005, 2.51], abs=0.01)
    # A goal with room beyond it, and a finish line, say nothing.
    argv[argv.index("60")] = "120"
    main([*argv, "--no-progress", "--json", str(out)])
    assert "note:" not in capsys.readouterr().out
    assert json.loads(out.read_text())["past_the_goal"]["clear"] is True
    main(["validate", str(_corridor_png(tmp_path)), *ENDS, *argv[9:], "--json", str(out)])
    assert json.loads(out.read_text())["past_the_goal"] is None


def test_validate_plans_a_field_with_a_margin_and_walks_its_polygons(tmp_path: Path) -> None:
    pytest.importorskip("pybullet")
    out = tmp_path / "validate.json"
    argv = ["validate", "--margin", "0.05", "--trials", "1", "--workers", "1", "--seed", "1"]
    main([*argv, "--no-progress", "--json", str(out)])
    record = json.loads(out.read_text())
    width = fields.default_field().safety_width_m
    assert record["safety_width_m"] == pytest.approx(width + 0.1) and record["margin_m"] == 0.05
    assert record["world_obstacles"] == len(fields.default_field().obstacles)
    assert record["field"] == fields.default_field().name


def test_the_loop_stops_re_planning_only_alongside_a_short_finish_line() -> None:
    from hpso_cpp.walking.loop import _at_finish, _signed_to_finish

    field = fields.default_field()  # a FIRA finish line spans the field: the old rule
    xs, ys = np.meshgrid(np.linspace(0, field.width, 15), np.linspace(0, field.height, 20))
    for point in np.column_stack([xs.ravel(), ys.ravel()]):
        assert _at_finish(field, point, 0.2) == (_signed_to_finish(field, point) <= 0.2)
    # The line through a bitmap's goal point, one safety width long, across the last segment.
    problem = make_problem(np.zeros((300, 200), np.uint8), start=(100, 270), finish=(100, 60))
    short = field_from_problem(problem, np.array([[100.0, 270.0], [100.0, 60.0]]), name="m")
    goal = np.array([1.005, 0.605])  # field metres, y down
    assert _at_finish(short, goal, 0.2) and _at_finish(short, goal + [0.1, -0.3], 0.2)
    assert not _at_finish(short, goal + [0.0, 0.5], 0.2)  # before the line
    assert not _at_finish(short, goal + [0.8, -0.3], 0.2)  # beyond its extension, aside


def test_the_camera_maps_no_wall_on_a_ros_maps_goal(shared_dir: Path) -> None:
    """The first picture of the sandbox's second pair: a pillar's leaning edge, with the walls
    of the map's unknown cells behind it, gave a wall contact on the (free) goal, so that the
    loop's every plan found no way to it and it walked straight into the pillar."""
    pytest.importorskip("pybullet")
    from hpso_cpp.experiments import world_maps
    from hpso_cpp.walking import Pose2D
    from hpso_cpp.walking.camera import CameraConfig, HeadCamera
    from hpso_cpp.walking.perception import PerceptionConfig, perceive
    from hpso_cpp.walking.world import FieldWorld

    start, goal = world_maps.ROS_PAIRS["nav2/tb3_sandbox.yaml"][1]
    loaded = world_maps.request(shared_dir / "data/ros_maps/nav2/tb3_sandbox.yaml", start, goal)
    problem = loaded.problem
    ends = np.vstack([np.ravel(problem.start.a), np.ravel(problem.finish.a)])
    field = field_from_problem(problem, ends, name="sandbox")
    goal_m = np.mean(field.finish, axis=0)
    with FieldWorld(field, visuals=False) as world:
        camera = HeadCamera(world, CameraConfig(renderer="tiny", height_m=1.116))
        pose = Pose2D(field.start[0], field.start[1], 1.426)  # facing the goal's finish line
        observation = perceive(camera.render(pose), pose, PerceptionConfig())
    assert len(observation.contacts) > 100  # the pillars and walls in view are seen
    assert np.hypot(*(observation.contacts - goal_m).T).min() > 0.2


def test_validate_plans_on_the_context_that_gave_the_verdict(
    tmp_path: Path, verdict_probe: VerdictProbe, capsys: pytest.CaptureFixture[str]
) -> None:
    """hpso validate checks the way once, on the context its plan then runs on; a refused
    request never computes the potential field."""
    contexts = verdict_probe.contexts
    bitmap = np.zeros((40, 30), np.uint8)
    bitmap[20:22, :] = 1
    np.save(tmp_path / "wall.npy", bitmap)
    argv = ["validate", str(tmp_path / "wall.npy"), "--seed", "2"]
    argv += ["--safety-width", "0.04", "--start", "0.15", "0.05", "--goal", "0.15", "0.35"]
    argv += ["--trials", "1", "--workers", "1", "--no-progress"]
    assert main(argv) == EXIT_NO_WAY
    assert "no way: no collision-free path joins the start" in capsys.readouterr().err
    assert len(contexts) == 1 and contexts[0].reachability == _core.Reach.APART
    assert not contexts[0].field_computed
    assert verdict_probe.bare_verdicts == []
    pytest.importorskip("pybullet")
    bitmap[20:22, 10:18] = 0  # a gap: the request passes, and the plan runs on its context
    np.save(tmp_path / "wall.npy", bitmap)
    assert main(argv) in (0, 1)
    assert len(contexts) == 2 and contexts[1].field_computed
    assert verdict_probe.bare_verdicts == []
