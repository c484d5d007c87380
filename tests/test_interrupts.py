"""Ctrl-C: a SIGINT at any moment of a sweep stops the run at once (exit 130, one line on
stderr), although CasADi catches interrupts inside Ipopt and inside its function calls; the
checkpoint it leaves resumes to the same front. CasADi's warnings do not reach the terminal."""
from __future__ import annotations

import json
import os
import random
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from trenchopt import interrupts

from sizing_studies import REFERENCE

pytestmark = pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")


def _nlp(n: int, **options):
    """A smooth NLP of n variables that takes Ipopt some tens of iterations."""
    import casadi as ca

    x = ca.SX.sym("x", n)
    f = ca.sum1((x - ca.sin(ca.DM(np.arange(n)))) ** 4) + ca.sum1(ca.exp(x) * ca.cos(x))
    opts = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes", "ipopt.tol": 1e-14, **options}
    return ca.nlpsol("long", "ipopt", {"x": x, "f": f}, opts)


def _sigint_in(seconds: float) -> threading.Timer:
    timer = threading.Timer(seconds, os.kill, (os.getpid(), signal.SIGINT))
    timer.start()
    return timer


def test_casadi_swallows_an_interrupt_inside_ipopt_and_call_solver_raises_it():
    solver = _nlp(3000)
    args = {"x0": np.zeros(3000)}
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        # Python's own handler: CasADi catches the KeyboardInterrupt, the solve merely fails
        for _ in range(8):
            timer = _sigint_in(0.01)
            try:
                solver(**args)
            except KeyboardInterrupt:  # it landed in Python code around the solve: again
                continue
            finally:
                timer.join()
            if solver.stats()["return_status"] == "NonIpopt_Exception_Thrown":
                break
        else:
            pytest.fail("CasADi delivered every interrupt: the premise of trenchopt.interrupts no longer holds")

        # trenchopt's handler: the interrupt surfaces right after the solve returns
        interrupts.watch()
        assert signal.getsignal(signal.SIGINT) is interrupts._on_sigint
        assert interrupts.call_solver(solver, args)[1]["success"]
        for _ in range(8):
            timer = _sigint_in(0.01)
            t0 = time.perf_counter()
            with pytest.raises(KeyboardInterrupt):
                interrupts.call_solver(solver, args)
            elapsed = time.perf_counter() - t0
            timer.join()
            if solver.stats()["return_status"] == "NonIpopt_Exception_Thrown":  # it landed inside Ipopt
                break
        else:
            pytest.fail("the SIGINT never landed inside a solve")
        assert elapsed < 1.0
        assert interrupts._pending is False  # raised once, not again at the next solve
        assert interrupts.call_solver(solver, args)[1]["success"]
    finally:
        signal.signal(signal.SIGINT, previous)


def test_casadi_warnings_go_into_the_statistics_not_the_terminal(capfd):
    import casadi as ca

    x = ca.SX.sym("x", 2)
    nlp = {"x": x, "f": (x[0] - 3) ** 2 + x[1] ** 2, "g": ca.acos(1 - x[0] / 2.5) - 1.0}  # NaN for x0 > 5
    solver = ca.nlpsol("nan", "ipopt", nlp, {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes"})
    sol, stats = interrupts.call_solver(solver, {"x0": [7.0, 0.0], "lbg": -np.inf, "ubg": 0.0})
    out, err = capfd.readouterr()
    assert out == "" and err == ""
    assert stats["return_status"] == "Invalid_Number_Detected"
    assert any("NaN detected" in m for m in stats["messages"])


def test_a_swallowed_interrupt_is_raised_by_the_next_check():
    interrupts._pending = True  # what the handler records when CasADi's frame was interrupted
    with pytest.raises(KeyboardInterrupt):
        interrupts.check()
    interrupts.check()  # once only


@pytest.mark.parametrize("strict", [False, True])
def test_an_interrupt_a_library_catches_is_raised_by_the_next_check_on_the_command_line(monkeypatch, strict,
                                                                                       python_sigint):
    """A real SIGINT whose KeyboardInterrupt a library catches (as matplotlib's import of its 3D
    toolkit does, `except Exception`, once a C extension has turned it into another error):
    within a command-line run (interrupts.strict) the next check raises it; elsewhere (a
    notebook, whose user may catch it on purpose) it is not raised a second time. After the
    run, nothing is pending and the mode is as before: a later solve in the same process is
    not interrupted by the run's Ctrl-C."""
    import contextlib

    monkeypatch.setattr(interrupts, "_pending", False)
    interrupts.watch()
    with interrupts.strict() if strict else contextlib.nullcontext():
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.5)  # delivered here, outside CasADi
        except KeyboardInterrupt:
            pass  # the library's catch
        if strict:
            with pytest.raises(KeyboardInterrupt):
                interrupts.check()
        interrupts.check()  # once only (nothing, where not strict)
        if strict:  # a Ctrl-C that ends the run, reported by the command line
            with pytest.raises(KeyboardInterrupt):
                os.kill(os.getpid(), signal.SIGINT)
                time.sleep(0.5)
    assert not interrupts._strict and not interrupts._pending
    interrupts.check()


def test_a_command_line_run_after_an_interrupted_one_in_the_same_process_is_not_interrupted(monkeypatch, capsys,
                                                                                         python_sigint):
    """trenchopt.cli.main called twice in one process (a notebook, a script): the first run is
    interrupted (exit 130), the second, without a Ctrl-C, runs (exit 0)."""
    from trenchopt import cli

    run = cli.cli.main

    def interrupted(*args, **kwargs):
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.5)
    monkeypatch.setattr(cli.cli, "main", interrupted)
    assert cli.main(["--help"]) == cli.INTERRUPTED
    monkeypatch.setattr(cli.cli, "main", run)
    assert cli.main(["--help"]) == 0
    assert not interrupts._strict and not interrupts._pending


