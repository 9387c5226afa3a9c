"""Outliers (``--outliers minimal``, :mod:`slam.outliers`): on scenarios whose wrong
measurements are planted (so known), the rejections are scored against them.

Every planted measurement is wrong by construction (the truth violates its bounds)
and every other one holds the truth (the simulator draws its errors inside the
bounds): the map without the planted ones is feasible, so the minimal mode may never
drop more measurements than were planted, and when it drops exactly them the truth
is in every box."""

import copy
import json

import numpy as np
import pytest

from cuik.app.cli import main
from slam.datasets import read_pose_graph
from slam.enclosure import contains, report
from slam.online import SlamSession, link_key
from slam.outliers import (
    Spec,
    hitting_set,
    infeasible,
    inject_false_closures,
    quickxplain,
    rejected_keys,
    run_minimal,
    scores,
)
from slam.scenario import Closure, to_toml
from slam.simulate import eight, relative
from tests.helpers import MODELS


def truth_inside(s, sc):
    poses, _ = report(s)
    return sum(contains(b, sc.truth.poses[int(n) - 1], 1e-9) for n, b in poses), len(poses)


def plant(sc, a, b, offset):
    """A closure from pose ``a`` to pose ``b`` measured ``offset`` away from the truth."""
    out = copy.deepcopy(sc)
    r = relative(sc.truth.poses[a - 1], sc.truth.poses[b - 1])
    out.steps[b - 1].closures.append(Closure(a, tuple(x + d for x, d in zip(r, offset)), sc.odometry_noise))
    return out, {link_key("closure", b, len(out.steps[b - 1].closures) - 1)}


def test_quickxplain_and_hitting_set_on_known_sets():
    # conflicts {2, 4}: the minimal subset of a set whose inconsistency needs both
    assert quickxplain([], list(range(10)), lambda xs: {2, 7} <= set(xs)) == [2, 7]
    assert quickxplain([7], list(range(10)), lambda xs: {2, 7} <= set(xs)) == [2]
    # the fewest keys first: 'a' alone hits {a, b} and {a, c}, whatever the ties
    assert hitting_set([{"a", "b"}, {"a", "c"}], {"a": 9, "b": 0, "c": 0}) == {"a"}
    # then the cheapest of the sets of that size
    assert hitting_set([{"a", "b"}, {"c", "d"}], {"a": 2, "b": 1, "c": 1, "d": 2}) == {"b", "c"}
    # a conflict of one is taken; a conflict holding another is hit through it
    assert hitting_set([{"a"}, {"a", "b"}, {"b", "c"}, {"b", "c", "d"}], {k: 0 for k in "abcd"}) in ({"a", "b"},
                                                                                                   {"a", "c"})
    # a group keeps one of its members: h0 and h1, the cheapest pair, cannot both go
    tie = {"h0": 0, "h1": 0, "c": 5, "d": 5}
    assert hitting_set([{"h0", "c"}, {"h1", "d"}], tie) == {"h0", "h1"}
    assert hitting_set([{"h0", "c"}, {"h1", "d"}], tie, groups=[{"h0", "h1"}]) in ({"h0", "d"}, {"c", "h1"})


def test_infeasible_is_a_proof_on_a_closed_form_cycle():
    # 1 -> 2 measured twice, x = 1 ± 0.1 and x = d ± 0.1: consistent iff |d - 1| <= 0.2
    a = Spec(None, "1", "2", "pose", (1.0, 0.0, 0.0), (0.1, 0.1, 0.01), False, 0)
    for d, bad in ((1.19, False), (1.21, True), (0.79, True), (0.81, False)):
        b = Spec(None, "1", "2", "pose", (d, 0.0, 0.0), (0.1, 0.1, 0.01), True, 1)
        assert infeasible([a, b]) == bad, d


def test_a_false_closure_contradicted_when_it_comes_is_the_one_rejected():
    sc, planted = inject_false_closures(eight(1, closures=True), 1, seed=3)
    for s in (SlamSession.run(sc), run_minimal(sc)):
        assert rejected_keys(s) == planted and scores(rejected_keys(s), planted) == (1.0, 1.0)
        assert truth_inside(s, sc) == (48, 48)


# seeds 2 and 3 take 10-16 s each: in the slow run
@pytest.mark.parametrize("seed", [1, pytest.param(2, marks=pytest.mark.slow), pytest.param(3, marks=pytest.mark.slow)])
def test_a_false_closure_kept_when_it_came_is_dropped_not_the_correct_ones(seed):
    """The closure from pose 3 to pose 22 is 2 m off: nothing contradicts it when it comes
    (the odometry from 3 to 22 is loose), so it is kept; the second lap's closures and
    sightings then contradict it. Rejecting the newest link rejects those correct ones
    (and keeps the wrong one); the minimal mode drops the wrong one alone."""
    sc, planted = plant(eight(seed, closures=True), 3, 22, (0.0, 2.0, 0.0))
    greedy = SlamSession.run(sc)
    assert planted.isdisjoint(rejected_keys(greedy)) and len(greedy.rejected) >= 8     # correct ones rejected
    assert scores(rejected_keys(greedy), planted) == (0.0, 0.0)
    s = run_minimal(sc)
    assert rejected_keys(s) == planted and s.resolution.converged and s.resolution.rounds == 2
    assert truth_inside(s, sc) == (48, 48)
    # the answer is the run without the dropped closure, exactly
    clean = SlamSession.run(eight(seed, closures=True))
    assert all(np.array_equal(a[1][0], b[1][0]) and np.array_equal(a[1][1], b[1][1])
               for a, b in zip(report(s)[0], report(clean)[0]))


