"""The hull of the feasible set by local optimisation: how much the boxes overestimate.

A run's boxes enclose every configuration of the poses and landmarks whose
measurements lie inside their bounds (the feasible set). How much wider than
needed they are is the ratio of a box to the **hull**: the extreme ``x`` and ``y``
of a frame over the feasible set. The hull is found here by local optimisation
(sequential linear programming, each step a sparse LP solved by HiGHS):
``max x_F`` (and ``min``, and ``y``) over every frame's pose, subject to every
accepted link's bounds, ``-e ≤ measured(config) - z ≤ e`` per component,
started from a feasible point (the truth of a simulated scenario,
GTSAM's estimate of a dataset). A local optimum is a point of the feasible set,
so each extreme found lies inside the true hull: the widths here are **lower
bounds** of the hull's, and ``box / hull`` is an upper bound of the true
overestimation. An extreme outside its box would disprove the box (never seen;
:func:`hull_ratios` reports it).

The constraints, for a link ``a -> b`` with measurement ``z`` and bounds ``e``:

* ``pose``: ``a⁻¹·b = (x, y, θ)``, the angle's residual taken on the branch of
  the starting point (``θ_b - θ_a - z_θ - 2πk``, ``k`` fixed), so it is smooth;
* ``point``: ``R(θ_a)ᵀ (p_b - t_a) = (x, y)``;
* ``bearing_range``: ``atan2`` of that vector (the same branch rule) and its norm.
"""

from __future__ import annotations

import math
import time

import numpy as np

from .online import SlamSession, pose_frame


def _layout(session: SlamSession):
    """The unknowns: ``frame -> (column of x, column of y, column of θ or -1)``;
    pose 1 is the origin (no unknowns)."""
    root = pose_frame(1)
    cols, n = {}, 0
    points = {f"@{name}" for name in session.point_landmarks}
    for rec in session.links:
        for f in (rec.source, rec.target):
            if f == root or f in cols:
                continue
            if f in points:
                cols[f] = (n, n + 1, -1)
                n += 2
            else:
                cols[f] = (n, n + 1, n + 2)
                n += 3
    return cols, n


