"""Figures (matplotlib, the ``plot`` extra). Functions take ``ax=None`` and return the Axes;
none of them shows a window.

Maps are drawn in metres with y up (``units="m"``, the default: x to the right and y up from
the map's lower-left corner, the frame of a ROS map) or in the problem's pixels with y down as
in the image (``units="px"``). Planning always works in pixels; only the drawing converts. The
colours (:data:`COLOURS`) come from the Okabe-Ito palette, which stays distinct under the
common colour-vision deficiencies; each obstacle kind has its own, named in the legend.

:mod:`.maps` draws maps, fields and plans; :mod:`.curves` the search (swarm snapshots,
learning curves) and the Table 5 figures.
"""

from __future__ import annotations

from hpso_cpp.plot.curves import (
    TABLE5_FAMILIES,
    plan_figure,
    plot_convergence,
    plot_learning_curve,
    table5_curves_figure,
    table5_family,
    table5_paths_figure,
)
from hpso_cpp.plot.maps import (
    COLOURS,
    MAX_OBSTACLE_LABELS,
    OBSTACLE_KINDS,
    UNITS,
    MapFrame,
    field_figure,
    obstacle_classes,
    plot_distance,
    plot_obstacles,
    plot_path,
    plot_plan,
    plot_vector_field,
    safety_band,
)

__all__ = [
    "COLOURS",
    "MAX_OBSTACLE_LABELS",
    "OBSTACLE_KINDS",
    "TABLE5_FAMILIES",
    "UNITS",
    "MapFrame",
    "field_figure",
    "obstacle_classes",
    "plan_figure",
    "plot_convergence",
    "plot_distance",
    "plot_learning_curve",
    "plot_obstacles",
    "plot_path",
    "plot_plan",
    "plot_vector_field",
    "safety_band",
    "table5_curves_figure",
    "table5_family",
    "table5_paths_figure",
]
