"""Walking trials on small fields: contact, near miss, clearance, short path, seeds, batches."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

pytest.importorskip("pybullet")

from hpso_cpp import _core  # noqa: E402
from hpso_cpp.cli import main  # noqa: E402
from hpso_cpp.fields import Field, FieldObstacle  # noqa: E402
from hpso_cpp.walking import (  # noqa: E402
    GAIT_PRESETS,
    WalkingSession,
    run_batch,
    run_trial,
)

START = (1.0, 2.8)
FINISH = ((0.0, 0.4), (2.0, 0.4))


def small_field(*obstacles: FieldObstacle) -> Field:
    """A 2 m x 3 m field: start at the bottom, finish line 0.4 m below the top."""
    return Field("test", 2.0, 3.0, START, FINISH, 0.40, tuple(obstacles))


def box(kind: str, x0: float, y0: float, x1: float, y1: float) -> FieldObstacle:
    return FieldObstacle(kind, [[x0, y0], [x1, y0], [x1, y1], [x0, y1]])


WALL = box("wall", 0.9, 1.5, 1.6, 1.55)  # wall 0, its left end at x = 0.9


@pytest.fixture(scope="module")
def wall_session():
    with WalkingSession(small_field(WALL), "adult") as session:
        yield session


def test_path_through_a_wall_fails_by_contact(wall_session):
    result = run_trial(wall_session, [START, (1.0, 0.4)], seed=3)
    assert not result.success
    assert result.reason == "contact"
    assert result.contact is not None and result.contact.obstacle == "wall 0"
    assert result.contact.time > 0.0 and result.contact.depth > 0.0
    assert "touched wall 0" in result.detail


@pytest.mark.parametrize("miss", [0.07, 0.12])
def test_centre_line_missing_by_less_than_the_half_width_fails(wall_session, miss):
    # The centre line passes 7 or 12 cm from the wall's end, inside the half safety width
    # (20 cm). The arms swing above the 30 cm wall, but the legs and feet reach about 15 cm
    # from the centre line, so they touch it.
    x = 0.9 - miss
    result = run_trial(wall_session, [START, (x, 2.4), (x, 0.4)], seed=3)
    assert result.reason == "contact", result.detail
    assert result.contact is not None and result.contact.obstacle == "wall 0"
    legs = {"right_hip", "right_knee", "right_ankle", "left_hip", "left_knee", "left_ankle"}
    assert result.contact.link in legs
    assert result.contact.position[2] < 0.30  # below the top of the wall


def test_ample_clearance_passes_with_noise(wall_session):
    preset = wall_session.preset
    assert preset.forward_noise > 0 and preset.turn_noise > 0  # the gait really is noisy
    path = [START, (0.55, 2.4), (0.55, 0.4)]  # 35 cm from the wall's end
    results = [run_trial(wall_session, path, seed=seed) for seed in range(3)]
    for result in results:
        assert result.success, result.detail
        assert result.reason == "success"
        assert result.min_clearance is not None and result.min_clearance > 0.15
        assert result.ticks_queried > 0  # the body came near enough to need PyBullet
        assert np.all(result.feet[:, 1] < 0.4)  # both feet beyond the finish line
    walked = [r.walked for r in results]
    assert not np.array_equal(walked[0], walked[1])


def test_path_ending_short_of_the_finish_line_fails(wall_session):
    result = run_trial(wall_session, [START, (0.4, 2.4), (0.4, 1.0)], seed=1)
    assert not result.success
    assert result.reason == "not_across", result.detail


def test_same_seed_same_trial_and_different_seeds_differ(wall_session):
    path = [START, (0.4, 2.4), (0.4, 0.4)]
    first = run_trial(wall_session, path, seed=11)
    again = run_trial(wall_session, path, seed=11)
    other = run_trial(wall_session, path, seed=12)
    assert first.to_dict(include_walk=True) == again.to_dict(include_walk=True)
    assert not np.array_equal(first.walked, other.walked)
    assert first.to_dict() != other.to_dict()
    json.loads(first.to_json(include_walk=True))  # serialisable


def test_foot_on_the_hole_fails():
    hole = FieldObstacle("hole", [[0.85, 1.9], [1.15, 1.9], [1.2, 2.1], [1.0, 2.2], [0.8, 2.1]])
    with WalkingSession(small_field(hole), "adult") as session:
        result = run_trial(session, [START, (1.0, 0.4)], seed=0)
    assert result.reason == "contact", result.detail
    assert result.contact is not None and result.contact.kind == "hole"
    assert result.contact.link in ("right_ankle", "left_ankle", "right_knee", "left_knee")


def test_fall_and_timeout_are_reported(wall_session):
    path = [START, (0.4, 2.4), (0.4, 0.4)]
    falling = dataclasses.replace(GAIT_PRESETS["adult"], fall_hazard=1.0)
    with WalkingSession(small_field(WALL), falling) as session:
        result = run_trial(session, path, seed=0)
    assert result.reason == "fall" and "hazard" in result.detail
    late = run_trial(wall_session, path, seed=0, time_limit=5.0)
    assert late.reason == "timeout"


def test_kid_preset_walks_the_same_clear_path():
    with WalkingSession(small_field(WALL), "kid") as session:
        result = run_trial(session, [START, (0.4, 2.4), (0.4, 0.4)], seed=2)
    assert result.success, result.detail
    assert result.preset == "kid"


def test_bad_input_raises(wall_session):
    path = [START, (0.4, 0.4)]
    with pytest.raises(ValueError, match="tick_hz"):
        run_trial(wall_session, path, tick_hz=10.0)
    with pytest.raises(ValueError, match="shape"):
        run_trial(wall_session, [1.0, 2.0])
    with pytest.raises(ValueError, match="localisation"):
        run_trial(wall_session, path, localisation="gps")
    with pytest.raises(TypeError):
        run_trial("field", path)  # type: ignore[arg-type]
    original = np.array(path)
    copy = original.copy()
    run_trial(wall_session, original, seed=0)
    assert np.array_equal(original, copy)  # the caller's path is not modified


def test_batch_summary_and_workers_agree():
    field = small_field(WALL)
    path = [START, (0.4, 2.4), (0.4, 0.4)]
    serial = run_batch(field, path, 4, workers=1, progress=False, first_seed=5)
    parallel = run_batch(field, path, 4, workers=2, progress=False, first_seed=5)
    assert [t.seed for t in serial.trials] == [5, 6, 7, 8]
    assert [t.to_dict() for t in serial.trials] == [t.to_dict() for t in parallel.trials]
    summary = serial.summary()
    assert summary["trials"] == 4 and summary["success_rate"] == serial.success_rate
    assert set(summary["reasons"]) <= {"success", "contact", "fall", "timeout", "not_across"}
    assert summary["min_clearance_m"] is not None
    assert "trials succeeded" in serial.report()
    with pytest.raises(ValueError):
        run_batch(field, path, 0)


def test_cli_validate_writes_json(tmp_path, capsys):
    target = tmp_path / "field.json"
    field = small_field(WALL)
    target.write_text(json.dumps(field.to_dict()))
    out = tmp_path / "validate.json"
    code = main(
        [
            "validate", str(target), "--trials", "2", "--workers", "1", "--seed", "3",
            "--json", str(out), "--no-progress", "--min-success", "0",
        ]
    )  # fmt: skip
    printed = capsys.readouterr().out
    record = json.loads(out.read_text())
    assert record["walking"]["trials"] == 2
    assert len(record["trials"]) == 2
    provenance = record["provenance"]
    assert provenance["seed"] == 3 and provenance["command_line"][1] == "validate"
    assert record["planner_config"]["iterations"] == 300 and "repulsion" in record["field_config"]
    assert code == (0 if record["plan"]["collision_free"] else 1)
    assert record["plan"]["history"] is None  # validate plans without the history
    assert record["planner_config"]["record_history"] is False
    assert "trials succeeded" in printed


def test_cli_validate_walks_the_refined_plan(tmp_path, capsys):
    target = tmp_path / "field.json"
    target.write_text(json.dumps(small_field(WALL).to_dict()))
    lengths = {}
    for flags in ([], ["--refine", "--stall", "10"], ["--refine", "--stall", "10", "--corridor"]):
        out = tmp_path / f"validate{len(flags)}.json"
        argv = ["validate", str(target), "--trials", "1", "--workers", "1", "--seed", "2"]
        main([*argv, "--json", str(out), "--no-progress", "--min-success", "0", *flags])
        record = json.loads(out.read_text())
        assert record["plan"]["collision_free"]
        lengths[len(flags)] = record["plan"]["length"]
    capsys.readouterr()
    assert lengths[3] < lengths[0]
    spec = _core.parse_field_spec(target.read_text())
    # Pixels; the corridor-seeded plan is within 1 % of the exact optimum.
    assert lengths[4] <= 1.01 * _core.field_shortest_path(spec, 0.01).length


def test_broad_phase_changes_nothing_but_the_work(wall_session):
    for x in (0.9 - 0.07, 0.55):
        path = [START, (x, 2.4), (x, 0.4)]
        fast = run_trial(wall_session, path, seed=4)
        full = run_trial(wall_session, path, seed=4, broad_phase=False)
        assert full.ticks_queried == full.ticks > fast.ticks_queried
        assert (fast.reason, fast.contact, fast.time) == (full.reason, full.contact, full.time)
        assert fast.min_clearance == pytest.approx(full.min_clearance, abs=1e-9)


def test_odometry_localisation_drifts_from_the_truth(wall_session):
    path = [START, (0.4, 2.4), (0.4, 0.4)]
    truth = run_trial(wall_session, path, seed=6, localisation="truth")
    odometry = run_trial(wall_session, path, seed=6, localisation="odometry")
    assert odometry.localisation == "odometry"
    # Same gait seed, but steering by dead reckoning lets the noise accumulate.
    final_truth, final_odometry = truth.walked[-1, :2], odometry.walked[-1, :2]
    assert not np.allclose(final_truth, final_odometry, atol=1e-3)


def test_progress_bar_is_tqdm_and_silent_off_a_terminal():
    import io

    from hpso_cpp._runner import progress_bar

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    terminal = Terminal()
    with progress_bar(4, label="x", stream=terminal) as bar:
        for _ in range(4):
            bar.update(1)
    assert "4/4" in terminal.getvalue() and "x" in terminal.getvalue()
    log = io.StringIO()  # not a terminal: nothing, and so no carriage return in a log
    with progress_bar(4, label="x", stream=log) as bar:
        bar.update(4)
    assert log.getvalue() == ""
    disabled = Terminal()
    with progress_bar(2, stream=disabled, enabled=False) as bar:
        bar.update(2)
    assert disabled.getvalue() == ""
