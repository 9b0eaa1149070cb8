"""Figures of a plan's search and of the Table 5 experiment: the swarm at snapshot iterations,
the learning curve, the plan beside its curve, Table 5's run-averaged curves and best paths."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from hpso_cpp import _core
from hpso_cpp.plot.maps import (
    COLOURS,
    MapFrame,
    _class_image,
    _draw_segments,
    _kind_handles,
    _map_figsize,
    obstacle_classes,
    plot_plan,
)

if TYPE_CHECKING:
    from collections.abc import Sequence

    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from hpso_cpp.experiments.table5 import MapInfo, Table5Result
    from hpso_cpp.experiments.table5_metrics import RunRecord
    from hpso_cpp.experiments.table5_rows import Row as Table5Row


def _attempt_of_best(result: _core.PlanResult) -> int:
    """The attempt (restart) whose swarm first reached the plan's final best fitness."""
    history = result.history
    best = history["best_fitness"]
    if len(best) > 0:
        return int(history["restart"][int(np.argmax(best >= result.fitness))])
    return max(int(snapshot["restart"]) for snapshot in result.snapshots)


def plot_convergence(
    problem: _core.Problem,
    result: _core.PlanResult,
    ax_row: Sequence[Axes] | None = None,
    *,
    restart: int | None = None,
    fitness_config: _core.FitnessConfig | None = None,
    classes: npt.ArrayLike | None = None,
    units: str = "m",
) -> list[Axes]:
    """The whole swarm's paths at each snapshot iteration of one attempt, one panel each
    (cf. the paper's Fig. 16): every particle thin, the best path of that iteration thick.

    Parameters
    ----------
    problem
        The problem planned on.
    result
        A plan run with ``config.snapshot_iterations`` set (for example ``[0, 5, 20, E]``).
    ax_row
        One Axes per snapshot of the attempt; default: a new 1 x K figure.
    restart
        The attempt to show; default: the one that reached the plan's best fitness.
    fitness_config
        The fitness constants of the plan, to pick each iteration's best path (default
        ``FitnessConfig()``).
    classes, units
        As for :func:`plot_obstacles`.

    Raises
    ------
    ValueError
        If the attempt has no snapshots, or ``ax_row`` has the wrong length.
    """
    from hpso_cpp.problems import batch_fitness

    if not result.snapshots:
        raise ValueError("the result holds no snapshots; plan with config.snapshot_iterations")
    attempt = _attempt_of_best(result) if restart is None else restart
    snapshots = [s for s in result.snapshots if s["restart"] == attempt]
    if not snapshots:
        raise ValueError(f"the result holds no snapshots of attempt (restart) {attempt}")
    frame = MapFrame.of(problem, units)
    if ax_row is None:
        import matplotlib.pyplot as plt

        panel_width, panel_height = _map_figsize(problem, 3.2)
        fig, axes = plt.subplots(
            1,
            len(snapshots),
            figsize=(panel_width * len(snapshots), panel_height + 0.5),
            constrained_layout=True,
            squeeze=False,
        )
        ax_row = list(axes[0])
    elif len(ax_row) != len(snapshots):
        raise ValueError(
            f"ax_row needs {len(snapshots)} Axes (one per snapshot), got {len(ax_row)}"
        )

    kinds = obstacle_classes(problem) if classes is None else np.asarray(classes, np.uint8)
    image = _class_image(kinds)
    for k_ax, (ax, snapshot) in enumerate(zip(ax_row, snapshots)):
        paths = np.asarray(snapshot["paths"])
        scores = batch_fitness(problem, paths, config=fitness_config)
        best = int(np.argmax(scores["fitness"]))
        ax.imshow(image, extent=frame.extent, interpolation="nearest")
        _draw_segments(ax, problem, frame)
        shown = frame.points(paths)
        for k, swarm_path in enumerate(shown):
            ax.plot(
                swarm_path[:, 0],
                swarm_path[:, 1],
                "-",
                color=COLOURS["swarm"],
                linewidth=0.7,
                alpha=0.7,
                label="every particle's path" if k == 0 else None,
            )
        ax.plot(
            shown[best, :, 0],
            shown[best, :, 1],
            "-",
            color=COLOURS["path"],
            linewidth=2.2,
            label="best path of the iteration",
        )
        frame.decorate(ax)
        if k_ax > 0:
            ax.set_ylabel("")
        free = int(np.count_nonzero(scores["collision_free"]))
        ax.set_title(
            f"iteration {snapshot['iteration']}: {free}/{len(paths)} paths collision free",
            fontsize=9,
        )
    handles, labels = ax_row[0].get_legend_handles_labels()
    figure = ax_row[0].figure
    figure.legend(
        handles=[*handles, *_kind_handles(kinds)],
        loc="outside lower center",
        ncol=4 + len(_kind_handles(kinds)),
        fontsize=7,
        frameon=False,
    )
    title = f"{result.method.label}: the swarm converging"
    if attempt > 0:
        title += f", attempt {attempt + 1}"
    figure.suptitle(title, fontsize=10)
    return list(ax_row)


