"""The NLP's functions compiled to machine code (sizing/compiled.py) against CasADi's interpreter:
the same numbers to the bit, a cache that compiles a structure once, and the interpreter
wherever compiling is not possible."""
from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from trenchopt.pareto import compute_front
from trenchopt.sizing import compiled
from trenchopt.sizing.compiled import Build
from trenchopt.sizing.problem import SizingProblem, built, clear_built

from sizing_studies import reference, reference_front

needs_compiler = pytest.mark.skipif(not compiled.enabled(), reason="no C compiler (or TRENCHOPT_COMPILE=0)")


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("TRENCHOPT_CACHE", str(tmp_path))
    return tmp_path / "compiled"


def _libraries(cache):
    return sorted(p.name for p in cache.glob("*.so"))


@needs_compiler
def test_every_function_equals_the_interpreters_to_the_bit(cache):
    """Newton's evaluation (f, g, J, grad, Hessian), of the NLP and of the elastic NLP, and each
    reading of a result, at 200 random points around the start with random multipliers; and
    Ipopt's solves, cold, warm and elastic: the same bits compiled and interpreted. The
    compiled evaluations are the kernels' own calls of the library's C functions (DIRECT),
    timed by their clock, the interpreter's the callback's."""
    from trenchopt.sizing import kkt_kernels as kernels

    study = reference()
    plain, fast = SizingProblem(study), SizingProblem(study)
    assert fast.compile() and fast.compiled and not plain.compiled
    for elastic in (False, True):
        assert fast._kkt(elastic)._model_call[kernels.MODE] == kernels.DIRECT
        assert plain._kkt(elastic)._model_call[kernels.MODE] == kernels.CALLBACK_MODE
    before = fast._kkt().eval_time
    rng = np.random.default_rng(3)
    p = np.concatenate([plain.p0, plain._weights({"mass": 1.0})])
    for _ in range(200):
        z = plain.z0 * (1 + 0.2 * rng.standard_normal(plain.n_vars))
        lam = rng.standard_normal(plain._kkt().m)
        for a, b in zip(plain._kkt().evaluate(z, p, lam), fast._kkt().evaluate(z, p, lam)):
            assert np.array_equal(a, b, equal_nan=True)
        zs = np.concatenate([z, np.abs(rng.standard_normal(plain.n_rows))])  # the elastic NLP's, slacks too
        lam_s = rng.standard_normal(plain._kkt(elastic=True).m)
        for a, b in zip(plain._kkt(elastic=True).evaluate(zs, p, lam_s), fast._kkt(elastic=True).evaluate(zs, p, lam_s)):
            assert np.array_equal(a, b, equal_nan=True)
        for reading in ("_geometry", "_row_values", "_row_parameter_jacobian"):
            for a, b in zip(getattr(plain, reading).values(z, plain.p0), getattr(fast, reading).values(z, plain.p0)):
                assert np.array_equal(a, b, equal_nan=True), reading
        for a, b in zip(plain._lagrangian_grad_p.values(z, p, lam), fast._lagrangian_grad_p.values(z, p, lam)):
            assert np.array_equal(a, b, equal_nan=True)
        assert plain.design(z) == fast.design(z)
    assert fast._kkt().eval_time > before
    cold = [pb.solve({"mass": 1.0}) for pb in (plain, fast)]
    warm = [pb.solve({"mass": 1.0}, start=c, eps={"-vdot": -0.021}) for pb, c in zip((plain, fast), cold)]
    elastic = [pb.solve({"mass": 1.0}, elastic=True, eps={"-vdot": -0.03}) for pb in (plain, fast)]
    for a, b in (cold, warm, elastic):
        assert a.success and b.success and a.iterations == b.iterations and a.method == b.method
        assert np.array_equal(a.z, b.z) and np.array_equal(a.lam_g, b.lam_g) and a.f == b.f


