"""From a head-camera frame to obstacle points on the floor: segmentation and inverse perspective
mapping (IPM).

Pipeline of :func:`perceive`:

1. *Realism knobs* (seeded by the caller's generator): the image is scaled by
   ``lighting_gain`` and shifted by ``lighting_offset`` (a global lighting change), then
   Gaussian noise of ``noise_sigma`` (grey levels) is added per channel; the result is clipped
   to ``0 .. 255``.
2. *Segmentation* in the compiled core (:func:`hpso_cpp._core.segment_colours`, the FIRA HSV
   classes: 1 wall, 2 gate, 3 hole). Pixels of the robot's own body (:attr:`Frame.body_mask`,
   grown by one pixel) are neither obstacle nor floor: they block what lies behind them.
3. *Runs.* Every image column is cut into runs of equal class. For each obstacle run the
   lower end (row ``v_b``, the last pixel of the run) and the upper end (row ``v_t``) are
   known, with what lies below and above: floor, another obstacle, the body or the image
   border.
4. *IPM.* A continuous pixel ``(u, v)`` back-projects through the believed camera to a ray,
   which is cut with a horizontal plane.

   - Walls and gates (solid, :data:`OBSTACLE_HEIGHTS` tall): the only point known to lie on
     the floor is the bottom boundary of a run whose pixel below is floor: the floor contact,
     at the edge between the run's last row and the floor row below it (half a row below the
     last row's sample position, :attr:`Frame.sample_offset`), cut with ``z = 0``. A run
     ending on the image border, on the body or on another obstacle (occluded) gives no
     contact. Only the lowest pixel of each run can be a contact, so the far top edge of a
     wall (floor *above* the run) never is.
   - *Slanted-side filter (height check).* The vertical edges of a prism seen from a pitched
     camera lean outwards in the image, so columns that only clip such an edge also show an
     obstacle pixel above floor, although that point is up in the air; its ray meets the floor
     beyond the obstacle. The vertical line above such a false contact projects onto the same
     leaning image line, beyond the obstacle's top corner. So a contact is kept only when the
     image line from it up to the point ``min_run_fraction x height`` above it (the class's
     known height), cut at the image's top edge, shows the same class at every row it
     crosses (the probe pixel alone may land on another obstacle further off, as the walls
     of a ROS map's unknown cells behind everything do). Everything else is counted in
     :attr:`Observation.rejected`. Measured on a 1.5 m wall at 1 / 2 / 4 m: with the check
     every contact is within 2.8 / 2.6 / 2.1 % of the range of the wall's face (about one
     pixel's footprint); without it the wall ends give contacts up to 0.34 / 0.57 / 0.15 m off.
   - *Extent.* The upper end of a kept run (floor or another obstacle above it) is the far
     top edge of the prism: its ray is cut with the plane ``z = height``. The floor segment
     from the contact to that point lies inside the (convex piece of the) obstacle and is
     returned in :attr:`Observation.segments`; longer than ``max_extent_m`` (two obstacles of
     one colour merged in the image) or leaving the image, the segment is shortened to
     ``nominal_extent_m`` along the ray.
   - Holes are flat (1 cm): every hole pixel lies on the floor, so the whole run projects,
     from ``v_b + 1`` to ``v_t``, cut with the plane of the hole's height; both ends are
     contacts and the run is a segment.
5. *Range.* Contacts farther than ``max_range_m`` (horizontal distance from the optical centre,
   where one pixel spans several centimetres) or nearer than ``min_range_m`` are dropped;
   segments are clipped to the range.
6. *Visible ground.* The image border is cast onto the floor and clipped to the ring
   ``min_range_m .. max_range_m`` around the camera: :attr:`Observation.visible`. The ground
   between the feet and the bottom image row (the blind zone) is therefore never in it.

All points are field coordinates in metres (x right, y down, origin top-left).
"""

from __future__ import annotations

import functools
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
import numpy.typing as npt

from hpso_cpp import _core
from hpso_cpp._checks import real
from hpso_cpp._config_dict import ConfigDict
from hpso_cpp.fields import CLASS_IDS
from hpso_cpp.walking.camera import CameraPose, Frame
from hpso_cpp.walking.gait import Pose2D
from hpso_cpp.walking.world import OBSTACLE_HEIGHTS

