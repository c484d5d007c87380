"""Plain-text tables of named quantities in engineering units (the CLI's and reports' table)."""
from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import TypeVar

from .quantities import SECOND_UNITS, quantity
from .units import to_display

Named = TypeVar("Named")


def named(rows: Iterable[Named], name: str) -> Named:
    """The row of a result's table whose `name` is `name` (KeyError if none)."""
    for row in rows:
        if row.name == name:
            return row
    raise KeyError(name)


def display_rows(values: Mapping[str, float]) -> list[tuple[str, str, str, str]]:
    """(name, value, unit, label) rows in display units; a second unit appended where customary."""
    rows = []
    for name, value in values.items():
        q = quantity(name)
        shown = f"{to_display(name, value):.6g}"
        if name in SECOND_UNITS:
            shown += f" ({to_display(name, value, SECOND_UNITS[name]):.5g} {SECOND_UNITS[name]})"
        rows.append((name, shown, q.display_unit, q.label))
    return rows


def format_table(rows, headers=None) -> str:
    """Left-aligned columns, a rule under the headers."""
    rows = [tuple(str(c) for c in r) for r in rows]
    allrows = ([tuple(headers)] if headers else []) + rows
    widths = [max(len(r[i]) for r in allrows) for i in range(len(allrows[0]))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip() for r in allrows]
    if headers:
        lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)


class FrameUnits:
    """Values of named quantities in the units of a DataFrame: "SI" (as stored) or "display"
    (the reports' engineering units); integers stay integers."""

    def __init__(self, units: str):
        self.display = units == "display"

    def unit(self, name: str) -> str:
        q = quantity(name)
        return q.display_unit if self.display else q.unit

    def factor(self, name: str) -> float:
        """What an SI value of `name` is multiplied by (every display unit is a multiple of SI)."""
        return to_display(name, 1.0) if self.display else 1.0

    def value(self, name: str, value):
        if isinstance(value, int) or not self.display:
            return value
        return to_display(name, value)
