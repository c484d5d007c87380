"""The command line: the only place that knows about argv, exit codes and terminals.

Exit codes: 0 done, 2 bad input, 3 infeasible, 4 solver failure. Heavy modules (cvxpy,
matplotlib, pandas, pint) are imported inside the commands, so ``trenchopt --help`` stays fast.
"""
from __future__ import annotations

import contextlib
import json
import sys

import click

from . import __version__
from .errors import InputError, TrenchoptError
from .quantities import printable, unknown_name


def _assignments(pairs: tuple[str, ...]) -> dict[str, str]:
    """--set NAME=VALUE pairs as a dict; each name once."""
    values: dict[str, str] = {}
    for pair in pairs:
        name, sep, value = pair.partition("=")
        name, value = name.strip(), value.strip()
        if not sep or not name or not value:
            raise InputError(f"--set {pair!r}: expected NAME=VALUE, e.g. f=60rpm")
        if name in values:
            raise InputError(f"--set {pair!r}: {printable(name)} is set twice (first {printable(name)}="
                             f"{printable(values[name])}); set each once")
        values[name] = value
    return values


class _Commands(click.Group):
    """The command group, with click's usage errors (an unknown option, a bad choice, a missing
    argument) raised as one-line InputErrors: exit code 2, no usage block."""

    def main(self, *args, **kwargs):
        try:
            return super().main(*args, **kwargs)
        except click.UsageError as err:
            where = f"{err.ctx.command_path}: " if err.ctx is not None else ""
            raise InputError(where + " ".join(err.format_message().split())) from None


PRESETS = ("table1",)


def _with_preset(preset: str | None, assigned: dict[str, str]) -> dict:
    """The preset's inputs under the user's: an input the user gives replaces the preset's
    alternatives (e_c its k_theta; k_R its K, or its k_theta when K is given too; any mass-model
    input its direct weights and buoyancies)."""
    if preset is None:
        return dict(assigned)
    if preset not in PRESETS:
        raise InputError(unknown_name(preset, PRESETS, "preset", f"--preset {preset}"))
    from .model import LOADS
    from .reference import TABLE1

    base = dict(TABLE1)
    drop = set()
    if "e_c" in assigned:
        drop.add("k_theta")
    if "k_R" in assigned:
        drop.add("k_theta" if "K" in assigned else "K")
    if any(k in assigned for k in LOADS["mass_model"]):
        drop.update(LOADS["direct"])
    return {**{k: v for k, v in base.items() if k not in drop}, **assigned}


@click.group(cls=_Commands, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="trenchopt")
def cli():
    """Size rock-cutting drums for underwater tracked vehicles (Vu et al. 2017 model)."""


@cli.command()
@click.option("--set", "pairs", multiple=True, metavar="NAME=VALUE",
              help="An input, SI or with a unit: R=250mm, f=60rpm, k_theta=0.7178kN.")
@click.option("--preset", default=None, metavar="|".join(PRESETS),
              help="Start from the paper's Table 1 machine (assumed values stated in trenchopt.reference).")
@click.option("--json", "as_json", is_flag=True, help="Print every output in SI as a JSON object.")
def analyze(pairs, preset, as_json):
    """Every output of the model at one operating point."""
    from .model import analyze as run

    outputs = run(_with_preset(preset, _assignments(pairs)))
    if as_json:
        click.echo(json.dumps(outputs, indent=2))
        return
    from .tables import display_rows, format_table

    click.echo(format_table(display_rows(outputs), headers=("name", "value", "unit", "quantity")))


def _output_dir(out: str):
    """The output directory, made now: a path that cannot hold files fails before any solving."""
    from pathlib import Path

    if not out.strip():
        raise InputError(f"--out {out!r}: empty; name the output directory (e.g. --out out/study)")
    path = Path(out)
    if path.exists() and not path.is_dir():
        raise InputError(f"--out {printable(out)}: is a file, not a directory")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise InputError(f"--out {printable(out)}: cannot create the output directory ({err.strerror})") from None
    return path


def _load_study(path: str):
    from .study import Study

    return Study.from_toml(path)


_METHOD = click.option("--method", type=click.Choice(["branch_and_bound", "enumerate"]), default="branch_and_bound",
                       show_default=True, help="How the integers m, n are searched (both exact).")


