"""The readable numpy reference of a path's product of SE(2) links, for the tests.

The package computes the pose box of a path in one place: the compiled kernel
:func:`cuik.kinematics.se2_kernel.chain_boxes` (``src/engine/se2.hpp``), which
:mod:`slam.enclosure` calls for every path. This module writes the same formula
in numpy, one array operation per row of elements, so that a reader can follow
it and the tests can hold the kernel to it.

The chain ``E_0 ⋯ E_{n-1}`` (kind codes :data:`~cuik.kinematics.se2.KIND_CODE`,
parameters ``[vlo, vhi]``, one chain per column) has two enclosures of its
translation, and the box is their intersection:

* the pose form (:func:`prefixes_batched`): ``θ_k = Σ_{j<k} φ_j`` and
  ``t_n = Σ_j R(θ_j) v_j``, each term rotated by its own angle interval;
* the mean value form (:func:`mean_value_translation`):
  ``t(v) ∈ t(c) + Σ_j g_j([v]) · ([v_j] - c_j)`` with ``c`` the midpoints and
  ``g_j = ∂t/∂v_j``: ``R(θ_j) e_x`` for ``Tx(v_j)``, ``R(θ_j) e_y`` for
  ``Ty(v_j)``, and ``J R(θ_{j+1}) s_{j+1}`` for ``Rz(v_j)``, where
  ``J = [[0, -1], [1, 0]]`` turns by 90° and ``s_{j+1}`` is the translation of
  the suffix ``E_{j+1} ⋯ E_{n-1}`` (:func:`suffix_translations_batched`).

The interval product counts every angle error once per later term; the mean
value form counts it once in all, which is much tighter on a long chain of small
errors. Every bound is rounded outward by the numpy interval arithmetic of
:mod:`tests.helpers.reference_interval`.

:func:`pose_suffixes` is the reference of the compiled suffix scan of the planar loop
contractor (:func:`cuik.kinematics.se2.pose_suffixes`, ``src/engine/se2.hpp``), whose
enclosures must contain it.

The kernel keeps these margins exactly, so its boxes are bit-identical to
:func:`path_boxes_batched` wherever the C library's ``cos``, ``sin`` and
``hypot`` give numpy's values (``tests/slam/test_slam_path_kernel.py``).
"""

from __future__ import annotations

import numpy as np

from cuik.kinematics.se2 import RZ, TX, TY, prefix_sums, rotate
from tests.helpers import reference_interval as iv


def prefixes_batched(kind, vlo, vhi):
    """The prefix products ``E_0 ⋯ E_{k-1}`` (rows k = 0..n) in the pose form, for
    chains whose kinds differ per column.

    Parameters
    ----------
    kind : ndarray of int, shape ``(n, B)``
        The kind code of every element of every chain.
    vlo, vhi : ndarray, shape ``(n, B)``
        Their parameter ranges.

    Returns
    -------
    tlo, thi, xlo, xhi, ylo, yhi : ndarray, shape ``(n + 1, B)``

    Examples
    --------
    >>> kind = np.array([[TX], [RZ], [TX]])               # Tx(1) Rz(π/2) Tx(1)
    >>> v = np.array([[1.0], [np.pi / 2], [1.0]])
    >>> [round(float(b[-1, 0]), 9) for b in prefixes_batched(kind, v, v)[2:]]
    [1.0, 1.0, 1.0, 1.0]
    """
    is_r, is_x, is_y = kind == RZ, kind == TX, kind == TY
    z = np.zeros_like(vlo)
    tlo, thi = prefix_sums(np.where(is_r, vlo, z), np.where(is_r, vhi, z))
    clo, chi = iv.cos(tlo[:-1], thi[:-1])
    slo, shi = iv.sin(tlo[:-1], thi[:-1])
    # Tx(v) adds (v cos θ, v sin θ), Ty(v) adds (-v sin θ, v cos θ)
    vc = iv.mul(vlo, vhi, clo, chi)
    vs = iv.mul(vlo, vhi, slo, shi)
    nvs = iv.neg(*vs)
    xlo, xhi = prefix_sums(np.where(is_x, vc[0], np.where(is_y, nvs[0], z)),
                           np.where(is_x, vc[1], np.where(is_y, nvs[1], z)))
    ylo, yhi = prefix_sums(np.where(is_x, vs[0], np.where(is_y, vc[0], z)),
                           np.where(is_x, vs[1], np.where(is_y, vc[1], z)))
    return tlo, thi, xlo, xhi, ylo, yhi


