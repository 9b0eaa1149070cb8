"""Paths walked under physics on a field, judged by the referee."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pybullet")

from hpso_cpp.fields import Field, FieldObstacle, default_field  # noqa: E402
from hpso_cpp.walking.dynamic.field_trial import (  # noqa: E402
    clear_of_obstacles,
    inside_field,
    run_physics_trial,
)


def test_a_path_through_a_wall_fails_with_a_contact_naming_the_link_and_the_wall() -> None:
    field = default_field()
    # straight up from the start: the V-shaped wall in front of the start is in the way
    path = np.array([field.start, (field.start[0], 0.2)])
    result = run_physics_trial(field, path, "adult", seed=0, time_limit=12.0)
    assert not result.success
    assert result.reason == "contact"
    assert "touched wall" in result.detail
    assert result.detail.split(" touched ")[0] != ""
    assert result.min_clearance == 0.0


def test_paths_are_kept_inside_the_map_by_the_body_margin() -> None:
    field = default_field()
    path = np.array([[1.75, 4.4], [1.0, 4.645], [-0.2, 2.0], [1.75, 0.3]])
    inside = inside_field(path, field, 0.1)
    assert inside[0] == pytest.approx(path[0])  # far enough inside already
    assert inside[1] == pytest.approx([1.0, field.height - 0.1])
    assert inside[2] == pytest.approx([0.1, 2.0])
    assert inside[3] == pytest.approx(path[3])
    with pytest.raises(ValueError, match="margin"):
        inside_field(path, field, -0.1)


def test_a_clear_walk_measures_its_clearance_and_its_animation_does_not_change_it(
    tmp_path: Path,
) -> None:
    from PIL import Image

    field = default_field()
    # along the bottom of the field, left of the start: open floor
    path = np.array([field.start, (field.start[0] - 0.3, field.start[1])])
    plain = run_physics_trial(field, path, "adult", seed=2, time_limit=8.0)
    gif = tmp_path / "walk.gif"
    drawn = run_physics_trial(field, path, "adult", seed=2, time_limit=8.0, gif=gif)
    assert plain.reason == drawn.reason and plain.reason in ("finished", "stopped short")
    assert plain.sim_time == drawn.sim_time
    assert plain.cross_track_median == drawn.cross_track_median
    assert plain.min_clearance == drawn.min_clearance
    assert plain.min_clearance is None or plain.min_clearance > 0.0
    assert plain.gif is None and drawn.gif == str(gif)
    with Image.open(gif) as image:
        assert image.n_frames >= int(drawn.sim_time / 0.5)


def test_bad_arguments_are_refused() -> None:
    field = default_field()
    with pytest.raises(ValueError, match="path"):
        run_physics_trial(field, np.zeros((1, 2)))
    with pytest.raises(TypeError, match="field"):
        run_physics_trial("field", np.zeros((2, 2)))  # type: ignore[arg-type]


def test_validate_takes_the_dynamics_option() -> None:
    from hpso_cpp.cli import build_parser

    args = build_parser().parse_args(["validate", "--dynamics", "physics", "--trials", "2"])
    assert args.dynamics == "physics"
    assert build_parser().parse_args(["validate"]).dynamics == "kinematic"
    with pytest.raises(SystemExit):
        build_parser().parse_args(["validate", "--dynamics", "torque"])


@pytest.mark.parametrize(
    "extra",
    [["--planner", "optimal"], ["--vision"], ["MAP"], ["--frames", "frames"]],
)
def test_validate_refuses_what_the_physics_walk_cannot_do(
    extra: list[str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from hpso_cpp.cli import main

    if extra == ["MAP"]:
        bitmap = tmp_path / "map.npy"
        np.save(bitmap, np.zeros((60, 60), np.uint8))
        extra = [str(bitmap), "--pixels", "--start", "30", "50", "--finish", "30", "10"]
    assert main(["validate", "--dynamics", "physics", "--trials", "1", *extra]) == 2
    assert "--dynamics physics" in capsys.readouterr().err


def _field_with_walls(*walls: tuple[float, float, float, float]) -> Field:
    obstacles = tuple(
        FieldObstacle("wall", np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]]))
        for x0, y0, x1, y1 in walls
    )
    return Field("walls", 3.0, 4.0, (1.5, 3.8), ((0.0, 0.3), (3.0, 0.3)), 0.4, obstacles)


def test_the_walked_path_keeps_away_from_a_wall_where_there_is_room() -> None:
    field = _field_with_walls((1.65, 1.5, 1.75, 2.5))  # 0.15 m right of the path
    path = np.array([[1.5, 3.8], [1.5, 0.2]])
    moved = clear_of_obstacles(path, field, 0.25, 0.1)
    assert moved[0] == pytest.approx(path[0]) and moved[-1] == pytest.approx(path[-1])
    beside = (moved[:, 1] > 1.6) & (moved[:, 1] < 2.4)
    assert np.all(moved[beside, 0] == pytest.approx(1.45))  # moved by half the spacing
    far = (moved[:, 1] < 1.2) | (moved[:, 1] > 2.8)
    assert np.all(moved[far, 0] == pytest.approx(1.5))
    # in a gap of exactly the safety width the path stays in the middle
    gap = _field_with_walls((1.2, 1.5, 1.3, 2.5), (1.7, 1.5, 1.8, 2.5))
    assert clear_of_obstacles(path, gap, 0.25, 0.1)[:, 0] == pytest.approx(1.5)
