"""Pictures of walking trials: frames with paths drawn in, GIF animation."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("pybullet")
PIL_Image = pytest.importorskip("PIL.Image")

from hpso_cpp.fields import Field, FieldObstacle  # noqa: E402
from hpso_cpp.walking import WalkingSession, render_frame, render_trial, write_gif  # noqa: E402

START = (0.5, 1.4)
PATH = [START, (0.5, 0.2)]


@pytest.fixture(scope="module")
def session():
    wall = FieldObstacle("wall", [[0.7, 0.8], [0.95, 0.8], [0.95, 0.85], [0.7, 0.85]])
    field = Field("tiny", 1.0, 1.5, START, ((0.0, 0.3), (1.0, 0.3)), 0.4, (wall,))
    with WalkingSession(field, "kid", visuals=True) as built:
        yield built


def test_overhead_frame_shows_the_field_and_the_paths(session):
    plain = render_frame(session, "overhead", width=64, height=96)
    assert plain.shape == (96, 64, 3) and plain.dtype == np.uint8
    centre = plain[40:60, 20:44].reshape(-1, 3).astype(int)
    assert np.median(centre[:, 1]) > np.median(centre[:, 0]) + 40  # green carpet
    drawn = render_frame(session, "overhead", width=64, height=96, planned=PATH)
    white = np.all(drawn > 230, axis=2).sum() - np.all(plain > 230, axis=2).sum()
    assert white > 20  # the planned path is drawn in white


def test_oblique_and_head_frames(session):
    oblique = render_frame(session, "oblique", width=48, height=32)
    assert oblique.shape == (32, 48, 3)
    head = render_frame(session, "head", width=48, height=32, body=(0.5, 1.4, -np.pi / 2))
    assert head.std() > 5  # not a blank image
    with pytest.raises(ValueError):
        render_frame(session, "head", width=48, height=32)
    with pytest.raises(ValueError):
        render_frame(session, "sideways", width=48, height=32)


def test_gif_of_a_trial(session, tmp_path):
    written = render_trial(
        session, PATH, seed=1, frames_dir=tmp_path / "frames", gif=tmp_path / "walk.gif",
        gif_seconds_per_frame=2.0, size=(64, 48), gif_size=(48, 36),
    )  # fmt: skip
    assert len(written["frames"]) == 3
    with PIL_Image.open(written["gif"]) as gif:
        assert gif.n_frames == written["gif_frames"] >= 3
        shown_ms = 0
        for k in range(gif.n_frames):
            gif.seek(k)
            shown_ms += gif.info["duration"]
    # The animation runs in real time: it lasts as long as the walk (plus the last frame).
    assert written["walk_seconds"] > 0
    assert abs(shown_ms / 1000 - written["gif_seconds"]) < 0.05 * gif.n_frames
    assert written["walk_seconds"] <= written["gif_seconds"] <= written["walk_seconds"] + 2.0
    with pytest.raises(ValueError):
        write_gif([], tmp_path / "empty.gif")


def test_frames_carry_a_legend_and_a_clock(session):
    from hpso_cpp.walking.render import annotate

    plain = render_frame(session, "overhead", width=240, height=180)
    marked = annotate(plain.copy(), 12.5)
    changed = np.any(marked != plain, axis=2)
    assert changed[:40, :100].mean() > 0.2  # the legend box, upper left
    assert changed[:30, -90:].mean() > 0.2  # the clock, upper right
    assert not changed[100:, 60:180].any()  # the rest of the picture is untouched
    small = render_frame(session, "overhead", width=64, height=48)
    np.testing.assert_array_equal(annotate(small.copy(), 1.0), small)
