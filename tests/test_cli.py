"""The hpso command line, called in-process through main(argv)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import hpso_cpp as h
from hpso_cpp.cli import main


def test_field_writes_figure_and_summary(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    figure, summary = tmp_path / "field.png", tmp_path / "summary.json"
    assert main(["field", "--out", str(figure), "--json", str(summary), "--dpi", "40"]) == 0
    assert figure.stat().st_size > 10_000
    data = json.loads(summary.read_text())
    problem = h.default_problem()
    assert data["shape"] == [problem.map.height, problem.map.width]
    assert len(data["obstacles"]) == len(problem.map.obstacles)
    assert data["obstacles"][0]["area_px"] == problem.map.obstacles[0].area
    assert "obstacles" in capsys.readouterr().out


def test_field_on_an_image_file(tmp_path: Path) -> None:
    import cv2

    image = np.full((60, 80), 255, np.uint8)
    image[20:30, 10:50] = 0  # one dark obstacle
    cv2.imwrite(str(tmp_path / "map.png"), image)
    summary = tmp_path / "s.json"
    assert main(["field", str(tmp_path / "map.png"), "--json", str(summary)]) == 0
    data = json.loads(summary.read_text())
    assert data["shape"] == [60, 80]
    assert [o["area_px"] for o in data["obstacles"]] == [400]


def test_score_json_and_csv_agree_with_the_api(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    problem = h.default_problem()
    path = [[174.5, 439.5], [60.0, 300.0], [60.0, 200.0], [174.5, 39.5]]
    expected = h.path_fitness(problem, path)
    (tmp_path / "p.json").write_text(json.dumps({"path": path}))
    (tmp_path / "p.csv").write_text("x,y\n" + "\n".join(f"{x},{y}" for x, y in path))
    for name in ("p.json", "p.csv"):
        assert main(["score", str(tmp_path / name), "--json"]) == 0
        record = json.loads(capsys.readouterr().out)
        assert record["fitness"] == pytest.approx(expected.fitness)
        assert record["touch"] == expected.touch
        assert record["collision_free"] == expected.collision_free


def test_errors_are_one_line_and_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["score", str(tmp_path / "missing.json")]) == 2
    assert "not found" in capsys.readouterr().err
    (tmp_path / "bad.json").write_text(json.dumps([[1, 2, 3]]))
    assert main(["score", str(tmp_path / "bad.json")]) == 2
    assert "expected a list" in capsys.readouterr().err
    (tmp_path / "out.json").write_text(json.dumps([[1, 1], [5000, 1]]))
    assert main(["score", str(tmp_path / "out.json")]) == 2
    assert "outside the map" in capsys.readouterr().err
    assert main(["field", "--start", "1", "2", "3"]) == 2
    assert "--start" in capsys.readouterr().err


def test_python_dash_m(tmp_path: Path) -> None:
    import subprocess
    import sys

    result = subprocess.run(
        [sys.executable, "-m", "hpso_cpp", "field", "--json", str(tmp_path / "s.json")],
        capture_output=True,
        text=True,
    )
    assert result.returncode == 0, result.stderr
    assert (tmp_path / "s.json").is_file()
