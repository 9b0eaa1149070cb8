"""The closed loop on small fields: success, determinism, re-planning on a new obstacle, the
step out of a clearance, bad input and ``hpso validate --vision``."""

from __future__ import annotations

import dataclasses
import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest
import shapely

pytest.importorskip("pybullet")

from hpso_cpp.cli import main  # noqa: E402
from hpso_cpp.fields import Field, FieldObstacle  # noqa: E402
from hpso_cpp.walking.gait import Pose2D  # noqa: E402
from hpso_cpp.walking.loop import (  # noqa: E402
    NO_WAY_NOTE,
    LoopConfig,
    OraclePerception,
    ViewGeometry,
    planner_seed,
    run_loop_trial,
    stopped_on_no_way,
    view_footprint,
)
from hpso_cpp.walking.trial import WalkingSession  # noqa: E402
from hpso_cpp.walking.vision_batch import run_vision_batch  # noqa: E402

START = (1.0, 2.8)
FINISH = ((0.0, 0.4), (2.0, 0.4))
RESOLUTION = 0.02  # coarse map and planning raster: fast tests


def small_field(*obstacles: FieldObstacle) -> Field:
    """A 2 m x 3 m field: start at the bottom, finish line 0.4 m below the top."""
    return Field("loop-test", 2.0, 3.0, START, FINISH, 0.40, tuple(obstacles))


def box(kind: str, x0: float, y0: float, x1: float, y1: float) -> FieldObstacle:
    return FieldObstacle(kind, [[x0, y0], [x1, y0], [x1, y1], [x0, y1]])


# A wall across the straight line from the start to the finish, 1.4 m ahead of the start;
# corridors of 0.6 m on both sides.
BLOCKING_WALL = box("wall", 0.6, 1.35, 1.4, 1.45)
WALL_SHAPE = shapely.Polygon(BLOCKING_WALL.polygon)
EASY = small_field(box("wall", 1.4, 1.5, 1.9, 1.55))  # off to the side of the direct line


def oracle(**changes: object) -> LoopConfig:
    options: dict[str, object] = {"resolution": RESOLUTION, "replan_every": 4}
    options.update(changes)
    return LoopConfig(**options)  # type: ignore[arg-type]


@pytest.fixture(scope="module")
def easy_session():
    with WalkingSession(EASY, "adult") as session:
        yield session


@pytest.fixture(scope="module")
def blocked_session():
    with WalkingSession(small_field(BLOCKING_WALL), "adult") as session:
        yield session


def test_oracle_loop_succeeds_on_an_easy_field(easy_session):
    result = run_loop_trial(easy_session, oracle(skip_unchanged=False), seed=1)
    assert result.success, result.trial.detail
    assert result.reason == "success"
    assert result.perception == "oracle"
    assert result.plans[0].trigger == "initial" and result.plans[0].step == 0
    assert result.replans >= 2  # re-planned every 4 steps on the way
    assert [e.seed for e in result.plans] == [planner_seed(1, i) for i in range(len(result.plans))]
    assert result.frames == result.trial.steps + 1  # one look before every step and at the end
    assert result.planning_ms > 0.0 and result.walking_ms > 0.0 and result.render_ms == 0.0
    assert result.map_iou == pytest.approx(1.0)  # the 4 m range sees the whole small field
    # the whole field is in view from the start: with skip_unchanged no re-plan is needed
    lazy = run_loop_trial(easy_session, oracle(), seed=1)
    assert lazy.success and lazy.replans == 0
    record = json.loads(result.to_json(include_walk=True))
    assert record["trial"]["reason"] == "success" and record["replans"] == result.replans
    assert len(record["paths"]) == sum(e.adopted for e in result.plans)


def test_same_seed_same_trial_other_seed_differs(easy_session):
    config = oracle()
    first = run_loop_trial(easy_session, config, seed=5)
    again = run_loop_trial(easy_session, config, seed=5)
    other = run_loop_trial(easy_session, config, seed=6)
    assert np.array_equal(first.trial.walked, again.trial.walked)
    assert first.trial.to_dict() == again.trial.to_dict()
    assert [(e.step, e.trigger, e.seed, e.adopted) for e in first.plans] == [
        (e.step, e.trigger, e.seed, e.adopted) for e in again.plans
    ]
    assert all(np.array_equal(a, b) for a, b in zip(first.paths, again.paths))
    assert not np.array_equal(first.trial.walked, other.trial.walked)