@needs_compiler
def test_a_front_is_the_interpreted_front_wherever_the_libraries_come_in(cache, monkeypatch):
    """The production front of the reference study, 12 points with exact integers, interpreted;
    compiled from its start (the cache holding its libraries); and switching to them in the
    middle of its sweep (their build taken as ready only from the 250th solver or Newton call
    on, of about 480, as a compile in the background is): every point's design, objective
    values, multipliers and solver account (solves, iterations, statuses) the same."""
    study = reference_front(("mass", "-vdot"))
    objectives = ("mass", "-vdot")
    ties = tuple(o for o in study.objective if o not in objectives)

    def front():
        clear_built()
        f = compute_front(study, objectives, 12, progress=False, refine=0)
        return f, built(study, objectives + ties).compiled

    with monkeypatch.context() as m:
        m.setenv("TRENCHOPT_COMPILE", "0")
        plain, was_compiled = front()
    assert not was_compiled and not _libraries(cache)
    assert SizingProblem(study, objectives + ties).compile()  # the cache now holds them
    throughout, was_compiled = front()
    assert was_compiled
    polls, poll, pending = [0], Build.poll, Build.pending

    def later(self, wait=False):
        polls[0] += 1
        return poll(self, wait) if polls[0] > 250 else None

    monkeypatch.setattr(Build, "poll", later)
    monkeypatch.setattr(Build, "pending", property(lambda self: polls[0] <= 250 or pending.fget(self)))
    switched, was_compiled = front()
    assert was_compiled and polls[0] == 251, polls  # taken at the 251st, of about 480
    assert len(plain.results) == len(throughout.results) == len(switched.results) == 14
    for a, b, c in zip(plain.results, throughout.results, switched.results):
        assert a.success and b.success and c.success
        assert a.design == b.design == c.design and a.objective_values == b.objective_values == c.objective_values
        assert [r.multiplier for r in a.constraints] == [r.multiplier for r in b.constraints] == \
            [r.multiplier for r in c.constraints]
        account = ("solves", "iterations", "nodes", "statuses")
        assert {k: a.solver[k] for k in account} == {k: b.solver[k] for k in account} == \
            {k: c.solver[k] for k in account}


@needs_compiler
def test_a_structure_is_compiled_once(cache):
    """The first problem of a study compiles its two libraries (the NLP with the model's
    functions, the elastic NLP); another problem of it, and a study with another value of a
    limit that sets no scale (the production floor: vdot is scaled by its own value at the
    start), load them; a stale temporary file (a killed compile's) is removed."""
    study = reference()
    assert SizingProblem(study).compile()
    first = _libraries(cache)
    assert len(first) == 2
    stale = cache / ".trenchopt_nlp-x.so.1.2.tmp"
    stale.write_bytes(b"")
    os.utime(stale, (time.time() - 2 * compiled.STALE,) * 2)
    other = SizingProblem(study.with_limits(vdot_required=0.015))
    assert other.compile(start=False)  # found in the cache: nothing to compile
    assert _libraries(cache) == first and not stale.exists()


def test_without_a_compiler_the_interpreter_is_used(cache, monkeypatch, tmp_path):
    """No compiler on the path, a compiler that fails to compile, or TRENCHOPT_COMPILE=0:
    nothing compiled, nothing left in the cache, and the solve is the same."""
    study = reference()
    expected = SizingProblem(study).solve({"mass": 1.0})
    failing = tmp_path / "cc"
    failing.write_text('#!/bin/sh\n[ "$1" = --version ] && echo "a compiler 1.0" && exit 0\nexit 1\n')
    failing.chmod(0o755)
    for env in ({"CC": "/nonexistent/cc"}, {"CC": str(failing)}, {"TRENCHOPT_COMPILE": "0"}):
        with monkeypatch.context() as m:
            for k, v in env.items():
                m.setenv(k, v)
            compiled._compiler.cache_clear()
            problem = SizingProblem(study)
            assert not problem.compile() and not problem.compiled
            sol = problem.solve({"mass": 1.0})
            assert np.array_equal(sol.z, expected.z) and sol.f == expected.f
    compiled._compiler.cache_clear()
    assert _libraries(cache) == [] and not any(cache.glob(".*.tmp"))


DAMAGED = """
import sys
from trenchopt.sizing.problem import SizingProblem
sys.path.insert(0, sys.argv[1])
from sizing_studies import reference
study = reference()
first = SizingProblem(study)
if sys.argv[2] == "garbage":  # recorded as compiled, but not a library: not used, removed
    assert not first.compile() and not first.compiled
    assert first.solve({"mass": 1.0}).f == SizingProblem(study).solve({"mass": 1.0}).f
again = SizingProblem(study)  # compiled afresh
assert again.compile() and again.compiled and again.solve({"mass": 1.0}).success
print("ok")
"""


