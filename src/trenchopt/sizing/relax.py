"""When no design meets the requirement: the elastic solve (a slack on every constraint, the
least total relaxation over the integer choices), what each violated constraint needs, and the
cures, each checked before it is stated.

A cure is a set of changes to the study (a parameter or limit re-set, or a variable's bound
raised), as ``{"C_T": 0.1299}`` or ``{"M_b_max": 1.011e6, "mass.upper": 1.039e6}`` in SI;
:func:`apply_cure` applies one. A cure moves one lever (the row's limit parameter, or ballast
for the rows that weight feeds) until the row holds at the least-relaxation design, and raises
whatever that move pushes past its limit (the ballast limit, the mass variable's upper bound),
naming it. It is offered only when every value it needs lies in the quantity's valid range, and
only when the cured design passes every row (or, failing that, a re-solve of the cured study
finds a feasible integer design). The stated numbers are rounded away from the threshold, so
the cure as printed cures.
"""
from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..quantities import quantity
from ..units import from_display, to_display
from .integer import IntegerOptimum, branch_and_bound, enumerate_integers
from .problem import FEASIBLE_SLACK, NLPSolution, SizingProblem
from .result import Relaxation, SizingResult

HOLDS = 1e-7  # a row whose scaled violation is below this holds at a cured design
DIGITS = 4  # significant digits of a stated cure (rounded away from the threshold)
# Levers other than a row's own limit parameter: ballast (the mass) adds weight, and so
# drawbar pull and the tracks' normal load.
EXTRA_LEVERS = {"drawbar_pull": ("mass",), "ground_contact": ("mass",)}


@dataclass(frozen=True)
class _Move:
    """One lever moved so that its target rows hold: `key` is a parameter name or NAME.upper /
    NAME.lower; `value` the stated (rounded) value, `threshold` the exact one."""

    key: str
    value: float
    threshold: float
    now: float


def elastic_search(problem: SizingProblem, method: str, eps=None) -> IntegerOptimum:
    """The least total (scaled) relaxation of the rows over the integer choices."""
    search = branch_and_bound if method == "branch_and_bound" else enumerate_integers
    return search(problem, {}, eps=eps, elastic=True)


def needs_no_relaxation(problem: SizingProblem, sol) -> bool:
    return sol is not None and not problem.needs_relaxation(sol)


def is_feasible(problem: SizingProblem, elastic: IntegerOptimum) -> bool:
    """The elastic search found a point that needs no relaxation: the study is feasible."""
    return needs_no_relaxation(problem, elastic.solution)


def feasible_choices(problem: SizingProblem, elastic: IntegerOptimum) -> dict:
    """The integer choices at which an (exhaustive) elastic search found a feasible point."""
    return {c: s for c, s in elastic.evaluated.items() if needs_no_relaxation(problem, s)}


def diagnose(problem: SizingProblem, study, method: str, solver: dict, failed: IntegerOptimum,
             elastic: IntegerOptimum | None = None) -> SizingResult:
    """A result with status "infeasible" and the least relaxation, or "solver_failure".
    `elastic`: the elastic search already run (its solves are in `solver`), else it is run here."""
    search = branch_and_bound if method == "branch_and_bound" else enumerate_integers
    if elastic is None:
        elastic = elastic_search(problem, method)
        solver = {**solver, "nodes": solver["nodes"] + elastic.nodes, "statuses": dict(solver.get("statuses", {}))}
        elastic.add_to(solver)
    solver = {**solver, "elastic_statuses": dict(elastic.statuses)}
    base = dict(study=study.name, study_hash=study.hash, law=study.law, objective=study.objective,
                success=False, objective_values={}, constraints=(), solver=solver)
    statuses = ", ".join(f"{k} x{v}" for k, v in failed.statuses.items())
    if elastic.solution is None:
        return SizingResult(status="solver_failure", design={}, outputs={},
                            notes=(f"Ipopt failed on every integer choice ({statuses}), "
                                   "and on the elastic problem too",), **base)
    sol = elastic.solution
    slacks = problem.slacks(sol)
    if needs_no_relaxation(problem, sol):
        return SizingResult(status="solver_failure", design={}, outputs={},
                            notes=(f"the study is feasible (the elastic solve needs no relaxation) but Ipopt "
                                   f"failed to solve it ({statuses})",), **base)
    violated = [i for i, s in enumerate(slacks) if s > FEASIBLE_SLACK * problem.row_scale[i]]
    doctor = _Doctor(problem, study, search)
    relaxations, alone = [], None
    for i in violated:  # can this constraint alone be relaxed into feasibility, and by how much?
        single = search(problem, {}, elastic=[i])
        single.add_to(solver)
        if single.solution is not None:
            alone = alone or single.solution
            relaxations.append(doctor.alone(single.solution, i))
    if not relaxations:  # only together: report the combined least relaxation
        relaxations = doctor.together(sol, violated)
    for found in doctor.searches:
        found.add_to(solver)
    shown = alone or sol
    outputs = problem.design(shown.z)
    return SizingResult(status="infeasible", design={k: outputs[k] for k in problem.var_names}, outputs=outputs,
                        diagnosis=tuple(relaxations),
                        notes=(f"no integer choice is feasible ({statuses}); the design shown is the "
                               "least-relaxation (elastic) design",), **base)


