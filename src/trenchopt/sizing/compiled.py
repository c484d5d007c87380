"""A problem's functions as machine code where a C compiler is found; CasADi's interpreter elsewhere.

CasADi evaluates an SX function by interpreting its expression graph. On the reference study an
evaluation of the model's derivatives for Newton's method takes 17 us so, 1.0 us compiled; the
callbacks of a cold Ipopt solve 0.43 ms, 0.09 ms compiled (the README, "Benchmarks"). Here CasADi
writes the C source of a problem's functions, and the system's compiler ($CC, else cc) builds it
into a shared library: two compiles side by side, about 1.7 s of CPU, at the lowest priority.
The library is kept in a cache keyed by the hash of its functions' expression graphs
($TRENCHOPT_CACHE, else $XDG_CACHE_HOME/trenchopt, else ~/.cache/trenchopt): a later process
sizing the same study loads it in milliseconds. The
graphs hold the scales of the study's variables, rows and objectives, which its bounds and
limits set: a study whose bounds or limits change is a new key, compiled afresh. The cache keeps
the most recently used libraries (found or compiled) up to CACHE_BYTES.

A build (``Build``) either finds its libraries in the cache or starts their compiles and goes
on: the caller keeps solving with the interpreter and takes the libraries when ``poll`` finds
them ready. The compiled code performs the interpreter's operations in the same order in IEEE
double precision, with no contraction into fused multiply-adds (-ffp-contract=off), so every
result is the interpreter's to the bit, whenever the switch comes (a test holds every function
and a front to it). Where no compiler is found, a compile fails, the cache cannot be written, a
library does not load, or TRENCHOPT_COMPILE=0, the interpreter is used with the same results.

A library is compiled under a temporary name in the cache's directory, flushed to disk, and
renamed into place when complete, beside a record of its size and hash that is checked before
it is loaded (a library truncated by a crash is compiled again, not loaded); its sources and
the compiler's own temporary files live in a directory of the cache that is removed after. A
process that ends normally waits for a compile still running and installs it (the next process
finds it); an interrupted run stops it; one whose process was killed finishes on its own, and
what it leaves is removed by the next build on this machine (or after STALE, elsewhere).
"""
from __future__ import annotations

import atexit
import contextlib
import functools
import hashlib
import os
import platform
import shlex
import shutil
import signal
import subprocess
import time
from collections.abc import Mapping, Sequence
from pathlib import Path

import casadi as ca

FLAGS = ("-O1", "-fPIC", "-shared", "-ffp-contract=off")
_OWNER = platform.node().replace(".", "_") or "host"  # this machine, in the names of temporary files
STALE = 600.0  # seconds: a temporary file or directory this old in the cache is a killed compile's
CACHE_BYTES = 200e6  # the compiled libraries kept, the least recently used removed beyond (about 750 studies)


def enabled() -> bool:
    """Compiling is on (TRENCHOPT_COMPILE is not 0) and a C compiler is found."""
    return os.environ.get("TRENCHOPT_COMPILE", "1") != "0" and _compiler() is not None


def cache_directory() -> Path:
    explicit = os.environ.get("TRENCHOPT_CACHE")
    if explicit:
        return Path(explicit)
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "trenchopt"


