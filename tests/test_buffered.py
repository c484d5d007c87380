"""Ipopt through CasADi's buffer interface (sizing/buffered.py) against a plain CasADi call."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from trenchopt.sizing.buffered import BufferedFunction


def _solver():
    x = ca.SX.sym("x", 3)
    p = ca.SX.sym("p")
    nlp = {"x": x, "p": p, "f": ca.sumsqr(x - p) + ca.exp(x[0]), "g": x[0] + x[1] * x[2]}
    return ca.nlpsol("s", "ipopt", nlp, {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes"})


def test_results_and_per_call_statistics_equal_a_plain_call():
    """The same solutions as a plain call; and each call's own counts and times of the NLP's
    functions, which the buffer's memory would otherwise accumulate over the calls."""
    plain, buffered = _solver(), BufferedFunction(_solver())
    args = dict(x0=np.zeros(3), p=0.7, lbg=1.0, ubg=np.inf, lbx=-5.0, ubx=5.0)
    expected = plain(**args)
    calls = [buffered(**args) for _ in range(3)]
    for got in calls:
        for name in ("x", "f", "g", "lam_x", "lam_g"):
            assert got[name] == pytest.approx(np.array(expected[name]).ravel(), rel=1e-12, abs=1e-14)
    reference = plain.stats()
    stats = buffered.stats()
    assert stats["n_call_nlp_f"] == reference["n_call_nlp_f"] > 0  # this call's, not three calls'
    assert stats["iter_count"] == reference["iter_count"] and stats["return_status"] == "Solve_Succeeded"
    assert 0 < stats["t_wall_nlp_hess_l"] < 10 * reference["t_wall_nlp_hess_l"] + 1e-3


def test_an_argument_left_out_takes_the_default_and_an_unknown_one_is_refused():
    buffered = BufferedFunction(_solver())
    cold = buffered(x0=np.zeros(3), p=0.7, lbg=1.0, ubg=np.inf)  # lbx, ubx: +-inf, lam_*0: 0
    assert float(cold["g"][0]) == pytest.approx(1.0, abs=1e-7)
    with pytest.raises(TypeError, match="x_init"):
        buffered(x_init=np.zeros(3))


def test_values_equal_a_plain_call_and_a_wrong_size_is_refused():
    """A model reading through the buffer (BufferedFunction.values): the plain call's results,
    a matrix column-major as CasADi stores it; an argument of the wrong size is an error, not
    a broadcast."""
    x = ca.SX.sym("x", 3)
    p = ca.SX.sym("p", 2)
    f = ca.Function("reading", [x, p], [ca.densify(ca.jacobian(ca.vertcat(x[0] * p[1], ca.sin(x[2]) + p[0]), x)),
                                        ca.densify(ca.sumsqr(x) * p[0])])
    buffered = BufferedFunction(f)
    xv, pv = np.array([0.3, -1.2, 2.0]), np.array([1.5, -0.4])
    jac, value = buffered.values(xv, pv)
    expected_jac, expected_value = (np.array(r) for r in f(xv, pv))
    assert jac.reshape(expected_jac.shape, order="F") == pytest.approx(expected_jac, rel=0, abs=0)
    assert value == pytest.approx(expected_value.ravel(), rel=0, abs=0)
    with pytest.raises(ValueError, match="argument 1 has 3 entries, expected 2"):
        buffered.values(xv, np.zeros(3))
