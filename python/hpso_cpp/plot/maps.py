"""Maps, fields and plans drawn on the map (the frame, the obstacles by kind, the distance and
vector fields, the safety band, a plan or a path); see :mod:`hpso_cpp.plot` for the units and
colours."""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import numpy.typing as npt

from hpso_cpp import _core
from hpso_cpp.frames import MapFrame as WorldFrame

if TYPE_CHECKING:
    from collections.abc import Sequence

    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from matplotlib.path import Path

    from hpso_cpp.analysis import FieldAnalysis
    from hpso_cpp.fields import Field

#: The colours of the figures (Okabe-Ito, colour-blind safe), by what they show.
COLOURS: dict[str, str] = {
    "start": "#009E73",  # bluish green
    "finish": "#D55E00",  # vermillion
    "path": "#0072B2",  # blue: the best (final, refined when refined) path
    "path_touching": "#CC79A7",  # reddish purple: a best path that touches obstacles
    "unrefined": "#000000",  # black, dashed: the swarm's path before refinement
    "swarm": "#56B4E9",  # sky blue: every particle's path
    "optimum": "#000000",  # black, dotted: L*
    "wall": "#4D4D4D",  # dark grey
    "gate": "#E69F00",  # orange
    "hole": "#F0E442",  # yellow
    "unknown": "#BBBBBB",  # light grey
    "obstacle": "#7F7F7F",  # grey: an obstacle of a bitmap, whose kind is not known
}

#: Obstacle kinds in a class map (:func:`obstacle_classes`): value -> name.
OBSTACLE_KINDS: dict[int, str] = {1: "wall", 2: "gate", 3: "hole", 4: "unknown", 5: "obstacle"}

#: Obstacles are numbered on the map only when there are at most this many.
MAX_OBSTACLE_LABELS = 12

UNITS = ("m", "px")


@dataclass(frozen=True)
class MapFrame:
    """Where a problem's pixels go in a figure: metres in the map's world frame with y up
    (``units="m"``, the conversion of :class:`hpso_cpp.frames.MapFrame`, the map's origin
    included) or pixels with y down (``units="px"``). A map rotated by its origin's yaw is
    drawn in its own axes, placed at the origin's x and y (an image cannot be turned)."""

    units: str
    resolution: float
    width: int
    height: int
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @classmethod
    def of(cls, problem: _core.Problem, units: str = "m") -> MapFrame:
        if units not in UNITS:
            raise ValueError(f"units must be one of {UNITS}, got {units!r}")
        m = problem.map
        x, y, yaw = m.origin
        return cls(units, float(m.resolution), int(m.width), int(m.height), (x, y, yaw))

    @property
    def world(self) -> WorldFrame:
        """The world frame the figure draws in (the yaw left out)."""
        x, y, _ = self.origin
        return WorldFrame(self.resolution, self.height, self.width, (x, y, 0.0))

    @property
    def scale(self) -> float:
        """Figure units per pixel (for lengths)."""
        return self.resolution if self.units == "m" else 1.0

    @property
    def unit(self) -> str:
        return "m" if self.units == "m" else "px"

    def points(self, pixels: npt.ArrayLike) -> npt.NDArray[np.float64]:
        """(..., 2) pixel coordinates in figure units."""
        p = np.asarray(pixels, dtype=np.float64)
        if self.units == "px":
            return p
        return self.world.to_world(p)

    def vectors(self, u: npt.ArrayLike, v: npt.ArrayLike) -> tuple[Any, Any]:
        """Vector components in pixel axes turned to figure axes (y flipped in metres)."""
        return (np.asarray(u), -np.asarray(v)) if self.units == "m" else (u, v)

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """imshow's extent (left, right, bottom, top) for an image in row order."""
        if self.units == "px":
            return (-0.5, self.width - 0.5, self.height - 0.5, -0.5)
        left, right, bottom, top = self.world.bounds()
        return (left, right, bottom, top)

    def decorate(self, ax: Axes, *, labels: bool = True) -> None:
        """Limits, equal aspect and the axis labels with units."""
        left, right, bottom, top = self.extent
        ax.set_xlim(left, right)
        ax.set_ylim(bottom, top)
        ax.set_aspect("equal")
        if labels:
            if self.units == "m":
                along = " along the map" if self.origin[2] != 0.0 else ""
                ax.set_xlabel(f"x{along} (m)", fontsize=8)
                ax.set_ylabel(f"y{along} (m)", fontsize=8)
            else:
                ax.set_xlabel("x (px)", fontsize=8)
                ax.set_ylabel("y (px, down)", fontsize=8)
        ax.tick_params(labelsize=7)


