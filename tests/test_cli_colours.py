"""Colour input (``hpso plan image.png --colours fira``) and the gate policy (``--gate``)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import hpso_cpp as h
from hpso_cpp import fields
from hpso_cpp.cli import EXIT_NO_WAY, main
from hpso_cpp.frames import MapFrame
from hpso_cpp.loaders import load_colour_image
from hpso_cpp.problems import load_problem, problem_from_field

PLAN = ["--iterations", "60", "--particles", "20", "--restarts", "0", "--seed", "5"]


def _render(field: fields.Field, path: Path) -> Path:
    import cv2

    assert cv2.imwrite(str(path), field.render_bgr(0.01))
    return path


def _ends_arguments(field: fields.Field) -> list[str]:
    """--start and --finish of the field's own problem, in metres in the image's frame (its
    lower-left corner, y up: the field's own coordinates)."""
    frame = MapFrame.of_field(field, 0.01)
    problem = problem_from_field(field, 0.01)
    start = frame.to_world(np.asarray(problem.start.a)).ravel()
    finish = frame.to_world(np.stack([problem.finish.a, problem.finish.b])).ravel()
    return ["--start", *map(str, start), "--finish", *map(str, finish)]


def test_the_segmented_render_is_the_fields_raster(tmp_path: Path) -> None:
    field = fields.default_field()
    loaded = load_colour_image(_render(field, tmp_path / "top.png"), resolution=0.01)
    bitmap, class_map = field.rasterise(0.01)
    assert loaded.classes is not None
    assert np.array_equal(loaded.bitmap, bitmap)  # no clean-up that could erase a corner
    assert np.array_equal(loaded.classes, class_map)
    noisy = tmp_path / "noisy.png"
    import cv2

    cv2.imwrite(str(noisy), field.render_bgr(0.01, noise_sigma=8.0, seed=1))
    assert np.array_equal(load_colour_image(noisy).bitmap, bitmap)
    crawl = load_colour_image(tmp_path / "top.png", resolution=0.01, ignore_kinds=("gate",))
    assert not np.any(crawl.bitmap[class_map == fields.CLASS_IDS["gate"]])
    assert np.array_equal(crawl.classes, loaded.classes)  # the kinds are kept


@pytest.mark.parametrize("noise", [0.0, 8.0])
def test_a_plan_on_the_colour_render_matches_the_plan_on_the_field(
    tmp_path: Path, noise: float
) -> None:
    import cv2

    field = fields.default_field()
    image = tmp_path / "top.png"
    assert cv2.imwrite(str(image), field.render_bgr(0.01, noise_sigma=noise, seed=2))
    on_field, on_image = tmp_path / "field.json", tmp_path / "image.json"
    options = ["--method", "h-pso", "--corridor", "--refine", *PLAN]
    assert main(["plan", *options, "--json", str(on_field)]) in (0, 1)
    colour_args = ["plan", str(image), "--colours", "fira", *_ends_arguments(field), *options]
    assert main([*colour_args, "--json", str(on_image)]) in (0, 1)
    a, b = json.loads(on_field.read_text()), json.loads(on_image.read_text())
    assert a["collision_free"] and b["collision_free"]
    assert abs(a["length"] - b["length"]) <= 1.0
    assert b["colours"] == "fira" and b["gate"] == "obstacle"
    assert sorted(b["obstacle_kinds"]) == sorted(a["obstacle_kinds"])
    assert set(b["obstacle_kind_counts"]) == {"wall", "gate", "hole"}


def test_gate_only_fields_plan_when_the_robot_crawls(tmp_path: Path) -> None:
    saved = tmp_path / "gate.json"
    assert main(["field", "--random", "3", "--gate-only", "--save-field", str(saved)]) == 0
    field = fields.load_field(saved)
    blocked, _ = load_problem(saved)
    crawl, crawl_field = load_problem(saved, gate="crawl")
    assert crawl_field is not None and all(o.kind != "gate" for o in crawl_field.obstacles)
    assert np.count_nonzero(crawl.map.bitmap) < np.count_nonzero(blocked.map.bitmap)
    out = tmp_path / "plan.json"
    assert main(["plan", str(saved), "--method", "optimal"]) == EXIT_NO_WAY  # the gate blocks
    assert main(["plan", str(saved), "--method", "optimal", "--gate", "crawl"]) == 0
    argv = ["plan", str(saved), "--gate", "crawl", "--json", str(out), *PLAN]
    assert main(argv) == 0
    record = json.loads(out.read_text())
    assert record["collision_free"] and record["gate"] == "crawl"
    assert "gate" not in record["obstacle_kinds"]
    assert h.path_fitness(crawl, record["path"]).collision_free
    assert not h.path_fitness(blocked, record["path"]).collision_free  # it goes under the gate
    assert field.name.endswith("gate-only")


def test_a_colour_image_with_the_gate_crawled(tmp_path: Path) -> None:
    field = fields.default_field()
    image = _render(field, tmp_path / "top.png")
    blocked, _ = load_problem(image, colours="fira")
    crawl, _ = load_problem(image, colours="fira", gate="crawl")
    gate_pixels = field.rasterise(0.01)[1] == fields.CLASS_IDS["gate"]
    assert np.all(np.asarray(blocked.map.bitmap)[gate_pixels] == 1)
    assert not np.any(np.asarray(crawl.map.bitmap)[gate_pixels])


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--colours", "fira"], "colours segments a colour image"),
        (["MAP.npy", "--colours", "fira"], "colours segments a colour image"),
        (["MAP.png", "--gate", "crawl"], "needs obstacle kinds"),
    ],
)
def test_colours_and_gate_refuse_maps_without_kinds(
    tmp_path: Path, argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    import cv2

    cv2.imwrite(str(tmp_path / "MAP.png"), np.full((40, 40), 255, np.uint8))
    np.save(tmp_path / "MAP.npy", np.zeros((40, 40), np.uint8))
    argv = [str(tmp_path / a) if a.startswith("MAP") else a for a in argv]
    assert main(["plan", *argv, "--iterations", "5"]) == 2
    assert message in capsys.readouterr().err


def test_bad_palette_and_kind_are_refused(tmp_path: Path) -> None:
    image = _render(fields.default_field(), tmp_path / "top.png")
    with pytest.raises(ValueError, match="colours must be one of"):
        load_colour_image(image, colours="hurocup")
    with pytest.raises(ValueError, match="unknown obstacle kind"):
        load_colour_image(image, ignore_kinds=("door",))
    with pytest.raises(ValueError, match="gate must be one of"):
        load_problem(None, gate="jump")