def suffix_translations_batched(kind, vlo, vhi):
    """The translations ``s_k`` of the suffix products ``E_k ⋯ E_{n-1}`` (rows k = 0..n).

    The sequential scan ``s_n = 0``, ``s_k = E_k · s_{k+1}``: ``Tx(v)`` and ``Ty(v)``
    add ``v`` to a component, ``Rz(v)`` rotates by ``v`` alone
    (:func:`~cuik.kinematics.se2.rotate`, the tight range of ``m cos θ + n sin θ``).

    Returns
    -------
    xlo, xhi, ylo, yhi : ndarray, shape ``(n + 1, B)``
    """
    n, B = vlo.shape
    xlo, xhi = np.zeros((n + 1, B)), np.zeros((n + 1, B))
    ylo, yhi = np.zeros((n + 1, B)), np.zeros((n + 1, B))
    for k in range(n - 1, -1, -1):
        a, b = vlo[k], vhi[k]
        r, x, y = kind[k] == RZ, kind[k] == TX, kind[k] == TY
        nx = (xlo[k + 1], xhi[k + 1])
        ny = (ylo[k + 1], yhi[k + 1])
        if x.any():
            ax = iv.add(a, b, *nx)
            nx = (np.where(x, ax[0], nx[0]), np.where(x, ax[1], nx[1]))
        if y.any():
            ay = iv.add(a, b, *ny)
            ny = (np.where(y, ay[0], ny[0]), np.where(y, ay[1], ny[1]))
        if r.any():
            rxl, rxh, ryl, ryh = rotate(a, b, xlo[k + 1], xhi[k + 1], ylo[k + 1], yhi[k + 1])
            nx = (np.where(r, rxl, nx[0]), np.where(r, rxh, nx[1]))
            ny = (np.where(r, ryl, ny[0]), np.where(r, ryh, ny[1]))
        xlo[k], xhi[k] = nx
        ylo[k], yhi[k] = ny
    return xlo, xhi, ylo, yhi


def mean_value_translation(kind, vlo, vhi):
    """The mean value form of the translation of each column's chain.

    ``t(v) ∈ t(c) + Σ_j g_j([v]) · ([v_j] - c_j)`` (see the module docstring).

    Parameters
    ----------
    kind, vlo, vhi : ndarray, shape ``(n, B)``
        As :func:`prefixes_batched`.

    Returns
    -------
    (xlo, xhi), (ylo, yhi) : pairs of ndarray, shape ``(B,)``

    Examples
    --------
    >>> v = np.array([[1.0], [0.5], [2.0]])
    >>> kind = np.array([[TX], [RZ], [TX]])
    >>> (xl, xh), (yl, yh) = mean_value_translation(kind, v - 0.01, v + 0.01)
    >>> bool(xl[0] < 1 + 2 * np.cos(0.5) < xh[0] and yl[0] < 2 * np.sin(0.5) < yh[0] and xh[0] - xl[0] < 0.1)
    True
    """
    tl, th, *_ = prefixes_batched(kind, vlo, vhi)
    c = 0.5 * (vlo + vhi)
    dlo, dhi = iv.sub(vlo, vhi, c, c)
    P = prefixes_batched(kind, c, c)            # t(c): the product at the midpoints
    sxl, sxh, syl, syh = suffix_translations_batched(kind, vlo, vhi)
    is_x, is_y = kind == TX, kind == TY
    cl, ch = iv.cos(tl[:-1], th[:-1])
    sl, sh = iv.sin(tl[:-1], th[:-1])
    # R(θ_{j+1}) s_{j+1}, turned by 90°: (-y, x)
    rxl, rxh, ryl, ryh = rotate(tl[1:], th[1:], sxl[1:], sxh[1:], syl[1:], syh[1:])
    nsl, nsh = iv.neg(sl, sh)
    nryl, nryh = iv.neg(ryl, ryh)
    gxl = np.where(is_x, cl, np.where(is_y, nsl, nryl))
    gxh = np.where(is_x, ch, np.where(is_y, nsh, nryh))
    gyl = np.where(is_x, sl, np.where(is_y, cl, rxl))
    gyh = np.where(is_x, sh, np.where(is_y, ch, rxh))
    out = []
    for gl, gh, f in ((gxl, gxh, (P[2][-1], P[3][-1])), (gyl, gyh, (P[4][-1], P[5][-1]))):
        tlo, thi = iv.mul(gl, gh, dlo, dhi)
        slo, shi = prefix_sums(tlo, thi)
        out.append(iv.add(f[0], f[1], slo[-1], shi[-1]))
    return out[0], out[1]


