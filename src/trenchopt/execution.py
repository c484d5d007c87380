"""Running independent cases: serially, on a local process pool, or on a Dask cluster.

Knows nothing of drums. ``run_cases(fn, cases, shared=...)`` calls ``fn(shared, case)`` for
every case and returns one :class:`Outcome` per case, in case order, whichever backend ran
them; an exception in a case is a recorded failure (its type, message and traceback), never a
crash of the run. ``shared`` is sent to each worker once (the pool's initializer; Dask's
scatter with broadcast), not once per case: a function that builds expensive state from it
(an NLP, compiled programs) keeps that state in a per-process cache keyed by what it depends
on, so that each worker builds it at most once.

Backends:
- ``workers=1`` (or one case): in this process, no pool.
- ``workers=N`` / ``None``: a ``concurrent.futures.ProcessPoolExecutor`` of N processes (None:
  every core this process may use) started by ``forkserver`` where the platform has it, else
  ``spawn`` (never ``fork``: CasADi, BLAS and Dask threads do not survive a fork).
- ``scheduler="tcp://host:8786"``: a running Dask distributed scheduler (``dask.distributed.Client``);
  its workers need trenchopt installed. A ``dask.distributed.Client`` object is accepted too.

Results are identical to the serial run when ``fn`` is deterministic given (shared, case),
which is the caller's contract (no state carried from one case to the next). Ctrl-C stops the
run: queued cases are cancelled, the pool's processes are terminated (workers ignore SIGINT so
that the parent decides), Dask futures are cancelled; then KeyboardInterrupt propagates. A pool
process that dies (killed, out of memory) fails the cases it had not returned, each as a
recorded failure. ``on_outcome`` is called in this process as each case finishes (in completion
order): a checkpoint or a progress bar hooks in there.
"""
from __future__ import annotations

import math
import os
import signal
import threading
import traceback
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from .errors import InputError

_SHARED: dict[str, Any] = {}  # what the pool initializer received, in each worker process


@dataclass(frozen=True)
class Outcome:
    """One case's value, or the failure it raised."""

    index: int
    value: Any = None
    error: str | None = None  # "Type: message" of the exception, None when the case succeeded
    traceback: str | None = None

    @property
    def ok(self) -> bool:
        return self.error is None