__all__ = ["FLAT_KINDS", "Observation", "PerceptionConfig", "perceive"]

#: Obstacle kinds that lie flat on the floor: every pixel of them is projected.
FLAT_KINDS = ("hole",)

_KIND_OF_CLASS = {class_id: kind for kind, class_id in CLASS_IDS.items()}


def _default_segmentation() -> _core.SegmentationConfig:
    return _core.SegmentationConfig()


@dataclass(frozen=True)
class PerceptionConfig(ConfigDict):
    """Parameters of :func:`perceive`.

    Attributes
    ----------
    noise_sigma : float
        Standard deviation of the Gaussian image noise, grey levels (``>= 0``).
    lighting_gain, lighting_offset : float
        Global lighting change: ``pixel * gain + offset`` (gain ``> 0``, offset grey levels).
    max_range_m, min_range_m : float
        Ring of horizontal distance from the camera in which points are kept, metres.
    min_run_fraction : float
        Slanted-side filter: a wall or gate contact is kept when the pixel of the point this
        fraction of the obstacle's height above it is of the same class (``0`` keeps every
        contact).
    obstacle_heights : Mapping
        Known height per kind, metres (default :data:`OBSTACLE_HEIGHTS`).
    max_extent_m, nominal_extent_m : float
        Longest floor segment from a contact to its far top edge, and the length used
        instead when the far edge is unknown or too far (metres).
    mask_body : bool
        Treat body pixels as blocked (True) or as whatever the segmentation says (False;
        only for tests that show why the mask is there).
    segmentation : SegmentationConfig
        HSV classes and clean-up radii of the core segmentation.
    """

    noise_sigma: float = 0.0
    lighting_gain: float = 1.0
    lighting_offset: float = 0.0
    max_range_m: float = 4.0
    min_range_m: float = 0.0
    min_run_fraction: float = 0.9
    obstacle_heights: Mapping[str, float] = field(default_factory=lambda: OBSTACLE_HEIGHTS)
    max_extent_m: float = 0.25
    nominal_extent_m: float = 0.05
    mask_body: bool = True
    segmentation: _core.SegmentationConfig = field(default_factory=_default_segmentation)

    def __post_init__(self) -> None:
        if real(self.noise_sigma, "noise_sigma") < 0.0:
            raise ValueError(f"noise_sigma must be >= 0, got {self.noise_sigma}")
        if real(self.lighting_gain, "lighting_gain") <= 0.0:
            raise ValueError(f"lighting_gain must be positive, got {self.lighting_gain}")
        real(self.lighting_offset, "lighting_offset")
        low, high = (
            real(self.min_range_m, "min_range_m"),
            real(self.max_range_m, "max_range_m"),
        )
        if not 0.0 <= low < high:
            raise ValueError(f"need 0 <= min_range_m < max_range_m, got {low}, {high}")
        if not 0.0 <= real(self.min_run_fraction, "min_run_fraction") <= 1.0:
            raise ValueError(f"min_run_fraction must be in [0, 1], got {self.min_run_fraction}")
        if (
            not 0.0
            < real(self.nominal_extent_m, "nominal_extent_m")
            <= real(self.max_extent_m, "max_extent_m")
        ):
            raise ValueError("need 0 < nominal_extent_m <= max_extent_m")
        if not isinstance(self.segmentation, _core.SegmentationConfig):
            raise TypeError("segmentation must be a hpso_cpp.SegmentationConfig")
        self.segmentation.validate()
        heights = dict(OBSTACLE_HEIGHTS)
        for kind, value in dict(self.obstacle_heights).items():
            if kind not in heights:
                raise ValueError(f"unknown obstacle kind {kind!r}")
            if real(value, f"obstacle_heights[{kind!r}]") <= 0.0:
                raise ValueError(f"obstacle height of {kind!r} must be positive")
            heights[kind] = float(value)
        object.__setattr__(self, "obstacle_heights", MappingProxyType(heights))
        if not isinstance(self.mask_body, bool):
            raise TypeError("mask_body must be a bool")


