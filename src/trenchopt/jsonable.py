"""Plain JSON data from results: numpy scalars to Python, nan/inf to None (JSON has neither),
tuples to lists. Used by result objects and report files alike."""
from __future__ import annotations

import math


def plain(obj):
    if isinstance(obj, dict):
        return {str(k): plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [plain(v) for v in obj]
    if hasattr(obj, "item") and not isinstance(obj, (str, bytes)):
        obj = obj.item()
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    return obj
