"""Equations that hold everywhere (issue 13's ``sin(x)^2 + cos(x)^2 = 1``): the exact proof.

(:func:`cuik.core.identities.is_identity` is not yet called by the loaders: see its
module docstring.)"""

from __future__ import annotations

import math

import numpy as np
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from cuik.core.identities import is_identity

X, Y = sp.symbols("x y")


@settings(max_examples=40, deadline=None)
@given(st.floats(-50, 50), st.floats(-50, 50))
def test_what_is_called_an_identity_is_zero_at_random_points(a, b):
    for expr in (sp.sin(X)**2 + sp.cos(X)**2 - 1, sp.cos(X + Y) - sp.cos(X)*sp.cos(Y) + sp.sin(X)*sp.sin(Y),
                 sp.exp(X + Y) - sp.exp(X) * sp.exp(Y), (X + Y)**2 - X**2 - 2*X*Y - Y**2):
        assert expr == 0 or is_identity(expr)     # sympy may have cancelled it already
        assert abs(float(expr.subs({X: a, Y: b}))) < 1e-9 * (1 + math.exp(min(abs(a), 50)))


def test_what_is_not_an_identity():
    for expr in (X**2 + Y**2 - 1, sp.sin(X)**2 + sp.cos(X)**2, sp.sqrt(X)**2 - X, sp.Abs(X) - X,
                 sp.tan(X) - sp.sin(X) / sp.cos(X), sp.log(sp.exp(X)) - X, X - X + 1, sp.sin(np.pi * X)):
        assert not is_identity(sp.sympify(expr))