@cli.command()
@click.argument("study", metavar="STUDY.toml")
@click.option("--set", "pairs", multiple=True, metavar="NAME=VALUE", help="Fix an input of the study.")
@_METHOD
@click.option("--bound", is_flag=True, help="Also the GP lower bound over a sweep of d/R (cvxpy + Clarabel).")
@click.option("--json", "as_json", is_flag=True, help="Print the result object as JSON.")
def optimize(study, pairs, method, bound, as_json):
    """The least-mass (then least-torque) integer design of a study.

    Exit codes: 0 solved, 2 bad input, 3 infeasible, 4 solver failure.
    """
    from .sizing.solve import optimize as run

    s = _load_study(study)
    for name, value in _assignments(pairs).items():
        s = s.fix(name, value)
    if s.targets:  # reliability targets: the reliability-based optimum (trenchopt reliable, unchecked)
        if bound:
            raise InputError("--bound: the GP bound is of a nominal optimum; this study sets reliability targets")
        from .uncertainty.rbdo import reliable_optimum

        optimum = reliable_optimum(s, method=method)
        click.echo(optimum.to_json() if as_json else str(optimum))
        return _reliable_status(optimum)
    result = run(s, method=method)
    report = None
    note = None
    if bound and result.success:
        from .sizing.convex import GPCompatibilityError, bound_sweep

        try:
            report = bound_sweep(s, result)
        except GPCompatibilityError as err:
            note = f"GP bound not available for this study: {err}"
    if as_json:
        data = result.to_dict()
        if report is not None:
            data["gp_bound"] = report.to_dict()
        if note:
            data["gp_bound_note"] = note
        from .jsonable import dumps

        click.echo(dumps(data))
    else:
        click.echo(str(result))
        if report is not None:
            click.echo("\n" + str(report))
        if note:
            click.echo("\n" + note)
    return _exit_status(result)


@cli.command()
@click.argument("study", metavar="STUDY.toml")
@click.option("--set", "pairs", multiple=True, metavar="NAME=VALUE", help="A variable of the design, with units.")
@click.option("--json", "as_json", is_flag=True, help="Print the result object as JSON.")
def check(study, pairs, as_json):
    """Evaluate a given design against every constraint of a study, with margins.

    Exit code 0 if it passes them all, 3 if it fails any.
    """
    from .sizing.solve import check as run

    result = run(_load_study(study), _assignments(pairs))
    click.echo(result.to_json() if as_json else str(result))
    return _exit_status(result)


_FORMATS = click.option("--format", "formats", default="html,md,pdf", show_default=True,
                        help="Report formats, comma-separated: html, md, pdf (data as CSV, xlsx and JSON always).")


def _formats(text: str) -> tuple[str, ...]:
    chosen = tuple(f.strip().lower() for f in text.split(",") if f.strip())
    bad = [f for f in chosen if f not in ("html", "md", "pdf")]
    if bad or not chosen:
        raise InputError(f"--format {text!r}: valid formats are html, md, pdf (comma-separated)")
    return chosen


_SCHEDULER = click.option("--scheduler", metavar="ADDRESS", default=None,
                          help="Run on a Dask distributed scheduler instead, e.g. tcp://10.0.0.5:8786 "
                               "(its workers need trenchopt installed).")
_RESUME = click.option("--resume", is_flag=True, help="Continue an interrupted sweep from its checkpoint.")
_RESTART = click.option("--restart", is_flag=True, help="Discard an interrupted sweep's checkpoint and start over.")


def _holding(out: str):
    """The output directory's lock for this run (``storage.lock``): a second run on it refuses."""
    from .storage.lock import output_lock

    obj = click.get_current_context().obj or {}
    return output_lock(out, command=obj.get("command"))


@cli.command()
@click.argument("study", metavar="STUDY.toml")
@click.option("--out", "out", required=True, type=click.Path(file_okay=False), help="Output directory.")
@_RESUME
@_RESTART
@click.option("--points", type=click.IntRange(3, 500), default=None, help="Points per front (default: the study's).")
@_FORMATS
@_METHOD
@click.option("--progress/--no-progress", default=None, help="Progress bar (default: on a terminal only).")
@click.option("--workers", type=click.IntRange(1, None), default=None,
              help="Local worker processes for the sweep's segments of 8 points (default: every core; 1: in "
                   "this process). The front is the same, point for point, for any number.")
@_SCHEDULER
def pareto(study, out, resume, restart, points, formats, method, progress, workers, scheduler):
    """The study's Pareto fronts: data (CSV, JSON) and the Pareto report in every format."""
    from pathlib import Path

    from .api import front as compute
    from .interrupts import check as check_interrupted
    from .pareto import front_name

    s = _load_study(study)
    if not s.fronts and not s.reliability_fronts:
        raise InputError(f"{study}: the study names no [[pareto.front]]")
    chosen = _formats(formats)
    _output_dir(out)
    from .report import write_report

    with _holding(out):
        for spec in s.fronts:  # trenchopt.front(study, spec): the one code path of Python and the CLI
            if any(o.lstrip("-") == "route_time" for o in spec.objectives):  # a front of the route
                click.echo(f"front {' vs '.join(spec.objectives)}: a front of the route, computed by `trenchopt robust`")
                continue
            name = front_name(spec.objectives)
            target = Path(out) / name
            front = compute(s, spec, points=points, checkpoint=target / "checkpoint.jsonl", resume=resume,
                            restart=restart, progress=progress, method=method, workers=workers,
                            scheduler=scheduler)
            check_interrupted()
            write_report(front, target, formats=chosen)
            click.echo(f"{front}\n  -> {target}/")
        _reliability_fronts(s, out, chosen, method, points)  # against a reliability index ("beta:ROW")
    return 0


