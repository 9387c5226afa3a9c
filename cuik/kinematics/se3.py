"""SE(3) interval operations: spatial rigid transforms whose rotation is a ball.

An *interval pose* is a set of rigid transforms ``(R, t)`` enclosed as

* a **rotation ball** ``{R : d(R, C) ≤ r}``: a centre ``C`` (a unit quaternion
  ``q = (w, x, y, z)``, Hamilton's convention, stored as floats) and a radius
  ``r`` in the bi-invariant (geodesic) metric ``d(R, C) = |Log(Cᵀ R)|``, the
  angle of the rotation that takes ``C`` to ``R``;
* a **translation box** ``[t] = [lo, hi]`` (three intervals).

Arrays have a leading batch axis: ``q (N, 4)``, ``r (N,)``, ``lo, hi (N, 3)``.

Why a ball (and not interval rotation matrices, or Euler angles per axis):

* the metric is bi-invariant, so ``d(R₁R₂, C₁C₂) ≤ d(R₁, C₁) + d(R₂, C₂)``:
  the product of two balls is a ball whose radius is the *sum* of the radii
  (:func:`compose`). An interval rotation matrix instead grows by the wrapping
  effect — up to a factor √3 per product, geometric along a chain — and three
  per-axis angle intervals do not compose at all (the angles of a product are
  not sums of angles in 3-D);
* a ball is rigorous with one float margin per operation: the centre is any
  float quaternion (whatever rotation it defines exactly), and the rounding of
  a product moves it by at most :data:`ROT_EPS` rad, which is added to ``r``;
* what it loses is anisotropy: a box of rotation-vector errors ``±h`` per axis
  becomes the ball of radius ``|h|₂`` (√3·h for equal axes), once per link,
  never compounded.

Where a rotation meets a vector, ``{R v : d(R, C) ≤ r, v ∈ [v]}`` is enclosed in
``C·[v] ± 2 sin(r/2)·|v|max`` (:func:`rotate_box`): for ``|ω| = d(R, C)``,
``|R v - C v| = |Exp(ω) v - v| ≤ 2 sin(|ω|/2)·|v|`` (a chord of the circle the
vector turns on). Every float evaluation is widened outward (relative margins
:data:`REL` and :data:`MAT_EPS` far above the rounding of 3-term dot products).

Links are parametrised as ``L = (R_m Exp(ω), t_m + R_m δt)`` about a measurement
``(R_m, t_m)`` with a box of ``δt`` (translation error in the measurement's
frame) and of ``ω`` (the rotation vector of the error ``R_mᵀ R``):
:func:`link_poses` encloses the link, :func:`project_links` narrows the box of
its six parameters from an enclosure of ``L`` (the spatial loop contractor's
rule), and :func:`cycle_targets` computes, for every link of a cycle
``L₀ ⋯ L_{m-1} = I``, the enclosure of ``L_k = (L_{k+1} ⋯ L_{k-1})⁻¹``, the
product of the others starting right after it.

References
----------
J. M. Porta, J. Andrade-Cetto, F. Thomas, "CuikSLAM: A Kinematics-based Approach
to SLAM", sections II and III (the loop equation ``L₁ ⋯ L_N = I`` and the update
of a link from the product of the others).
"""

from __future__ import annotations

import math

import numpy as np

from cuik.core import interval as iv

#: one ulp of 1
EPS = 2.0 ** -52
#: relative margin of a float 3×3 matrix-vector product and of a sum (well above
#: the γ₃ = 3u/(1-3u) of a dot product of length 3)
REL = 16 * EPS
#: entrywise distance between the float matrix of a float quaternion and the exact
#: rotation that quaternion defines (normalising and squaring: a few ulps)
MAT_EPS = 1e-14
#: angle by which the rounding of one quaternion product or normalisation can move
#: the rotation it defines (a few ulps of the unit quaternion; generous)
ROT_EPS = 1e-13
#: an absolute margin far below any meaningful length
TINY = 2.0 ** -1000
PI = math.pi
#: a radius from which a rotation ball is the whole of SO(3) (every rotation is
#: within π of any other)
FULL = iv.PI[1]


