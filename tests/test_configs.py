"""Configs as values: repr, equality, to_dict / from_dict, pickling and copying.

Every config class and its dict form come from one member list per struct in C++
(cpp/include/hpso/describe.hpp); the last tests compare those lists with the structs the
headers declare, so a member added to a struct and not to its list fails here.
"""

from __future__ import annotations

import copy
import json
import pickle
import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import hpso_cpp as h
from hpso_cpp import _core

HEADERS = Path(__file__).resolve().parents[1] / "cpp" / "include" / "hpso"

CONFIGS: list[type[Any]] = [
    _core.PlannerConfig,
    _core.PsoParams,
    _core.GsaParams,
    _core.GaParams,
    _core.FuzzyConfig,
    _core.RefineConfig,
    _core.CorridorConfig,
    _core.PotentialFieldConfig,
    _core.FitnessConfig,
    _core.SegmentationConfig,
    _core.ColourClass,
    _core.HsvRange,
]
RESULTS: list[type[Any]] = [_core.FitnessResult, _core.RefineStats, _core.CorridorStats]


def _changed_planner_config() -> _core.PlannerConfig:
    """A PlannerConfig with a non-default value in every kind of field."""
    config = _core.PlannerConfig(
        particles=7,
        iterations=40,
        refine=True,
        stall_iterations=5,
        corridor_seed=True,
        corridor_spread=2.5,
        snapshot_iterations=[0, 3],
    )
    config.pso.inertia = 0.45
    config.fuzzy.w_big = 0.9
    config.corridor.cell = 5
    return config


@pytest.mark.parametrize("cls", CONFIGS, ids=lambda c: c.__name__)
def test_round_trip_through_a_dict(cls: type[Any]) -> None:
    config = cls()
    as_dict = config.to_dict()
    assert json.loads(json.dumps(as_dict)) == as_dict  # plain values only
    again = cls.from_dict(as_dict)
    assert again == config
    assert again.to_dict() == as_dict
    assert cls.from_dict({}) == config  # missing keys keep their defaults


def test_changed_planner_config_round_trips_with_nested_dicts() -> None:
    config = _changed_planner_config()
    as_dict = config.to_dict()
    assert as_dict["pso"]["inertia"] == 0.45
    assert as_dict["snapshot_iterations"] == [0, 3]
    again = _core.PlannerConfig.from_dict(json.loads(json.dumps(as_dict)))
    assert again == config
    assert again != _core.PlannerConfig()
    assert again.fuzzy.w_big == 0.9 and again.corridor.cell == 5


def test_enum_members_are_labels_in_the_dict() -> None:
    config = _core.PotentialFieldConfig(repulsion=_core.RepulsionForm.CENTROID)
    assert config.to_dict()["repulsion"] == "centroid"
    assert _core.PotentialFieldConfig.from_dict({"repulsion": "centroid"}) == config
    member = _core.PotentialFieldConfig.from_dict({"repulsion": _core.RepulsionForm.CENTROID})
    assert member == config
    with pytest.raises(ValueError, match="sideways"):
        _core.PotentialFieldConfig.from_dict({"repulsion": "sideways"})


@pytest.mark.parametrize("cls", CONFIGS, ids=lambda c: c.__name__)
def test_pickle_copy_and_deepcopy_give_equal_independent_values(cls: type[Any]) -> None:
    config = _changed_planner_config() if cls is _core.PlannerConfig else cls()
    for clone in (pickle.loads(pickle.dumps(config)), copy.copy(config), copy.deepcopy(config)):
        assert clone == config
        assert clone is not config
    if cls is _core.PlannerConfig:
        clone = copy.deepcopy(config)
        clone.pso.inertia = 0.3
        clone.particles = 3
        assert config.pso.inertia == 0.45 and config.particles == 7


def test_equality_compares_every_field() -> None:
    assert _core.PlannerConfig() == _core.PlannerConfig()
    assert _core.PlannerConfig() != _core.PlannerConfig(max_evaluations=100)
    nested = _core.PlannerConfig()
    nested.refinement.min_gain = 0.5
    assert nested != _core.PlannerConfig()
    assert _core.PlannerConfig() != 3
    assert _core.PsoParams() != _core.GsaParams()


def test_unknown_keys_are_refused_by_name() -> None:
    with pytest.raises(ValueError, match="'particle'.*particles"):
        _core.PlannerConfig.from_dict({"particle": 10})
    with pytest.raises(ValueError, match=r"PlannerConfig\.pso has no field 'intertia'"):
        _core.PlannerConfig.from_dict({"pso": {"intertia": 0.4}})


@pytest.mark.parametrize(
    ("d", "name"),
    [
        ({"particles": 2.5}, "particles"),
        ({"particles": True}, "particles"),
        ({"particles": "10"}, "particles"),
        ({"refine": 1}, "refine"),
        ({"velocity_limit": "fast"}, "velocity_limit"),
        ({"pso": 0.4}, "pso"),
        ({"pso": {"inertia": None}}, "pso.inertia"),
        ({"snapshot_iterations": [0, 1.5]}, r"snapshot_iterations\[1\]"),
        ({"snapshot_iterations": "0"}, "snapshot_iterations"),
    ],
)
def test_wrong_types_raise_type_error_naming_the_field(d: dict[str, Any], name: str) -> None:
    with pytest.raises(TypeError, match=name):
        _core.PlannerConfig.from_dict(d)


def test_bad_values_from_a_dict_are_validated() -> None:
    with pytest.raises(ValueError, match="particles"):
        _core.PlannerConfig.from_dict({"particles": 0})
    with pytest.raises(ValueError, match="w_big"):
        _core.PlannerConfig.from_dict({"fuzzy": {"w_big": 0.2}})
    with pytest.raises(TypeError):
        _core.PlannerConfig.from_dict([("particles", 3)])  # type: ignore[arg-type]