@cli.command()
@click.argument("source", metavar="STUDY.toml|RESULT.json")
@click.option("--out", "out", required=True, type=click.Path(file_okay=False), help="Output directory.")
@_FORMATS
@click.option("--compare/--no-compare", default=True, show_default=True,
              help="Set the study's [compare] design (e.g. the paper's machine) beside the optimum.")
@click.option("--front/--no-front", "with_front", default=True, show_default=True,
              help="Compute the study's first Pareto front and mark the design on it.")
@_RESUME
@_RESTART
@click.option("--envelope/--no-envelope", "with_envelope", default=None,
              help="The design's operating envelope along the study's scenarios (default: on when the study has "
                   "[[scenario]] tables).")
@click.option("--reliability/--no-reliability", "with_reliability", default=None,
              help="The design's reliability under the study's [uncertain] inputs (default: on when the study has "
                   "them).")
def report(source, out, formats, compare, with_front, resume, restart, with_envelope, with_reliability):
    """A design-review report: of a study's optimum, or of a result saved as JSON.

    Of a study, it also writes result.json (what `trenchopt report RESULT.json` reads back),
    last, so an interrupted report never leaves a new result beside an old report.
    """
    from pathlib import Path

    from .interrupts import check as check_interrupted
    from .report.files import DATA, build_report, render_files
    from .storage.atomic import write_bytes_atomic

    chosen = _formats(formats)
    saved = source.endswith(".json")
    if saved and (resume or restart):
        raise InputError(f"{'--resume' if resume else '--restart'}: a saved result has no front to resume; "
                         "give the study instead")
    if saved and (with_envelope or with_reliability):
        raise InputError(f"{'--envelope' if with_envelope else '--reliability'}: a saved result has no study to "
                         "take the scenarios and uncertain inputs from; give the study instead")
    extras = {}
    _output_dir(out)
    with _holding(out):
        compared = study = front = bounds = None
        last = []
        if saved:
            result = _load_result(source)
        else:
            from .sizing.solve import check, optimize

            study = _load_study(source)
            if study.targets:
                raise InputError(f"{source}: the study sets reliability targets; its design review is "
                                 f"`trenchopt reliable {source} --out {out}`")
            if with_reliability and study.uncertain is None:
                raise InputError(f"--reliability: {source} has no [uncertain] table (a distribution per uncertain "
                                 "input); drop --reliability or add one")
            result = optimize(study)
            from .sizing.bounds import bound_moves

            bounds = bound_moves(study, result)  # what each bound the optimum sits on costs: re-solves
            if compare and study.compare:
                label, design = study.compare
                compared = (label, check(study, design))
            if with_front and study.fronts and result.success:
                from .api import front as compute
                from .pareto import front_name

                spec = study.fronts[0]  # checkpointed where `trenchopt pareto` will find it, finished
                front = compute(study, spec, checkpoint=Path(out) / front_name(spec.objectives) / "checkpoint.jsonl",
                                resume=resume, restart=restart, progress=False)
            from .review import review_analyses

            extras = review_analyses(study, result, envelope=with_envelope, reliability=with_reliability)
            last = [("result.json", result.to_json().encode("utf-8"))]
        document = build_report(result, compare=compared, study=study, front=front, bounds=bounds, **extras)
        files = render_files(document, chosen + DATA) + last  # every file in memory before the first is written
        check_interrupted()
        for name, data in files:
            click.echo(str(write_bytes_atomic(Path(out) / name, data)))
    return _exit_status(result)


@cli.command()
@click.argument("study", metavar="STUDY.toml")
@click.option("--design", "design_path", default=None, metavar="RESULT.json",
              help="The design: a result saved as JSON (optimize --json, or a report's result.json).")
@click.option("--set", "pairs", multiple=True, metavar="NAME=VALUE",
              help="The design: every variable of the study, with units (as for check).")
@click.option("--compare", "use_compare", is_flag=True, help="The design: the study's [compare] design.")
@click.option("--samples", default="1e6", show_default=True, help="Samples (QMC: rounded up to replicates x 2^m).")
@click.option("--sampling", type=click.Choice(["qmc", "mc"]), default="qmc", show_default=True,
              help="Scrambled Sobol' points in replicates, or pseudo-random Monte Carlo.")
