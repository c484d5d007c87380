"""Unit strings at the edges: parse "60rpm", "250 mm", "0.7178kN" to SI, and SI to display units.

pint does the work; it is imported on first use only, so code that passes plain SI floats (and
``trenchopt --help``) never pays for it. Rotational frequency is in rev/s: "Hz" and "1/s" read
as rev/s (engineering usage); an angle per time converts as such ("rpm", "rev/s", "rad/s").
"""
from __future__ import annotations

import functools
import math
import re

from .errors import InputError
from .quantities import quantity

_PINT_SPELLING = {"rev/s": "turn/second", "rpm": "turn/minute", "": "dimensionless"}
_NUMBER = re.compile(r"^\s*[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?\s*$")


@functools.lru_cache(maxsize=1)
def registry():
    import pint

    ureg = pint.UnitRegistry()
    ureg.define("PS = metric_horsepower")  # 75 kgf m/s = 735.49875 W
    ureg.define("rev = turn")
    return ureg


def _pint_unit(unit: str) -> str:
    return _PINT_SPELLING.get(unit, unit)


def parse_value(name: str, text) -> float:
    """The SI value of input `name` written as a number or a number with a unit."""
    q = quantity(name)
    if not isinstance(text, str):
        return float(text)
    if _NUMBER.match(text):
        return float(text)
    import pint

    ureg = registry()
    try:
        value = ureg.Quantity(text.strip())
        if q.unit == "rev/s" and not _is_turn_based(value):
            return float(value.to("1/second").magnitude)  # Hz, 1/s: revolutions per second
        return float(value.to(_pint_unit(q.unit)).magnitude)
    except (pint.errors.PintError, AttributeError, TypeError, ValueError, AssertionError, KeyError):
        unit = q.unit or "no unit"
        raise InputError(f"{name}={text!r}: not a value in a unit of {unit} ({q.label})") from None


def _is_turn_based(value) -> bool:
    """An angle per time (rpm, rev/s, rad/s, deg/s), as opposed to a plain 1/time (Hz, 1/s)."""
    return "radian" in str(value.to_base_units().units)


def to_display(name: str, value: float, unit: str | None = None) -> float:
    """An SI value of `name` in its display unit (or in `unit`)."""
    q = quantity(name)
    target = unit or q.display_unit
    if target == q.unit or not math.isfinite(value):
        return value
    ureg = registry()
    return float(ureg.Quantity(value, _pint_unit(q.unit)).to(_pint_unit(target)).magnitude)