def test_a_newly_seen_wall_blocking_the_path_triggers_a_re_plan(blocked_session):
    # Only 1 m of range: the wall 1.4 m ahead is unseen at the start, so the first plan runs
    # straight through it; no periodic re-plans, only map changes can trigger one.
    near_view = ViewGeometry(height_m=0.93 * blocked_session.humanoid.height, far=1.0)
    config = oracle(replan_every=0, on_change="blocked", camera=near_view)
    result = run_loop_trial(blocked_session, config, seed=2)
    first = shapely.LineString(result.paths[0])
    assert first.intersects(shapely.Polygon(BLOCKING_WALL.polygon))  # the unseen wall
    blocked = [e for e in result.plans if e.trigger == "blocked"]
    assert blocked and blocked[0].adopted and blocked[0].step > 0
    assert {e.trigger for e in result.plans} <= {"initial", "blocked"}
    assert result.success, result.trial.detail  # walked around the wall without touching it
    # the executed walk left the straight line to pass the wall's end (x 0.6 or 1.4)
    crossing = result.trial.walked[np.abs(result.trial.walked[:, 1] - 1.4) < 0.1]
    assert len(crossing) and np.all(np.abs(crossing[:, 0] - 1.0) > 0.4)

    # the same trial without re-planning walks into the wall
    never = oracle(replan_every=10_000, on_change="never", camera=near_view)
    stubborn = run_loop_trial(blocked_session, never, seed=2)
    assert stubborn.reason == "contact" and stubborn.trial.contact is not None
    assert stubborn.replans == 0


def test_start_inside_a_clearance_plans_from_the_nearest_free_cell():
    # A wall 11 cm from the start, seen at once by a camera looking almost straight down:
    # the start is inside the 20 cm clearance, so the planner starts outside it.
    field = small_field(box("wall", 1.1, 2.0, 1.6, 2.75))
    down = ViewGeometry(height_m=1.2, pitch_deg=80.0, far=1.5)
    with WalkingSession(field, "adult") as session:
        result = run_loop_trial(session, oracle(camera=down, replan_every=50), seed=0)
    first = result.plans[0]
    assert first.start_shifted and first.adopted
    path = result.paths[0]
    assert np.allclose(path[0], START)  # the path starts where the robot stands
    step_out = path[1] - path[0]
    assert 0.05 < float(np.hypot(*step_out)) < 0.2 and step_out[0] < 0.0  # away from the wall


def test_view_footprint_lies_ahead_with_a_blind_zone():
    geometry = ViewGeometry(height_m=1.2, pitch_deg=35.0, fov_deg=60.0, far=4.0)
    polygon = view_footprint(Pose2D(1.0, 2.8, -np.pi / 2), geometry)  # facing -y (up the map)
    ahead = 2.8 - polygon[:, 1]
    assert np.all(ahead > 0.0)
    # lower image edge 65 deg below the horizontal: nothing nearer than 1.2 / tan(65 deg)
    assert ahead.min() == pytest.approx(1.2 / np.tan(np.radians(65.0)) + 0.08, abs=0.01)
    assert np.hypot(polygon[:, 0] - 1.0, polygon[:, 1] - 2.72).max() <= 4.0 + 1e-9
    oracle_map = OraclePerception(small_field(BLOCKING_WALL), 0.02, geometry)
    assert oracle_map.iou() == 0.0  # nothing mapped yet, one obstacle in the field
    assert oracle_map.observe(Pose2D(1.0, 2.8, -np.pi / 2), Pose2D(1.0, 2.8, -np.pi / 2))
    assert not oracle_map.seen()[int(2.7 / 0.02), int(1.0 / 0.02)]  # blind zone at the feet


def test_camera_loop_sees_the_wall_and_walks_around_it():
    # The wall blocking the direct line (a walk that never re-plans hits it, see above) must
    # be seen, mapped and avoided from a 96 x 72 picture.
    camera = pytest.importorskip("hpso_cpp.walking.camera")
    pytest.importorskip("hpso_cpp.walking.perception")
    pytest.importorskip("hpso_cpp.walking.ground_map")
    with WalkingSession(small_field(BLOCKING_WALL), "adult", visuals=True) as session:
        config = LoopConfig(
            perception="camera",
            resolution=RESOLUTION,
            replan_every=4,
            camera=camera.CameraConfig(width=96, height=72, renderer="tiny"),
        )
        result = run_loop_trial(session, config, seed=1)
    assert result.success, result.trial.detail
    assert result.render_ms > 0.0 and result.vision_ms > 0.0
    assert 0.3 < result.map_iou <= 1.0  # measured 0.57 .. 0.67 over seeds 0 .. 2
    assert any(not shapely.LineString(p).intersects(WALL_SHAPE) for p in result.paths)


