"""The Python API for study scripts and notebooks: ``trenchopt.optimize``, ``check`` and
``front`` (with ``sweep``, ``names``, ``write_report`` and ``Study`` beside them in ``trenchopt``).

Each takes a :class:`~trenchopt.study.Study` or the path of a study file. ``optimize`` raises
:class:`~trenchopt.errors.InfeasibleError` when no design meets the requirement (the error
carries the diagnosis: ``err.result.diagnosis``), so a script never goes on with a design that
is not one; ``errors="return"`` returns the result instead (batch and sweep code). ``front``
computes exactly what ``trenchopt pareto`` computes: a front the study names, its own limits
applied (the CLI calls this function).
"""
from __future__ import annotations

import os
from collections.abc import Mapping, Sequence
from pathlib import Path

from .errors import InfeasibleError, InputError, SolverError
from .study import FrontSpec, Study


def study_of(study: Study | str | os.PathLike) -> Study:
    """A Study, or the study file at that path."""
    if isinstance(study, Study):
        return study
    if isinstance(study, (str, Path)):
        return Study.from_toml(study)
    raise InputError(f"study={study!r}: expected a Study or the path of a study file")


def optimize(study: Study | str | os.PathLike, *, method: str = "branch_and_bound", errors: str = "raise"):
    """The study's lexicographic, exact-integer optimum (a SizingResult).

    errors="raise" (default): an infeasible study raises InfeasibleError, a solver failure
    SolverError, each with the result as ``err.result`` (its ``diagnosis`` says what would cure
    it). errors="return": the result is returned whatever its status (``result.success``,
    ``result.is_design``: an infeasible result's design is the least-relaxation point)."""
    from .sizing.solve import optimize as solve

    if errors not in ("raise", "return"):
        raise InputError(f"errors={errors!r}: valid are 'raise' and 'return'")
    s = study_of(study)
    result = solve(s, method=method)
    if errors == "return" or result.success:
        return result
    if result.status == "infeasible":
        needs = "; ".join(r.hint for r in result.diagnosis) or "; ".join(result.notes)
        raise InfeasibleError(f"{s.name}: no design meets the requirement. Least relaxation that would: {needs} "
                              "(err.result holds the diagnosis; errors='return' returns it)", result)
    raise SolverError(f"{s.name}: {result.status} ({'; '.join(result.notes)})", result)


def check(study: Study | str | os.PathLike, design):
    """A given design (a mapping of every free variable, SI or unit strings, or a SizingResult)
    against every constraint of the study, with margins; failures are in the result, not raised."""
    from .sizing.result import SizingResult
    from .sizing.solve import check as evaluate

    s = study_of(study)
    if isinstance(design, SizingResult):
        if not design.design:
            raise InputError(f"check: the result of {design.study!r} has no design (status {design.status})")
        design = {k: design.outputs[k] for k in s.variables if k in design.outputs}
    if not isinstance(design, Mapping):
        raise InputError(f"check: design={design!r}: expected a mapping of the study's variables or a SizingResult")
    return evaluate(s, design)


def front_spec(study: Study, which: int | FrontSpec | Sequence[str] = 0) -> FrontSpec:
    """The front `which` names: the study's front of that index, a FrontSpec, or objectives."""
    if isinstance(which, FrontSpec):
        return which
    if isinstance(which, int) and not isinstance(which, bool):
        if not study.fronts:
            raise InputError(f"front {which}: the study {study.name!r} names no [[pareto.front]] "
                             "(give the objectives, e.g. front(study, ['mass', '-vdot']))")
        if not -len(study.fronts) <= which < len(study.fronts):
            raise InputError(f"front {which}: the study names {len(study.fronts)} fronts "
                             f"(0 to {len(study.fronts) - 1})")
        return study.fronts[which]
    if isinstance(which, (list, tuple)) and all(isinstance(o, str) for o in which):
        from .study import _check_objective

        for name in which:
            _check_objective(name, "front objectives")
        return FrontSpec(tuple(which))
    raise InputError(f"front {which!r}: expected the index of a study's front, a FrontSpec or a list of objectives")


def front(study: Study | str | os.PathLike, which: int | FrontSpec | Sequence[str] = 0, *,
          points: int | None = None, method: str = "branch_and_bound", checkpoint=None, resume: bool = False,
          restart: bool = False, progress: bool | None = None, order=None, workers: int | None = 1,
          scheduler=None):
    """A Pareto front (a Front) of the study: `which` is the index of one of its
    ``[[pareto.front]]`` (default the first), a FrontSpec, or a list of 2 or 3 objectives; the
    front's own limits are applied and its points taken unless `points` is given. This is what
    ``trenchopt pareto`` computes (checkpoint, resume and restart as there; workers and
    scheduler as in compute_front: the same front on a pool or a Dask cluster)."""
    from .pareto import compute_front

    s = study_of(study)
    spec = front_spec(s, which)
    return compute_front(s.with_limits(**spec.limits) if spec.limits else s, spec.objectives,
                         points or spec.points, checkpoint=checkpoint, resume=resume, restart=restart,
                         progress=progress, method=method, order=order, workers=workers, scheduler=scheduler)
