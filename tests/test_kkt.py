"""Warm re-solves by Newton's method on the active set (sizing/kkt.py, its compiled steps in
sizing/kkt_kernels.py) against Ipopt alone, solve by solve."""
from __future__ import annotations

import numpy as np
import pytest

from trenchopt.sizing.problem import SizingProblem

from sizing_studies import reference

MASS = {"mass": 1.0}


@pytest.mark.parametrize("fixed, unique", [({"m": 15, "n": 10}, True), ({"m": 10, "n": 8}, False)])
def test_warm_re_solves_equal_ipopt_from_its_cold_start(fixed, unique):
    """C_T, e_c and the trench depth moved by up to 5 % at random, each re-solved warm from
    the unmoved optimum: Newton takes most of them, and every re-solve has the optimum that
    Ipopt alone (no Newton anywhere) finds from the study's cold start, to 1e-8, at the same
    point to 1e-6 where the optimum is a point (at m, n = 10, 8 it is a flat valley: U and f
    trade at equal mass) but in T_act and X1, which mass leaves wherever a solver left them."""
    study = reference()
    warm_problem, ipopt = SizingProblem(study), SizingProblem(study, newton=False)
    base = warm_problem.solve(MASS, fixed=fixed)
    assert base.success
    columns = [warm_problem.param_names.index(k) for k in ("C_T", "e_c")]
    d = warm_problem.study.variables.get("d")
    rng = np.random.default_rng(11)
    by_newton = 0
    kept = [j for j in range(warm_problem.n_vars)
            if j not in (warm_problem.index("T_act"), warm_problem.index("X1"))]
    for _ in range(24):
        p = warm_problem.p0.copy()
        p[columns] *= 1.0 + rng.uniform(-0.05, 0.05, len(columns))
        warm = warm_problem.solve(MASS, fixed=fixed, params=p, start=base)
        cold = ipopt.solve(MASS, fixed=fixed, params=p)
        assert warm.success and cold.success
        assert warm.f == pytest.approx(cold.f, rel=1e-8)
        assert not unique or np.allclose(warm.z[kept], cold.z[kept], rtol=1e-6, atol=1e-6)
        by_newton += warm.method == "newton"
    assert d is None or d.lower == d.upper  # the trench depth is the study's (not a variable here)
    assert by_newton >= 16


def test_an_interrupt_while_the_kernels_load_comes_right_after_the_load(monkeypatch):
    """kkt_kernels.load holds Ctrl-C while numba loads its kernels (an interrupt inside numba's
    loader leaves llvmlite's objects half built) and delivers it to the handler in place once
    the load is done; a handler that Python did not install (a C host's) is left alone."""
    import os
    import signal
    import time

    from trenchopt.sizing import kkt_kernels as kernels

    def load_interrupted():
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.05)  # the signal arrives while "loading"
        loaded.append(True)

    loaded = []
    monkeypatch.setattr(kernels, "_loaded", False)
    monkeypatch.setattr(kernels, "precompile", load_interrupted)
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.raises(KeyboardInterrupt):
            kernels.load()
        assert loaded == [True] and kernels._loaded
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler

        monkeypatch.setattr(kernels, "_loaded", False)
        monkeypatch.setattr(kernels, "precompile", lambda: loaded.append(signal.getsignal(signal.SIGINT)))
        monkeypatch.setattr(kernels.signal, "getsignal", lambda signum: None)
        kernels.load()  # no swap of a handler it cannot restore
        assert loaded == [True, None] and kernels._loaded
    finally:
        signal.signal(signal.SIGINT, previous)
