"""Maps in their world frame: the pixel/metre conversion, start and goal in metres, the checks
before planning, the rule beyond the map's edge and the safety margin, on the ROS maps of the
shared data and a drawn PNG whose walls run into its border."""

from __future__ import annotations

import json
import math
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

import hpso_cpp as h
from hpso_cpp import _core, planning, problems
from hpso_cpp.cli import EXIT_NO_WAY, main
from hpso_cpp.experiments import world_maps
from hpso_cpp.fields import default_field
from hpso_cpp.frames import MapFrame
from hpso_cpp.problems import MapProblem
from hpso_cpp.reachability import NoWay, RequestError, check_request

DATA = Path(__file__).parent / "data"
#: A drawn 4 x 3 m map at 1 cm/px: walls run from the left, right, top and bottom borders.
WALLS_PNG = DATA / "walls_to_border.png"

#: The headline planner of the benchmarks.
HEADLINE = h.PlannerConfig(corridor_seed=True, corridor_spread=5.0, refine=True, stall_iterations=5)

ROS_PAIRS, PNG_PAIRS = world_maps.ROS_PAIRS, world_maps.PNG_PAIRS


def _request(path: Path, start: tuple[float, float], goal: tuple[float, float]) -> MapProblem:
    return world_maps.request(path, start, goal)


# --------------------------------------------------------------------------------------------
# the conversion


def test_cell_centres_follow_the_ros_convention() -> None:
    frame = MapFrame(0.05, 4, 6, (-10.0, -2.0, 0.0))
    # The lower-left cell (column 0, bottom row) is centred half a cell from the origin.
    np.testing.assert_allclose(frame.to_world([0.0, 3.0]), [-9.975, -1.975])
    np.testing.assert_allclose(frame.to_world([5.0, 0.0]), [-10 + 5.5 * 0.05, -2 + 3.5 * 0.05])
    assert frame.bounds() == pytest.approx((-10.0, -9.7, -2.0, -1.8))
    rng = np.random.default_rng(4)
    pixels = rng.uniform(-3, 9, size=(20, 2))
    for yaw in (0.0, 0.7, -2.5):
        turned = MapFrame(0.05, 4, 6, (1.0, 2.0, yaw))
        np.testing.assert_allclose(turned.to_pixels(turned.to_world(pixels)), pixels, atol=1e-9)
    # A quarter turn: the map's x axis points along the world's y.
    quarter = MapFrame(1.0, 2, 2, (0.0, 0.0, math.pi / 2))
    np.testing.assert_allclose(quarter.to_world([0.0, 1.0]), [-0.5, 0.5], atol=1e-12)
    assert frame.cell((-9.975, -1.975)) == (0, 3) and not frame.contains((0.0, 0.0))
    with pytest.raises(ValueError, match="height"):
        MapFrame(0.05, 0, 6)
    with pytest.raises(ValueError, match="origin"):
        MapFrame(0.05, 4, 6, (0.0, math.nan, 0.0))


def test_field_coordinates_turn_y_up() -> None:
    field = default_field()
    frame = MapFrame.of_field(field, 0.01)
    # The field's start (1.75, 4.4), 4.4 m below its top edge, lies 0.25 m above the bottom.
    np.testing.assert_allclose(frame.field_to_world(field.start), [1.75, 0.25], atol=1e-12)
    np.testing.assert_allclose(frame.world_to_field([1.75, 0.25]), field.start, atol=1e-12)
    problem = h.default_problem()
    np.testing.assert_allclose(frame.to_world(problem.start.a), [1.75, 0.25], atol=1e-12)


