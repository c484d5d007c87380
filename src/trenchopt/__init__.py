"""trenchopt: design optimisation of up-milling rock-cutting drums on underwater tracked vehicles."""
from __future__ import annotations

__version__ = "0.1.0"

from .errors import InfeasibleError, InputError, SolverError, TrenchoptError
from .model import analyze, evaluate

__all__ = ["analyze", "evaluate", "InputError", "InfeasibleError", "SolverError", "TrenchoptError",
           "__version__"]
