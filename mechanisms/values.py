"""The numbers of a mechanism model: lengths, fixed angles, angle ranges, tolerances.

Both readers (:mod:`mechanisms.linkage`, :mod:`mechanisms.urdf`) read their
numbers through these helpers, so that a value the solver cannot handle soundly
is refused (a one-line :class:`~cuik.core.errors.ModelError` naming the file and
the field) or brought to an equivalent one:

- a length or displacement is at most :data:`MAX_LENGTH` in magnitude;
- a fixed angle of more than a turn is reduced modulo 2π (:func:`reduce_angle`),
  exactly: a multiple-precision enclosure of π, the result kept as two floats;
- an angle range spanning a turn or more is the whole circle
  (:data:`~cuik.kinematics.FULL_CIRCLE`), and one far from 0 is shifted by a
  multiple of 2π, rounded outward (:func:`angle_range`);
- a pose tolerance lies in ``[0, MAX_TOLERANCE]``.
"""

from __future__ import annotations

import math
from fractions import Fraction
from pathlib import Path
from typing import Any

import mpmath

from cuik.app.models import interval, number
from cuik.core.errors import ModelError
from cuik.kinematics import FULL_CIRCLE

#: the largest magnitude of a length, coordinate or displacement. Beyond it the
#: loop equations lose what the solver needs: float spacing (1.2e-10 at 1e6)
#: stays below the default epsilon 1e-8, and sums of lengths stay far from
#: overflow; a model in a smaller unit is the way to larger numbers
MAX_LENGTH = 1e6

#: angles (fixed values, range bounds) up to this magnitude are kept as written;
#: larger ones are reduced modulo 2π
REDUCE_BEYOND = 2 * math.pi

#: the largest pose tolerance: it is a slack for the rounding of a target given
#: in floats, not a loose inverse kinematics (a wide slack makes a thick
#: solution set that bisection must cover box by box)
MAX_TOLERANCE = 1e-3

#: bits of π beyond an angle's own binary exponent used in a reduction
_GUARD_BITS = 128


def length(value: Any, *, file: Path, field: str) -> float:
    """A finite number of magnitude at most :data:`MAX_LENGTH`.

    Raises
    ------
    ModelError
        On a non-number, NaN, infinity or a larger magnitude.

    Examples
    --------
    >>> length(2.5, file=Path("m.toml"), field="joints[0].points[0][0]")
    2.5
    >>> length(1e308, file=Path("m.toml"), field="joints[0].offset")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    cuik.core.errors.ModelError: m.toml: joints[0].offset: expected a length of magnitude at most 1,000,000, ...
    """
    v = number(value, file=file, field=field)
    if abs(v) > MAX_LENGTH:
        raise ModelError(f"expected a length of magnitude at most {MAX_LENGTH:,.0f}, got {v:g} (larger lengths "
                         "overflow or lose the solver's precision; use a smaller unit)",
                         file=str(file), field=field)
    return v


def length_range(value: Any, *, file: Path, field: str) -> tuple[float, float]:
    """A range ``[lo, hi]`` of displacements, both ends :func:`length` s."""
    lo, hi = interval(value, file=file, field=field)
    for v in (lo, hi):
        length(v, file=file, field=field)
    return lo, hi


def _pi_enclosure(bits: int) -> tuple[Fraction, Fraction]:
    """Rationals ``p - d <= π <= p + d`` with ``d = 2^(2 - bits)`` (more than an ulp of π at ``bits`` bits)."""
    with mpmath.workprec(bits):
        man, exp = mpmath.mpf(mpmath.pi).man_exp
    p = Fraction(man) * Fraction(2) ** exp
    d = Fraction(1, 2 ** (bits - 2))
    return p - d, p + d


def _turns(x: float) -> tuple[int, Fraction, Fraction]:
    """``k`` nearest to ``x / 2π`` and rationals enclosing ``x - 2πk`` (width below ``2^-100``)."""
    bits = max(math.frexp(x)[1], 0) + _GUARD_BITS
    p_lo, p_hi = _pi_enclosure(bits)
    k = round(Fraction(x) / (2 * p_lo))
    ends = (Fraction(x) - 2 * k * p_lo, Fraction(x) - 2 * k * p_hi)
    return k, min(ends), max(ends)