class Build:
    """The shared libraries of `units` (a library's name -> its functions): found in the cache,
    or compiled side by side (where `start`), in the background."""

    def __init__(self, units: Mapping[str, Sequence[ca.Function]], start: bool = True):
        self.paths: dict[str, str] | None = None  # the libraries, once ready
        self.failed = False
        self._pid = os.getpid()  # the compiles' parent: a process forked from it leaves them alone
        self._jobs: list[_Compile] = []
        self._sources: Path | None = None
        if not enabled():
            self.failed = True
            return
        try:
            compiler, version = _compiler()
            directory = cache_directory() / "compiled"
            keys = {name: _key(functions, version) for name, functions in units.items()}
            paths = {name: directory / f"{name}-{key}.so" for name, key in keys.items()}
            if directory.is_dir():
                _remove_stale(directory)
            missing = [name for name, path in paths.items() if not _intact(path)]
            for name in paths.keys() - missing:
                _used(paths[name])
            if missing and start:
                directory.mkdir(parents=True, exist_ok=True)
                self._sources = directory / f".sources.{_OWNER}.{os.getpid()}.{time.monotonic_ns()}"
                self._sources.mkdir()
                for name in missing:
                    generator = ca.CodeGenerator(name)
                    for function in units[name]:
                        generator.add(function)
                    source = Path(generator.generate(str(self._sources) + os.sep))
                    self._jobs.append(_Compile(compiler, source, paths[name], self._sources))
                _LIVE.add(self)
                for job in self._jobs:
                    job.start()
        except (OSError, RuntimeError):  # no cache to write (no home, a read-only one)
            self.end()
            self.failed = True
            return
        self._paths = {name: str(path) for name, path in paths.items()}
        if not missing:
            self.paths = self._paths
        elif not start:
            self.failed = True

    @property
    def pending(self) -> bool:
        return self.paths is None and not self.failed and os.getpid() == self._pid

    def poll(self, wait: bool = False) -> dict[str, str] | None:
        """The libraries' paths once every compile has ended well (waiting for them, if `wait`);
        None while they run, or for good where one failed (``failed``)."""
        if self.pending and all(job.done(wait) for job in self._jobs):
            try:
                if all(job.finish() for job in self._jobs):
                    self.paths = self._paths
                else:
                    self.failed = True
            except OSError:
                self.failed = True
            self.end()
        return self.paths

    def end(self, wait: bool = False) -> None:
        """Stop the compiles still running (or `wait` for them), and install those that have
        ended well (the next process finds them); remove the rest of their files, and their
        sources."""
        if os.getpid() != self._pid:
            return
        for job in self._jobs:
            if wait and job.process is not None:
                job.done(wait=True)
            if not job.installed and job.process is not None and job.process.poll() == 0:
                with contextlib.suppress(OSError):
                    job.finish()
            job.end()
        if self._sources is not None:
            shutil.rmtree(self._sources, ignore_errors=True)
            self._sources = None
        _LIVE.discard(self)


def forget(paths: Mapping[str, str]) -> None:
    """Remove libraries from the cache (one that would not load): the next build compiles them again."""
    for path in paths.values():
        for stale in (Path(path), _record(Path(path))):
            with contextlib.suppress(OSError):
                stale.unlink()


class _Compile:
    """One library compiled under a temporary name, renamed into place when complete."""

    def __init__(self, compiler: list[str], source: Path, target: Path, scratch: Path):
        self.compiler, self.source, self.target, self.scratch = compiler, source, target, scratch
        self.partial = target.with_name(f".{target.name}.{_OWNER}.{os.getpid()}.{time.monotonic_ns()}.tmp")
        self.process: subprocess.Popen | None = None
        self.installed = False  # renamed into place (finish)

    def start(self) -> None:
        # at the lowest priority (the solves it runs beside keep their core), in a process group
        # of its own, ended here with all its passes (end): not by a Ctrl-C at the terminal,
        # which reaches the run, as with the pool's workers
        command = [*_NICE, *self.compiler, *FLAGS, str(self.source), "-o", str(self.partial), "-lm"]
        self.process = subprocess.Popen(command, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                        stderr=subprocess.DEVNULL, env={**os.environ, "TMPDIR": str(self.scratch)},
                                        process_group=0)

    def done(self, wait: bool) -> bool:
        if wait:
            self.process.wait()
        return self.process.poll() is not None

    def finish(self) -> bool:
        """The library flushed to disk and renamed into place, its record beside it; False where
        the compile failed."""
        if self.process.returncode != 0:
            return False
        with open(self.partial, "rb") as f:
            data = f.read()
            os.fsync(f.fileno())
        record = self.partial.with_suffix(".record")
        with open(record, "w") as f:
            f.write(f"{len(data)} {hashlib.sha256(data).hexdigest()}\n")
            f.flush()
            os.fsync(f.fileno())
        os.replace(self.partial, self.target)
        os.replace(record, _record(self.target))
        self.installed = True
        _prune(self.target.parent, CACHE_BYTES)
        return True

    def end(self) -> None:
        """Stop a compile still running (its compiler cleans up after itself); remove its file."""
        if self.process is not None and self.process.poll() is None:
            for signal_, timeout in ((signal.SIGTERM, 2.0), (signal.SIGKILL, None)):
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(self.process.pid, signal_)
                try:
                    self.process.wait(timeout=timeout)
                    break
                except subprocess.TimeoutExpired:
                    continue
        for partial in (self.partial, self.partial.with_suffix(".record")):
            partial.unlink(missing_ok=True)


