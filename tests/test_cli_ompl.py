"""``hpso plan --method rrt-connect|rrt-star|informed-rrt-star|bit-star``: the OMPL peers as
methods of the command line."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import hpso_cpp as h
from hpso_cpp.cli import main


def test_rrt_connect_plans_the_default_field_with_its_status(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("ompl")
    out = tmp_path / "plan.json"
    argv = ["plan", "--method", "rrt-connect", "--time-budget", "2", "--seed", "3"]
    figure = tmp_path / "plan.png"
    argv += ["--plot", str(figure), "--dpi", "40", "--curve", str(tmp_path / "curve.png")]
    assert main([*argv, "--json", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "rrt-connect: exact solution (collision free, ends on the finish line)" in printed
    assert figure.stat().st_size > 5_000 and not (tmp_path / "curve.png").exists()
    assert "--curve need a swarm; the rrt-connect planner has none" in printed
    record = json.loads(out.read_text())
    assert record["method"] == "rrt-connect" and record["status"] == "exact"
    assert record["exact"] and record["solved"] and record["time_budget_s"] == 2.0
    problem = h.default_problem()
    check = h.path_fitness(problem, record["path"])
    assert check.collision_free and record["collision_free"]
    assert record["length"] == pytest.approx(check.length)
    assert record["length_m"] == pytest.approx(check.length * problem.map.resolution)
    assert record["ratio"] >= 0.99  # L* of the polygons at margin 0 bounds it from below


def test_an_anytime_planner_spends_its_budget(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    pytest.importorskip("ompl")
    out = tmp_path / "plan.json"
    argv = ["plan", "--method", "bit-star", "--time-budget", "0.3", "--seed", "1"]
    status = main([*argv, "--json", str(out)])
    record = json.loads(out.read_text())
    assert record["status"] in ("exact", "approximate", "unsolved")
    assert status == (0 if record["success"] else 1)
    assert record["solve_ms"] >= 300.0  # BIT* runs to its budget, it has no first-solution stop
    assert "budget 0.3 s" in capsys.readouterr().out


def test_ompl_missing_is_a_clear_error(
    monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    from hpso_cpp.experiments import peers

    def missing() -> None:
        raise ImportError("hpso_cpp.experiments.peers needs OMPL; pip install hpso_cpp[peers]")

    monkeypatch.setattr(peers, "import_ompl", missing)
    assert main(["plan", "--method", "rrt-star"]) == 2
    error = capsys.readouterr().err
    assert "--method rrt-star" in error and "pip install hpso_cpp[peers]" in error


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--time-budget", "1"], "the swarm methods take --time-budget-ms"),
        (["--method", "rrt-connect", "--time-budget", "0"], "--time-budget"),
        (["--method", "rrt-connect", "--time-budget", "nan"], "--time-budget"),
    ],
)
def test_time_budget_is_checked(
    argv: list[str], message: str, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["plan", *argv]) == 2
    assert message in capsys.readouterr().err