@dataclass(frozen=True)
class Observation:
    """What one frame says about the floor (field frame, metres).

    Attributes
    ----------
    contacts : numpy.ndarray
        ``float64 (K, 2)``: floor-contact points of walls and gates, and both ends of every
        hole run (see the module notes).
    classes : numpy.ndarray
        ``uint8 (K,)``: class id of each contact (:data:`hpso_cpp.fields.CLASS_IDS`).
    segments : numpy.ndarray
        ``float64 (M, 2, 2)``: floor segments inside obstacles (contact to far top edge for
        walls and gates, the whole run for holes).
    segment_classes : numpy.ndarray
        ``uint8 (M,)``.
    visible : numpy.ndarray
        ``float64 (P, 2)``: the ground polygon in view (the image's footprint on the floor
        clipped to the range ring); empty ``(0, 2)`` if none.
    camera : CameraPose
        The believed camera used for the projection.
    rejected : int
        Wall and gate contacts dropped by the slanted-side filter.
    segment_ms, ipm_ms : float
        Wall time of the image preparation and segmentation, and of the projection, ms.
    class_map : numpy.ndarray or None
        ``int16 (H, W)`` class per pixel (0 floor, class ids, -1 the robot's body).
    """

    contacts: npt.NDArray[np.float64]
    classes: npt.NDArray[np.uint8]
    segments: npt.NDArray[np.float64]
    segment_classes: npt.NDArray[np.uint8]
    visible: npt.NDArray[np.float64]
    camera: CameraPose
    rejected: int
    segment_ms: float
    ipm_ms: float
    class_map: npt.NDArray[np.int16] | None = field(default=None, repr=False)

    @property
    def total_ms(self) -> float:
        """Segmentation plus projection time, ms."""
        return self.segment_ms + self.ipm_ms


def prepare_image(
    rgb: npt.NDArray[np.uint8], config: PerceptionConfig, rng: np.random.Generator
) -> npt.NDArray[np.uint8]:
    """Apply the lighting change and noise of ``config`` to an RGB image; returns a new BGR
    image (the input is not modified)."""
    bgr = rgb[:, :, ::-1]
    if config.noise_sigma == 0.0 and config.lighting_gain == 1.0 and config.lighting_offset == 0.0:
        return np.ascontiguousarray(bgr)
    image = bgr.astype(np.float32) * np.float32(config.lighting_gain)
    image += np.float32(config.lighting_offset)
    if config.noise_sigma > 0.0:
        image += np.float32(config.noise_sigma) * rng.standard_normal(image.shape, dtype=np.float32)
    return np.ascontiguousarray(np.clip(np.rint(image), 0, 255).astype(np.uint8))


def _runs(
    classes: npt.NDArray[np.int16],
) -> tuple[npt.NDArray[np.intp], npt.NDArray[np.intp], npt.NDArray[np.intp]]:
    """Bottom row, top row and column of every obstacle run (class > 0) of the class map."""
    height = classes.shape[0]
    rows = np.arange(height)[:, None]
    new_run = np.ones_like(classes, dtype=bool)
    new_run[1:] = classes[1:] != classes[:-1]
    top_of = np.maximum.accumulate(np.where(new_run, rows, 0), axis=0)
    run_end = np.ones_like(classes, dtype=bool)
    run_end[:-1] = classes[:-1] != classes[1:]
    bottom, column = np.nonzero(run_end & (classes > 0))
    return bottom, top_of[bottom, column], column