# (1, 10) and (3, 10) take 30-60 s each: in the slow run
@pytest.mark.parametrize("seed, k", [pytest.param(1, 10, marks=pytest.mark.slow), (2, 30),
                                     pytest.param(3, 10, marks=pytest.mark.slow)])
def test_a_wrong_odometry_hypothesis_is_dropped(seed, k):
    """City10000's ambiguous edges: the odometry has two hypotheses, and here the wrong
    one (1.8 m and 0.4 rad off) is read first. With it as the odometry, correct closures
    and sightings are rejected and the truth leaves boxes; the minimal mode drops the
    wrong hypothesis and keeps every other measurement."""
    sc = eight(seed, closures=True)
    st = sc.steps[k - 1]
    good = st.odometry
    st.odometry, st.hypotheses = (good[0] + 1.0, good[1] - 1.5, good[2] + 0.4), [good]
    planted = {link_key("odometry", k, 0)}
    greedy = SlamSession.run(sc)
    assert len(greedy.rejected) > 10 and truth_inside(greedy, sc)[0] < 48
    s = run_minimal(sc)
    assert rejected_keys(s) == planted and s.rejected == [{"step": k, "landmark": None, "odometry": 0,
                                                         "reason": "inconsistent with the map"}]
    assert truth_inside(s, sc) == (48, 48)


@pytest.mark.parametrize("seed", range(4))
def test_never_more_drops_than_planted_outliers(seed):
    """The rest of the map holds the truth, so a minimum set of drops is no larger than
    the planted set (the guarantee of the minimal mode), whatever it detects."""
    sc, planted = inject_false_closures(eight(seed + 1, closures=True), 3, seed=seed, span=4.0)
    s = run_minimal(sc)
    dropped = rejected_keys(s)
    assert s.resolution.converged and len(dropped) <= len(planted)
    precision, recall = scores(dropped, planted)
    if dropped == planted:
        assert truth_inside(s, sc) == (48, 48)


def test_planted_closures_are_wrong_and_where_they_are_said_to_be():
    sc, planted = inject_false_closures(eight(1), 5, seed=7, min_gap=6)
    assert len(planted) == 5
    for what, k, i in planted:
        c = sc.steps[k - 1].closures[i]
        assert what == "closure" and k - c.other >= 6
        r = relative(sc.truth.poses[c.other - 1], sc.truth.poses[k - 1])
        err = np.abs([r[0] - c.pose[0], r[1] - c.pose[1], np.remainder(r[2] - c.pose[2] + np.pi, 2 * np.pi) - np.pi])
        assert np.any(err > np.array(c.noise))


def test_city10000_cut_with_its_ambiguous_odometry():
    """The shipped cut holds one ambiguous edge (93 -> 94, two hypotheses): weighed both,
    the second is dropped (it contradicts the first at once), and GTSAM's estimate and the
    ground truth stay in every box, as without the hypotheses."""
    sc = read_pose_graph(MODELS / "slam" / "city10000-100.txt")
    assert [k for k, st in enumerate(sc.steps, start=1) if st.hypotheses] == [95]
    both = {link_key("odometry", 95, 0), link_key("odometry", 95, 1)}
    ref = json.loads((MODELS / "slam" / "city10000-100.gtsam.json").read_text())
    # nothing after pose 95 tells its hypotheses apart: by default both are left
    # out and their hull kept; with "first", the tie keeps the first (here the right one)
    for ambiguity, dropped, undecided in (("hull", both, both), ("first", {link_key("odometry", 95, 1)}, set())):
        s = run_minimal(sc, ambiguity=ambiguity)
        assert rejected_keys(s) == dropped and s.resolution.converged and s.resolution.undecided == undecided
        for (name, box), est, truth in zip(report(s)[0], ref["poses"], ref["truth"]):
            tol = 1e-12 if name == "1" else 0.0
            assert contains(box, est, tol) and contains(box, truth, tol), name


def _ambiguous(sc, k, wrong_first: bool):
    """Step ``k``'s odometry given a second hypothesis, 1.8 m and 0.4 rad off the truth's."""
    st = sc.steps[k - 1]
    good = st.odometry
    bad = (good[0] + 1.0, good[1] - 1.5, good[2] + 0.4)
    st.odometry, st.hypotheses = (bad, [good]) if wrong_first else (good, [bad])
    return sc