def test_plan_json_and_validate_json_give_the_same_metres(tmp_path: Path) -> None:
    pytest.importorskip("pybullet")
    plan_json, validate_json = tmp_path / "plan.json", tmp_path / "validate.json"
    assert main(["plan", "--seed", "3", "--json", str(plan_json), "-q"]) == 0
    argv = ["validate", "--seed", "3", "--trials", "1", "--workers", "1", "--no-progress"]
    assert main([*argv, "--json", str(validate_json), "-q"]) in (0, 1)
    planned = json.loads(plan_json.read_text())
    validated = json.loads(validate_json.read_text())
    np.testing.assert_array_equal(planned["path"], validated["plan"]["path"])  # one plan
    np.testing.assert_allclose(planned["path_m"], validated["path_m"], atol=1e-12)
    np.testing.assert_allclose(planned["path_m"], validated["plan"]["path_m"], atol=1e-12)
    assert planned["frame"] == validated["frame"]
    # The start (1.75, 4.4) of the field description, 0.25 m above the map's bottom edge.
    np.testing.assert_allclose(planned["path_m"][0], [1.75, 0.25], atol=1e-12)


# --------------------------------------------------------------------------------------------
# the ROS maps and the drawn PNG


@pytest.mark.parametrize("name", sorted(ROS_PAIRS))
def test_headline_planner_plans_every_ros_pair_onto_free_cells(shared_dir: Path, name: str) -> None:
    yaml_path = shared_dir / "data" / "ros_maps" / name
    if not yaml_path.is_file():
        pytest.skip(f"{yaml_path} is absent")
    # The check reads the map again without the package: the YAML's origin and resolution
    # and the image's grey levels, map_server's trinary classification.
    meta = yaml.safe_load(yaml_path.read_text())
    x0, y0, _ = meta["origin"]
    resolution = float(meta["resolution"])
    image = cv2.imread(str(yaml_path.parent / meta["image"]), cv2.IMREAD_GRAYSCALE)
    free = (255.0 - image) / 255.0 < float(meta["free_thresh"])
    rows = image.shape[0]
    for start, goal in ROS_PAIRS[name]:
        request = _request(yaml_path, start, goal)
        check_request(request.problem, request.frame, unknown=request.unknown)
        result = planning.plan(planning.context(request.problem), HEADLINE, "h-pso", 1)
        assert result.collision_free, (name, start, goal)
        path_m = request.frame.to_world(result.path)
        np.testing.assert_allclose(path_m[0], start, atol=1e-9)
        np.testing.assert_allclose(path_m[-1], goal, atol=1e-9)
        # Every vertex, and every point every half cell along the path, on a free cell.
        for a, b in zip(path_m[:-1], path_m[1:]):
            steps = max(1, int(np.ceil(np.linalg.norm(b - a) / (0.5 * resolution))))
            for t in np.linspace(0.0, 1.0, steps + 1):
                x, y = a + t * (b - a)
                col = int(math.floor((x - x0) / resolution))
                row = rows - 1 - int(math.floor((y - y0) / resolution))
                assert free[row, col], (name, start, goal, (x, y))


@pytest.mark.parametrize(("start", "goal"), PNG_PAIRS)
def test_headline_planner_plans_across_the_drawn_map(
    start: tuple[float, float], goal: tuple[float, float]
) -> None:
    request = _request(WALLS_PNG, start, goal)
    check_request(request.problem, request.frame)
    result = planning.plan(planning.context(request.problem), HEADLINE, "h-pso", 1)
    assert result.collision_free
    # Nothing of the band crosses the border: every vertex w/2 inside it.
    r = 0.5 * request.problem.safety_width
    height, width = request.problem.map.shape
    path = result.path
    assert (path[:, 0] > r - 1).all() and (path[:, 0] < width - r).all()
    assert (path[:, 1] > r - 1).all() and (path[:, 1] < height - r).all()


