"""Independent reference solutions, in plain numpy: closed forms and numeric scans.

Nothing here uses cuik: these are the values the tests hold the solver to.
Angles are absolute (in the ground frame) unless said otherwise.
"""

from __future__ import annotations

import math

import numpy as np

TWO_PI = 2 * math.pi


def wrap(a):
    """Angle(s) modulo 2π in [-π, π)."""
    return (np.asarray(a, dtype=float) + math.pi) % TWO_PI - math.pi


def ang(v) -> float:
    return math.atan2(v[1], v[0])


def circles(c1, r1, c2, r2) -> list[np.ndarray]:
    """The intersections of the circles ``|p - c1| = r1`` and ``|p - c2| = r2``."""
    c1, c2 = np.asarray(c1, float), np.asarray(c2, float)
    dv = c2 - c1
    d = float(np.hypot(*dv))
    x = (r1 * r1 - r2 * r2 + d * d) / (2 * d)
    h2 = r1 * r1 - x * x
    if h2 < 0:
        return []
    u = dv / d
    n = np.array([-u[1], u[0]])
    h = math.sqrt(h2)
    return [c1 + x * u + h * n, c1 + x * u - h * n]


# -- planar linkages -----------------------------------------------------------------

def four_bar(theta2, a, b, c, d):
    """The assembly modes of the four-bar O2(0,0)-A-B-O4(d,0) with crank angle θ2.

    Returns the relative joint angles ``(A, B, O4)`` of the linkage model
    (crank O2→A along its x axis, coupler A→B, rocker B→O4, O4 back to the ground).
    """
    pa = a * np.array([math.cos(theta2), math.sin(theta2)])
    o4 = np.array([d, 0.0])
    out = []
    for pb in circles(pa, b, o4, c):
        phc, phr = ang(pb - pa), ang(o4 - pb)
        out.append(wrap([phc - theta2, phr - phc, -phr]))
    return out


def slider_crank(theta2, r, rod, e):
    """Assembly modes of the slider-crank: crank r from O2, rod length ``rod``, slider on y = e.

    Returns ``(A, B, S)``: relative angles at the crank pin and at the slider
    pin, and the slider's displacement x along the ground's x axis.
    """
    pa = r * np.array([math.cos(theta2), math.sin(theta2)])
    out = []
    for s in (1.0, -1.0):
        dx = s * math.sqrt(rod * rod - (e - pa[1]) ** 2)
        pb = np.array([pa[0] + dx, e])
        phr = ang(pb - pa)
        out.append(np.array([wrap(phr - theta2), wrap(-phr), pb[0]]))
    return out


def rpr3_modes(base, platform, rho, starts=40):
    """All assembly modes of a 3-RPR by multi-start Newton on the direct kinematics.

    Unknowns ``(t, ψ)``: ``B1 = A1 + ρ1 (cos t, sin t)``, platform angle ψ; the
    residuals are ``|B_i - A_i|² - ρ_i²`` for legs 2 and 3. Returns
    ``(t, ψ)`` pairs, deduplicated modulo 2π.
    """
    A = np.asarray(base, float)
    P = np.asarray(platform, float)  # platform points in the platform frame (P[0] = 0)

    def res(z):
        t, psi = z
        b1 = A[0] + rho[0] * np.array([math.cos(t), math.sin(t)])
        rot = np.array([[math.cos(psi), -math.sin(psi)], [math.sin(psi), math.cos(psi)]])
        return np.array([np.sum((b1 + rot @ P[i] - A[i]) ** 2) - rho[i] ** 2 for i in (1, 2)])

    return newton_scan(res, 2, starts)


