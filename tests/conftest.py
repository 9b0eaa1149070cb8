"""Shared fixtures: seeded random maps and paths, the shared data folder, and the allocator
policy of a measuring session.

When the benchmarks measure (``--benchmark-enable``), the whole session keeps freed buffers for
reuse (``hpso_cpp.keep_freed_memory_for_reuse``), as the ``hpso`` command line, ``hpso_bench``
and a robot's planning loop do: every benchmark then times the computation, not the first
touch of pages that glibc would return to the system after each call. The policy is
process-wide, so it is set once, before the first test, whatever order the benchmarks run in.
``HPSO_BENCH_DEFAULT_ALLOCATOR=1`` leaves glibc's defaults (freed buffers go back to the
system), as ``hpso_bench --default-allocator`` does. In the normal suite
(``--benchmark-disable``, each benchmark body once as a smoke test) the allocator is left
alone: the library's users opt in themselves.
"""

from __future__ import annotations

import copy
import os
from pathlib import Path
from typing import Any

import numpy as np
import pytest

try:
    from hypothesis import HealthCheck, settings
except ImportError:  # the property tests skip themselves
    pass
else:
    # "ci" (the default): derandomised, so that a run is repeatable, with each test's own
    # example count; "fuzz" (tools/fuzz.sh): fresh random examples, many more of them.
    settings.register_profile(
        "ci", derandomize=True, deadline=None, suppress_health_check=[HealthCheck.too_slow]
    )
    settings.register_profile(
        "fuzz",
        max_examples=int(os.environ.get("HPSO_FUZZ_EXAMPLES", "5000")),
        deadline=None,
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
    )
    settings.load_profile(os.environ.get("HPSO_HYPOTHESIS_PROFILE", "ci"))

#: The environment variable that leaves glibc's allocator settings in a measuring session.
DEFAULT_ALLOCATOR_VARIABLE = "HPSO_BENCH_DEFAULT_ALLOCATOR"


def measuring(config: pytest.Config) -> bool:
    """Whether this session's benchmarks measure (pytest-benchmark's rule: --benchmark-enable
    overrides the configured --benchmark-disable)."""
    disabled = bool(config.getoption("benchmark_disable", default=True)) and not bool(
        config.getoption("benchmark_enable", default=False)
    )
    return not disabled


def keeps_freed_buffers(config: pytest.Config) -> bool:
    """Whether this session measures with freed buffers kept for reuse."""
    return measuring(config) and os.environ.get(DEFAULT_ALLOCATOR_VARIABLE, "") != "1"


@pytest.fixture(scope="session", autouse=True)
def benchmark_allocator(request: pytest.FixtureRequest) -> bool:
    """Opts in to buffer reuse once per measuring session; returns whether it is on."""
    if keeps_freed_buffers(request.config):
        import hpso_cpp

        return bool(hpso_cpp.keep_freed_memory_for_reuse())
    return False


#: The read-only shared folder next to the checkout (absent in a user's fresh clone).
SHARED = Path(__file__).resolve().parents[2] / "shared"