# -- unit quaternions (floats) ------------------------------------------------------------

def quat_mul(p, q):
    """The Hamilton product ``p ⊗ q`` of quaternions ``(w, x, y, z)`` (arrays ``(..., 4)``).

    Examples
    --------
    >>> quat_mul(np.array([0.0, 1, 0, 0]), np.array([0.0, 0, 1, 0])).tolist()   # i·j = k
    [0.0, 0.0, 0.0, 1.0]
    """
    p, q = np.asarray(p, dtype=float), np.asarray(q, dtype=float)
    pw, px, py, pz = np.moveaxis(p, -1, 0)
    qw, qx, qy, qz = np.moveaxis(q, -1, 0)
    return np.stack([pw * qw - px * qx - py * qy - pz * qz,
                     pw * qx + px * qw + py * qz - pz * qy,
                     pw * qy - px * qz + py * qw + pz * qx,
                     pw * qz + px * qy - py * qx + pz * qw], axis=-1)


def quat_conj(q):
    """``q* = (w, -x, -y, -z)``: the inverse rotation of a unit quaternion."""
    q = np.asarray(q, dtype=float)
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def quat_normalize(q):
    """``q / |q|`` (a zero quaternion becomes the identity)."""
    q = np.asarray(q, dtype=float)
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    ident = np.zeros_like(q)
    ident[..., 0] = 1.0
    with iv.quiet():
        return np.where(n > 0, q / np.where(n > 0, n, 1.0), ident)


def quat_to_matrix(q):
    """The rotation matrix of a quaternion (normalised first), arrays ``(..., 3, 3)``.

    ``R = (w² - |v|²) I + 2 v vᵀ + 2 w [v]×`` for ``q = (w, v)``.

    Examples
    --------
    >>> R = quat_to_matrix(np.array([math.cos(0.25 * math.pi), 0, 0, math.sin(0.25 * math.pi)]))
    >>> np.round(R @ [1.0, 0, 0], 12).tolist()                 # Rz(π/2) e_x = e_y
    [0.0, 1.0, 0.0]
    """
    w, x, y, z = np.moveaxis(quat_normalize(q), -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], axis=-1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], axis=-1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], axis=-1)], axis=-2)


def quat_exp(w):
    """The quaternion of the rotation vector ``ω`` (axis ``ω/|ω|``, angle ``|ω|``):
    ``(cos(|ω|/2), sin(|ω|/2)·ω/|ω|)``.

    Examples
    --------
    >>> np.round(quat_exp(np.array([0.0, 0.0, math.pi])), 12).tolist()
    [0.0, 0.0, 0.0, 1.0]
    """
    w = np.asarray(w, dtype=float)
    th = np.linalg.norm(w, axis=-1)
    half = 0.5 * th
    with iv.quiet():
        k = np.where(th > 1e-8, np.sin(half) / np.where(th > 0, th, 1.0), 0.5 - th * th / 48.0)
    return np.concatenate([np.cos(half)[..., None], k[..., None] * w], axis=-1)


def quat_log(q):
    """The rotation vector of a quaternion, angle in ``[0, π]``: ``2·atan2(|v|, |w|)·sign(w)·v/|v|``.

    Examples
    --------
    >>> np.round(quat_log(quat_exp(np.array([0.1, -0.2, 0.3]))), 12).tolist()
    [0.1, -0.2, 0.3]
    """
    q = quat_normalize(q)
    q = np.where(q[..., :1] < 0, -q, q)
    v = q[..., 1:]
    s = np.linalg.norm(v, axis=-1)
    th = 2.0 * np.arctan2(s, q[..., 0])
    with iv.quiet():
        k = np.where(s > 1e-12, th / np.where(s > 0, s, 1.0), 2.0)
    return k[..., None] * v


