"""Seeded random FIRA HuroCup obstacle-run fields.

:func:`random_field` draws a field that follows the obstacle-run rules summarised in the
project's ``FIRA_RULES.md``: at least five thin blue walls (straight or V-shaped), one red
gate, one yellow hole, at least one obstacle on the straight line from the start point to the
finish line, an obstacle-free disc of radius C around the start point, and a way at least S
wide from the start to the finish line. With ``gate_only=True`` the only way that wide leads
under the gate.

Layout (the same conventions as the shipped default field, :func:`hpso_cpp.fields.default_field`):
metres, origin at the top-left corner of the map, x across the field and y down. The map is
W wide; the finish line spans the full width at ``y = B`` with the end zone ``0 <= y < B``
above it; the start point lies at ``(W / 2, B + L)``, L below the finish line, and the map
ends ``behind_start`` (the larger of C, the obstacle-free radius around the start, and S / 2)
below the start point, so that the rules' disc of diameter S, and the robot, fit on the map
at the start point: the planner treats the map's edge as an obstacle (a robot that leaves
the field fails its run). The side lines are
``x = 0`` and ``x = W``. Every obstacle lies between the finish line and the start point.

All randomness comes from ``numpy.random.default_rng(seed)`` and is drawn in a fixed order;
trigonometry uses Python's :mod:`math` on scalars rather than numpy's vectorised kernels, and
every vertex is rounded to 0.1 mm (:data:`COORDINATE_DECIMALS`) before any check, so a seed
gives the same field on any machine (up to a double-rounding tie, which would need a
coordinate to land exactly half-way between two 0.1 mm steps).

Every drawn field is checked with the exact corridor tests on its polygons
(:func:`hpso_cpp.measures.corridor_exists`, :func:`hpso_cpp.measures.direct_line_blocked`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np
import numpy.typing as npt
from shapely.geometry import LineString, Point, Polygon

from hpso_cpp import _checks
from hpso_cpp._checks import real
from hpso_cpp.fields import DEFAULT_SAFETY_WIDTH_M, Field, FieldObstacle
from hpso_cpp.measures import corridor_exists, direct_line_blocked

__all__ = [
    "COORDINATE_DECIMALS",
    "PRESETS",
    "RASTER_MARGIN",
    "FieldPreset",
    "check_presets",
    "random_field",
]

#: Decimal places (metres) kept of every generated vertex: a 0.1 mm grid.
COORDINATE_DECIMALS = 4

#: Extra narrowing (metres) of the gaps that block a gate-only field for the robot itself.
#: The planner tests pixel centres, not polygons: every point of a rasterised polygon lies
#: within about 1.12 px of the centre of a set pixel (an 8-connected outline is set within
#: half a pixel across itself and up to a pixel along), so a gap narrower than
#: ``safety_width - RASTER_MARGIN`` in metres stays closed for a robot of width
#: ``safety_width`` at any resolution of 0.01 m/px or finer (1.5 px of margin per side).
RASTER_MARGIN = 0.03

_LOCAL_TRIES = 60  # placements tried per obstacle before an attempt is given up
_FINISH_MARGIN = 0.05  # m kept free between the finish line and the nearest obstacle
_BARRIER_JITTER = 0.02  # m, vertical scatter of the pieces of a gate-only barrier
_MAX_TILT = math.pi / 3  # straight walls and the gate: at most 60 degrees off the x axis


# --------------------------------------------------------------------------------------------
# presets


def _check_range(value: object, name: str, *, integer: bool = False) -> tuple[float, float]:
    """Return a ``(low, high)`` pair with ``0 <= low <= high``, or raise."""
    if not isinstance(value, tuple) or len(value) != 2:
        raise TypeError(f"{name} must be a tuple (low, high)")
    low, high = real(value[0], f"{name}[0]"), real(value[1], f"{name}[1]")
    if integer and (low != int(low) or high != int(high)):
        raise ValueError(f"{name} must hold whole numbers, got {value!r}")
    if not 0.0 <= low <= high:
        raise ValueError(f"{name} must satisfy 0 <= low <= high, got {value!r}")
    return low, high


@dataclass(frozen=True)
class FieldPreset:
    """Dimensions of one FIRA size class, and the ranges the generator draws obstacles from.

    The first six attributes are the rules' table (``FIRA_RULES.md``) plus the robot width;
    the rest describe the obstacles, which the rules give only as lower bounds or rough sizes
    and which are the same for both size classes.

    Attributes
    ----------
    name : str
        Label used in generated field names (``"adult"``, ``"kid"``).
    length : float
        L, start point to finish line, metres.
    width : float
        W, distance between the side lines (the map's width), metres.
    end_zone : float
        B, depth of the end zone behind the finish line, metres.
    start_free_radius : float
        C, radius of the obstacle-free disc around the start point, metres.
    corridor : float
        S, diameter of the disc that must be able to travel from the start point to the
        finish line, metres.
    safety_width : float
        Robot width w stored as the field's ``safety_width`` (the planner keeps w / 2 from
        obstacles), metres; smaller than S.
    behind_start : float
        Map margin below the start point, metres; None (the default) takes the larger of
        ``start_free_radius`` and ``corridor / 2``, so that the disc of diameter S that must
        reach the finish fits on the map at the start point.
    wall_count : tuple of int
        Inclusive range of the number of walls (the rules demand at least 5).
    wall_thickness : float
        Thickness of every wall, metres (binders, about 5 cm).
    wall_length : tuple of float
        Length range of straight walls, metres (the rules demand at least 0.40).
    v_arm_length : tuple of float
        Length range of each arm of a V-shaped wall, measured along its centre line from the
        apex, metres.
    v_wall_probability : float
        Probability that a freely placed wall is V-shaped.
    gate_length : tuple of float
        Length range of the gate, metres (the rules demand at least 0.50).
    gate_thickness : float
        Depth of the gate's rectangle in the top-down view, metres.
    hole_semi_axes : tuple of float
        Range of both semi-axes of the ellipse the hole's vertices lie on, metres.
    min_gap : float
        Smallest distance between two obstacles, metres. It keeps obstacles separate
        connected components in rasters and segmentations; the rules allow obstacles closer
        than S, which this still does.
    """

    name: str
    length: float
    width: float
    end_zone: float
    start_free_radius: float
    corridor: float
    safety_width: float
    behind_start: float | None = None
    wall_count: tuple[int, int] = (5, 7)
    wall_thickness: float = 0.05
    wall_length: tuple[float, float] = (0.40, 0.80)
    v_arm_length: tuple[float, float] = (0.40, 0.60)
    v_wall_probability: float = 0.3
    gate_length: tuple[float, float] = (0.50, 0.90)
    gate_thickness: float = 0.08
    hole_semi_axes: tuple[float, float] = (0.12, 0.25)
    min_gap: float = 0.10

    def __post_init__(self) -> None:
        if not isinstance(self.name, str) or not self.name:
            raise TypeError("name must be a non-empty str")
        for key in (
            "length",
            "width",
            "end_zone",
            "start_free_radius",
            "corridor",
            "safety_width",
            "wall_thickness",
            "gate_thickness",
            "min_gap",
        ):
            if real(getattr(self, key), key) <= 0.0:
                raise ValueError(f"{key} must be positive, got {getattr(self, key)!r}")
        if self.behind_start is None:
            object.__setattr__(self, "behind_start", self._default_behind_start())
        if real(self.behind_start, "behind_start") < 0.0:
            raise ValueError(f"behind_start must be non-negative, got {self.behind_start!r}")
        probability = real(self.v_wall_probability, "v_wall_probability")
        if not 0.0 <= probability <= 1.0:
            raise ValueError(f"v_wall_probability must be in [0, 1], got {probability!r}")
        low, _ = _check_range(self.wall_count, "wall_count", integer=True)
        if low < 1:
            raise ValueError(f"wall_count must allow at least one wall, got {self.wall_count}")
        for key in ("wall_length", "v_arm_length", "gate_length", "hole_semi_axes"):
            if _check_range(getattr(self, key), key)[0] <= 0.0:
                raise ValueError(f"{key} must be positive, got {getattr(self, key)!r}")
        if self.safety_width >= self.corridor:
            raise ValueError("safety_width must be smaller than the corridor S")
        if self.corridor >= self.width:
            raise ValueError("the corridor S must be narrower than the field")
        if self.start_free_radius >= self.length:
            raise ValueError("start_free_radius must be smaller than length")

    @property
    def height(self) -> float:
        """Map height in metres: end zone, start-to-finish length and the margin behind."""
        behind = self._default_behind_start() if self.behind_start is None else self.behind_start
        return self.end_zone + self.length + behind

    def _default_behind_start(self) -> float:
        return max(self.start_free_radius, self.corridor / 2.0)

    @property
    def start(self) -> tuple[float, float]:
        """Start point ``(x, y)`` in metres, centred between the side lines."""
        return (self.width / 2.0, self.end_zone + self.length)

    @property
    def finish(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """Finish line across the full width at ``y = end_zone``."""
        return ((0.0, self.end_zone), (self.width, self.end_zone))


#: The two FIRA HuroCup size classes (numbers from FIRA_RULES.md, W the suggested width).
#: Adult: the robot width 0.40 m is the project's default (``default_field.json``), two
#: thirds of S = 0.60 m. Kid: 0.25 m, about the same ratio to S = 0.40 m (a kid-size robot is
#: at most 0.60 m tall with feet of at most 0.12 m; 0.25 m is a typical shoulder width).
PRESETS: Mapping[str, FieldPreset] = MappingProxyType(
    {
        "kid": FieldPreset(
            name="kid",
            length=3.00,
            width=2.50,
            end_zone=0.30,
            start_free_radius=0.15,
            corridor=0.40,
            safety_width=0.25,
        ),
        "adult": FieldPreset(
            name="adult",
            length=4.00,
            width=3.50,
            end_zone=0.50,
            start_free_radius=0.25,
            corridor=0.60,
            safety_width=DEFAULT_SAFETY_WIDTH_M,
        ),
    }
)


def check_presets(presets: Sequence[str]) -> tuple[str, ...]:
    """The preset names as a tuple; ValueError for a bare string, an empty sequence or an
    unknown name (the message lists the known ones)."""
    if isinstance(presets, str) or not presets:
        raise ValueError("presets must be a non-empty sequence of preset names")
    for preset in presets:
        if preset not in PRESETS:
            raise ValueError(f"unknown preset {preset!r}; known: {', '.join(sorted(PRESETS))}")
    return tuple(presets)


def _resolve_preset(preset: object) -> FieldPreset:
    """Return the preset named or given, or raise TypeError / ValueError."""
    if isinstance(preset, FieldPreset):
        return preset
    if not isinstance(preset, str):
        raise TypeError(f"preset must be a str or FieldPreset, got {type(preset).__name__}")
    if preset not in PRESETS:
        raise ValueError(f"unknown preset {preset!r}; known: {', '.join(sorted(PRESETS))}")
    return PRESETS[preset]


# --------------------------------------------------------------------------------------------
# obstacle shapes (vertices relative to a reference point, before translation)


def _rotated(ux: float, uy: float, angle: float) -> tuple[float, float]:
    c, s = math.cos(angle), math.sin(angle)
    return (c * ux - s * uy, s * ux + c * uy)


def _rectangle(length: float, thickness: float, angle: float) -> npt.NDArray[np.float64]:
    """A ``length`` x ``thickness`` rectangle centred on the origin, long side at ``angle``."""
    ux, uy = math.cos(angle), math.sin(angle)
    nx, ny = -uy, ux
    hl, ht = length / 2.0, thickness / 2.0
    return np.array(
        [
            [hl * ux + ht * nx, hl * uy + ht * ny],
            [-hl * ux + ht * nx, -hl * uy + ht * ny],
            [-hl * ux - ht * nx, -hl * uy - ht * ny],
            [hl * ux - ht * nx, hl * uy - ht * ny],
        ],
        dtype=np.float64,
    )


def _v_wall(
    arm1: float, arm2: float, half_opening: float, heading: float, thickness: float
) -> npt.NDArray[np.float64]:
    """A V-shaped wall with its centre-line apex at the origin (six vertices, mitred apex).

    ``heading`` points from the apex into the opening; the arms leave the apex at
    ``heading +- half_opening`` and are ``arm1`` and ``arm2`` long along their centre lines,
    so the polygon's area is ``thickness * (arm1 + arm2)``.
    """
    h = thickness / 2.0
    bx, by = math.cos(heading), math.sin(heading)
    k = h / math.sin(half_opening)
    u1 = _rotated(bx, by, half_opening)
    u2 = _rotated(bx, by, -half_opening)
    n1 = _rotated(u1[0], u1[1], math.pi / 2)  # away from the bisector
    n2 = _rotated(u2[0], u2[1], -math.pi / 2)
    e1 = (arm1 * u1[0], arm1 * u1[1])
    e2 = (arm2 * u2[0], arm2 * u2[1])
    return np.array(
        [
            [e1[0] + h * n1[0], e1[1] + h * n1[1]],
            [-k * bx, -k * by],
            [e2[0] + h * n2[0], e2[1] + h * n2[1]],
            [e2[0] - h * n2[0], e2[1] - h * n2[1]],
            [k * bx, k * by],
            [e1[0] - h * n1[0], e1[1] - h * n1[1]],
        ],
        dtype=np.float64,
    )


def _convex_hole(
    rng: np.random.Generator, semi_axes: tuple[float, float]
) -> npt.NDArray[np.float64]:
    """A convex polygon of 5-8 vertices on a random ellipse centred on the origin.

    The vertex angles are evenly spaced with a random jitter of up to a third of the spacing,
    so they stay in order; points on an ellipse taken in angular order form a convex polygon.
    """
    a = float(rng.uniform(*semi_axes))
    b = float(rng.uniform(*semi_axes))
    tilt = float(rng.uniform(0.0, math.pi))
    count = int(rng.integers(5, 9))
    spacing = 2.0 * math.pi / count
    offset = float(rng.uniform(0.0, spacing))
    jitter = rng.uniform(-spacing / 3.0, spacing / 3.0, size=count)
    points = []
    for i in range(count):
        theta = offset + i * spacing + float(jitter[i])
        points.append(_rotated(a * math.cos(theta), b * math.sin(theta), tilt))
    return np.array(points, dtype=np.float64)


def _wall_shape(rng: np.random.Generator, preset: FieldPreset) -> npt.NDArray[np.float64]:
    """A straight or V-shaped wall at a random orientation (draws from ``rng``)."""
    if rng.random() < preset.v_wall_probability:
        arm1 = float(rng.uniform(*preset.v_arm_length))
        arm2 = float(rng.uniform(*preset.v_arm_length))
        half_opening = float(rng.uniform(math.pi / 6, math.pi / 3))  # opening 60-120 degrees
        heading = float(rng.uniform(0.0, 2.0 * math.pi))
        return _v_wall(arm1, arm2, half_opening, heading, preset.wall_thickness)
    length = float(rng.uniform(*preset.wall_length))
    angle = float(rng.uniform(-_MAX_TILT, _MAX_TILT))
    return _rectangle(length, preset.wall_thickness, angle)


def _gate_shape(rng: np.random.Generator, preset: FieldPreset) -> npt.NDArray[np.float64]:
    length = float(rng.uniform(*preset.gate_length))
    angle = float(rng.uniform(-_MAX_TILT, _MAX_TILT))
    return _rectangle(length, preset.gate_thickness, angle)


def _rounded(vertices: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
    # Python's round() on each float: exact decimal rounding of the binary value, the same
    # on every platform (numpy.round scales by 10**k first, which can differ in the last bit).
    return np.array(
        [
            [round(float(x), COORDINATE_DECIMALS), round(float(y), COORDINATE_DECIMALS)]
            for x, y in vertices
        ],
        dtype=np.float64,
    )


# --------------------------------------------------------------------------------------------
# sampling


@dataclass
class _Layout:
    """Obstacles placed so far in one attempt, with their shapely polygons."""

    preset: FieldPreset
    obstacles: list[FieldObstacle]
    polygons: list[Any]

    def fits(self, polygon: Any) -> bool:
        """Clear of the start disc and at least ``min_gap`` from every placed obstacle."""
        start = Point(self.preset.start)
        if not polygon.is_valid or polygon.distance(start) <= self.preset.start_free_radius:
            return False
        return all(polygon.distance(other) >= self.preset.min_gap for other in self.polygons)

    def add(self, kind: str, vertices: npt.NDArray[np.float64], polygon: Any) -> None:
        self.obstacles.append(FieldObstacle(kind, vertices))
        self.polygons.append(polygon)


def _interval(lo: float, hi: float, shape_lo: float, shape_hi: float) -> tuple[float, float]:
    """Offsets that move a shape spanning ``[shape_lo, shape_hi]`` inside ``[lo, hi]``."""
    return (lo - shape_lo, hi - shape_hi)


def _place(
    rng: np.random.Generator,
    layout: _Layout,
    kind: str,
    make_shape: Callable[[np.random.Generator], npt.NDArray[np.float64]],
    *,
    on_direct_line: bool,
    y_range: tuple[float, float],
) -> bool:
    """Place one obstacle at random; ``False`` if no placement worked within the local tries.

    ``make_shape(rng)`` draws the shape; the translation keeps it inside the field and the
    ``y_range`` band, and for ``on_direct_line`` straddling the start point's vertical.
    """
    preset = layout.preset
    start_x = preset.start[0]
    for _ in range(_LOCAL_TRIES):
        shape = make_shape(rng)
        (min_x, min_y), (max_x, max_y) = shape.min(axis=0), shape.max(axis=0)
        tx_lo, tx_hi = _interval(0.0, preset.width, float(min_x), float(max_x))
        if on_direct_line:
            tx_lo, tx_hi = max(tx_lo, start_x - float(max_x)), min(tx_hi, start_x - float(min_x))
        ty_lo, ty_hi = _interval(y_range[0], y_range[1], float(min_y), float(max_y))
        if tx_lo > tx_hi or ty_lo > ty_hi:
            continue
        tx = float(rng.uniform(tx_lo, tx_hi))
        ty = float(rng.uniform(ty_lo, ty_hi))
        vertices = _rounded(shape + np.array([tx, ty]))
        (min_x, min_y), (max_x, max_y) = vertices.min(axis=0), vertices.max(axis=0)
        if min_x < 0.0 or max_x > preset.width or min_y < y_range[0] or max_y > y_range[1]:
            continue  # rounding pushed a vertex out
        polygon = Polygon(vertices)
        if on_direct_line and not polygon.intersects(
            LineString([preset.start, (start_x, preset.end_zone)])
        ):
            continue
        if layout.fits(polygon):
            layout.add(kind, vertices, polygon)
            return True
    return False


def _barrier(rng: np.random.Generator, layout: _Layout, y_range: tuple[float, float]) -> int:
    """Lay a row of walls and the gate across the whole field; return its wall count, or 0.

    Neighbouring pieces are less than ``safety_width - RASTER_MARGIN`` apart and the outer
    pieces less than half that from the side lines, so neither a disc of diameter S nor the
    robot itself gets through without the gate (the pieces' vertical scatter is smaller than
    their thickness, so the gaps are horizontal). Taking the gate away opens a gap of at
    least ``gate_length + min_gap`` (0.60 m with the default ranges, more when the gate is
    not at a side line), which a disc of diameter S passes when it is wide enough and the
    obstacles around leave room; the caller checks that exactly.
    """
    preset = layout.preset
    blocking = preset.safety_width - RASTER_MARGIN
    gap_range = (preset.min_gap, blocking - 0.01)
    side_range = (0.0, blocking / 2.0 - 0.01)
    if gap_range[0] > gap_range[1] or side_range[1] <= 0.0:
        return 0
    y_mid = float(rng.uniform(*y_range))
    for _ in range(_LOCAL_TRIES):
        walls = int(rng.integers(1, 7))
        gate_length = float(rng.uniform(*preset.gate_length))
        lengths = [float(v) for v in rng.uniform(*preset.wall_length, size=walls)]
        gate_at = int(rng.integers(0, walls + 1))
        sides = [float(v) for v in rng.uniform(*side_range, size=2)]
        gaps = [float(v) for v in rng.uniform(*gap_range, size=walls)]
        jitter = [float(v) for v in rng.uniform(-_BARRIER_JITTER, _BARRIER_JITTER, walls + 1)]
        # scale the gaps (sides included) so that pieces and gaps fill the width exactly
        room = preset.width - gate_length - sum(lengths)
        total = sum(sides) + sum(gaps)
        if room <= 0.0 or total <= 0.0:
            continue
        factor = room / total
        sides = [s * factor for s in sides]
        gaps = [g * factor for g in gaps]
        if max(sides) > side_range[1] or not gap_range[0] <= min(gaps) <= max(gaps) <= gap_range[1]:
            continue
        pieces: list[tuple[str, float, float]] = [
            ("wall", n, preset.wall_thickness) for n in lengths
        ]
        pieces.insert(gate_at, ("gate", gate_length, preset.gate_thickness))
        cursor = sides[0]
        placed: list[tuple[str, npt.NDArray[np.float64], Any]] = []
        for i, (kind, length, thickness) in enumerate(pieces):
            centre = (cursor + length / 2.0, y_mid + jitter[i])
            vertices = _rounded(_rectangle(length, thickness, 0.0) + np.array(centre))
            vertices[:, 0] = np.clip(vertices[:, 0], 0.0, preset.width)
            placed.append((kind, vertices, Polygon(vertices)))
            cursor += length + (gaps[i] if i < len(gaps) else 0.0)
        if any(not layout.fits(polygon) for _, _, polygon in placed):
            continue
        for kind, vertices, polygon in placed:
            layout.add(kind, vertices, polygon)
        return walls
    return 0


def _attempt(
    rng: np.random.Generator, preset: FieldPreset, gate_only: bool
) -> list[FieldObstacle] | None:
    """One draw of a whole field's obstacles, or ``None`` if a placement failed."""
    start_y = preset.start[1]
    y_all = (preset.end_zone + _FINISH_MARGIN, start_y)
    layout = _Layout(preset, [], [])
    wall_count = int(rng.integers(preset.wall_count[0], preset.wall_count[1] + 1))
    if gate_only:
        band = (preset.end_zone + 0.3 * preset.length, start_y - 0.3 * preset.length)
        barrier_walls = _barrier(rng, layout, band)
        if barrier_walls == 0:
            return None
        free_kinds = ["wall"] * max(0, wall_count - barrier_walls) + ["hole"]
    else:
        free_kinds = ["wall"] * wall_count + ["gate", "hole"]
    blocker = int(rng.integers(0, len(free_kinds)))
    order = [blocker] + [i for i in range(len(free_kinds)) if i != blocker]
    shapes: dict[str, Callable[[np.random.Generator], npt.NDArray[np.float64]]] = {
        "wall": lambda r: _wall_shape(r, preset),
        "gate": lambda r: _gate_shape(r, preset),
        "hole": lambda r: _convex_hole(r, preset.hole_semi_axes),
    }
    placed: dict[int, FieldObstacle] = {}
    for index in order:
        kind = free_kinds[index]
        before = len(layout.obstacles)
        if not _place(
            rng, layout, kind, shapes[kind], on_direct_line=index == blocker, y_range=y_all
        ):
            return None
        placed[index] = layout.obstacles[before]
    barrier = layout.obstacles[: len(layout.obstacles) - len(free_kinds)]
    ordered = barrier + [placed[i] for i in range(len(free_kinds))]
    # drawing order: walls, then the gate, then the hole
    rank = {"wall": 0, "gate": 1, "hole": 2}
    return sorted(ordered, key=lambda o: rank[o.kind])


