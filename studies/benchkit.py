"""What the benchmark scripts beside this file share (bench_sizing.py, bench_pareto.py).

Not a test and not part of trenchopt: timing with wall and CPU time, a probe of how busy the
machine is, time formatting, the closing machine/problems lines, and the study's sizing problem
on numpy (trenchopt.model.evaluate on numpy floats or arrays, the rows scaled as in SizingProblem).
The scripts run as ``python studies/bench_x.py`` and import this module as a sibling.
"""
from __future__ import annotations

import math
import os
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np

from trenchopt.model import evaluate
from trenchopt.sizing.problem import SizingProblem, objective_expression


# -- timing ----------------------------------------------------------------------------------
def clock():
    return time.perf_counter(), time.process_time()


def since(t):
    return time.perf_counter() - t[0], time.process_time() - t[1]


@dataclass
class Timing:
    """Wall and CPU times of the repeats of one case; `target` (seconds) is judged on a median."""

    name: str = ""
    target: float | None = None
    wall: list = field(default_factory=list)
    cpu: list = field(default_factory=list)
    note: str = ""

    def add(self, wall: float, cpu: float) -> None:
        self.wall.append(wall)
        self.cpu.append(cpu)

    def run(self, fn, *args, **kwargs):
        """fn(*args, **kwargs), timed as one more repeat; returns its result."""
        t = clock()
        out = fn(*args, **kwargs)
        self.add(*since(t))
        return out

    @property
    def median(self) -> float:
        return float(np.median(self.wall))

    @property
    def iqr(self) -> float:
        q25, q75 = np.percentile(self.wall, [25, 75])
        return float(q75 - q25)

    @property
    def cpu_median(self) -> float:
        return float(np.median(self.cpu))

    def ratio(self, other: "Timing", cpu: bool = False) -> float:
        """The median over the repeats of this case's time / `other`'s, repeat by repeat: the two
        timed in turn, so that a drift of the machine's speed between them cancels."""
        mine, theirs = (self.cpu, other.cpu) if cpu else (self.wall, other.wall)
        if len(mine) != len(theirs):
            raise ValueError("paired ratio: the two cases have different numbers of repeats")
        return float(np.median(np.array(mine) / np.array(theirs)))

    def spread(self) -> str:
        return f"{min(self.wall):.3f}-{max(self.wall):.3f} s" if len(self.wall) > 1 else "-"

    def verdict(self, cpu: bool = False) -> str:
        if self.target is None:
            return "-"
        return "pass" if (self.cpu_median if cpu else self.median) <= self.target else "FAIL"


def fmt(seconds: float, ms_digits: int = 2, micro: bool = True) -> str:
    """A duration: '-' if not finite, 'N us' below 1 ms (if `micro`), ms below 1 s, else s."""
    if not math.isfinite(seconds):
        return "-"
    if micro and seconds < 1e-3:
        return f"{seconds * 1e6:.0f} us"
    if seconds < 1.0:
        return f"{seconds * 1e3:.{ms_digits}f} ms"
    return f"{seconds:.3f} s"


# -- the machine -------------------------------------------------------------------------------
def contention(repeat: int = 7) -> float:
    """Median wall/CPU ratio of a pure-Python busy loop: ~1 on an idle machine; above 1 the
    process is waiting for a CPU, and every wall time here is inflated by about that factor."""
    ratios = []
    for _ in range(repeat):
        t = clock()
        s = 0
        for i in range(50_000):
            s += i * i
        wall, cpu = since(t)
        ratios.append(wall / max(cpu, 1e-9))
    return float(np.median(ratios))


@dataclass
class Machine:
    """How busy the machine is at one moment: 1-minute load average and contention()."""

    load: float
    busy: float

    @classmethod
    def now(cls) -> Machine:
        load = os.getloadavg()[0]
        return cls(load, contention())


def start_line(script: str, study: Path, machine: Machine) -> str:
    return (f"{script}: {study.name}; python {sys.version.split()[0]}; {os.cpu_count()} CPUs; "
            f"load average {machine.load:.2f} at start")


def footer(start: Machine, end: Machine, t_start: float, problems: Sequence[str], *,
           detail: str = "", busy_why: str = "") -> None:
    """The closing lines: load and contention at start and end, total time (since perf_counter
    t_start; `detail` goes before it), a note if the machine was busy, then the problems."""
    ncpu = os.cpu_count() or 1
    detail = f"; {detail}" if detail else ""
    print(f"load average {start.load:.2f} -> {end.load:.2f} on {ncpu} CPUs; wall/CPU of a busy loop "
          f"{start.busy:.2f} -> {end.busy:.2f}{detail}; total {time.perf_counter() - t_start:.1f} s")
    if max(start.load, end.load) > 0.75 * ncpu or max(start.busy, end.busy) > 1.2:
        print(f"note: the machine was busy{busy_why}: wall medians are inflated, CPU medians are the "
              "steadier figure")
    if problems:
        print("\nproblems:")
        for p in dict.fromkeys(problems):
            print(f"  - {p}")


