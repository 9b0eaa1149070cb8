"""``hpso score`` in the map's world frame (the files ``hpso plan`` writes, read back), and what
``plan`` tells a user of a bitmap map."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from hpso_cpp.cli import main

WALLS_PNG = Path(__file__).parent / "data" / "walls_to_border.png"
REQUEST = ["--start", "1.3", "0.3", "--goal", "3.7", "2.7"]
HEADLINE = ["--corridor", "--refine", "--stall", "5", "--seed", "1"]


def _score(capsys: pytest.CaptureFixture[str], *argv: str) -> dict[str, Any]:
    assert main(["score", *argv, "--json"]) == 0
    record: dict[str, Any] = json.loads(capsys.readouterr().out)
    return record


@pytest.fixture(scope="module")
def planned(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, Any]]:
    """The headline plan on the drawn PNG, written as plan.json, CSV, JSON and YAML paths."""
    out = tmp_path_factory.mktemp("plan")
    argv = ["plan", str(WALLS_PNG), *REQUEST, *HEADLINE, "--json", str(out / "plan.json")]
    for name in ("path.csv", "path.json", "path.yaml"):
        argv += ["--path", str(out / name)]
    assert main(argv) == 0
    return out, json.loads((out / "plan.json").read_text())


def test_the_files_plan_writes_score_as_the_plan(
    planned: tuple[Path, dict[str, Any]], capsys: pytest.CaptureFixture[str]
) -> None:
    out, plan = planned
    for name in ("path.csv", "path.json", "path.yaml", "plan.json"):
        record = _score(capsys, str(out / name), str(WALLS_PNG), *REQUEST)
        assert record["path_units"] == "m"
        assert record["collision_free"] is plan["collision_free"] is True
        assert record["length_m"] == pytest.approx(plan["length_m"], abs=1e-5), name
        assert record["touch"] == 0.0
        assert record["start_offset_m"] == pytest.approx(0.0, abs=1e-5)
        assert record["finish_offset_m"] == pytest.approx(0.0, abs=1e-5)
        assert "length_px" not in record  # pixels only when asked
        clearance = record["clearance_beyond_half_width_m"]
        assert isinstance(clearance, float) and clearance > 0.0
    # The record's pixel path, read with --pixels, is the same path.
    pixels = _score(capsys, str(out / "plan.json"), str(WALLS_PNG), "--pixels")
    assert pixels["length_px"] == pytest.approx(plan["length"])
    assert pixels["length_m"] == pytest.approx(plan["length_m"])
    assert pixels["safety_width_px"] == plan["safety_width_px"]


def test_score_honours_the_margin_and_the_edge_as_plan_does(
    planned: tuple[Path, dict[str, Any]], capsys: pytest.CaptureFixture[str]
) -> None:
    out, _ = planned
    path = str(out / "path.csv")
    plain = _score(capsys, path, str(WALLS_PNG))
    wide = _score(capsys, path, str(WALLS_PNG), "--margin", "0.1")
    assert wide["safety_width_m"] == pytest.approx(plain["safety_width_m"] + 0.2)
    assert wide["collision_free"] is False and wide["touch"] > 0.0
    # A path along the map's bottom row: beyond the edge is an obstacle unless --edge free.
    along = out / "along.json"
    along.write_text(json.dumps([[0.6, 0.005], [1.0, 0.005]]))
    assert _score(capsys, str(along), str(WALLS_PNG))["collision_free"] is False
    free = _score(capsys, str(along), str(WALLS_PNG), "--edge", "free", "--safety-width", "0.005")
    assert free["collision_free"] is True and free["edge"] == "free"


def test_units_and_frames_that_do_not_match_are_refused(
    planned: tuple[Path, dict[str, Any]], capsys: pytest.CaptureFixture[str]
) -> None:
    out, plan = planned
    assert main(["score", str(out / "path.csv"), str(WALLS_PNG), "--pixels"]) == 2
    assert "holds metres (header x_m)" in capsys.readouterr().err
    assert main(["score", str(out / "path.yaml"), str(WALLS_PNG), "--pixels"]) == 2
    assert "nav_msgs/Path (metres)" in capsys.readouterr().err
    pixels_only = out / "pixels_only.json"
    pixels_only.write_text(json.dumps({"path": plan["path"]}))
    assert main(["score", str(pixels_only), str(WALLS_PNG)]) == 2
    assert "read it with --pixels" in capsys.readouterr().err
    # The plan of the PNG is not a path on the built-in field (another frame).
    assert main(["score", str(out / "plan.json")]) == 2
    assert "was planned on another map" in capsys.readouterr().err
    other = out / "odom.json"
    message = json.loads((out / "path.json").read_text())
    message["header"]["frame_id"] = "odom"
    other.write_text(json.dumps(message))
    assert main(["score", str(other), str(WALLS_PNG)]) == 2
    assert "frame 'odom'" in capsys.readouterr().err


def test_a_ros_map_path_scores_in_its_yaml_frame(
    shared_dir: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    ros_map = shared_dir / "data" / "ros_maps" / "turtlebot3" / "map.yaml"
    if not ros_map.exists():
        pytest.skip("the shared ROS maps are absent")
    request = ["--start", "2.28", "0.53", "--goal", "-2.42", "0.03"]
    csv_file = tmp_path / "path.csv"
    argv = ["plan", str(ros_map), *request, *HEADLINE, "--path", str(csv_file)]
    assert main([*argv, "--json", str(tmp_path / "plan.json")]) == 0
    plan = json.loads((tmp_path / "plan.json").read_text())
    capsys.readouterr()
    record = _score(capsys, str(csv_file), str(ros_map))
    assert record["length_m"] == pytest.approx(plan["length_m"], abs=1e-5)
    assert record["collision_free"] is True
    assert record["frame"] == plan["frame"]
    # Unknown cells count as obstacles: a straight line across the map touches them.
    line = tmp_path / "line.json"
    line.write_text(json.dumps([[-9.0, -9.0], [9.0, 9.0]]))
    assert _score(capsys, str(line), str(ros_map))["collision_free"] is False
    np.testing.assert_allclose(np.asarray(plan["path_m"])[0], [2.28, 0.53], atol=1e-6)


def test_score_reads_a_colour_view_as_plan_does(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import cv2

    from hpso_cpp import fields
    from hpso_cpp.frames import MapFrame
    from hpso_cpp.problems import problem_from_field

    image = tmp_path / "top.png"
    assert cv2.imwrite(str(image), fields.default_field().render_bgr(0.01))
    frame = MapFrame.of_field(fields.default_field(), 0.01)
    problem = problem_from_field(fields.default_field(), 0.01)  # the field's own ends
    start = frame.to_world(np.asarray(problem.start.a)).ravel()
    finish = frame.to_world(np.stack([problem.finish.a, problem.finish.b])).ravel()
    ends = ["--start", *map(str, start), "--finish", *map(str, finish)]
    csv_file = tmp_path / "path.csv"
    argv = ["plan", str(image), "--colours", "fira", *ends, *HEADLINE, "--path", str(csv_file)]
    assert main([*argv, "--json", str(tmp_path / "plan.json")]) == 0
    plan = json.loads((tmp_path / "plan.json").read_text())
    capsys.readouterr()
    coloured = _score(capsys, str(csv_file), str(image), "--colours", "fira", *ends)
    assert coloured["collision_free"] is True
    assert coloured["length_m"] == pytest.approx(plan["length_m"], abs=1e-5)
    assert coloured["finish_offset_m"] == pytest.approx(0.0, abs=1e-5)
    # Read by its grey level, the carpet is an obstacle: the same path touches it.
    assert _score(capsys, str(csv_file), str(image), "--edge", "free")["collision_free"] is False


def test_a_swarm_that_finds_no_path_points_to_the_corridor_search(
    capsys: pytest.CaptureFixture[str],
) -> None:
    argv = ["plan", str(WALLS_PNG), "--start", "3.5", "0.4", "--goal", "0.5", "2.6"]
    assert main([*argv, "--iterations", "20", "--restarts", "0", "--seed", "1"]) == 1
    assert "the corridor search seeds it with one (--corridor --refine)" in capsys.readouterr().out
    assert main([*argv, *HEADLINE]) == 0
    assert "corridor search seeds it" not in capsys.readouterr().out


def test_the_plan_record_names_the_map_options(
    planned: tuple[Path, dict[str, Any]],
) -> None:
    _, plan = planned
    assert plan["edge"] == "obstacle" and plan["margin_m"] == 0.0
    assert plan["unknown_free"] is False and plan["gate"] == "obstacle"
