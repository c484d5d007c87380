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


def main(argv=None) -> int:
    """Entry point: runs the CLI, turns a TrenchoptError into one line and its exit code."""
    try:
        cli.main(args=argv, prog_name="trenchopt", standalone_mode=False)
    except TrenchoptError as err:
        click.echo(f"trenchopt: error: {err}", err=True)
        return err.exit_code
    except click.exceptions.Abort:
        click.echo("trenchopt: interrupted", err=True)
        return 130
    except click.ClickException as err:
        err.show()
        return err.exit_code
    return 0


def entry() -> None:
    sys.exit(main())


if __name__ == "__main__":
    entry()
