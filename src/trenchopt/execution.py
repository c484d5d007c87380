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
  ``spawn`` (never ``fork`` of this process: CasADi, BLAS and Dask threads do not survive a
  fork; the forkserver has imported the case function's module and run nothing else). A
  :class:`CaseRunner` keeps its pool for several runs.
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

import contextlib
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
_LIVE_POOLS: set = set()  # this process's CaseRunner pools not yet shut down or ended
_POOLS_LOCK = threading.Lock()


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
    with CaseRunner(shared, workers=workers, scheduler=scheduler) as runner:
        return runner.run(fn, cases, chunksize=chunksize, on_outcome=on_outcome)


class CaseRunner:
    """``run_cases`` for several runs in turn with the same `shared`, on one backend: a pool
    (or a Dask client) started at the first run that needs it and kept for the next, until
    ``close`` (a ``with`` block). A front's sweep and each of its rounds of refinement are
    runs of their own; a pool for each cost 1.1 to 1.7 s to start (its workers import the
    model and build its NLP), five of them for the reference study's production front on two
    cores: 7.0 s against 2.8 s on one. A run that is interrupted or fails in this process
    ends the pool; a pool whose worker died is replaced at the next run."""

    def __init__(self, shared: Any = None, *, workers: int | None = None, scheduler: Any = None):
        if workers is not None and workers < 1:
            raise ValueError(f"workers={workers}: need at least 1")
        self.shared, self.scheduler = shared, scheduler
        self.workers = workers or default_workers()
        self._pool = None  # the local pool, once a run has needed one
        self._client = None  # the Dask client and the scattered `shared`, likewise
        self._own_client, self._data = False, None

    def __enter__(self) -> CaseRunner:
        return self

    def __exit__(self, kind, value, tb) -> None:
        if kind is None:
            self.close()
        else:
            self._end(interrupted=issubclass(kind, KeyboardInterrupt))

    def run(self, fn: Callable[[Any, Any], Any], cases: Sequence, *, chunksize: int | None = None,
            on_outcome: Callable[[Outcome], None] | None = None) -> list[Outcome]:
        """``fn(self.shared, case)`` for every case, as Outcomes in case order (``run_cases``)."""
        cases = list(cases)
        chunk = chunksize or max(1, min(64, math.ceil(len(cases) / (8 * self.workers))))
        chunks = [list(range(i, min(i + chunk, len(cases)))) for i in range(0, len(cases), chunk)]
        outcomes: list[Outcome | None] = [None] * len(cases)

        def done(outcome: Outcome) -> None:
            outcomes[outcome.index] = outcome
            if on_outcome is not None:
                on_outcome(outcome)

        try:
            if self.scheduler is not None:
                self._run_dask(fn, cases, chunks, done)
            elif self.in_process(len(cases)):
                _run_serial(fn, cases, self.shared, done)
            else:
                self._run_pool(fn, cases, chunks, done)
        except BaseException as err:
            self._end(interrupted=isinstance(err, KeyboardInterrupt))
            raise
        return outcomes  # type: ignore[return-value]

    def in_process(self, n_cases: int) -> bool:
        """A run of `n_cases` goes serially in this process: one worker, or one case, no Dask."""
        return serial(self.workers, self.scheduler, n_cases)

    def close(self) -> None:
        """Shut the pool down (its workers finish nothing more: every run has returned)."""
        if self._pool is not None:
            self._pool.shutdown(wait=True)
            self._let_go()
        self._close_client()

    def _end(self, interrupted: bool = False) -> None:
        """End the pool's processes now and cancel Dask's work (Ctrl-C, or a failing callback).
        Interrupted, with no other pool of this process live: the forkserver too, with the
        forks it has not made yet (see _stop_server)."""
        if self._pool is not None:
            _terminate(self._pool)  # first: once the server is gone, its workers look ended
            last = self._let_go()
            if interrupted and last:
                _stop_server()
        self._close_client()

    def _let_go(self) -> bool:
        """Forget the pool; True where it was this process's last live one."""
        with _POOLS_LOCK:
            _LIVE_POOLS.discard(self._pool)
            self._pool = None
            return not _LIVE_POOLS

    def _run_pool(self, fn, cases, chunks, done) -> None:
        from concurrent.futures import ProcessPoolExecutor, as_completed
        from concurrent.futures.process import BrokenProcessPool

        if self._pool is not None and getattr(self._pool, "_broken", False):
            self._end()  # a worker died in the run before: a new pool
        if self._pool is None:
            self._pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=_context(fn.__module__),
                                             initializer=_initialise, initargs=(self.shared,))
            with _POOLS_LOCK:
                _LIVE_POOLS.add(self._pool)
        pending = {self._pool.submit(_pool_chunk, fn, [(i, cases[i]) for i in chunk]): chunk for chunk in chunks}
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

    def _run_dask(self, fn, cases, chunks, done) -> None:
        from distributed import Client, as_completed

        if self._client is None:
            own = not isinstance(self.scheduler, Client)
            try:
                client = Client(self.scheduler) if own else self.scheduler
            except (OSError, TimeoutError, ValueError, TypeError) as err:
                raise InputError(f"--scheduler {self.scheduler!r}: no Dask scheduler answers there ({err}); give "
                                 "the address of a running one, e.g. tcp://10.0.0.5:8786, or leave it out for "
                                 "this machine's cores") from None
            self._client, self._own_client = client, own
            self._data = None if self.shared is None else client.scatter(self.shared, broadcast=True, hash=False)
        client = self._client
        futures = [client.submit(_call_chunk, fn, self._data, [(i, cases[i]) for i in chunk], pure=False)
                   for chunk in chunks]
        owner = {f.key: chunk for f, chunk in zip(futures, chunks)}
        try:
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

    def _close_client(self) -> None:
        if self._client is not None and self._own_client:
            self._client.close()
        self._client, self._data = None, None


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


