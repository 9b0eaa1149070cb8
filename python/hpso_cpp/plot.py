"""Figures (matplotlib, the ``plot`` extra). Functions take ``ax=None`` and return the Axes;
none of them shows a window."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from hpso_cpp import _core

if TYPE_CHECKING:
    from collections.abc import Sequence

    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from matplotlib.path import Path

    from hpso_cpp.analysis import FieldAnalysis
    from hpso_cpp.experiments.table5 import MapInfo, Table5Result
    from hpso_cpp.experiments.table5_metrics import RunRecord
    from hpso_cpp.experiments.table5_rows import Row as Table5Row


def _axes(ax: Axes | None, figsize: tuple[float, float] | None = None) -> Axes:
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    _, new_ax = plt.subplots(figsize=figsize, constrained_layout=True)
    return new_ax


def _map_figsize(problem: _core.Problem, width: float) -> tuple[float, float]:
    """A figure size ``width`` inches wide with the map's aspect ratio (plus a title line)."""
    return width, width * problem.map.height / max(problem.map.width, 1) + 0.6


def _draw_segments(ax: Axes, problem: _core.Problem) -> None:
    for segment, colour, label in (
        (problem.start, "tab:green", "start"),
        (problem.finish, "tab:red", "finish"),
    ):
        a, b = np.asarray(segment.a), np.asarray(segment.b)
        if np.array_equal(a, b):
            ax.plot(a[0], a[1], "o", color=colour, markersize=7, label=label)
        else:
            ax.plot([a[0], b[0]], [a[1], b[1]], "-", color=colour, linewidth=2.5, label=label)


def plot_obstacles(problem: _core.Problem, ax: Axes | None = None) -> Axes:
    """The map with each obstacle in its own colour, centroids, start and finish."""
    ax = _axes(ax)
    labels = np.asarray(problem.map.labels)
    count = len(problem.map.obstacles)
    shown = np.ma.masked_where(labels == 0, labels)
    ax.imshow(np.ones_like(labels), cmap="gray", vmin=0, vmax=1)
    ax.imshow(shown, cmap="tab20", vmin=1, vmax=max(count, 1), interpolation="nearest")
    for o in problem.map.obstacles:
        x, y = o.centroid
        ax.plot(x, y, "k+", markersize=6)
        ax.annotate(str(o.label), (x, y), textcoords="offset points", xytext=(4, 4), fontsize=7)
    _draw_segments(ax, problem)
    ax.set_title(f"obstacles ({count})")
    ax.legend(loc="lower right", fontsize=7)
    return ax


def plot_distance(problem: _core.Problem, ax: Axes | None = None) -> Axes:
    """The distance map with the safety half-width w / 2 contoured."""
    ax = _axes(ax)
    distance = np.asarray(problem.map.distance, dtype=np.float64)
    finite = np.where(np.isfinite(distance), distance, np.nan)
    image = ax.imshow(finite, cmap="magma")
    ax.figure.colorbar(image, ax=ax, fraction=0.046, pad=0.02, label="px")
    if np.isfinite(distance).any() and problem.safety_width > 0:
        ax.contour(finite, levels=[problem.safety_width / 2], colors="cyan", linewidths=0.8)
    _draw_segments(ax, problem)
    ax.set_title("distance to obstacles (cyan: w/2)")
    return ax