def newton_scan(res, n, starts, iters=60, tol=1e-12, seed=0):
    """Roots of ``res`` on the torus ``[-π, π)^n`` from a grid (n ≤ 2) or random starts."""
    if n <= 2:
        g = np.linspace(-math.pi, math.pi, starts, endpoint=False)
        pts = np.array(np.meshgrid(*[g] * n)).reshape(n, -1).T
    else:
        pts = np.random.default_rng(seed).uniform(-math.pi, math.pi, (starts, n))
    roots: list[np.ndarray] = []
    for z in pts:
        z = z.copy()
        for _ in range(iters):
            f = res(z)
            jac = np.empty((len(f), n))
            h = 1e-7
            for k in range(n):
                e = np.zeros(n)
                e[k] = h
                jac[:, k] = (res(z + e) - res(z - e)) / (2 * h)
            try:
                step = np.linalg.lstsq(jac, -f, rcond=None)[0]
            except np.linalg.LinAlgError:
                break
            z = z + step
            if np.max(np.abs(step)) < tol:
                break
        if np.max(np.abs(res(z))) < 1e-9:
            z = wrap(z)
            if not any(np.max(np.abs(wrap(z - r))) < 1e-6 for r in roots):
                roots.append(z)
    return roots


# -- spatial arms --------------------------------------------------------------------

def rot(axis: str, q: float) -> np.ndarray:
    c, s = math.cos(q), math.sin(q)
    m = np.eye(4)
    i, j = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}[axis]
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def trans(x, y, z) -> np.ndarray:
    m = np.eye(4)
    m[:3, 3] = (x, y, z)
    return m


#: PUMA 560 in Craig's modified Denavit–Hartenberg parameters (metres):
#: (α_{i-1}, a_{i-1}, d_i) for i = 1..6
PUMA = [(0.0, 0.0, 0.0), (-math.pi / 2, 0.0, 0.0), (0.0, 0.4318, 0.15005),
        (-math.pi / 2, 0.0203, 0.4318), (math.pi / 2, 0.0, 0.0), (-math.pi / 2, 0.0, 0.0)]
PUMA_TOOL = 0.1  # the tool frame: Tz(0.1) from frame 6


def puma_fk(q, tool=PUMA_TOOL) -> np.ndarray:
    """``T_06 · Tz(tool)``, ``T_{i-1,i} = Rx(α_{i-1}) Tx(a_{i-1}) Rz(θ_i) Tz(d_i)``."""
    m = np.eye(4)
    for (alpha, a, d), th in zip(PUMA, q):
        m = m @ rot("x", alpha) @ trans(a, 0, 0) @ rot("z", th) @ trans(0, 0, d)
    return m @ trans(0, 0, tool)


def puma_ik(target, tool=PUMA_TOOL) -> list[np.ndarray]:
    """The closed-form inverse kinematics of the PUMA 560 (up to 8 solutions).

    Wrist partition (Craig, *Introduction to Robotics*, §4.7): the wrist centre
    ``p = t - tool · z`` fixes θ1 (the lateral offset ``-s1 px + c1 py = d3``),
    θ3 (the reach ``a3 c3 - d4 s3 = K``) and θ2 (a planar rotation); the wrist
    ``Rx(90°) R_36 = Rz(θ4) Ry(-θ5) Rz(θ6)`` is a ZYZ Euler decomposition.
    """
    a2, d3 = PUMA[2][1], PUMA[2][2]
    a3, d4 = PUMA[3][1], PUMA[3][2]
    p = target[:3, 3] - tool * target[:3, 2]
    px, py, pz = p
    out = []
    r = math.hypot(px, py)
    for s1 in (1, -1):
        th1 = math.atan2(py, px) - math.atan2(d3, s1 * math.sqrt(r * r - d3 * d3))
        K = (p @ p - a2 * a2 - a3 * a3 - d3 * d3 - d4 * d4) / (2 * a2)
        R = math.hypot(a3, d4)
        delta = math.atan2(d4, a3)
        for s3 in (1, -1):
            th3 = -delta + s3 * math.acos(K / R)
            c3, sn3 = math.cos(th3), math.sin(th3)
            v = np.array([a2 + a3 * c3 - d4 * sn3, a3 * sn3 + d4 * c3, d3])
            p1 = rot("z", -th1)[:3, :3] @ p
            q = rot("x", math.pi / 2)[:3, :3] @ p1
            th2 = math.atan2(q[1], q[0]) - math.atan2(v[1], v[0])
            t03 = np.eye(4)
            for (alpha, a, d), th in zip(PUMA[:3], (th1, th2, th3)):
                t03 = t03 @ rot("x", alpha) @ trans(a, 0, 0) @ rot("z", th) @ trans(0, 0, d)
            # frame 3 -> 4 has a constant Rx(α3) Tx(a3) Tz(d4) before Rz(θ4)
            r36 = t03[:3, :3].T @ target[:3, :3]
            m = rot("x", math.pi / 2)[:3, :3] @ r36
            for s5 in (1, -1):
                b = math.atan2(s5 * math.hypot(m[2, 0], m[2, 1]), m[2, 2])
                sb = math.sin(b)
                th4 = math.atan2(m[1, 2] / sb, m[0, 2] / sb)
                th6 = math.atan2(m[2, 1] / sb, -m[2, 0] / sb)
                out.append(wrap([th1, th2, th3, th4, -b, th6]))
    return out