# what a pool's server imports before its first fork: the sizing NLP, Ipopt and the compiled
# Newton kernels, which every case function of this package needs, and scipy.optimize, which
# the first-order check imports at its first call (0.37 s, in each worker of each pool before)
PRELOAD = ("trenchopt.sizing.solve", "scipy.optimize")


def start_server(fn: Callable, workers: int | None = None, scheduler: Any = None) -> None:
    """Start the server that forks a local pool's workers for runs of `fn` now, where they would
    use one (several workers, no Dask): its import of the model's modules (about 1 s) then goes
    on beside this process's own work until its first pool (a front's anchors and skeleton)."""
    if scheduler is None and _pools(workers or default_workers()):
        _context(fn.__module__)


def serial(workers: int | None = None, scheduler: Any = None, n_cases: int = 2) -> bool:
    """A run of `n_cases` on `workers` (default: every core) and `scheduler` goes serially in
    this process (one worker, or one case, no Dask): the process that does its solves."""
    return scheduler is None and not _pools(workers or default_workers(), n_cases)


def _pools(workers: int, n_cases: int = 2) -> bool:
    """A local run of `n_cases` on `workers` goes to a pool (more than one of each)."""
    return workers > 1 and n_cases > 1


def _context(preload: str):
    """The pool's start method, ready: forkserver, its server importing PRELOAD and `preload`
    (the case function's module) before it forks the first worker, else spawn. Every worker of
    this process's pools is then a fork of a process that has the model's modules loaded and
    has run nothing else, where each would import them itself (0.7 to 1 s a pool on two
    cores: 1.7-2.2 s instead of 2.6-3.2 s for each of the reference study's two fronts on two
    workers). The server starts once per process, at its first pool (a later pool's case
    module, if another, is imported by its workers), with SIGINT blocked, as multiprocessing
    starts its resource tracker: a Ctrl-C at the terminal, which reaches every process of the
    run, neither stops its import with a traceback nor reaches the workers it forks (they
    leave it to this process, as ``_initialise`` says)."""
    import multiprocessing
    import multiprocessing.forkserver
    import multiprocessing.resource_tracker

    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload([*PRELOAD, preload])
    # the server inherits this thread's signal mask; the resource tracker's start, which the
    # server's would begin with, unblocks SIGINT after its own (so it goes first)
    multiprocessing.resource_tracker.ensure_running()
    blocked = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
    try:
        multiprocessing.forkserver.ensure_running()
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, blocked)  # a Ctrl-C meanwhile is delivered now
    return context


def _stop_server() -> None:
    """Stop the forkserver at once, with the forks it has not made yet (a pool ended by Ctrl-C
    while the server still imports: a worker forked after this process had let go of the pool
    would print a traceback). Only where no pool of this process is live: their workers are
    the server's, and its end would break them. multiprocessing starts a new one for the next
    pool."""
    import multiprocessing.forkserver

    server = getattr(multiprocessing.forkserver, "_forkserver", None)
    pid = getattr(server, "_forkserver_pid", None)
    if pid is None or not hasattr(server, "_stop"):  # not started, or not the server this was written for
        return
    with contextlib.suppress(OSError):  # gone already
        os.kill(pid, signal.SIGKILL)
    with contextlib.suppress(OSError):  # reaped by someone else (ChildProcessError)
        server._stop()


def _terminate(pool) -> None:
    """Cancel what is queued and end the pool's processes now (Ctrl-C, or a failing callback)."""
    processes = list(getattr(pool, "_processes", {}).values())  # the executor has no public kill
    pool.shutdown(wait=False, cancel_futures=True)
    for p in processes:
        if p.is_alive():
            p.terminate()
    for p in processes:
        p.join(timeout=5)
