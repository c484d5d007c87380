"""A resumable record of a run made of numbered entries (a batch's scenarios, a sweep's points),
on a :class:`journal.Journal`.

Line 1 is the run's header: a dict that says which run it is (the `kind` key, e.g.
``"trenchopt_batch"``, then the study's hash and whatever else the result depends on). Each
finished entry is one line; a last line ``{"complete": true}`` says that the run finished.

- An interrupted run (Ctrl-C, kill -9) loses at most the entries in flight: a line counts once
  its newline is written, so a last line cut short is not read (and is dropped when the run
  resumes), and a file cut inside its header is a run that never started (it starts afresh,
  with or without `resume`: nothing was recorded).
- Every entry read back is checked by the caller's `entry` function (whole, of the header's
  run); a complete line that is not is a one-line error naming the file and the line: only a
  last line can be a write cut short, so a broken complete line was changed by something else
  and the rest of the file cannot be trusted either. An entry recorded twice is one too.
- A finished record of the same run is read back instead of recomputed (`restart` recomputes
  it); a finished record of another run is replaced; an unfinished one is never overwritten
  without `resume` (continue it) or `restart` (discard it).
- Every refusal names the one flag that gets past it, so no two messages send the user in a loop.

Knows nothing of drums: what an entry is, and how it is checked, is the caller's.
"""
from __future__ import annotations

import os
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from ..errors import InputError
from .journal import Journal, JournalError

COMPLETE = {"complete": True}
RESTART = "--restart to discard the checkpoint"


class EntryError(ValueError):
    """An entry read back is not one of this run (the message says why, without the place)."""


class Checkpoint:
    """The record at `path` (None: no record) of the run described by `header`.

    `kind`: the header's key that marks a checkpoint of this kind; `run`: what the run is called
    in messages ("batch", "sweep"); `others`: what another run differs in ("another study or
    scenario set"). `entry(data)` checks one recorded entry and returns (index, value), raising
    :class:`EntryError` if it is not an entry of this run; `item`: what an entry is called in
    messages ("entry", "point").
    """

    def __init__(self, path: str | os.PathLike[str] | None, header: Mapping[str, Any], *, kind: str, run: str,
                 others: str, entry: Callable[[Any], tuple[int, Any]], resume: bool = False, restart: bool = False,
                 item: str = "entry"):
        if resume and restart:
            raise InputError("--resume and --restart: give one (continue the run, or discard its checkpoint)")
        self.path = Path(path) if path is not None else None
        self.header = dict(header)
        self.done: dict[int, Any] = {}
        self.resumed = 0
        self.finished = False
        if self.path is None:
            return
        self.journal = Journal(self.path)
        try:
            lines = [] if restart else self.journal.read()
        except JournalError as err:
            raise InputError(f"{err}; {RESTART}") from None
        if not lines:  # none, discarded, or cut inside the header: nothing recorded
            self.journal.rewrite([self.header])
            return
        (_, first), rest = lines[0], lines[1:]
        if not (isinstance(first, dict) and kind in first):
            raise InputError(f"{self.path}: not a trenchopt {run} checkpoint (line 1 is not its header); "
                             "--restart to replace it")
        finished = bool(rest) and rest[-1][1] == COMPLETE
        if first != self.header:
            if finished and not resume:  # a finished record of another run: this run replaces it
                self.journal.rewrite([self.header])
                return
            raise InputError(f"{self.path} records {'a' if finished else 'an unfinished'} {run} of {others} "
                             f"({_describe(first, kind)}; this run: {_describe(self.header, kind)}); {RESTART}")
        entries = rest[:-1] if finished else rest
        if not finished and not resume:
            raise InputError(f"{self.path} holds an unfinished {run} ({len(entries)} done): --resume to continue "
                             "it, --restart to discard it")
        for number, data in entries:
            where = f"{self.path} line {number}"
            try:
                index, value = entry(data)
            except EntryError as err:
                raise InputError(f"{where}: {err}; {RESTART}") from None
            if index in self.done:
                raise InputError(f"{where}: {item} {index} recorded twice; {RESTART}")
            self.done[index] = value
        self.resumed = len(self.done)
        self.finished = finished
        if not finished:
            self.journal.rewrite([self.header, *(data for _, data in entries)])  # drops a last line cut short

    def get(self, index: int) -> Any:
        """The value of a finished entry read back, or None."""
        return self.done.get(index)

    def put(self, entry: Callable[[], Mapping[str, Any]]) -> None:
        """Record one finished entry, `entry()` (on disk when this returns; built only where a
        record is kept: a front's point takes 0.3 ms to write out)."""
        if self.path is not None:
            self.journal.append(entry())

    def complete(self) -> None:
        """Record that the run finished (once)."""
        if self.path is not None and not self.finished:
            self.journal.append(COMPLETE)
            self.finished = True


def _describe(header: Mapping[str, Any], kind: str) -> str:
    return ", ".join(f"{k} {v}" for k, v in header.items() if k != kind)
