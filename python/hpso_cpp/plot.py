"""Figures (matplotlib, the ``plot`` extra). Functions take ``ax=None`` and return the Axes;
none of them shows a window."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from hpso_cpp import _core

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from hpso_cpp.analysis import FieldAnalysis


def _axes(ax: Axes | None) -> Axes:
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    _, new_ax = plt.subplots()
    return new_ax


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