def apply_cure(study, cure: Mapping[str, float]):
    """The study with a cure's changes applied: NAME re-sets a parameter or limit, NAME.upper /
    NAME.lower a variable's bound (SI values)."""
    for key, value in cure.items():
        name, _, side = key.partition(".")
        if side:
            v = study.variables[name]
            lower, upper = (value, v.upper) if side == "lower" else (v.lower, value)
            start = v.start if v.start is not None and lower <= v.start <= upper else None
            study = study.free(name, lower, upper, start)
        else:
            study = study.fix(name, value)
    return study


class _Doctor:
    """The cures of the violated rows at one least-relaxation design."""

    def __init__(self, problem: SizingProblem, study, search):
        self.problem, self.study, self.search = problem, study, search
        self.searches: list = []  # the searches it ran (their solves count in the result)

    # -- the relaxations ----------------------------------------------------------------------
    def alone(self, sol: NLPSolution, i: int) -> Relaxation:
        """Row i relaxed alone at `sol`: each of its levers that cures the study by itself."""
        return self._relaxations(sol, [i])[0]

    def together(self, sol: NLPSolution, rows: Sequence[int]) -> list[Relaxation]:
        """The rows relaxed together at `sol`: each row's need, and the combined cures (one lever
        per row, every combination of the levers in range), attached to each of them."""
        return self._relaxations(sol, list(rows))

    def _relaxations(self, sol: NLPSolution, rows: list[int]) -> list[Relaxation]:
        problem = self.problem
        # within the variables' bounds (Ipopt relaxes them by its bound_relax_factor, 1e-8)
        z, p = np.clip(sol.z[: problem.n_vars], problem.lbz, problem.ubz), problem.p0.copy()
        slacks = problem.slacks(sol)
        levers, texts, needed, own = {}, {}, {}, {}
        for i in rows:
            row = problem.rows[i]
            levers[i], texts[i], needed[i], own[i] = [], [], math.nan, []
            for lever in (row.limit_param, *EXTRA_LEVERS.get(row.name, ())):
                if lever not in problem.param_names and lever not in problem.var_names:
                    continue
                move = self._move(z, p, [i], lever)
                if move is None:
                    continue
                if lever == row.limit_param:
                    needed[i] = move.threshold
                if not quantity(lever).contains(move.value):
                    texts[i].append((False, f"{_lever_name(lever)} cannot cure it within its valid range "
                                            f"({quantity(lever).range_text()})"))
                    continue
                levers[i].append(lever)
                if len(rows) == 1:
                    cure = self._cure(z, p, {lever: [i]})
                    if cure is None:
                        texts[i].append((False, f"{_lever_name(lever)} alone does not cure it (the cured design "
                                                "fails another constraint, and a re-solve finds none)"))
                        continue
                    own[i].append((cure[0], cure[2]))
                    blockers = cure[1]
                else:
                    blockers = self._blockers(z, p, {lever: [i]}, check=False) or []
                texts[i].append((True, _move_text(lever, move) + _blockers_text(blockers)))
        combined = []
        if len(rows) > 1:
            for choice in itertools.product(*(levers[i] for i in rows)):
                plan: dict[str, list[int]] = {}
                for i, lever in zip(rows, choice):
                    plan.setdefault(lever, []).append(i)
                cure = self._cure(z, p, plan)
                if cure is not None:
                    combined.append((cure[0], cure[2]))
        out = []
        for i in rows:
            row = problem.rows[i]
            unit = quantity(row.quantity).display_unit
            hint = f"{row.name}: off by {to_display(row.quantity, slacks[i]):.4g} {unit} ({row.meaning})"
            cures_ = [t for ok, t in texts[i] if ok]
            refused = [t for ok, t in texts[i] if not ok]
            if cures_:
                hint += "; " + ", or ".join([cures_[0], *(t.removeprefix("needs ") for t in cures_[1:])])
            if refused:
                hint += "; " + "; ".join(refused)
            if not cures_ and not refused:
                hint += "; cannot be met within the variables' bounds" + _on_bounds(problem, z)
            if len(rows) > 1:
                hint += " (together with the others listed)"
            cures = combined if len(rows) > 1 else own[i]
            out.append(Relaxation(row.name, float(slacks[i]), row.limit_param, float(needed[i]), hint,
                                  cures=tuple(c for c, _ in cures), designs=tuple(d for _, d in cures)))
        return out

    # -- moving levers -----------------------------------------------------------------------
    def _violations(self, z: np.ndarray, p: np.ndarray) -> np.ndarray:
        """Each row's violation (> 0: violated), SI."""
        values, limits = self.problem.row_table(z, p)
        sign = np.array([1.0 if r.sense == "<=" else -1.0 for r in self.problem.rows])
        return sign * (values - limits)

    def _set(self, z: np.ndarray, p: np.ndarray, lever: str, value: float):
        z, p = z.copy(), p.copy()
        if lever in self.problem.param_names:
            p[self.problem.param_names.index(lever)] = value
        else:
            j = self.problem.index(lever)
            z[j] = value / self.problem.scale[j]
        return z, p

    def _get(self, z: np.ndarray, p: np.ndarray, lever: str) -> float:
        if lever in self.problem.param_names:
            return float(p[self.problem.param_names.index(lever)])
        j = self.problem.index(lever)
        return float(z[j] * self.problem.scale[j])

    def _move(self, z, p, rows: Sequence[int], lever: str) -> _Move | None:
        """The lever's value at which every row of `rows` holds (secant on the violation, which
        is linear in each lever of sizing.md's rows), rounded away from the threshold; None when
        the lever does not act on them."""
        now = self._get(z, p, lever)
        worst = None
        for i in rows:
            x0, f0 = now, self._violations(z, p)[i]
            if f0 <= 0.0:
                continue
            x1 = now + max(abs(now), 1.0) * 1e-3
            f1 = self._violations(*self._set(z, p, lever, x1))[i]
            for _ in range(30):
                if f1 == f0:
                    return None
                x0, x1, f0 = x1, x1 - f1 * (x1 - x0) / (f1 - f0), f1
                if not math.isfinite(x1):
                    return None
                f1 = self._violations(*self._set(z, p, lever, x1))[i]
                if abs(f1) <= 1e-12 * self.problem.row_scale[i]:
                    break
            else:
                return None
            if worst is None or (x1 > worst if x1 > now else x1 < worst):
                worst = x1
        if worst is None:
            return None
        up = worst > now
        key = _move_key(self.problem, lever, up)
        if "." in key:  # a bound moved: "now" is the bound
            var = self.study.variables[lever]
            now = var.upper if up else var.lower
        return _Move(key, _rounded(lever, worst, up), worst, now)

    def _cure(self, z, p, plan: Mapping[str, Sequence[int]]):
        """(changes, blockers, design) that cure at this design: each lever of `plan` moved until
        its rows hold, and whatever that pushes past its limit raised and named; `design` meets
        every row of the cured study. None when a value it needs is out of range, or when neither
        the cured design nor a re-solve of the cured study is feasible."""
        found = self._blockers(z, p, plan, check=True)
        if found is None:
            return None
        moved, blockers, design = found
        # the mass is the optimiser's to set (within the raised bounds), not a change to the study
        changes = {m.key: m.value for m in (*moved, *blockers) if m.key not in self.problem.var_names}
        if not changes:
            return None
        design = design or self._resolved(changes)
        return None if design is None else (changes, blockers, design)

    def _blockers(self, z, p, plan: Mapping[str, Sequence[int]], check: bool):
        """Move each lever of `plan` until its rows hold; then raise what that pushes past its
        limit: a row that held before and fails after, by its limit parameter; the moved
        variable's bound. check: (moves, blockers, the moved design if every row holds there),
        else the blockers alone; None when a value needed is out of range."""
        problem = self.problem
        moved = []
        for lever, rows in plan.items():
            move = self._move(z, p, rows, lever)
            if move is None or not quantity(lever).contains(move.value):
                return None
            moved.append(move)
        held = self._violations(z, p) <= HOLDS * problem.row_scale
        for m in moved:
            z, p = self._set(z, p, _lever_of(m.key), m.value)
        blockers = []
        for j in np.flatnonzero(held & (self._violations(z, p) > HOLDS * problem.row_scale)):
            param = problem.rows[j].limit_param
            if param is None or param not in problem.param_names or param in plan:
                continue
            move = self._move(z, p, [int(j)], param)
            if move is None or not quantity(param).contains(move.value):
                return None
            blockers.append(move)
            z, p = self._set(z, p, param, move.value)
        for name in {m.key for m in moved} & set(problem.var_names):  # the mass past its bound: raise it
            value, var = self._get(z, p, name), self.study.variables[name]
            for side, beyond in (("upper", value > var.upper), ("lower", value < var.lower)):
                if beyond:
                    stated = _rounded(name, value, side == "upper")
                    if not quantity(name).contains(stated):
                        return None
                    blockers.append(_Move(f"{name}.{side}", stated, value, getattr(var, side)))
        if not check:
            return blockers
        holds = bool(np.all(self._violations(z, p) <= HOLDS * problem.row_scale))
        return moved, blockers, _variables(problem, z, p) if holds else None

    def _resolved(self, changes: Mapping[str, float]) -> dict[str, float] | None:
        """A feasible integer design of the cured study (a re-solve from its cold start), or None."""
        from ..errors import InputError

        try:
            cured = SizingProblem(apply_cure(self.study, changes), self.problem.objectives)
        except InputError:
            return None
        found = self.search(cured, {})
        self.searches.append(found)
        return None if found.solution is None else _variables(cured, found.solution.z, cured.p0)