def quat_angle(p, q):
    """The angle ``d(R(p), R(q)) = 2·atan2(|p* ⊗ q|_v, |(p* ⊗ q)_w|)`` between two rotations (floats)."""
    d = quat_mul(quat_conj(p), q)
    return 2.0 * np.arctan2(np.linalg.norm(d[..., 1:], axis=-1), np.abs(d[..., 0]))


def quat_from_rpy(roll, pitch, yaw):
    """The quaternion of ``Rz(yaw)·Ry(pitch)·Rx(roll)`` (TORO's and GTSAM's
    ``Rot3::Ypr(yaw, pitch, roll)``).

    Examples
    --------
    >>> R = quat_to_matrix(quat_from_rpy(0.0, 0.0, 0.5))
    >>> round(float(R[1, 0]), 12) == round(math.sin(0.5), 12)
    True
    """
    def axis(i, a):
        a = np.asarray(a, dtype=float)
        out = np.zeros(a.shape + (4,))
        out[..., 0] = np.cos(0.5 * a)
        out[..., i] = np.sin(0.5 * a)
        return out
    return quat_mul(quat_mul(axis(3, yaw), axis(2, pitch)), axis(1, roll))


def matrix_to_quat(R):
    """A unit quaternion of a rotation matrix (Shepperd's method, ``w ≥ 0``)."""
    R = np.asarray(R, dtype=float)
    tr = R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2]
    cands = np.stack([
        np.stack([1 + tr, R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]], -1),
        np.stack([R[..., 2, 1] - R[..., 1, 2], 1 + 2 * R[..., 0, 0] - tr, R[..., 0, 1] + R[..., 1, 0],
                  R[..., 0, 2] + R[..., 2, 0]], -1),
        np.stack([R[..., 0, 2] - R[..., 2, 0], R[..., 0, 1] + R[..., 1, 0], 1 + 2 * R[..., 1, 1] - tr,
                  R[..., 1, 2] + R[..., 2, 1]], -1),
        np.stack([R[..., 1, 0] - R[..., 0, 1], R[..., 0, 2] + R[..., 2, 0], R[..., 1, 2] + R[..., 2, 1],
                  1 + 2 * R[..., 2, 2] - tr], -1)], -2)
    diag = np.stack([tr, R[..., 0, 0], R[..., 1, 1], R[..., 2, 2]], -1)
    best = np.argmax(diag, axis=-1)
    q = np.take_along_axis(cands, best[..., None, None], axis=-2)[..., 0, :]
    q = quat_normalize(q)
    return np.where(q[..., :1] < 0, -q, q)


# -- interval helpers ----------------------------------------------------------------------

def _abs_max(lo, hi):
    """``max(|lo|, |hi|)`` per component (the largest magnitude in an interval)."""
    return np.maximum(np.abs(lo), np.abs(hi))


def norm_max(lo, hi):
    """An upper bound of ``|v|₂`` over the box ``[lo, hi]`` (shape ``(..., 3)``), rounded up.

    Examples
    --------
    >>> float(norm_max(np.array([-3.0, 0, 0]), np.array([1.0, 4.0, 0])))
    5.000000000000004
    """
    a = _abs_max(lo, hi)
    with iv.quiet():
        n = np.sqrt(np.sum(a * a, axis=-1))
    return n * (1 + 4 * EPS) + TINY


def chord(r):
    """``2 sin(min(r, π)/2)`` rounded up: the largest ``|R v - C v| / |v|`` over ``d(R, C) ≤ r``.

    Examples
    --------
    >>> round(float(chord(np.array(math.pi))), 12), bool(chord(np.array(0.1)) < 0.1)
    (2.0, True)
    """
    r = np.minimum(np.asarray(r, dtype=float), PI)
    return np.minimum(2.0 * np.sin(0.5 * r) * (1 + 4 * EPS) + TINY, 2.0)