def _iterations_run(history: dict[str, Any]) -> np.ndarray:
    """Per history row: iterations run in the whole plan (attempts follow each other)."""
    restart = np.asarray(history["restart"])
    iteration = np.asarray(history["iteration"], dtype=np.float64)
    x = iteration.copy()
    offset = 0.0
    for attempt in np.unique(restart):
        rows = restart == attempt
        x[rows] += offset
        offset += float(iteration[rows].max())
    return x


def plot_learning_curve(
    result: _core.PlanResult,
    axes: Sequence[Axes] | None = None,
    *,
    k_bias: float | None = None,
) -> tuple[Axes, Axes]:
    """Best and mean fitness per iteration with the K_Bias line (above it: collision free),
    and W_field per iteration below; dashed lines mark restarts.

    Parameters
    ----------
    result
        A plan run with ``config.record_history = True``.
    axes
        Two Axes (fitness, W_field); default: a new figure with two stacked panels.
    k_bias
        Where to draw the K_Bias line; default ``FitnessConfig().k_bias`` (400).

    Raises
    ------
    ValueError
        If the result holds no history, or ``axes`` is not two Axes.
    """
    history = result.history
    if len(history["iteration"]) == 0:
        raise ValueError("the result holds no history; plan with config.record_history = True")
    if axes is None:
        import matplotlib.pyplot as plt

        _, (fitness_ax, weight_ax) = plt.subplots(
            2,
            1,
            figsize=(7, 5),
            sharex=True,
            height_ratios=[2, 1],
            constrained_layout=True,
        )
    elif len(axes) != 2:
        raise ValueError(f"axes must be two Axes (fitness, W_field), got {len(axes)}")
    else:
        fitness_ax, weight_ax = axes
    bias = _core.FitnessConfig().k_bias if k_bias is None else k_bias
    x = _iterations_run(history)

    fitness_ax.plot(
        x, history["best_fitness"], color=COLOURS["path"], linewidth=1.6, label="best of the swarm"
    )
    fitness_ax.plot(
        x, history["mean_fitness"], color=COLOURS["gate"], linewidth=0.9, label="swarm mean"
    )
    fitness_ax.axhline(
        bias, color="black", linestyle=":", linewidth=1.0, label=f"K_Bias = {bias:g}"
    )
    initial = np.asarray(history["iteration"]) == 0
    # An attempt's initial swarm took no step, so it has no W_field: leave a gap there.
    weight = np.where(initial, np.nan, np.asarray(history["w_field"], dtype=np.float64))
    weight_ax.plot(x, weight, color=COLOURS["start"], linewidth=0.8)
    restarts = x[initial & (np.asarray(history["restart"]) > 0)]
    for ax in (fitness_ax, weight_ax):
        for k, position in enumerate(restarts):
            label = "restart" if ax is fitness_ax and k == 0 else None
            ax.axvline(position, color="0.4", linestyle="--", linewidth=0.8, label=label)
    fitness_ax.set_ylabel("fitness (above K_Bias: collision free)", fontsize=8)
    top = max(float(np.max(history["best_fitness"])), bias)
    fitness_ax.set_ylim(0, 1.2 * top)  # headroom for the legend
    fitness_ax.legend(loc="upper left", ncol=4, fontsize=7)
    fitness_ax.set_title(
        f"{result.method.label}: {result.status.label}, "
        f"{result.restarts} restart{'' if result.restarts == 1 else 's'}",
        fontsize=10,
    )
    weight_ax.set_ylabel("W_field (fuzzy weight)", fontsize=8)
    weight_ax.set_ylim(-0.05, 1.05)
    weight_ax.set_xlabel("iterations run (all attempts)")
    return fitness_ax, weight_ax


