"""A search for 3-RPS designs whose forward kinematics has many real assembly modes (issue 22):
where ``models/spatial/3rps-16.toml``'s numbers come from.

The base lies in the plane z = 0 with its revolute axes in it, so leg ``i``'s platform joint
lies on the circle ``a_i + L_i (cos θ_i w_i + sin θ_i k)``, ``w_i = u_i × k`` normalised. A
design is counted numerically by a sweep over ``θ_1``: the platform triangle's other two joints
are at their distances from ``P_1`` on their circles (two points each, where they reach), and
each of the four branches' ``|P_2 - P_3|² - d_23²`` changes sign at a mode. Random designs
(base, axes, leg lengths, platform) are drawn until one counts 12; random steps that keep
the count then climb it, to 16 if they can. A design of 16 is rounded (``--decimals``, axes to
the nearest Pythagorean direction, a unit vector of rationals), and its count is made exact:
the resultants of the three pair equations in the half-angle tangents, a polynomial of degree
16 in ``t_1``, whose real roots sympy counts (Sturm). A count is exact only there; the sweep
can miss two close roots.

    python benchmarks/search_3rps.py                    # one design of 16 (a minute or two)
    python benchmarks/search_3rps.py --seed 3 --designs 5 --seconds 600

Each design found is printed as the lines of a ``spatial`` model, and its exact count. The
shipped ``3rps-16.toml`` is one such design, found by the same sweep, climb and rounding in a
scratch version of this script (its axes from the Pythagorean directions of hypotenuse at most
25); a run of this one finds others: the random walks depend on the seed and on the time they
get (``--seed 1``: one design of 16 in 35 s of CPU).
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
import sympy as sp

K = np.array([0.0, 0.0, 1.0])


def sweep_count(base, axes, lengths, d12, d13, d23, n=8000) -> int:
    """Sign changes of ``|P_2 - P_3|² - d_23²`` over ``n`` angles of leg 1, on the four branches."""
    base, lengths = np.asarray(base, float), np.asarray(lengths, float)
    u = np.asarray(axes, float)
    w = np.stack([u[:, 1], -u[:, 0], np.zeros(3)], 1)
    w /= np.linalg.norm(w, axis=1, keepdims=True)
    th = np.linspace(-np.pi, np.pi, n, endpoint=False) + 1e-4
    p1 = base[0] + lengths[0] * (np.cos(th)[:, None] * w[0] + np.sin(th)[:, None] * K)
    found = []
    for i, d in ((1, d12), (2, d13)):
        v = base[i] - p1  # A cos θ + B sin θ = C for P_i's angle θ
        a, b = 2 * lengths[i] * v @ w[i], 2 * lengths[i] * v @ K
        c = (d * d - np.sum(v * v, 1) - lengths[i] ** 2) / np.hypot(a, b)
        phi, half = np.arctan2(b, a), np.arccos(np.clip(c, -1, 1))
        found.append((np.abs(c) <= 1, [base[i] + lengths[i] * (np.cos(t)[:, None] * w[i] + np.sin(t)[:, None] * K)
                                       for t in (phi + half, phi - half)]))
    (ok2, b2), (ok3, b3) = found
    ok = ok2 & ok3 & np.roll(ok2 & ok3, -1)
    total = 0
    for p2 in b2:
        for p3 in b3:
            g = np.sum((p2 - p3) ** 2, 1) - d23 * d23
            total += int(np.sum(ok & (np.sign(g) != np.sign(np.roll(g, -1)))))
    return total


def _parts(x):
    """The design vector: base xy (6), axis angles (3), leg lengths (3), platform xy (6)."""
    base = np.zeros((3, 3))
    base[:, :2] = x[:6].reshape(3, 2)
    axes = np.stack([np.cos(x[6:9]), np.sin(x[6:9]), np.zeros(3)], 1)
    plat = x[12:18].reshape(3, 2)
    d = [float(np.linalg.norm(plat[i] - plat[j])) for i, j in ((0, 1), (0, 2), (1, 2))]
    return base, axes, np.abs(x[9:12]), d


def count(x, n=8000) -> int:
    base, axes, lengths, d = _parts(x)
    return sweep_count(base, axes, lengths, *d, n=n)


def random_design(rng):
    return np.concatenate([rng.uniform(-1, 1, 6) * rng.choice([1, 2, 4]), rng.uniform(0, np.pi, 3),
                           rng.uniform(0.2, 3, 3) * rng.choice([0.5, 1, 2]),
                           rng.uniform(-1, 1, 6) * rng.choice([0.5, 1, 2, 4])])


def climb(x, rng, steps=400, scale=0.05):
    """Random steps that keep the count or raise it; stops at 16."""
    c = count(x)
    for _ in range(steps):
        y = x + rng.normal(size=x.size) * scale * np.abs(x).mean()
        cy = count(y)
        if cy >= c:
            x, c = y, cy
            if c >= 16:
                break
    return x, c


PYTHAGOREAN = sorted({(sx * p, q, m * m + k * k)
                      for m in range(1, 9) for k in range(m) if math.gcd(m, k) == 1 and (m - k) % 2
                      for p, q in ((m * m - k * k, 2 * m * k), (2 * m * k, m * m - k * k)) for sx in (1, -1)})


def rounded(x, decimals=1):
    """The design as a model's numbers: ``a_1`` at the origin, the platform ``(0,0) (d12,0) (x3,y3)``,
    axes the nearest Pythagorean directions (modulo π: an axis and its opposite are one)."""
    base, axes, lengths, _ = _parts(x)
    plat = x[12:18].reshape(3, 2) - x[12:14]
    e1 = plat[1] / np.linalg.norm(plat[1])
    x3, y3 = plat[2] @ e1, abs(plat[2] @ np.array([-e1[1], e1[0]]))

    def r(v):
        return round(float(v), decimals) + 0.0

    def axis(u):
        ang = math.atan2(u[1], u[0]) % math.pi
        return min(PYTHAGOREAN, key=lambda t: min(abs(ang - math.atan2(t[1], t[0]) % math.pi),
                                                  math.pi - abs(ang - math.atan2(t[1], t[0]) % math.pi)))[:2]

    return ([[r(p[0] - base[0][0]), r(p[1] - base[0][1]), 0] for p in base], [[*axis(u), 0] for u in axes],
            [r(v) for v in lengths], [[0, 0, 0], [r(np.linalg.norm(plat[1])), 0, 0], [r(x3), r(y3), 0]])


def exact_count(base, axes, lengths, platform) -> tuple[int, int]:
    """The degree in ``t_1`` of the eliminated polynomial and its number of real roots, exactly."""
    t = sp.symbols("t1 t2 t3")
    a = [sp.Matrix([sp.Rational(str(c)) for c in p]) for p in base]
    b = [sp.Matrix([sp.Rational(str(c)) for c in p]) for p in platform]
    rho = [sp.Rational(str(v)) for v in lengths]
    w = [sp.Matrix([u[1], -u[0], 0]) / sp.sqrt(sp.Integer(u[0]) ** 2 + sp.Integer(u[1]) ** 2) for u in axes]
    k = sp.Matrix([0, 0, 1])

    def pair(i, j):  # |P_i - P_j|² = |b_i - b_j|², times (1 + t_i²)(1 + t_j²): degree 2 in each
        ni, nj = 1 + t[i] ** 2, 1 + t[j] ** 2
        e = ((a[i] * ni + rho[i] * ((1 - t[i] ** 2) * w[i] + 2 * t[i] * k)) * nj
             - (a[j] * nj + rho[j] * ((1 - t[j] ** 2) * w[j] + 2 * t[j] * k)) * ni)
        return sp.expand(sp.cancel((e.dot(e) - (b[i] - b[j]).dot(b[i] - b[j]) * ni ** 2 * nj ** 2) / (ni * nj)))

    f12, f23, f31 = pair(0, 1), pair(1, 2), pair(2, 0)
    g = sp.Poly(sp.resultant(f12, sp.resultant(f23, f31, t[2]), t[1]), t[0])
    return g.degree(), g.count_roots()


def toml(design) -> str:
    base, axes, lengths, platform = design

    def nums(v):
        return "[" + ", ".join(f"{c:g}" for c in v) + "]"

    return (f'legs = "RPS"\nlengths = {nums(lengths)}\n[base]\npoints = [{", ".join(map(nums, base))}]\n'
            f'axes = [{", ".join(map(nums, axes))}]\n[platform]\npoints = [{", ".join(map(nums, platform))}]')


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--seconds", type=float, default=300, help="stop after this long (default 300)")
    ap.add_argument("--designs", type=int, default=1, help="stop after this many exact designs of 16")
    ap.add_argument("--decimals", type=int, default=1)
    args = ap.parse_args(argv)
    rng = np.random.default_rng(args.seed)
    start, cpu, found, starts = time.perf_counter(), time.process_time(), 0, []
    while time.perf_counter() - start < args.seconds and found < args.designs:
        if len(starts) < 3:  # random designs until a few of 12
            x = random_design(rng)
            if count(x) >= 12:
                starts.append(x)
            continue
        x, c = climb(starts[rng.integers(len(starts))], rng)
        if c < 16:
            continue
        design = rounded(x, args.decimals)
        degree, real = exact_count(*design)
        print(f"# sweep 16; rounded: degree {degree}, {real} real roots (exact)", flush=True)
        if real == 16:
            found += 1
            print(toml(design), "\n", flush=True)
    print(f"# {found} design(s) of 16 in {time.perf_counter() - start:.0f} s wall, "
          f"{time.process_time() - cpu:.0f} s CPU")


if __name__ == "__main__":
    main()