def plot_vector_field(
    problem: _core.Problem,
    vectors: Any,
    ax: Axes | None = None,
    *,
    step: int = 15,
    title: str = "",
    normalise: bool = False,
) -> Axes:
    """A quiver plot of an (H, W, 2) vector field every ``step`` pixels over the map."""
    ax = _axes(ax)
    field = np.asarray(vectors, dtype=np.float64)
    bitmap = np.asarray(problem.map.bitmap)
    ax.imshow(bitmap != 0, cmap="Greys", vmin=0, vmax=1.5, interpolation="nearest")
    ys, xs = np.mgrid[step // 2 : bitmap.shape[0] : step, step // 2 : bitmap.shape[1] : step]
    u, v = field[ys, xs, 0], field[ys, xs, 1]
    magnitude = np.hypot(u, v)
    if normalise:
        with np.errstate(invalid="ignore", divide="ignore"):
            u, v = (
                np.where(magnitude > 0, u / magnitude, 0),
                np.where(magnitude > 0, v / magnitude, 0),
            )
    # y grows downwards in the image, as in the field's pixel coordinates.
    colour: dict[str, Any] = {"color": "tab:blue"} if normalise else {"cmap": "viridis"}
    ax.quiver(
        xs,
        ys,
        u,
        v,
        *([] if normalise else [magnitude]),
        angles="xy",
        scale_units="xy",
        scale=1.0 / (0.8 * step) if normalise else None,
        width=0.003,
        **colour,
    )
    _draw_segments(ax, problem)
    ax.set_xlim(-0.5, bitmap.shape[1] - 0.5)
    ax.set_ylim(bitmap.shape[0] - 0.5, -0.5)
    ax.set_title(title)
    return ax


def field_figure(analysis: FieldAnalysis, *, step: int = 15) -> Figure:
    """Four panels: obstacles, distance map, repulsion (cf. the paper's Fig. 3) and the net
    field (cf. Fig. 7)."""
    import matplotlib.pyplot as plt

    problem = analysis.problem
    height, width = problem.map.height, problem.map.width
    aspect = height / max(width, 1)
    fig, axes = plt.subplots(2, 2, figsize=(11, 11 * aspect), constrained_layout=True)
    plot_obstacles(problem, axes[0, 0])
    plot_distance(problem, axes[0, 1])
    plot_vector_field(
        problem,
        analysis.potential.repulsion,
        axes[1, 0],
        step=step,
        title="repulsion (sum of eq. 5)",
    )
    plot_vector_field(
        problem,
        analysis.potential.net,
        axes[1, 1],
        step=step,
        title="net field F_net (eq. 6)",
        normalise=True,
    )
    m = problem.map
    fig.suptitle(
        f"{height} x {width} px at {m.resolution * 100:g} cm/px, "
        f"{len(m.obstacles)} obstacles, w = {problem.safety_width:g} px"
    )
    return fig


# --------------------------------------------------------------------------------------------
# Plans


def safety_band(path: Any, width: float, *, arc_points: int = 64) -> Path:
    """The safety region of a polyline as one matplotlib Path in data (pixel) units.

    The region is every point within ``width / 2`` of the polyline: a disc around each vertex
    and a rectangle along each segment. All pieces wind the same way, so matplotlib's
    non-zero fill draws their union once, with an even translucency where they overlap.
    Being in data units, the band keeps its width in pixels at any figure size or zoom.

    Parameters
    ----------
    path
        Vertices, float ``(N, 2)`` pixels.
    width
        The full band width w in pixels (the problem's safety width), > 0.
    arc_points
        Corners of each disc's polygon (its vertices lie on the circle).
    """
    from matplotlib.path import Path

    points = np.asarray(path, dtype=np.float64)
    if points.ndim != 2 or points.shape[1] != 2 or len(points) == 0:
        raise ValueError(f"path must be an (N, 2) array with N >= 1, got {points.shape}")
    if not width > 0:
        raise ValueError(f"width must be > 0, got {width}")
    radius = width / 2.0
    angles = np.linspace(0.0, 2.0 * np.pi, arc_points, endpoint=False)
    circle = radius * np.column_stack([np.cos(angles), np.sin(angles)])  # counter-clockwise
    polygons = [vertex + circle for vertex in points]
    for p0, p1 in zip(points[:-1], points[1:]):
        direction = p1 - p0
        length = float(np.hypot(*direction))
        if length == 0.0:
            continue  # the vertex discs cover a zero-length segment
        normal = radius / length * np.array([-direction[1], direction[0]])
        # Right side forwards, left side backwards: counter-clockwise like the discs.
        polygons.append(np.array([p0 - normal, p1 - normal, p1 + normal, p0 + normal]))
    return Path.make_compound_path(
        *(Path(np.vstack([polygon, polygon[:1]]), closed=True) for polygon in polygons)
    )


def plot_plan(problem: _core.Problem, result: _core.PlanResult, ax: Axes | None = None) -> Axes:
    """The map with the plan's best path and its safety band (width w, in pixels); with the
    refinement stage, the swarm's unrefined path too, dashed. The title names the stages that
    are not in the paper (corridor search, refinement) when they ran."""
    stages = ("+corridor" if result.corridor_stats.grid_width > 0 else "") + (
        "+refine" if result.unrefined_path.shape[0] >= 2 else ""
    )
    ax = plot_path(
        problem,
        np.asarray(result.path),
        collision_free=result.collision_free,
        title=f"{result.method.label}{stages}: {result.status.label}, fitness "
        f"{result.fitness:.2f}, D = {result.length:.0f} px",
        ax=ax,
    )
    unrefined = np.asarray(result.unrefined_path)
    if len(unrefined) >= 2:
        ax.plot(
            unrefined[:, 0],
            unrefined[:, 1],
            "--",
            color="0.35",
            linewidth=1.0,
            label=f"before refinement ({result.unrefined_length:.0f} px)",
        )
        ax.legend(loc="lower right", fontsize=7)
    return ax


def plot_path(
    problem: _core.Problem,
    path: npt.ArrayLike,
    *,
    collision_free: bool,
    title: str,
    label: str = "best path",
    ax: Axes | None = None,
) -> Axes:
    """The map with one path (pixels, (N, 2)) and its safety band, blue when collision free
    and orange when not."""
    from matplotlib.patches import PathPatch

    points = np.asarray(path, dtype=np.float64)
    ax = plot_obstacles(problem, _axes(ax, _map_figsize(problem, 5.5)))
    colour = "tab:blue" if collision_free else "tab:orange"
    width = problem.safety_width
    if width > 0:
        band = PathPatch(
            safety_band(points, width),
            facecolor=colour,
            edgecolor="none",
            alpha=0.25,
            label=f"safety band (w = {width:g} px)",
        )
        ax.add_patch(band)
    ax.plot(
        points[:, 0],
        points[:, 1],
        "-o",
        color=colour,
        linewidth=1.5,
        markersize=3.5,
        label=label,
    )
    ax.set_xlim(-0.5, problem.map.width - 0.5)
    ax.set_ylim(problem.map.height - 0.5, -0.5)
    ax.set_title(title, fontsize=10)
    ax.legend(loc="lower right", fontsize=7)
    return ax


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
    if ax_row is None:
        import matplotlib.pyplot as plt

        panel_width, panel_height = _map_figsize(problem, 3.2)
        _, axes = plt.subplots(
            1,
            len(snapshots),
            figsize=(panel_width * len(snapshots), panel_height),
            constrained_layout=True,
            squeeze=False,
        )
        ax_row = list(axes[0])
    elif len(ax_row) != len(snapshots):
        raise ValueError(
            f"ax_row needs {len(snapshots)} Axes (one per snapshot), got {len(ax_row)}"
        )

    bitmap = np.asarray(problem.map.bitmap) != 0
    for ax, snapshot in zip(ax_row, snapshots):
        paths = np.asarray(snapshot["paths"])
        scores = batch_fitness(problem, paths, config=fitness_config)
        best = int(np.argmax(scores["fitness"]))
        ax.imshow(bitmap, cmap="Greys", vmin=0, vmax=1.5, interpolation="nearest")
        _draw_segments(ax, problem)
        for k, swarm_path in enumerate(paths):
            ax.plot(
                swarm_path[:, 0],
                swarm_path[:, 1],
                "-",
                color="tab:blue",
                linewidth=0.7,
                alpha=0.6,
                label="swarm" if k == 0 else None,
            )
        ax.plot(
            paths[best, :, 0],
            paths[best, :, 1],
            "-",
            color="tab:red",
            linewidth=2.0,
            label="best of the iteration",
        )
        ax.set_xlim(-0.5, problem.map.width - 0.5)
        ax.set_ylim(problem.map.height - 0.5, -0.5)
        ax.set_xticks([])
        ax.set_yticks([])
        free = int(np.count_nonzero(scores["collision_free"]))
        ax.set_title(f"iteration {snapshot['iteration']}: {free}/{len(paths)} free", fontsize=9)
    ax_row[0].legend(loc="lower right", fontsize=6)
    if attempt > 0:
        ax_row[0].figure.suptitle(f"{result.method.label}, attempt {attempt + 1}", fontsize=10)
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
        A plan run with ``config.record_history`` (the default).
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

    fitness_ax.plot(x, history["best_fitness"], color="tab:blue", linewidth=1.6, label="best")
    fitness_ax.plot(x, history["mean_fitness"], color="tab:orange", linewidth=0.9, label="mean")
    fitness_ax.axhline(
        bias, color="tab:red", linestyle=":", linewidth=1.0, label=f"K_Bias = {bias:g}"
    )
    initial = np.asarray(history["iteration"]) == 0
    # An attempt's initial swarm took no step, so it has no W_field: leave a gap there.
    weight = np.where(initial, np.nan, np.asarray(history["w_field"], dtype=np.float64))
    weight_ax.plot(x, weight, color="tab:green", linewidth=0.8)
    restarts = x[initial & (np.asarray(history["restart"]) > 0)]
    for ax in (fitness_ax, weight_ax):
        for k, position in enumerate(restarts):
            label = "restart" if ax is fitness_ax and k == 0 else None
            ax.axvline(position, color="0.4", linestyle="--", linewidth=0.8, label=label)
    fitness_ax.set_ylabel("fitness")
    top = max(float(np.max(history["best_fitness"])), bias)
    fitness_ax.set_ylim(0, 1.2 * top)  # headroom for the legend
    fitness_ax.legend(loc="upper left", ncol=4, fontsize=7)
    fitness_ax.set_title(
        f"{result.method.label}: {result.status.label}, "
        f"{result.restarts} restart{'' if result.restarts == 1 else 's'}",
        fontsize=10,
    )
    weight_ax.set_ylabel("W_field")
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


def table5_curves_figure(result: Table5Result) -> Figure:
    """The run-averaged best fitness per iteration, one line per row (cf. the paper's
    Fig. 18): one panel pooled over all maps, then one per map."""
    import matplotlib.pyplot as plt

    from hpso_cpp.experiments.table5_metrics import POOLED
    from hpso_cpp.experiments.table5_report import map_title

    names = [POOLED] + [m.name for m in result.maps]
    columns = min(3, len(names))
    rows = math.ceil(len(names) / columns)
    fig, axes = plt.subplots(
        rows,
        columns,
        figsize=(5.2 * columns, 3.8 * rows),
        squeeze=False,
        constrained_layout=True,
    )
    bias = _core.FitnessConfig().k_bias
    titles = {POOLED: "all maps pooled"} | {m.name: map_title(m) for m in result.maps}
    for ax, name in zip(axes.flat, names):
        for row in result.rows:
            curve = result.curves[(row.key, name)]
            colour, style = _table5_row_style(row)
            ax.plot(
                np.arange(len(curve)),
                curve,
                color=colour,
                linestyle=style,
                linewidth=1.2,
                label=row.key,
            )
        ax.axhline(bias, color="0.3", linestyle=":", linewidth=0.8)
        ax.set_xscale("symlog", linthresh=10.0)
        ax.set_xlim(left=0)
        ax.set_ylim(0, 520)
        ax.set_title(titles[name], fontsize=9)
        ax.set_xlabel("iteration (linear to 10, log beyond)", fontsize=8)
        ax.set_ylabel("run-averaged best fitness", fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in list(axes.flat)[len(names) :]:
        ax.set_axis_off()
    handles, labels = axes.flat[0].get_legend_handles_labels()
    axes.flat[0].legend(handles, labels, fontsize=6, ncol=2, loc="lower right")
    fig.suptitle("Learning curves (cf. the paper's Fig. 18); dotted: K_Bias", fontsize=10)
    return fig


def table5_paths_figure(
    info: MapInfo,
    problem: _core.Problem,
    panels: Sequence[tuple[Table5Row, RunRecord, _core.PlanResult]],
) -> Figure:
    """One panel per (row, run record, replayed plan) on one Table 5 map, with the L* path
    dashed (cf. the paper's Fig. 17)."""
    import matplotlib.pyplot as plt

    from hpso_cpp.experiments.table5_report import map_title

    columns = min(4, max(len(panels), 1))
    rows = max(1, math.ceil(len(panels) / columns))
    aspect = info.height / max(info.width, 1)
    fig, axes = plt.subplots(
        rows,
        columns,
        figsize=(3.4 * columns, 3.4 * aspect * rows + 0.6),
        squeeze=False,
        constrained_layout=True,
    )
    optimum = np.asarray(info.optimum_points)
    for ax, (row, record, result) in zip(axes.flat, panels):
        plot_plan(problem, result, ax)
        if len(optimum):
            ax.plot(optimum[:, 0], optimum[:, 1], "k--", linewidth=1.0, label="L*")
        ax.set_title(
            f"{row.key}, seed {record.seed}\nfitness {record.fitness:.2f}, L/L* {record.ratio:.3f}",
            fontsize=8,
        )
        ax.set_xticks([])
        ax.set_yticks([])
        legend = ax.get_legend()
        if legend is not None:
            legend.remove()
    for ax in list(axes.flat)[len(panels) :]:
        ax.set_axis_off()
    fig.suptitle(
        f"Best path of each method on {map_title(info)} (cf. the paper's Fig. 17); dashed: L*",
        fontsize=10,
    )
    return fig


def _table5_row_style(row: Table5Row) -> tuple[Any, str]:
    import matplotlib

    if row.refine:
        return "black", "--" if row.corridor else "-"
    if row.w_big is not None:
        cmap = matplotlib.colormaps["Blues" if row.method == "h-pso" else "Reds"]
        return cmap(0.35 + 0.6 * (row.w_big - 0.6) / 0.4), "-"
    styles: dict[str, tuple[Any, str]] = {
        "pso-pfn": ("tab:cyan", "--"),
        "pso-native": ("tab:purple", ":"),
        "gsa-pfn": ("tab:orange", "--"),
        "gsa-native": ("tab:brown", ":"),
        "ga-native": ("tab:green", "-."),
    }
    return styles[row.method]