def _variables(problem: SizingProblem, z, p) -> dict[str, float]:
    """The free variables of decision vector z (SI; integers as integers)."""
    design = problem.design(z, p)
    return {k: (int(round(design[k])) if problem.study.variables[k].integer else design[k])
            for k in problem.var_names}


def _lever_of(key: str) -> str:
    return key.partition(".")[0]


def _move_key(problem: SizingProblem, lever: str, up: bool) -> str:
    """A parameter is re-set by name; a free variable that is a row's limit (T_act) has its bound
    moved; the mass (ballast) is the optimiser's to set, within bounds raised as needed."""
    if lever in problem.param_names or lever == "mass":
        return lever
    return f"{lever}.{'upper' if up else 'lower'}"


def _rounded(name: str, value: float, up: bool) -> float:
    """`value` to DIGITS significant digits in the display unit, rounded away from the threshold
    (up when the cure raises it), back in SI."""
    shown = to_display(name, value)
    if shown == 0.0:
        return value
    exponent = math.floor(math.log10(abs(shown))) - DIGITS + 1
    step = 10.0 ** exponent
    nudged = shown * (1 + 1e-9) if up == (shown > 0) else shown * (1 - 1e-9)
    rounded = (math.ceil(nudged / step) if up else math.floor(nudged / step)) * step
    return float(f"{from_display(name, float(f'{rounded:.{DIGITS + 2}g}')):.12g}")