def watt(theta2=0.7):
    """Assembly modes of models/linkages/watt-six-bar.toml: ``(A, B, O4, C, D, O6)``.

    Loop 1: circles ``|B - A| = 3.5``, ``|B - O4| = 3`` (O4 = (4, 0)); the rocker's
    frame sits at O4 with its x axis toward B, its point C at (1.5, 1.5).
    Loop 2: circles ``|D - C| = 4``, ``|D - O6| = 3`` (O6 = (7, 3)).
    """
    pa = 1.5 * np.array([math.cos(theta2), math.sin(theta2)])
    o4, o6 = np.array([4.0, 0.0]), np.array([7.0, 3.0])
    out = []
    for pb in circles(pa, 3.5, o4, 3.0):
        phc, phr = ang(pb - pa), ang(pb - o4)
        rr = np.array([[math.cos(phr), -math.sin(phr)], [math.sin(phr), math.cos(phr)]])
        pc = o4 + rr @ np.array([1.5, 1.5])
        for pd in circles(pc, 4.0, o6, 3.0):
            ph5, ph6 = ang(pd - pc), ang(o6 - pd)
            out.append(wrap([phc - theta2, phr - phc, phr, ph5 - phr, ph6 - ph5, -ph6]))
    return out


def planar_3r_ik(x, y, phi, l1=1.0, l2=0.8, l3=0.5):
    """Both inverse-kinematics solutions of the planar 3R arm ``(q1, q2, q3)``."""
    wx, wy = x - l3 * math.cos(phi), y - l3 * math.sin(phi)
    c2 = (wx * wx + wy * wy - l1 * l1 - l2 * l2) / (2 * l1 * l2)
    out = []
    for s in (1, -1):
        q2 = s * math.acos(c2)
        q1 = math.atan2(wy, wx) - math.atan2(l2 * math.sin(q2), l1 + l2 * math.cos(q2))
        out.append(wrap([q1, q2, phi - q1 - q2]))
    return out


def rpr3_joint_angles(t, psi, base, platform, rho):
    """The joint form ``(A1, B1, A2, B2, A3, B3)`` of a 3-RPR pose ``(t, ψ)``.

    ``A_i`` is the absolute angle of leg i, ``B_i = ψ - A_i`` (relative angles).
    """
    A = np.asarray(base, float)
    P = np.asarray(platform, float)
    b1 = A[0] + rho[0] * np.array([math.cos(t), math.sin(t)])
    rot2 = np.array([[math.cos(psi), -math.sin(psi)], [math.sin(psi), math.cos(psi)]])
    out = []
    for i in range(3):
        bi = b1 + rot2 @ P[i]
        leg = ang(bi - A[i])
        out += [leg, psi - leg]
    return wrap(out)


def rpy_matrix(xyz, rpy) -> np.ndarray:
    """The 4×4 pose ``Trans(xyz) · Rz(y) Ry(p) Rx(r)``."""
    return trans(*xyz) @ rot("z", rpy[2]) @ rot("y", rpy[1]) @ rot("x", rpy[0])


def matrix_to_rpy(m) -> tuple[list[float], list[float]]:
    """``xyz, rpy`` of a 4×4 pose ``Trans(xyz) · Rz(y) Ry(p) Rx(r)`` (away from pitch ±π/2)."""
    r = np.asarray(m, float)[:3, :3]
    pitch = math.asin(max(-1.0, min(1.0, -r[2, 0])))
    return ([float(v) for v in np.asarray(m, float)[:3, 3]],
            [math.atan2(r[2, 1], r[2, 2]), pitch, math.atan2(r[1, 0], r[0, 0])])
