"""The five-bar of ``models/linkages/five-bar.toml`` in closed form, in plain numpy (no cuik).

Ground pivots ``O1 = (0, 0)`` and ``O5 = (3, 0)``; the cranks (length 2) end at
``P_A = 2 (cos O1, sin O1)`` and ``P_B = (3, 0) - 2 (cos -O5, sin -O5)`` (the joint ``O5``
turns the ground relative to the right crank); the distal links (2.5 each) meet at
``C``, one of the two intersections of the circles of radius 2.5 about ``P_A`` and
``P_B``. The joint angles are relative: ``A`` from the left crank to the left distal
link, ``C`` between the distal links, ``B`` from the right distal link to the right
crank, with ``O1 + A + C + B + O5 ≡ 0``.

- **Assembly modes**: for inputs ``(O1, O5)`` with ``0 < d = |P_B - P_A| < 5`` two
  configurations, ``C`` on either side of the line ``P_A P_B``: the **mode**
  ``sign((P_B - P_A) × (C - P_A))``;
- **Type II (output) singularities** for the inputs ``(O1, O5)``: the distal links
  collinear, either stretched (``d = 5``, the circles tangent: ``C`` the midpoint,
  the two modes meet) or folded (``d = 0``: ``P_A = P_B`` at ``O1 = O5 = ±acos(3/4)``,
  ``C`` anywhere on the circle about them, a circle of configurations).
"""

from __future__ import annotations

import math

import numpy as np

from tests.helpers.paths import MODELS

TWO_PI = 2 * math.pi
CRANK, DISTAL, GROUND = 2.0, 2.5, 3.0
#: the inputs where ``P_A = P_B`` (the folded singular circles)
FOLDED = math.acos(3.0 / 4.0)
#: the model file, and the two squares of the cranks ``(O1, O5)`` the tests limit it to:
#: A holds no output singularity (by the closed form), B holds the stretched one
FIVE_BAR = MODELS / "linkages" / "five-bar.toml"
REGION_A = (1.2, 1.6)
REGION_B = (2.0, 2.2)


def limits(store, region):
    """The store's initial box with both cranks (unknowns 0 and 4) in ``region``."""
    lo, hi = (np.array(a, dtype=float) for a in store.initial_box())
    lo[[0, 4]], hi[[0, 4]] = region
    return lo, hi


def wrap(a):
    """Angle(s) modulo 2π in [-π, π)."""
    return (np.asarray(a, dtype=float) + math.pi) % TWO_PI - math.pi


def _u(t):
    return np.array([math.cos(t), math.sin(t)])


def pivots(o1: float, o5: float):
    """``P_A, P_B``: the moving ends of the cranks."""
    return CRANK * _u(o1), np.array([GROUND - CRANK * math.cos(o5), CRANK * math.sin(o5)])


def distance(o1, o5):
    """``d = |P_B - P_A|`` (arrays allowed)."""
    o1, o5 = np.asarray(o1, dtype=float), np.asarray(o5, dtype=float)
    dx = GROUND - CRANK * np.cos(o5) - CRANK * np.cos(o1)
    dy = CRANK * np.sin(o5) - CRANK * np.sin(o1)
    return np.hypot(dx, dy)


def angles(o1: float, o5: float, c) -> np.ndarray:
    """The joint angles ``(O1, A, C, B, O5)`` with the distal joint at ``c``."""
    pa, pb = pivots(o1, o5)
    left = math.atan2(c[1] - pa[1], c[0] - pa[0])
    right = math.atan2(pb[1] - c[1], pb[0] - c[0])
    return np.array([o1, float(wrap(left - o1)), float(wrap(right - left)), float(wrap(-o5 - right)), o5])


def configuration(o1: float, o5: float, mode: int):
    """The configuration of the inputs in the assembly mode ``mode`` (±1), or None."""
    pa, pb = pivots(o1, o5)
    v = pb - pa
    d = float(np.hypot(*v))
    if not 0.0 < d <= 2 * DISTAL:
        return None
    e = v / d
    h = math.sqrt(max(DISTAL * DISTAL - 0.25 * d * d, 0.0))
    c = 0.5 * (pa + pb) + mode * h * np.array([-e[1], e[0]])
    return angles(o1, o5, c)


def joints(x) -> np.ndarray:
    """The five joint centres ``O1, A, C, B, O5'`` chained from ``O1`` by the angles (``O5'``
    is where the chain ends: ``(3, 0)`` when the loop closes)."""
    o1, a, c, b, _ = x
    t1, t2, t3, t4 = o1, o1 + a, o1 + a + c, o1 + a + c + b
    p0 = np.zeros(2)
    p1 = p0 + CRANK * _u(t1)
    p2 = p1 + DISTAL * _u(t2)
    p3 = p2 + DISTAL * _u(t3)
    p4 = p3 + CRANK * _u(t4)
    return np.array([p0, p1, p2, p3, p4])


def residual(x) -> float:
    """How far the chain is from closing: ``O5'`` from ``(3, 0)``, and the total turn from 0."""
    p = joints(x)
    turn = float(np.sum(x))
    return float(max(abs(p[4][0] - GROUND), abs(p[4][1]), abs(math.sin(turn)), abs(1 - math.cos(turn))))


def mode(x) -> int:
    """The assembly mode of a configuration: ``sign((P_B - P_A) × (C - P_A))``."""
    p = joints(x)
    v, w = p[3] - p[1], p[2] - p[1]
    return int(np.sign(v[0] * w[1] - v[1] * w[0]))


def stretched(o1: float, lo: float, hi: float):
    """The ``O5`` in ``[lo, hi]`` with ``d(O1, O5) = 5`` (bisection; None when ``d - 5`` does not
    change sign there)."""
    f = lambda t: float(distance(o1, t)) - 2 * DISTAL  # noqa: E731
    a, b = lo, hi
    fa, fb = f(a), f(b)
    if fa * fb > 0:
        return None
    for _ in range(200):
        m = 0.5 * (a + b)
        if f(m) * fa > 0:
            a, fa = m, f(m)
        else:
            b = m
        if b - a < 1e-16:
            break
    return 0.5 * (a + b)


def stretched_configuration(o1: float, o5: float) -> np.ndarray:
    """The singular configuration at ``d = 5``: ``C`` the midpoint of ``P_A P_B``."""
    pa, pb = pivots(o1, o5)
    return angles(o1, o5, 0.5 * (pa + pb))


def folded_configurations(count: int = 60) -> list[np.ndarray]:
    """The folded singular configurations: ``P_A = P_B`` and ``C`` around the circle about it."""
    out = []
    for s in (1, -1):
        o = s * FOLDED
        pa, _ = pivots(o, o)
        for t in np.linspace(-math.pi, math.pi, count, endpoint=False):
            out.append(angles(o, o, pa + DISTAL * _u(t)))
    return out