def test_a_path_along_the_border_touches_only_when_the_edge_is_an_obstacle() -> None:
    loaded = problems.load_map_problem(WALLS_PNG)
    along = loaded.frame.to_pixels([[1.5, 0.1], [3.0, 0.1]])  # 0.1 m above the bottom border
    framed = problems.with_endpoints(loaded.problem, along[0], along[1])
    assert not h.path_fitness(framed, along).collision_free
    assert h.path_fitness(problems.with_edge(framed, "free"), along).collision_free
    with pytest.raises(RequestError, match=r"0\.\d+ m from the map's edge"):
        check_request(framed, loaded.frame)


# --------------------------------------------------------------------------------------------
# the command line: metres in, checks before planning, margin


def test_plan_takes_metres_and_writes_them_back(tmp_path: Path) -> None:
    out = tmp_path / "plan.json"
    argv = ["plan", str(WALLS_PNG), "--start", "1.3", "0.3", "--goal", "3.7", "2.7", "--seed", "1"]
    argv += ["--corridor", "--corridor-spread", "5", "--refine", "--stall", "5"]
    assert main([*argv, "--json", str(out), "-q"]) == 0
    record = json.loads(out.read_text())
    np.testing.assert_allclose(record["path_m"][0], [1.3, 0.3], atol=1e-9)
    np.testing.assert_allclose(record["path_m"][-1], [3.7, 2.7], atol=1e-9)
    assert record["frame"]["origin"] == [0.0, 0.0, 0.0] and record["frame"]["size_px"] == [400, 300]
    # The same points in pixels with --pixels: (col, row from the top).
    pixels = ["--start", "129.5", "269.5", "--goal", "369.5", "29.5", "--pixels"]
    again = tmp_path / "again.json"
    assert main([*argv[:2], *pixels, *argv[8:], "--json", str(again), "-q"]) == 0
    assert json.loads(again.read_text())["path"] == record["path"]


def test_a_start_on_an_obstacle_is_refused_with_the_distance_in_metres(
    capsys: pytest.CaptureFixture[str],
) -> None:
    argv = ["plan", str(WALLS_PNG), "--start", "0.8", "0.62", "--goal", "3.7", "2.7"]
    assert main([*argv, "--iterations", "1000000"]) == 2
    err = capsys.readouterr().err
    assert "start (0.800, 0.620) m lies on an obstacle: 0.000 m from it" in err
    assert "the nearest clear cell is" in err and "m away at (" in err
    # Near but not on it: the distance and the obstacle's place, in metres.
    assert main(["plan", str(WALLS_PNG), "--start", "0.8", "0.35", "--goal", "3.7", "2.7"]) == 2
    err = capsys.readouterr().err
    assert "start (0.800, 0.350) m is 0." in err and "m from an obstacle at (" in err
    assert "within the robot's w/2 = 0.200 m" in err
    # Off the map.
    assert main(["plan", str(WALLS_PNG), "--start", "-1", "0.35", "--goal", "3.7", "2.7"]) == 2
    assert "lies off the map, whose cells span x 0.000 .. 4.000 m" in capsys.readouterr().err


