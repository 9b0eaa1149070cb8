"""Compute per control tick of :class:`hpso_cpp.navigation.Navigator` (pytest-benchmark).

The frames, IMU readings, odometry increments and head tilts of one simulated trial on the
default field (adult humanoid, 320 x 240, image noise sigma 8, lighting gain 0.8, camera pitch
1 degree off, the IMU model) are recorded once; each benchmark round is the next tick of a
fresh navigator replaying them in order (segmentation, projection, local-map update, and the
plan when one is due). The median is pytest-benchmark's; the 99th percentile of the same
rounds is stored in ``extra_info["p99_ms"]``. Off in the normal suite (each body runs once as
a smoke test); measure on one core with

    taskset -c 0 .venv/bin/python -m pytest tests/benchmarks/test_bench_navigator.py \\
        --benchmark-enable --benchmark-columns=median,iqr,rounds
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

pytest.importorskip("pybullet")

from hpso_cpp.fields import default_field  # noqa: E402
from hpso_cpp.navigation import Navigator  # noqa: E402
from hpso_cpp.walking.navigator_loop import (  # noqa: E402
    NavigatorTrialConfig,
    run_navigator_trial,
)

REPLAYS = 3  # the recorded ticks are replayed this many times (rounds = ticks x REPLAYS)


@pytest.fixture(scope="module")
def recording() -> tuple[list[Any], Any]:
    config = NavigatorTrialConfig(
        noise_sigma=8.0, lighting_gain=0.8, pitch_error_deg=1.0, keep_ticks=True
    )
    result = run_navigator_trial(default_field(), config, preset="adult", seed=0)
    ticks = [(t.bgr, t.imu_yaw, t.odometry, t.timestamp, t.head_pitch) for t in result.debug]
    return ticks, result.camera


def test_navigator_tick(benchmark: Any, recording: tuple[list[Any], Any]) -> None:
    import cv2

    cv2.setNumThreads(1)
    ticks, camera = recording
    state: dict[str, Any] = {"index": 0, "navigator": None}

    def setup() -> tuple[tuple[Any, ...], dict[str, Any]]:
        index = state["index"] % len(ticks)
        if index == 0:
            state["navigator"] = Navigator("adult", camera, safety_width=0.40, seed=0)
        state["index"] += 1
        bgr, yaw, odometry, timestamp, head_pitch = ticks[index]
        return (bgr, yaw, odometry, timestamp), {"head_pitch": head_pitch}

    def tick(bgr: Any, yaw: float, odometry: Any, timestamp: float, head_pitch: float) -> Any:
        return state["navigator"].tick(bgr, yaw, odometry, timestamp, head_pitch=head_pitch)

    rounds = len(ticks) * REPLAYS
    benchmark.pedantic(tick, setup=setup, rounds=rounds, iterations=1, warmup_rounds=0)
    stats = getattr(benchmark, "stats", None)
    if stats is not None and getattr(stats, "stats", None) is not None:
        data = np.asarray(stats.stats.data) * 1e3
        benchmark.extra_info["p99_ms"] = float(np.percentile(data, 99))
        benchmark.extra_info["median_ms"] = float(np.median(data))
        benchmark.extra_info["ticks"] = len(ticks)


def test_segmentation_baseline(benchmark: Any, recording: tuple[list[Any], Any]) -> None:
    """The core's colour segmentation of the same frames: the baseline that shows the
    machine's load next to the tick (BENCHMARKS.md gives it for an idle machine)."""
    from hpso_cpp import _core

    ticks, _ = recording
    config = _core.SegmentationConfig()
    state = {"index": 0}

    def setup() -> tuple[tuple[Any, ...], dict[str, Any]]:
        bgr = ticks[state["index"] % len(ticks)][0]
        state["index"] += 1
        return (bgr,), {}

    benchmark.pedantic(
        lambda bgr: _core.segment_colours(bgr, config),
        setup=setup,
        rounds=len(ticks) * REPLAYS,
        iterations=1,
    )
