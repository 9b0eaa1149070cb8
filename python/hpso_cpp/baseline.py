"""PSO-Native written in plain numpy: the "written in Python" baseline for speed ratios.

The same algorithm and fitness as the core's ``pso-native`` (eqs. 7-8 and 15-17 as
PAPER_NOTES.md reads them, the same encoding of a path: the start and end vertices slide
along their segments, the turning points move freely), vectorised with numpy where a careful
Python programmer would, with no compiled code of ours. Its random numbers come from numpy,
so its plans differ from the core's for the same seed; its fitness agrees with the core's
exactly (a test checks it).
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]


@dataclass(frozen=True)
class NumpyScore:
    """Fitness, T (eq. 15) and D of one path, as the core's FitnessResult."""

    fitness: float
    touch: float
    length: float

    @property
    def collision_free(self) -> bool:
        return self.touch == 0.0


def numpy_fitness(
    bitmap: npt.NDArray[np.uint8],
    path: FloatArray,
    safety_width: float,
    *,
    k_touch: float = 100.0,
    k_clear: float = 100.0,
    k_bias: float = 400.0,
    vertex_weight: float = 1000.0,
) -> NumpyScore:
    """Scores one path ``(N, 2)`` in pixels on ``bitmap`` (nonzero: obstacle).

    Every pixel centre of the path's bounding box grown by ``safety_width / 2`` is tested
    against every segment, so the cost grows with the box's area times N.
    """
    height, width = bitmap.shape
    radius = safety_width / 2.0
    x0 = max(0, int(np.ceil(path[:, 0].min() - radius)))
    x1 = min(width - 1, int(np.floor(path[:, 0].max() + radius)))
    y0 = max(0, int(np.ceil(path[:, 1].min() - radius)))
    y1 = min(height - 1, int(np.floor(path[:, 1].max() + radius)))
    ys, xs = np.mgrid[y0 : y1 + 1, x0 : x1 + 1]
    centres = np.stack([xs.ravel(), ys.ravel()], axis=1).astype(np.float64)
    in_region = np.zeros(len(centres), dtype=bool)
    for p0, p1 in zip(path[:-1], path[1:]):
        d = p1 - p0
        len2 = float(d @ d)
        e = centres - p0
        t = np.clip(e @ d / len2, 0.0, 1.0) if len2 > 0 else np.zeros(len(centres))
        in_region |= np.sum((e - t[:, None] * d) ** 2, axis=1) <= radius * radius
    window = bitmap[y0 : y1 + 1, x0 : x1 + 1].ravel() != 0
    touch = float(np.count_nonzero(in_region & window))
    # Vertex pixels (rounded half away from zero, as the core does) weigh vertex_weight.
    seen: set[tuple[int, int]] = set()
    for x, y in path:
        pixel = (int(np.floor(x + 0.5)), int(np.floor(y + 0.5)))
        if pixel in seen or not bitmap[pixel[1], pixel[0]]:
            continue
        seen.add(pixel)
        index = (pixel[1] - y0) * (x1 - x0 + 1) + (pixel[0] - x0)
        touch += vertex_weight - (1.0 if in_region[index] else 0.0)
    length = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
    sigma = 800.0 * (len(path) - 1) / 3.0
    if touch > 0:
        fitness = k_touch * float(np.exp(-(touch**2) / (2 * sigma**2)))
    else:
        fitness = k_bias + k_clear * float(np.exp(-(length**2) / (2 * sigma**2)))
    return NumpyScore(fitness, touch, length)


@dataclass(frozen=True)
class NumpyPlan:
    """The outcome of :func:`numpy_pso_native`."""

    path: FloatArray
    score: NumpyScore
    evaluations: int
    wall_ms: float


def numpy_pso_native(
    bitmap: npt.NDArray[np.uint8],
    start: tuple[tuple[float, float], tuple[float, float]],
    finish: tuple[tuple[float, float], tuple[float, float]],
    safety_width: float,
    *,
    particles: int = 10,
    vertices: int = 8,
    iterations: int = 300,
    inertia: float = 0.4,
    cognitive: float = 2.0,
    social: float = 2.0,
    velocity_limit: float = 40.0,
    seed: int = 0,
) -> NumpyPlan:
    """One attempt of PSO-Native (eqs. 7-8) at the paper's budget by default.

    ``start`` and ``finish`` are segments ``((x0, y0), (x1, y1))`` in pixels (a point is a
    segment with equal ends). Positions are the core's encoding: arc length along the start
    segment, the turning points' (x, y), arc length along the finish segment.
    """
    if particles < 1 or vertices < 2 or iterations < 0:
        raise ValueError("particles >= 1, vertices >= 2 and iterations >= 0 are required")
    started = time.perf_counter()
    rng = np.random.default_rng(seed)
    height, width = bitmap.shape
    s0, s1 = np.asarray(start, np.float64)
    f0, f1 = np.asarray(finish, np.float64)
    start_len, finish_len = float(np.linalg.norm(s1 - s0)), float(np.linalg.norm(f1 - f0))
    start_dir = (s1 - s0) / start_len if start_len > 0 else np.zeros(2)
    finish_dir = (f1 - f0) / finish_len if finish_len > 0 else np.zeros(2)
    dims = 2 * (vertices - 2) + 2
    lower = np.zeros(dims)
    upper = np.empty(dims)
    upper[1:-1:2], upper[2:-1:2] = width - 1.0, height - 1.0
    upper[0], upper[-1] = start_len, finish_len

    def decode(x: FloatArray) -> FloatArray:
        path = np.empty((vertices, 2))
        path[0] = s0 + x[0] * start_dir
        path[1:-1] = x[1:-1].reshape(-1, 2)
        path[-1] = f0 + x[-1] * finish_dir
        path[:, 0] = np.clip(path[:, 0], 0.0, width - 1.0)
        path[:, 1] = np.clip(path[:, 1], 0.0, height - 1.0)
        return path

    def score(x: FloatArray) -> NumpyScore:
        return numpy_fitness(bitmap, decode(x), safety_width)

    x = lower + rng.random((particles, dims)) * (upper - lower)
    v = np.zeros_like(x)
    scores = [score(xi) for xi in x]
    local_best, local_fit = x.copy(), np.array([s.fitness for s in scores])
    best_index = int(np.argmax(local_fit))
    global_best, best_score = x[best_index].copy(), scores[best_index]
    evaluations = particles
    for _ in range(iterations):
        phi1, phi2 = rng.random((particles, dims)), rng.random((particles, dims))
        v = inertia * v + cognitive * phi1 * (local_best - x) + social * phi2 * (global_best - x)
        v = np.clip(v, -velocity_limit, velocity_limit)
        x = x + v
        stopped = (x < lower) | (x > upper)  # a coordinate stopped by a wall loses its speed
        x = np.clip(x, lower, upper)
        v[stopped] = 0.0
        for i in range(particles):
            s = score(x[i])
            evaluations += 1
            if s.fitness > local_fit[i]:
                local_fit[i], local_best[i] = s.fitness, x[i]
                if s.fitness > best_score.fitness:
                    global_best, best_score = x[i].copy(), s
    wall_ms = (time.perf_counter() - started) * 1000.0
    return NumpyPlan(decode(global_best), best_score, evaluations, wall_ms)