def matvec_box(M, lo, hi):
    """An enclosure of ``{M v : v ∈ [lo, hi]}`` for float matrices ``M (N, 3, 3)``.

    Centre-radius form: ``M m ± (|M| h + REL·|M|(|m| + h))`` with ``m`` the float
    centre and ``h`` a half-width rounded up so that ``[m - h, m + h] ⊇ [lo, hi]``.
    An unbounded component makes the result unbounded where ``M`` reads it.
    """
    with iv.quiet():
        m = 0.5 * (lo + hi)
        h = np.maximum(iv.up(hi - m), iv.up(m - lo))
        finite = np.isfinite(h)
        m = np.where(finite, m, 0.0)
        h = np.where(finite, h, np.inf)
        A = np.abs(M)
        c = np.einsum("nij,nj->ni", M, m)
        # 0·inf is 0 here: a zero entry of M does not read an unbounded component
        rad = np.einsum("nij,nj->ni", A, np.where(finite, h, 0.0))
        unb = np.einsum("nij,nj->ni", (A > 0).astype(float), (~finite).astype(float)) > 0
        rad = rad + REL * np.einsum("nij,nj->ni", A, np.abs(m) + np.where(finite, h, 0.0)) + TINY
        rad = np.where(unb, np.inf, rad)
        return iv.down(c - rad), iv.up(c + rad)


def rotate_box(q, r, lo, hi):
    """An enclosure of ``{R v : d(R, R(q)) ≤ r, v ∈ [lo, hi]}``, shape ``(N, 3)``.

    ``R v ∈ C·[v] + B(0, 2 sin(r/2)·|v|max + 3·MAT_EPS·|v|max)`` where ``C`` is the
    float matrix of ``q`` (:func:`matvec_box`, :func:`chord`).

    Examples
    --------
    >>> q = np.array([[1.0, 0, 0, 0]])
    >>> lo, hi = rotate_box(q, np.array([0.0]), np.array([[1.0, 0, 0]]), np.array([[1.0, 0, 0]]))
    >>> bool(lo[0, 0] <= 1.0 <= hi[0, 0] and hi[0, 0] - lo[0, 0] < 1e-12)
    True
    """
    q = np.atleast_2d(q)
    C = quat_to_matrix(q)
    blo, bhi = matvec_box(C, lo, hi)
    e = (chord(r) + 3 * MAT_EPS) * norm_max(lo, hi)
    e = e[:, None]
    # and |R v| = |v|: every component lies within |v|max of 0
    n = norm_max(lo, hi)[:, None]
    with iv.quiet():
        return np.maximum(iv.down(blo - e), -n), np.minimum(iv.up(bhi + e), n)


def _add_box(alo, ahi, blo, bhi):
    return iv.add(alo, ahi, blo, bhi)


# -- interval poses --------------------------------------------------------------------------