def _axes(ax: Axes | None, figsize: tuple[float, float] | None = None) -> Axes:
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt

    _, new_ax = plt.subplots(figsize=figsize, constrained_layout=True)
    return new_ax


def _map_figsize(problem: _core.Problem, width: float) -> tuple[float, float]:
    """A figure size ``width`` inches wide with the map's aspect ratio (plus a title line
    and the axis labels)."""
    return width, (width - 0.8) * problem.map.height / max(problem.map.width, 1) + 1.0


def _draw_segments(ax: Axes, problem: _core.Problem, frame: MapFrame) -> None:
    for segment, key, label in (
        (problem.start, "start", "start"),
        (problem.finish, "finish", "finish line"),
    ):
        a, b = frame.points(np.asarray(segment.a)), frame.points(np.asarray(segment.b))
        colour = COLOURS[key]
        if np.array_equal(a, b):
            label = "goal" if key == "finish" else label
            ax.plot(a[0], a[1], "o", color=colour, markersize=7, label=label)
        else:
            ax.plot([a[0], b[0]], [a[1], b[1]], "-", color=colour, linewidth=3.0, label=label)


def obstacle_classes(
    problem: _core.Problem,
    field: Field | None = None,
    unknown: npt.ArrayLike | None = None,
    kinds: npt.ArrayLike | None = None,
) -> npt.NDArray[np.uint8]:
    """The kind of every obstacle pixel (:data:`OBSTACLE_KINDS`): 0 free, 1 wall, 2 gate,
    3 hole (from ``field``'s polygons, rasterised at the problem's resolution, or from
    ``kinds``, a raster of those ids such as a colour image's segmentation), 4 unknown
    (the cells ``unknown`` marks, e.g. a ROS map's), 5 an obstacle of unknown kind.

    Raises
    ------
    ValueError
        If the field's, the kinds' or the unknown mask's raster does not match the
        problem's map.
    """
    bitmap = np.asarray(problem.map.bitmap) != 0
    classes = np.where(bitmap, 5, 0).astype(np.uint8)
    if field is not None:
        drawn = np.asarray(_core.rasterise_field_classes(field.spec(), problem.map.resolution))
        if drawn.shape != bitmap.shape:
            raise ValueError(f"the field rasterises to {drawn.shape}, the map is {bitmap.shape}")
        classes = np.where(bitmap & (drawn > 0), drawn, classes).astype(np.uint8)
    if kinds is not None:
        raster = np.asarray(kinds, dtype=np.uint8)
        if raster.shape != bitmap.shape:
            raise ValueError(f"the kinds raster is {raster.shape}, the map is {bitmap.shape}")
        known = bitmap & (raster > 0) & (raster <= 3)
        classes = np.where(known, raster, classes).astype(np.uint8)
    if unknown is not None:
        mask = np.asarray(unknown, dtype=bool)
        if mask.shape != bitmap.shape:
            raise ValueError(f"the unknown mask is {mask.shape}, the map is {bitmap.shape}")
        classes[mask & bitmap] = 4
    return classes


def _class_image(classes: npt.NDArray[np.uint8]) -> npt.NDArray[np.float64]:
    from matplotlib.colors import to_rgba

    image = np.ones((*classes.shape, 4), dtype=np.float64)
    for value, name in OBSTACLE_KINDS.items():
        image[classes == value] = to_rgba(COLOURS[name])
    return image


