"""Kinematic links: chains of elementary transforms, numeric and symbolic.

A *link* between two frames is a short chain of elementary transforms
``Tx Ty Tz Rx Ry Rz`` whose parameters are constants or store variables. This
module gives their 4×4 products in floats (forward kinematics, to check a
solution) and in sympy (the loop equations), the latter written compactly:
constant runs folded in 40-digit arithmetic, rotations about one axis kept as
unexpanded angle sums, planar chains in the closed form ``(φ, x, y)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Iterable, Sequence, Union

import mpmath
import numpy as np
import sympy as sp

KINDS = ("Tx", "Ty", "Tz", "Rx", "Ry", "Rz")
PLANAR_KINDS = frozenset({"Tx", "Ty", "Rz"})

Value = Union[float, int, str]


@dataclass(frozen=True)
class Elementary:
    """One elementary transform ``kind(sign · value)``.

    ``value`` is a number (a fixed parameter) or the name of a store variable.
    ``sign = -1`` gives the inverse transform, e.g. ``Rz(-θ)``.
    """

    kind: str
    value: Value
    sign: int = 1

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"unknown elementary transform {self.kind!r}")
        if self.sign not in (1, -1):
            raise ValueError("sign must be +1 or -1")

    @property
    def is_variable(self) -> bool:
        return isinstance(self.value, str)

    def inverse(self) -> "Elementary":
        return Elementary(self.kind, self.value, -self.sign)

    def parameter(self, symbols: dict[str, sp.Symbol]) -> sp.Expr:
        """The signed parameter as a sympy expression (a symbol or a number)."""
        if self.is_variable:
            return self.sign * symbols[self.value]
        return sp.Float(self.sign * float(self.value), FOLD_DPS) if self.value != 0 else sp.Integer(0)


Link = tuple[Elementary, ...]


def link(*elements: tuple[str, Value]) -> Link:
    """Build a link from ``(kind, value)`` pairs, dropping constant zeros.

    Examples
    --------
    >>> link(("Tx", 1.0), ("Ty", 0.0), ("Rz", "theta"))
    (Elementary(kind='Tx', value=1.0, sign=1), Elementary(kind='Rz', value='theta', sign=1))
    """
    out = []
    for kind, value in elements:
        if not isinstance(value, str) and float(value) == 0.0:
            continue
        out.append(Elementary(kind, value if isinstance(value, str) else float(value)))
    return tuple(out)


def inverse(chain: Sequence[Elementary]) -> Link:
    """The inverse link: ``(E1 · … · Ek)^-1 = Ek^-1 · … · E1^-1``."""
    return tuple(e.inverse() for e in reversed(chain))


def is_planar(chain: Iterable[Elementary]) -> bool:
    """True when the chain only translates in x, y and rotates about z."""
    return all(e.kind in PLANAR_KINDS for e in chain)


#: constants of a folded rotation closer than this to 0 or ±1 are snapped to it. None
#: are: a snapped constant's error is not enclosed (``rpy="0 1e-7 1.5"`` lost its tilt),
#: and the folded products are exact where the structure makes them 0 or ±1 (products of
#: the exact 0s and 1s of the elementary matrices, in 40-digit mpmath). A decimal near
#: π/2 is not π/2: its cosine is what the model says.
SNAP = 0.0


def elementary_matrix(e: Elementary, symbols: dict[str, sp.Symbol]) -> sp.Matrix:
    """The 4×4 homogeneous matrix of one elementary transform."""
    p = e.parameter(symbols)
    m = sp.eye(4)
    if e.kind[0] == "T":
        m[{"x": 0, "y": 1, "z": 2}[e.kind[1]], 3] = p
        return m
    c, s = sp.cos(p), sp.sin(p)
    i, j = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}[e.kind[1]]
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def elementary_numeric(e: Elementary, values: dict[str, float] | None = None) -> np.ndarray:
    """The 4×4 matrix of one elementary transform as floats.

    ``values`` gives the value of each variable parameter by name.
    """
    p = e.sign * float(values[e.value] if e.is_variable else e.value)
    m = np.eye(4)
    if e.kind[0] == "T":
        m["xyz".index(e.kind[1]), 3] = p
        return m
    c, s = math.cos(p), math.sin(p)
    i, j = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}[e.kind[1]]
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def chain_transform(chain: Sequence[Elementary], values: dict[str, float] | None = None) -> np.ndarray:
    """The numeric 4×4 product ``E1 · … · Ek`` at the given variable values.

    Forward kinematics in floats: what a solution box's midpoint is checked with.

    Examples
    --------
    >>> chain_transform(link(("Rz", "q"), ("Tx", 2.0)), {"q": 0.0})[:3, 3].tolist()
    [2.0, 0.0, 0.0]
    """
    m = np.eye(4)
    for e in chain:
        m = m @ elementary_numeric(e, values)
    return m


#: decimal digits of the constant folding: its rounding (1e-40) is far below the
#: one-ulp enclosure every constant gets in the tape, so folding loses no solution
FOLD_DPS = 40


def _elementary_exact(e: Elementary) -> np.ndarray:
    """The 4×4 matrix of a constant elementary transform, in mpmath at :data:`FOLD_DPS` digits."""
    with mpmath.workdps(FOLD_DPS):
        p = mpmath.mpf(e.sign) * mpmath.mpf(float(e.value))
        m = np.array([[mpmath.mpf(int(i == j)) for j in range(4)] for i in range(4)], dtype=object)
        if e.kind[0] == "T":
            m["xyz".index(e.kind[1]), 3] = p
            return m
        c, s = mpmath.cos(p), mpmath.sin(p)
    i, j = _PLANE[e.kind[1]]
    m[i, i], m[i, j], m[j, i], m[j, j] = c, -s, s, c
    return m


def _matmul_exact(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    with mpmath.workdps(FOLD_DPS):
        return a @ b


def _num(v) -> sp.Expr:
    """A folded constant as a sympy number: 0 and ±1 exact, others a 40-digit Float."""
    if v == 0:
        return sp.Integer(0)
    if v == 1 or v == -1:
        return sp.Integer(int(v))
    return sp.Float(v, FOLD_DPS)


def _snap(m: np.ndarray) -> np.ndarray:
    out = m.copy()
    for idx in np.ndindex(out.shape):
        for target in (0, 1, -1):
            if abs(out[idx] - target) < SNAP:
                out[idx] = mpmath.mpf(target)
    return out


def _folded(chain: Sequence[Elementary]) -> list:
    """The chain with every run of constant transforms multiplied into one matrix
    (mpmath entries at :data:`FOLD_DPS` digits)."""
    out: list = []
    run = None
    for e in chain:
        if e.is_variable:
            if run is not None:
                out.append(_snap(run))
                run = None
            out.append(e)
        else:
            m = _elementary_exact(e)
            run = m if run is None else _matmul_exact(run, m)
    if run is not None:
        out.append(_snap(run))
    return out


def _constant_matrix(c: np.ndarray) -> sp.Matrix:
    return sp.Matrix(4, 4, [_num(v) for v in c.ravel()])


_PLANE = {"x": (1, 2), "y": (2, 0), "z": (0, 1)}


def _rotate_constant(axis: str, phi, v):
    """``Rk(φ) · v`` for a constant vector ``v``, each component with one occurrence of φ.

    In the plane ``(i, j)`` of axis ``k``: ``w_i = r cos(φ + γ)``, ``w_j = r sin(φ + γ)``
    with ``r = |(v_i, v_j)|``, ``γ = atan2(v_j, v_i)``; ``w_k = v_k``.
    """
    i, j = _PLANE[axis]
    w = [_num(x) for x in v]
    vi, vj = v[i], v[j]
    if vi == 0 and vj == 0:
        return w
    if vj == 0:
        w[i], w[j] = _num(vi) * sp.cos(phi), _num(vi) * sp.sin(phi)
    elif vi == 0:
        w[i], w[j] = -_num(vj) * sp.sin(phi), _num(vj) * sp.cos(phi)
    else:
        with mpmath.workdps(FOLD_DPS):
            r, g = mpmath.hypot(vi, vj), mpmath.atan2(vj, vi)
        w[i], w[j] = _num(r) * sp.cos(phi + _num(g)), _num(r) * sp.sin(phi + _num(g))
    return w


def _axis_of(c: np.ndarray) -> tuple[str, float] | None:
    """``(axis, angle)`` when the rotation of ``c`` is about one coordinate axis, else None:
    its row and column ``k`` are those of the identity (a unit diagonal alone is not
    enough: ``cos(1e-7)`` may round to 1 while ``sin(1e-7)`` stays)."""
    r = c[:3, :3]
    for k, name in enumerate("xyz"):
        others = [m for m in range(3) if m != k]
        if r[k, k] == 1.0 and all(r[k, m] == 0 and r[m, k] == 0 for m in others):
            i, j = _PLANE[name]
            with mpmath.workdps(FOLD_DPS):
                return name, mpmath.atan2(r[j, i], r[i, i])
    return None


def chain_matrix(chain: Sequence[Elementary], symbols: dict[str, sp.Symbol]) -> sp.Matrix:
    """The 4×4 product ``E1 · E2 · … · Ek`` (the identity for an empty chain).

    Runs of constant transforms are first multiplied in floats (entries within
    :data:`SNAP` of 0 or ±1 snapped). Rotations about one axis are then kept as
    a pending ``Rk(φ)`` with φ an unexpanded angle sum, for as long as only
    translations and rotations about the same axis follow: the product is
    ``[R · Rk(φ), t]`` and a translation ``v`` adds ``R · (Rk(φ) v)``, written
    with one occurrence of φ per component (see :func:`_rotate_constant`). So
    ``Rz(θ2) Tx(a) Rz(θ3)`` gives ``cos(θ2 + θ3)``, never its expansion: few
    occurrences of each variable, hence tight forward-backward contraction.
    """
    rot = sp.eye(3)
    t = sp.zeros(3, 1)
    pending: list = [None, sp.Integer(0)]  # axis, angle

    def flush():
        axis, phi = pending
        if axis is not None:
            m = sp.eye(3)
            i, j = _PLANE[axis]
            c, s_ = sp.cos(phi), sp.sin(phi)
            m[i, i], m[i, j], m[j, i], m[j, j] = c, -s_, s_, c
            pending[0], pending[1] = None, sp.Integer(0)
            return rot * m
        return rot

    def add_translation(v):
        axis, phi = pending
        w = _rotate_constant(axis, phi, v) if axis is not None else [_num(x) for x in v]
        return t + rot * sp.Matrix(w)

    for item in _folded(chain):
        if isinstance(item, Elementary):
            p = item.parameter(symbols)
            axis = item.kind[1]
            if item.kind[0] == "R":
                if pending[0] not in (None, axis):
                    rot = flush()
                pending[0], pending[1] = axis, pending[1] + p
            else:
                k = "xyz".index(axis)
                if pending[0] is None or pending[0] == axis:
                    t = t + p * rot[:, k]
                else:
                    i, j = _PLANE[pending[0]]
                    col = [sp.Integer(0)] * 3
                    col[k] = sp.Integer(1)
                    phi = pending[1]
                    if k == i:
                        col[i], col[j] = sp.cos(phi), sp.sin(phi)
                    else:  # k == j
                        col[i], col[j] = -sp.sin(phi), sp.cos(phi)
                    t = t + p * (rot * sp.Matrix(col))
        else:
            c = item
            if np.any(c[:3, 3] != 0.0):
                t = add_translation(c[:3, 3])
            if not np.array_equal(c[:3, :3], np.eye(3)):
                about = _axis_of(c)
                if about is not None and pending[0] in (None, about[0]):
                    pending[0], pending[1] = about[0], pending[1] + _num(about[1])
                else:
                    rot = flush() * _constant_matrix(c)[:3, :3]
    rot = flush()
    m = sp.eye(4)
    m[:3, :3] = rot
    m[:3, 3] = t
    return m


def planar_closure(chain: Sequence[Elementary], symbols: dict[str, sp.Symbol]):
    """The planar product of a chain in closed form ``(φ, x, y)``.

    ``Tx(a)`` adds ``a·(cos φ, sin φ)``, ``Ty(b)`` adds ``b·(-sin φ, cos φ)`` and
    ``Rz(θ)`` adds θ to φ, where φ is the angle accumulated so far; so
    ``x = Σ_k a_k cos φ_k - b_k sin φ_k`` and ``y = Σ_k a_k sin φ_k + b_k cos φ_k``.
    A run of constant translations ``(u, v)`` at one angle is written
    ``r·(cos(φ + γ), sin(φ + γ))`` with ``r = |(u, v)|``, ``γ = atan2(v, u)``, so
    that φ occurs once per run. Keeping the angle sums unexpanded gives each
    variable few occurrences, which is what makes forward-backward contraction tight.
    """
    phi = sp.Integer(0)
    x = sp.Integer(0)
    y = sp.Integer(0)
    zero = mpmath.mpf(0)
    u = v = zero  # pending constant translation, in the current frame (exact sums)

    def flush(x, y):
        if u == 0 and v == 0:
            return x, y
        if v == 0:
            return x + _num(u) * sp.cos(phi), y + _num(u) * sp.sin(phi)
        if u == 0:
            return x - _num(v) * sp.sin(phi), y + _num(v) * sp.cos(phi)
        with mpmath.workdps(FOLD_DPS):
            r, g = mpmath.hypot(u, v), mpmath.atan2(v, u)
        return x + _num(r) * sp.cos(phi + _num(g)), y + _num(r) * sp.sin(phi + _num(g))

    for e in chain:
        if e.kind not in PLANAR_KINDS:
            raise ValueError(f"{e.kind} is not planar")
        if not e.is_variable and e.kind != "Rz":
            with mpmath.workdps(FOLD_DPS):
                step = mpmath.mpf(e.sign) * mpmath.mpf(float(e.value))
                if e.kind == "Tx":
                    u += step
                else:
                    v += step
            continue
        x, y = flush(x, y)
        u = v = zero
        p = e.parameter(symbols)
        if e.kind == "Rz":
            phi = phi + p
        elif e.kind == "Tx":
            x, y = x + p * sp.cos(phi), y + p * sp.sin(phi)
        else:
            x, y = x - p * sp.sin(phi), y + p * sp.cos(phi)
    x, y = flush(x, y)
    return phi, x, y