def test_an_ambiguity_nothing_settles_keeps_the_hull_of_both_hypotheses():
    """Step 44's odometry is ambiguous and no later measurement tells which hypothesis
    is right (the sightings and closures of steps 44-48 taken out): keeping the one
    read first loses the truth of those five poses when it is the wrong one; the hull
    of both keeps it in every box, whichever is read first."""
    k = 44
    runs = {}
    for wrong_first in (True, False):
        sc = _ambiguous(eight(2, closures=True), k, wrong_first)
        for st in sc.steps[k - 1:]:
            st.observations, st.closures = [], []
        first = run_minimal(sc, ambiguity="first")
        assert truth_inside(first, sc) == ((43, 48) if wrong_first else (48, 48))
        s = runs[wrong_first] = run_minimal(sc)
        assert truth_inside(s, sc) == (48, 48)
        assert s.resolution.undecided == {link_key("odometry", k, 0), link_key("odometry", k, 1)}
        assert s.rejected[-1]["reason"].startswith("undecided")
    # the same boxes whichever hypothesis the file lists first
    for (_, a), (_, b) in zip(report(runs[True])[0], report(runs[False])[0]):
        assert np.allclose(a[0], b[0], rtol=0, atol=1e-9) and np.allclose(a[1], b[1], rtol=0, atol=1e-9)


def test_a_tie_the_whole_map_settles_keeps_the_right_hypothesis():
    """The right hypothesis read first: the wrong second one contradicts it at once, and
    that conflict alone is a tie; probed against the whole map (the later closures),
    the wrong one is proved inconsistent, so the right one is kept, not the hull."""
    k = 10
    sc = _ambiguous(eight(1, closures=True), k, wrong_first=False)
    s = run_minimal(sc)
    assert rejected_keys(s) == {link_key("odometry", k, 1)} and not s.resolution.undecided
    assert truth_inside(s, sc) == (48, 48)


def test_cli_outliers_minimal(tmp_path, capsys):
    sc, planted = plant(eight(2, closures=True), 3, 22, (0.0, 2.0, 0.0))
    path = tmp_path / "eight.toml"
    path.write_text(to_toml(sc), encoding="utf-8")
    assert main(["slam", str(path), "--json", "--outliers", "minimal"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["rejected"] == [{"kind": "closure", "from": "3", "to": "22", "line": None, "step": 22,
                                "reason": "inconsistent with the map"}]
    assert doc["stats"]["assumes"] == "the boxes hold if the accepted measurements are within their bounds"
    assert doc["stats"]["outliers"] == "minimal" and doc["stats"]["converged"] and doc["stats"]["runs"] == 2
    for p in doc["poses"]:
        box = (np.array([p["x"][0], p["y"][0], p["theta"][0]]), np.array([p["x"][1], p["y"][1], p["theta"][1]]))
        assert contains(box, sc.truth.poses[int(p["name"]) - 1], 1e-9)
    assert main(["slam", str(path)]) == 0
    text = capsys.readouterr().out
    assert "rejected: closure 3 -> 22:" not in text and text.count("rejected:") >= 8
    assert main(["slam", str(path), "--outliers", "minimal"]) == 0
    text = capsys.readouterr().out
    assert "rejected: closure 3 -> 22: inconsistent with the map" in text
    assert "outliers: minimal: 1 measurements dropped" in text
    assert main(["slam", str(path), "--outliers", "maximal"]) == 2
    assert "--outliers" in capsys.readouterr().err


def test_odometry_hypotheses_in_toml(tmp_path):
    sc = eight(1, closures=True)
    st = sc.steps[9]
    good = st.odometry
    st.odometry, st.hypotheses = (good[0] + 1.0, good[1] - 1.5, good[2] + 0.4), [good]
    path = tmp_path / "h.toml"
    path.write_text(to_toml(sc), encoding="utf-8")
    from slam.scenario import read_scenario
    back = read_scenario(path)
    assert back.steps[9].hypotheses == [pytest.approx(good)] and back.steps[9].odometry == pytest.approx(st.odometry)
    bad = path.read_text().replace("[[steps]]  # pose 1\n", "[[steps]]  # pose 1\nodometry_hypotheses = [[1, 2, 3]]\n")
    path.write_text(bad)
    assert main(["slam", str(path)]) == 2


def test_cli_ambiguity(tmp_path, capsys):
    sc = _ambiguous(eight(2, closures=True), 44, wrong_first=True)
    for st in sc.steps[43:]:
        st.observations, st.closures = [], []
    path = tmp_path / "eight.toml"
    path.write_text(to_toml(sc), encoding="utf-8")
    assert main(["slam", str(path), "--json", "--outliers", "minimal"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["stats"]["undecided"] == 1
    assert [r["reason"].split(":")[0] for r in doc["rejected"]] == ["undecided", "undecided"]
    assert main(["slam", str(path), "--json", "--outliers", "minimal", "--ambiguity", "first"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["stats"]["undecided"] == 0 and len(doc["rejected"]) == 1
    assert main(["slam", str(path), "--ambiguity", "first"]) == 2
    err = capsys.readouterr().err
    assert "--ambiguity goes with --outliers minimal" in err and len(err.strip().splitlines()) == 1