def _kind_handles(classes: npt.NDArray[np.uint8]) -> list[Any]:
    from matplotlib.patches import Patch

    present = set(np.unique(classes).tolist())
    return [
        Patch(facecolor=COLOURS[name], edgecolor="0.3", linewidth=0.5, label=name)
        for value, name in OBSTACLE_KINDS.items()
        if value in present
    ]


def _legend(ax: Axes, extra: Sequence[Any] = (), **kwargs: Any) -> None:
    """One legend below the map: the lines' labels and the obstacle kinds' patches."""
    handles, labels = ax.get_legend_handles_labels()
    handles = [*handles, *extra]
    options: dict[str, Any] = {
        "loc": "upper center",
        "bbox_to_anchor": (0.5, -0.1),
        "fontsize": 7,
        "ncol": 3,
        "frameon": False,
    }
    options.update(kwargs)
    ax.legend(handles=handles, **options)


def plot_obstacles(
    problem: _core.Problem,
    ax: Axes | None = None,
    *,
    classes: npt.ArrayLike | None = None,
    units: str = "m",
    numbers: bool | None = None,
    legend: bool = True,
) -> Axes:
    """The map with each obstacle coloured by its kind, start and finish, and a legend.

    Parameters
    ----------
    classes
        The kind of each pixel (:func:`obstacle_classes`); default: every obstacle of unknown
        kind.
    units
        ``"m"`` (metres, y up) or ``"px"`` (pixels, y down).
    numbers
        Number each obstacle at one of its own pixels; default: only when there are at most
        :data:`MAX_OBSTACLE_LABELS`.
    legend
        Draw the legend (below the map).
    """
    frame = MapFrame.of(problem, units)
    ax = _axes(ax, _map_figsize(problem, 5.5))
    kinds = obstacle_classes(problem) if classes is None else np.asarray(classes, np.uint8)
    ax.imshow(_class_image(kinds), extent=frame.extent, interpolation="nearest")
    count = len(problem.map.obstacles)
    if numbers is None:
        numbers = count <= MAX_OBSTACLE_LABELS
    if numbers:
        labels = np.asarray(problem.map.labels)
        for o in problem.map.obstacles:
            ys, xs = np.nonzero(labels == o.label)
            if len(xs) == 0:
                continue
            cx, cy = o.centroid
            k = int(np.argmin((xs - cx) ** 2 + (ys - cy) ** 2))  # a pixel of the obstacle
            x, y = frame.points(np.array([xs[k], ys[k]], dtype=np.float64))
            ax.annotate(
                str(o.label), (x, y), fontsize=7, ha="center", va="center",
                bbox={"boxstyle": "round,pad=0.15", "facecolor": "white", "alpha": 0.8,
                      "linewidth": 0},
            )  # fmt: skip
    _draw_segments(ax, problem, frame)
    frame.decorate(ax)
    ax.set_title(
        f"obstacles ({count})" + ("" if numbers or count == 0 else ", too many to number"),
        fontsize=10,
    )
    ax._hpso_kinds = _kind_handles(kinds)  # type: ignore[attr-defined]
    if legend:
        _legend(ax, ax._hpso_kinds)  # type: ignore[attr-defined]
    return ax


def plot_distance(problem: _core.Problem, ax: Axes | None = None, *, units: str = "m") -> Axes:
    """The distance map with the safety half-width w / 2 contoured."""
    frame = MapFrame.of(problem, units)
    ax = _axes(ax)
    distance = np.asarray(problem.map.distance, dtype=np.float64)
    finite = np.where(np.isfinite(distance), distance, np.nan) * frame.scale
    image = ax.imshow(finite, cmap="magma", extent=frame.extent)
    ax.figure.colorbar(
        image, ax=ax, fraction=0.046, pad=0.02, label=f"distance to an obstacle ({frame.unit})"
    )
    if np.isfinite(distance).any() and problem.safety_width > 0:
        ax.contour(
            finite,
            levels=[problem.safety_width / 2 * frame.scale],
            colors="cyan",
            linewidths=0.8,
            extent=frame.extent,
            origin="upper",
        )
    _draw_segments(ax, problem, frame)
    frame.decorate(ax)
    ax.set_title("distance to obstacles (cyan: w/2)", fontsize=10)
    ax.legend(loc="lower right", fontsize=7)
    return ax


