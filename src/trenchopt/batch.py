"""A batch: every scenario of a study sized on its own (each its own lexicographic, exact-integer
optimum, ``sizing.solve.optimize``), one row per scenario.

The cases run on ``execution.run_cases`` (serial, a local pool, or Dask). Each worker builds
the study's NLP once (:func:`scenario_problem`, a per-process cache keyed by the study's hash
and objectives) and gives each scenario its own parameter vector: a scenario re-sets
parameters and limits only, so every scenario has the study's NLP structure. Every scenario
is solved from the study's cold start (no warm start carried from one scenario to the next),
so a scenario's result does not depend on which worker ran it or in which order: the batch is
identical on every backend. A scenario that raises is a recorded row (its error and
traceback), an infeasible one a recorded row with its diagnosis (the least relaxation).

Each finished scenario is checkpointed (one fsync'ed JSON line of a ``storage.checkpoint``
record, with the guarantees of the Pareto sweep's), so a batch killed (Ctrl-C, kill -9) resumes
with ``resume=True`` losing at most the scenarios in flight; a finished checkpoint of the same
study, scenarios, method and version is read back. Every line read back is checked (a whole
result of that scenario's study); a line that is not is a one-line error naming the file, the
line and ``--restart``.

``batch_report`` gives the batch's data files (``report.files``' convention: batch-scenarios.csv
with its sidecar, batch.xlsx, batch.json).
"""
from __future__ import annotations

import hashlib
import json
import os
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from .errors import InputError
from .execution import Outcome, run_cases, serial
from .interrupts import check as check_interrupted
from .scenarios import Scenario, route_length, scenario_study
from .sizing.problem import SizingProblem, built
from .sizing.result import SizingResult
from .sizing.solve import optimize
from .study import Study

# Outputs every row carries (SI), after the design variables.
KEY_OUTPUTS = ("mass", "M_b", "T_act", "d", "vdot", "P_T", "E_s", "u_t", "H", "D_p", "V", "T", "f_theta_max", "e")


@dataclass(frozen=True)
class ScenarioRun:
    """One scenario of a batch: its sizing result, or the error that stopped it."""

    scenario: Scenario
    result: SizingResult | None
    error: str | None = None
    traceback: str | None = None

    @property
    def status(self) -> str:
        return self.result.status if self.result is not None else "error"

    def to_dict(self) -> dict:
        return {"scenario": self.scenario.to_dict(), "status": self.status,
                "result": None if self.result is None else self.result.to_dict(),
                "error": self.error, "traceback": self.traceback}


# a batch this long waits for its NLP's compile where the cache lacks it (about 1.3 s; on two
# workers each case 1.5 ms cheaper after, bench_batch: paid back in about 900 cases)
COMPILE_CASES = 1000


def scenario_problem(study: Study, scenario_study_: Study) -> SizingProblem:
    """The NLP of `study` (built once per process) carrying the parameter values of
    `scenario_study_`, one of its scenarios: the same CasADi functions and solvers, the
    scenario's parameter vector as its default (``p0``) and the scenario's study (hash, name).
    Scaling is the base study's, so the result does not depend on which scenario came first."""
    problem = built(study)
    problem.compile(wait=False, start=False)  # what the cache has (a pool's worker), or the batch's own build
    try:
        return problem.with_study(scenario_study_)
    except ValueError:
        raise ValueError("scenario_problem: the scenario changes the study's variables or parameters") from None


def size_scenario(shared: tuple[Study, str], scenario: Scenario) -> SizingResult:
    """The optimum of one scenario (the case function a batch maps over its scenarios)."""
    study, method = shared
    s = scenario_study(study, scenario)
    return optimize(s, method=method, problem=scenario_problem(study, s))