class Problem:
    """The bounded-error feasible set of a run's accepted links, as smooth constraints
    ``|r(v)| ≤ e`` on residuals ``r`` (one per link component), vectorised.

    Parameters
    ----------
    session : SlamSession
        Its accepted links are the constraints.
    start : dict
        A feasible point: frame -> ``(x, y, θ)`` (``(x, y)`` for a point landmark);
        the branch of every angle residual is fixed there.
    """

    def __init__(self, session: SlamSession, start: dict):
        self.cols, self.n = _layout(session)
        none = (-1, -1, -1)
        links = list(session.links)
        self.kind = np.array([{"pose": 0, "point": 1, "bearing_range": 2}[r.kind] for r in links], dtype=int)
        self.a = np.array([self.cols.get(r.source, none) for r in links], dtype=int).reshape(-1, 3)
        self.b = np.array([self.cols.get(r.target, none) for r in links], dtype=int).reshape(-1, 3)
        self.z = np.array([tuple(r.value) + (0.0,) * (3 - len(r.value)) for r in links]).reshape(-1, 3)
        self.e = np.array([tuple(r.noise) + (np.inf,) * (3 - len(r.noise)) for r in links]).reshape(-1, 3)
        self.x0 = np.zeros(self.n)
        for f, (i, j, k) in self.cols.items():
            p = start[f]
            self.x0[i], self.x0[j] = p[0], p[1]
            if k >= 0:
                self.x0[k] = p[2] if len(p) > 2 else 0.0
        self.turns = np.zeros((len(links), 3))
        r = self._raw(self.x0)[0]
        self.turns[:, 2] = np.where(self.kind == 0, np.round(r[:, 2] / (2 * math.pi)), 0.0)
        self.turns[:, 0] = np.where(self.kind == 2, np.round(r[:, 0] / (2 * math.pi)), 0.0)
        # the residual components that exist (a point has two)
        self.used = np.isfinite(self.e)

    def _get(self, v, idx):
        vv = np.concatenate([v, [0.0]])
        return vv[np.where(idx >= 0, idx, len(v))]

    def _raw(self, v):
        ax, ay, at = (self._get(v, self.a[:, i]) for i in range(3))
        bx, by, bt = (self._get(v, self.b[:, i]) for i in range(3))
        c, s = np.cos(at), np.sin(at)
        dx, dy = bx - ax, by - ay
        lx, ly = c * dx + s * dy, -s * dx + c * dy
        rho = np.hypot(lx, ly)
        r = np.zeros((len(self.kind), 3))
        pose_or_point = self.kind <= 1
        r[:, 0] = np.where(pose_or_point, lx - self.z[:, 0], np.arctan2(ly, lx) - self.z[:, 0])
        r[:, 1] = np.where(pose_or_point, ly - self.z[:, 1], rho - self.z[:, 1])
        r[:, 2] = np.where(self.kind == 0, bt - at - self.z[:, 2], 0.0)
        return r, (c, s, lx, ly, rho)

    def residuals(self, v) -> np.ndarray:
        """The residuals, shape ``(links, 3)`` (0 where a link has no third component)."""
        r = self._raw(v)[0] - 2 * math.pi * self.turns
        return np.where(self.used, r, 0.0)

    def violation(self, v) -> float:
        """The largest ``|r| / e`` (at most 1 on the feasible set)."""
        r = self.residuals(v)
        with np.errstate(divide="ignore", invalid="ignore"):
            q = np.where(self.used, np.abs(r) / self.e, 0.0)
        return float(q.max()) if q.size else 0.0

    def jacobian(self, v):
        """The Jacobian of the used residuals (a sparse matrix, rows in the order of
        ``residuals(v)[used]``)."""
        from scipy.sparse import csr_matrix
        _, (c, s, lx, ly, rho) = self._raw(v)
        m = len(self.kind)
        # d(lx, ly) / d(ax, ay, at, bx, by)
        dlx = np.stack([-c, -s, ly, c, s], axis=1)
        dly = np.stack([s, -c, -lx, -s, c], axis=1)
        br = (self.kind == 2)[:, None]
        rho2 = np.maximum(rho * rho, 1e-300)[:, None]
        dphi = (lx[:, None] * dly - ly[:, None] * dlx) / rho2
        drho = (lx[:, None] * dlx + ly[:, None] * dly) / np.maximum(rho, 1e-300)[:, None]
        d0 = np.where(br, dphi, dlx)
        d1 = np.where(br, drho, dly)
        cols5 = np.stack([self.a[:, 0], self.a[:, 1], self.a[:, 2], self.b[:, 0], self.b[:, 1]], axis=1)
        rows, cs, vals = [], [], []
        for comp, d in ((0, d0), (1, d1)):
            rr = np.repeat(np.arange(m) * 3 + comp, 5)
            rows.append(rr)
            cs.append(cols5.ravel())
            vals.append(d.ravel())
        pose = np.flatnonzero(self.kind == 0)
        rows += [pose * 3 + 2, pose * 3 + 2]
        cs += [self.a[pose, 2], self.b[pose, 2]]
        vals += [-np.ones(len(pose)), np.ones(len(pose))]
        rows, cs, vals = np.concatenate(rows), np.concatenate(cs), np.concatenate(vals)
        keep = cs >= 0
        J = csr_matrix((vals[keep], (rows[keep], cs[keep])), shape=(3 * m, self.n))
        return J[np.flatnonzero(self.used.ravel())]