@functools.lru_cache(maxsize=8)
def _visible_polygon(camera: CameraPose, low: float, high: float) -> npt.NDArray[np.float64]:
    """The ground in view (cached: a camera that does not move relative to its frame, as the
    robot-frame navigator's, gives the same polygon every frame; the result is read-only)."""
    import shapely

    width, height = camera.config.width, camera.config.height
    n = 24
    t = np.linspace(0.0, 1.0, n, endpoint=False)
    u = np.concatenate([t * width, np.full(n, width), (1 - t) * width, np.zeros(n)])
    v = np.concatenate([np.full(n, height), (1 - t) * height, np.zeros(n), t * height])
    points, hit = camera.intersect(u, v, 0.0)
    rays = camera.rays(u, v)
    horizontal = np.stack([rays[:, 0], -rays[:, 1]], axis=-1)  # field axes
    norm = np.linalg.norm(horizontal, axis=1)
    centre = np.array([camera.position[0], -camera.position[1]])
    far = centre + high * horizontal / np.where(norm > 0, norm, 1.0)[:, None]
    distance = camera.ground_distance(np.where(hit[:, None], points, centre))
    points = np.where((hit & (distance <= high))[:, None], points, far)
    footprint = shapely.make_valid(shapely.Polygon(points))
    ring = shapely.Point(*centre).buffer(high, 64)
    if low > 0.0:
        ring = ring.difference(shapely.Point(*centre).buffer(low, 64))
    visible = footprint.intersection(ring)
    polygons = [g for g in getattr(visible, "geoms", [visible]) if g.geom_type == "Polygon"]
    polygons = [g for g in polygons if not g.is_empty]
    if not polygons:
        empty = np.zeros((0, 2))
        empty.flags.writeable = False
        return empty
    largest = max(polygons, key=lambda g: g.area)
    result = np.asarray(largest.exterior.coords, dtype=np.float64)[:-1]
    result.flags.writeable = False
    return result


def perceive(
    frame: Frame,
    believed_pose: Pose2D,
    config: PerceptionConfig | None = None,
    rng: np.random.Generator | None = None,
) -> Observation:
    """Segment one frame and project its obstacles onto the floor.

    Parameters
    ----------
    frame : Frame
        From :meth:`HeadCamera.render`; not modified.
    believed_pose : Pose2D
        Where the robot believes it stands (field frame); with the believed pitch it gives
        the camera used for the projection.
    config : PerceptionConfig, optional
    rng : numpy.random.Generator, optional
        Source of the image noise; required when ``config.noise_sigma > 0``.

    Returns
    -------
    Observation

    Raises
    ------
    TypeError
        For arguments of the wrong type.
    ValueError
        If noise is asked for without a generator.
    """
    config = _checked(frame, believed_pose, config, rng)
    start = time.perf_counter()
    class_map = _class_map(frame, config, rng)
    segment_ms = 1e3 * (time.perf_counter() - start)

    start = time.perf_counter()
    camera = frame.camera_at(believed_pose)
    height = class_map.shape[0]
    bottom, top, column = _runs(class_map)
    run_class = class_map[bottom, column]
    below = np.where(bottom + 1 < height, class_map[np.minimum(bottom + 1, height - 1), column], -2)
    above = np.where(top > 0, class_map[np.maximum(top - 1, 0), column], -2)
    # Continuous image position each pixel samples (see Frame.sample_offset): the boundary
    # between a run's last row and the row below lies half a pixel below the last sample.
    offset_u, offset_v = frame.sample_offset
    u = column + offset_u
    edge_below = offset_v + 0.5
    edge_above = offset_v - 0.5
    heights = np.zeros(len(run_class))
    flat = np.zeros(len(run_class), dtype=bool)
    for class_id, kind in _KIND_OF_CLASS.items():
        heights[run_class == class_id] = config.obstacle_heights[kind]
        flat[run_class == class_id] = kind in FLAT_KINDS

    # Walls and gates: contacts where floor lies below the run.
    solid = ~flat & (below == 0)
    contact, hit = camera.intersect(u[solid], bottom[solid] + edge_below, 0.0)
    truncated = top[solid] == 0
    probe, ahead = camera.project(contact, config.min_run_fraction * heights[solid])
    base = np.stack([u[solid], bottom[solid] + offset_v], axis=-1)
    consistent = _upright(class_map, base, probe, run_class[solid], frame.sample_offset)
    if config.min_run_fraction == 0.0:
        consistent[:] = True
    keep = hit & ahead & consistent
    rejected = int(np.count_nonzero(hit & ~keep))
    contact = contact[keep]
    solid_top = top[solid][keep]
    far, far_hit = camera.intersect(u[solid][keep], solid_top + edge_above, heights[solid][keep])
    known_far = far_hit & (above[solid][keep] >= 0) & ~truncated[keep]
    offset = far - contact
    length = np.hypot(offset[:, 0], offset[:, 1])
    ray = camera.rays(u[solid][keep], bottom[solid][keep] + edge_below)
    ray_dir = np.stack([ray[:, 0], -ray[:, 1]], axis=-1)
    ray_dir /= np.maximum(np.linalg.norm(ray_dir, axis=1), 1e-12)[:, None]
    beyond = np.einsum("ij,ij->i", offset, ray_dir) > 0.0  # the far edge lies behind the contact
    good = known_far & beyond & (length <= config.max_extent_m)
    far = np.where(good[:, None], far, contact + config.nominal_extent_m * ray_dir)
    solid_classes = run_class[solid][keep]

    # Holes: the whole run lies on the floor.
    hole_low, low_hit = camera.intersect(u[flat], bottom[flat] + edge_below, heights[flat])
    hole_high, high_hit = camera.intersect(u[flat], top[flat] + edge_above, heights[flat])
    both = low_hit & high_hit
    hole_low, hole_high = hole_low[both], hole_high[both]
    hole_classes = run_class[flat][both]

    contacts = np.concatenate([contact, hole_low, hole_high])
    classes = np.concatenate([solid_classes, hole_classes, hole_classes]).astype(np.uint8)
    segments = np.concatenate(
        [np.stack([contact, far], axis=1), np.stack([hole_low, hole_high], axis=1)]
    )
    segment_classes = np.concatenate([solid_classes, hole_classes]).astype(np.uint8)

    low, high = config.min_range_m, config.max_range_m
    contacts, classes, segments, segment_classes = _within_range(
        camera, low, high, contacts, classes, segments, segment_classes
    )
    visible = _visible_polygon(camera, low, high)
    ipm_ms = 1e3 * (time.perf_counter() - start)
    return Observation(
        contacts=np.ascontiguousarray(contacts, dtype=np.float64).reshape(-1, 2),
        classes=classes,
        segments=np.ascontiguousarray(segments, dtype=np.float64).reshape(-1, 2, 2),
        segment_classes=segment_classes,
        visible=visible,
        camera=camera,
        rejected=rejected,
        segment_ms=segment_ms,
        ipm_ms=ipm_ms,
        class_map=class_map,
    )


