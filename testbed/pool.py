"""Running many cells at once: a local process pool (:func:`run_cells`) or Ray tasks (:func:`run_ray`).

Both run :func:`testbed.cell.run_cell` (or another ``cell`` function of the same form,
such as :func:`testbed.bsuite_sweep.run_bsuite_cell`) once per spec (a dict of its keyword arguments),
turn a cell that raises into a failed cell (:func:`testbed.cell.failed_cell`) and go on
with the others, call ``on_result(index, cell)`` in this process as each cell ends, and
stop cleanly on Ctrl-C. The benchmark (:mod:`testbed.bench`) and the sweeps
(:mod:`testbed.sweep`) share them.
"""

from __future__ import annotations

import multiprocessing
import os
import select
import signal
import sys
import threading
import time
from collections.abc import Callable, Iterable
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from typing import Any

from .cell import CellResult, failed_cell, run_cell


def _start_method() -> str:
    # MuJoCo's GL contexts do not survive fork; forkserver (Linux) and spawn do.
    return "forkserver" if "forkserver" in multiprocessing.get_all_start_methods() else "spawn"


_SINGLE_THREADED = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def run_cells(
    specs: Iterable[dict[str, Any]],
    *,
    jobs: int | None = None,
    progress: bool = False,
    on_result: Callable[[int, CellResult], None] | None = None,
    cell: Callable[..., CellResult] = run_cell,
) -> tuple[list[CellResult], bool]:
    """Run cells described by ``specs`` (keyword arguments of :func:`run_cell`) on ``jobs`` processes.

    ``jobs`` defaults to the number of cores; ``jobs=1`` runs in this process. Worker
    processes start with forkserver (or spawn) so MuJoCo works in them, and use
    single-threaded BLAS since the pool already fills every core. A cell that raises
    becomes a cell with an ``error`` message (and a warning on stderr); the others go on.
    ``on_result(index, cell)`` is called in this process as each cell ends (index into ``specs``).
    ``cell`` runs one spec (a module-level function, so that worker processes can import it).
    Returns (cells in the order of ``specs``, interrupted): on Ctrl-C the running cells
    stop within a few steps and are kept with the steps they completed (marked
    ``interrupted``), the finished ones are kept, and those not started are dropped.
    """
    specs = list(specs)
    jobs = int(jobs or os.cpu_count() or 1)
    if jobs < 1:
        raise ValueError(f"jobs must be a positive integer, got {jobs}")
    bar = None
    if progress:
        from testbed.progress import cell_progress

        bar = cell_progress(len(specs), "bench")
    results: dict[int, CellResult] = {}
    interrupted = False

    def finish(i: int, cell: CellResult) -> None:
        results[i] = cell
        if on_result is not None:
            on_result(i, cell)
        if cell.error:
            print(
                f"bench: {cell.world}/{cell.agent} seed {cell.seed} failed: {cell.error}",
                file=sys.stderr,
            )
        if bar is not None:
            bar.update(1)
            bar.set_postfix_str(f"{cell.world}/{cell.agent}/{cell.seed}")

    try:
        if jobs == 1 or len(specs) <= 1:
            for i, spec in enumerate(specs):
                try:
                    result = cell(**spec)
                except Exception as error:
                    result = failed_cell(spec, error)
                finish(i, result)
                if result.interrupted:
                    interrupted = True
                    break
        else:
            interrupted = _run_pool(specs, min(jobs, len(specs)), finish, cell)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        if bar is not None:
            bar.close()
    return [results[i] for i in sorted(results)], interrupted


# Ctrl-C in a pool: workers ignore SIGINT, and the parent sets this event instead; a
# worker's running cell then stops at its next check (keeping its steps) and the cells
# queued behind it are skipped. So a Ctrl-C sent to the parent alone, or to the whole
# process group from a terminal, ends the benchmark the same way.
_stop_event = None
_STOP_CHECK_EVERY = 100  # steps


class _StopOnEvent:
    """A :class:`becca.Callback` that ends the run as Ctrl-C would once ``event`` is set."""

    def __init__(self, event) -> None:
        self.event = event

    def on_start(self, *args) -> None:
        pass

    def on_step(self, step, agent, world) -> None:
        if step.index % _STOP_CHECK_EVERY == 0 and self.event.is_set():
            raise KeyboardInterrupt

    def on_end(self, *args) -> None:
        pass


def _init_worker(event, parent: int) -> None:
    global _stop_event
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _stop_event = event
    exit_with_parent(parent)


_PR_SET_PDEATHSIG = 1
_PARENT_POLL_SECONDS = 0.5