# -- the command line, as a user presses Ctrl-C ------------------------------------------------
def _small_study(tmp_path, points: int = 4):
    """The reference study with its first front only (mass against production), `points` points
    and no refinement (the checkpoint's indices are then the front's points, in order)."""
    text = REFERENCE.read_text().replace("points = 25", f"points = {points}\nrefine = 0")
    text = text[:text.index("# mass against rated drive torque")] + text[text.index("# The paper's own machine"):]
    path = tmp_path / "small.toml"
    path.write_text(text)
    return path


def _front_masses(checkpoint) -> dict[int, float | None]:
    lines = [json.loads(line) for line in checkpoint.read_text().splitlines()]
    return {e["index"]: e["result"]["outputs"].get("mass") for e in lines if "index" in e}


def _default_sigint():  # a shell may start background jobs with SIGINT ignored
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _interrupted_run(cmd, started, delay: float):
    """Start `cmd`, send SIGINT `delay` s after `started()` says it is solving; returns the exit
    code, the seconds from the signal to the exit, and stderr."""
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_default_sigint)
    deadline = time.monotonic() + 60
    while not started() and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.005)
    time.sleep(delay)
    t0 = time.monotonic()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    return proc.returncode, time.monotonic() - t0, err


def _solving(checkpoint, points: int, before: int | None = None):
    """A test that the run has written its own checkpoint (a new file: its header, or the record
    it resumes) and recorded at least `points` points in it."""
    def started():
        try:
            if checkpoint.stat().st_ino == before:
                return False
            return len(_front_masses(checkpoint)) >= points
        except (FileNotFoundError, ValueError):  # not there yet, or a line being written
            return False
    return started