def _text(name: str, value: float) -> str:
    q = quantity(name)
    return f"{to_display(name, value):.{DIGITS}g} {q.display_unit}".rstrip()


def _lever_name(lever: str) -> str:
    return "ballast" if lever == "mass" else lever


def _move_text(lever: str, move: _Move) -> str:
    if lever == "mass":
        extra = move.value - move.now
        return f"needs {to_display('mass', extra):.3g} t more ballast"
    if "." in move.key:
        side = move.key.partition(".")[2]
        return (f"needs the {side} bound of {lever} {'raised' if side == 'upper' else 'lowered'} to "
                f"{_text(lever, move.value)} (now {_text(lever, move.now)})")
    relation = ">=" if move.value > move.now else "<="
    return f"needs {lever} {relation} {_text(lever, move.value)} (now {_text(lever, move.now)})"


def _blockers_text(blockers: Sequence[_Move]) -> str:
    if not blockers:
        return ""
    parts = []
    for b in blockers:
        name, _, side = b.key.partition(".")
        what = f"the {side} bound of {name}" if side else name
        parts.append(f"{what} raised to {_text(name, b.value)}")
    return f" (with {' and '.join(parts)})"


def _on_bounds(problem: SizingProblem, z) -> str:
    """The free variables on a bound at the least-relaxation design (what blocks it)."""
    at = []
    for j, name in enumerate(problem.var_names):
        lo, hi, v = problem.lbz[j], problem.ubz[j], z[j]
        span = max(hi - lo, 1e-12)
        if lo == hi:
            continue
        if v - lo <= 1e-6 * span:
            at.append(f"{name} at its lower bound")
        elif hi - v <= 1e-6 * span:
            at.append(f"{name} at its upper bound")
    return f" ({', '.join(at)})" if at else ""
