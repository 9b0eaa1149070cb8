"""The path for other tools: CSV and nav_msgs/Path shapes in the map frame, ``--json -``."""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from hpso_cpp import _core
from hpso_cpp.cli import main
from hpso_cpp.frames import MapFrame
from hpso_cpp.path_export import nav_path, path_csv, path_format

FRAME = MapFrame.of_map(_core.ObstacleMap(np.zeros((10, 20), np.uint8), 0.05))


def test_the_orientation_is_the_heading_about_z() -> None:
    path_m = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0)]
    message = nav_path(FRAME, path_m, stamp_s=12.25)
    assert message["header"]["frame_id"] == FRAME.frame_id
    assert message["header"]["stamp"] == {"sec": 12, "nanosec": 250_000_000}
    quaternions = [p["pose"]["orientation"] for p in message["poses"]]
    assert quaternions[0] == pytest.approx({"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0})
    half = math.sqrt(0.5)
    for q in quaternions[1:]:  # +y, and the last vertex keeps the heading reaching it
        assert q == pytest.approx({"x": 0.0, "y": 0.0, "z": half, "w": half})
    rows = list(csv.reader(path_csv(FRAME, path_m).splitlines()))
    assert rows[0] == ["x_m", "y_m", "yaw_rad"]
    assert [float(v) for v in rows[2]] == pytest.approx([1.0, 0.0, math.pi / 2], abs=1e-6)


def test_unknown_suffixes_and_bad_stamps_are_refused() -> None:
    with pytest.raises(ValueError, match=r"\.csv, \.json, \.yaml"):
        path_format("out.txt")
    assert path_format("OUT.YML") == "nav_path YAML"
    with pytest.raises(ValueError, match="stamp_s"):
        nav_path(FRAME, [(0.0, 0.0), (1.0, 0.0)], stamp_s=float("nan"))


def test_plan_writes_json_on_stdout_and_the_path_files_agree(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    files = [tmp_path / "path.csv", tmp_path / "path.json", tmp_path / "sub" / "path.yaml"]
    argv = ["plan", "--corridor", "--refine", "--stall", "5", "--seed", "1", "--json", "-"]
    for file in files:
        argv += ["--path", str(file)]
    assert main(argv) == 0
    captured = capsys.readouterr()
    record = json.loads(captured.out)  # standard output holds the JSON alone
    assert "path (csv" in captured.err
    path_m = np.asarray(record["path_m"])
    with files[0].open() as handle:
        rows = list(csv.DictReader(handle))
    np.testing.assert_allclose(
        [[float(r["x_m"]), float(r["y_m"])] for r in rows], path_m, atol=1e-6
    )
    for message in (json.loads(files[1].read_text()), yaml.safe_load(files[2].read_text())):
        assert message["header"]["frame_id"] == record["frame"]["frame_id"]
        positions = [
            [p["pose"]["position"]["x"], p["pose"]["position"]["y"]] for p in message["poses"]
        ]
        np.testing.assert_allclose(positions, path_m, atol=1e-9)