def exit_with_parent(parent: int) -> None:
    """End this worker process when process ``parent`` (the pool's owner) dies, even by SIGKILL.

    On Linux the kernel sends SIGKILL when the process that started this one exits
    (``prctl(PR_SET_PDEATHSIG)``); that is the forkserver, not the pool's owner, so a
    daemon thread also waits for ``parent`` to end. A dead process stays a zombie until
    its own parent reaps it, and a signal to a zombie succeeds, so the thread waits on a
    pidfd of ``parent`` (readable once it has exited, zombie or not) and, where there is
    none, polls ``parent``'s state in ``/proc`` every half second.
    """
    if sys.platform.startswith("linux"):
        import ctypes

        try:
            libc = ctypes.CDLL(None, use_errno=True)
            libc.prctl(_PR_SET_PDEATHSIG, signal.SIGKILL, 0, 0, 0)
        except (OSError, AttributeError):
            pass
    try:
        pidfd = os.pidfd_open(parent)
    except (AttributeError, OSError):  # not Linux 5.3+, or the parent has gone already
        pidfd = None
    if pidfd is None and not _alive(parent):
        os._exit(1)

    def watch() -> None:
        if pidfd is not None:
            select.select([pidfd], [], [])  # readable when the parent has exited
            os._exit(1)
        while True:
            time.sleep(_PARENT_POLL_SECONDS)
            if not _alive(parent):
                os._exit(1)

    threading.Thread(target=watch, name="exit-with-parent", daemon=True).start()


def _alive(pid: int) -> bool:
    """Whether process ``pid`` runs: false once it has exited, zombie or reaped."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # the pid now belongs to another user's process
        return False
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            state = f.read().rsplit(b")", 1)[1].split()[0]
    except (OSError, IndexError):  # no /proc here: the signal's answer is all there is
        return True
    return state not in (b"Z", b"X")


def _worker_cell(spec: dict[str, Any], cell: Callable[..., CellResult]) -> CellResult | None:
    if _stop_event.is_set():
        return None
    spec = dict(spec)
    callbacks = [*spec.pop("callbacks", ()), _StopOnEvent(_stop_event)]
    return cell(**spec, callbacks=callbacks)


def _run_pool(specs: list[dict[str, Any]], jobs: int, finish, cell=run_cell) -> bool:
    context = multiprocessing.get_context(_start_method())
    stop = context.Event()
    saved = {key: os.environ.get(key) for key in _SINGLE_THREADED}
    os.environ.update({key: value for key, value in _SINGLE_THREADED.items() if saved[key] is None})
    pool = ProcessPoolExecutor(
        max_workers=jobs,
        mp_context=context,
        initializer=_init_worker,
        initargs=(stop, os.getpid()),
    )
    try:
        futures = {pool.submit(_worker_cell, spec, cell): i for i, spec in enumerate(specs)}
        pending = set(futures)
        try:
            while pending:
                done, pending = wait(pending, return_when=FIRST_COMPLETED)
                for future in done:
                    try:
                        finish(futures[future], future.result())
                    except Exception as error:
                        finish(futures[future], failed_cell(specs[futures[future]], error))
            return False
        except KeyboardInterrupt:
            stop.set()
            for future in pending:
                future.cancel()
            for future in pending:
                try:
                    cell = future.result()
                except Exception:  # cancelled before it started, or the pool broke
                    continue
                if cell is not None:
                    finish(futures[future], cell)
            return True
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)


def _ray_cell(spec: dict[str, Any], cell: Callable[..., CellResult] = run_cell) -> CellResult:
    """A Ray task: one cell, with its failure turned into a failed cell as on the local pool."""
    try:
        return cell(**spec)
    except Exception as error:
        return failed_cell(spec, error)


def run_ray(
    specs: list[dict[str, Any]],
    on_result: Callable[[int, CellResult], None],
    *,
    address: str | None,
    jobs: int | None,
    cell: Callable[..., CellResult] = run_cell,
) -> bool:
    """Run ``specs`` as Ray tasks (each ``cell(**spec)``); call ``on_result`` as each ends; return whether Ctrl-C stopped them."""
    try:
        import ray
    except ImportError:
        raise ImportError("the ray backend needs Ray: .venv/bin/pip install -e '.[ray]'") from None

    started_here = not ray.is_initialized()
    if started_here:
        options: dict[str, Any] = {"runtime_env": {"env_vars": dict(_SINGLE_THREADED)}}
        if address is not None:
            options["address"] = address
        elif not os.environ.get("RAY_ADDRESS"):
            options |= {"num_cpus": jobs or os.cpu_count(), "include_dashboard": False}
        ray.init(**options)
    task = ray.remote(num_cpus=1, max_retries=1)(_ray_cell)
    refs = {task.remote(spec, cell): i for i, spec in enumerate(specs)}
    pending = list(refs)
    try:
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            for ref in done:
                i = refs[ref]
                try:
                    cell = ray.get(ref)
                except Exception as error:  # the worker died, or the task could not run there
                    cell = failed_cell(specs[i], getattr(error, "cause", None) or error)
                if cell.error:
                    print(
                        f"sweep: {cell.world}/{cell.agent} seed {cell.seed} failed: {cell.error}",
                        file=sys.stderr,
                    )
                on_result(i, cell)
        return False
    except KeyboardInterrupt:
        for ref in pending:
            ray.cancel(ref)
        return True
    finally:
        if started_here:
            ray.shutdown()
