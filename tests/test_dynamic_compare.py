"""The kinematic-against-physics comparison's planner choice."""

from __future__ import annotations

import pytest

pytest.importorskip("pybullet")

from hpso_cpp.fields import default_field  # noqa: E402
from hpso_cpp.walking.dynamic.compare import compare_field  # noqa: E402


def test_an_unknown_planner_is_refused_by_name() -> None:
    with pytest.raises(ValueError, match="planner must be one of headline, paper"):
        compare_field(default_field(), 1, "adult", planner="rrt")