@click.option("--seed", type=int, default=20171016, show_default=True, help="Seed of the sampling and of SALib.")
@click.option("--form/--no-form", default=True, show_default=True, help="FORM: beta, design points, importance.")
@click.option("--sobol/--no-sobol", default=True, show_default=True, help="Sobol' indices of the binding rows.")
@click.option("--sobol-samples", type=int, default=2**13, show_default=True,
              help="SALib's base sample N (a power of two; N*(inputs + 2) model evaluations).")
@click.option("--out", "out", default=None, type=click.Path(file_okay=False),
              help="Write the design review with its reliability section into this directory.")
@_FORMATS
@click.option("--json", "as_json", is_flag=True, help="Print the reliability result as JSON.")
def reliability(study, design_path, pairs, use_compare, samples, sampling, seed, form, sobol, sobol_samples, out,
                formats, as_json):
    """The reliability of a design under the study's [uncertain] inputs: the probability that
    each constraint fails (and any), FORM's beta and design points, Sobol' indices.

    The design's variables and operating point are held; without --design, --set or --compare
    the design is the study's optimum.
    """
    from .uncertainty.analysis import reliability as run

    s = _load_study(study)
    chosen = [name for name, given in (("--design", design_path), ("--set", pairs), ("--compare", use_compare))
              if given]
    if len(chosen) > 1:
        raise InputError(f"{' and '.join(chosen)}: give the design one way (--design, --set or --compare)")
    if s.uncertain is None:
        raise InputError(f"{study}: the study has no [uncertain] table (a distribution per uncertain input)")
    count = _count(samples, "--samples")
    if out is not None:
        chosen_formats = _formats(formats)
        _output_dir(out)
    label = None
    if design_path:
        design = _load_result(design_path)
    elif pairs or use_compare:
        from .sizing.solve import check

        if use_compare and s.compare is None:
            raise InputError(f"--compare: {study} has no [compare] design")
        label, values = s.compare if use_compare else ("design", _assignments(pairs))
        design = check(s, values)
    elif s.targets:  # the study's optimum is its reliability-based one
        from .uncertainty.rbdo import reliable_optimum

        optimum = reliable_optimum(s)
        design, label = optimum.sizing, "reliability-based optimum"
        if not optimum.success:
            click.echo(str(optimum))
            return _reliable_status(optimum)
    else:
        from .sizing.solve import optimize as solve

        design = solve(s)
        if not design.success:
            click.echo(str(design))
            return _exit_status(design)
    with _holding(out) if out is not None else contextlib.nullcontext():
        result = run(s, design, samples=count, method=sampling, seed=seed, form=form, sobol=sobol,
                     sobol_samples=sobol_samples)
        click.echo(result.to_json() if as_json else str(result))
        if out is not None:
            from .report.reliability import reliability_report

            report = reliability_report(design, result, study=s, label=label)
            for path in _write_report_files(report, out, chosen_formats):
                click.echo(str(path), err=as_json)
    return 0


def _write_report_files(report, out: str, formats) -> list:
    """Every file of a built report (the chosen documents and all the data), rendered in memory
    first, then each written atomically; an interrupt before the first write writes nothing."""
    from pathlib import Path

    from .interrupts import check as check_interrupted
    from .report.files import DATA, render_files
    from .storage.atomic import write_bytes_atomic

    files = render_files(report, tuple(formats) + DATA)
    check_interrupted()
    return [write_bytes_atomic(Path(out) / name, data) for name, data in files]


@cli.command()
@click.argument("kind", required=False, type=click.Choice(["inputs", "outputs", "limits", "constraints"]))
@click.option("--json", "as_json", is_flag=True, help="Print the names as a JSON list of objects.")
def names(kind, as_json):
    """The names a study, an expression (rows, objectives) or --set can use: inputs, outputs,
    limits and constraints, with their units (SI; and as the reports show them) and meaning."""
    from .catalogue import KINDS, name_rows
    from .tables import format_table

    rows = name_rows(kind)
    if as_json:
        click.echo(json.dumps(rows, indent=2))
        return 0
    columns = {"inputs": ("name", "unit", "display unit", "range", "meaning"),
               "outputs": ("name", "unit", "display unit", "meaning"),
               "limits": ("name", "unit", "display unit", "constraint", "range", "meaning"),
               "constraints": ("name", "constraint", "value", "sense", "limit parameter", "unit", "switch off",
                               "meaning")}
    parts = []
    for k in (kind,) if kind else KINDS:
        chosen = [r for r in rows if r["kind"] == k]
        parts += [f"{k.capitalize()} ({len(chosen)}); unit: SI, display unit: as the reports show it", 
                  format_table([tuple(r.get(c, "") or "" for c in columns[k]) for r in chosen], headers=columns[k]), ""]
    parts.append("An expression ([rows], objectives) combines these names with numbers, numbers with units in "
                 "[brackets], + - * / ** and sqrt, exp, log: \"T_peak_bound/T <= 1.05\", \"P_T/vdot <= 4 kWh/m^3\".")
    click.echo("\n".join(parts))
    return 0


