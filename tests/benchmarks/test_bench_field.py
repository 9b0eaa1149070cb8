"""Benchmarks of the potential field and of one plan from a fresh bitmap (pytest-benchmark).

Off in the normal suite (the default field's bodies run once as a smoke test, the large maps
are skipped); measure with

    .venv/bin/python -m pytest tests/benchmarks/test_bench_field.py --benchmark-enable \
        --benchmark-columns=median,iqr,rounds

The maps are generated here, of the kinds of the scaling targets: the default field
(450 x 350 px, 8 walls), random noise 512 x 512 with 10 % obstacle pixels (like MovingAI's
random512-10-0), a 512 x 512 room grid with a door in every wall (like MovingAI's 8room
maps), 8 walls on 2000 x 2000 px and 40 000 single-pixel specks on 1000 x 1000 px. Each is
timed with the field (``compute_potential_field``: the float sum, and on the noise, room and
speck maps the coarse far field of their small obstacles), with the exact sum
(``FieldConfig(exact=True)``, the same run's baseline for the field), with the whole planning
context (field and fitness evaluator) and with the per-obstacle reference implementation
(``_core.compute_potential_field_reference``, equal bit for bit to the exact sum).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pytest

import hpso_cpp as h
from conftest import measuring
from hpso_cpp import _core, fields, planning


def default_bitmap() -> np.ndarray:
    bitmap, _ = fields.default_field().rasterise(0.01)
    return np.asarray(bitmap)


def noise_bitmap() -> np.ndarray:
    rng = np.random.default_rng(10)
    return (rng.random((512, 512)) < 0.10).astype(np.uint8)


def rooms_bitmap(room: int = 8) -> np.ndarray:
    rng = np.random.default_rng(8)
    bitmap = np.zeros((512, 512), dtype=np.uint8)
    bitmap[::room, :] = 1
    bitmap[:, ::room] = 1
    door = room // 2
    for y in range(0, 512, room):
        for x in range(0, 512, room):
            along, down = rng.integers(1, room - door + 1, 2)
            bitmap[y, x + along : x + along + door] = 0
            bitmap[y + down : y + down + door, x] = 0
    return bitmap


def walls_bitmap(size: int = 2000, walls: int = 8) -> np.ndarray:
    """Thin walls 5 cm x 40-80 cm of a 4 m x 4.5 m field, scaled to the map."""
    rng = np.random.default_rng(2000)
    bitmap = np.zeros((size, size), dtype=np.uint8)
    scale = size / 450.0
    for _ in range(walls):
        length, thick = int((40 + 40 * rng.random()) * scale), max(1, int(5 * scale))
        w, h_ = (length, thick) if rng.random() < 0.7 else (thick, length)
        x0 = int(rng.integers(0, size - w))
        y0 = int((0.15 + 0.7 * rng.random()) * (size - h_))
        bitmap[y0 : y0 + h_, x0 : x0 + w] = 1
    return bitmap


def specks_bitmap(size: int = 1000, specks: int = 40_000) -> np.ndarray:
    rng = np.random.default_rng(40)
    bitmap = np.zeros((size, size), dtype=np.uint8)
    bitmap[rng.integers(0, size, specks), rng.integers(0, size, specks)] = 1
    return bitmap


MAPS: dict[str, Callable[[], np.ndarray]] = {
    "default": default_bitmap,
    "noise512": noise_bitmap,
    "rooms512": rooms_bitmap,
    "walls2000": walls_bitmap,
    "specks1000": specks_bitmap,
}
#: Seconds per call or more: measured only with --benchmark-enable.
LARGE = {"noise512", "rooms512", "walls2000", "specks1000"}


def problem_on(bitmap: np.ndarray) -> h.Problem:
    height, width = bitmap.shape
    return h.make_problem(
        h.ObstacleMap(bitmap),
        start=((width - 1) / 2, height - 1),
        finish=((0, 0), (width - 1, 0)),
        safety_width=40,
    )


def skip_large_unless_measuring(request: pytest.FixtureRequest, name: str) -> None:
    if name in LARGE and not measuring(request.config):
        pytest.skip("large map: measured with --benchmark-enable only")


@pytest.mark.parametrize("name", list(MAPS))
@pytest.mark.parametrize("implementation", ["fast", "exact", "context", "reference"])
def test_potential_field_on(
    benchmark: Any, request: pytest.FixtureRequest, name: str, implementation: str
) -> None:
    """The field, the planning context, and the reference field on the same map."""
    skip_large_unless_measuring(request, name)
    problem = problem_on(MAPS[name]())
    if implementation == "context":
        built = benchmark(planning.context, problem)
        assert built.field_computed
        return
    if implementation == "exact":
        exact = h.FieldConfig(exact=True)
        field = benchmark(h.compute_potential_field, problem.map, problem.finish, exact)
        assert np.asarray(field.net).shape == (*problem.map.shape, 2)
        return
    compute = (
        h.compute_potential_field
        if implementation == "fast"
        else _core.compute_potential_field_reference
    )
    if implementation == "reference" and name in LARGE:
        # Seconds to tens of seconds per call: a few rounds only.
        field = benchmark.pedantic(compute, (problem.map, problem.finish), rounds=2, iterations=1)
    else:
        field = benchmark(compute, problem.map, problem.finish)
    assert np.asarray(field.net).shape == (*problem.map.shape, 2)
