"""The SE(2) kernels of the compiled engine: :func:`cuik.kinematics.se2.pose_suffixes` in
one call, and the pose enclosures of :mod:`slam.enclosure`.

The sequential scan ``S_k = E_k · S_{k+1}`` of :func:`~cuik.kinematics.se2.pose_suffixes`
costs about twenty numpy calls per element (a tight rotation, :func:`~cuik.kinematics.se2.mcos_nsin`,
on arrays of a few columns), so the planar loop contractor spends most of its time in
numpy's dispatch. Here the same scan is a scalar port in the C++ engine
(``src/engine/se2.hpp``, compiled by ``pip install .``, :mod:`cuik.core._engine`), the
same formulas in the same order: sums rounded outward by ``nextafter`` (a NaN bound
becomes ``±∞``), the extremes of ``m cos θ + n sin θ`` at the corners of ``[m] × [n]``
with ``±hypot`` where ``[θ]`` may hold the angle of the maximum or minimum (the test of
:func:`cuik.core.interval.may_hold_angle`, same margins), ``np.minimum``'s NaN
propagation kept.

Rigor. ``+``, ``·``, ``nextafter``, ``hypot`` and ``atan2`` round as numpy's do (the
first three are IEEE operations; ``hypot`` and ``atan2`` feed only margins and the
tests of :func:`~cuik.core.interval.may_hold_angle`, whose margins are 2^-44 relative).
``cos`` and ``sin`` come from the C library there and from numpy's own
implementations here, an ulp or two apart: the relative margin of the end values of
the suffix scan is :data:`TRIG_REL` ``= 16·2^-52``, twice the numpy reference's, which
covers that difference with room to spare, so a compiled suffix contains numpy's (the
numpy scan is the tests' reference, ``tests/helpers/se2_reference.py``; tested in
``tests/core/test_engine.py`` and ``tests/kinematics/test_se2_kernel.py``, with the exact
products of random points).

The second half compiles the pose enclosures of :mod:`slam.enclosure`:
:func:`chain_boxes` (the products of many paths through a map of links, with their
mean value forms, one scalar loop per path; :func:`chain_box` for one chain) and
:func:`sweep_links` (the sweeps that narrow every frame by its neighbours').

:func:`chain_boxes` is the package's one implementation of a path's product: the
final enclosures and :func:`slam.enclosure.path_product` both call it. Its readable
numpy version is the tests' reference (``tests/helpers/se2_reference.py``); the kernel
keeps its margins exactly, not wider ones, so the boxes are bit-identical to it where the C library's cos, sin and hypot
are numpy's (``tests/slam/test_slam_path_kernel.py``, with the exact products of the
box's points inside).

The engine is required (:func:`cuik.core.kernel.require`): :func:`pose_suffixes` has no
other implementation in the package. The path products and the sweeps run compiled
where their constants agree with :mod:`cuik.kinematics.se2` and :mod:`cuik.core.interval`
(:func:`paths_available`, :func:`check_path_constants`; :mod:`slam.enclosure` keeps its
own sweeps and the pose forms for the rest); :func:`check_constants` is held by the tests.
"""

from __future__ import annotations

import numpy as np

from cuik.core import kernel_ops as _ko

_engine = _ko._engine

#: codes of :data:`cuik.kinematics.se2.KIND_CODE`
TX, TY, RZ = 0, 1, 2
EPS = 2.0 ** -52
_C = _ko.CONSTANTS
#: twice :data:`cuik.kinematics.se2.TRIG_REL` (the C library's cos and sin against numpy's)
TRIG_REL = _C.get("SE2_SUFFIX_TRIG_REL")
#: :data:`cuik.kinematics.se2.TRIG_REL` itself (the path products keep numpy's margins)
SE2_TRIG_REL = _C.get("SE2_TRIG_REL")


def check_constants(se2) -> list[str]:
    """The names of the engine's SE(2) constants that disagree with
    :mod:`cuik.kinematics.se2`'s (empty: all agree; the tests check it).

    ``se2`` is :mod:`cuik.kinematics.se2`, passed in by its caller (so that this module,
    which it imports, does not import it back).
    """
    from cuik.core import interval as iv

    c = _C
    pairs = {"TX": (TX, se2.TX), "TY": (TY, se2.TY), "RZ": (RZ, se2.RZ), "EPS": (EPS, se2.EPS),
             "TINY": (c.get("SE2_TINY"), se2.TINY), "TRIG_REL": (TRIG_REL, 2 * se2.TRIG_REL),
             "REL_PERIOD": (c.get("REL_PERIOD"), iv._REL_PERIOD), "ABS_PERIOD": (c.get("ABS_PERIOD"), iv._ABS_PERIOD),
             "INV_TWO_PI": (c.get("INV_TWO_PI"), iv._INV_TWO_PI), "PI": (c.get("SE2_PI"), np.pi)}
    return [name for name, (a, b) in pairs.items() if a != b]


