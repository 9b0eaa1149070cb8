"""Set-up shared by every benchmark of this directory.

When the benchmarks measure (``--benchmark-enable``), the whole session keeps freed buffers
for reuse (``hpso_cpp.keep_freed_memory_for_reuse``), as the ``hpso`` command line, ``hpso_bench``
and a robot's planning loop do: every benchmark then times the computation, not the first
touch of pages that glibc would return to the system after each call. The policy is
process-wide, so it is set once, before the first benchmark, whatever order the benchmarks
run in. ``HPSO_BENCH_DEFAULT_ALLOCATOR=1`` leaves glibc's defaults (freed buffers go back to
the system), as ``hpso_bench --default-allocator`` does. In the normal suite
(``--benchmark-disable``, each body once as a smoke test) the allocator is left alone: the
library's users opt in themselves.
"""

from __future__ import annotations

import os

import pytest

import hpso_cpp as h

#: The environment variable that leaves glibc's allocator settings during the benchmarks.
DEFAULT_ALLOCATOR_VARIABLE = "HPSO_BENCH_DEFAULT_ALLOCATOR"


def keeps_freed_buffers(config: pytest.Config) -> bool:
    """Whether this session's benchmarks run with freed buffers kept for reuse."""
    # pytest-benchmark's own rule: --benchmark-enable overrides the configured --benchmark-disable.
    disabled = bool(config.getoption("benchmark_disable", default=True)) and not bool(
        config.getoption("benchmark_enable", default=False)
    )
    measuring = not disabled
    return measuring and os.environ.get(DEFAULT_ALLOCATOR_VARIABLE, "") != "1"


@pytest.fixture(scope="session", autouse=True)
def benchmark_allocator(request: pytest.FixtureRequest) -> bool:
    """Opts in to buffer reuse once per measuring session; returns whether it is on."""
    if keeps_freed_buffers(request.config):
        return bool(h.keep_freed_memory_for_reuse())
    return False