def compose(a, b):
    """The product of two batches of interval poses ``a · b`` (element-wise over the batch).

    ``(C₁, r₁, [t₁])·(C₂, r₂, [t₂]) ⊆ (C₁C₂, r₁ + r₂ + ROT_EPS, [t₁] + R₁[t₂])`` with
    ``R₁[t₂]`` by :func:`rotate_box`: for ``R_i ∈ B(C_i, r_i)``,
    ``d(R₁R₂, C₁C₂) ≤ d(R₁R₂, C₁R₂) + d(C₁R₂, C₁C₂) = d(R₁, C₁) + d(R₂, C₂)``.

    Parameters
    ----------
    a, b : tuple ``(q, r, lo, hi)``
        Batches of the same length (or length 1, broadcast).

    Returns
    -------
    tuple ``(q, r, lo, hi)``

    Examples
    --------
    >>> a = (quat_exp(np.array([[0.0, 0, math.pi / 2]])), np.array([0.0]), np.zeros((1, 3)), np.zeros((1, 3)))
    >>> b = (np.array([[1.0, 0, 0, 0]]), np.array([0.01]), np.array([[1.0, 0, 0]]), np.array([[1.0, 0, 0]]))
    >>> q, r, lo, hi = compose(a, b)
    >>> bool(lo[0, 1] <= 1.0 <= hi[0, 1] and abs(lo[0, 0]) < 1e-9 and r[0] > 0.01)
    True
    """
    qa, ra, la, ha = a
    qb, rb, lb, hb = b
    qa, qb = np.broadcast_arrays(np.atleast_2d(qa), np.atleast_2d(qb))
    q = quat_normalize(quat_mul(qa, qb))
    r = np.minimum(np.asarray(ra) + np.asarray(rb) + ROT_EPS, FULL)
    n = q.shape[0]
    la, ha, lb, hb = (np.broadcast_to(x, (n, 3)) for x in (la, ha, lb, hb))
    ra_b = np.broadcast_to(np.asarray(ra, dtype=float), (n,))
    rlo, rhi = rotate_box(qa, ra_b, lb, hb)
    lo, hi = _add_box(la, ha, rlo, rhi)
    return q, r, lo, hi


def inverse(a):
    """The inverse of interval poses: ``(C, r, [t])⁻¹ ⊆ (Cᵀ, r, -Rᵀ[t])``.

    Examples
    --------
    >>> a = (quat_exp(np.array([[0.0, 0, 0.3]])), np.array([0.0]), np.array([[1.0, 2, 3]]), np.array([[1.0, 2, 3]]))
    >>> q, r, lo, hi = compose(a, inverse(a))
    >>> bool(np.all(lo <= 0) and np.all(hi >= 0) and np.all(hi - lo < 1e-9))
    True
    """
    q, r, lo, hi = a
    qc = quat_conj(np.atleast_2d(q))
    rlo, rhi = rotate_box(qc, r, lo, hi)
    return qc, np.asarray(r, dtype=float), -rhi, -rlo


def identity(n: int = 1):
    """``n`` copies of the exact identity pose."""
    q = np.zeros((n, 4))
    q[:, 0] = 1.0
    return q, np.zeros(n), np.zeros((n, 3)), np.zeros((n, 3))


def take(a, idx):
    """The poses ``idx`` of a batch."""
    q, r, lo, hi = a
    return q[idx], np.asarray(r)[idx], lo[idx], hi[idx]


def contains_pose(a, q_true, t_true, tol: float = 1e-9):
    """True where the rigid transform ``(R(q_true), t_true)`` lies in the interval pose
    (``tol`` absorbs the float evaluation of the truth's own angle)."""
    q, r, lo, hi = a
    t_true = np.atleast_2d(t_true)
    inside_t = np.all((lo - tol <= t_true) & (t_true <= hi + tol), axis=-1)
    d = quat_angle(np.atleast_2d(q), np.atleast_2d(q_true))
    return inside_t & ((d <= np.asarray(r) + tol) | (np.asarray(r) >= FULL))


# -- links ------------------------------------------------------------------------------------

def omega_ball(lo, hi):
    """The ball of rotations ``{Exp(ω) : ω ∈ [lo, hi]}``: centre ``Exp(c)``, radius ``|h|₂``.

    ``c`` is the float centre of the box and ``h`` the half-width rounded up so the box
    lies in ``c ± h``; ``d(Exp(ω), Exp(c)) ≤ |ω - c|`` because the curve
    ``s ↦ Exp(c + s(ω - c))`` has speed ``|J_r(·)(ω - c)| ≤ |ω - c|`` (the right
    Jacobian's singular values are 1 and ``sin(θ/2)/(θ/2) ≤ 1``). ROT_EPS covers the
    float evaluation of ``Exp(c)``.
    """
    with iv.quiet():
        c = 0.5 * (lo + hi)
        h = np.maximum(iv.up(hi - c), iv.up(c - lo))
        r = np.sqrt(np.sum(h * h, axis=-1)) * (1 + 4 * EPS) + ROT_EPS
    r = np.where(np.isfinite(r), r, FULL)
    return quat_exp(np.where(np.isfinite(c), c, 0.0)), np.minimum(r, FULL)