def plot_vector_field(
    problem: _core.Problem,
    vectors: Any,
    ax: Axes | None = None,
    *,
    step: int = 15,
    title: str = "",
    normalise: bool = False,
    units: str = "m",
) -> Axes:
    """A quiver plot of an (H, W, 2) vector field (pixel axes) every ``step`` pixels over the
    map; arrows of the raw field are coloured by their magnitude."""
    frame = MapFrame.of(problem, units)
    ax = _axes(ax)
    field = np.asarray(vectors, dtype=np.float64)
    bitmap = np.asarray(problem.map.bitmap)
    ax.imshow(
        bitmap != 0, cmap="Greys", vmin=0, vmax=1.5, interpolation="nearest", extent=frame.extent
    )
    ys, xs = np.mgrid[step // 2 : bitmap.shape[0] : step, step // 2 : bitmap.shape[1] : step]
    u, v = field[ys, xs, 0], field[ys, xs, 1]
    magnitude = np.hypot(u, v)
    if normalise:
        with np.errstate(invalid="ignore", divide="ignore"):
            u, v = (
                np.where(magnitude > 0, u / magnitude, 0),
                np.where(magnitude > 0, v / magnitude, 0),
            )
    u, v = frame.vectors(u, v)
    anchors = frame.points(np.stack([xs, ys], axis=-1).astype(np.float64))
    colour: dict[str, Any] = {"color": COLOURS["path"]} if normalise else {"cmap": "viridis"}
    arrows = ax.quiver(
        anchors[..., 0],
        anchors[..., 1],
        u,
        v,
        *([] if normalise else [magnitude]),
        angles="xy",
        scale_units="xy",
        scale=1.0 / (0.8 * step * frame.scale) if normalise else None,
        width=0.003,
        **colour,
    )
    if not normalise:
        ax.figure.colorbar(arrows, ax=ax, fraction=0.046, pad=0.02, label="magnitude")
    _draw_segments(ax, problem, frame)
    frame.decorate(ax)
    ax.set_title(title, fontsize=10)
    ax.legend(loc="lower right", fontsize=7)
    return ax


def field_figure(
    analysis: FieldAnalysis,
    *,
    step: int = 15,
    units: str = "m",
    classes: npt.ArrayLike | None = None,
) -> Figure:
    """Four panels: obstacles, distance map, repulsion (cf. the paper's Fig. 3) and the net
    field (cf. Fig. 7)."""
    import matplotlib.pyplot as plt

    problem = analysis.problem
    height, width = problem.map.height, problem.map.width
    aspect = height / max(width, 1)
    fig, axes = plt.subplots(2, 2, figsize=(11, 9.6 * aspect + 1.0), constrained_layout=True)
    obstacles = plot_obstacles(problem, axes[0, 0], classes=classes, units=units, legend=False)
    _legend(obstacles, obstacles._hpso_kinds, ncol=4)  # type: ignore[attr-defined]
    plot_distance(problem, axes[0, 1], units=units)
    plot_vector_field(
        problem,
        analysis.potential.repulsion,
        axes[1, 0],
        step=step,
        title="repulsion (sum of eq. 5)",
        units=units,
    )
    plot_vector_field(
        problem,
        analysis.potential.net,
        axes[1, 1],
        step=step,
        title="net field F_net (eq. 6), direction only",
        normalise=True,
        units=units,
    )
    m = problem.map
    fig.suptitle(
        f"{height} x {width} px at {m.resolution * 100:g} cm/px "
        f"({width * m.resolution:g} x {height * m.resolution:g} m), "
        f"{len(m.obstacles)} obstacles, w = {problem.safety_width:g} px"
    )
    return fig


# --------------------------------------------------------------------------------------------
# Plans


def safety_band(path: Any, width: float, *, arc_points: int = 64) -> Path:
    """The safety region of a polyline as one matplotlib Path in data units.

    The region is every point within ``width / 2`` of the polyline: a disc around each vertex
    and a rectangle along each segment. All pieces wind the same way, so matplotlib's
    non-zero fill draws their union once, with an even translucency where they overlap.
    Being in data units, the band keeps its width at any figure size or zoom.

    Parameters
    ----------
    path
        Vertices, float ``(N, 2)``, in the units of the axes (pixels or metres).
    width
        The full band width w in the same units, > 0.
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


def length_label(length_px: float, resolution: float, units: str = "m", name: str = "D") -> str:
    """A path length for a figure's title in the figure's units: ``D = 4.74 m`` (``units``
    "m") or ``D = 95 px``."""
    if units == "px":
        return f"{name} = {length_px:.0f} px"
    return f"{name} = {length_px * resolution:.2f} m"


def plot_plan(
    problem: _core.Problem,
    result: _core.PlanResult,
    ax: Axes | None = None,
    *,
    classes: npt.ArrayLike | None = None,
    units: str = "m",
    legend: bool = True,
) -> Axes:
    """The map with the plan's best path and its safety band (width w); with the refinement
    stage, the swarm's path before refinement too, black and dashed. The title names the
    stages that are not in the paper (corridor search, refinement) when they ran."""
    stages = ("+corridor" if result.corridor_stats.grid_width > 0 else "") + (
        "+refine" if result.unrefined_path.shape[0] >= 2 else ""
    )
    unrefined = np.asarray(result.unrefined_path)
    refined = len(unrefined) >= 2
    ax = plot_path(
        problem,
        np.asarray(result.path),
        collision_free=result.collision_free,
        title=f"{result.method.label}{stages}: {result.status.label}, fitness "
        f"{result.fitness:.2f}, {length_label(result.length, problem.map.resolution, units)}",
        label="best path, refined" if refined else "best path",
        ax=ax,
        classes=classes,
        units=units,
        legend=False,
    )
    if refined:
        frame = MapFrame.of(problem, units)
        points = frame.points(unrefined)
        ax.plot(
            points[:, 0],
            points[:, 1],
            "--",
            color=COLOURS["unrefined"],
            linewidth=1.0,
            label=f"swarm's path before refinement ({result.unrefined_length:.0f} px)",
        )
    if legend:
        _legend(ax, ax._hpso_kinds)  # type: ignore[attr-defined]
    return ax


def plot_path(
    problem: _core.Problem,
    path: npt.ArrayLike,
    *,
    collision_free: bool,
    title: str,
    label: str = "best path",
    ax: Axes | None = None,
    classes: npt.ArrayLike | None = None,
    units: str = "m",
    legend: bool = True,
) -> Axes:
    """The map with one path (pixels, (N, 2)) and its safety band, blue when collision free
    and reddish purple when not."""
    from matplotlib.patches import PathPatch

    frame = MapFrame.of(problem, units)
    points = frame.points(np.asarray(path, dtype=np.float64))
    ax = plot_obstacles(
        problem, _axes(ax, _map_figsize(problem, 5.5)), classes=classes, units=units,
        legend=False,
    )  # fmt: skip
    colour = COLOURS["path" if collision_free else "path_touching"]
    width = problem.safety_width
    if width > 0:
        band = PathPatch(
            safety_band(points, width * frame.scale),
            facecolor=colour,
            edgecolor="none",
            alpha=0.25,
            label=f"safety band (w = {width * frame.scale:g} {frame.unit})",
        )
        ax.add_patch(band)
    ax.plot(
        points[:, 0],
        points[:, 1],
        "-o",
        color=colour,
        linewidth=1.5,
        markersize=3.5,
        label=label + ("" if collision_free else " (touches obstacles)"),
    )
    frame.decorate(ax)
    ax.set_title(title, fontsize=10)
    if legend:
        _legend(ax, ax._hpso_kinds)  # type: ignore[attr-defined]
    return ax