def plan_figure(problem: _core.Problem, result: _core.PlanResult) -> Figure:
    """The plan (left) beside its learning curve (right); only the plan when the result
    holds no history."""
    import matplotlib.pyplot as plt

    map_width, map_height = _map_figsize(problem, 5.5)
    if len(result.history["iteration"]) == 0:
        fig, ax = plt.subplots(figsize=(map_width, map_height), constrained_layout=True)
        plot_plan(problem, result, ax)
        return fig
    fig = plt.figure(figsize=(map_width + 6.5, map_height), constrained_layout=True)
    grid = fig.add_gridspec(2, 2, width_ratios=[map_width, 6.5], height_ratios=[2, 1])
    plot_plan(problem, result, fig.add_subplot(grid[:, 0]))
    fitness_ax = fig.add_subplot(grid[0, 1])
    plot_learning_curve(result, (fitness_ax, fig.add_subplot(grid[1, 1], sharex=fitness_ax)))
    return fig


# --------------------------------------------------------------------------------------------
# Table 5

#: The families of Table 5's rows, one panel each in :func:`table5_curves_figure`.
TABLE5_FAMILIES: dict[str, str] = {
    "h-pso": "H-PSO, one line per w_B",
    "h-gsa": "H-GSA, one line per w_B",
    "pso": "PSO (potential-field and native fitness)",
    "gsa": "GSA (potential-field and native fitness)",
    "ga": "GA",
    "stages": "H-PSO with stages not in the paper",
}


def table5_family(row: Table5Row) -> str:
    """The family (:data:`TABLE5_FAMILIES`) of a Table 5 row."""
    if row.refine or row.corridor:
        return "stages"
    if row.method in ("h-pso", "h-gsa"):
        return row.method
    return row.method.split("-")[0]