# -- the sizing problem on numpy -----------------------------------------------------------------
class NumpySizing:
    """A SizingProblem's study on numpy, by trenchopt.model.evaluate: variables in var_names
    (= study.variables) order; rows g_i = row.violation / row_scale <= 0 (every enabled row).

    Population at once: evaluate(X), X (pop, n_var) in SI -> (F, G), F the `objectives`
    ('-x' maximises x). One point, for scipy: the NLP's scaled vector z at the integers `fixed`
    (as SizingProblem.bounds(fixed)); the free variables x (lb < ub), mass / objective_scale."""

    def __init__(self, problem: SizingProblem, objectives: Sequence[str] = ("mass",),
                 fixed: Mapping[str, float] | None = None):
        study = problem.study
        self.problem = problem
        self.study = study
        self.objectives = tuple(objectives)
        self.names = list(problem.var_names)
        self.lower = np.array([v.lower for v in study.variables.values()])
        self.upper = np.array([v.upper for v in study.variables.values()])
        self.integer = np.array([v.integer for v in study.variables.values()])
        self.rows = problem.rows
        self.row_scale = np.asarray(problem.row_scale, dtype=float)
        self.params = {k: float(v) for k, v in zip(problem.param_names, problem.p0)}
        # one point, scaled as in the NLP, at `fixed`
        nv = len(problem.var_names)  # the study's variables (the NLP's exit angles follow them; numpy needs none)
        lbz, ubz = problem.bounds(fixed)
        self.lbz, self.ubz = lbz[:nv], ubz[:nv]
        self.free = np.flatnonzero(self.lbz < self.ubz)
        self.base = np.clip(problem.z0[:nv], self.lbz, self.ubz)  # the fixed entries come from here
        self.bounds = list(zip(self.lbz[self.free], self.ubz[self.free]))
        self.i_mass = problem.index("mass")
        self.n_model = 0  # model evaluations by g() (one per constraint call)

    def namespace(self, values: Mapping) -> dict:
        """The model's namespace at variable values (floats, or arrays of a population)."""
        ns = dict(self.params)
        ns.update(values)
        ns.update(evaluate(ns, self.study.law, "mass_model"))
        return ns

    # -- a population ----------------------------------------------------------------------
    def evaluate(self, X: np.ndarray):
        X = np.atleast_2d(np.asarray(X, dtype=float))
        npop = X.shape[0]
        with np.errstate(all="ignore"):
            ns = self.namespace({k: X[:, i] for i, k in enumerate(self.names)})
            F = np.column_stack([np.broadcast_to(objective_expression(k, ns), (npop,))
                                 for k in self.objectives]).astype(float)
            G = np.column_stack([np.broadcast_to(r.violation(ns), (npop,)) for r in self.rows]).astype(float)
            G = G / self.row_scale
        G[~np.isfinite(G)] = 1e6  # a NaN design (outside the model's domain) is infeasible
        F[~np.isfinite(F)] = 1e12
        return F, G

    # -- one point, scaled (the NLP's z) -------------------------------------------------------
    def full(self, x: np.ndarray) -> np.ndarray:
        z = self.base.copy()
        z[self.free] = x
        return z

    def reduce(self, z: np.ndarray) -> np.ndarray:
        return np.asarray(z[: len(self.names)])[self.free].copy()

    def namespace_z(self, z: np.ndarray) -> dict:
        p = self.problem
        return self.namespace({k: float(z[i] * p.scale[i]) for i, k in enumerate(p.var_names)})

    def g(self, z: np.ndarray) -> np.ndarray:
        """Scaled rows at full scaled vector z (<= 0 feasible)."""
        self.n_model += 1
        ns = self.namespace_z(z)
        return np.array([float(r.violation(ns)) for r in self.rows]) / self.problem.row_scale

    def mass(self, z: np.ndarray) -> float:
        return float(z[self.i_mass] * self.problem.scale[self.i_mass])

    @cached_property
    def mass_scale(self) -> float:
        return self.problem.objective_scale[self.problem.objectives.index("mass")]

    # scipy's callables, on the free variables
    def objective(self, x: np.ndarray) -> float:
        return self.full(x)[self.i_mass] * self.problem.scale[self.i_mass] / self.mass_scale

    def ineq(self, x: np.ndarray) -> np.ndarray:
        return -self.g(self.full(x))  # SLSQP: fun(x) >= 0

    def violations(self, z: np.ndarray) -> tuple[float, float]:
        """(largest scaled row violation, largest scaled bound violation) at full z."""
        n = self.n_model
        row = float(max(np.max(self.g(z)), 0.0))
        self.n_model = n
        nv = len(self.names)
        bound = float(max(np.max(self.lbz - z[:nv]), np.max(z[:nv] - self.ubz), 0.0))
        return row, bound
