"""A front does not depend on its history: cut after k points and resumed, or computed in a
shuffled order, it is the uninterrupted front (1e-6 relative), because every point starts from the
same points whatever was computed before it. Its own file so that the slow every-cut test runs on
its own worker (make test runs the files on every core)."""
from __future__ import annotations

import pytest

from trenchopt.pareto import compute_front, objective_value

from sizing_studies import reference, reference_front


def _masses(front):
    return [objective_value(r, "mass") if r.success else None for r in front.results]


def _assert_same_front(a, b, rel=1e-6):
    assert [r.success for r in a.results] == [r.success for r in b.results]
    for x, y in zip(_masses(a), _masses(b)):
        if x is not None:
            assert y == pytest.approx(x, rel=rel)
    assert b.hypervolume == pytest.approx(a.hypervolume, rel=rel)


def _cut_and_resume(study, objectives, points, tmp_path, cuts, refine=None):
    path = tmp_path / "front.jsonl"
    full = compute_front(study, objectives, points, checkpoint=path, progress=False, refine=refine)
    lines = path.read_text().splitlines()
    assert max(cuts) < len(lines) - 1
    for k in cuts:  # k finished points survive the interruption
        path.write_text("\n".join(lines[: k + 1]) + "\n")
        resumed = compute_front(study, objectives, points, checkpoint=path, resume=True, progress=False,
                                refine=refine)
        assert resumed.resumed == k
        _assert_same_front(full, resumed)
    return full


@pytest.mark.parametrize("objectives", [("mass", "-vdot"), ("mass", "T_act")])
def test_a_resumed_front_is_the_uninterrupted_front(tmp_path, objectives):
    """Cut after k points (the checkpoint's lines: the anchors, the grid ends restated, the
    chains' first points, then the chains, then a refinement round) and resume: every point
    starts as it did in one go (its neighbour's solution, multipliers included, is read back)."""
    _cut_and_resume(reference_front(objectives), objectives, 10, tmp_path, cuts=(1, 2, 3, 7, 13))


@pytest.mark.slow
@pytest.mark.parametrize("objectives", [("mass", "-vdot"), ("mass", "T_act")])
def test_a_reference_front_resumed_at_every_point(tmp_path, objectives):
    """Every cut of the reference fronts' grids (their refinement is cut in the test above)."""
    study = reference_front(objectives)
    _cut_and_resume(study, objectives, study.front_points, tmp_path, cuts=range(0, study.front_points + 2),
                    refine=0)


@pytest.mark.parametrize("objectives", [("mass", "-vdot"), ("mass", "T_act")])
def test_a_front_computed_in_a_shuffled_order_is_the_same_front(objectives):
    import numpy as np

    study = reference_front(objectives)
    points = 12
    in_order = compute_front(study, objectives, points, progress=False)
    order = np.random.default_rng(7).permutation(points)
    _assert_same_front(in_order, compute_front(study, objectives, points, progress=False, order=order))


@pytest.mark.slow
def test_the_reference_production_front_computed_coarse_to_fine_is_the_walked_front():
    """The 50-point exact production front of the benchmark (studies/bench_pareto.py), its grid
    solved by bisection (the benchmark's own order: both ends, the middle, the quarters, ...:
    every point from a neighbour of another history) against the walk: the same masses to 1e-6.
    Where the starts decide a basin, the two differ: with the intervals' cold roots started at
    their middles (measured, not kept), the bisected front's point 23 lost the basin of R 0.213 m
    (27,565 against 27,507 kg; both basins, 0.171 and 0.213 m, lie in the first interval of R).
    There, both equal the brute force (`method="enumerate"`, every choice from several starts),
    at vdot >= 0.018586 m^3/s (the 36-point front's point 17 is held to this value there)."""
    from bench_pareto import coarse_to_fine

    from trenchopt.sizing.problem import built
    from trenchopt.sizing.solve import solve_lexicographic

    study = reference().with_limits(vdot_required=0.01245)
    walked = compute_front(study, ("mass", "-vdot"), 50, progress=False, refine=0)
    bisected = compute_front(study, ("mass", "-vdot"), 50, progress=False, refine=0, order=coarse_to_fine(50))
    _assert_same_front(walked, bisected)
    brute, _ = solve_lexicographic(study, ("mass", "-vdot"), method="enumerate", eps=walked.eps[23], polish=("T_act",),
                                   problem=built(study, ("mass", "-vdot", "T_act")))
    assert objective_value(walked.results[23], "mass") == pytest.approx(objective_value(brute, "mass"), rel=1e-6)
    assert objective_value(brute, "mass") == pytest.approx(27507.35, rel=1e-6)
    assert walked.eps[23]["-vdot"] == pytest.approx(-0.018586061707055276, rel=1e-12)


def test_an_order_that_is_not_a_permutation_is_refused():
    from trenchopt.errors import InputError

    with pytest.raises(InputError, match="permutation"):
        compute_front(reference_front(("mass", "-vdot")), ("mass", "-vdot"), 4, progress=False,
                      order=[0, 1, 1, 2])




def test_a_resumed_point_starts_its_anchors_roots_where_they_ended(tmp_path, monkeypatch):
    """Each point's roots from the other anchors (carried along the front, as the intervals' of
    R) are recorded with it: the point after a cut starts every root from the same numbers, to
    the last digit, as in the uninterrupted run (not from the anchor itself)."""
    from trenchopt.sizing import integer

    objectives = ("mass", "-vdot")
    study = reference_front(objectives)
    path = tmp_path / "front.jsonl"
    starts, root_starts = [], integer.root_starts

    def spy(problem, start, extra_starts=(), empty_regions=(), sliver=False, neighbour=None):
        out = root_starts(problem, start, extra_starts, empty_regions, sliver, neighbour)
        if start is not None and not sliver:  # each search's first stage
            starts.append([(key, None if s is None else s.z.tolist()) for s, _, key in out])
        return out

    monkeypatch.setattr(integer, "root_starts", spy)
    compute_front(study, objectives, 8, checkpoint=path, progress=False, refine=0)
    lines = path.read_text().splitlines()
    uninterrupted = list(starts)
    cut = 7  # the header, both anchors, the grid's two ends (restated), two sweep points
    path.write_text("\n".join(lines[:cut]) + "\n")
    starts.clear()
    resumed = compute_front(study, objectives, 8, checkpoint=path, resume=True, progress=False, refine=0)
    assert resumed.resumed == cut - 1 and len(starts) == 4  # the other four sweep points searched again
    assert any(isinstance(key, integer.AnchorRoot) for key, _ in starts[0])
    assert starts == uninterrupted[-len(starts):]


def test_a_finished_front_read_back_on_two_workers_starts_no_pool(tmp_path, monkeypatch):
    """A finished checkpoint is read back, not recomputed: its chains and refinement rounds have
    nothing to solve, so no process pool is started for them (the pools took 4 s on two cores,
    on top of the 0.1 s that reading the reference front back takes), and the front is the one
    computed."""
    import trenchopt.execution as execution

    objectives = ("mass", "-vdot")
    study = reference_front(objectives)
    path = tmp_path / "front.jsonl"
    computed = compute_front(study, objectives, 10, checkpoint=path, progress=False, refine=4, workers=1)
    assert any(kind == "refine" for kind in computed.kinds)
    monkeypatch.setattr(execution.CaseRunner, "run", lambda *a, **k: pytest.fail("a pool started for points read back"))
    read = compute_front(study, objectives, 10, checkpoint=path, progress=False, refine=4, workers=2)
    assert read.resumed == len(computed.results)
    assert _masses(read) == _masses(computed)