def table5_curves_figure(result: Table5Result) -> Figure:
    """The run-averaged best fitness per iteration over all maps (cf. the paper's Fig. 18),
    one panel per family of rows (:data:`TABLE5_FAMILIES`), each row in its own colour and
    line style, the other families faint grey behind for comparison."""
    import matplotlib.pyplot as plt

    from hpso_cpp.experiments.table5_metrics import POOLED

    families = [f for f in TABLE5_FAMILIES if any(table5_family(r) == f for r in result.rows)]
    columns = min(3, len(families))
    rows = math.ceil(len(families) / columns)
    fig, axes = plt.subplots(
        rows,
        columns,
        figsize=(5.0 * columns, 3.9 * rows),
        squeeze=False,
        sharey=True,
        constrained_layout=True,
    )
    bias = _core.FitnessConfig().k_bias
    palette = ["#0072B2", "#D55E00", "#009E73", "#CC79A7", "#E69F00", "#56B4E9", "#000000"]
    styles = ["-", "--", "-.", ":"]
    for ax, family in zip(axes.flat, families):
        members = [r for r in result.rows if table5_family(r) == family]
        for row in result.rows:
            if table5_family(row) != family:
                curve = result.curves[(row.key, POOLED)]
                ax.plot(np.arange(len(curve)), curve, color="0.85", linewidth=0.8, zorder=1)
        for k, row in enumerate(members):
            curve = result.curves[(row.key, POOLED)]
            ax.plot(
                np.arange(len(curve)),
                curve,
                color=palette[k % len(palette)],
                linestyle=styles[k % len(styles)],
                linewidth=1.5,
                label=row.key,
                zorder=2,
            )
        ax.axhline(bias, color="black", linestyle=":", linewidth=0.8, label=f"K_Bias = {bias:g}")
        ax.set_xscale("symlog", linthresh=10.0)
        ax.set_xlim(left=0)
        ax.set_ylim(0, 520)
        ax.set_title(TABLE5_FAMILIES[family], fontsize=9)
        ax.set_xlabel("iteration (linear to 10, log beyond)", fontsize=8)
        ax.set_ylabel("best fitness, mean of all runs", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.legend(fontsize=7, loc="lower right", framealpha=0.9)
    for ax in list(axes.flat)[len(families) :]:
        ax.set_axis_off()
    fig.suptitle(
        f"Learning curves over {len(result.maps)} maps (cf. the paper's Fig. 18); grey: the "
        "other families",
        fontsize=10,
    )
    return fig


def table5_paths_figure(
    info: MapInfo,
    problem: _core.Problem,
    panels: Sequence[tuple[Table5Row, RunRecord, _core.PlanResult]],
    *,
    units: str = "m",
    classes: npt.ArrayLike | None = None,
) -> Figure:
    """One panel per (row, run record, replayed plan) on one Table 5 map, with the L* path
    dotted (cf. the paper's Fig. 17), and one legend for all panels."""
    import matplotlib.pyplot as plt

    from hpso_cpp.experiments.table5_report import map_title

    columns = min(4, max(len(panels), 1))
    rows = max(1, math.ceil(len(panels) / columns))
    aspect = info.height / max(info.width, 1)
    fig, axes = plt.subplots(
        rows,
        columns,
        figsize=(3.4 * columns, 3.2 * aspect * rows + 1.4),
        squeeze=False,
        constrained_layout=True,
    )
    frame = MapFrame.of(problem, units)
    optimum = frame.points(np.asarray(info.optimum_points)) if len(info.optimum_points) else None
    kinds = obstacle_classes(problem) if classes is None else np.asarray(classes, np.uint8)
    entries: dict[str, Any] = {}
    for index, (ax, (row, record, result)) in enumerate(zip(axes.flat, panels)):
        plot_plan(problem, result, ax, classes=kinds, units=units, legend=False)
        if optimum is not None:
            ax.plot(
                optimum[:, 0], optimum[:, 1], ":", color=COLOURS["optimum"], linewidth=1.2,
                label="L* (exact shortest path)",
            )  # fmt: skip
        ax.set_title(
            f"{row.key}, seed {record.seed}\nfitness {record.fitness:.2f}, L/L* {record.ratio:.3f}",
            fontsize=8,
        )
        if index % columns:
            ax.set_ylabel("")
        for handle, label in zip(*ax.get_legend_handles_labels()):
            # one entry per kind of line: numbers in parentheses differ between panels
            key = label if "touches" in label else label.split(" (")[0]
            entries.setdefault(key, handle)
    for ax in list(axes.flat)[len(panels) :]:
        ax.set_axis_off()
    handles = list(entries.values()) + _kind_handles(kinds)
    labels = list(entries) + [h.get_label() for h in _kind_handles(kinds)]
    fig.legend(handles, labels, loc="outside lower center", ncol=5, fontsize=7, frameon=False)
    fig.suptitle(
        f"Best path of each method on {map_title(info)} (cf. the paper's Fig. 17)", fontsize=10
    )
    return fig
