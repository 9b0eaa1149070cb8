"""Every figure of hpso_cpp.plot renders with labelled axes (units) and a legend."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest

import hpso_cpp as h
from hpso_cpp import fields

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from hpso_cpp import plot  # noqa: E402


@pytest.fixture(autouse=True)
def _close_figures() -> Iterator[None]:
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def default_context() -> h.PlanningContext:
    from hpso_cpp import planning

    return planning.context(h.default_problem())


@pytest.fixture(scope="module")
def planned(default_context: h.PlanningContext) -> h.PlanResult:
    config = h.PlannerConfig(
        iterations=30, refine=True, snapshot_iterations=[0, 5, 30], record_history=True
    )
    return h.plan(default_context, config, "h-pso", 3)


def _legend_texts(owner: Any) -> list[str]:
    legends = list(owner.legends) if hasattr(owner, "legends") else []
    legend = owner.get_legend() if hasattr(owner, "get_legend") else None
    if legend is not None:
        legends.append(legend)
    return [t.get_text() for lg in legends for t in lg.get_texts()]


def _assert_map_axes(ax: Any, unit: str = "m") -> None:
    assert ax.get_xlabel() == f"x ({unit})"
    assert ax.get_ylabel().startswith(f"y ({unit}")


def test_obstacle_kinds_come_from_the_field_and_an_unknown_mask() -> None:
    problem = h.default_problem()
    classes = plot.obstacle_classes(problem, fields.default_field())
    kinds = {plot.OBSTACLE_KINDS[v] for v in np.unique(classes) if v}
    assert kinds == {"wall", "gate", "hole"}  # the default field has all three
    obstacle = np.asarray(problem.map.bitmap) != 0
    np.testing.assert_array_equal(classes > 0, obstacle)
    unknown = np.zeros_like(obstacle)
    unknown[:, :50] = True
    marked = plot.obstacle_classes(problem, None, unknown)
    assert set(np.unique(marked[obstacle & unknown])) == {4}
    assert set(np.unique(marked[obstacle & ~unknown])) == {5}
    with pytest.raises(ValueError, match="unknown mask"):
        plot.obstacle_classes(problem, None, unknown[:10])
    colours = [plot.COLOURS[name] for name in plot.OBSTACLE_KINDS.values()]
    colours += [plot.COLOURS[k] for k in ("finish", "path", "swarm", "unrefined", "start")]
    assert len(set(colours)) == len(colours)  # every role its own colour


def test_map_frame_puts_y_up_in_metres() -> None:
    problem = h.default_problem()
    frame = plot.MapFrame.of(problem, "m")
    height = problem.map.height
    top_left, bottom_left = frame.points(np.array([[0.0, 0.0], [0.0, height - 1.0]]))
    assert top_left[1] > bottom_left[1] and bottom_left[1] == pytest.approx(0.005)
    assert plot.MapFrame.of(problem, "px").points(np.array([3.0, 4.0])).tolist() == [3.0, 4.0]
    with pytest.raises(ValueError, match="units"):
        plot.MapFrame.of(problem, "inches")


def test_field_figure_has_units_legends_and_few_labels() -> None:
    from hpso_cpp.analysis import analyse

    analysis = analyse(h.default_problem())
    figure = plot.field_figure(analysis, classes=plot.obstacle_classes(analysis.problem))
    for ax in figure.axes:
        if ax.get_label() == "<colorbar>":
            continue
        _assert_map_axes(ax)
    texts = _legend_texts(figure.axes[0])
    assert "finish line" in texts and "start" in texts
    # Eight obstacles: each numbered once.
    assert sorted(t.get_text() for t in figure.axes[0].texts) == sorted(
        str(o.label) for o in analysis.problem.map.obstacles
    )


def test_many_obstacles_are_not_numbered() -> None:
    bitmap = np.zeros((120, 120), dtype=np.uint8)
    bitmap[10:110:8, 10:110:8] = 1  # 13 x 13 single-pixel obstacles
    problem = h.make_problem(h.ObstacleMap(bitmap, 0.05), safety_width=2.0)
    ax = plot.plot_obstacles(problem)
    assert len(problem.map.obstacles) > plot.MAX_OBSTACLE_LABELS and not ax.texts
    assert "obstacle" in _legend_texts(ax) and "too many to number" in ax.get_title()


def test_plan_figures_have_units_and_legends(
    default_context: h.PlanningContext, planned: h.PlanResult
) -> None:
    problem = default_context.problem
    classes = plot.obstacle_classes(problem, fields.default_field())
    ax = plot.plot_plan(problem, planned, classes=classes)
    _assert_map_axes(ax)
    texts = _legend_texts(ax)
    for entry in ("start", "finish line", "best path, refined", "wall", "gate", "hole"):
        assert entry in texts
    assert any(t.startswith("swarm's path before refinement") for t in texts)
    assert any(t.startswith("safety band (w = 0.4 m)") for t in texts)
    assert ax.get_title().endswith(f"D = {planned.length * problem.map.resolution:.2f} m")
    in_pixels = plot.plot_plan(problem, planned, units="px")
    _assert_map_axes(in_pixels, "px")
    assert in_pixels.get_title().endswith(f"D = {planned.length:.0f} px")

    row = plot.plot_convergence(problem, planned, classes=classes)
    assert [a.get_title().split(":")[0] for a in row] == ["iteration 0", "iteration 5",
                                                          "iteration 30"]  # fmt: skip
    for panel in row:
        assert panel.get_xlabel() == "x (m)" and panel.get_xticks().size > 0
    assert row[0].get_ylabel() == "y (m)"
    figure_texts = _legend_texts(row[0].figure)
    assert {"every particle's path", "best path of the iteration", "finish line"} <= set(
        figure_texts
    )

    fitness_ax, weight_ax = plot.plot_learning_curve(planned)
    assert fitness_ax.get_ylabel().startswith("fitness") and weight_ax.get_xlabel()
    assert "best of the swarm" in _legend_texts(fitness_ax)
    assert len(plot.plan_figure(problem, planned).axes) == 3


def test_table5_figures_separate_the_families_and_carry_one_legend() -> None:
    from hpso_cpp.experiments import table5 as ev

    rows = ev.select_rows("h-pso@1.0,h-pso@0.6,pso-pfn,ga-native")
    maps = ev.table5_maps(0, [])  # the default field only
    result = ev.run_table5(
        maps, rows, runs=1, config_overrides={"iterations": 15}, workers=1, progress=False
    )
    curves = result.learning_curves_figure()
    titles = [ax.get_title() for ax in curves.axes if ax.axison]
    assert titles == [plot.TABLE5_FAMILIES[f] for f in ("h-pso", "pso", "ga")]
    for ax in curves.axes:
        if ax.axison:
            assert ax.get_xlabel() and ax.get_ylabel() and ax.get_legend() is not None
    h_pso = next(ax for ax in curves.axes if ax.get_title().startswith("H-PSO"))
    assert {"h-pso w_B=1.0", "h-pso w_B=0.6"} <= set(_legend_texts(h_pso))

    paths = result.paths_figure()
    for ax in paths.axes:
        if ax.axison:
            assert ax.get_xlabel() == "x (m)" and ax.get_xticks().size > 0
    texts = _legend_texts(paths)
    assert {"start", "finish line", "L*", "wall", "gate", "hole"} <= set(texts)


def test_a_point_finish_is_a_goal_in_the_legend() -> None:
    problem = h.make_problem(np.zeros((40, 60), np.uint8), start=(5, 35), finish=(50, 5))
    path = np.array([[5.0, 35.0], [50.0, 5.0]])
    ax = plot.plot_path(problem, path, collision_free=True, title="t", label="path")
    texts = _legend_texts(ax)
    assert "goal" in texts and "finish line" not in texts