def _moments(rng, count: int, points: int, recorded: int = 0, share: int = 1):
    """`count` moments of a sweep of `points` points (anchors included) that has `recorded` of
    them: after a random number of recorded points, within the first 1/`share` of those left
    but six (the grid's ends are recorded right after the anchors; `share` interrupts still to
    come each find six points to go), and up to 5 ms later (a point of the walk takes 2 to 4 ms
    on the project's machine, the anchors 20 to 60): the sweep is still solving."""
    spread = max(1, (points - 6 - recorded) // share)
    return [(recorded + rng.randrange(spread), rng.uniform(0.0, 0.005)) for _ in range(count)]


@pytest.fixture(scope="module")
def small(tmp_path_factory):
    """The small study and its front computed in one go (the reference for every resume)."""
    from trenchopt.pareto import compute_front
    from trenchopt.study import Study

    path = _small_study(tmp_path_factory.mktemp("small"), points=10)
    study = Study.from_toml(path)
    spec = study.fronts[0]
    front = compute_front(study.with_limits(**spec.limits), spec.objectives, spec.points, progress=False)
    masses = {i: (r.outputs.get("mass") if r.success else None) for i, r in enumerate(front.results)}
    return path, masses


def _assert_same_front(checkpoint, masses):
    got = _front_masses(checkpoint)
    assert set(got) == set(masses)
    for i, m in masses.items():
        assert (got[i] is None) == (m is None), i
        if m is not None:
            assert got[i] == pytest.approx(m, rel=1e-6), i


def _assert_interrupted(code, seconds, err, moment):
    assert code == 130, (moment, code, err)
    assert err.strip().splitlines() == ["trenchopt: interrupted"], (moment, err)
    assert seconds < 1.0, (moment, seconds)


def _pareto(path, out):
    # in this process: points are recorded one by one, the moments below count them (a pool records
    # a segment at a time; Ctrl-C on a pool is tested with batch, tests/test_batch.py)
    return [sys.executable, "-m", "trenchopt.cli", "pareto", str(path), "--out", str(out), "--format", "md",
            "--workers", "1"]


def test_sigint_stops_pareto_at_once_and_the_sweep_resumes_to_the_same_front(small, tmp_path):
    """Three interrupts of one sweep, each followed by --resume; the last resume finishes it."""
    path, masses = small
    out = tmp_path / "out"
    checkpoint = out / "front_mass_vs_vdot" / "checkpoint.jsonl"
    rng = random.Random(7)
    for k in range(3):  # each moment after the points the runs before recorded (a resume reads them back at once)
        before = checkpoint.stat().st_ino if checkpoint.exists() else None
        recorded = len(_front_masses(checkpoint)) if k else 0
        [(points, delay)] = _moments(rng, 1, len(masses), recorded, share=3 - k)
        code, seconds, err = _interrupted_run(_pareto(path, out) + (["--resume"] if k else []),
                                              _solving(checkpoint, points, before), delay)
        _assert_interrupted(code, seconds, err, (points, delay))
    final = subprocess.run(_pareto(path, out) + ["--resume"], capture_output=True, text=True)
    assert final.returncode == 0 and final.stderr == "", final.stderr
    _assert_same_front(checkpoint, masses)
    summary = json.loads((out / "front_mass_vs_vdot" / "pareto.json").read_text())["summary"]
    assert summary["points"] == len(masses) and summary["resumed"] >= 1


@pytest.mark.slow
def test_sigint_at_ten_random_moments(small, tmp_path):
    """Ten runs from scratch, each interrupted at a random moment of its sweep, each resumed."""
    path, masses = small
    for k, moment in enumerate(_moments(random.Random(20171016), 10, len(masses))):
        out = tmp_path / f"out{k}"
        checkpoint = out / "front_mass_vs_vdot" / "checkpoint.jsonl"
        _assert_interrupted(*_interrupted_run(_pareto(path, out), _solving(checkpoint, moment[0]), moment[1]),
                            moment)
        resumed = subprocess.run(_pareto(path, out) + ["--resume"], capture_output=True, text=True)
        assert resumed.returncode == 0, resumed.stderr
        _assert_same_front(checkpoint, masses)


def test_an_interrupt_that_casadi_wraps_in_a_runtime_error_is_an_interrupt():
    """Seen once in ten random SIGINT moments: the handler's KeyboardInterrupt raised inside
    Ipopt's callback comes back as CasADi's RuntimeError naming it; any other error stays one."""
    from trenchopt.interrupts import call_solver

    class Wrapped:
        def __init__(self, message):
            self.message = message

        def __call__(self, **args):
            raise RuntimeError(self.message)

    with pytest.raises(KeyboardInterrupt):
        call_solver(Wrapped("Error in Function::call for 'sizing' [IpoptInterface] at .../casadi/core/"
                            "function.cpp:514:\nKeyboardInterrupt"), {})
    with pytest.raises(RuntimeError, match="something else"):
        call_solver(Wrapped("something else"), {})


def test_an_interrupted_run_ends_in_one_line_though_a_pool_left_a_semaphore(tmp_path):
    """A pool's resource tracker warns at its end of each semaphore still registered, in a
    process of its own that writes to the run's stderr. An interrupted run (os._exit, its
    workers killed mid-case) can leave one: the user still sees one line."""
    code = (
        "import multiprocessing, multiprocessing.util\n"
        "import trenchopt.cli as cli\n"
        "def main():\n"
        "    cli._left = multiprocessing.get_context('forkserver').Lock()  # registered with the tracker\n"
        "    multiprocessing.util._finalizer_registry.clear()  # ... and never unregistered: a leak\n"
        "    print('trenchopt: interrupted', file=__import__('sys').stderr)\n"
        "    return cli.INTERRUPTED\n"
        "cli.main = main\n"
        "cli.entry()\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, cwd=tmp_path)
    # run() waits until every writer of the pipe, the tracker too, has closed it: no wait needed
    assert proc.returncode == 130
    assert proc.stderr.strip().splitlines() == ["trenchopt: interrupted"]


def _forkserver_of(session: int) -> int | None:
    """The pid of the multiprocessing forkserver in process session `session`, if one runs."""
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/cmdline", "rb") as f:
                cmdline = f.read()
            if b"multiprocessing.forkserver import main" in cmdline and os.getsid(int(entry)) == session:
                return int(entry)
        except (OSError, ProcessLookupError):
            continue
    return None


@pytest.mark.skipif(not os.path.isdir("/proc/self"), reason="needs /proc")
def test_ctrl_c_at_the_terminal_while_the_pools_server_imports_the_model(small, tmp_path):
    """Ctrl-C at a terminal reaches every process of the run's group, the forkserver of its
    pool too, which spends about a second importing the model before it forks a worker: a
    KeyboardInterrupt there printed its traceback under "trenchopt: interrupted" (8 to 51
    lines in 3 of 8 runs). The server starts with SIGINT blocked; the run still ends at once."""
    path, _ = small
    for k in range(3):
        proc = subprocess.Popen([sys.executable, "-m", "trenchopt.cli", "pareto", str(path), "--out",
                                 str(tmp_path / f"out{k}"), "--format", "md", "--workers", "2"],
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True,
                                preexec_fn=_default_sigint)
        deadline = time.monotonic() + 60
        while _forkserver_of(proc.pid) is None and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.002)
        time.sleep(0.1 * k)  # within its import (about 1 s)
        t0 = time.monotonic()
        os.killpg(proc.pid, signal.SIGINT)
        code = proc.wait(timeout=60)
        seconds = time.monotonic() - t0
        _, err = proc.communicate(timeout=30)  # until every writer is gone: the server and its workers too
        _assert_interrupted(code, seconds, err, k)