@pytest.mark.parametrize(
    ("changes", "error"),
    [
        ({"perception": "lidar"}, ValueError),
        ({"replan_every": -1}, ValueError),
        ({"replan_every": 2.5}, TypeError),
        ({"on_change": "sometimes"}, ValueError),
        ({"skip_unchanged": 1}, TypeError),
        ({"replan_every": 0, "on_change": "never"}, ValueError),
        ({"noise_sigma": 3.0}, ValueError),  # the oracle takes no realism knobs
        ({"perception": "camera", "noise_sigma": -1.0}, ValueError),
        ({"perception": "camera", "lighting_gain": 0.0}, ValueError),
        ({"resolution": 0.0}, ValueError),
        ({"planner": "no-such-planner"}, ValueError),
        ({"localisation": "gps"}, ValueError),
        ({"planner_config": "fast"}, TypeError),
        ({"camera": "head"}, TypeError),
    ],
)
def test_bad_loop_config_raises(changes, error):
    with pytest.raises(error):
        LoopConfig(**changes)


def test_bad_trial_and_batch_arguments_raise(easy_session):
    with pytest.raises(TypeError):
        run_loop_trial("field")  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        run_loop_trial(easy_session, {"replan_every": 3})  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        run_loop_trial(easy_session, oracle(), seed=-1)
    with pytest.raises(TypeError):
        run_loop_trial(easy_session, oracle(), seed=1.5)  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        run_vision_batch(EASY, 0)
    with pytest.raises(TypeError):
        run_vision_batch(EASY, 2, config="oracle")  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        view_footprint((1.0, 2.0, 0.0), ViewGeometry())  # type: ignore[arg-type]
    with pytest.raises(ValueError):
        ViewGeometry(pitch_deg=95.0)


def test_vision_batch_summary_matches_its_trials(easy_session):
    batch = run_vision_batch(EASY, 2, config=oracle(), first_seed=3, workers=1, progress=False)
    assert [t.seed for t in batch.trials] == [3, 4]
    summary = batch.summary()
    assert summary["trials"] == 2
    assert summary["successes"] == sum(t.success for t in batch.trials)
    assert set(summary["time_ms_per_trial"]) == {"render", "vision", "planning", "walking", "total"}
    expected = np.mean([t.planning_ms for t in batch.trials])
    assert summary["time_ms_per_trial"]["planning"]["mean"] == pytest.approx(expected)
    single = run_loop_trial(easy_session, oracle(), seed=4)
    assert np.array_equal(single.trial.walked, batch.trials[1].trial.walked)


def test_cli_validate_vision_writes_its_json(tmp_path, capsys):
    field_file = tmp_path / "field.json"
    field_file.write_text(json.dumps(EASY.to_dict()))
    out = tmp_path / "vision.json"
    status = main(
        [
            "validate", str(field_file), "--vision", "--oracle", "--trials", "2", "--seed", "1",
            "--workers", "1", "--resolution", str(RESOLUTION), "--replan-every", "4",
            "--json", str(out), "--no-progress",
        ]
    )  # fmt: skip
    printed = capsys.readouterr().out
    record = json.loads(out.read_text())
    assert "| ground-truth map |" in printed and "| oracle loop |" in printed
    assert [row["label"] for row in record["rows"]] == ["ground-truth map", "oracle loop"]
    loop = record["loops"]["oracle loop"]
    assert [t["trial"]["seed"] for t in loop["trials"]] == [1, 2]
    assert [t["seed"] for t in record["ground_truth"]["trials"]] == [1, 2]
    assert status == (0 if loop["summary"]["success_rate"] >= 1.0 else 1)
    assert record["provenance"]["seed"] == 1 and "--vision" in record["provenance"]["command_line"]
    assert record["loop_config"]["perception"] == "oracle"
    assert record["loop_config"]["planner_config"] == record["planner_config"]
    assert main(["validate", str(field_file), "--vision", "--oracle", "--noise", "2"]) == 2


CLOSED = small_field(box("wall", 0.0, 1.9, 2.0, 2.0))  # a wall across the whole field ahead


