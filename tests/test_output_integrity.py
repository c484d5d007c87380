"""One run per output directory, files that belong together, results read back only when whole.

A second run on an output directory refuses at once naming the holder, a kill -9 never blocks
the next run, leftovers of interrupted writes are swept by the next run that holds the lock,
`report` writes result.json last and resumes its front, a checkpoint is read back only if every
point in it is a whole result of its own study, and a result.json is read back only if it is a
whole, consistent result of a compatible trenchopt (each failure: one line naming the file and
the field, exit 2).
"""
from __future__ import annotations

import json
import math
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from trenchopt.pareto import REFINE_RESOLUTION

from trenchopt.cli import main
from trenchopt.errors import InputError
from trenchopt.jsonable import dumps, loads
from trenchopt.storage.atomic import remove_leftovers, write_text_atomic
from trenchopt.storage.lock import LOCK_NAME, OutputInUse, _holder_text, output_lock

from sizing_studies import REFERENCE


def _small_study(tmp_path, points: int = 4, note: str = "") -> Path:
    """The reference study with its first front only (mass against production), `points` points;
    `note` (a comment) makes it another study file (another hash), with the same numbers."""
    text = REFERENCE.read_text().replace("points = 25", f"points = {points}\nrefine = 0")
    text = text[:text.index("# mass against rated drive torque")] + text[text.index("# The paper's own machine"):]
    text += f"# {note}\n" if note else ""
    path = tmp_path / f"small{len(list(tmp_path.glob('small*.toml')))}.toml"
    path.write_text(text)
    return path


def _cli(*args) -> list[str]:
    return [sys.executable, "-m", "trenchopt.cli", *map(str, args)]


def _wait_for(predicate, proc, seconds=60.0):
    deadline = time.monotonic() + seconds
    while not predicate():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline
        time.sleep(0.01)


def _one_line(text: str) -> str:
    lines = text.strip().splitlines()
    assert len(lines) == 1, lines
    assert "Traceback" not in text
    return lines[0]


# -- the lock ----------------------------------------------------------------------------------
_HOLD = """
import sys, time
from trenchopt.storage.lock import output_lock
with output_lock(sys.argv[1], command="holder-command --out x"):
    print("held", flush=True)
    time.sleep(float(sys.argv[2]))
"""


def _holder(directory, seconds=30.0):
    proc = subprocess.Popen([sys.executable, "-c", _HOLD, str(directory), str(seconds)], stdout=subprocess.PIPE,
                            text=True)
    assert proc.stdout.readline().strip() == "held"
    return proc


def test_a_held_directory_refuses_at_once_naming_its_holder_and_is_not_swept(tmp_path):
    leftover = tmp_path / ".design.html.k2j4h5g6.tmp"
    holder = _holder(tmp_path)
    try:
        leftover.write_text("a write in progress")
        t0 = time.monotonic()
        with pytest.raises(OutputInUse) as err:
            with output_lock(tmp_path):
                pytest.fail("entered a directory another process holds")
        assert time.monotonic() - t0 < 1.0
        message = str(err.value)
        assert "\n" not in message
        for part in (str(tmp_path), f"pid {holder.pid}", socket.gethostname(), "'holder-command --out x'",
                     "started 20"):
            assert part in message, message
        assert leftover.exists()  # only the holder may sweep the directory
    finally:
        holder.kill()
        holder.wait()
    with output_lock(tmp_path):  # killed: the OS released its lock
        assert not leftover.exists()


def test_a_record_of_a_dead_holder_is_not_believed(tmp_path):
    path = tmp_path / LOCK_NAME
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    record = {"pid": int(dead.stdout), "host": socket.gethostname(), "command": "trenchopt pareto old",
              "started": "2026-01-01T00:00:00+00:00"}
    path.write_text(json.dumps(record))
    assert _holder_text(path, patience=0.05) == "its pid is not recorded yet"
    path.write_text(json.dumps({**record, "pid": os.getpid()}))
    assert _holder_text(path, patience=0.05).startswith(f"pid {os.getpid()} on {socket.gethostname()}")
    path.write_text('{"pid": 12')  # cut short
    assert _holder_text(path, patience=0.05) == "its pid is not recorded yet"