def test_repr_shows_the_values() -> None:
    text = repr(_changed_planner_config())
    assert text.startswith("PlannerConfig(particles=7, ")
    assert "pso=PsoParams(inertia=0.45, cognitive=2.0, social=2.0)" in text
    assert "refine=True" in text and "snapshot_iterations=[0, 3]" in text
    field = repr(_core.PotentialFieldConfig())
    assert "repulsion=RepulsionForm.BOUNDARY" in field and "cutoff=0.001" in field


def test_a_plan_from_the_dict_form_is_identical() -> None:
    context = h.PlanningContext(h.default_problem())
    config = _core.PlannerConfig(refine=True, stall_iterations=10)
    config.pso.inertia = 0.45
    first = h.plan(context, config, "h-pso", seed=4)
    again = h.plan(context, _core.PlannerConfig.from_dict(config.to_dict()), "h-pso", seed=4)
    np.testing.assert_array_equal(first.path, again.path)
    assert first.fitness == again.fitness
    np.testing.assert_array_equal(first.history["best_fitness"], again.history["best_fitness"])
    assert "PlanResult(method='h-pso', status='found'" in repr(first)


def test_results_print_and_convert_their_fields() -> None:
    context = h.PlanningContext(h.default_problem())
    _, stats = h.refine_path(context, [[174.5, 439.5], [174.5, 39.5]])
    assert set(stats.to_dict()) >= {"refined", "length_before", "segment_checks"}
    assert repr(stats).startswith("RefineStats(refined=")
    _, corridor = h.corridor_path(context)
    assert repr(corridor).startswith("CorridorStats(found=True")
    assert corridor.to_dict()["found"] is True


def test_old_names_stay_as_aliases() -> None:
    assert _core.FieldConfig is _core.PotentialFieldConfig
    assert h.FieldConfig is h.PotentialFieldConfig
    problem = h.default_problem()
    assert problem.safety_width_px == problem.safety_width == 40.0


def _declared_members(struct: str) -> list[str]:
    """The data members a header declares for `struct` (not static, not functions)."""
    for header in sorted(HEADERS.glob("*.hpp")):
        match = re.search(r"\nstruct " + struct + r" \{\n(.*?)\n\};", header.read_text(), re.S)
        if match:
            break
    else:
        raise AssertionError(f"struct {struct} not found under {HEADERS}")
    body = re.sub(r"//[^\n]*", "", match.group(1))
    while re.search(r"\{[^{}]*\}", body):  # function bodies
        body = re.sub(r"\{[^{}]*\}", ";", body)
    names: list[str] = []
    for statement in body.split(";"):
        statement = " ".join(statement.split())
        # A function has "(" before any "="; a member may call one for its default.
        if (
            not statement
            or "(" in statement.split("=")[0]
            or statement.startswith(("static", "using"))
        ):
            continue
        declarators = statement.split(",")
        first = declarators[0].split("=")[0].split()
        names.append(first[-1])
        names += [d.split("=")[0].strip() for d in declarators[1:]]
    return names


@pytest.mark.skipif(not HEADERS.is_dir(), reason="needs the C++ headers of a source checkout")
@pytest.mark.parametrize("cls", CONFIGS + RESULTS, ids=lambda c: c.__name__)
def test_member_lists_match_the_structs(cls: type[Any]) -> None:
    instance = cls() if cls in CONFIGS else None
    if instance is None:  # results have no constructor: take one from the planner
        context = h.PlanningContext(h.default_problem())
        result = h.plan(context, _core.PlannerConfig(refine=True, corridor_seed=True), seed=1)
        instance = {
            _core.FitnessResult: context.evaluator.evaluate(result.path),
            _core.RefineStats: result.refine_stats,
            _core.CorridorStats: result.corridor_stats,
        }[cls]
    assert list(instance.to_dict()) == _declared_members(cls.__name__)


def test_segmentation_config_round_trips_its_colour_classes() -> None:
    config = _core.SegmentationConfig(open_radius=2, min_area=5)
    config.classes = [
        _core.ColourClass(_core.ObstacleClass.HOLE, [_core.HsvRange(20, 35, 100, 255, 100, 255)])
    ]
    as_dict = config.to_dict()
    assert as_dict["classes"] == [
        {
            "id": "hole",
            "ranges": [
                {"h_lo": 20, "h_hi": 35, "s_lo": 100, "s_hi": 255, "v_lo": 100, "v_hi": 255}
            ],
        }
    ]
    again = _core.SegmentationConfig.from_dict(json.loads(json.dumps(as_dict)))
    assert again == config and again != _core.SegmentationConfig()
    assert pickle.loads(pickle.dumps(config)) == config
    assert "HsvRange(h_lo=20, h_hi=35" in repr(config)
    changed = copy.deepcopy(config)
    changed.classes = [_core.ColourClass(_core.ObstacleClass.HOLE, [_core.HsvRange(20, 36)])]
    assert changed != config
    with pytest.raises(ValueError, match=r"ranges\[0\] has no field 'h_low'"):
        _core.SegmentationConfig.from_dict({"classes": [{"id": "wall", "ranges": [{"h_low": 1}]}]})
    with pytest.raises(TypeError, match=r"classes\[0\]"):
        _core.SegmentationConfig.from_dict({"classes": [3]})
    with pytest.raises(ValueError, match="open_radius"):
        _core.SegmentationConfig.from_dict({"open_radius": -1})