def _generate(seed: int, preset: FieldPreset, gate_only: bool, max_tries: int) -> tuple[Field, int]:
    """The field of ``seed`` and the number of attempts it took (1 = no retry)."""
    rng = np.random.default_rng(seed)
    name = f"fira-{preset.name}-random-{seed}" + ("-gate-only" if gate_only else "")
    for attempt in range(1, max_tries + 1):
        obstacles = _attempt(rng, preset, gate_only)
        if obstacles is None:
            continue
        field = Field(
            name=name,
            width=preset.width,
            height=round(preset.height, COORDINATE_DECIMALS),
            start=preset.start,
            finish=preset.finish,
            safety_width=preset.safety_width,
            obstacles=tuple(obstacles),
        )
        if not direct_line_blocked(field):
            continue
        s = preset.corridor
        if gate_only:
            if corridor_exists(field, s):
                continue
            if corridor_exists(field, preset.safety_width - RASTER_MARGIN, side_clearance=0.0):
                continue
            if not corridor_exists(field, s, ignore_kinds=("gate",)):
                continue
        elif not corridor_exists(field, s):
            continue
        return field, attempt
    mode = "gate-only " if gate_only else ""
    raise RuntimeError(
        f"no valid {mode}{preset.name} field found for seed {seed} in {max_tries} attempts; "
        "raise max_tries or loosen the preset"
    )