def test_the_lock_is_reentrant_in_one_process_and_frees_the_directory(tmp_path):
    with output_lock(tmp_path) as held:
        with output_lock(tmp_path / "."):
            assert held == tmp_path
        assert (tmp_path / LOCK_NAME).read_text()  # the record stays while the outer block holds it
    assert (tmp_path / LOCK_NAME).read_text() == ""  # released: no record left to mislead
    assert _holder(tmp_path, seconds=0.0).wait() == 0  # and another process takes the directory


def test_leftovers_of_interrupted_atomic_writes_are_removed_and_nothing_else(tmp_path):
    sub = tmp_path / "front_mass_vs_vdot"
    deep = sub / "deeper"
    deep.mkdir(parents=True)
    ours = [tmp_path / ".design.md.a1b2c3d4.tmp", sub / ".checkpoint.jsonl.zz_9xy0a.tmp"]
    theirs = [tmp_path / ".notes.tmp", tmp_path / "draft.tmp", tmp_path / ".design.md.abc.tmp",
              deep / ".design.md.a1b2c3d4.tmp", tmp_path / "design.md"]
    for p in ours + theirs:
        p.write_text("x")
    (tmp_path / ".link.a1b2c3d4.tmp").symlink_to(tmp_path / "design.md")
    removed = remove_leftovers(tmp_path)
    assert sorted(removed) == sorted(ours)
    assert all(p.exists() for p in theirs) and (tmp_path / ".link.a1b2c3d4.tmp").is_symlink()


def test_the_temporary_name_of_an_atomic_write_is_what_remove_leftovers_removes(tmp_path, monkeypatch):
    """A write killed before its rename leaves exactly the kind of file the next run sweeps."""
    import trenchopt.storage.atomic as atomic

    def killed(src, dst):
        raise SystemExit("killed")  # stands for kill -9 between write and rename...

    monkeypatch.setattr(atomic.os, "replace", killed)
    monkeypatch.setattr(atomic.os, "unlink", lambda p: None)  # ...which runs no cleanup
    with pytest.raises(SystemExit):
        write_text_atomic(tmp_path / "design.md", "new")
    monkeypatch.undo()
    (left,) = tmp_path.iterdir()
    assert remove_leftovers(tmp_path) == [left]


