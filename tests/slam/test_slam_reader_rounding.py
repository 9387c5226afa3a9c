"""The SLAM readers' numbers enclosed (issue 23, row 1's audit): every decimal a
file gives passes through floating point before it becomes an interval, and the
interval must hold the decimal's own value.

* A pose graph's bounds ``±k·σ`` come from its information or covariance
  matrix: now in exact rational arithmetic (:func:`slam.datasets.variances`)
  and rounded up (:func:`slam.datasets.bound_above`). Before, ``3·√(1/660)``
  computed in floats was below the exact bound.
* A measurement ``v ± e`` (TOML or pose graph) becomes its link's box by
  :func:`slam.online.measurement_interval`, which encloses the conversion of
  both decimals. Before, ``0.061 ± 0.051`` gave a box starting at the float
  0.01, above the decimal 0.01.

The references are computed with mpmath at 60 digits, or exactly with rationals
of the decimal strings, not with the code under test.
"""

from fractions import Fraction

import mpmath
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from slam.datasets import read_pose_graph
from slam.online import SlamSession
from slam.scenario import read_scenario


def _decimals(lo, hi, places):
    return st.builds(lambda m, p: f"{m / 10 ** p:.{p}f}", st.integers(lo, hi), st.integers(0, places))


def _link_domains(session, rec):
    return [(session.store.variables[c].lo, session.store.variables[c].hi) for c in rec.cols]


@pytest.mark.parametrize("information", ["660", "847.61", "519.2"])
def test_pose_graph_bounds_hold_the_exact_three_sigma(tmp_path, information):
    # before: 3·√(1/660) in floats, below the exact 3/√660
    p = tmp_path / "g.g2o"
    p.write_text(f"EDGE_SE2 0 1 1 0 0 {information} 0 0 {information} 0 {information}\n")
    noise = read_pose_graph(p).steps[1].odometry_noise
    exact = Fraction(9) / Fraction(information)
    assert all(Fraction(e) ** 2 >= exact for e in noise), noise
    assert all(Fraction(e) ** 2 <= exact * (1 + Fraction(1, 10 ** 14)) for e in noise)   # and tight


def _mp_sigmas(entries, meaning, k):
    """k·√diag(C) at 60 digits, C the covariance of six decimals in g2o's order."""
    with mpmath.workdps(60):
        a, b, c, d, e, f = (mpmath.mpf(x) for x in entries)
        m = mpmath.matrix([[a, b, c], [b, d, e], [c, e, f]])
        cov = m ** -1 if meaning == "information" else m
        return [k * mpmath.sqrt(cov[i, i]) for i in range(3)]


@settings(max_examples=150, deadline=None)
@given(diag=st.lists(_decimals(1, 10 ** 6, 4), min_size=3, max_size=3),
       off=st.lists(_decimals(-10 ** 4, 10 ** 4, 4), min_size=3, max_size=3),
       k=st.sampled_from([1.0, 2.0, 2.5, 3.0, 0.7]),
       tag=st.sampled_from(["EDGE_SE2", "ODOMETRY"]))
def test_bounds_of_any_positive_definite_matrix_are_upper_bounds(tmp_path_factory, diag, off, k, tag):
    entries = [diag[0], off[0], off[1], diag[1], off[2], diag[2]]      # g2o's upper triangle
    q = [Fraction(x) for x in entries]
    a, b, c, d, e, f = q
    assume(a > 0 and a * d - b * b > 0 and a * (d * f - e * e) - b * (b * f - e * c) + c * (b * e - d * c) > 0)
    meaning = "information" if tag == "EDGE_SE2" else "covariance"
    p = tmp_path_factory.mktemp("g") / "g.txt"     # (the last number is never 0: never TORO's order)
    p.write_text(f"{tag} 0 1 1 0 0 {' '.join(entries)}\n")
    noise = read_pose_graph(p, sigma=k).steps[1].odometry_noise
    for got, want in zip(noise, _mp_sigmas(entries, meaning, k)):
        with mpmath.workdps(60):
            assert mpmath.mpf(got) >= want, (got, want)
            assert mpmath.mpf(got) <= want * (1 + mpmath.mpf(2) ** -48)


@settings(max_examples=300, deadline=None)
@given(v=_decimals(-10 ** 7, 10 ** 7, 6), e=_decimals(0, 10 ** 7, 6))
def test_measurement_boxes_hold_the_decimals(v, e):
    from slam.online import measurement_interval
    lo, hi = measurement_interval(float(v), float(e))
    assert Fraction(lo) <= Fraction(v) - Fraction(e) and Fraction(v) + Fraction(e) <= Fraction(hi)


def test_a_pose_graph_measurement_box_holds_its_decimals(tmp_path):
    # BR gives σ itself: with --sigma 1, the bearing's box is exactly 0.061 ± 0.051 in decimals
    p = tmp_path / "v.txt"
    p.write_text("ODOMETRY 0 1 1 0 0 0.01 0 0 0.01 0 0.01\nBR 1 5 0.061 9 0.051 0.1\n")
    s = SlamSession.run(read_pose_graph(p, sigma=1.0))
    rec = next(r for r in s.links if r.kind == "bearing_range")
    (blo, bhi), (rlo, rhi) = _link_domains(s, rec)[:2]
    assert Fraction(blo) <= Fraction("0.010") and Fraction("0.112") <= Fraction(bhi), (blo, bhi)
    assert Fraction(rlo) <= Fraction("8.9") and Fraction("9.1") <= Fraction(rhi)


def test_a_toml_measurement_box_holds_its_decimals(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text('kind = "slam"\nname = "s"\n\n[noise]\nodometry = [0.051, 0.1, 0.069]\n'
                 'observation = [0.1, 0.1, 0.1]\n\n[[steps]]\n\n[[steps]]\nodometry = [0.061, 0.3, 0.081]\n')
    s = SlamSession.run(read_scenario(p))
    rec = next(r for r in s.links if r.kind == "pose")
    (xlo, xhi), (ylo, yhi), (tlo, thi) = _link_domains(s, rec)
    for (lo, hi), v, e in (((xlo, xhi), "0.061", "0.051"), ((ylo, yhi), "0.3", "0.1"),
                           ((tlo, thi), "0.081", "0.069")):
        assert Fraction(lo) <= Fraction(v) - Fraction(e) and Fraction(v) + Fraction(e) <= Fraction(hi), (lo, hi)
