"""The distributions of a study's uncertain inputs, and the map from independent standard normal
variables u to the inputs x (the iso-probabilistic transformation FORM and the samplers share).

Joint model: a Gaussian copula (the Nataf transformation). The correlation a study gives is the
correlation of the standard normal variables z_i = Phi^-1(F_i(x_i)), not of the inputs
themselves (for two normal inputs they coincide; for a lognormal one they differ slightly):

    z = L u  (L the lower Cholesky factor of the correlation matrix),  x_i = F_i^-1(Phi(z_i)).

Every marginal maps z to x twice, from one set of parameters: on floats and numpy arrays
(scipy.special's ndtr/ndtri, accurate in both tails) for sampling, and on CasADi symbols (erf and
erfinv forms with exact derivatives) for FORM. Normal and lognormal are a truncated standard
normal t(z) scaled (x = mean + sd t) or exponentiated (x = median exp(s t)); with no truncation
t = z exactly. A truncated standard normal on [a, b] (a < 0 < b) is computed from the tail it
is in: Phi(t) = Phi(a) + D Phi(z) for z <= 0 and Phi(-t) = Phi(-b) + D Phi(-z) for z > 0
(D = Phi(b) - Phi(a)), so neither tail cancels. The CasADi form goes through erf (exact) and
erfinv (CasADi's approximation, polished to double precision by Newton steps on erf): Phi(z)
written as (1 + erf) keeps an absolute, not a relative, error, so t is exact to about 1e-8 for
|z| <= 6 and 1e-5 at |z| = 7; FORM searches within |u_i| <= 7 (``form.U_BOX``) for that reason.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import casadi as ca
import numpy as np

from ..quantities import quantity
from ..units import to_display

INF = math.inf
SQRT2 = math.sqrt(2.0)


def normal_cdf(z: float) -> float:
    """Phi(z) on a float, accurate in the lower tail (erfc)."""
    return 0.5 * math.erfc(-z / SQRT2)


def _ndtr_sx(z):
    return 0.5 * (1.0 + ca.erf(z / SQRT2))


def _erfinv_sx(y):
    """erfinv on symbols to double precision: CasADi's own erfinv is an approximation (errors
    up to 1e-5 near |y| = 1), polished by two Newton steps on erf (exact to 1 ulp). Its
    derivative is the derivative of the polished expression, which is erfinv's to the same
    accuracy (the Newton map's derivative in t vanishes at the root)."""
    t = ca.erfinv(y)
    for _ in range(2):
        t = t - (ca.erf(t) - y) * (0.5 * math.sqrt(math.pi)) * ca.exp(t * t)
    return t


def _ndtri_sx(p):
    return SQRT2 * _erfinv_sx(2.0 * p - 1.0)


@dataclass(frozen=True)
class Truncation:
    """The standard normal truncated to [alpha, beta], alpha < 0 < beta (infinite: no truncation)."""

    alpha: float = -INF
    beta: float = INF

    @property
    def active(self) -> bool:
        return self.alpha > -INF or self.beta < INF

    @property
    def below(self) -> float:
        """Probability the untruncated normal puts below alpha (cut off)."""
        return normal_cdf(self.alpha)

    @property
    def above(self) -> float:
        return normal_cdf(-self.beta)

    @property
    def kept(self) -> float:
        """D = Phi(beta) - Phi(alpha): both cut tails are below 1/2, so this does not cancel."""
        return 1.0 - self.below - self.above

    def standard(self, z):
        """t(z) on floats or numpy arrays."""
        if not self.active:
            return z
        from scipy.special import ndtr, ndtri

        z = np.asarray(z, dtype=float)
        low = ndtri(self.below + self.kept * ndtr(np.minimum(z, 0.0)))
        high = -ndtri(self.above + self.kept * ndtr(-np.maximum(z, 0.0)))
        return np.where(z <= 0.0, low, high)

    def standard_sx(self, z):
        """t(z) on a CasADi symbol: each tail's branch is evaluated at a clamped argument, so the
        branch not taken stays finite (it never touches the derivative of the one taken)."""
        if not self.active:
            return z
        z_low = ca.if_else(z <= 0.0, z, 0.0)
        z_high = ca.if_else(z > 0.0, z, 0.0)
        low = _ndtri_sx(self.below + self.kept * _ndtr_sx(z_low))
        high = -_ndtri_sx(self.above + self.kept * _ndtr_sx(-z_high))
        return ca.if_else(z <= 0.0, low, high)

    def cdf(self, t):
        from scipy.special import ndtr

        return np.clip((ndtr(t) - self.below) / self.kept, 0.0, 1.0)


def shown_value(name: str, value: float, digits: int = 4) -> str:
    """An SI value of input `name` in its display unit, with the unit: '12 MJ/m^3'."""
    unit = quantity(name).display_unit
    return f"{to_display(name, value):.{digits}g}" + (f" {unit}" if unit else "")


def _bounds_text(name: str, lower: float, upper: float) -> str:
    parts = []
    q = quantity(name)
    if lower > -INF:
        parts.append(f"{name} {'>' if q.lower_open and lower == q.lower else '>='} {shown_value(name, lower)}")
    if upper < INF:
        parts.append(f"{name} <= {shown_value(name, upper)}")
    return ", truncated to " + " and ".join(parts) if parts else ""


@dataclass(frozen=True)
class Normal:
    """Normal(mean, sd), truncated to [lower, upper] where finite."""

    name: str
    mean: float
    sd: float
    lower: float = -INF
    upper: float = INF
    kind: ClassVar[str] = "normal"

    @property
    def truncation(self) -> Truncation:
        return Truncation((self.lower - self.mean) / self.sd, (self.upper - self.mean) / self.sd)

    def from_standard(self, z):
        return np.clip(self.mean + self.sd * self.truncation.standard(z), self.lower, self.upper)

    def from_standard_sx(self, z):
        return self.mean + self.sd * self.truncation.standard_sx(z)

    def cdf(self, x):
        return self.truncation.cdf((np.asarray(x, dtype=float) - self.mean) / self.sd)

    def parameters(self) -> dict[str, float]:
        return {"mean": self.mean, "sd": self.sd, "lower": self.lower, "upper": self.upper}

    def text(self) -> str:
        return (f"normal, mean {shown_value(self.name, self.mean)}, sd {shown_value(self.name, self.sd)}"
                + _bounds_text(self.name, self.lower, self.upper))


@dataclass(frozen=True)
class Lognormal:
    """ln x ~ Normal(ln median, s), s = sqrt(ln(1 + cov^2)); truncated to [lower, upper] where
    they cut into (0, inf)."""

    name: str
    median: float
    cov: float  # coefficient of variation of the untruncated lognormal
    lower: float = 0.0
    upper: float = INF
    kind: ClassVar[str] = "lognormal"

    @property
    def sigma(self) -> float:
        return math.sqrt(math.log1p(self.cov**2))

    @property
    def mean(self) -> float:
        """Mean of the untruncated lognormal."""
        return self.median * math.sqrt(1.0 + self.cov**2)

    @property
    def truncation(self) -> Truncation:
        log_m, s = math.log(self.median), self.sigma
        alpha = (math.log(self.lower) - log_m) / s if self.lower > 0.0 else -INF
        beta = (math.log(self.upper) - log_m) / s if self.upper < INF else INF
        return Truncation(alpha, beta)

    def from_standard(self, z):
        return np.clip(self.median * np.exp(self.sigma * self.truncation.standard(z)), self.lower, self.upper)

    def from_standard_sx(self, z):
        return self.median * ca.exp(self.sigma * self.truncation.standard_sx(z))

    def cdf(self, x):
        x = np.maximum(np.asarray(x, dtype=float), 1e-300)
        return self.truncation.cdf((np.log(x) - math.log(self.median)) / self.sigma)

    def parameters(self) -> dict[str, float]:
        return {"median": self.median, "cov": self.cov, "lower": self.lower, "upper": self.upper}

    def text(self) -> str:
        return (f"lognormal, median {shown_value(self.name, self.median)} (mean {shown_value(self.name, self.mean)}), "
                f"cov {self.cov:.3g}" + _bounds_text(self.name, self.lower if self.lower > 0 else -INF, self.upper))


@dataclass(frozen=True)
class Uniform:
    """Uniform on [lower, upper]: x = lower + (upper - lower) Phi(z)."""

    name: str
    lower: float
    upper: float
    kind: ClassVar[str] = "uniform"

    def from_standard(self, z):
        from scipy.special import ndtr

        return self.lower + (self.upper - self.lower) * ndtr(z)

    def from_standard_sx(self, z):
        return self.lower + (self.upper - self.lower) * _ndtr_sx(z)

    def cdf(self, x):
        return np.clip((np.asarray(x, dtype=float) - self.lower) / (self.upper - self.lower), 0.0, 1.0)

    def parameters(self) -> dict[str, float]:
        return {"lower": self.lower, "upper": self.upper}

    def text(self) -> str:
        return f"uniform on [{shown_value(self.name, self.lower)}, {shown_value(self.name, self.upper)}]"


Marginal = Normal | Lognormal | Uniform


def quantile(marginal: Marginal, q: float) -> float:
    """The q-quantile of a marginal (through its own standard-normal map)."""
    from scipy.special import ndtri

    return float(marginal.from_standard(ndtri(q)))


@dataclass(frozen=True)
class Uncertainty:
    """The uncertain inputs of a study: marginals in the study's order, and the correlation of
    their standard normal variables (Gaussian copula); None: independent."""

    marginals: tuple[Marginal, ...]
    correlation: tuple[tuple[float, ...], ...] | None = None

    COPULA: ClassVar[str] = ("Gaussian copula (Nataf transformation); correlations are those of the standard "
                             "normal variables Phi^-1(F_i(x_i))")

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(m.name for m in self.marginals)

    def __len__(self) -> int:
        return len(self.marginals)

    def marginal(self, name: str) -> Marginal:
        return self.marginals[self.names.index(name)]

    @property
    def cholesky(self) -> np.ndarray | None:
        """Lower Cholesky factor L of the correlation matrix (z = L u); None when independent."""
        if self.correlation is None:
            return None
        return np.linalg.cholesky(np.array(self.correlation))

    def to_inputs(self, u: np.ndarray) -> dict[str, np.ndarray]:
        """Inputs (SI) at independent standard normals u, shape (samples, inputs)."""
        L = self.cholesky
        z = u if L is None else u @ L.T
        return {m.name: m.from_standard(z[:, i]) for i, m in enumerate(self.marginals)}

    def to_inputs_sx(self, u) -> dict:
        """Inputs at a CasADi column u (one entry per input): the same map, symbolically."""
        L = self.cholesky
        z = u if L is None else ca.mtimes(ca.DM(L), u)
        return {m.name: m.from_standard_sx(z[i]) for i, m in enumerate(self.marginals)}

    def to_table(self) -> dict:
        """The study file's [uncertain] table (SI), which ``parse_uncertain`` reads back."""
        table: dict = {}
        for m in self.marginals:
            table[m.name] = {"distribution": m.kind,
                             **{k: v for k, v in m.parameters().items() if math.isfinite(v)}}
        pairs = self._pairs()
        if pairs:
            table["correlation"] = pairs
        return table

    def to_dict(self) -> dict:
        inputs = [{"input": m.name, "distribution": m.kind, "unit": quantity(m.name).unit, **m.parameters(),
                   "text": m.text()} for m in self.marginals]
        return {"inputs": inputs, "correlation": self._pairs(), "copula": self.COPULA}

    def _pairs(self) -> list[dict]:
        """The correlated pairs: inputs (in the order given) and rho, each pair once."""
        pairs = []
        if self.correlation is not None:
            for i in range(len(self)):
                for j in range(i):
                    if self.correlation[i][j] != 0.0:
                        pairs.append({"inputs": [self.names[j], self.names[i]], "rho": self.correlation[i][j]})
        return pairs