def test_two_pareto_runs_on_one_output(tmp_path):
    """The second run refuses in one line naming the first, which goes on; the first's checkpoint
    holds only its own study's points (today's failure: one header, both studies' points)."""
    a = _small_study(tmp_path)
    b = _small_study(tmp_path, note="another study")
    out = tmp_path / "out"
    checkpoint = out / "front_mass_vs_vdot" / "checkpoint.jsonl"
    first = subprocess.Popen(_cli("pareto", a, "--out", out, "--format", "md"), stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    _wait_for(checkpoint.exists, first)
    second = subprocess.run(_cli("pareto", b, "--out", out, "--format", "md"), capture_output=True, text=True)
    assert second.returncode == 2
    line = _one_line(second.stderr)
    assert f"pid {first.pid} on {socket.gethostname()}" in line and f"trenchopt pareto {a}" in line, line
    assert first.poll() is None  # refused while the first still ran
    assert first.wait(timeout=120) == 0, first.stderr.read()
    entries = [json.loads(x) for x in checkpoint.read_text().splitlines()]
    assert entries[-1] == {"complete": True} and len(entries) == 1 + 2 + 4 + 1
    assert all(e["result"]["study_hash"] == entries[0]["study_hash"] for e in entries if "index" in e)


def test_a_holder_killed_with_kill_9_does_not_block_and_is_not_named(tmp_path):
    killed = _holder(tmp_path)
    killed.send_signal(signal.SIGKILL)
    killed.wait()
    assert f'"pid": {killed.pid}' in (tmp_path / LOCK_NAME).read_text()  # its record is still there...
    holder = _holder(tmp_path)  # ...but the OS freed its lock
    try:
        with pytest.raises(OutputInUse) as err:
            with output_lock(tmp_path):
                pass
        assert f"pid {holder.pid} " in str(err.value) and f"pid {killed.pid} " not in str(err.value)
    finally:
        holder.kill()
        holder.wait()


# -- report: resume, restart, result.json last -------------------------------------------------
@pytest.fixture
def recorded_writes(monkeypatch):
    """The names of the files written atomically, in order; `fail_at` makes the k-th write a Ctrl-C."""
    import trenchopt.storage.atomic as atomic

    real = atomic.write_bytes_atomic
    log = {"names": [], "fail_at": None}

    def recording(path, data):
        log["names"].append(Path(path).name)
        if len(log["names"]) == log["fail_at"]:
            raise KeyboardInterrupt
        return real(path, data)

    monkeypatch.setattr(atomic, "write_bytes_atomic", recording)
    return log


def test_report_writes_result_json_last(tmp_path, recorded_writes, capsys):
    study = _small_study(tmp_path)
    out = tmp_path / "out"
    args = ["report", str(study), "--out", str(out), "--format", "md", "--no-compare", "--no-front"]
    out.mkdir()
    (out / ".design.md.q1w2e3r4.tmp").write_text("left by a kill -9 between write and rename")
    assert main(args) == 0
    assert not list(out.glob("*.tmp"))  # swept by the run that holds the directory
    names = recorded_writes["names"]
    assert names[-1] == "result.json" and {"design.md", "design.json", "design-torque.png"} <= set(names[:-1])
    capsys.readouterr()
    # Ctrl-C while the files are written: result.json (last) stays the old one, no temporary file
    before = (out / "result.json").stat().st_mtime_ns
    recorded_writes.update(names=[], fail_at=3)
    assert main(args) == 130
    assert _one_line(capsys.readouterr().err) == "trenchopt: interrupted"
    assert (out / "result.json").stat().st_mtime_ns == before
    assert not list(out.rglob("*.tmp"))


def test_report_resumes_or_restarts_its_front(tmp_path, capsys):
    study = _small_study(tmp_path)
    out = tmp_path / "out"
    args = ["report", str(study), "--out", str(out), "--format", "md", "--no-compare"]
    assert main(args) == 0
    checkpoint = out / "front_mass_vs_vdot" / "checkpoint.jsonl"
    lines = checkpoint.read_text().splitlines()
    checkpoint.write_text("\n".join(lines[:4]) + "\n" + lines[4][:100])  # interrupted inside point 3
    capsys.readouterr()
    assert main(args) == 2
    assert "--resume to continue it, --restart to discard it" in _one_line(capsys.readouterr().err)
    assert main([*args, "--resume", "--restart"]) == 2
    assert "--resume and --restart" in _one_line(capsys.readouterr().err)
    assert main([*args, "--resume"]) == 0
    assert "design-front.png" in capsys.readouterr().out
    assert checkpoint.read_text().splitlines()[1:4] == lines[1:4]  # the three points read back
    assert len(checkpoint.read_text().splitlines()) == len(lines)
    assert json.loads(checkpoint.read_text().splitlines()[-1]) == {"complete": True}


# -- checkpoints -------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def reference_study():
    from trenchopt.study import Study

    return Study.from_toml(REFERENCE)


@pytest.fixture(scope="module")
def checked(reference_study):
    """A whole result without a solve: the paper's machine checked against the reference study."""
    from trenchopt.sizing.solve import check

    return check(reference_study, reference_study.compare[1])


def _checkpoint(path, study, resume=False, restart=False):
    from trenchopt.pareto import _Checkpoint

    return _Checkpoint(path, study, ("mass", "-vdot"), 4, resume, restart)


def _header(study):
    from trenchopt import __version__

    from trenchopt.pareto import FORMAT

    return {"trenchopt_front": FORMAT, "study_hash": study.hash, "objectives": ["mass", "-vdot"], "points": 4,
            "refine": [0, REFINE_RESOLUTION],
            "version": __version__}


def _entry(index, result):
    return {"index": index, "kind": "anchor" if index < 2 else "sweep", "eps": {}, "result": result.to_dict()}


def _write_lines(path, entries, tail=""):
    path.write_text("".join(json.dumps(e) + "\n" for e in entries) + tail)


def test_a_header_cut_inside_its_first_line_is_an_unstarted_sweep(tmp_path, reference_study):
    path = tmp_path / "checkpoint.jsonl"
    header = json.dumps(_header(reference_study))
    for resume in (False, True):
        path.write_text(header[: len(header) // 2])  # killed while writing the header
        record = _checkpoint(path, reference_study, resume=resume)
        assert record.resumed == 0
        assert path.read_text() == header + "\n"
    path.write_text("")
    assert _checkpoint(path, reference_study, resume=True).resumed == 0


def test_every_refusal_names_a_flag_that_gets_past_it(tmp_path, reference_study, checked):
    """No loop between two messages: in every state, the flag a refusal names is accepted."""
    path = tmp_path / "checkpoint.jsonl"
    other = reference_study.with_limits(P_max=280e3)
    other_point = _entry(0, checked)
    other_point["result"]["study_hash"] = other.hash
    states = {
        "unfinished, this front": [_header(reference_study), _entry(0, checked)],
        "unfinished, another study": [_header(other), other_point],
        "finished, another study": [_header(other), other_point, {"complete": True}],
        "not a checkpoint": [{"hello": 1}, {"world": 2}],
    }
    for state, lines in states.items():
        for resume in (False, True):
            _write_lines(path, lines)
            try:
                _checkpoint(path, reference_study, resume=resume)
                continue
            except InputError as err:
                message = str(err)
            assert "\n" not in message
            flags = [f for f in ("--resume", "--restart") if f in message]
            assert flags, (state, message)
            for flag in flags:
                _write_lines(path, lines)
                _checkpoint(path, reference_study, resume=flag == "--resume", restart=flag == "--restart")


@pytest.mark.parametrize("earlier", [1, 2, 3, 4, 5, 6, 7, 8])
def test_a_checkpoint_of_an_earlier_format_is_not_resumed(tmp_path, reference_study, checked, earlier):
    """Format 1 did not record the roots from the other anchors, format 2 solved its points in
    another order (before the skeleton), format 3 gave no point a root from its neighbour on the
    other side, so their points would start the next ones differently from the run that wrote
    them; format 4 solved on only the best of a continuous search's roots held on an edge of R
    (its m, n fixed fronts may hold the heavier points); format 5 solved the relaxations' warm
    solves by Ipopt (the interior point leaves m and n elsewhere, and the points after start
    differently); format 6 had no roots from the intervals' roots held on an edge, and Newton
    stepped along rounding (other relaxations, other roots carried on); format 7 solved the
    slivers by Ipopt and carried a root from the start; format 8 sent the interior point's
    optima at degenerate vertices to Ipopt: refused, with the way past it."""
    path = tmp_path / "checkpoint.jsonl"
    _write_lines(path, [{**_header(reference_study), "trenchopt_front": earlier}, _entry(0, checked)])
    with pytest.raises(InputError, match="records an unfinished sweep of another study or front .*--restart"):
        _checkpoint(path, reference_study, resume=True)


def test_a_point_of_another_study_in_a_checkpoint_is_an_error(tmp_path, reference_study, checked):
    """What two concurrent runs without the lock would write: one header, both studies' points."""
    path = tmp_path / "checkpoint.jsonl"
    other = _entry(1, checked)
    other["result"]["study_hash"] = "0123456789abcdef"
    _write_lines(path, [_header(reference_study), _entry(0, checked), other])
    with pytest.raises(InputError, match=r"line 3: a point of another study \(hash 0123456789abcdef\)"):
        _checkpoint(path, reference_study, resume=True)
    _write_lines(path, [_header(reference_study), _entry(0, checked), _entry(0, checked)])
    with pytest.raises(InputError, match="line 3: point 0 recorded twice"):
        _checkpoint(path, reference_study, resume=True)


_NLP = {"z": [0.1], "lam_g": [0.0], "lam_x": [0.0], "f": 1.0, "status": "Solve_Succeeded", "success": True,
        "iterations": 3}  # a whole NLP solution, as a checkpoint records it (a root of it damaged below)


@pytest.mark.parametrize("damage, words", [
    (lambda e: e["result"].pop("design"), "line 2: result design: missing"),
    (lambda e: e["result"].update(law="magic"), "line 2: result law: 'magic' is unknown"),
    (lambda e: e["result"]["outputs"].update(R="NaN"), "line 2: result outputs.R: expected a number"),
    (lambda e: e.update(index=-1), "line 2: index -1 is not a point number"),
    (lambda e: e.pop("result"), "line 2: not a point of a front"),
    (lambda e: e.update(nlp={"z": ["x"], "lam_g": [], "lam_x": [], "f": 1.0, "status": "Solve_Succeeded",
                             "success": True, "iterations": 3}), "line 2: its NLP solution (nlp) is not numbers"),
    (lambda e: e.update(nlp={**_NLP, "roots": [{"other_anchor": True, **_NLP}]}), "line 2: its NLP solution (nlp) is not"),
    (lambda e: e.update(nlp={**_NLP, "roots": [{"other_anchor": 0, "R": [0.2, 0.3], **_NLP}]}),
     "line 2: its NLP solution (nlp) is not"),
    (lambda e: e.update(nlp={**_NLP, "roots": [{"R": [0.2], **_NLP}]}), "line 2: its NLP solution (nlp) is not"),
    (lambda e: e.update(nlp={**_NLP, "roots": [{**_NLP}]}), "line 2: its NLP solution (nlp) is not"),
])
def test_a_checkpoint_line_with_a_broken_result_is_one_line_naming_it(tmp_path, reference_study, checked, damage,
                                                                      words):
    path = tmp_path / "checkpoint.jsonl"
    entry = _entry(0, checked)
    damage(entry)
    _write_lines(path, [_header(reference_study), entry, _entry(1, checked)])
    with pytest.raises(InputError) as err:
        _checkpoint(path, reference_study, resume=True)
    assert words in str(err.value) and "--restart" in str(err.value) and "\n" not in str(err.value)


def test_a_broken_complete_line_is_an_error_and_a_cut_last_line_is_not(tmp_path, reference_study, checked):
    path = tmp_path / "checkpoint.jsonl"
    good = json.dumps(_entry(1, checked))
    _write_lines(path, [_header(reference_study), _entry(0, checked)], tail=good[: len(good) // 3])
    record = _checkpoint(path, reference_study, resume=True)
    assert record.resumed == 1 and path.read_text().count("\n") == 2  # the cut line is gone
    _write_lines(path, [_header(reference_study)], tail=good[: len(good) // 3] + "\n")
    with pytest.raises(InputError, match="line 2: not a JSON line"):
        _checkpoint(path, reference_study, resume=True)


# -- result.json read back ---------------------------------------------------------------------
@pytest.fixture(scope="module")
def optimal(reference_study):
    from trenchopt.sizing.solve import optimize

    return optimize(reference_study)


def test_results_of_every_kind_survive_their_round_trip(optimal, checked, reference_study):
    from trenchopt.sizing.result import SizingResult
    from trenchopt.sizing.solve import optimize

    infeasible = optimize(reference_study.fix("C_T", 0.3).fix("M_b_max", 1000.0))
    assert infeasible.status == "infeasible" and infeasible.diagnosis
    for result in (optimal, checked, infeasible):
        data = json.loads(result.to_json())
        assert data["trenchopt_version"]
        back = SizingResult.from_dict(data)
        assert back.to_dict() == result.to_dict()


def _drop(key):
    def drop(d):
        del d[key]
    return drop


_CORRUPTIONS = {  # name: (change to the data in place, or the data that replaces it; words of the message)
    "missing key": (_drop("constraints"), "constraints: missing"),
    "missing version": (_drop("trenchopt_version"), "trenchopt_version: missing"),
    "wrong version": (lambda d: d.update(trenchopt_version="9.0.0"), "written by trenchopt 9.0.0"),
    "wrong type": (lambda d: d.update(outputs=[1, 2]), "outputs: expected an object, got a list"),
    "NaN string": (lambda d: d["outputs"].update(H="NaN"), "outputs.H: expected a number, got a string 'NaN'"),
    "boolean number": (lambda d: d["design"].update(m=True), "design.m: expected a number, got a boolean"),
    "unknown law": (lambda d: d.update(law="magic"), "law: 'magic' is unknown (valid: given, specific_energy)"),
    "unknown constraint": (lambda d: d["constraints"][0].update(name="grip"), "constraints[0].name: 'grip'"),
    "unknown quantity": (lambda d: d["outputs"].update(ZZ=1.0), "outputs.ZZ: 'ZZ' is not a registered"),
    "unknown field": (lambda d: d.update(desing={}), "desing: unknown field"),
    "empty outputs": (lambda d: d.update(outputs={}), "outputs: no value of"),
    "success with status infeasible": (lambda d: d.update(status="infeasible"), "success: true with status"),
    "unknown status": (lambda d: d.update(status="great"), "status: 'great' is unknown"),
    "half an integer": (lambda d: (d["design"].update(m=14.5), d["outputs"].update(m=14.5)),
                        "design.m: 14.5 is not a whole number"),
    "design unlike outputs": (lambda d: d["design"].update(R=0.3), "design.R: 0.3 is not outputs.R"),
    "margin unlike limit - value": (lambda d: d["constraints"][0].update(margin=1.0), "constraints[0].margin"),
    "no geometry rows": (lambda d: d.update(constraints=d["constraints"][:1]), "constraints: no row ballast"),
    "not an object": (lambda d: [], "a result is a JSON object, not a list"),
}
_FILES = {  # name: (how the file's text is damaged, words)
    "NaN literal": (lambda text: text.replace('"H": ', '"H": NaN, "H_": ', 1), "NaN is not a JSON value"),
    "overflowing number": (lambda text: text.replace('"H": ', '"H": 1e400, "H_": ', 1),
                           "outputs.H: inf is not a finite number"),
    "truncated": (lambda text: text[: len(text) // 2], "not valid JSON, cut short or corrupted"),
    "duplicate key": (lambda text: text.replace('"law": ', '"law": "given", "law": ', 1), "'law' appears twice"),
}


def _report_of(path, tmp_path, capsys) -> tuple[int, str]:
    code = main(["report", str(path), "--out", str(tmp_path / "o"), "--format", "md"])
    return code, capsys.readouterr().err


@pytest.mark.parametrize("kind", sorted(_CORRUPTIONS))
def test_a_corrupted_result_json_is_one_line_naming_the_file_and_the_field(optimal, tmp_path, capsys, kind):
    change, words = _CORRUPTIONS[kind]
    data = optimal.to_dict()
    replaced = change(data)
    data = replaced if isinstance(replaced, list) else data
    path = tmp_path / "result.json"
    path.write_text(json.dumps(data))
    code, err = _report_of(path, tmp_path, capsys)
    assert code == 2, err
    line = _one_line(err)
    assert line.startswith(f"trenchopt: error: {path}: ") and words in line, line
    assert not (tmp_path / "o").exists() or not list((tmp_path / "o").glob("design*"))  # nothing written


@pytest.mark.parametrize("kind", sorted(_FILES))
def test_a_damaged_result_file_is_one_line(optimal, tmp_path, capsys, kind):
    damage, words = _FILES[kind]
    path = tmp_path / "result.json"
    path.write_text(damage(optimal.to_json()))
    code, err = _report_of(path, tmp_path, capsys)
    line = _one_line(err)
    assert code == 2 and str(path) in line and words in line, line


def test_a_result_file_that_is_not_utf8_is_one_line(optimal, tmp_path, capsys):
    path = tmp_path / "result.json"
    path.write_bytes(optimal.to_json().replace("drawbar_pull", "dr\u00e4wbar").encode("latin-1"))
    code, err = _report_of(path, tmp_path, capsys)
    assert code == 2 and "not UTF-8" in _one_line(err)


def test_a_corrupted_result_json_gives_no_traceback_from_the_shell(optimal, tmp_path):
    data = optimal.to_dict()
    data["law"] = "magic"
    path = tmp_path / "result.json"
    path.write_text(json.dumps(data))
    proc = subprocess.run(_cli("report", path, "--out", tmp_path / "o", "--format", "md"), capture_output=True,
                          text=True)
    assert proc.returncode == 2 and "law: 'magic'" in _one_line(proc.stderr)


def test_a_result_read_back_renders_the_same_report(optimal, tmp_path, capsys):
    path = tmp_path / "result.json"
    path.write_text(optimal.to_json())
    code, err = _report_of(path, tmp_path, capsys)
    assert code == 0 and err == ""
    design = json.loads((tmp_path / "o" / "design.json").read_text())
    assert design  # every file of the report written


# -- JSON output -------------------------------------------------------------------------------
def test_json_output_is_always_valid_json():
    text = dumps({"U": math.inf, "H": np.float64("nan"), "m": np.int64(3), "f": [np.float32(2.5), -math.inf]})
    assert loads(text) == {"U": None, "H": None, "m": 3, "f": [2.5, None]}
    with pytest.raises(ValueError):
        loads('{"U": Infinity}')


def test_a_result_with_non_finite_numbers_writes_valid_json(checked):
    import dataclasses

    broken = dataclasses.replace(checked, outputs={**checked.outputs, "P_T": math.inf}, sensitivities={"C_T": math.nan})
    data = loads(broken.to_json())
    assert data["outputs"]["P_T"] is None and data["sensitivities"]["C_T"] is None
