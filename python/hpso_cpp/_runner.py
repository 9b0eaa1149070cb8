"""Running many independent tasks: executors, the progress display and JSON-safe output.

:func:`execute` runs ``function(task)`` for every task on any
:class:`concurrent.futures.Executor` (a Dask client's ``client.get_executor()`` included), on
a local process pool (:func:`process_pool`), or serially in this process, and returns the
results in task order, whatever order they finish in. Results therefore never depend on the
executor, only wall times do. :func:`progress_bar` (tqdm) is the one progress display of the
package, drawn on stderr when it is a terminal and silent otherwise.

The local pool forks on Linux before Python 3.12 and starts its workers from a fork server
from 3.12 on (and spawns them on Windows and macOS): there, a script that runs tasks on it
must do so under ``if __name__ == "__main__":``, as for any process pool.
"""

from __future__ import annotations

import concurrent.futures
import logging
import math
import os
import platform
import subprocess
import sys
from collections.abc import Callable, Sequence
from typing import Any, TextIO, TypeVar

import tqdm

__all__ = [
    "chunks",
    "dask_executor",
    "execute",
    "executor_name",
    "json_safe",
    "machine",
    "process_pool",
    "progress_bar",
    "worker_count",
]

_log = logging.getLogger(__name__)

_TaskT = TypeVar("_TaskT")
_ResultT = TypeVar("_ResultT")


def progress_bar(
    total: int, label: str = "", enabled: bool = True, stream: TextIO | None = None
) -> tqdm.tqdm[Any]:
    """The package's progress bar: a :class:`tqdm.tqdm` of ``total`` items on ``stream``
    (default stderr), drawn only when ``enabled`` and the stream is a terminal, so that a
    log file never receives carriage returns.

    Parameters
    ----------
    total : int
        Number of items.
    label : str
        Text in front of the bar.
    enabled : bool, default True
        When False nothing is drawn.
    stream : text file, default sys.stderr
    """
    out = sys.stderr if stream is None else stream
    terminal = bool(getattr(out, "isatty", lambda: False)())
    return tqdm.tqdm(
        total=max(0, int(total)),
        desc=label.strip() or None,
        file=out,
        disable=not (enabled and terminal),
        dynamic_ncols=True,
        leave=True,
    )


def process_pool(workers: int) -> concurrent.futures.ProcessPoolExecutor:
    """A local pool of ``workers`` processes (0: one per core). From Python 3.12 on, where
    forking a process that runs threads warns (and may deadlock), it starts them from a
    fork server, as Python 3.14 does by default; before, with the platform's default."""
    import multiprocessing

    context = None
    if sys.version_info >= (3, 12) and "forkserver" in multiprocessing.get_all_start_methods():
        context = multiprocessing.get_context("forkserver")
    return concurrent.futures.ProcessPoolExecutor(workers or None, mp_context=context)


def worker_count(workers: int, tasks: int) -> int:
    """Processes to start for ``tasks`` tasks: ``workers``, 0 meaning one per core, and never
    more than there are tasks (at least 1)."""
    return max(1, min(tasks, workers or os.cpu_count() or 1))


def executor_name(executor: concurrent.futures.Executor | None, workers: int) -> str:
    """How :func:`execute` runs with these arguments, for a results file."""
    if executor is not None:
        return type(executor).__name__
    return "serial" if workers == 1 else f"ProcessPoolExecutor({workers or os.cpu_count()})"


def chunks(items: Sequence[_TaskT], parts: int) -> list[list[_TaskT]]:
    """``items`` cut in order into pieces of equal size, about ``parts`` of them (at least
    one item each)."""
    size = max(1, math.ceil(len(items) / max(1, parts)))
    return [list(items[start : start + size]) for start in range(0, len(items), size)]


