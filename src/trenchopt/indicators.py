"""Front indicators: hypervolume with an explicit reference point and normalisation, and the
knee of a front. numpy only; every objective is minimised."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

DEFAULT_REFERENCE = 1.1  # in normalised objectives: 10% beyond the nadir in each


@dataclass(frozen=True)
class Normalisation:
    """z = (f - ideal)/(nadir - ideal): the front's ideal point maps to 0, its nadir to 1."""

    ideal: np.ndarray
    nadir: np.ndarray

    @classmethod
    def of(cls, F: np.ndarray) -> Normalisation:
        F = np.atleast_2d(F)
        return cls(F.min(axis=0), F.max(axis=0))

    def __call__(self, F: np.ndarray) -> np.ndarray:
        span = np.where(self.nadir > self.ideal, self.nadir - self.ideal, 1.0)
        return (np.atleast_2d(F) - self.ideal) / span


def non_dominated(F: np.ndarray, rtol: float = 1e-9) -> np.ndarray:
    """Mask of the rows of F (minimisation) that no other row dominates."""
    F = np.atleast_2d(F)
    tol = rtol * np.maximum(np.abs(F).max(axis=0), 1e-300)
    keep = np.ones(len(F), dtype=bool)
    for i in range(len(F)):
        le = np.all(F <= F[i] + tol, axis=1)
        lt = np.any(F < F[i] - tol, axis=1)
        keep[i] = not np.any(le & lt)
    return keep


def hypervolume(F: np.ndarray, reference: np.ndarray) -> float:
    """The volume dominated by the rows of F and bounded by `reference` (minimisation).

    Exact: a sweep in 2-D, slicing along the last objective in 3-D. Points not strictly
    better than the reference in every objective contribute nothing.
    """
    F = np.atleast_2d(np.asarray(F, dtype=float))
    reference = np.asarray(reference, dtype=float)
    F = F[np.all(F < reference, axis=1)]
    if len(F) == 0:
        return 0.0
    if F.shape[1] == 1:
        return float(reference[0] - F[:, 0].min())
    if F.shape[1] == 2:
        F = F[np.argsort(F[:, 0])]
        volume, best_y = 0.0, reference[1]
        for x, y in F:
            if y < best_y:
                volume += (reference[0] - x) * (best_y - y)
                best_y = y
        return float(volume)
    order = np.argsort(F[:, -1])
    F = F[order]
    volume = 0.0
    for i in range(len(F)):
        top = F[i + 1, -1] if i + 1 < len(F) else reference[-1]
        volume += hypervolume(F[: i + 1, :-1], reference[:-1]) * (top - F[i, -1])
    return float(volume)


def knee(F: np.ndarray) -> int:
    """Index of the knee of a non-dominated front: in normalised objectives, the point farthest
    below the line (2-D) or plane (3-D) through the extreme points; the point nearest the ideal
    point when the extremes are degenerate."""
    F = np.atleast_2d(F)
    if len(F) <= 2:
        return int(np.argmin(np.linalg.norm(Normalisation.of(F)(F), axis=1)))
    Z = Normalisation.of(F)(F)
    extremes = Z[[int(np.argmin(Z[:, j])) for j in range(Z.shape[1])]]
    # hyperplane through the extremes: n . z = c, n pointing away from the ideal point
    A = extremes - extremes[0]
    _, s, vt = np.linalg.svd(A[1:]) if len(A) > 1 else (None, np.array([0.0]), np.eye(Z.shape[1]))
    normal = vt[-1]
    if len(extremes) < Z.shape[1] or (s.size and s[-1] < 1e-12 and Z.shape[1] > 2):
        return int(np.argmin(np.linalg.norm(Z, axis=1)))
    if normal @ (extremes[0] - 0.0) < 0:
        normal = -normal
    distance = (extremes[0] - Z) @ normal  # > 0 below the plane, towards the ideal
    return int(np.argmax(distance))