def size_scenarios(study: Study, scenarios: Sequence[Scenario] | None = None, *, method: str = "branch_and_bound",
                   workers: int | None = None, scheduler=None, checkpoint: str | os.PathLike | None = None,
                   resume: bool = False, restart: bool = False, progress: bool | None = None) -> list[ScenarioRun]:
    """Every scenario (default: the study's) sized on its own, in scenario order.

    workers/scheduler: see ``execution.run_cases`` (default: a pool of all cores). checkpoint:
    a file recording each scenario as it finishes; `resume` continues the batch it records,
    `restart` discards it (without either an unfinished checkpoint is not overwritten)."""
    scenarios = tuple(study.scenarios if scenarios is None else scenarios)
    if not scenarios:
        raise InputError(f"study {study.name!r}: no scenarios to size (give [[scenario]] tables or --scenarios FILE.csv)")
    base = _without_scenarios(study)
    hashes = [scenario_study(base, sc).hash for sc in scenarios]  # each scenario's study, as sized
    record = _checkpoint(checkpoint, base, scenarios, hashes, method, resume, restart)
    runs: dict[int, ScenarioRun] = dict(record.done)
    todo = [i for i in range(len(scenarios)) if i not in runs]
    bar = _progress(len(scenarios), len(runs), progress)

    def finished(outcome: Outcome) -> None:
        check_interrupted()  # a Ctrl-C that CasADi swallowed records nothing
        i = todo[outcome.index]
        run = ScenarioRun(scenarios[i], outcome.value, outcome.error, outcome.traceback)
        record.put(lambda: {"index": i, "study_hash": hashes[i], "run": run.to_dict()})
        runs[i] = run
        bar.update(1)

    # the NLP's functions compiled (sizing/compiled.py), where the cache lacks them: before the
    # cases of a batch long enough to pay for the wait (a pool's workers then load them), else
    # beside the cases where this process solves them
    long = len(todo) >= COMPILE_CASES
    built(base).compile(wait=long, start=long or serial(workers, scheduler))
    try:
        run_cases(size_scenario, [scenarios[i] for i in todo], shared=(base, method), workers=workers,
                  scheduler=scheduler, chunksize=1, on_outcome=finished)
    finally:
        bar.close()
    record.complete()
    return [runs[i] for i in range(len(scenarios))]


def batch(study: Study, scenarios: Sequence[Scenario] | None = None, **options):
    """:func:`size_scenarios` as a pandas DataFrame, one row per scenario (see :func:`to_frame`)."""
    return to_frame(size_scenarios(study, scenarios, **options))


def _without_scenarios(study: Study) -> Study:
    import dataclasses

    return dataclasses.replace(study, scenarios=())


def _progress(total: int, initial: int, enabled: bool | None):
    """A tqdm bar that appears only after a second, and only on a terminal."""
    from tqdm import tqdm

    if enabled is None:
        enabled = sys.stderr.isatty()
    return tqdm(total=total, initial=initial, desc="scenarios", unit="scenario", delay=1.0, disable=not enabled,
                leave=False)


# -- the rows ----------------------------------------------------------------------------------
def row(run: ScenarioRun) -> dict:
    """One scenario as a flat row (SI): status, overrides, design, key outputs, the binding
    constraint (most sensitive active one), every active one, and the diagnosis of a failure."""
    sc, r = run.scenario, run.result
    out = {"scenario": sc.name, "share": sc.share, "length": sc.length, "status": run.status,
           "success": bool(r is not None and r.success)}
    out.update({f"set[{k}]": v for k, v in sc.overrides.items()})
    if r is not None and r.outputs:
        out.update(r.design)
        out.update({k: r.outputs[k] for k in KEY_OUTPUTS if k in r.outputs})
    if r is not None and r.success:
        active = [c for c in r.by_sensitivity() if c.active]
        out["binding"] = active[0].name if active else ""
        out["active"] = ",".join(c.name for c in active)
    else:
        out["binding"] = out["active"] = ""
    if r is not None and not r.success:
        out["diagnosis"] = "; ".join([h.hint for h in r.diagnosis] or list(r.notes))
    elif run.error:
        out["diagnosis"] = run.error
    else:
        out["diagnosis"] = ""
    if r is not None:
        out["solves"] = r.solver.get("solves")
        out["wall_time"] = r.solver.get("wall_time")
    return out


