"""A CasADi function (an Ipopt solver, a reading of the model) called through CasADi's buffer interface.

Called with numpy arrays, a CasADi function converts every argument to a CasADi matrix and every
result back: on the reference study that is about 0.3 ms of a 2.5 ms Ipopt solve, more than
Ipopt spends in the model's own functions, and 58 of the 60 us a reading of the model's rows
takes (2.5 us through the buffer). Through the buffer interface the function reads its
arguments from numpy arrays it holds and writes its results into numpy arrays, in place.

One instance holds one evaluation's memory: it is not for two threads at once (each thread
builds its own NLP: see ``sizing.problem.built``). That memory keeps counting its functions'
calls and times (``n_call_*``, ``t_wall_*``, ``t_proc_*``) across evaluations, where a plain
call starts them afresh: ``stats()`` gives them for the last call alone, as a plain call would.
"""
from __future__ import annotations

import casadi as ca
import numpy as np


class BufferedFunction:
    """``f(**args)`` as a CasADi function call returns it (a dict of its results, here numpy
    copies), and ``f.stats()``; an argument left out takes the function's default value."""

    def __init__(self, function: ca.Function):
        n_in, n_out = function.n_in(), function.n_out()
        if not all(function.sparsity_in(i).is_dense() for i in range(n_in)) or \
                not all(function.sparsity_out(i).is_dense() for i in range(n_out)):
            raise ValueError(f"{function.name()}: the buffer interface here takes dense arguments only")
        self.function = function
        self._defaults = {function.name_in(i): function.default_in(i) for i in range(n_in)}
        self._args = {function.name_in(i): np.zeros(function.numel_in(i)) for i in range(n_in)}
        self._results = {function.name_out(i): np.zeros(function.numel_out(i)) for i in range(n_out)}
        self._buffer, self._call = function.buffer()
        self._totals: dict[str, float] = {}  # the memory's running counts and times
        self._stats: dict = {}
        for i, a in enumerate(self._args.values()):
            self._buffer.set_arg(i, memoryview(a))
        for i, r in enumerate(self._results.values()):
            self._buffer.set_res(i, memoryview(r))

    def __call__(self, **args) -> dict[str, np.ndarray]:
        unknown = set(args) - set(self._args)
        if unknown:
            raise TypeError(f"{self.function.name()}: no argument {sorted(unknown)[0]!r}")
        for name, a in self._args.items():
            a[:] = np.ravel(args[name]) if name in args else self._defaults[name]
        self._stats = {}  # until this call has returned (a Ctrl-C inside it, say)
        try:
            self._call()
        except BaseException:
            self._per_call()  # the memory counted this call too: not the next one's
            raise
        self._stats = self._per_call()
        return {name: r.copy() for name, r in self._results.items()}

    def values(self, *args) -> tuple[np.ndarray, ...]:
        """The results (flat copies, column-major as CasADi stores a matrix) for every argument
        given in order: a plain function's evaluation, without the statistics of ``__call__``."""
        if len(args) != len(self._args):
            raise TypeError(f"{self.function.name()}: {len(self._args)} arguments, {len(args)} given")
        for k, (a, arg) in enumerate(zip(self._args.values(), args)):
            if np.size(arg) != a.size:
                raise ValueError(f"{self.function.name()}: argument {k} has {np.size(arg)} entries, expected {a.size}")
            a[:] = np.ravel(arg)
        self._call()
        return tuple(r.copy() for r in self._results.values())

    def _per_call(self) -> dict:
        """The memory's statistics, its running counts and times as the last call's alone."""
        stats = dict(self._buffer.stats())
        for key, value in stats.items():
            if key.startswith(_RUNNING) and isinstance(value, (int, float)):
                stats[key] = value - self._totals.get(key, 0)
                self._totals[key] = value
        return stats

    def stats(self) -> dict:
        """The statistics of the last call (Ipopt's return status, iterations, and the calls
        and times of the NLP's functions in that call)."""
        return dict(self._stats)


_RUNNING = ("n_call_", "t_wall_", "t_proc_")  # statistics the buffer's memory accumulates