def _count(text: str, where: str) -> int:
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"{where}={text!r}: expected a whole number, e.g. 1e6") from None
    if not value.is_integer():
        raise InputError(f"{where}={text!r}: expected a whole number, e.g. 1e6")
    return int(value)


def _load_result(path: str):
    """A result saved as JSON, checked against the schema (a one-line InputError otherwise)."""
    from .sizing.result import SizingResult

    return SizingResult.read(path)


def _exit_status(result) -> int:
    return {"optimal": 0, "feasible": 0, "infeasible": 3}.get(result.status, 4)


# -- scenarios: batch and operating envelope ---------------------------------------------------
_WORKERS = click.option("--workers", type=click.IntRange(1, None), default=None,
                        help="Local worker processes (default: every core; 1: in this process).")
_SCENARIOS = click.option("--scenarios", "scenario_file", metavar="FILE.csv", default=None,
                          help="Scenarios from a CSV file (name, share or length, overrides), "
                               "in place of the study's [[scenario]] tables.")


def _study_with_scenarios(path: str, pairs, scenario_file):
    s = _load_study(path)
    for name, value in _assignments(pairs).items():
        s = s.fix(name, value)
    if scenario_file:
        from .scenarios import read_csv

        s = read_csv(scenario_file, s)
    return s


@cli.command()
@click.argument("study", metavar="STUDY.toml")
@click.option("--out", "out", required=True, type=click.Path(file_okay=False), help="Output directory.")
@_SCENARIOS
@click.option("--set", "pairs", multiple=True, metavar="NAME=VALUE", help="Fix an input of the study.")
@_WORKERS
@_SCHEDULER
@click.option("--resume", is_flag=True, help="Continue an interrupted batch from its checkpoint.")
@click.option("--restart", is_flag=True, help="Discard an interrupted batch's checkpoint and start over.")
@_METHOD
@click.option("--progress/--no-progress", default=None, help="Progress bar (default: on a terminal only).")
def batch(study, out, scenario_file, pairs, workers, scheduler, resume, restart, method, progress):
    """Size every scenario of a study on its own: batch-scenarios.csv (with its sidecar), batch.xlsx and
    batch.json, one row per scenario.

    Exit codes: 0 every scenario solved, 3 some infeasible, 4 a solver failure or error (the
    rows are written in every case), 2 bad input.
    """
    from .batch import CHECKPOINT, batch_report, exit_status, size_scenarios, to_frame

    s = _study_with_scenarios(study, pairs, scenario_file)
    if not s.scenarios:
        raise InputError(f"{study}: the study has no [[scenario]] tables (or give --scenarios FILE.csv)")
    target = _output_dir(out)
    with _holding(out):
        runs = size_scenarios(s, method=method, workers=workers, scheduler=scheduler,
                              checkpoint=target / CHECKPOINT, resume=resume, restart=restart, progress=progress)
        paths = _write_report_files(batch_report(runs, s, method), out, ())
    frame = to_frame(runs)
    from .tables import format_table
    from .units import to_display

    rows = [(name, r["status"], f"{to_display('mass', r['mass']):.4g}" if r.get("success") else "-",
             f"{to_display('T_act', r['T_act']):.4g}" if r.get("success") else "-",
             r["binding"] or (str(r.get("diagnosis", ""))[:60]))
            for name, r in frame.iterrows()]
    click.echo(format_table(rows, headers=("scenario", "status", "mass [t]", "T_act [kN m]", "binding / diagnosis")))
    for path in paths:
        click.echo(str(path))
    return exit_status(runs)


def _design_source(source: str, study):
    """The machine of `--design`: a result JSON's design, or the study's [compare] design."""
    if source == "compare":
        if study.compare is None:
            raise InputError("--design compare: the study has no [compare] design")
        return study.compare[1]
    if _is_robust_result(source):  # trenchopt robust's result.json: the route's machine
        from .sizing.robust import RobustResult

        robust = RobustResult.read(source)
        if not robust.machine:
            raise InputError(f"--design {source}: the robust result has no machine (status {robust.status})")
        return robust.machine
    result = _load_result(source)
    if not result.design:
        raise InputError(f"--design {source}: the result has no design (status {result.status})")
    return {**result.outputs, **result.design}


def _is_robust_result(path: str) -> bool:
    """Whether the JSON file at `path` is a robust result (its first key says so)."""
    try:
        with open(path, encoding="utf-8") as fh:
            head = fh.read(64)
    except (OSError, UnicodeDecodeError):
        return False  # the result reader says what is wrong with it
    return '"trenchopt_robust"' in head


