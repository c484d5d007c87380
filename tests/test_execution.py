"""The execution layer: serial, a local process pool and Dask give the same outcomes in case
order; a failing case is a recorded failure; shared state reaches each worker once; Ctrl-C
(an interrupt in the parent) ends the pool's processes."""
from __future__ import annotations

import multiprocessing
import time

import pytest

from trenchopt.execution import CaseRunner, run_cases

import execution_cases as cases

CASES = [3, 0, -1, 5, 2, -7, 1, 4]


def expected():
    return [None if c < 0 else 2**c for c in CASES]


def values(outcomes):
    return [o.value["value"] if o.ok else None for o in outcomes]


def check_failures(outcomes):
    for case, o in zip(CASES, outcomes):
        assert o.index == CASES.index(case)
        if case < 0:
            assert not o.ok and o.error == f"ValueError: negative case {case}" and "Traceback" in o.traceback


def test_serial_outcomes_in_order_with_failures_recorded():
    seen = []
    outcomes = run_cases(cases.power, CASES, shared=2, workers=1, on_outcome=lambda o: seen.append(o.index))
    assert values(outcomes) == expected()
    assert seen == list(range(len(CASES)))
    check_failures(outcomes)


def test_pool_of_two_equals_serial_and_builds_once_per_worker():
    seen = []
    outcomes = run_cases(cases.power, CASES, shared=2, workers=2, chunksize=1, on_outcome=lambda o: seen.append(o.index))
    assert values(outcomes) == expected()
    assert sorted(seen) == list(range(len(CASES)))
    check_failures(outcomes)
    ok = [o.value for o in outcomes if o.ok]
    pids = {v["pid"] for v in ok}
    assert len(pids) <= 2 and sum(v["fresh"] for v in ok) <= len(pids) < len(ok)  # state kept between cases
    assert multiprocessing.active_children() == []  # the pool is shut down


def test_interrupt_terminates_the_pool():
    def interrupt(outcome):
        raise KeyboardInterrupt

    t0 = time.perf_counter()
    with pytest.raises(KeyboardInterrupt):
        run_cases(cases.slow, list(range(40)), shared=0.2, workers=2, chunksize=1, on_outcome=interrupt)
    assert time.perf_counter() - t0 < 20.0  # not the 4 s the 40 cases would take, plus start-up
    deadline = time.time() + 5
    while multiprocessing.active_children() and time.time() < deadline:
        time.sleep(0.05)
    assert multiprocessing.active_children() == []


def test_a_runner_keeps_one_pool_for_its_runs_and_shuts_it_down(pools_started):
    """Two runs of one CaseRunner (a front's sweep and a round of its refinement): one pool, its
    workers' state built once each over both runs; none of them left after the block."""
    with CaseRunner(2, workers=2) as runner:
        first = runner.run(cases.power, [1, 2, 3, 4], chunksize=1)
        second = runner.run(cases.power, [5, 6, 7, 8], chunksize=1)
        workers = list(pools_started[0]._processes.values())
    assert values(first) + values(second) == [2**c for c in range(1, 9)]
    assert len(pools_started) == 1
    ok = [o.value for o in first + second]
    pids = {v["pid"] for v in ok}
    assert len(pids) <= 2 and sum(v["fresh"] for v in ok) == len(pids)  # state built once per worker
    assert pids <= {p.pid for p in workers} and not any(_running(p.pid) for p in workers)


def test_a_runner_replaces_a_pool_whose_worker_died():
    before = set(multiprocessing.active_children())
    with CaseRunner(None, workers=2) as runner:
        broken = runner.run(cases.dies_on_three, list(range(6)), chunksize=1)
        again = runner.run(cases.dies_on_three, [0, 1, 2], chunksize=1)
    assert not broken[3].ok and "worker process died" in broken[3].error
    assert [o.value for o in again] == [0, 1, 2]
    assert set(multiprocessing.active_children()) <= before


def test_an_interrupted_run_ends_the_runners_pool():
    def interrupt(outcome):
        raise KeyboardInterrupt

    runner = CaseRunner(0.2, workers=2)
    with pytest.raises(KeyboardInterrupt):
        with runner:
            runner.run(cases.slow, [0, 1], chunksize=1)  # the pool is up
            # held: a worker also ends once the run's handle on it is gone (its watch thread)
            processes = list(runner._pool._processes.values())
            runner.run(cases.slow, list(range(40)), chunksize=1, on_outcome=interrupt)
    deadline = time.time() + 5
    while any(_running(p.pid) for p in processes) and time.time() < deadline:
        time.sleep(0.05)
    assert processes and not any(_running(p.pid) for p in processes)


