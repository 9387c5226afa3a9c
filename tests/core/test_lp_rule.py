"""The X-Taylor LP's default rule: tried once the search has taken a while, kept where it pays."""

import pytest

from cuik.app.loading import load_model
from cuik.core import solver as S
from cuik.core.solver import LPPlan, SolverOptions, lp_plan, solve
from tests.helpers import MODELS
from tests.helpers.paths import ROOT

SUITE = ROOT / "benchmarks" / "ibex-suite"


def test_the_plan_is_resolved_once_by_name():
    auto = lp_plan(SolverOptions(), newton=True)
    assert auto.mode == "adaptive" and auto.start_seconds == S.LP_START_SECONDS and auto.window == S.LP_WINDOW
    assert lp_plan(SolverOptions(lp=True), newton=True).mode == "every box"
    assert lp_plan(SolverOptions(lp=False), newton=True).mode == "off"
    # without interval Newton (not square): no X-Taylor polytope, whatever is asked
    assert lp_plan(SolverOptions(lp=True), newton=False).mode == "off"


def _plan(**changes):
    fields = dict(mode="adaptive", start_seconds=1.0, window=10, min_yield=0.9, backoff=4.0, rounds=1,
                  round_gain=0.2)
    return LPPlan(**{**fields, **changes})


def test_the_switch_waits_then_keeps_the_lp_while_it_pays():
    lp = S._LPSwitch(_plan())
    assert not lp.wants(0.5)              # before start_seconds
    assert lp.wants(1.0) and lp.room() == 10
    lp.record(4, 4, 1.1)
    assert lp.wants(1.1) and lp.room() == 6
    lp.record(6, 5, 1.2)                  # 9 of 10 paid: on, a new window
    assert lp.wants(1.2) and lp.room() == 10
    lp.record(10, 8, 1.5)                 # 8 of 10: off until 4 × 1.5 s
    assert not lp.wants(5.9) and lp.wants(6.0) and lp.room() == 10


def test_every_box_and_off_ignore_the_verdicts():
    every, off = S._LPSwitch(_plan(mode="every box")), S._LPSwitch(_plan(mode="off"))
    every.record(100, 0, 0.0)
    assert every.wants(0.0) and not off.wants(1e9)


@pytest.mark.parametrize("lp", [None, False])
def test_by_default_the_lp_runs_where_it_pays(monkeypatch, lp):
    # Bratu-0030 (IBEX's suite): the compiled contractors leave its 30 unknowns wide
    # (95 boxes without the LP); the LP, tried at once here, empties or collapses
    # every box it gets, so it stays on: far fewer boxes, the same two roots
    monkeypatch.setattr(S, "LP_START_SECONDS", 0.0)
    store = load_model(SUITE / "non-polynom" / "Bratu-0030.bch", solvable=True).store
    result = solve(store, lp=lp)
    assert len(result.solutions) == 2 and all(c.certified for c in result.solutions)
    if lp is None:
        assert result.stats["lp_boxes"] > 0 and result.stats["boxes_processed"] < 30
    else:
        assert "lp_boxes" not in result.stats and result.stats["boxes_processed"] > 60


def test_an_lp_that_does_not_pay_is_switched_off(monkeypatch):
    # cyclohexane: the LP gains nothing on the boxes the compiled contractors leave, so
    # after a window it is off, tried again only as the search's time grows 4 times
    monkeypatch.setattr(S, "LP_START_SECONDS", 0.0)
    store = load_model(MODELS / "equations" / "cyclohexane.toml").store
    result = solve(store, epsilon=1e-8)
    assert len(result.solutions) == 16 and all(c.certified for c in result.solutions)
    assert 0 < result.stats["lp_boxes"] < 0.5 * result.stats["boxes_processed"]