def _within_range(
    camera: CameraPose,
    low: float,
    high: float,
    contacts: npt.NDArray[np.float64],
    classes: npt.NDArray[np.uint8],
    segments: npt.NDArray[np.float64],
    segment_classes: npt.NDArray[np.uint8],
) -> tuple[
    npt.NDArray[np.float64], npt.NDArray[np.uint8], npt.NDArray[np.float64], npt.NDArray[np.uint8]
]:
    """The contacts whose ground distance from the camera lies in ``[low, high]`` and the
    segments reaching into that ring, clipped to it, each with its classes."""
    distance = camera.ground_distance(contacts)
    in_range = (distance >= low) & (distance <= high)
    contacts, classes = contacts[in_range], classes[in_range]
    near_end = camera.ground_distance(segments[:, 0])
    far_end = camera.ground_distance(segments[:, 1])
    seg_keep = (np.minimum(near_end, far_end) <= high) & (np.maximum(near_end, far_end) >= low)
    segments, segment_classes = segments[seg_keep], segment_classes[seg_keep]
    return contacts, classes, _clip_to_ring(segments, camera, low, high), segment_classes


def _checked(frame: object, believed_pose: object, config: object, rng: object) -> PerceptionConfig:
    """The configuration of :func:`perceive` (default ``PerceptionConfig()``) after checking
    every argument."""
    if not isinstance(frame, Frame):
        raise TypeError(f"frame must be a Frame, got {type(frame).__name__}")
    if not isinstance(believed_pose, Pose2D):
        raise TypeError(f"believed_pose must be a Pose2D, got {type(believed_pose).__name__}")
    config = PerceptionConfig() if config is None else config
    if not isinstance(config, PerceptionConfig):
        raise TypeError(f"config must be a PerceptionConfig, got {type(config).__name__}")
    if rng is not None and not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy Generator, got {type(rng).__name__}")
    if config.noise_sigma > 0.0 and rng is None:
        raise ValueError("noise_sigma > 0 needs a seeded rng (np.random.default_rng(seed))")
    return config


