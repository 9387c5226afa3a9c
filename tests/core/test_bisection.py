"""Bisection: the variable chosen, and the degenerate choice smear makes alone.

The smear rule is the search's (``src/engine/search.hpp``); these tests hold its
readable twin, ``tests/helpers/reference_search.smear_scores``, to what it must choose,
and ``tests/core/test_engine.py`` holds the engine to the reference."""

import numpy as np

from cuik.app.loading import load_model
from cuik.core.bisection import NARROW, WIDE_UNSHAVED, bisect
from cuik.core.solver import Solver
from tests.helpers import MODELS
from tests.helpers.reference_search import smear_scores


def split(lo, hi, jac, epsilon, w0, wide=None):
    """The reference's bisection of the search: smear scores, cut by ``bisect``."""
    scores = smear_scores(lo, hi, jac, w0) if wide is None else smear_scores(lo, hi, jac, w0, wide)
    return bisect(lo, hi, epsilon, w0=w0, scores=scores)


def _jacobian(rows):
    j = np.array([rows], dtype=float)
    return j, j


def test_smear_chooses_the_variable_that_moves_the_equations():
    # f1 = x + 1e-3 y, f2 = x + y on x, y both of width 1: x moves both
    lo, hi = np.zeros((1, 2)), np.ones((1, 2))
    clo, chi = split(lo, hi, _jacobian([[1.0, 1e-3], [1.0, 1.0]]), 1e-9, np.ones(2))
    assert chi[1, 0] < 1.0 and chi[1, 1] == 1.0


def test_a_narrow_smear_choice_gives_way_to_the_widest_variable():
    # x alone moves f1, so smear-sum-relative scores it ~1 + 0.5 however narrow it
    # is; at a relative width NARROW times y's or less, y is split instead
    for ratio, split_y in ((0.1 * NARROW, True), (10 * NARROW, False)):
        lo, hi = np.zeros((1, 2)), np.array([[ratio, 1.0]])
        clo, chi = split(lo, hi, _jacobian([[1.0, 0.0], [1.0, 1.0]]), 0.0, np.ones(2))
        assert (chi[1, 1] < 1.0) == split_y and (chi[1, 0] < ratio) == (not split_y)


def test_without_shaving_a_wide_box_is_split_along_its_relatively_widest_variable():
    # smear picks x (it moves both equations); y still spans 0.9 of its range
    lo, hi = np.zeros((1, 2)), np.array([[0.5, 0.9]])
    jac = _jacobian([[1.0, 1e-3], [1.0, 1.0]])
    _, chi = split(lo, hi, jac, 1e-9, np.ones(2))                       # shaved: smear
    assert chi[1, 0] < 0.5 and chi[1, 1] == 0.9
    _, chi = split(lo, hi, jac, 1e-9, np.ones(2), WIDE_UNSHAVED)   # not shaved
    assert chi[1, 0] == 0.5 and chi[1, 1] < 0.9


def test_the_solver_uses_the_wide_box_rule_only_without_shaving():
    from cuik.core.bisection import WIDE
    from cuik.core.solver import _Run
    store = load_model(MODELS / "equations" / "kin1.toml").store
    assert _Run(Solver(store, shave_slices=0), None, None).plan.wide == WIDE_UNSHAVED
    assert _Run(Solver(store), None, None).plan.wide == WIDE


def test_kin1_at_a_tiny_epsilon_ends_with_its_16_solutions():
    # on the compiled loop, smear alone split five angles down to 1e-14 while the
    # sixth stayed wide (28,000 boxes and a time limit); the numpy loop, before it
    # had the compiled loop's ε-inflation of tight boxes (the reference's certify_tight), left
    # boxes at the rounding level uncertified: 3,000 boxes, 125 clusters. The
    # published count is 16.
    from cuik.core.solver import Solver

    store = load_model(MODELS / "equations" / "kin1.toml", solvable=True).store
    result = Solver(store).with_options(epsilon=1e-14, max_boxes=3000).solve()
    assert result.status.value == "solved"
    assert len(result.solutions) == 16 and all(c.certified for c in result.solutions)