def to_frame(runs: Sequence[ScenarioRun]):
    """The rows of a batch as a DataFrame indexed by scenario name."""
    import pandas as pd

    frame = pd.DataFrame([row(run) for run in runs])
    overrides = sorted(c for c in frame.columns if c.startswith("set["))
    head = ["scenario", "share", "length", "status", "success"]
    columns = head + overrides + [c for c in frame.columns if c not in head and c not in overrides]
    return frame[columns].set_index("scenario")


def data_rows(runs: Sequence[ScenarioRun]) -> list[dict]:
    """The batch's rows as data (``report.data``'s convention): SI, units in the column names
    ('mass [kg]', 'override e_c [Pa]', 'length [m]'), m and n as integers, empty where a value
    does not apply."""
    from .report.data import integral

    frame = to_frame(runs).reset_index()
    rows = []
    for record in frame.to_dict(orient="records"):
        rows.append({_data_column(k): integral(k, v) for k, v in record.items()})
    return rows


def _data_column(name: str) -> str:
    from .report.data import si_unit, wide_column

    if name.startswith("set[") and name.endswith("]"):
        inner = name[4:-1]
        return f"override {inner}" + (f" [{si_unit(inner)}]" if si_unit(inner) else "")
    return {"length": "length [m]", "wall_time": "wall time [s]"}.get(name) or wide_column(name)


COLUMN_NOTES = {
    "scenario": ("", "the scenario's name"),
    "share": ("1", "the scenario's share of the route length (the shares sum to 1)"),
    "length [m]": ("m", "the scenario's length along the route, where the scenarios were given by lengths"),
    "status": ("", "optimal, infeasible (no design meets the scenario: see diagnosis), solver_failure or error"),
    "success": ("", "a design was found (True/False)"),
    "binding": ("", "the most sensitive active constraint of the scenario's optimum"),
    "active": ("", "every active constraint, most sensitive first, comma-separated"),
    "diagnosis": ("", "an infeasible scenario: the least relaxation that would cure it; a failed one: its error"),
    "solves": ("", "solves (Ipopt, Newton re-solves, interior-point solves, or starts verified) of the scenario's exact-integer search"),
    "wall time [s]": ("s", "the scenario's wall time"),
}


def batch_report(runs: Sequence[ScenarioRun], study: Study, method: str = "branch_and_bound", date=None):
    """The batch as a data report (``report.files.write_files`` writes it): batch-scenarios.csv
    (one row per scenario, SI) with its sidecar batch-scenarios.csv.json (provenance, units,
    columns), batch.xlsx, and batch.json (the rows and each scenario's full result)."""
    from . import __version__
    from .report.data import result_dict, units_map
    from .report.document import Provenance, Report, report_date

    rows = data_rows(runs)
    solved = [r.result for r in runs if r.result is not None]
    solver = {"method": method, "scenarios": len(runs), "solves": sum(r.solver.get("solves") or 0 for r in solved),
              "wall time": f"{1000 * sum(r.solver.get('wall_time') or 0.0 for r in solved):.0f} ms"}
    provenance = Provenance(__version__, study.name, study.hash, report_date(date), solver,
                            getattr(study, "path", "") or "")
    overrides = {f"override {k}" + (f" [{u}]" if u else ""): (u, f"the scenario's value of {k} (empty: the study's)")
                 for k, u in _override_units(runs).items()}
    scenarios = [{**run.to_dict(), "result": None if run.result is None else result_dict(run.result)} for run in runs]
    names = [k for run in solved for k in (*run.design, *KEY_OUTPUTS)]
    data = {"scenarios": rows,
            "json": {"trenchopt_report": 1, "kind": "batch", "provenance": provenance.to_dict(),
                     "units": units_map(names, _override_units(runs), ("length",)),
                     "route_length": route_length([r.scenario for r in runs]),
                     "rows": rows, "scenarios": scenarios}}
    return Report("batch", f"Batch: {study.name}, every scenario sized on its own", provenance, [], [], data,
                  "batch", {**COLUMN_NOTES, **overrides})


def _override_units(runs: Sequence[ScenarioRun]) -> dict[str, str]:
    from .report.data import si_unit

    return {k: si_unit(k) for run in runs for k in run.scenario.overrides}