def check_path_constants(se2) -> list[str]:
    """As :func:`check_constants`, for the constants of the path products and sweeps."""
    from cuik.core import interval as iv

    c = _C
    pairs = {"SE2_TRIG_REL": (SE2_TRIG_REL, se2.TRIG_REL), "REL_K": (c.get("SE2_REL_K"), iv._REL_K),
             "TRIG_ABS": (c.get("TRIG_ABS"), iv.TRIG_ABS),
             "TWO_PI_LO_HI": (c.get("TWO_PI"), (se2.TWO_PI_LO, se2.TWO_PI_HI)),
             # the floats 2*np.pi and 4*np.pi of cuik.kinematics.se2.intersect_mod_2pi
             "TWO_PI": (c.get("SE2_TWO_PI"), 2 * np.pi), "FOUR_PI": (c.get("SE2_FOUR_PI"), 4 * np.pi)}
    return check_constants(se2) + [name for name, (a, b) in pairs.items() if a != b]


def _i64(a):
    return np.ascontiguousarray(a, dtype=np.int64)


def _f64(a):
    return np.ascontiguousarray(a, dtype=np.float64)


def pose_suffixes(kind, vlo, vhi):
    """:func:`cuik.kinematics.se2.pose_suffixes`, compiled (same arguments and results).

    Examples
    --------
    >>> kind = np.array([TX, RZ, TX])                     # Tx(1) Rz(π/2) Tx(1)
    >>> v = np.array([[1.0], [np.pi / 2], [1.0]])
    >>> S = pose_suffixes(kind, v, v)
    >>> [round(float(b[0, 0]), 9) for b in S[2:]]
    [1.0, 1.0, 1.0, 1.0]
    """
    from cuik.core.kernel import require

    vlo, vhi = _f64(vlo), _f64(vhi)
    n, B = vlo.shape
    out = [np.zeros((n + 1, B)) for _ in range(6)]
    require().pose_suffixes(_i64(kind), vlo, vhi, *out)
    return tuple(out)


_state: dict = {}


def chain_boxes(el_off, el_kind, el_col, box_lo, box_hi, node_up, node_link, node_fwd, ends, npad):
    """The pose boxes of paths through a map of links, compiled.

    A link ``l`` is the chain of elements ``el_off[l] <= q < el_off[l + 1]``, of kinds
    ``el_kind[q]`` (:data:`TX`, :data:`TY`, :data:`RZ`) and parameters
    ``[box_lo, box_hi][el_col[q]]``. A path is a node of a forest: node ``i`` is the
    path of node ``node_up[i]`` (``-1``: the empty path) followed by link
    ``node_link[i]``, forward or, if not ``node_fwd[i]``, inverted (reversed, each
    ``E(v)`` as ``E(-v)``). Path ``p`` ends at node ``ends[p]`` and is padded in front
    with ``Tx(0)`` to ``npad[p]`` elements (the padding of the numpy batches, which
    changes no product, only its rounding).

    Per path, the pose form ``P_n = (θ_n, t_n)``, ``θ_k = Σ_{j<k} φ_j``,
    ``t_n = Σ_j R(θ_j) v_j`` (each sum rounded as :func:`~cuik.kinematics.se2.prefix_sums`),
    its translation intersected with the mean value form ``t(c) + Σ_j g_j·([v_j] - c_j)``.

    Returns
    -------
    lo, hi : ndarray, shape ``(P, 3)``
        The ``(x, y, θ)`` box of each path's product (zeros for an empty path):
        the tests' reference ``path_boxes_batched`` (``tests/helpers/se2_reference.py``)
        of the padded chain.

    Examples
    --------
    >>> off, kinds, cols = np.array([0, 3]), np.array([TX, TY, RZ]), np.array([0, 1, 2])
    >>> v = np.array([1.0, 0.0, np.pi / 2])
    >>> lo, hi = chain_boxes(off, kinds, cols, v, v, np.array([-1, 0]), np.array([0, 0]),
    ...                      np.array([True, True]), np.array([1]), np.array([6]))
    >>> [round(float(b), 9) + 0.0 for b in lo[0]]    # twice Tx(1) Rz(π/2)
    [1.0, 1.0, 3.141592654]
    """
    ends = _i64(ends)
    out_lo, out_hi = np.zeros((ends.size, 3)), np.zeros((ends.size, 3))
    _engine.chain_boxes(_i64(el_off), _i64(el_kind), _i64(el_col), _f64(box_lo), _f64(box_hi), _i64(node_up),
                        _i64(node_link), np.ascontiguousarray(node_fwd, dtype=np.bool_), ends, _i64(npad),
                        out_lo, out_hi)
    return out_lo, out_hi