def link_poses(qm, tm, lo, hi, cap=None):
    """Enclosures of links ``L = (R_m Exp(ω), t_m + R_m δt)`` over their parameter boxes.

    The rotation is the smaller of two balls that both hold it: ``(R_m Exp(c_ω), |h_ω|)``
    from the box of ω, and ``(R_m, cap)`` when a radius ``cap`` about the measurement
    is known (:func:`slam.datasets3d.rotation_cap`: the largest angle of the
    format's own rotation bounds, tighter than the box of ω for TORO's Euler
    angles, 0.767 against 0.86 rad on sphere2500; :func:`target_cap`: narrowed by a
    cycle).

    Parameters
    ----------
    qm : ndarray ``(N, 4)``
        The measured rotations (unit quaternions).
    tm : ndarray ``(N, 3)``
        The measured translations (floats; a file's decimal rounding is in the box).
    lo, hi : ndarray ``(N, 6)``
        The boxes of ``(δt_x, δt_y, δt_z, ω_x, ω_y, ω_z)``.
    cap : ndarray ``(N,)``, optional
        Radii of balls about ``R_m`` that hold the links' rotations (``inf``: none).

    Returns
    -------
    tuple ``(q, r, lo, hi)``
        ``q = q_m ⊗ Exp(c_ω)``, ``r = |h_ω| + 2·ROT_EPS``, ``[t] = t_m + R_m[δt]``
        (or ``q = q_m``, ``r = cap`` where that is smaller).

    Examples
    --------
    >>> qm, tm = np.array([[1.0, 0, 0, 0]]), np.array([[1.0, 0, 0]])
    >>> q, r, tlo, thi = link_poses(qm, tm, np.array([[-0.1, -0.1, -0.1, -0.01, -0.01, -0.01]]),
    ...                             np.array([[0.1, 0.1, 0.1, 0.01, 0.01, 0.01]]))
    >>> bool(tlo[0, 0] < 0.9 < 1.1 < thi[0, 0] and 0.0173 < r[0] < 0.0174)
    True
    """
    cq, r = omega_ball(lo[:, 3:], hi[:, 3:])
    q = quat_normalize(quat_mul(qm, cq))
    r = r + ROT_EPS
    if cap is not None:
        # the ball about R_m itself (its float quaternion, so no product to round)
        use = np.asarray(cap, dtype=float) < r
        q = np.where(use[:, None], quat_normalize(qm), q)
        r = np.where(use, cap, r)
    dlo, dhi = rotate_box(qm, np.zeros(len(qm)), lo[:, :3], hi[:, :3])
    tlo, thi = _add_box(tm, tm, dlo, dhi)
    return q, np.minimum(r, FULL), tlo, thi


def target_cap(qm, E):
    """Radii of balls about the measurements ``R_m`` that hold the rotations of links
    enclosed in ``E = (C, r, [t])``: ``d(R, R_m) ≤ d(R, C) + d(C, R_m) ≤ r + d(R_mᵀC, I)``
    (the triangle inequality), rounded up (``inf`` where ``r`` is the whole group).

    Examples
    --------
    >>> qm = np.array([[1.0, 0, 0, 0]])
    >>> E = (quat_exp(np.array([[0.0, 0, 0.1]])), np.array([0.05]), np.zeros((1, 3)), np.zeros((1, 3)))
    >>> bool(0.15 < float(target_cap(qm, E)[0]) < 0.1500001)
    True
    """
    q, r = np.atleast_2d(E[0]), np.asarray(E[1], dtype=float)
    ang = quat_angle(np.atleast_2d(qm), q)
    cap = (ang + r) * (1 + 16 * EPS) + 2 * ROT_EPS
    return np.where(r >= FULL, np.inf, cap)