def write_batch(runs: Sequence[ScenarioRun], study: Study, out_dir, method: str = "branch_and_bound") -> list[Path]:
    """Write :func:`batch_report`'s files into `out_dir` (rendered in memory, then each atomically)."""
    from .report.files import DATA, write_files

    return write_files(batch_report(runs, study, method), out_dir, DATA)


def exit_status(runs: Sequence[ScenarioRun]) -> int:
    """0 every scenario solved, 3 some infeasible (none failed otherwise), 4 a solver failure or error."""
    statuses = {r.status for r in runs}
    if statuses <= {"optimal"}:
        return 0
    return 3 if statuses <= {"optimal", "infeasible"} else 4


# -- the checkpoint ------------------------------------------------------------------------------
CHECKPOINT = "batch-checkpoint.jsonl"  # the CLI's checkpoint, in the output directory
_ENTRY_KEYS = {"index", "study_hash", "run"}
_RUN_KEYS = {"scenario", "status", "result", "error", "traceback"}


def _checkpoint(path, study: Study, scenarios: Sequence[Scenario], hashes: Sequence[str], method: str, resume: bool,
                restart: bool):
    """Each finished scenario as one line of a ``storage.checkpoint.Checkpoint`` (the guarantees
    of the Pareto sweep's checkpoint), after a header that says which batch it is (the study's
    hash, a digest of the scenarios, the method, trenchopt's version). Scenarios finish in any
    order on a pool: each line carries its index, and the hash of its scenario's study, which
    must be the hash of that scenario of the header's study (and its result's)."""
    from . import __version__
    from .storage.checkpoint import Checkpoint

    digest = hashlib.sha256(json.dumps([s.to_dict() for s in scenarios], sort_keys=True).encode()).hexdigest()
    header = {"trenchopt_batch": 1, "study_hash": study.hash, "scenarios": digest[:16], "method": method,
              "version": __version__}
    return Checkpoint(path, header, kind="trenchopt_batch", run="batch", others="another study or scenario set",
                      entry=lambda data: _entry(data, scenarios, hashes), resume=resume, restart=restart)


def _entry(data, scenarios: Sequence[Scenario], hashes: Sequence[str]) -> tuple[int, ScenarioRun]:
    """A checkpoint line checked: (index, its ScenarioRun); EntryError naming what is wrong."""
    from .jsonable import plain
    from .sizing.result_schema import ResultError
    from .storage.checkpoint import EntryError

    if not (isinstance(data, dict) and set(data) == _ENTRY_KEYS and isinstance(data["run"], dict)
            and set(data["run"]) == _RUN_KEYS):
        raise EntryError("not a scenario of a batch (expected index, study_hash, run)")
    index, run = data["index"], data["run"]
    if not isinstance(index, int) or isinstance(index, bool) or not 0 <= index < len(scenarios):
        raise EntryError(f"index {index!r} is not a scenario number (0 to {len(scenarios) - 1})")
    if run["scenario"] != plain(scenarios[index].to_dict()):
        raise EntryError(f"scenario {index} is not this batch's {scenarios[index].name!r}")
    if data["study_hash"] != hashes[index]:
        raise EntryError(f"a scenario of another study (hash {data['study_hash']}) where scenario "
                         f"{scenarios[index].name!r} of this study has hash {hashes[index]}")
    result = None
    if run["result"] is not None:
        try:
            result = SizingResult.from_dict(run["result"])
        except ResultError as err:
            raise EntryError(f"result {err}") from None
        if result.study_hash != hashes[index]:
            raise EntryError(f"the result of another study (hash {result.study_hash}) for scenario "
                             f"{scenarios[index].name!r} (hash {hashes[index]})")
    elif not isinstance(run["error"], str):
        raise EntryError("a scenario with neither a result nor an error")
    if run["status"] != (result.status if result is not None else "error"):
        raise EntryError(f"status {run['status']!r} is not its result's")
    return index, ScenarioRun(scenarios[index], result, run["error"], run["traceback"])
