"""Angles: the whole turn as a rigorous range, and the wrap to one turn."""

from __future__ import annotations

import math

from cuik.core.interval import PI

#: the range of a whole-turn angle: ``[-π, π]`` with both ends rounded outward, so
#: that it contains every angle modulo 2π (a joint without limits, a free heading)
FULL_CIRCLE = (-PI[1], PI[1])


def wrap_angle(angle: float) -> float:
    """``angle`` modulo 2π, in ``(-π, π]``; a value that is not finite is returned as it is.

    Examples
    --------
    >>> wrap_angle(3 * math.pi / 2) == -math.pi / 2, wrap_angle(-math.pi) == math.pi, wrap_angle(math.inf)
    (True, True, inf)
    """
    if not math.isfinite(angle):
        return float(angle)
    a = math.remainder(float(angle), 2 * math.pi)
    return math.pi if a <= -math.pi else a