def test_a_plan_with_no_way_on_the_mapped_ground_is_not_walked() -> None:
    """A wall across the whole field ahead: the first view maps it and the reachability check
    refuses the plan. The robot stops at the start with the refusal in its plan log rather
    than walk the straight line that the refused plan returns into the wall."""
    result = run_loop_trial(CLOSED, oracle(), seed=1)
    assert result.reason == "no_steps", result.trial.detail
    refused = result.plans[0]
    assert refused.no_way and (refused.status, refused.reach) == ("no_way", "apart")
    assert refused.note == f"{NO_WAY_NOTE} (apart)"
    assert not refused.adopted
    record = result.to_dict()
    assert record["plans"][0]["status"] == "no_way" and record["plans"][0]["reach"] == "apart"
    assert stopped_on_no_way(record)


def test_the_plans_record_their_status_and_a_walked_trial_no_refusal(easy_session) -> None:
    result = run_loop_trial(easy_session, oracle(), seed=3)
    assert result.plans and all(event.status == "found" for event in result.plans)
    assert all(event.reach == "joined" and not event.no_way for event in result.plans)
    assert not stopped_on_no_way(json.loads(result.to_json()))


def test_a_record_without_the_plans_status_is_read_by_its_note() -> None:
    """Trial records written before the plans carried their status: the note tells."""
    refused = {"step": 4, "note": f"{NO_WAY_NOTE} (apart)", "adopted": False}
    kept = {"step": 0, "note": "the current path is clear and not much longer"}
    assert stopped_on_no_way({"plans": [kept, refused]})
    assert not stopped_on_no_way({"plans": [kept]})
    assert not stopped_on_no_way({"plans": [kept | {"status": "found"}]})
    assert stopped_on_no_way({"plans": [kept | {"status": "no_way", "note": ""}]})
    assert not stopped_on_no_way({"step": 0})  # a record of a trial that made no plan
    spec = importlib.util.spec_from_file_location(
        "validate_maps", Path(__file__).resolve().parents[1] / "tools" / "validate_maps.py"
    )
    assert spec is not None and spec.loader is not None
    validate_maps = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(validate_maps)
    loops = {"camera loop": {"trials": [{"plans": [refused]}, {"plans": [kept]}]}}
    assert validate_maps._no_way({"loops": loops}) == f" ({NO_WAY_NOTE}: 1)"


def test_a_refused_plan_never_computes_the_potential_field(monkeypatch, easy_session) -> None:
    """The loop plans on lazy contexts: the reachability check refuses the closed map's plan
    before the field is computed, while a plan that searches computes it."""
    from hpso_cpp import planning

    built = []

    def kept_context(*args, **kwargs):
        built.append(make_context(*args, **kwargs))
        return built[-1]

    make_context = planning.context
    monkeypatch.setattr(planning, "context", kept_context)
    refused = run_loop_trial(CLOSED, oracle(), seed=1)
    assert [event.no_way for event in refused.plans] == [True] and len(built) == 1
    assert built[0].lazy_field and not built[0].field_computed
    walked = run_loop_trial(easy_session, oracle(), seed=3)
    assert len(built) == 1 + len(walked.plans)
    assert all(context.field_computed for context in built[1:])


def test_validate_reports_the_trials_stopped_on_no_way(capsys) -> None:
    from hpso_cpp.commands.runs import _report_no_way

    refused = run_loop_trial(CLOSED, oracle(), seed=1)
    _report_no_way([refused], "oracle")
    printed = capsys.readouterr().out
    assert printed.startswith(f"seed 1: stopped after 0 steps, {NO_WAY_NOTE} (apart): the oracle")
    _report_no_way([dataclasses.replace(refused, plans=())], "oracle")
    assert capsys.readouterr().out == ""


def test_the_start_scan_sees_a_wall_in_the_blind_zone() -> None:
    """A wall 0.45 m ahead of the start, nearer than the camera's view reaches down: without
    the start scan it is never seen and the robot walks into it; the scan's views with the
    head tilted down map it, and the robot walks round it."""
    near = small_field(box("wall", 0.55, 2.25, 1.45, 2.35))
    blind = run_loop_trial(near, oracle(), seed=1)
    assert blind.reason == "contact"
    scanned = run_loop_trial(near, oracle(start_scan=8), seed=1)
    assert scanned.success, scanned.trial.detail
    assert scanned.frames == scanned.trial.steps + 1 + 8  # the scan, the start, each step
