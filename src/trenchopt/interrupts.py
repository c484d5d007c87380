"""Ctrl-C through CasADi's compiled code, and CasADi's messages kept off the terminal.

CasADi looks for a pending SIGINT inside its compiled code (Ipopt's callbacks, function
evaluations). When it finds one it runs Python's handler, catches the KeyboardInterrupt that
raises and ends the call: Ipopt returns 'NonIpopt_Exception_Thrown' after printing
``WARNING("KeyboardInterruptException")``, a plain function evaluation returns as if nothing
happened. The interrupt is gone and a sweep records a failed point and goes on. Here:

- ``watch()`` puts a SIGINT handler in place of Python's default one that behaves like it
  (raises KeyboardInterrupt) and also remembers an interrupt that landed while CasADi's code ran
  (the Python frame it interrupts is CasADi's wrapper), where CasADi may swallow it.
- ``call_solver(solver, args)`` runs one solve with CasADi's output captured (CasADi writes
  through Python's ``sys.stdout``/``sys.stderr``; its lines go into the statistics as
  ``messages``) and raises KeyboardInterrupt right after the solve returns if an interrupt came
  meanwhile, or came earlier and was swallowed.
- ``check()`` raises KeyboardInterrupt for an interrupt CasADi swallowed; call it before work
  is recorded (a checkpoint entry, a report).

A SIGINT that Python itself delivers (outside CasADi) raises as always and is not remembered, so
a notebook user who catches it is not interrupted a second time; the command line (``strict()``)
remembers every one, so that one a library caught is raised by the next check all the same. The
handler goes in only on the main thread and only over Python's default handler (an ignored
SIGINT stays ignored).
"""
from __future__ import annotations

import contextlib
import io
import os
import signal
import sys
import threading
from collections.abc import Mapping

_pending = False  # an interrupt landed inside CasADi and may have been swallowed there
_INTERRUPTED = "NonIpopt_Exception_Thrown"


def _in_casadi(frame) -> bool:
    module = sys.modules.get("casadi")
    if frame is None or module is None or not getattr(module, "__file__", None):
        return False
    return frame.f_code.co_filename.startswith(os.path.dirname(module.__file__) + os.sep)


_received = False  # a SIGINT arrived in this process (whatever became of its KeyboardInterrupt)
_strict = False  # every SIGINT is remembered, wherever it landed (strict)


def received() -> bool:
    """True once a SIGINT has arrived: an error raised after it (a KeyboardInterrupt that a C
    extension turned into a RuntimeError or SystemError on its way out) is the interrupt."""
    return _received


def _on_sigint(signum, frame):
    global _pending, _received
    _received = True
    if _strict or _in_casadi(frame):
        _pending = True
    signal.default_int_handler(signum, frame)


def watch() -> None:
    """Install the SIGINT handler (idempotent; see the module's notes)."""
    if threading.current_thread() is not threading.main_thread():
        return
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:
        signal.signal(signal.SIGINT, _on_sigint)


@contextlib.contextmanager
def strict():
    """Within it, remember every SIGINT until ``check`` raises it, not only those that land in
    CasADi (a command-line run, where a Ctrl-C always ends the run): a KeyboardInterrupt that a
    library catches stops the run at the next check instead of being lost. matplotlib imports
    its 3D toolkit inside ``except Exception``, and a Ctrl-C there, which a C extension had
    turned into another error on its way out, left one warning on stderr and a run that went on
    to exit 0 (1 of 28 random Ctrl-Cs in one session). On leaving, the mode is as it was and
    nothing is pending: the run's interrupts were its own (a later run in the same process, or a
    notebook's solve after ``trenchopt.cli.main``, is not interrupted by them)."""
    global _strict, _pending
    before, _strict = _strict, True
    try:
        yield
    finally:
        _strict, _pending = before, False


def check() -> None:
    """Raise KeyboardInterrupt if an interrupt was swallowed by CasADi since the last check."""
    global _pending
    if _pending:
        _pending = False
        raise KeyboardInterrupt


def call_solver(solver, args: Mapping) -> tuple[dict, dict]:
    """``solver(**args)`` and its statistics (with ``messages``: CasADi's lines, if it printed
    any); KeyboardInterrupt if the run was interrupted before or during the solve."""
    global _pending
    watch()
    check()
    out = io.StringIO()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
            sol = solver(**args)
    except KeyboardInterrupt:
        _pending = False  # delivered after all
        raise
    except RuntimeError as err:  # the interrupt raised inside Ipopt's callback, wrapped by CasADi
        if "KeyboardInterrupt" not in str(err):
            raise
        _pending = False
        raise KeyboardInterrupt from None
    stats = dict(solver.stats())
    messages = out.getvalue().splitlines()
    if messages:
        stats["messages"] = messages
    if stats.get("return_status") == _INTERRUPTED and any("KeyboardInterrupt" in m for m in messages):
        _pending = True  # a handler other than ours ran (another thread's solve, a custom handler)
    check()
    return sol, stats
