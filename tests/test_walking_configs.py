"""The walking, loop and navigator configs as values: repr, equality, to_dict / from_dict
(unknown keys refused by name, nested configs round-tripped), pickling and copying."""

from __future__ import annotations

import copy
import dataclasses
import json
import pickle
from typing import Any

import pytest

from hpso_cpp import _core
from hpso_cpp._config_dict import ConfigDict
from hpso_cpp.navigation.commands import NavigatorConfig
from hpso_cpp.navigation.local_map import LocalMapConfig
from hpso_cpp.provenance import plain
from hpso_cpp.walking.camera import CameraConfig
from hpso_cpp.walking.follower import FollowerConfig
from hpso_cpp.walking.gait import GaitLimits, GaitPreset
from hpso_cpp.walking.imu import ImuConfig
from hpso_cpp.walking.loop import LoopConfig
from hpso_cpp.walking.loop_views import ViewGeometry
from hpso_cpp.walking.navigator_batch import mode_config
from hpso_cpp.walking.navigator_loop import NavigatorTrialConfig
from hpso_cpp.walking.perception import PerceptionConfig

CONFIGS: list[type[Any]] = [
    LoopConfig,
    CameraConfig,
    ViewGeometry,
    PerceptionConfig,
    NavigatorConfig,
    LocalMapConfig,
    NavigatorTrialConfig,
    FollowerConfig,
    ImuConfig,
    GaitLimits,
]


def _changed() -> list[ConfigDict]:
    """Configs with non-default values in nested, optional and union fields."""
    segmentation = _core.SegmentationConfig(open_radius=3)
    perception = PerceptionConfig(noise_sigma=2.0, segmentation=segmentation)
    navigator = NavigatorConfig(
        local_map=LocalMapConfig(resolution=0.02), perception=perception, goal_scales=(1.0, 0.5)
    )
    planner = _core.PlannerConfig(particles=7, refine=True)
    return [
        LoopConfig(perception="camera", camera=CameraConfig(width=160), planner_config=planner),
        LoopConfig(camera=ViewGeometry(far=3.0), replan_every=3),
        NavigatorTrialConfig(navigator=navigator, imu=None, planner_config=planner),
        NavigatorTrialConfig(imu=ImuConfig(noise_density=0.02)),
        perception,
        FollowerConfig(lookahead=0.3),
    ]


@pytest.mark.parametrize("cls", CONFIGS, ids=lambda c: c.__name__)
def test_defaults_round_trip_through_json(cls: type[Any]) -> None:
    config = cls()
    as_dict = config.to_dict()
    assert list(as_dict) == [f.name for f in dataclasses.fields(cls)]
    again = cls.from_dict(json.loads(json.dumps(as_dict)))
    assert again == config and again.to_dict() == as_dict
    assert cls.from_dict({}) == config


@pytest.mark.parametrize("config", _changed(), ids=lambda c: type(c).__name__)
def test_changed_configs_round_trip_pickle_and_copy(config: ConfigDict) -> None:
    again = type(config).from_dict(json.loads(json.dumps(config.to_dict())))
    assert again == config and again != type(config)()
    for clone in (pickle.loads(pickle.dumps(config)), copy.copy(config), copy.deepcopy(config)):
        assert clone == config
    assert repr(config).startswith(type(config).__name__ + "(")


def test_nested_core_configs_appear_in_full() -> None:
    loop, _, trial, *_ = _changed()
    record = loop.to_dict()
    assert record["planner_config"] == _core.PlannerConfig(particles=7, refine=True).to_dict()
    assert record["camera"] == {"CameraConfig": CameraConfig(width=160).to_dict()}
    navigator = trial.to_dict()["navigator"]
    assert navigator["perception"]["segmentation"]["open_radius"] == 3
    assert navigator["goal_scales"] == [1.0, 0.5]
    assert trial.to_dict()["imu"] is None
    assert "SegmentationConfig(classes=[" in repr(trial)


def test_unknown_keys_are_refused_by_name() -> None:
    with pytest.raises(ValueError, match="LoopConfig has no field 'replan'; fields: perception"):
        LoopConfig.from_dict({"replan": 3})
    with pytest.raises(ValueError, match=r"NavigatorConfig\.local_map: LocalMapConfig has no"):
        NavigatorConfig.from_dict({"local_map": {"resolutin": 0.02}})
    with pytest.raises(ValueError, match="SegmentationConfig has no field 'open_radiu'"):
        NavigatorConfig.from_dict({"perception": {"segmentation": {"open_radiu": 1}}})
    with pytest.raises(ValueError, match="PlannerConfig has no field 'particle'"):
        LoopConfig.from_dict({"planner_config": {"particle": 3}})
    with pytest.raises(ValueError, match="one key naming its type, one of CameraConfig"):
        LoopConfig.from_dict({"camera": {"width": 3}})
    with pytest.raises(TypeError, match="must be a mapping"):
        LoopConfig.from_dict([("replan_every", 3)])  # type: ignore[arg-type]


def test_bad_values_are_checked_as_by_the_constructor() -> None:
    with pytest.raises(ValueError, match="replan_every"):
        LoopConfig.from_dict({"replan_every": -1})
    with pytest.raises(TypeError, match="skip_unchanged"):
        LoopConfig.from_dict({"skip_unchanged": 1})


def test_a_gait_preset_round_trips() -> None:
    from hpso_cpp.walking.gait import GAIT_PRESETS

    for preset in GAIT_PRESETS.values():
        assert isinstance(preset, GaitPreset)
        assert GaitPreset.from_dict(json.loads(json.dumps(preset.to_dict()))) == preset


def test_results_record_the_mode_configs_in_full() -> None:
    navigator = mode_config("navigator", 1.0, 0.9, 0.5, imu=False)
    assert isinstance(navigator, NavigatorTrialConfig) and navigator.imu is None
    assert plain(navigator) == navigator.to_dict()
    loop = mode_config("global-odometry", 1.0, 0.9, 0.5, imu=True)
    assert isinstance(loop, LoopConfig) and loop.localisation == "odometry"
    assert plain(loop)["planner_config"] == loop.to_dict()["planner_config"]
