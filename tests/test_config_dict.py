"""The one conversion between the bound configuration structs and plain dicts
(hpso_cpp.planning.config_to_dict / config_from_dict), and the shared runner and checks."""

from __future__ import annotations

import concurrent.futures
import json
import pickle

import pytest

from hpso_cpp import _checks, _core, _runner, planning


def test_planner_config_round_trips_every_field() -> None:
    config = _core.PlannerConfig(
        particles=7,
        iterations=42,
        refine=True,
        corridor_seed=True,
        corridor=_core.CorridorConfig(cell=5),
        fuzzy=_core.FuzzyConfig(w_big=0.8),
        snapshot_iterations=[0, 5],
    )
    config.pso.inertia = 0.25
    record = planning.config_to_dict(config)
    json.dumps(record)  # plain values only
    assert record["particles"] == 7 and record["corridor"]["cell"] == 5
    assert record["fuzzy"]["w_big"] == pytest.approx(0.8)
    back = planning.config_from_dict(_core.PlannerConfig, pickle.loads(pickle.dumps(record)))
    assert planning.config_to_dict(back) == record
    # every read-write property of the struct is in the record, nested structs included
    assert set(record) == set(planning.config_fields(_core.PlannerConfig))
    assert set(record["pso"]) == set(planning.config_fields(_core.PsoParams))


def test_enums_go_by_label() -> None:
    config = _core.FieldConfig(repulsion=_core.RepulsionForm.CENTROID)
    record = planning.config_to_dict(config)
    assert record["repulsion"] == "centroid"  # the label of the core's to_dict
    back = planning.config_from_dict(_core.FieldConfig, record)
    assert back.repulsion == _core.RepulsionForm.CENTROID
    with pytest.raises(ValueError, match="repulsion must be one of"):
        planning.config_from_dict(_core.FieldConfig, {"repulsion": "sideways"})


def test_partial_updates_keep_the_other_fields() -> None:
    base = _core.PlannerConfig(iterations=60, refine=True)
    changed = planning.config_from_dict(
        _core.PlannerConfig, planning.nested({"pso.inertia": 0.5, "vertices": 6.0}), base=base
    )
    assert changed.pso.inertia == pytest.approx(0.5) and changed.vertices == 6
    assert changed.iterations == 60 and changed.refine
    assert changed.pso.social == pytest.approx(base.pso.social)
    assert base.pso.inertia != pytest.approx(0.5)  # the base is not modified
    copy = planning.copy_config(base)
    copy.iterations = 1
    assert base.iterations == 60


def test_bad_keys_and_values_are_refused_by_name() -> None:
    with pytest.raises(ValueError, match="unknown PlannerConfig field 'nonsense'"):
        planning.config_from_dict(_core.PlannerConfig, {"nonsense": 1})
    with pytest.raises(ValueError, match="unknown PsoParams field 'speed'"):
        planning.config_from_dict(_core.PlannerConfig, {"pso": {"speed": 1}})
    with pytest.raises(ValueError, match="iterations must be a whole number"):
        planning.config_from_dict(_core.PlannerConfig, {"iterations": 2.5})
    with pytest.raises(TypeError):
        planning.config_from_dict(_core.PlannerConfig, {"refine": "yes"})
    with pytest.raises(ValueError):  # validate() runs on the result
        planning.config_from_dict(_core.PlannerConfig, {"particles": 0})
    with pytest.raises(TypeError, match="configuration struct"):
        planning.config_to_dict(object())
    with pytest.raises(ValueError, match="set whole"):
        planning.nested({"pso": 1, "pso.inertia": 0.5})


def _square(value: int) -> int:
    return value * value


@pytest.mark.parametrize("workers", [1, 2])
def test_execute_returns_results_in_task_order(workers: int) -> None:
    seen: list[int] = []

    def note(result: int) -> str:
        seen.append(result)
        return f"{len(seen)} done"

    tasks = list(range(20))
    out = _runner.execute(_square, tasks, None, workers, False, "squares", on_done=note)
    assert out == [t * t for t in tasks]
    assert sorted(seen) == out
    with concurrent.futures.ThreadPoolExecutor(3) as pool:
        assert _runner.execute(_square, tasks, pool, 0, False) == out


def test_chunks_and_worker_count() -> None:
    assert _runner.chunks(list(range(10)), 4) == [[0, 1, 2], [3, 4, 5], [6, 7, 8], [9]]
    assert _runner.chunks([], 4) == []
    assert _runner.worker_count(0, 1) == 1 and _runner.worker_count(5, 3) == 3
    assert _runner.json_safe({"a": [float("nan"), 1.0, float("inf")]}) == {"a": [None, 1.0, None]}


def test_one_seed_checker() -> None:
    assert _checks.seed(None) is None and _checks.seed(2**64 - 1) == 2**64 - 1
    with pytest.raises(ValueError, match=r"seed must be in \[0, 2\*\*64\)"):
        _checks.seed(2**64)
    with pytest.raises(ValueError, match="non-negative"):
        _checks.required_seed(-1)
    with pytest.raises(TypeError, match="an integer, got NoneType"):
        _checks.required_seed(None)
    with pytest.raises(TypeError, match="integer or None, got bool"):
        _checks.seed(True)
    with pytest.raises(ValueError, match=r"in \[0, 7\)"):
        _checks.draw_seed(7, limit=7)
    assert 0 <= _checks.draw_seed(None, limit=7) < 7
    with pytest.raises(ValueError, match="count must be >= 1"):
        _checks.count(0, "count", 1)