def test_a_closed_map_exits_with_no_way_and_its_own_status(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bitmap = np.zeros((100, 80), np.uint8)
    bitmap[48:52, :] = 1
    bitmap[48:52, 30:45] = 0  # a gap of 15 px: 0.15 m, narrower than the robot
    np.save(tmp_path / "closed.npy", bitmap)
    argv = ["plan", str(tmp_path / "closed.npy"), "--start", "0.4", "0.2", "--goal", "0.4", "0.8"]
    assert main([*argv, "--safety-width", "0.2"]) == EXIT_NO_WAY
    assert "no way: no collision-free path joins the start (0.400, 0.200) m" in (
        capsys.readouterr().err
    )
    with pytest.raises(NoWay):
        loaded = problems.load_map_problem(tmp_path / "closed.npy", safety_width_m=0.2)
        frame = loaded.frame
        problem = problems.with_endpoints(
            loaded.problem, frame.to_pixels([0.4, 0.2]), frame.to_pixels([0.4, 0.8])
        )
        check_request(problem, frame)
    # A robot narrower than the gap gets through.
    assert main([*argv, "--safety-width", "0.1", "-q"]) in (0, 1)


def test_other_maps_need_a_start_and_a_goal(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["plan", str(WALLS_PNG)]) == 2
    assert "is not a FIRA field: give --start X Y and --goal X Y" in capsys.readouterr().err
    assert main(["plan", str(WALLS_PNG), "--start", "1.3", "0.3"]) == 2


def test_the_margin_widens_the_safety_width_on_both_sides() -> None:
    plain = problems.load_map_problem(WALLS_PNG)
    wider = problems.load_map_problem(WALLS_PNG, margin_m=0.03)
    assert wider.problem.safety_width == pytest.approx(plain.problem.safety_width + 6.0)
    field = problems.load_map_problem(None, margin_m=0.02)
    assert field.problem.safety_width == pytest.approx(44.0)
    with pytest.raises(ValueError, match="margin_m must be >= 0"):
        problems.load_map_problem(WALLS_PNG, margin_m=-0.01)
    # A start about 0.22 m right of the disc passes at w/2 = 0.20 m, not with a margin.
    start, goal = (1.25, 0.615), (3.7, 2.7)
    request = _request(WALLS_PNG, start, goal)
    check_request(request.problem, request.frame)
    margined = problems.load_map_problem(WALLS_PNG, margin_m=0.05)
    frame = margined.frame
    problem = problems.with_endpoints(
        margined.problem, frame.to_pixels(start), frame.to_pixels(goal)
    )
    with pytest.raises(RequestError, match=r"within the robot's w/2 = 0\.250 m"):
        check_request(problem, frame)


def test_the_edge_rule_is_explicit_and_reaches_the_optimum() -> None:
    assert problems.as_edge("free") == _core.MapEdge.FREE
    with pytest.raises(ValueError, match="edge must be one of obstacle, free"):
        problems.as_edge("wall")
    field = default_field()
    spec = field.spec()
    framed = _core.field_shortest_path(spec, 0.01)
    open_ = _core.field_shortest_path(spec, 0.01, edge=_core.MapEdge.FREE)
    assert framed.feasible and open_.feasible
    # Beyond the edge an obstacle: the curve keeps w/2 - 0.5 px inside the outermost centres.
    r = 0.5 * field.safety_width / 0.01
    height, width = field.shape(0.01)
    assert (framed.points[:, 0] >= r - 0.5 - 1e-6).all()
    assert (framed.points[:, 0] <= width - 0.5 - r + 1e-6).all()
    assert framed.length >= open_.length - 1e-9


def test_a_ros_maps_image_given_alone_is_named_with_its_yaml(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    cv2.imwrite(str(tmp_path / "room.pgm"), np.full((40, 60), 254, np.uint8))
    (tmp_path / "room.yaml").write_text(
        "image: room.pgm\nresolution: 0.05\norigin: [-1.0, -1.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.25\n"
    )
    (tmp_path / "other.yaml").write_text("image: elsewhere.pgm\n")
    assert main(["field", str(tmp_path / "room.pgm")]) == 0
    error = capsys.readouterr().err
    assert "room.pgm is the image of the ROS map" in error and "room.yaml" in error
    assert main(["field", str(tmp_path / "room.yaml")]) == 0
    assert "WARNING" not in capsys.readouterr().err
    # A resolution other than the YAML's, and unknown cells on an image, are refused.
    assert main(["field", str(tmp_path / "room.yaml"), "--resolution", "0.05"]) == 0
    assert main(["field", str(tmp_path / "room.yaml"), "--resolution", "0.1"]) == 2
    assert "the ROS map's YAML gives its resolution, 0.05 m/px" in capsys.readouterr().err
    assert main(["field", str(tmp_path / "room.pgm"), "--unknown-free"]) == 2
    assert "only a ROS map (its YAML) has unknown cells" in capsys.readouterr().err
