"""The ground map the robot accumulates from its observations.

Frame: the field raster (metres, x right, y down, origin at the top-left corner; cell
``(row, col)`` covers ``[col * res, (col + 1) * res) x [row * res, (row + 1) * res)``, the
shape of :meth:`hpso_cpp.fields.Field.shape`), so :meth:`GroundMap.occupancy` goes straight
into :func:`hpso_cpp.problems.make_problem`.

Rules.

- *Obstacles are remembered.* Every observed segment and contact (:class:`Observation`) is
  drawn with a line of ``contact_thickness_m`` and adds one hit to the cells it covers;
  hits never decay (obstacles do not move). A cell is an obstacle once it has ``min_hits``
  hits (``1``: one sighting suffices; ``2`` or more rejects one-frame noise).
- *Seen ground.* The visible polygon of each observation (the image's footprint on the
  floor, clipped to the range ring) marks cells as seen. The blind zone in front of the
  feet is outside every footprint and is never marked by the frame taken there.
- *Unseen ground* is, by ``unseen``:

  ``"free"`` (default, free until seen): the planner plans through it optimistically and
  the loop re-plans when an obstacle appears;
  ``"obstacle"`` (unknown as obstacle): unseen cells are occupied, except within
  ``blind_radius_m`` of the robot's position passed to :meth:`GroundMap.occupancy` (the
  blind zone around its feet, where it stands and must be able to start).
- *Side lines.* FIRA's boundary lines are yellow, the colour of a hole; hole evidence within
  ``side_line_band_m`` of the field's left and right edges is dropped (the rules put no hole
  on a line).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from hpso_cpp._checks import positive
from hpso_cpp.fields import CLASS_IDS, Field
from hpso_cpp.walking.gait import Pose2D
from hpso_cpp.walking.perception import Observation

__all__ = ["UNSEEN_POLICIES", "GroundMap"]

#: How :meth:`GroundMap.occupancy` treats ground never seen.
UNSEEN_POLICIES = ("free", "obstacle")

_SHIFT = 4  # fractional bits of the subpixel drawing


class GroundMap:
    """An occupancy raster of the field built from observations.

    Parameters
    ----------
    field_width_m, field_height_m : float
        Size of the field, metres.
    resolution : float, default 0.01
        Metres per cell.
    contact_thickness_m : float, default 0.02
        Width of the line drawn for every observed segment (a contact alone is a disc of
        this diameter), metres; at least one cell.
    unseen : {"free", "obstacle"}, default "free"
        Treatment of unseen ground (see the module notes).
    blind_radius_m : float, default 0.35
        With ``unseen="obstacle"``, unseen cells within this distance of the robot count as
        free.
    min_hits : int, default 1
        Hits a cell needs to be an obstacle.
    change_cells : int, default 20
        :meth:`update` reports a change when at least this many cells became obstacles
        (with ``unseen="obstacle"`` also when this many cells were seen for the first time).
    side_line_band_m : float, default 0.06
        Hole evidence this close to the left or right field edge is dropped; 0 keeps it.

    Raises
    ------
    TypeError, ValueError
        For arguments of the wrong type or out of range.
    """

    def __init__(
        self,
        field_width_m: float,
        field_height_m: float,
        resolution: float = 0.01,
        *,
        contact_thickness_m: float = 0.02,
        unseen: str = "free",
        blind_radius_m: float = 0.35,
        min_hits: int = 1,
        change_cells: int = 20,
        side_line_band_m: float = 0.06,
    ) -> None:
        self.width_m = positive(field_width_m, "field_width_m")
        self.height_m = positive(field_height_m, "field_height_m")
        self.resolution = positive(resolution, "resolution")
        self.contact_thickness_m = positive(contact_thickness_m, "contact_thickness_m")
        self.blind_radius_m = positive(blind_radius_m, "blind_radius_m")
        if unseen not in UNSEEN_POLICIES:
            raise ValueError(f"unseen must be one of {UNSEEN_POLICIES}, got {unseen!r}")
        self.unseen = unseen
        for name, value in (("min_hits", min_hits), ("change_cells", change_cells)):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise TypeError(f"{name} must be an int, got {type(value).__name__}")
            if value < 1:
                raise ValueError(f"{name} must be >= 1, got {value}")
        self.min_hits = int(min_hits)
        self.change_cells = int(change_cells)
        band = float(side_line_band_m)
        if not (math.isfinite(band) and band >= 0.0):
            raise ValueError(f"side_line_band_m must be >= 0, got {side_line_band_m}")
        self.side_line_band_m = band
        rows = math.floor(self.height_m / self.resolution + 0.5)
        cols = math.floor(self.width_m / self.resolution + 0.5)
        if rows < 1 or cols < 1:
            raise ValueError("resolution is too coarse for the field")
        self.shape = (rows, cols)
        self._hits = np.zeros(self.shape, dtype=np.uint16)
        self._seen = np.zeros(self.shape, dtype=bool)
        self.updates = 0

    @classmethod
    def for_field(cls, field: Field, resolution: float = 0.01, **options: object) -> GroundMap:
        """An empty map of the size of ``field`` (its obstacles are not used)."""
        if not isinstance(field, Field):
            raise TypeError(f"field must be a Field, got {type(field).__name__}")
        return cls(field.width, field.height, resolution, **options)  # type: ignore[arg-type]

    # ----------------------------------------------------------------------------------------

    def _to_fixed(self, points: npt.NDArray[np.float64]) -> npt.NDArray[np.int32]:
        pixels = points / self.resolution - 0.5
        return np.rint(pixels * (1 << _SHIFT)).astype(np.int32)

    def _draw(
        self, segments: npt.NDArray[np.float64], contacts: npt.NDArray[np.float64]
    ) -> npt.NDArray[np.uint8]:
        import cv2

        canvas = np.zeros(self.shape, dtype=np.uint8)
        thickness = max(1, round(self.contact_thickness_m / self.resolution))
        limit = 4 * max(self.shape)  # cv2 draws far-off points, but keep the numbers small
        for a, b in self._to_fixed(segments.reshape(-1, 2)).reshape(-1, 2, 2):
            if np.abs(a).max() > limit << _SHIFT or np.abs(b).max() > limit << _SHIFT:
                continue
            cv2.line(canvas, (int(a[0]), int(a[1])), (int(b[0]), int(b[1])), 1, thickness,
                     cv2.LINE_8, _SHIFT)  # fmt: skip
        radius = max(1, round(0.5 * self.contact_thickness_m / self.resolution)) << _SHIFT
        for c in self._to_fixed(contacts.reshape(-1, 2)):
            if np.abs(c).max() > limit << _SHIFT:
                continue
            cv2.circle(canvas, (int(c[0]), int(c[1])), radius, 1, -1, cv2.LINE_8, _SHIFT)
        return canvas

    def update(self, observation: Observation) -> bool:
        """Add one observation.

        Parameters
        ----------
        observation : Observation
            From :func:`hpso_cpp.walking.perception.perceive`; not modified.

        Returns
        -------
        bool
            True when the occupancy changed noticeably (``change_cells``), i.e. a re-plan is
            due.
        """
        import cv2

        if not isinstance(observation, Observation):
            raise TypeError(f"observation must be an Observation, got {type(observation).__name__}")
        before = self._obstacles()
        seen_before = int(np.count_nonzero(self._seen))
        hole = CLASS_IDS["hole"]
        drawn = np.zeros(self.shape, dtype=np.uint8)
        for is_hole in (False, True):
            seg_sel = (observation.segment_classes == hole) == is_hole
            con_sel = (observation.classes == hole) == is_hole
            canvas = self._draw(observation.segments[seg_sel], observation.contacts[con_sel])
            if is_hole and self.side_line_band_m > 0.0:
                band = math.ceil(self.side_line_band_m / self.resolution)
                canvas[:, :band] = 0
                canvas[:, self.shape[1] - band :] = 0
            drawn |= canvas
        self._hits = np.minimum(self._hits.astype(np.uint32) + drawn, 65535).astype(np.uint16)
        if len(observation.visible) >= 3:
            seen = np.zeros(self.shape, dtype=np.uint8)
            polygon = self._to_fixed(observation.visible)
            cv2.fillPoly(seen, [polygon.reshape(-1, 1, 2)], 1, cv2.LINE_8, _SHIFT)
            self._seen |= seen.astype(bool)
        self.updates += 1
        changed = int(np.count_nonzero(self._obstacles() & ~before))
        if changed >= self.change_cells:
            return True
        if self.unseen == "obstacle":
            return int(np.count_nonzero(self._seen)) - seen_before >= self.change_cells
        return False

    def _obstacles(self) -> npt.NDArray[np.bool_]:
        result: npt.NDArray[np.bool_] = self._hits >= self.min_hits
        return result

    def occupancy(self, robot: Pose2D | None = None) -> npt.NDArray[np.uint8]:
        """The map for the planner.

        Parameters
        ----------
        robot : Pose2D, optional
            The robot's (believed) pose; with ``unseen="obstacle"`` the unseen cells within
            ``blind_radius_m`` of it are free. Ignored with ``unseen="free"``.

        Returns
        -------
        numpy.ndarray
            New ``uint8 (H, W)`` array: 1 obstacle, 0 free.
        """
        if robot is not None and not isinstance(robot, Pose2D):
            raise TypeError(f"robot must be a Pose2D or None, got {type(robot).__name__}")
        occupied = self._obstacles()
        if self.unseen == "obstacle":
            unknown = ~self._seen
            if robot is not None:
                rows, cols = np.ogrid[: self.shape[0], : self.shape[1]]
                x = (cols + 0.5) * self.resolution
                y = (rows + 0.5) * self.resolution
                near = (x - robot.x) ** 2 + (y - robot.y) ** 2 <= self.blind_radius_m**2
                unknown = unknown & ~near
            occupied = occupied | unknown
        return occupied.astype(np.uint8)

    def seen(self) -> npt.NDArray[np.bool_]:
        """New ``bool (H, W)`` array: ground inside at least one observation's footprint."""
        return self._seen.copy()

    def hits(self) -> npt.NDArray[np.uint16]:
        """New ``uint16 (H, W)`` array: how many observations marked each cell."""
        return self._hits.copy()

    def iou(self, field: Field) -> float:
        """Intersection over union of the mapped obstacles with the true ones, inside the
        seen area.

        With ``M`` the mapped obstacle cells (``min_hits`` reached), ``T`` the field's
        rasterised obstacles (:meth:`Field.rasterise` at this resolution) and ``S`` the seen
        cells: ``|M & T & S| / |(M | T) & S|``. Unseen cells count for neither side. 1.0
        when the seen area holds no obstacle on either side.

        Raises
        ------
        TypeError
            If ``field`` is not a Field.
        ValueError
            If the field's raster has another shape than the map.
        """
        if not isinstance(field, Field):
            raise TypeError(f"field must be a Field, got {type(field).__name__}")
        truth = field.rasterise(self.resolution)[0].astype(bool)
        if truth.shape != self.shape:
            raise ValueError(f"field raster {truth.shape} does not match the map {self.shape}")
        mapped = self._obstacles()
        union = int(np.count_nonzero((mapped | truth) & self._seen))
        if union == 0:
            return 1.0
        return int(np.count_nonzero(mapped & truth & self._seen)) / union