def path_boxes_batched(kind, vlo, vhi):
    """The ``(x, y, θ)`` box of each column's chain: the pose form's translation
    intersected with the mean value form's (what the kernel computes per path).

    Returns
    -------
    lo, hi : ndarray, shape ``(B, 3)``

    Examples
    --------
    >>> kind = np.array([[TX], [RZ], [TX]])               # Tx(1) Rz(π/2) Tx(1)
    >>> v = np.array([[1.0], [np.pi / 2], [1.0]])
    >>> lo, hi = path_boxes_batched(kind, v, v)
    >>> [round(float(b), 9) for b in lo[0]]
    [1.0, 1.0, 1.570796327]
    """
    tl, th, xl, xh, yl, yh = prefixes_batched(kind, vlo, vhi)
    mx, my = mean_value_translation(kind, vlo, vhi)
    lo = np.stack([np.maximum(xl[-1], mx[0]), np.maximum(yl[-1], my[0]), tl[-1]], axis=1)
    hi = np.stack([np.minimum(xh[-1], mx[1]), np.minimum(yh[-1], my[1]), th[-1]], axis=1)
    return lo, hi


def chain_columns(chains, pad: int | None = None):
    """Chains of ``(kind, lo, hi)`` rows as the arrays of :func:`path_boxes_batched`,
    each padded in front with ``Tx(0)`` to ``pad`` rows (default: the longest), as the
    package's batches are (the identity changes no product, only its rounding)."""
    n = max([len(ch) for ch in chains] + [pad or 0])
    kind = np.full((n, len(chains)), TX)
    vlo, vhi = np.zeros((n, len(chains))), np.zeros((n, len(chains)))
    for j, ch in enumerate(chains):
        r0 = n - len(ch)
        for r, (k, a, b) in enumerate(ch):
            kind[r0 + r, j], vlo[r0 + r, j], vhi[r0 + r, j] = k, a, b
    return kind, vlo, vhi


def pose_suffixes(kind, vlo, vhi):
    """The suffix products ``S_k = E_k ⋯ E_{n-1}``, k = 0..n, in the pose form ``(θ, x, y)``,
    in numpy: the reference of :func:`cuik.kinematics.se2.pose_suffixes`.

    The sequential scan ``S_n = I``, ``S_k = E_k · S_{k+1}``: ``Tx(v)·S`` and ``Ty(v)·S``
    add ``v`` to a translation component of ``S``; ``Rz(v)·S = (v + θ_S, R(v) t_S)``
    (one tight :func:`~cuik.kinematics.se2.rotate` per rotation).

    Returns
    -------
    tlo, thi, xlo, xhi, ylo, yhi : ndarray, shape ``(n + 1, B)``
        Row k is ``S_k``; row 0 is the whole product, row n the identity.
    """
    n, B = vlo.shape
    tlo, thi = np.zeros((n + 1, B)), np.zeros((n + 1, B))
    xlo, xhi = np.zeros((n + 1, B)), np.zeros((n + 1, B))
    ylo, yhi = np.zeros((n + 1, B)), np.zeros((n + 1, B))
    for k in range(n - 1, -1, -1):
        a, b = vlo[k], vhi[k]
        if kind[k] == RZ:
            tlo[k], thi[k] = iv.add(a, b, tlo[k + 1], thi[k + 1])
            xlo[k], xhi[k], ylo[k], yhi[k] = rotate(a, b, xlo[k + 1], xhi[k + 1], ylo[k + 1], yhi[k + 1])
        else:
            tlo[k], thi[k] = tlo[k + 1], thi[k + 1]
            if kind[k] == TX:
                xlo[k], xhi[k] = iv.add(a, b, xlo[k + 1], xhi[k + 1])
                ylo[k], yhi[k] = ylo[k + 1], yhi[k + 1]
            else:
                xlo[k], xhi[k] = xlo[k + 1], xhi[k + 1]
                ylo[k], yhi[k] = iv.add(a, b, ylo[k + 1], yhi[k + 1])
    return tlo, thi, xlo, xhi, ylo, yhi
