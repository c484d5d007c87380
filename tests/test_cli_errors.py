"""Bad inputs at the CLI's edges: one line on stderr naming what is wrong, exit code 2, no traceback."""
from __future__ import annotations

import json
import subprocess
import sys

import pytest

from sizing_studies import REFERENCE


def _run(*args):
    return subprocess.run([sys.executable, "-m", "trenchopt.cli", *args], capture_output=True, text=True)


def _one_line_error(proc, *words):
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    assert "Traceback" not in proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, lines
    for w in words:
        assert w in lines[0]


def test_missing_study_file(tmp_path):
    _one_line_error(_run("optimize", str(tmp_path / "nope.toml")), "nope.toml")


def test_malformed_toml(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[study\nname = 1")
    _one_line_error(_run("optimize", str(bad)), "bad.toml", "TOML")


def test_bad_set_on_optimize():
    _one_line_error(_run("optimize", str(REFERENCE), "--set", "R=3kN"), "R")
    _one_line_error(_run("optimize", str(REFERENCE), "--set", "Rx=3"), "Rx")


def test_unwritable_output_directory(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    _one_line_error(_run("report", str(REFERENCE), "--out", str(blocker / "out"), "--no-front"), "--out")
    _one_line_error(_run("pareto", str(REFERENCE), "--out", str(blocker / "out")), "--out")


def test_report_of_a_json_that_is_not_a_result(tmp_path):
    path = tmp_path / "x.json"
    path.write_text(json.dumps({"hello": 1}))
    _one_line_error(_run("report", str(path), "--out", str(tmp_path / "o")), "x.json")
    path.write_text("{not json")
    _one_line_error(_run("report", str(path), "--out", str(tmp_path / "o")), "x.json")


def test_bad_format():
    _one_line_error(_run("report", str(REFERENCE), "--out", "/tmp/x", "--format", "docx"), "--format")


@pytest.mark.parametrize("pair", ["f=1 rev/s", "f=60rpm", "f=1Hz"])
def test_rotational_units_on_the_command_line(pair, capsys):
    from trenchopt.cli import main

    assert main(["analyze", "--preset", "table1", "--set", pair, "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["u_t"] == pytest.approx(2 * 3.141592653589793 * 0.25)