def _class_map(
    frame: Frame, config: PerceptionConfig, rng: np.random.Generator | None
) -> npt.NDArray[np.int16]:
    """The frame's colour classes (int16), the robot's own body (grown by a pixel) as -1 when
    masked, so that runs end at the body."""
    image = prepare_image(frame.rgb, config, rng or np.random.default_rng(0))
    result = _core.segment_colours(image, config.segmentation)
    class_map = np.asarray(result.class_map).astype(np.int16)
    if config.mask_body and frame.body_mask.any():
        grown = frame.body_mask.copy()
        grown[1:] |= frame.body_mask[:-1]
        grown[:-1] |= frame.body_mask[1:]
        grown[:, 1:] |= frame.body_mask[:, :-1]
        grown[:, :-1] |= frame.body_mask[:, 1:]
        class_map[grown] = -1
    return class_map


def _upright(
    class_map: npt.NDArray[np.int16],
    base: npt.NDArray[np.float64],
    probe: npt.NDArray[np.float64],
    run_class: npt.NDArray[np.int16],
    sample_offset: tuple[float, float],
) -> npt.NDArray[np.bool_]:
    """The slanted-side filter's test: the image line from each contact's run pixel ``base``
    up to its ``probe`` (the point ``min_run_fraction x height`` above the contact), cut at
    the image's top edge, shows the run's class at every row it crosses. Testing the probe
    pixel alone would keep a false contact whose probe lands on another obstacle further
    away (a ROS map's walls of unknown cells fill the top of most pictures)."""
    height, width = class_map.shape
    probe = np.where(np.isfinite(probe), probe, base)  # behind the camera: `ahead` drops it
    offset = np.asarray(sample_offset, dtype=np.float64)
    span = probe - base
    # Stop at the image's top edge (half a row above row 0's sample): what lies above it is
    # not seen.
    room = base[:, 1] - (offset[1] - 0.5)
    stop = np.where(span[:, 1] < -1e-12, room / np.maximum(-span[:, 1], 1e-12), 1.0)
    stop = np.minimum(stop, 1.0)
    rows = np.maximum(np.ceil(-span[:, 1] * stop), 1.0)  # one sample per row crossed
    count = int(rows.max()) + 1 if len(rows) else 1
    t = np.minimum(np.arange(count)[None, :] / rows[:, None], 1.0) * stop[:, None]
    points = base[:, None, :] + t[..., None] * span[:, None, :] - offset  # pixel indices
    cols = np.rint(points[..., 0]).astype(np.intp)
    lines = np.clip(np.rint(points[..., 1]).astype(np.intp), 0, height - 1)
    inside = (cols >= 0) & (cols < width)
    shown = class_map[lines, np.clip(cols, 0, width - 1)]
    upright: npt.NDArray[np.bool_] = np.all(inside & (shown == run_class[:, None]), axis=1)
    return upright


def _clip_to_ring(
    segments: npt.NDArray[np.float64], camera: CameraPose, low: float, high: float
) -> npt.NDArray[np.float64]:
    """Shorten segments (M, 2, 2) so that both ends lie in the ring around the camera (an
    end outside is moved along the segment by sampling; segments are short)."""
    if len(segments) == 0:
        return segments.reshape(0, 2, 2)
    steps = np.linspace(0.0, 1.0, 17)
    samples = segments[:, :1] + steps[None, :, None] * (segments[:, 1:] - segments[:, :1])
    distance = camera.ground_distance(samples)
    inside = (distance >= low) & (distance <= high)
    first = np.argmax(inside, axis=1)
    last = samples.shape[1] - 1 - np.argmax(inside[:, ::-1], axis=1)
    index = np.arange(len(segments))
    return np.stack([samples[index, first], samples[index, last]], axis=1)