@needs_compiler
@pytest.mark.parametrize("damage", ["truncated", "garbage"])
def test_a_damaged_library_is_compiled_again_not_loaded(cache, damage):
    """A library in the cache cut short (a crash before the disk had it all: loading it would
    kill the process with SIGBUS) fails its record of size and hash, and is compiled again; a
    file that is no library, with a record to match, does not load: the problem keeps the
    interpreter with the same solve, and the next one compiles it afresh. Each seen by a
    process that has not loaded it (a library is replaced, never written in place: a process
    that has it loaded keeps its own copy)."""
    assert SizingProblem(reference()).compile()
    for library in sorted(cache.glob("*.so")):  # each of the two alone
        intact = library.read_bytes()
        damaged = library.with_name("damaged")
        damaged.write_bytes(intact[: len(intact) // 3] if damage == "truncated" else b"not a library")
        os.replace(damaged, library)
        if damage == "garbage":
            record = library.with_name(library.name + ".record")
            record.write_text(f"{len(b'not a library')} {hashlib.sha256(b'not a library').hexdigest()}\n")
        run = subprocess.run([sys.executable, "-c", DAMAGED, str(Path(__file__).parent), damage],
                             capture_output=True, text=True, timeout=120)
        assert run.returncode == 0 and run.stdout.strip() == "ok", run.stderr
        assert library.read_bytes() == intact  # compiled again: the same source, the same library


@needs_compiler
def test_a_compile_ended_well_is_kept_at_the_end_and_a_gone_runs_files_are_swept(cache):
    """Looking in the cache alone starts nothing, and a compile asked for after it starts; a
    compile that has ended well when the process ends, before any solve took it, is installed
    for the next process; the temporary files of a run of this machine that is gone (kill -9)
    are removed by the next build at once."""
    problem = SizingProblem(reference())
    assert not problem.compile(wait=False, start=False) and problem._build is None
    assert not problem.compile(wait=False)  # started, in the background
    for job in problem._build._jobs:
        job.process.wait()
    compiled.end_builds()  # the end of the process
    assert len(_libraries(cache)) == 2 and not any(cache.glob(".*"))
    gone = subprocess.Popen(["true"])
    gone.wait()
    leftover = cache / f".trenchopt_nlp-x.so.{compiled._OWNER}.{gone.pid}.1.tmp"
    leftover.write_bytes(b"")
    sources = cache / f".sources.{compiled._OWNER}.{gone.pid}.2"
    sources.mkdir()
    alive = cache / f".trenchopt_nlp-x.so.{compiled._OWNER}.{os.getpid()}.3.tmp"  # this process's: kept
    alive.write_bytes(b"")
    assert SizingProblem(reference()).compile(start=False)
    assert not leftover.exists() and not sources.exists() and alive.exists()


@needs_compiler
def test_the_cache_keeps_the_most_recently_used_libraries_within_its_limit(cache, monkeypatch):
    """Beyond CACHE_BYTES the least recently used libraries go, with their records (``_prune``,
    after each library installed): a library found in the cache counts as used then (its time
    refreshed), one just compiled is the newest. Of the reference study's libraries (made the
    oldest, then found), a second study's (just compiled) and three older ones of other studies,
    a limit that holds all but about one and a half of the others keeps the two studies' and the
    newest other."""
    pruned = []
    prune = compiled._prune
    monkeypatch.setattr(compiled, "_prune", lambda directory, limit: pruned.append(limit) or prune(directory, limit))
    study = reference()
    assert SizingProblem(study).compile()
    own = [cache / name for name in _libraries(cache)]
    assert SizingProblem(study.fix("m", 15).fix("n", 6)).compile()  # another structure
    second = [cache / name for name in _libraries(cache) if cache / name not in own]
    assert len(own) == len(second) == 2 and pruned == [compiled.CACHE_BYTES] * 4  # after each install
    size, old = max(p.stat().st_size for p in own + second), time.time() - 3600
    others = []
    for k in range(3):
        other = cache / f"trenchopt_nlp-{k:024d}.so"
        other.write_bytes(b"\0" * size)
        compiled._record(other).write_text(f"{size} {hashlib.sha256(other.read_bytes()).hexdigest()}\n")
        os.utime(other, (old + k, old + k))
        others.append(other)
    for p in own:
        os.utime(p, (old - 10, old - 10))  # older than every other, until found
    clear_built()
    assert SizingProblem(study).compile(start=False)  # found: used now
    assert all(p.stat().st_mtime > old + 60 for p in own)
    compiled._prune(cache, sum(p.stat().st_size for p in own + second) + 1.5 * size)
    assert all(p.exists() and compiled._record(p).exists() for p in own + second + others[2:])
    assert not any(p.exists() or compiled._record(p).exists() for p in others[:2])