def _sinc_down(theta):
    """A lower bound of ``sin θ / θ`` over ``[0, θ]`` (decreasing on ``[0, π]``): the
    value at θ, lowered; 0 where θ ≥ π (no information)."""
    with iv.quiet():
        s = np.where(theta > 1e-8, np.sin(theta) / np.where(theta > 0, theta, 1.0), 1.0 - theta * theta / 6.0)
    s = s * (1 - 16 * EPS) - 1e-15
    return np.where(theta < 3.0, np.maximum(s, 0.0), 0.0)


def omega_from_skew(slo, shi, theta_max):
    """Enclosures of the rotation vector ``ω`` from its skew part ``sin θ/θ · ω ∈ [s]``
    and ``|ω| ≤ θmax`` (< 3 rad): ``ω_i ∈ [s_i] / [sinc(θmax), 1]`` (division by a positive
    interval); the whole line where θmax ≥ 3.

    For ``R = Exp(ω)``, ``θ = |ω|``: ``R = I + (sin θ/θ)[ω]× + ((1 - cos θ)/θ²)[ω]×²``; the
    last term is symmetric, so ``(R - Rᵀ)/2 = (sin θ/θ)[ω]×``.

    Examples
    --------
    >>> lo, hi = omega_from_skew(np.array([0.099]), np.array([0.1]), np.array([0.2]))
    >>> bool(lo[0] <= 0.099 and 0.1 <= hi[0] < 0.1007)
    True
    """
    d = _sinc_down(np.asarray(theta_max, dtype=float))
    known = d > 0
    dd = np.where(known, d, 1.0)
    with iv.quiet():
        lo = np.where(slo < 0, iv.down(slo / dd), slo)
        hi = np.where(shi > 0, iv.up(shi / dd), shi)
    return np.where(known, lo, -np.inf), np.where(known, hi, np.inf)


def project_links(qm, tm, lo, hi, E):
    """Narrow the parameter boxes of links from enclosures ``E`` of the links themselves.

    For ``L = (R_m Exp(ω), t_m + R_m δt) ∈ E = (C, r, [t])``:

    * ``δt = R_mᵀ (t - t_m) ∈ R_mᵀ([t] - t_m)`` (:func:`rotate_box` with radius 0);
    * ``Exp(ω) = R_mᵀ R`` lies in the ball ``(R_mᵀ C, r)``, so every entry of it is
      within ``ρ = 2 sin(r/2) + MAT_EPS`` of the float matrix ``D`` of ``R_mᵀ C``, its
      skew part ``(sin θ/θ)·ω`` within ``ρ`` of ``(D - Dᵀ)/2``, and
      :func:`omega_from_skew` gives ``ω`` (``θmax`` the smaller of the current box's
      largest ``|ω|`` and the angle of ``D`` plus ``r``).

    Returns
    -------
    lo, hi : ndarray ``(N, 6)``
        The boxes intersected with these enclosures (``lo > hi`` where empty).

    Examples
    --------
    >>> qm, tm = np.array([[1.0, 0, 0, 0]]), np.array([[1.0, 0, 0]])
    >>> lo, hi = np.full((1, 6), -0.5), np.full((1, 6), 0.5)
    >>> E = (np.array([[1.0, 0, 0, 0]]), np.array([0.01]), np.array([[1.0, -0.1, 0]]), np.array([[1.2, 0.1, 0]]))
    >>> nlo, nhi = project_links(qm, tm, lo, hi, E)
    >>> bool(nlo[0, 0] <= 0 and 0.2 <= nhi[0, 0] < 0.21 and nhi[0, 3] < 0.0101)
    True
    """
    q, r, elo, ehi = E
    n = len(qm)
    dlo, dhi = iv.sub(elo, ehi, tm, tm)
    qc = quat_conj(qm)
    tlo, thi = rotate_box(qc, np.zeros(n), dlo, dhi)
    Dq = quat_normalize(quat_mul(qc, q))
    rr = np.minimum(np.asarray(r, dtype=float) + 2 * ROT_EPS, FULL)
    D = quat_to_matrix(Dq)
    rho = chord(rr) + MAT_EPS
    s = 0.5 * np.stack([D[:, 2, 1] - D[:, 1, 2], D[:, 0, 2] - D[:, 2, 0], D[:, 1, 0] - D[:, 0, 1]], axis=-1)
    with iv.quiet():
        slo = iv.down(s - rho[:, None] - REL)
        shi = iv.up(s + rho[:, None] + REL)
        box_theta = norm_max(lo[:, 3:], hi[:, 3:])
        ang = quat_angle(np.broadcast_to(np.array([1.0, 0, 0, 0]), Dq.shape), Dq)
        theta = np.minimum(box_theta, ang + rr + 1e-12)
    wlo, whi = omega_from_skew(slo, shi, theta[:, None])
    full = (rr >= FULL)[:, None]
    wlo = np.where(full, -np.inf, wlo)
    whi = np.where(full, np.inf, whi)
    nlo = np.maximum(lo, np.concatenate([tlo, wlo], axis=1))
    nhi = np.minimum(hi, np.concatenate([thi, whi], axis=1))
    return nlo, nhi