def default_workers() -> int:
    """Every core this process may run on."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def run_cases(fn: Callable[[Any, Any], Any], cases: Sequence, *, shared: Any = None, workers: int | None = None,
              scheduler: Any = None, chunksize: int | None = None,
              on_outcome: Callable[[Outcome], None] | None = None) -> list[Outcome]:
    """``fn(shared, case)`` for every case, as Outcomes in case order.

    `fn` must be importable by the workers (a module-level function). `chunksize`: cases sent
    to a worker at once (default: 1 for few cases, else enough for ~8 chunks per worker, at
    most 64); larger chunks cut the per-task overhead of short cases."""
    cases = list(cases)
    if workers is not None and workers < 1:
        raise ValueError(f"workers={workers}: need at least 1")
    if scheduler is not None:
        backend = _run_dask
    elif (workers or default_workers()) == 1 or len(cases) <= 1:
        backend = _run_serial
    else:
        backend = _run_pool
    n_workers = workers or default_workers()
    chunk = chunksize or max(1, min(64, math.ceil(len(cases) / (8 * n_workers))))
    chunks = [list(range(i, min(i + chunk, len(cases)))) for i in range(0, len(cases), chunk)]
    outcomes: list[Outcome | None] = [None] * len(cases)

    def done(outcome: Outcome) -> None:
        outcomes[outcome.index] = outcome
        if on_outcome is not None:
            on_outcome(outcome)

    if backend is _run_serial:
        _run_serial(fn, cases, shared, done)
    elif backend is _run_pool:
        _run_pool(fn, cases, chunks, shared, n_workers, done)
    else:
        _run_dask(fn, cases, chunks, shared, scheduler, done)
    return outcomes  # type: ignore[return-value]


def _call(fn, shared, index: int, case) -> Outcome:
    try:
        return Outcome(index, fn(shared, case))
    except Exception as err:  # a case's failure is data, never a crash of the run
        return Outcome(index, error=f"{type(err).__name__}: {err}", traceback=traceback.format_exc())


def _call_chunk(fn, shared, items: Iterable[tuple[int, Any]]) -> list[Outcome]:
    return [_call(fn, shared, i, case) for i, case in items]


def _run_serial(fn, cases, shared, done) -> None:
    for i, case in enumerate(cases):
        done(_call(fn, shared, i, case))


# -- local process pool ----------------------------------------------------------------------
def _initialise(shared) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    _SHARED["value"] = shared
    threading.Thread(target=_watch, daemon=True, name="trenchopt-parent-watch").start()


def _watch() -> None:
    """End this worker when the run that started it is gone (kill -9 of the run: no one else
    would, since the pool's queues keep a worker waiting on them forever). The run holds the
    other end of the worker's start-up pipe (forkserver) or its process handle (spawn): it is
    ready once the run has ended, however it ended."""
    import multiprocessing
    from multiprocessing.connection import wait

    parent = multiprocessing.parent_process()
    if parent is None:
        return
    wait([parent.sentinel])
    os._exit(1)


def _pool_chunk(fn, items) -> list[Outcome]:
    return _call_chunk(fn, _SHARED.get("value"), items)


def _context():
    import multiprocessing

    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("forkserver" if "forkserver" in methods else "spawn")


def _run_pool(fn, cases, chunks, shared, workers: int, done) -> None:
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    pool = ProcessPoolExecutor(max_workers=min(workers, len(chunks)), mp_context=_context(),
                               initializer=_initialise, initargs=(shared,))
    pending = {pool.submit(_pool_chunk, fn, [(i, cases[i]) for i in chunk]): chunk for chunk in chunks}
    try:
        # as_completed waits on all the futures once (wait(FIRST_COMPLETED) in a loop sets a
        # waiter on every pending future each time round: quadratic in the cases, 12.7 ms of
        # the parent's CPU per case at 10,000 cases, one core of two)
        for future in as_completed(list(pending)):
            chunk = pending.pop(future)
            try:
                results = future.result()
            except BrokenProcessPool as err:
                results = [Outcome(i, error=f"worker process died ({type(err).__name__}: {err})")
                           for i in chunk]
            for outcome in results:
                done(outcome)
    except BaseException:
        _terminate(pool)
        raise
    pool.shutdown(wait=True)


def _terminate(pool) -> None:
    """Cancel what is queued and end the pool's processes now (Ctrl-C, or a failing callback)."""
    processes = list(getattr(pool, "_processes", {}).values())  # the executor has no public kill
    pool.shutdown(wait=False, cancel_futures=True)
    for p in processes:
        if p.is_alive():
            p.terminate()
    for p in processes:
        p.join(timeout=5)


# -- Dask distributed -----------------------------------------------------------------------
def _run_dask(fn, cases, chunks, shared, scheduler, done) -> None:
    from distributed import Client, as_completed

    own = not isinstance(scheduler, Client)
    try:
        client = Client(scheduler) if own else scheduler
    except (OSError, TimeoutError, ValueError, TypeError) as err:
        raise InputError(f"--scheduler {scheduler!r}: no Dask scheduler answers there ({err}); give the "
                         "address of a running one, e.g. tcp://10.0.0.5:8786, or leave it out for this "
                         "machine's cores") from None
    futures = []
    try:
        data = None if shared is None else client.scatter(shared, broadcast=True, hash=False)
        futures = [client.submit(_call_chunk, fn, data, [(i, cases[i]) for i in chunk], pure=False)
                   for chunk in chunks]
        owner = {f.key: chunk for f, chunk in zip(futures, chunks)}
        for future in as_completed(futures):
            try:
                results = future.result()
            except Exception as err:  # e.g. KilledWorker: the task's worker died repeatedly
                results = [Outcome(i, error=f"Dask task failed ({type(err).__name__}: {err})")
                           for i in owner[future.key]]
            for outcome in results:
                done(outcome)
    except BaseException:
        client.cancel(futures)
        raise
    finally:
        if own:
            client.close()