def test_a_failed_run_leaves_another_runners_pool_working():
    """The forkserver forks every pool's workers: a run that fails (here its callback) ends its
    own pool, not the server that another live pool's workers depend on."""
    def fail(outcome):
        raise RuntimeError("a checkpoint that cannot be written")

    import threading

    with CaseRunner(0.1, workers=2) as other:
        other.run(cases.slow, [0, 1], chunksize=1)  # a live pool
        running = []
        thread = threading.Thread(target=lambda: running.extend(other.run(cases.slow, list(range(12)), chunksize=1)))
        thread.start()  # its cases in flight while the other run fails
        with pytest.raises(RuntimeError):
            with CaseRunner(0.05, workers=2) as failing:
                failing.run(cases.slow, list(range(6)), chunksize=1, on_outcome=fail)
        thread.join(timeout=60)
    assert len(running) == 12 and all(o.ok for o in running), [o.error for o in running if not o.ok][:1]


@pytest.fixture(scope="module")
def dask_client():
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            yield client


def test_dask_equals_serial(dask_client):
    outcomes = run_cases(cases.power, CASES, shared=2, scheduler=dask_client, chunksize=2)
    assert values(outcomes) == expected()
    check_failures(outcomes)
    ok = [o.value for o in outcomes if o.ok]
    assert sum(v["fresh"] for v in ok) <= len({v["pid"] for v in ok}) <= 2


def test_dask_by_scheduler_address(dask_client):
    outcomes = run_cases(cases.power, [1, 2], shared=3, scheduler=dask_client.scheduler.address)
    assert values(outcomes) == [3, 9]


def test_help_and_the_execution_layer_import_no_dask():
    import subprocess
    import sys

    code = ("import sys, trenchopt.cli, trenchopt.execution, trenchopt.batch, trenchopt.scenarios; "
            "from trenchopt.cli import main; main(['--help']); "
            "sys.exit(int(any(m in sys.modules for m in ('dask', 'distributed', 'cvxpy'))))")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr


def test_a_worker_that_dies_fails_its_cases_without_crashing_the_run():
    before = set(multiprocessing.active_children())  # a Dask cluster of another test may be up
    outcomes = run_cases(cases.dies_on_three, list(range(6)), shared=None, workers=2, chunksize=1)
    assert len(outcomes) == 6 and all(o is not None for o in outcomes)
    assert not outcomes[3].ok and "worker process died" in outcomes[3].error
    assert all(o.value == i for i, o in enumerate(outcomes) if o.ok)
    assert set(multiprocessing.active_children()) <= before


def test_a_run_killed_by_sigkill_leaves_no_worker_behind(tmp_path):
    """kill -9 of a run with a pool: nothing ends its workers for it (the pool's queues keep
    them waiting forever), so each worker watches the run and exits once it is gone."""
    import signal
    import subprocess
    import sys
    from pathlib import Path

    script = tmp_path / "run.py"
    script.write_text(
        "import sys\n"
        f"sys.path.insert(0, {str(Path(__file__).parent)!r})\n"
        "import execution_cases as cases\n"
        "from trenchopt.execution import run_cases\n"
        "if __name__ == '__main__':\n"
        "    run_cases(cases.slow, list(range(400)), shared=0.05, workers=2, chunksize=1,\n"
        "              on_outcome=lambda o: print(o.value, flush=True))\n")
    run = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    workers = set()
    while len(workers) < 2:  # both workers have answered: their pids
        workers.add(int(run.stdout.readline()))
    run.send_signal(signal.SIGKILL)
    run.wait()
    deadline = time.time() + 10
    alive = workers
    while alive and time.time() < deadline:
        time.sleep(0.1)
        alive = {pid for pid in workers if _running(pid)}
    assert not alive, f"workers {sorted(alive)} outlived the run"


def _running(pid: int) -> bool:
    import os

    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().split()[2] != "Z"  # a zombie has ended
    except FileNotFoundError:
        return False
    except OSError:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return False
        return True