_NICE = (shutil.which("nice"), "-n", "19") if shutil.which("nice") else ()


def _record(library: Path) -> Path:
    return library.with_name(library.name + ".record")


def _intact(library: Path) -> bool:
    """The library is in the cache whole: its size and hash those recorded when it was compiled."""
    try:
        size, digest = _record(library).read_text().split()
        data = library.read_bytes()
    except (OSError, ValueError):
        return False
    return len(data) == int(size) and hashlib.sha256(data).hexdigest() == digest


def _used(library: Path) -> None:
    """Mark the library used now (its time of last use, by which the cache is pruned)."""
    with contextlib.suppress(OSError):
        os.utime(library)


def _prune(directory: Path, limit: float) -> None:
    """Remove the least recently used libraries (and their records) beyond `limit` bytes in all.
    A process that has found one removed here before loading it falls back to the interpreter
    and compiles it again (a library that does not load), with the same results."""
    libraries = []
    for library in directory.glob("*.so"):
        with contextlib.suppress(OSError):
            status = library.stat()
            libraries.append((status.st_mtime, status.st_size, library))
    total = 0
    for _, size, library in sorted(libraries, key=lambda entry: entry[0], reverse=True):
        total += size
        if total > limit:
            for stale in (library, _record(library)):
                with contextlib.suppress(OSError):
                    stale.unlink()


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
    """Remove what killed compiles left: a file or directory of a process of this machine that
    is gone (its names hold the machine and the process), and anything older than STALE."""
    now = time.time()
    for stale in directory.glob(".*"):
        try:
            if _orphaned(stale.name) or now - stale.stat().st_mtime > STALE:
                shutil.rmtree(stale) if stale.is_dir() else stale.unlink()
        except OSError:
            pass


def _orphaned(name: str) -> bool:
    """The temporary file `name` is a process's of this machine that is gone."""
    parts = name.split(".")
    if _OWNER not in parts:
        return False
    try:
        pid = int(parts[parts.index(_OWNER) + 1])
    except (IndexError, ValueError):
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return True
    except OSError:
        return False
    return False


@functools.cache
def _compiler() -> tuple[list[str], bytes] | None:
    """The C compiler's command ($CC may hold flags or a wrapper: "ccache cc") and its version
    text (part of every library's key), or None."""
    command = shlex.split(os.environ.get("CC", "cc"))
    path = shutil.which(command[0]) if command else None
    if path is None:
        return None
    try:
        version = subprocess.run([path, *command[1:], "--version"], capture_output=True, timeout=30,
                                 check=True).stdout
    except (OSError, subprocess.SubprocessError):
        return None
    return [path, *command[1:]], version


_LIVE: set[Build] = set()  # builds whose compiles may still run (held here until they end)


def end_builds(wait: bool = False) -> None:
    """End every build of this process: its compiles stopped (an interrupted run) or waited
    for and installed (`wait`: the process's normal end, so that a short run's compile is not
    lost; at most the compile's own second or so)."""
    for build in list(_LIVE):
        build.end(wait)


atexit.register(end_builds, wait=True)