def cycle_targets(poses, forward):
    """For every link of a cycle ``L₀^{±1} ⋯ L_{m-1}^{±1} = I``, an enclosure of the link.

    The element ``k`` (the link, or its inverse when the cycle runs against it) is
    ``E_k = (E_{k+1} ⋯ E_{m-1} E_0 ⋯ E_{k-1})⁻¹``: the product of the others, started
    right after it (the paper's N equations of a cycle of N links: each element
    gets the start that groups the others in order). All ``m`` products are made at
    once, ``m - 2`` batched :func:`compose` calls on arrays of ``m``.

    Parameters
    ----------
    poses : tuple ``(q, r, lo, hi)``
        The enclosures of the ``m`` links (:func:`link_poses`), in cycle order.
    forward : ndarray of bool ``(m,)``
        True where the cycle runs along the link.

    Returns
    -------
    tuple ``(q, r, lo, hi)``
        An enclosure of every link (not its element: the inverse is undone).

    Examples
    --------
    >>> L = (np.array([[1.0, 0, 0, 0]] * 2), np.array([0.0, 0.0]), np.array([[0.9, 0, 0], [0.95, 0, 0]]),
    ...      np.array([[1.1, 0, 0], [1.05, 0, 0]]))
    >>> q, r, lo, hi = cycle_targets(L, np.array([True, False]))      # L0 · L1⁻¹ = I: L0 = L1
    >>> bool(lo[0, 0] <= 0.95 and hi[0, 0] >= 1.05 and hi[0, 0] < 1.0500001)
    True
    """
    forward = np.asarray(forward, dtype=bool)
    inv = inverse(poses)
    el = tuple(np.where(forward[:, None] if np.ndim(a) == 2 else forward, a, b) for a, b in zip(poses, inv))
    m = len(forward)
    if m == 1:
        return identity(1)
    idx = np.arange(m)
    Q = take(el, (idx + 1) % m)
    for j in range(2, m):
        Q = compose(Q, take(el, (idx + j) % m))
    Qi = inverse(Q)
    # E_k = Q⁻¹; the link is E_k (forward) or E_k⁻¹ = Q (backward)
    return tuple(np.where(forward[:, None] if np.ndim(a) == 2 else forward, a, b) for a, b in zip(Qi, Q))