def random_field(
    seed: int,
    preset: str | FieldPreset = "adult",
    *,
    gate_only: bool = False,
    max_tries: int = 200,
) -> Field:
    """Draw a random FIRA HuroCup obstacle-run field, the same for the same arguments.

    Obstacles are drawn one at a time inside the field between the finish line and the start
    point (0.05 m clear of the finish line), each at least ``min_gap`` from the others and
    clear of the start disc; one of them, chosen at random, is placed across the direct line
    from the start point to the finish line. A whole draw that fails a check is thrown away
    and the next one starts from the same generator (rejection sampling).

    Normal fields: walls (``wall_count``, each V-shaped with ``v_wall_probability``), the
    gate and the hole are all placed freely, and :func:`corridor_exists` with S (gate as an
    obstacle) must hold.

    Gate-only fields: a row of straight walls with the gate among them spans the field from
    side line to side line at a random height in the middle 40 % of the run, with gaps too
    narrow for S and even for the robot (``safety_width - RASTER_MARGIN``, with the disc
    allowed to run along the side lines); the remaining walls and the hole are placed
    freely. Accepted when no S corridor exists with the gate, one exists without it, and no
    corridor of the robot's width (less the raster margin) exists with it, so a walking
    planner must report the field infeasible.

    Parameters
    ----------
    seed : int
        Non-negative seed of ``numpy.random.default_rng``.
    preset : str or FieldPreset, default "adult"
        A key of :data:`PRESETS` (``"adult"``, ``"kid"``) or a custom preset.
    gate_only : bool, default False
        Make the way under the gate the only S-wide way.
    max_tries : int, default 200
        Whole-field draws allowed before giving up.

    Returns
    -------
    Field
        Named ``fira-<preset>-random-<seed>`` (``-gate-only`` appended when asked), with
        the preset's width, height, start, finish and safety width; obstacles in the order
        walls, gate, hole; vertices rounded to 0.1 mm.

    Raises
    ------
    TypeError
        If ``seed`` or ``max_tries`` is not an int (bools refused), ``gate_only`` is not a
        bool, or ``preset`` is neither a str nor a FieldPreset.
    ValueError
        If ``seed`` is negative, ``max_tries`` is not positive, or the preset is unknown.
    RuntimeError
        If no draw passed the checks within ``max_tries``.
    """
    checked_seed = _checks.required_seed(seed)
    resolved = _resolve_preset(preset)
    if not isinstance(gate_only, (bool, np.bool_)):
        raise TypeError(f"gate_only must be a bool, got {type(gate_only).__name__}")
    tries = _checks.count(max_tries, "max_tries", 1)
    field, _ = _generate(checked_seed, resolved, bool(gate_only), tries)
    return field


def _attempt_counts(
    seeds: Sequence[int], preset: str | FieldPreset = "adult", *, gate_only: bool = False
) -> list[int]:
    """Attempts that each seed needed (for measuring the rejection rate; not public API)."""
    resolved = _resolve_preset(preset)
    return [_generate(_checks.required_seed(s), resolved, gate_only, 10_000)[1] for s in seeds]