def random_map(rng: np.random.Generator, height: int, width: int, rects: int = 8) -> np.ndarray:
    """A uint8 bitmap with random filled rectangles and a few single pixels."""
    bitmap = np.zeros((height, width), dtype=np.uint8)
    for _ in range(rects):
        x0, y0 = rng.integers(0, width), rng.integers(0, height)
        w, h = rng.integers(1, max(2, width // 4)), rng.integers(1, max(2, height // 4))
        bitmap[y0 : y0 + h, x0 : x0 + w] = 1
    bitmap[rng.integers(0, height, 5), rng.integers(0, width, 5)] = 1
    return bitmap


def brute_force_touch(bitmap: np.ndarray, path: np.ndarray, safety_width: float) -> float:
    """T of eq. 15 by checking every pixel centre against every segment (reference)."""
    height, width = bitmap.shape
    ys, xs = np.mgrid[0:height, 0:width]
    centres = np.stack([xs.ravel(), ys.ravel()], axis=1).astype(np.float64)
    radius2 = (safety_width / 2.0) ** 2
    in_region = np.zeros(len(centres), dtype=bool)
    for p0, p1 in zip(path[:-1], path[1:]):
        d = p1 - p0
        len2 = float(d @ d)
        e = centres - p0
        t = np.clip(e @ d / len2, 0.0, 1.0) if len2 > 0 else np.zeros(len(centres))
        in_region |= np.sum((e - t[:, None] * d) ** 2, axis=1) <= radius2
    obstacle = bitmap.ravel() != 0
    touch = float(np.count_nonzero(in_region & obstacle))
    vertex_pixels = {(int(np.floor(x + 0.5)), int(np.floor(y + 0.5))) for x, y in path}
    for x, y in vertex_pixels:
        if bitmap[y, x]:
            touch += 1000.0 - (1.0 if in_region[y * width + x] else 0.0)
    return touch


def exact_touch(bitmap: np.ndarray, path: np.ndarray, safety_width: float) -> float:
    """T of the path: obstacle pixels whose centres lie within w / 2 of the polyline (boundary
    included), each once, and 1000 instead of 1 for a vertex's own obstacle pixel.

    Division free (the projection's sign, then cross^2 <= r^2 |d|^2), so exact for integer or
    dyadic coordinates and a w / 2 whose square is exact. A denormal w / 2 squares to 0 here,
    which is exact for integer coordinates: a nonzero cross product is then at least 1, far
    above r^2 |d|^2.
    """
    height, width = bitmap.shape
    ys, xs = np.mgrid[0:height, 0:width]
    qx, qy = xs.ravel().astype(np.float64), ys.ravel().astype(np.float64)
    half = safety_width / 2.0
    r2 = half * half  # infinite for the widest widths, where ** would raise OverflowError
    inside = np.zeros(qx.shape, dtype=bool)
    for p0, p1 in zip(path[:-1], path[1:]):
        dx, dy = p1[0] - p0[0], p1[1] - p0[1]
        ex, ey = qx - p0[0], qy - p0[1]
        len2 = dx * dx + dy * dy
        dot = ex * dx + ey * dy
        cross = ex * dy - ey * dx
        near_start = ex * ex + ey * ey <= r2
        near_end = (ex - dx) ** 2 + (ey - dy) ** 2 <= r2
        # unused where len2 == 0 (dot is 0 there), and inf * 0 would be NaN
        near_middle = cross * cross <= r2 * len2 if len2 > 0 else np.zeros_like(near_start)
        inside |= np.where(dot <= 0, near_start, np.where(dot >= len2, near_end, near_middle))
    obstacle = bitmap.ravel() != 0
    touch = float(np.count_nonzero(inside & obstacle))
    # A vertex's pixel: round half away from zero, as the core does.
    vertex_pixels = {
        (int(np.sign(x) * np.floor(abs(x) + 0.5)), int(np.sign(y) * np.floor(abs(y) + 0.5)))
        for x, y in path
    }
    for px, py in vertex_pixels:
        if bitmap[py, px]:
            touch += 1000.0 - (1.0 if inside[py * width + px] else 0.0)
    return touch


def reference_fitness(touch: float, length: float, vertices: int) -> float:
    """Eq. 17 with the Table 4 constants, as PAPER_NOTES.md reads it."""
    sigma = 800.0 * (vertices - 1) / 3.0
    if touch > 0:
        return 100.0 * float(np.exp(-(touch**2) / (2 * sigma**2)))
    return 400.0 + 100.0 * float(np.exp(-(length**2) / (2 * sigma**2)))


class VerdictProbe:
    """What a command under test did with the way's verdict: the problems whose verdict was
    computed bare (``_core.check_reachability``) and the planning contexts it built
    (``planning.context``), in order."""

    def __init__(self) -> None:
        self.bare_verdicts: list[object] = []
        self.contexts: list[Any] = []


@pytest.fixture
def verdict_probe(monkeypatch: pytest.MonkeyPatch) -> VerdictProbe:
    """Records the verdicts computed on bare problems and the contexts built, for tests
    that a command computes the way's verdict once, on the context it plans on."""
    from hpso_cpp import _core, planning

    probe = VerdictProbe()
    check, build = _core.check_reachability, planning.context

    def counted(problem: Any) -> Any:
        probe.bare_verdicts.append(problem)
        return check(problem)

    def kept(*args: Any, **kwargs: Any) -> Any:
        probe.contexts.append(build(*args, **kwargs))
        return probe.contexts[-1]

    monkeypatch.setattr(_core, "check_reachability", counted)
    monkeypatch.setattr(planning, "context", kept)
    return probe


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261213)


@pytest.fixture(scope="session")
def shared_dir() -> Path:
    if not SHARED.is_dir():
        pytest.skip("the shared data folder is not present")
    return SHARED


def mutated(change: Any) -> dict[str, Any]:
    """The default field's description (a fresh dict) after ``change`` edited it."""
    from hpso_cpp import fields

    d = copy.deepcopy(fields.default_field().to_dict())
    change(d)
    return d


def set_key(key: str, value: Any) -> Any:
    """An edit for :func:`mutated` that sets a top-level key."""
    return lambda d: d.__setitem__(key, value)


def set_obstacle(key: str, value: Any) -> Any:
    """An edit for :func:`mutated` that sets a key of the first obstacle."""
    return lambda d: d["obstacles"][0].__setitem__(key, value)