def _depths(spec: str | None):
    """None, "LO:HI:N" (N evenly spaced depths, units allowed) or "D1,D2,..."."""
    if spec is None:
        return None
    from .units import parse_value

    def depth(text):
        try:
            return parse_value("d", text.strip())
        except ValueError:
            raise InputError(f"--depths {spec!r}: {text.strip()!r} is not a depth (e.g. 0.3, 300mm)") from None

    parts = spec.split(":")
    if len(parts) == 3:
        lo, hi = depth(parts[0]), depth(parts[1])
        try:
            n = int(parts[2])
        except ValueError:
            n = 0
        if not (2 <= n <= 500) or not 0 < lo < hi:
            raise InputError(f"--depths {spec!r}: expected LO:HI:N with 0 < LO < HI and 2 <= N <= 500")
        import numpy as np

        return [float(v) for v in np.linspace(lo, hi, n)]
    values = [depth(t) for t in spec.split(",") if t.strip()]
    if not values:
        raise InputError(f"--depths {spec!r}: expected LO:HI:N or a comma-separated list of depths")
    return values


@cli.command()
@click.argument("study", metavar="STUDY.toml")
@click.option("--design", "source", required=True, metavar="RESULT.json|compare",
              help="The machine: a result JSON (e.g. out/kiost_utv/result.json), or 'compare' for the "
                   "study's [compare] design.")
@click.option("--out", "out", required=True, type=click.Path(file_okay=False), help="Output directory.")
@click.option("--depths", default=None, metavar="LO:HI:N|D1,D2,...",
              help="Trench depths (units allowed: 50mm:600mm:12); default 20 depths up to 2R.")
