"""The hpso command line, called in-process through main(argv)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import pytest

import hpso_cpp as h
from conftest import VerdictProbe
from hpso_cpp import _core, fields
from hpso_cpp.cli import EXIT_NO_WAY, main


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
    # In the map's world frame: x right and y up from the lower-left corner, cell centres.
    assert data["obstacles"][0]["centroid_m"] == pytest.approx([0.30, 0.35])
    assert data["obstacles"][0]["area_m2"] == pytest.approx(0.04)
    assert data["frame"]["origin"] == [0.0, 0.0, 0.0]


def test_score_json_and_csv_agree_with_the_api(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    problem = h.default_problem()
    path = [[174.5, 439.5], [60.0, 300.0], [60.0, 200.0], [174.5, 39.5]]
    expected = h.path_fitness(problem, path)
    (tmp_path / "p.json").write_text(json.dumps({"path": path}))
    (tmp_path / "p.csv").write_text("x,y\n" + "\n".join(f"{x},{y}" for x, y in path))
    for name in ("p.json", "p.csv"):
        assert main(["score", str(tmp_path / name), "--pixels", "--json"]) == 0
        record = json.loads(capsys.readouterr().out)
        assert record["fitness"] == pytest.approx(expected.fitness)
        assert record["touch"] == expected.touch
        assert record["collision_free"] == expected.collision_free
        assert record["provenance"]["hpso_cpp_version"] == h.__version__
        assert record["fitness_config"] == h.FitnessConfig().to_dict()


def test_errors_are_one_line_and_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["score", str(tmp_path / "missing.json")]) == 2
    assert "not found" in capsys.readouterr().err
    (tmp_path / "bad.json").write_text(json.dumps([[1, 2, 3]]))
    assert main(["score", str(tmp_path / "bad.json")]) == 2
    assert "expected a list" in capsys.readouterr().err
    (tmp_path / "out.json").write_text(json.dumps([[1, 1], [5000, 1]]))
    assert main(["score", str(tmp_path / "out.json")]) == 2
    assert "path vertex 1 (5000.000, 1.000) m lies off the map" in capsys.readouterr().err
    assert main(["score", str(tmp_path / "out.json"), "--pixels"]) == 2
    assert "path vertex 1 (5000, 1) px lies off the map" in capsys.readouterr().err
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


def test_plan_writes_json_and_figures(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = {name: tmp_path / "out" / name for name in ("plan.json", "plan.png", "conv.png", "c.png")}
    argv = ["plan", "--seed", "1", "--iterations", "60", "--restarts", "1", "--dpi", "40"]
    argv += ["--json", str(out["plan.json"]), "--plot", str(out["plan.png"])]
    argv += ["--convergence", str(out["conv.png"]), "--curve", str(out["c.png"])]
    status = main(argv)
    record = json.loads(out["plan.json"].read_text())
    assert status == (0 if record["collision_free"] else 1)
    for name in ("plan.png", "conv.png", "c.png"):
        assert out[name].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"

    problem = h.default_problem()
    config = h.PlannerConfig(iterations=60, max_restarts=1)
    expected = h.plan(problem, config, "h-pso", 1)
    assert record["method"] == "h-pso" and record["seed"] == 1
    assert record["status"] == expected.status.label
    assert record["fitness"] == expected.fitness
    np.testing.assert_array_equal(record["path"], expected.path)
    assert record["length_m"] == pytest.approx(expected.length * problem.map.resolution)
    assert record["planner_config"]["iterations"] == 60
    assert len(record["history"]["best_fitness"]) == (expected.restarts + 1) * 61
    printed = capsys.readouterr().out
    assert f"fitness {expected.fitness:.3f}" in printed and "seed 1" in printed
    # On the built-in field the exact optimum is known: L* and the plan's ratio to it.
    spec = _core.parse_field_spec(json.dumps(fields.default_field().to_dict()))
    optimum = _core.field_shortest_path(spec, problem.map.resolution).length
    assert record["optimal_length_px"] == pytest.approx(optimum)
    if record["collision_free"]:
        assert record["length_over_optimum"] == pytest.approx(expected.length / optimum)
        assert record["length_over_optimum"] >= 0.99  # raster vs polygons: see optimal.hpp
    assert f"L* = {optimum:.1f} px" in printed
    # The raster bracket around it, and the plan's clearance on the polygons.
    floor = _core.field_shortest_path(spec, 0.01, -_core.RASTER_COVER_BOUND).length
    safe = _core.field_shortest_path(spec, 0.01, _core.RASTER_SAFE_MARGIN).length
    assert record["optimal_floor_px"] == pytest.approx(floor) and floor < optimum < safe
    assert record["optimal_safe_px"] == pytest.approx(safe)
    if record["collision_free"]:
        assert record["length_over_safe"] == pytest.approx(expected.length / safe)
        assert expected.length >= floor
        assert record["polygon_clearance_margin_px"] > -_core.RASTER_COVER_BOUND
    assert f"L*floor = {floor:.1f} px" in printed and f"L*safe = {safe:.1f} px" in printed
    margin = record["polygon_clearance_margin_px"]
    line = f"clearance from the field's polygons beyond w/2: {margin:+.2f} px"
    # Printed only when the plan comes closer to a polygon than w/2, with the reason.
    assert (line in printed) == (margin < 0)
    if margin < 0 and record["collision_free"]:
        assert f"{_core.RASTER_COVER_BOUND:g} px the raster allows" in printed


def test_plan_json_records_version_command_and_every_config(tmp_path: Path) -> None:
    from hpso_cpp.planning import config_from_dict
    from hpso_cpp.provenance import package_version

    target = tmp_path / "plan.json"
    argv = ["plan", "--seed", "5", "--iterations", "40", "--refine", "--stall", "7"]
    argv += ["--repulsion", "centroid", "--json", str(target)]
    main(argv)
    record = json.loads(target.read_text())
    provenance = record["provenance"]
    assert provenance["hpso_cpp_version"] == package_version() == h.__version__
    assert provenance["command_line"] == ["hpso", *argv] and provenance["seed"] == 5
    commit = provenance["git_commit"]
    assert commit is None or len(commit.split("-")[0]) == 40
    planner = config_from_dict(h.PlannerConfig, record["planner_config"])
    field_config = config_from_dict(h.FieldConfig, record["field_config"])
    fitness = config_from_dict(h.FitnessConfig, record["fitness_config"])
    assert planner.iterations == 40 and planner.refine and planner.stall_iterations == 7
    assert field_config.repulsion == h.RepulsionForm.CENTROID
    # The recorded configs replan the same path.
    from hpso_cpp.planning import context as planning_context

    context = planning_context(h.default_problem(), field_config, fitness)
    again = h.plan(context, planner, record["method"], record["seed"])
    np.testing.assert_array_equal(again.path, np.asarray(record["path"]))
    assert again.fitness == record["fitness"]


def test_plan_config_file_round_trip_and_overrides(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from hpso_cpp.commands.config_file import read_config_file

    assert main(["plan", "--iterations", "33", "--w-big", "0.7", "--print-config"]) == 0
    printed = capsys.readouterr().out
    config_file = tmp_path / "plan.toml"
    config_file.write_text(printed)
    values = read_config_file(config_file)
    assert values["planner"]["iterations"] == 33 and values["planner"]["fuzzy"]["w_big"] == 0.7
    # The file's settings, printed back unchanged, then a flag overriding one of them.
    assert main(["plan", "--config", str(config_file), "--print-config"]) == 0
    assert capsys.readouterr().out == printed
    assert main(["plan", "--config", str(config_file), "--particles", "4", "--print-config"]) == 0
    overridden = capsys.readouterr().out
    assert "particles = 4" in overridden and "iterations = 33" in overridden
    assert main(["plan", "--config", str(config_file), "--print-config", "json"]) == 0
    as_json = json.loads(capsys.readouterr().out)
    assert as_json["planner"]["iterations"] == 33 and as_json["method"] == "h-pso"
    json_file = tmp_path / "plan.json"
    json_file.write_text(json.dumps(as_json | {"seed": 2}))
    target = tmp_path / "out.json"
    main(["plan", "--config", str(json_file), "--json", str(target)])
    record = json.loads(target.read_text())
    assert record["seed"] == 2 and record["planner_config"]["iterations"] == 33
    # Unknown keys are refused by name, at the top and inside a table.
    bad = tmp_path / "bad.toml"
    bad.write_text("methd = 'h-pso'\n")
    assert main(["plan", "--config", str(bad)]) == 2
    assert "unknown key 'methd'" in capsys.readouterr().err
    bad.write_text("[planner]\niteratons = 3\n")
    assert main(["plan", "--config", str(bad)]) == 2
    assert "'iteratons'" in capsys.readouterr().err
    assert main(["plan", "--config", str(tmp_path / "missing.toml")]) == 2


def test_plan_keeps_a_config_files_record_history(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    config_file = tmp_path / "plan.toml"
    argv = ["plan", "--config", str(config_file), "--seed", "1"]
    out = tmp_path / "plan.json"
    # Without the key --json turns the history on (and --print-config leaves the key out).
    config_file.write_text("[planner]\niterations = 20\nmax_restarts = 0\n")
    assert main([*argv, "--print-config"]) == 0
    assert "record_history" not in capsys.readouterr().out
    main([*argv, "--json", str(out)])
    record = json.loads(out.read_text())
    assert record["planner_config"]["record_history"] is True
    assert len(record["history"]["best_fitness"]) == 21
    traced_path = record["path"]
    # record_history = false is kept: the same plan, written without its history.
    config_file.write_text("[planner]\niterations = 20\nmax_restarts = 0\nrecord_history = false\n")
    assert main([*argv, "--print-config"]) == 0
    assert "record_history = false" in capsys.readouterr().out
    main([*argv, "--json", str(out)])
    record = json.loads(out.read_text())
    assert record["planner_config"]["record_history"] is False
    assert record["history"] is None and record["path"] == traced_path
    # The figures that draw the history are refused before any planning (exit 2).
    capsys.readouterr()
    for figure in ("--curve", "--convergence"):
        assert main([*argv, figure, str(tmp_path / "figure.png")]) == 2
        error = capsys.readouterr().err
        assert f"{figure} cannot be drawn" in error
        assert "record_history = false" in error
        assert not (tmp_path / "figure.png").exists()


def test_print_config_keeps_the_map_options_and_replans_the_same_plan(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    walls = Path(__file__).parent / "data" / "walls_to_border.png"
    options = [str(walls), "--start", "1.3", "0.3", "--goal", "3.7", "2.7", "--edge", "free"]
    options += ["--margin", "0.02", "--seed", "3", "--corridor", "--refine", "--stall", "5"]
    assert main(["plan", *options, "--print-config"]) == 0
    config_file = tmp_path / "sub" / "plan.toml"
    config_file.parent.mkdir()
    config_file.write_text(capsys.readouterr().out)
    text = config_file.read_text()
    for line in ('edge = "free"', "margin = 0.02", "start = [1.3, 0.3]", 'gate = "obstacle"'):
        assert line in text
    direct, from_file = tmp_path / "direct.json", tmp_path / "from_file.json"
    assert main(["plan", *options, "--json", str(direct)]) == 0
    assert main(["plan", "--config", str(config_file), "--json", str(from_file)]) == 0
    a, b = json.loads(direct.read_text()), json.loads(from_file.read_text())
    assert a["path"] == b["path"] and a["safety_width_px"] == b["safety_width_px"] == 44.0
    # An option on the command line overrides the file's map options too.
    assert main(["plan", "--config", str(config_file), "--edge", "obstacle", "--print-config"]) == 0
    assert 'edge = "obstacle"' in capsys.readouterr().out
    # A relative map file is read from the config file's folder.
    config_file.write_text(text.replace(f'file = "{walls}"', 'file = "../walls.png"'))
    (tmp_path / "walls.png").write_bytes(walls.read_bytes())
    assert main(["plan", "--config", str(config_file), "--json", str(from_file)]) == 0
    assert json.loads(from_file.read_text())["path"] == a["path"]
    capsys.readouterr()
    # The OMPL budget, the gate, the colours and unknown cells are settings too.
    argv = ["plan", "--method", "bit-star", "--time-budget", "2", "--gate", "crawl"]
    assert main([*argv, "--unknown-free", "--print-config"]) == 0
    printed = capsys.readouterr().out
    for line in (
        'method = "bit-star"',
        "time_budget = 2.0",
        'gate = "crawl"',
        "unknown_free = true",
    ):
        assert line in printed
    config_file.write_text(printed)
    assert main(["plan", "--config", str(config_file), "--print-config"]) == 0
    assert capsys.readouterr().out == printed
    # Map values the options would refuse are refused by name.
    config_file.write_text('[map]\nedge = "wall"\n')
    assert main(["plan", "--config", str(config_file)]) == 2
    assert "map.edge must be one of obstacle, free" in capsys.readouterr().err
    config_file.write_text("[map]\nstart = 3\n")
    assert main(["plan", "--config", str(config_file)]) == 2
    assert "map.start must be a list of numbers" in capsys.readouterr().err
    config_file.write_text("[map]\nmargn = 3\n")
    assert main(["plan", "--config", str(config_file)]) == 2
    assert "unknown key 'margn' in [map]" in capsys.readouterr().err


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    found = {}
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            found.update(action.choices)
    return found


def test_every_option_of_every_command_has_a_help_text() -> None:
    from hpso_cpp.cli import build_parser

    parser = build_parser()
    commands = _subparsers(parser)
    assert {"field", "score", "plan", "table5", "validate"} <= set(commands)
    for name, subparser in commands.items():
        for action in subparser._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            where = f"hpso {name} {'/'.join(action.option_strings) or action.dest}"
            assert action.help and action.help.strip(), f"{where} has no help text"
        text = subparser.format_help()
        assert "(default:" in text, f"hpso {name} --help shows no defaults"


def test_help_shows_defaults_and_one_vocabulary(capsys: pytest.CaptureFixture[str]) -> None:
    from hpso_cpp.cli import build_parser

    commands = _subparsers(build_parser())
    plan_help = " ".join(commands["plan"].format_help().split())
    assert "--iterations ITERATIONS E per attempt (default: 300)" in plan_help
    validate_help = " ".join(commands["validate"].format_help().split())
    assert "--method METHOD, --planner METHOD" in validate_help
    corridor = next(a for a in commands["validate"]._actions if "--corridor" in a.option_strings)
    for option in ("--iterations", "--particles", "--restarts"):  # validate has none of them
        assert option not in corridor.help
    with pytest.raises(SystemExit) as stopped:
        build_parser().parse_args(["--version"])
    assert stopped.value.code == 0 and capsys.readouterr().out.startswith("hpso ")
    args = build_parser().parse_args(["validate", "--planner", "pso-pfn"])
    assert args.method == "pso-pfn"


def test_plan_convergence_snapshots_are_clipped_to_the_iterations() -> None:
    from hpso_cpp.cli import default_snapshot_iterations

    assert default_snapshot_iterations(300) == [0, 5, 20, 300]
    assert default_snapshot_iterations(12) == [0, 5, 12]
    assert default_snapshot_iterations(0) == [0]


def test_plan_on_a_map_file_draws_a_seed(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bitmap = np.zeros((60, 50), np.uint8)
    bitmap[30:33, 10:30] = 1
    np.save(tmp_path / "map.npy", bitmap)
    summary = tmp_path / "plan.json"
    argv = ["plan", str(tmp_path / "map.npy"), "--safety-width", "0.05", "--iterations", "30"]
    argv += ["--start", "0.25", "0.05", "--goal", "0.25", "0.55"]  # metres, y up
    status = main([*argv, "--method", "pso-native", "--json", str(summary)])
    record = json.loads(summary.read_text())
    assert status == (0 if record["collision_free"] else 1)  # the drawn seed decides
    assert record["method"] == "pso-native" and record["safety_width_px"] == pytest.approx(5.0)
    assert "optimal_length_px" not in record  # a bitmap has no polygons to compute L* on
    assert isinstance(record["seed"], int) and f"seed {record['seed']}" in capsys.readouterr().out


def test_plan_exits_3_at_once_when_no_free_path_can_exist(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bitmap = np.zeros((40, 30), np.uint8)
    bitmap[20:22, :] = 1
    np.save(tmp_path / "wall.npy", bitmap)
    argv = ["plan", str(tmp_path / "wall.npy"), "--iterations", "100000", "--seed", "2"]
    argv += ["--safety-width", "0.04", "--start", "0.15", "0.05", "--goal", "0.15", "0.35"]
    assert main(argv) == EXIT_NO_WAY == 3
    captured = capsys.readouterr()
    assert "no way: no collision-free path joins the start (0.150, 0.050) m" in captured.err
    assert "h-pso:" not in captured.out  # refused before planning
    # A gap in the wall opens a way: the request passes and the planner runs.
    bitmap[20:22, 10:18] = 0
    np.save(tmp_path / "wall.npy", bitmap)
    assert main([*argv[:3], "10", *argv[4:]]) in (0, 1)


def test_plan_reads_the_verdict_of_its_planning_context(
    tmp_path: Path, verdict_probe: VerdictProbe, capsys: pytest.CaptureFixture[str]
) -> None:
    """hpso plan checks the way on the context its plan runs on: the verdict is computed once,
    by the context, never on the bare problem; a refused request leaves the field uncomputed."""
    contexts = verdict_probe.contexts
    bitmap = np.zeros((40, 30), np.uint8)
    bitmap[20:22, :] = 1
    np.save(tmp_path / "wall.npy", bitmap)
    argv = ["plan", str(tmp_path / "wall.npy"), "--iterations", "20", "--seed", "2"]
    argv += ["--safety-width", "0.04", "--start", "0.15", "0.05", "--goal", "0.15", "0.35"]
    assert main(argv) == EXIT_NO_WAY
    assert "no way: no collision-free path joins the start" in capsys.readouterr().err
    assert len(contexts) == 1 and contexts[0].reachability == _core.Reach.APART
    assert not contexts[0].field_computed
    bitmap[20:22, 10:18] = 0  # a gap: the request passes, the field is computed and planned on
    np.save(tmp_path / "wall.npy", bitmap)
    assert main(argv) in (0, 1)
    assert "potential field" in capsys.readouterr().out
    assert len(contexts) == 2 and contexts[1].field_computed
    assert verdict_probe.bare_verdicts == []


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--method", "a-star"], "unknown method 'a-star'; known: h-pso"),
        (["--seed", "-3"], "seed must be in"),
        (["--particles", "0"], "particles (M) must be >= 1"),
        (["--w-big", "0.3"], "w_big must be in [0.5, 1]"),
        (["--start", "1", "2", "3"], "--start takes 2 numbers"),
    ],
)
def test_plan_bad_input_is_one_line_and_exit_2(
    argv: list[str], message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    summary = tmp_path / "never.json"
    assert main(["plan", *argv, "--json", str(summary)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("hpso plan: error: ") and message in err
    assert err.count("\n") == 1
    assert not summary.exists()


def _field_file(tmp_path: Path, name: str, obstacles: list[dict[str, object]]) -> Path:
    """A 3 x 3 m field JSON for a 0.4 m robot, start at the bottom, finish line at the top."""
    field = {
        "name": name,
        "width": 3.0,
        "height": 3.0,
        "start": [1.5, 0.3],
        "finish": [[0.0, 2.7], [3.0, 2.7]],
        "safety_width": 0.4,
        "obstacles": obstacles,
    }
    path = tmp_path / f"{name}.json"
    path.write_text(json.dumps(field))
    return path


def _strict_json(text: str) -> dict[str, object]:
    def reject(constant: str) -> None:
        raise AssertionError(f"not JSON: {constant}")

    record: dict[str, object] = json.loads(text, parse_constant=reject)
    return record


def test_plan_on_a_field_without_obstacles_writes_strict_json(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    summary = tmp_path / "plan.json"
    argv = ["plan", str(_field_file(tmp_path, "empty", [])), "--iterations", "20", "--seed", "1"]
    assert main([*argv, "--json", str(summary)]) == 0
    record = _strict_json(summary.read_text())  # infinite clearance is recorded as null
    assert record["polygon_clearance_margin_px"] is None
    assert record["optimal_floor_px"] == pytest.approx(record["optimal_length_px"])
    assert "clearance on the polygons" not in capsys.readouterr().out


def test_plan_through_a_gap_the_safe_margin_closes(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # A wall across the field with a gap 0.5 px wider than the robot: L* passes, L* at the
    # raster's safe margin (w + 2.6 px) does not.
    wall = [
        {"kind": "wall", "polygon": [[0.0, 1.45], [1.3, 1.45], [1.3, 1.55], [0.0, 1.55]]},
        {"kind": "wall", "polygon": [[1.705, 1.45], [3.0, 1.45], [3.0, 1.55], [1.705, 1.55]]},
    ]
    summary = tmp_path / "plan.json"
    argv = ["plan", str(_field_file(tmp_path, "gap", wall)), "--iterations", "20", "--seed", "1"]
    assert main([*argv, "--restarts", "0", "--json", str(summary)]) in (0, 1)
    record = _strict_json(summary.read_text())
    assert record["optimal_length_px"] is not None and record["optimal_safe_px"] is None
    assert record["length_over_safe"] is None
    assert "L*safe = none at that margin" in capsys.readouterr().out


def test_drawn_seeds_have_one_width_everywhere(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from hpso_cpp import _checks, planning
    from hpso_cpp.experiments import peers

    target = tmp_path / "plan.json"
    main(["plan", "--iterations", "5", "--json", str(target)])
    record = json.loads(target.read_text())
    assert 0 <= record["seed"] < 2**31 and record["provenance"]["seed"] == record["seed"]
    result = planning.plan(h.default_problem(), h.PlannerConfig(iterations=1))
    assert 0 <= result.seed < 2**31
    assert 0 <= peers._check_seed(None) < 2**31
    drawn: list[int] = []
    real = _checks.draw_seed

    def spy(value: object, *args: object, **kwargs: object) -> int:
        drawn.append(real(value, *args, **kwargs))  # type: ignore[arg-type]
        return drawn[-1]

    # validate draws its seed through the same function (stopped before any walking).
    monkeypatch.setattr(_checks, "draw_seed", spy)
    bitmap = tmp_path / "map.npy"
    np.save(bitmap, np.zeros((20, 20), dtype=np.uint8))
    field_file = tmp_path / "field.json"
    field_file.write_text(json.dumps(fields.default_field().to_dict()))
    assert main(["validate", str(field_file), "--trials", "0"]) == 2  # trials must be >= 1
    assert drawn and all(0 <= seed < 2**31 for seed in drawn)


def test_quiet_and_verbose_set_the_log_level(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import logging

    argv = ["plan", "--seed", "1", "--iterations", "2000", "--restarts", "3", "--stall", "1"]
    main([*argv, "--verbose"])
    err = capsys.readouterr().err
    assert logging.getLogger("hpso_cpp").level == logging.DEBUG
    assert "planning: up to 8000 iterations" in err and "planned" in err and "\r" not in err
    main([*argv, "--quiet"])
    assert logging.getLogger("hpso_cpp").level == logging.ERROR
    assert capsys.readouterr().err == ""
    main(argv)
    assert capsys.readouterr().err == ""  # warnings only, and no bar off a terminal


def test_git_commit_is_none_outside_a_checkout(monkeypatch: pytest.MonkeyPatch) -> None:
    import subprocess

    from hpso_cpp import provenance

    def failing(*args: object, **kwargs: object) -> None:
        raise FileNotFoundError("git")

    provenance.git_commit.cache_clear()
    monkeypatch.setattr(subprocess, "run", failing)
    try:
        assert provenance.git_commit() is None
        assert provenance.provenance(3)["git_commit"] is None
    finally:
        provenance.git_commit.cache_clear()


def test_output_paths_that_are_folders_and_zero_steps_give_one_line_errors(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["field", "--json", str(tmp_path)]) == 2
    error = capsys.readouterr().err
    assert error.startswith("hpso field: error:") and "Traceback" not in error
    with pytest.raises(SystemExit) as exit_info:
        main(["field", "--quiver-step", "0", "--out", str(tmp_path / "f.png")])
    assert exit_info.value.code == 2
    assert "must be at least 1" in capsys.readouterr().err


def test_a_closed_standard_output_ends_quietly() -> None:
    import subprocess
    import sys

    script = (
        "import sys\n"
        "from hpso_cpp.cli import main\n"
        "sys.stdout.close = lambda: None\n"
        "class Closed:\n"
        "    def write(self, text):\n"
        "        raise BrokenPipeError(32, 'Broken pipe')\n"
        "    def flush(self):\n"
        "        pass\n"
        "    def fileno(self):\n"
        "        return sys.__stdout__.fileno()\n"
        "sys.stdout = Closed()\n"
        "raise SystemExit(main(['field']))\n"
    )
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert done.returncode == 1
    assert "Traceback" not in done.stderr
