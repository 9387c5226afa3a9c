"""Closed forms of curves and surfaces, in plain numpy: what the manifold tests hold cuik to.

Nothing here uses cuik. Each set is given by the points it holds (a sample drawn
from its parametrisation) and by its solutions for given values of some unknowns
(``solve_for``), so that a box said to be crossed by the set can be checked: for
each value of its parameters, exactly one closed-form solution lies in the box.

The four-bar of the linkage models is the loop
``Rz(θ1) Tx(l1) · Rz(θ2) Tx(l2) · Rz(θ3) Tx(l3) · Rz(θ4) Tx(l4) = I`` with the joint
angles ``θ = (O2, A, B, O4)`` and ``l = (crank, coupler, rocker, -ground)``.
"""

from __future__ import annotations

import itertools
import math

import numpy as np

TWO_PI = 2 * math.pi


def wrap(a):
    """Angle(s) modulo 2π in [-π, π)."""
    return (np.asarray(a, dtype=float) + math.pi) % TWO_PI - math.pi


def _circle_meets(c1, r1, c2, r2):
    """The intersections of the circles ``|p - c1| = |r1|`` and ``|p - c2| = |r2|`` (0, 1 or 2)."""
    c1, c2 = np.asarray(c1, float), np.asarray(c2, float)
    r1, r2 = abs(r1), abs(r2)
    dv = c2 - c1
    d = float(np.hypot(*dv))
    if d == 0:
        return []
    x = (r1 * r1 - r2 * r2 + d * d) / (2 * d)
    h2 = r1 * r1 - x * x
    if h2 < -1e-12:
        return []
    u = dv / d
    nrm = np.array([-u[1], u[0]])
    h = math.sqrt(max(h2, 0.0))
    pts = [c1 + x * u + h * nrm, c1 + x * u - h * nrm]
    return pts[:1] if h == 0 else pts


def _heading(v, length):
    """The angle of the direction ``v / length`` (a signed length flips it)."""
    v = np.asarray(v, float) / length
    return math.atan2(v[1], v[0])


def four_bar_given(k: int, value: float, lengths) -> list[np.ndarray]:
    """The configurations ``(O2, A, B, O4)`` of the four-bar with joint ``k`` at ``value``.

    The loop is cyclic: starting it at joint ``k`` gives a loop of the same form with
    the lengths turned, so one solver (the crank angle given, circle intersection)
    serves every joint.
    """
    turned = [lengths[(k + i) % 4] for i in range(4)]
    a = turned[0] * np.array([math.cos(value), math.sin(value)])
    c = np.array([-turned[3], 0.0])      # the last frame's origin: Tx(l4) brings it to 0
    out = []
    for b in _circle_meets(a, turned[1], c, turned[2]):
        p1 = value
        p2 = _heading(b - a, turned[1])
        p3 = _heading(c - b, turned[2])
        rel = [p1, p2 - p1, p3 - p2, -p3]
        theta = np.empty(4)
        for i in range(4):
            theta[(k + i) % 4] = rel[i]
        out.append(wrap(theta))
    return out


def four_bar_lengths(ground, crank, coupler, rocker):
    """``l = (crank, coupler, rocker, -ground)`` for :func:`four_bar_given`."""
    return (crank, coupler, rocker, -ground)


def four_bar_joints(theta, lengths) -> np.ndarray:
    """The four joint points ``(O2, A, B, O4)`` of a configuration, ``(4, 2)``."""
    pts = [np.zeros(2)]
    phi = 0.0
    for i in range(3):
        phi += theta[i]
        pts.append(pts[-1] + lengths[i] * np.array([math.cos(phi), math.sin(phi)]))
    return np.array(pts)


def four_bar_residual(theta, lengths) -> float:
    """How far the configuration is from closing the loop."""
    p = four_bar_joints(theta, lengths)
    phi = float(np.sum(theta[:3]))
    end = p[3] + lengths[3] * np.array([math.cos(phi + theta[3]), math.sin(phi + theta[3])])
    return float(max(np.max(np.abs(end)), abs(math.remainder(float(np.sum(theta)), TWO_PI))))


def four_bar_sample(lengths, count: int = 90) -> np.ndarray:
    """Points of the whole configuration curve: every joint driven over a grid in turn
    (a joint that rocks still reaches every part of the curve through another)."""
    out = []
    for k in range(4):
        for v in np.linspace(-math.pi, math.pi, count, endpoint=False) + 1e-3:
            out.extend(four_bar_given(k, float(v), lengths))
    return np.array(out)