def chain_box(kind, vlo, vhi, pad: int | None = None):
    """The pose box of one chain ``E_0 ⋯ E_{n-1}``: :func:`chain_boxes` of a path of
    one-element links.

    The pose form ``(θ_n, t_n)`` with its translation intersected with the mean value
    form ``t(c) + Σ_j g_j·([v_j] - c_j)``, as :func:`chain_boxes` computes it for a path.

    Parameters
    ----------
    kind : array_like of int, shape ``(n,)``
        The kind codes (:data:`TX`, :data:`TY`, :data:`RZ`).
    vlo, vhi : array_like, shape ``(n,)``
        The parameter ranges.
    pad : int, optional
        Pad the chain in front with ``Tx(0)`` to this many elements (as a batch of
        :mod:`slam.enclosure` pads its shorter paths); default none.

    Returns
    -------
    lo, hi : ndarray, shape ``(3,)``
        The ``(x, y, θ)`` box of the product (zeros for an empty chain).

    Examples
    --------
    >>> lo, hi = chain_box([TX, RZ, TX], [1.0, np.pi / 2, 1.0], [1.0, np.pi / 2, 1.0])
    >>> [round(float(b), 9) for b in lo]                 # Tx(1) Rz(π/2) Tx(1)
    [1.0, 1.0, 1.570796327]
    """
    kind = _i64(kind).reshape(-1)
    n = kind.size
    # element j is link j, a chain of one element whose parameter is column j; the path
    # is the forest's single branch 0 -> 1 -> ... -> n-1
    idx = np.arange(n, dtype=np.int64)
    lo, hi = chain_boxes(np.arange(n + 1, dtype=np.int64), kind, idx, _f64(vlo).reshape(-1), _f64(vhi).reshape(-1),
                         idx - 1, idx, np.ones(n, dtype=np.bool_), np.array([n - 1]),
                         np.array([max(n, pad or 0)]))
    return lo[0], hi[0]


def sweep_links(src, dst, llo, lhi, root, has, blo, bhi, start=0, stop=None):
    """One pass of the sweep of ``slam.enclosure.bounded_enclosures`` over the links
    ``start <= j < stop``, compiled; ``blo, bhi`` (frames × ``(x, y, θ)``, C-contiguous
    float64) narrowed in place.

    Link ``j`` goes from frame ``src[j]`` to ``dst[j]`` with the pose box ``llo[j], lhi[j]``;
    when both frames have a box (``has``), the target's box becomes ``T ∩ S·L`` (unless
    it is ``root``), then the source's ``S ∩ T·L⁻¹`` (unless it is ``root``), each
    intersection θ modulo 2π and skipped when empty (``slam.enclosure._intersect``).

    Examples
    --------
    >>> blo, bhi = np.zeros((2, 3)), np.array([[0.0, 0, 0], [9.0, 9.0, 1.0]])
    >>> sweep_links(np.array([0]), np.array([1]), np.array([[1.0, 0, 0]]), np.array([[1.0, 0, 0]]),
    ...             0, np.array([True, True]), blo, bhi)
    >>> bool(blo[1, 0] < 1.0 < bhi[1, 0] < 1.0 + 1e-12), bool(bhi[1, 1] < 1e-12)   # x ≈ 1, y ≈ 0
    (True, True)
    """
    stop = len(src) if stop is None else stop
    _engine.sweep(_i64(src), _i64(dst), _f64(llo), _f64(lhi), int(root), np.ascontiguousarray(has, dtype=np.bool_),
                  blo, bhi, int(start), int(stop))


def paths_available(se2) -> bool:
    """True when :func:`chain_boxes` and :func:`sweep_links` can run: the engine built and
    its path constants in agreement with ``se2`` (:mod:`cuik.kinematics.se2`) (the path
    products have no numpy twin in the package: their reference is
    ``tests/helpers/se2_reference.py``)."""
    if _engine is None:
        return False
    if "paths" not in _state:
        _state["paths"] = not check_path_constants(se2)
    return _state["paths"]


# scalar kernels, for the tests: the engine's own
if _engine is not None:
    _rotate_trig = _engine.se2_rotate_trig
    _intersect_mod_2pi = _engine.se2_intersect_mod_2pi
    _iv_trig = _engine.se2_iv_trig
    _mcos_nsin = _engine.se2_mcos_nsin
    _mul = _engine.mul