@_SCENARIOS
@click.option("--set", "pairs", multiple=True, metavar="NAME=VALUE", help="Fix an input of the study.")
@_WORKERS
@_SCHEDULER
@_FORMATS
def envelope(study, source, out, depths, scenario_file, pairs, workers, scheduler, formats):
    """Operating envelope of a given machine: the fastest feasible advance at each depth in each
    scenario, its production and what stops it (one GP per point, cvxpy + Clarabel).

    Writes the envelope's report (envelope.html, .md with its plot, .pdf), every point as
    envelope-points.csv (SI, with its sidecar), envelope.xlsx and envelope.json.
    """
    from .envelope import operating_envelope
    from .report.envelope import envelope_report

    s = _study_with_scenarios(study, pairs, scenario_file)
    design = _design_source(source, s)
    chosen = _formats(formats)
    grid = _depths(depths)
    _output_dir(out)
    with _holding(out):
        env = operating_envelope(s, design, grid, workers=workers, scheduler=scheduler)
        table = env.operator_table()
        click.echo(table.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
        report = envelope_report(env, depth=s.parameters.get("d"), study_path=getattr(s, "path", "") or "")
        for path in _write_report_files(report, out, chosen):
            click.echo(str(path))
    return 0


# -- robust sizing: one machine for the route ---------------------------------------------------
@cli.command()
@click.argument("study", metavar="STUDY.toml")
@click.option("--out", "out", required=True, type=click.Path(file_okay=False), help="Output directory.")
@_SCENARIOS
@click.option("--set", "pairs", multiple=True, metavar="NAME=VALUE", help="Fix an input or limit of the study.")
@_METHOD
@_FORMATS
@click.option("--own/--no-own", default=True, show_default=True,
              help="Also size each section on its own (trenchopt batch): what robustness costs.")
@click.option("--fronts/--no-fronts", default=True, show_default=True,
              help="Compute the study's fronts of the route ([[pareto.front]] naming route_time).")
@click.option("--points", type=click.IntRange(3, 500), default=None, help="Points per front (default: the study's).")
@click.option("--envelope/--no-envelope", "with_envelope", default=True, show_default=True,
              help="The machine's operating envelope over the route, in the report.")
@click.option("--depths", default=None, metavar="LO:HI:N|D1,D2,...", help="Depths of the envelope (as for envelope).")
@_WORKERS
@_SCHEDULER
@click.option("--progress/--no-progress", default=None, help="Progress bars (default: on a terminal only).")
def robust(study, out, scenario_file, pairs, method, formats, own, fronts, points, with_envelope, depths, workers,
           scheduler, progress):
    """One machine for every section of the study's route: the lexicographic, exact-integer
    optimum with each section at its own operating point; what sizes what; what robustness
    costs against each section sized on its own; the fronts of the route; the design review.

    Writes the report (robust.*, the envelope's points among its data) and result.json (last;
    `trenchopt envelope --design` reads it). Exit codes: 0 solved, 2 bad input, 3 no machine
    meets the route, 4 solver failure.
    """
    from pathlib import Path

    from .interrupts import check as check_interrupted
    from .report.files import DATA, render_files
    from .report.robust import robust_report
    from .route import route_front, route_fronts, with_own_optima
    from .sizing.robust import robust_optimize
    from .storage.atomic import write_bytes_atomic

    s = _study_with_scenarios(study, pairs, scenario_file)
    chosen = _formats(formats)
    grid = _depths(depths)
    _output_dir(out)
    with _holding(out):
        result = robust_optimize(s, method=method)
        if own:
            result = with_own_optima(result, s, method=method, workers=workers, scheduler=scheduler, progress=progress)
        computed = []
        if fronts and result.success:
            for spec in route_fronts(s):
                computed.append(route_front(s.with_limits(**spec.limits), spec.objectives, points or spec.points,
                                            method=method, progress=progress))
        env = None
        if with_envelope and result.success:
            from .envelope import operating_envelope

            env = operating_envelope(s, result.machine, grid, workers=workers, scheduler=scheduler)
        report = robust_report(result, study=s, fronts=computed, envelope=env)
        files = render_files(report, chosen + DATA) + [("result.json", result.to_json().encode("utf-8"))]
        check_interrupted()
        click.echo(str(result))
        for front in computed:
            click.echo(f"\nfront of the route, {' vs '.join(front.objectives)}: {len(front.optimal)} Pareto-optimal "
                       f"of {len(front.results)} points, knee point {front.knee}, {front.wall_time:.2f} s")
        for name, data in files:
            click.echo(str(write_bytes_atomic(Path(out) / name, data)))
    return {"optimal": 0, "infeasible": 3}.get(result.status, 4)


# -- reliability-based sizing --------------------------------------------------------------------
def _with_targets(s, betas, pfs):
    """The study with the targets given on the command line (each replaces the study's own)."""
    from .uncertainty.targets import with_target

    for option, pairs in (("--beta-target", betas), ("--pf-target", pfs)):
        for pair in pairs:
            name, sep, value = pair.partition("=")
            try:
                number = float(value)
            except ValueError:
                number = None
            if not sep or not name.strip() or number is None:
                raise InputError(f"{option} {pair!r}: expected CONSTRAINT=NUMBER, e.g. "
                                 + ("drawbar_pull=3" if option == "--beta-target" else "drawbar_pull=1e-3"))
            kind = "beta_target" if option == "--beta-target" else "pf_target"
            s = with_target(s, name.strip(), **{kind: number})
    return s


def _reliable_status(optimum) -> int:
    return {"optimal": 0, "infeasible": 3}.get(optimum.status, 4)


@cli.command()
@click.argument("study", metavar="STUDY.toml")
@click.option("--set", "pairs", multiple=True, metavar="NAME=VALUE", help="Fix an input of the study.")
@click.option("--beta-target", "betas", multiple=True, metavar="CONSTRAINT=BETA",
              help="A target reliability index for a constraint (replaces the study's), e.g. drawbar_pull=3.")
@click.option("--pf-target", "pfs", multiple=True, metavar="CONSTRAINT=PF",
              help="A target failure probability for a constraint, e.g. drive_torque=1e-3.")
@_METHOD
@click.option("--check/--no-check", default=True, show_default=True,
              help="Sample the reliable design: each target's pf against FORM's, every row's, Sobol' indices.")
@click.option("--samples", default="1e6", show_default=True, help="Samples of the check.")
@click.option("--sampling", type=click.Choice(["mc", "qmc"]), default="mc", show_default=True,
              help="Pseudo-random Monte Carlo (exact binomial intervals) or scrambled Sobol' replicates.")
@click.option("--seed", type=int, default=20171016, show_default=True, help="Seed of the check's sampling.")
@click.option("--sobol/--no-sobol", default=True, show_default=True, help="Sobol' indices in the check.")
@click.option("--out", "out", default=None, type=click.Path(file_okay=False),
              help="Write the design review (reliable against nominal optimum) and result.json here.")
@_FORMATS
@click.option("--json", "as_json", is_flag=True, help="Print the result as JSON.")
def reliable(study, pairs, betas, pfs, method, check, samples, sampling, seed, sobol, out, formats, as_json):
    """The reliability-based optimum: the least-mass (then least-torque) integer design whose
    targeted constraints meet their target reliability (SORA with inverse FORM), beside the
    nominal optimum, checked by sampling. Targets come from the study
    (drawbar_pull = { beta_target = 3.0 }) or from --beta-target / --pf-target.

    Exit codes: 0 solved, 2 bad input, 3 infeasible, 4 solver failure or not converged.
    """
    import contextlib

    from .uncertainty.rbdo import check_reliability, reliable_optimum

    s = _load_study(study)
    for name, value in _assignments(pairs).items():
        s = s.fix(name, value)
    s = _with_targets(s, betas, pfs)
    count = _count(samples, "--samples")
    if check:
        from .uncertainty.sampling import MAX_SAMPLES, MIN_SAMPLES

        if not MIN_SAMPLES <= count <= MAX_SAMPLES:  # before the sizing, not after it
            raise InputError(f"--samples {samples}: out of range, valid is {MIN_SAMPLES} <= samples <= {MAX_SAMPLES}")
    if out is not None:
        chosen = _formats(formats)
        _output_dir(out)
    with _holding(out) if out is not None else contextlib.nullcontext():
        optimum = reliable_optimum(s, method=method)
        if check and optimum.success:
            optimum = check_reliability(s, optimum, samples=count, sampling=sampling, seed=seed, sobol=sobol)
        click.echo(optimum.to_json() if as_json else str(optimum))
        if out is not None and optimum.success:
            from pathlib import Path

            from .interrupts import check as check_interrupted
            from .report.files import render_files
            from .report.reliable import reliable_report
            from .storage.atomic import write_bytes_atomic

            files = render_files(reliable_report(optimum, study=s), chosen + ("csv", "json"))
            files.append(("result.json", optimum.sizing.to_json().encode("utf-8")))  # last: the design
            check_interrupted()
            for name, data in files:
                click.echo(str(write_bytes_atomic(Path(out) / name, data)), err=as_json)
    return _reliable_status(optimum)


def _reliability_fronts(s, out, chosen, method, points) -> None:
    """`trenchopt pareto`'s fronts of an objective against a constraint's reliability index."""
    from pathlib import Path

    from .interrupts import check as check_interrupted
    from .report.files import write_files
    from .report.reliable_front import reliability_front_report
    from .uncertainty.reliability_front import front_name, reliability_front

    for spec in s.reliability_fronts:
        target = Path(out) / front_name(spec)
        front = reliability_front(s, spec, points or spec.points, method=method)
        check_interrupted()
        write_files(reliability_front_report(front), target, chosen + ("csv", "json"))
        click.echo(f"{front}\n  -> {target}/")


INTERRUPTED = 130  # the exit code of a run stopped by Ctrl-C (128 + SIGINT)


def main(argv=None) -> int:
    """Entry point: runs the CLI, turns a TrenchoptError into one line and its exit code, and
    Ctrl-C into one line and exit code 130 (also where CasADi swallowed it: ``interrupts``)."""
    import shlex

    from .interrupts import check as check_interrupted, received, strict, watch

    watch()
    args = sys.argv[1:] if argv is None else list(argv)
    try:
        with strict():
            code = cli.main(args=args, prog_name="trenchopt", standalone_mode=False,
                            obj={"command": shlex.join(["trenchopt", *args])})
            check_interrupted()
    except TrenchoptError as err:
        click.echo(f"trenchopt: error: {err}", err=True)
        return err.exit_code
    except (click.exceptions.Abort, KeyboardInterrupt):
        click.echo("trenchopt: interrupted", err=True)
        return INTERRUPTED
    except OSError as err:  # an output that cannot be written: the user's path, one line
        click.echo(f"trenchopt: error: {err.filename or ''}: {err.strerror or err}", err=True)
        return 2
    except click.ClickException as err:
        err.show()
        return err.exit_code
    except Exception:
        if received():  # the interrupt, come back through a C extension as another error
            click.echo("trenchopt: interrupted", err=True)
            return INTERRUPTED
        raise
    return code if isinstance(code, int) else 0


def entry() -> None:
    # A process pool's resource tracker (a process of its own, writing to this one's stderr)
    # warns at its end of each semaphore still registered then, and removes it. An interrupted
    # run ends with os._exit while its workers are killed mid-case, and such a warning came
    # after "interrupted" in two full test runs (the batch's Ctrl-C on a pool): four lines that
    # are not the user's business. The tracker takes this process's warning options when it
    # starts (with the first pool), so it is told here to keep them to itself; it still
    # removes what is left.
    sys.warnoptions.append("ignore::UserWarning:multiprocessing.resource_tracker")
    code = main()
    if code == INTERRUPTED:
        _end_interrupted()
    sys.exit(code)


def _end_interrupted() -> None:
    """End an interrupted run at once. What it wrote is flushed and closed already (by main's
    handlers and the runs' own finally blocks), so the process ends without the interpreter's
    teardown, which spends 0.1-0.3 s freeing CasADi's and numba's libraries; multiprocessing's
    exit work still runs (it ends a pool's helper processes and removes their directory), and so
    does the end of a compile still running (sizing/compiled.py)."""
    import multiprocessing.util
    import os

    multiprocessing.util._exit_function()
    compiling = sys.modules.get("trenchopt.sizing.compiled")  # a compile in the background: stopped, its files removed
    if compiling is not None:
        compiling.end_builds()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(INTERRUPTED)


if __name__ == "__main__":
    entry()
