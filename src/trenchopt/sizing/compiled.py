"""A problem's functions as machine code where a C compiler is found; CasADi's interpreter elsewhere.

CasADi evaluates an SX function by interpreting its expression graph. On the reference study an
evaluation of the model's derivatives for Newton's method takes 17 us so, 1.0 us compiled; the
callbacks of a cold Ipopt solve 0.43 ms, 0.09 ms compiled (the README, "Benchmarks"). Here CasADi
writes the C source of a problem's functions, and the system's compiler ($CC, else cc) builds it
into a shared library once. The library is kept in a cache keyed by the hash of its functions'
expression graphs, CasADi's version, the compiler's and the flags ($TRENCHOPT_CACHE, else $XDG_CACHE_HOME/trenchopt, else ~/.cache/trenchopt),
so that a later process, or another study of the same structure, loads it in milliseconds.

The compiled code performs the interpreter's operations in the same order in IEEE double
precision, with no contraction into fused multiply-adds (-ffp-contract=off). So every result
is the interpreter's to the bit, which a test holds the reference fronts to. Where no compiler
is found, compiling fails, the cache cannot be written, or TRENCHOPT_COMPILE=0, the interpreter
is used and the results are the same.

A library is compiled under a temporary name in the cache's directory and renamed into place
when complete, so two processes may compile the same one at once, and an interrupted compile
leaves no library half written.
"""
from __future__ import annotations

import contextlib
import functools
import hashlib
import os
import platform
import shutil
import signal
import subprocess
import tempfile
import time
from collections.abc import Mapping, Sequence
from pathlib import Path

import casadi as ca

FLAGS = ("-O1", "-fPIC", "-shared", "-ffp-contract=off")
STALE = 3600.0  # seconds: a temporary file this old in the cache is a killed compile's, removed


def enabled() -> bool:
    """Compiling is on (TRENCHOPT_COMPILE is not 0) and a C compiler is found."""
    return os.environ.get("TRENCHOPT_COMPILE", "1") != "0" and _compiler() is not None


def cache_directory() -> Path:
    explicit = os.environ.get("TRENCHOPT_CACHE")
    if explicit:
        return Path(explicit)
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "trenchopt"


def libraries(units: Mapping[str, Sequence[ca.Function]]) -> dict[str, str] | None:
    """Each unit (a library's name -> its functions) as the path of its shared library, those not
    in the cache compiled side by side; None where compiling is off or fails."""
    if not enabled():
        return None
    compiler, version = _compiler()
    directory = cache_directory() / "compiled"
    try:
        directory.mkdir(parents=True, exist_ok=True)
        _remove_stale(directory)
        with tempfile.TemporaryDirectory() as sources:
            paths, jobs = {}, []
            for name, functions in units.items():
                paths[name] = directory / f"{name}-{_key(functions, version)}.so"
                if not paths[name].exists():
                    generator = ca.CodeGenerator(name)
                    for function in functions:
                        generator.add(function)
                    jobs.append(_Compile(compiler, Path(generator.generate(sources + os.sep)), paths[name]))
            for job in jobs:
                job.start()
            try:
                compiled = all(job.wait() for job in jobs)
            finally:
                for job in jobs:
                    job.end()
    except OSError:
        return None
    return {name: str(path) for name, path in paths.items()} if compiled else None


def forget(paths: Mapping[str, str]) -> None:
    """Remove libraries from the cache (one that would not load): the next compile writes them again."""
    for path in paths.values():
        with contextlib.suppress(OSError):
            os.unlink(path)


class _Compile:
    """One library compiled under a temporary name, renamed into place when complete."""

    def __init__(self, compiler: str, source: Path, target: Path):
        self.compiler, self.source, self.target = compiler, source, target
        self.partial = target.with_name(f".{target.name}.{os.getpid()}.{time.monotonic_ns()}.tmp")
        self.process: subprocess.Popen | None = None

    def start(self) -> None:
        # a session of its own: stopped here with all its passes (end), and a Ctrl-C at the
        # terminal reaches the run alone, as with the pool's workers
        self.process = subprocess.Popen([self.compiler, *FLAGS, str(self.source), "-o", str(self.partial), "-lm"],
                                        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                        stderr=subprocess.DEVNULL, start_new_session=True)

    def wait(self) -> bool:
        if self.process.wait() != 0:
            return False
        os.replace(self.partial, self.target)
        return True

    def end(self) -> None:
        """Stop a compile still running (an interrupt, another one's failure); remove its file."""
        if self.process is not None and self.process.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.killpg(self.process.pid, signal.SIGKILL)
            self.process.wait()
        self.partial.unlink(missing_ok=True)


def _key(functions: Sequence[ca.Function], version: bytes) -> str:
    """The library's key: its functions whole (CasADi's serialization of their expression graphs,
    which writing the source would take five times as long), CasADi's version (which writes the
    source), the machine's architecture (a cache in a home shared by other machines), the
    compiler's version and the flags."""
    serializer = ca.StringSerializer()
    for function in functions:
        serializer.pack(function)
    text = "\n".join((serializer.encode(), ca.__version__, platform.machine(), " ".join(FLAGS))).encode() + version
    return hashlib.sha256(text).hexdigest()[:24]


def _remove_stale(directory: Path) -> None:
    now = time.time()
    for partial in directory.glob(".*.tmp"):
        try:
            if now - partial.stat().st_mtime > STALE:
                partial.unlink()
        except OSError:
            pass


@functools.cache
def _compiler() -> tuple[str, bytes] | None:
    """The C compiler's path and its version text (part of every library's key), or None."""
    path = shutil.which(os.environ.get("CC", "cc"))
    if path is None:
        return None
    try:
        version = subprocess.run([path, "--version"], capture_output=True, timeout=30, check=True).stdout
    except (OSError, subprocess.SubprocessError):
        return None
    return path, version