def four_bar_turning(j: int, lengths) -> list[np.ndarray]:
    """The turning points of joint ``j``: where the tangent's component along ``θ_j``
    vanishes, i.e. the other three joints are collinear. Those are consecutive
    around the loop, so the middle one, ``(j + 2) mod 4``, has its angle at 0 or π.
    The change points (all four collinear, :func:`four_bar_all_collinear`) are left out."""
    middle = (j + 2) % 4
    out = [q for v in (0.0, math.pi) for q in four_bar_given(middle, v, lengths)]
    singular = four_bar_all_collinear(lengths)
    return [q for q in _dedupe(out, 1e-9) if not any(np.max(np.abs(wrap(q - s))) < 1e-6 for s in singular)]


def _dedupe(points, tol):
    out = []
    for p in points:
        if not any(np.max(np.abs(wrap(p - q))) < tol for q in out):
            out.append(p)
    return out


def four_bar_all_collinear(lengths) -> list[np.ndarray]:
    """The change points: configurations with the four joints on one line (signed
    lengths along the ground line that close the loop)."""
    out = []
    for signs in itertools.product((1.0, -1.0), repeat=3):
        if abs(sum(s * li for s, li in zip(signs, lengths[:3])) + lengths[3]) < 1e-12:
            # absolute headings 0 or π along the ground line, then the relative angles
            phis = [0.0 if s > 0 else math.pi for s in signs]
            theta = [phis[0], phis[1] - phis[0], phis[2] - phis[1], -phis[2]]
            out.append(wrap(theta))
    return _dedupe(out, 1e-9)


def grashof(ground, crank, coupler, rocker) -> str:
    """``"grashof"``, ``"change-point"`` or ``"non-grashof"``: ``s + l`` against ``p + q``."""
    ls = sorted([ground, crank, coupler, rocker])
    d = ls[0] + ls[3] - ls[1] - ls[2]
    return "change-point" if abs(d) < 1e-12 else ("grashof" if d < 0 else "non-grashof")


# -- surfaces and plane curves ---------------------------------------------------

def circle_solve(p: int, value: float, a: float = 1.0, b: float = 1.0) -> list[float]:
    """``(x/a)² + (y/b)² = 1``: the other unknown for ``x`` (``p = 0``) or ``y`` (``p = 1``) given."""
    r, s = (a, b) if p == 0 else (b, a)
    q = 1 - (value / r) ** 2
    return [] if q < 0 else sorted({s * math.sqrt(q), -s * math.sqrt(q)})


def sphere_solve(free: int, values) -> list[float]:
    """``x² + y² + z² = 1``: the unknown ``free`` for the two others given."""
    q = 1 - sum(v * v for v in values)
    return [] if q < 0 else sorted({math.sqrt(q), -math.sqrt(q)})


def torus_solve(free: int, values, big: float = 2.0, small: float = 1.0) -> list[float]:
    """``(√(x² + y²) - R)² + z² = r²``: the unknown ``free`` (0, 1, 2 for x, y, z) given the two others."""
    if free == 2:
        x, y = values
        q = small ** 2 - (math.hypot(x, y) - big) ** 2
        return [] if q < 0 else sorted({math.sqrt(q), -math.sqrt(q)})
    other, z = values
    q = small ** 2 - z * z
    if q < 0:
        return []
    out = set()
    for rho in (big + math.sqrt(q), big - math.sqrt(q)):
        w = rho * rho - other * other
        if rho >= 0 and w >= 0:
            out.update({math.sqrt(w), -math.sqrt(w)})
    return sorted(out)


def sphere_sample(count: int = 400) -> np.ndarray:
    """Points of the unit sphere (a Fibonacci lattice)."""
    k = np.arange(count) + 0.5
    z = 1 - 2 * k / count
    phi = k * math.pi * (3 - math.sqrt(5))
    r = np.sqrt(1 - z * z)
    return np.column_stack([r * np.cos(phi), r * np.sin(phi), z])


def torus_sample(count: int = 30, big: float = 2.0, small: float = 1.0) -> np.ndarray:
    """Points of the torus on a grid of its two angles."""
    u, v = np.meshgrid(np.linspace(0, TWO_PI, count, endpoint=False) + 0.01,
                       np.linspace(0, TWO_PI, count, endpoint=False) + 0.02)
    u, v = u.ravel(), v.ravel()
    rho = big + small * np.cos(v)
    return np.column_stack([rho * np.cos(u), rho * np.sin(u), small * np.sin(v)])
