"""With ``keep_freed_memory_for_reuse`` (opt-in), plans on fresh maps fault no pages in."""

from __future__ import annotations

import os
import platform
import resource
import sys

import pytest

import hpso_cpp as h
from hpso_cpp import fields, planning

pytestmark = pytest.mark.skipif(
    not sys.platform.startswith("linux")
    or platform.libc_ver()[0] != "glibc"
    or "asan" in os.environ.get("LD_PRELOAD", ""),
    reason="the allocator policy is glibc's (the sanitizer build brings its own allocator)",
)


def test_one_shots_on_fresh_maps_reuse_the_freed_buffers() -> None:
    assert h.keep_freed_memory_for_reuse()
    bitmap, _ = fields.default_field().rasterise(0.01)
    reference = h.default_problem()
    config = h.PlannerConfig(
        corridor_seed=True, corridor_spread=5.0, refine=True, stall_iterations=5
    )

    def one_shot() -> None:
        problem = h.make_problem(
            h.ObstacleMap(bitmap, 0.01),
            start=reference.start,
            finish=reference.finish,
            safety_width=reference.safety_width,
        )
        assert h.plan(planning.context(problem), config, "h-pso", 1).collision_free

    one_shot()  # the first touches every page once
    before = resource.getrusage(resource.RUSAGE_SELF).ru_minflt
    runs = 5
    for _ in range(runs):
        one_shot()
    faults = (resource.getrusage(resource.RUSAGE_SELF).ru_minflt - before) / runs
    # With glibc's defaults each of these one-shots (an eager context) faults about 2 600
    # pages in, its buffers of a pixel per element going back to the system when freed;
    # with the freed buffers kept, none.
    assert faults < 100, faults