def execute(
    function: Callable[[_TaskT], _ResultT],
    tasks: Sequence[_TaskT],
    executor: concurrent.futures.Executor | None = None,
    workers: int = 0,
    progress: bool = True,
    label: str = "tasks",
    *,
    size: Callable[[_TaskT], int] | None = None,
    on_done: Callable[[_ResultT], str] | None = None,
) -> list[_ResultT]:
    """``[function(task) for task in tasks]`` on ``executor`` (not shut down), or on a local
    process pool of ``workers`` processes (0: one per core), or serially in this process when
    ``workers == 1``, with a progress bar on stderr (:func:`progress_bar`). A task's error is
    raised as soon as it arrives. ``function`` must be picklable (a module-level function)
    for process pools.

    Parameters
    ----------
    size
        The progress a task stands for (default 1 each), e.g. the trials of a chunk.
    on_done
        Called in this process with each result as it arrives (in completion order); its
        return value is shown after the bar.
    """
    weight = size if size is not None else _one
    bar = progress_bar(sum(weight(task) for task in tasks), label=label, enabled=progress)

    def advance(task: _TaskT, result: _ResultT) -> None:
        note = on_done(result) if on_done is not None else ""
        if note:
            bar.set_postfix_str(note, refresh=False)
        bar.update(weight(task))

    _log.info("%s: %d tasks, %s", label, len(tasks), executor_name(executor, workers))
    with bar:
        if executor is None and workers == 1:
            outcomes = []
            for task in tasks:
                outcomes.append(function(task))
                advance(task, outcomes[-1])
            return outcomes
        own = executor is None
        pool = process_pool(workers) if executor is None else executor
        futures: dict[concurrent.futures.Future[_ResultT], _TaskT] = {}
        try:
            for task in tasks:
                futures[pool.submit(function, task)] = task
            for future in concurrent.futures.as_completed(futures):
                result = future.result()  # re-raises a task's error at once
                advance(futures[future], result)
            return [future.result() for future in futures]
        except KeyboardInterrupt:
            # Ctrl-C: nothing queued starts, and our own workers stop where they are.
            if own:
                _stop_workers(pool)
            else:
                for future in futures:
                    future.cancel()
            raise
        finally:
            if own:
                pool.shutdown(cancel_futures=True)


def _one(task: object) -> int:
    return 1


def _stop_workers(pool: concurrent.futures.Executor) -> None:
    """Cancels what a local pool has queued and ends its worker processes at once (their
    running tasks are lost). The pool's own thread cancels the queue: a future cancelled from
    here could be failed again by it when the workers end, which Python 3.11 refuses."""
    terminate = getattr(pool, "terminate_workers", None)  # Python 3.14 on
    if callable(terminate):
        terminate()
        return
    processes = list((getattr(pool, "_processes", None) or {}).values())  # shutdown drops it
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        process.terminate()
    for process in processes:
        process.join(timeout=5.0)


#: Seconds dask_executor waits for a scheduler to answer.
DASK_CONNECT_TIMEOUT_S = 5.0


def dask_executor(
    address: str, timeout_s: float | None = None
) -> tuple[Any, concurrent.futures.Executor]:
    """A Dask client connected to the scheduler at ``address`` and its executor; close the
    client when done. ImportError with the install hint when dask.distributed is missing;
    OSError naming the address when no scheduler answers within ``timeout_s`` seconds
    (default :data:`DASK_CONNECT_TIMEOUT_S`)."""
    if timeout_s is None:
        timeout_s = DASK_CONNECT_TIMEOUT_S
    try:
        from dask import distributed
    except ImportError as error:
        raise ImportError(
            "a Dask scheduler needs dask.distributed: pip install 'hpso_cpp[dask]'"
        ) from error
    dask_distributed: Any = distributed  # untyped
    try:
        client = dask_distributed.Client(address, timeout=f"{timeout_s}s")
    except (OSError, TimeoutError) as error:
        raise OSError(
            f"no Dask scheduler answered at {address!r} within {timeout_s:g} s ({error})"
        ) from error
    return client, client.get_executor()


def json_safe(value: Any) -> Any:
    """``value`` with every infinite or NaN float (in dicts, lists and tuples) made None, as
    JSON has no such numbers."""
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, dict):
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    return value


def machine() -> str:
    """CPU model, core count and the output of ``uptime`` (the load), for benchmark reports."""
    model = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as info:
            for line in info:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass

    load = subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()
    return f"{model}, {os.cpu_count()} cores; uptime: {load}"