def _float_down(q: Fraction) -> float:
    """The largest float ``<= q``."""
    f = float(q)
    return math.nextafter(f, -math.inf) if Fraction(f) > q else f


def _float_up(q: Fraction) -> float:
    """The smallest float ``>= q``."""
    f = float(q)
    return math.nextafter(f, math.inf) if Fraction(f) < q else f


def reduce_angle(theta: float) -> tuple[float, float]:
    """``theta`` modulo 2π as two floats ``(hi, lo)``: the angle ``hi + lo``.

    An angle of at most :data:`REDUCE_BEYOND` in magnitude is kept, ``(theta,
    0.0)``. A larger one is reduced to about ``[-π, π]`` with π known to
    ``exponent + 128`` bits (mpmath), rationals in between: ``hi + lo`` is
    ``theta - 2πk`` to within ``2^-100``, far below the one-ulp enclosure every
    constant of a loop equation gets, so no solution is lost. Two rotations
    ``Rz(hi) Rz(lo)`` then stand for ``Rz(theta)``.

    Examples
    --------
    >>> reduce_angle(0.7)
    (0.7, 0.0)
    >>> hi, lo = reduce_angle(1e300)
    >>> abs(hi) <= math.pi, abs(lo) <= 1e-15
    (True, True)
    >>> bool(abs(math.sin(hi) - math.sin(1e300)) < 1e-15 and abs(math.cos(hi) - math.cos(1e300)) < 1e-15)
    True
    """
    if abs(theta) <= REDUCE_BEYOND:
        return theta, 0.0
    _, r_lo, r_hi = _turns(theta)
    mid = (r_lo + r_hi) / 2
    hi = float(mid)
    return hi, float(mid - Fraction(hi))


def angle(value: Any, *, file: Path, field: str) -> tuple[float, float]:
    """A fixed angle, read as a number and reduced modulo 2π: :func:`reduce_angle`."""
    return reduce_angle(number(value, file=file, field=field))


def angle_range(lo: float, hi: float) -> tuple[float, float]:
    """The range of an angle unknown, equivalent to ``[lo, hi]`` modulo 2π.

    A range spanning a turn or more (``hi - lo >= 2π`` in floats, an overflowing
    width included) is :data:`~cuik.kinematics.FULL_CIRCLE`: it holds every
    angle modulo 2π, and each solution is then found once. A narrower range
    with an end beyond :data:`REDUCE_BEYOND` is shifted by ``-2πk`` (``k`` the
    nearest number of turns), its ends rounded outward. Others are kept.

    Examples
    --------
    >>> angle_range(-1e308, 1e308) == FULL_CIRCLE, angle_range(-1.0, 2.0)
    (True, (-1.0, 2.0))
    >>> lo, hi = angle_range(1e300, 1e300)
    >>> abs(lo) <= math.pi and lo <= reduce_angle(1e300)[0] <= hi and hi - lo < 1e-15
    True
    """
    if hi - lo >= 2 * math.pi:
        return FULL_CIRCLE
    if max(abs(lo), abs(hi)) <= REDUCE_BEYOND:
        return lo, hi
    k, _, _ = _turns(lo / 2 + hi / 2)
    bits = max(math.frexp(max(abs(lo), abs(hi)))[1], 0) + _GUARD_BITS
    p_lo, p_hi = _pi_enclosure(bits)
    shifts = (2 * k * p_lo, 2 * k * p_hi)
    return _float_down(Fraction(lo) - max(shifts)), _float_up(Fraction(hi) - min(shifts))


def tolerance(value: Any, *, file: Path, field: str) -> float:
    """A pose tolerance: a number from 0 to :data:`MAX_TOLERANCE`.

    Examples
    --------
    >>> tolerance(1e-9, file=Path("m.toml"), field="closures[0].tolerance")
    1e-09
    """
    v = number(value, file=file, field=field)
    if not 0.0 <= v <= MAX_TOLERANCE:
        raise ModelError(f"expected a tolerance from 0 to {MAX_TOLERANCE:g} (a slack for the rounding of the "
                         f"target, in its length unit and radians), got {v:g}", file=str(file), field=field)
    return v
