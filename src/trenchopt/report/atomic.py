"""Atomic file output for reports: an interrupted run never leaves a half-written file.

Each writer puts the data in a temporary file in the target's own directory (so the final
``os.replace`` is a rename on one file system, atomic on POSIX and Windows), flushes and fsyncs
it, then replaces the target. On any error the temporary file is removed and the target is left
as it was. The new file gets the mode an ordinary ``open(path, "w")`` would give it (0666 minus
the umask), not the 0600 of a temporary file.
"""
from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any, BinaryIO


def _default_mode() -> int:
    umask = os.umask(0)
    os.umask(umask)
    return 0o666 & ~umask


@contextlib.contextmanager
def _atomic_binary(path: str | os.PathLike[str]) -> Iterator[BinaryIO]:
    """A binary file object that becomes `path` when the block ends without an exception."""
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{target.name}.", suffix=".tmp", dir=target.parent)
    try:
        with os.fdopen(fd, "wb") as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, _default_mode())
        os.replace(tmp, target)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(tmp)
        raise


def write_bytes_atomic(path: str | os.PathLike[str], data: bytes) -> Path:
    """Write `data` to `path` atomically; returns the path."""
    with _atomic_binary(path) as fh:
        fh.write(data)
    return Path(path)


def write_text_atomic(path: str | os.PathLike[str], text: str, encoding: str = "utf-8") -> Path:
    """Write `text` to `path` atomically, newlines as given (no platform translation)."""
    return write_bytes_atomic(path, text.encode(encoding))


def save_figure_atomic(fig: Any, path: str | os.PathLike[str], **savefig_kwargs: Any) -> Path:
    """``fig.savefig`` to `path` atomically; the format follows the suffix unless given."""
    target = Path(path)
    savefig_kwargs.setdefault("format", target.suffix.lstrip(".") or "png")
    with _atomic_binary(target) as fh:
        fig.savefig(fh, **savefig_kwargs)
    return target