def extreme(problem: Problem, col: int, sign: float, *, margin: float = 1e-3, iterations: int = 200,
            step: tuple[float, float] = (5.0, 0.2)) -> float:
    """The value of ``v[col]`` at the largest ``sign · v[col]`` found over the
    feasible set, by sequential linear programming from the start point: each
    step is the LP (HiGHS) of the bounds linearised at the current point, shrunk
    by ``margin``, in a trust region (``step`` metres and radians at first); a
    step that stays feasible is taken and the region doubles, one that leaves
    the feasible set is halved (then the region is quartered). Every point kept
    is feasible, so the value is that of a feasible configuration."""
    from scipy.optimize import linprog
    from scipy.sparse import vstack
    v = problem.x0.copy()
    is_angle = np.zeros(problem.n, dtype=bool)
    for _, _, k in problem.cols.values():
        if k >= 0:
            is_angle[k] = True
    radius = np.where(is_angle, step[1], step[0])
    most = np.where(is_angle, 1.0, 1e4)
    cost = np.zeros(problem.n)
    cost[col] = -sign
    used = problem.used.ravel()
    lim = problem.e.ravel()[used] * (1 - margin)
    for _ in range(iterations):
        r = problem.residuals(v).ravel()[used]
        J = problem.jacobian(v)
        res = linprog(cost, A_ub=vstack([J, -J]).tocsr(), b_ub=np.concatenate([lim - r, lim + r]),
                      bounds=np.stack([-radius, radius], axis=1), method="highs")
        if res.status != 0 or res.x is None:
            radius = radius / 4
            if radius.max() < 1e-9:
                break
            continue
        d = res.x
        if -cost @ d <= 1e-9 * (1 + abs(v[col])):
            break
        for alpha in (1.0, 0.5):
            if problem.violation(v + alpha * d) <= 1.0:
                v = v + alpha * d
                radius = np.minimum(radius * 2, most) if alpha == 1.0 else radius
                break
        else:
            radius = radius / 4
            if radius.max() < 1e-9:
                break
    return float(v[col])


def extremes(problem: Problem, frame: str) -> dict:
    """``{"x": (min, max), "y": (min, max)}`` of a frame over the feasible set
    (:func:`extreme`, four optimisations)."""
    i, j, _ = problem.cols[frame]
    return {"x": (extreme(problem, i, -1.0), extreme(problem, i, 1.0)),
            "y": (extreme(problem, j, -1.0), extreme(problem, j, 1.0))}


def hull_ratios(session: SlamSession, boxes: dict, start: dict, frames: list[str]) -> list[dict]:
    """For each frame of ``frames``: its box's width in x and y, the hull's (found by
    :func:`extremes`), their ratios and whether the extremes lie in the box.

    Parameters
    ----------
    session : SlamSession
        The run (its accepted links are the constraints).
    boxes : dict
        Frame -> ``(lo, hi)`` (:func:`slam.enclosure.enclosures`).
    start : dict
        A feasible point: frame -> ``(x, y, θ)`` (or ``(x, y)`` for a point landmark).
    frames : list of str
        The frames to measure.

    Examples
    --------
    >>> from slam.simulate import lobby
    >>> from slam.enclosure import enclosures
    >>> sc = lobby(1)
    >>> s = SlamSession.run(sc)
    >>> start = {pose_frame(k + 1): p for k, p in enumerate(sc.truth.poses)}
    >>> start.update({"@" + n: p for n, p in sc.truth.landmarks.items()})
    >>> r = hull_ratios(s, enclosures(s), start, ["5"])[0]
    >>> r["inside"], 1.0 <= r["ratio_x"] < 1.6, round(r["hull_x"], 1)
    (True, True, 1.7)
    """
    problem = Problem(session, start)
    out = []
    for f in frames:
        t0 = time.perf_counter()
        ext = extremes(problem, f)
        lo, hi = boxes[f]
        wx, wy = float(hi[0] - lo[0]), float(hi[1] - lo[1])
        hx, hy = ext["x"][1] - ext["x"][0], ext["y"][1] - ext["y"][0]
        eps = 1e-6 * (1 + max(abs(lo[0]), abs(hi[0]), abs(lo[1]), abs(hi[1])))
        inside = (lo[0] - eps <= ext["x"][0] and ext["x"][1] <= hi[0] + eps
                  and lo[1] - eps <= ext["y"][0] and ext["y"][1] <= hi[1] + eps)
        out.append({"frame": f, "box_x": wx, "box_y": wy, "hull_x": hx, "hull_y": hy,
                    "ratio_x": wx / hx if hx > 0 else math.inf, "ratio_y": wy / hy if hy > 0 else math.inf,
                    "inside": bool(inside), "seconds": time.perf_counter() - t0})
    return out
