"""Plain JSON data from results: dataclasses to dicts of their fields (as dataclasses.asdict,
without its deep copies: plain builds new containers anyway), numpy scalars to Python, nan/inf
to None (JSON has neither), tuples to lists. Used by result objects, checkpoints, report files
and the CLI's --json alike.

``dumps`` is the one way trenchopt writes JSON text: always valid JSON (``allow_nan=False``, so
a non-finite number that escaped ``plain`` raises instead of printing ``Infinity``); ``loads``
reads it back as strictly (no NaN or Infinity, no key given twice).
"""
from __future__ import annotations

import dataclasses
import json
import math


def plain(obj):
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: plain(getattr(obj, f.name)) for f in dataclasses.fields(obj)}
    if isinstance(obj, dict):
        return {str(k): plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [plain(v) for v in obj]
    if hasattr(obj, "item") and not isinstance(obj, (str, bytes)):
        obj = obj.item()
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    return obj


def dumps(obj, indent: int | None = 2) -> str:
    """`obj` as JSON text, non-finite numbers as null."""
    return json.dumps(plain(obj), indent=indent, allow_nan=False)


def loads(text: str):
    """JSON text as data; NaN/Infinity (not JSON) and a key given twice are ValueErrors."""
    return json.loads(text, parse_constant=_not_json, object_pairs_hook=_unique)


def _not_json(name: str):
    raise ValueError(f"{name} is not a JSON value (trenchopt writes null)")


def _unique(pairs):
    data = dict(pairs)
    if len(data) != len(pairs):
        seen = set()
        raise ValueError(f"key {next(k for k, _ in pairs if k in seen or seen.add(k))!r} appears twice")
    return data


def read_json(path, what: str = "a trenchopt result"):
    """The JSON data of the file at `path`; a file that cannot be read, is not UTF-8 or is not
    valid JSON is an InputError naming it."""
    from pathlib import Path

    from .errors import InputError

    try:
        data = Path(path).read_bytes()
    except OSError as err:
        raise InputError(f"{path}: cannot read ({err.strerror})") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as err:
        raise InputError(f"{path}: not UTF-8 text (byte {err.start}); not {what}") from None
    try:
        return loads(text)
    except ValueError as err:
        raise InputError(f"{path}: not valid JSON, cut short or corrupted ({err})") from None
