"""The command line: the only place that knows about argv, exit codes and terminals.

Exit codes: 0 done, 2 bad input, 3 infeasible, 4 solver failure. Heavy modules (cvxpy,
matplotlib, pandas, pint) are imported inside the commands, so ``trenchopt --help`` stays fast.
"""
from __future__ import annotations

import json
import sys

import click

from . import __version__
from .errors import InputError, TrenchoptError


def _assignments(pairs: tuple[str, ...]) -> dict[str, str]:
    values = {}
    for pair in pairs:
        name, sep, value = pair.partition("=")
        if not sep or not name.strip() or not value.strip():
            raise InputError(f"--set {pair!r}: expected NAME=VALUE, e.g. f=60rpm")
        values[name.strip()] = value.strip()
    return values


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(__version__, prog_name="trenchopt")
def cli():
    """Size rock-cutting drums for underwater tracked vehicles (Vu et al. 2017 model)."""


@cli.command()
@click.option("--set", "pairs", multiple=True, metavar="NAME=VALUE",
              help="An input, SI or with a unit: R=250mm, f=60rpm, k_theta=0.7178kN.")
@click.option("--preset", type=click.Choice(["table1"]), default=None,
              help="Start from the paper's Table 1 machine (assumed values stated in trenchopt.reference).")
@click.option("--json", "as_json", is_flag=True, help="Print every output in SI as a JSON object.")
def analyze(pairs, preset, as_json):
    """Every output of the model at one operating point."""
    from .model import analyze as run

    inputs = {}
    if preset == "table1":
        from .reference import TABLE1

        inputs.update(TABLE1)
    inputs.update(_assignments(pairs))
    outputs = run(inputs)
    if as_json:
        click.echo(json.dumps(outputs, indent=2))
        return
    from .report.text import display_rows, format_table

    click.echo(format_table(display_rows(outputs), headers=("name", "value", "unit", "quantity")))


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
    result = run(s, method=method)
    report = None
    if bound and result.success:
        from .sizing.convex import bound_sweep

        report = bound_sweep(s, result)
    if as_json:
        data = result.to_dict()
        if report is not None:
            data["gp_bound"] = report.to_dict()
        click.echo(json.dumps(data, indent=2))
    else:
        click.echo(str(result))
        if report is not None:
            click.echo("\n" + str(report))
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


def _exit_status(result) -> int:
    return {"optimal": 0, "feasible": 0, "infeasible": 3}.get(result.status, 4)


def main(argv=None) -> int:
    """Entry point: runs the CLI, turns a TrenchoptError into one line and its exit code."""
    try:
        code = cli.main(args=argv, prog_name="trenchopt", standalone_mode=False)
    except TrenchoptError as err:
        click.echo(f"trenchopt: error: {err}", err=True)
        return err.exit_code
    except click.exceptions.Abort:
        click.echo("trenchopt: interrupted", err=True)
        return 130
    except click.ClickException as err:
        err.show()
        return err.exit_code
    return code if isinstance(code, int) else 0


def entry() -> None:
    sys.exit(main())


if __name__ == "__main__":
    entry()
