"""Hypothesis strategies shared by the tests: random expressions from a small grammar."""

import sympy as sp
from hypothesis import strategies as st


def expressions(symbols, constants, powers=(2, 3), rich=False, max_leaves=10):
    """Random sympy expressions over ``symbols``.

    Leaves are the symbols, small integers and ``constants``; nodes are ``+ - *``,
    integer ``powers``, ``sin cos``, negation, scaling, a division never by 0
    (``a / (2 + b²)``) and ``sqrt(1 + a²)``; ``rich`` adds ``exp(sin a)``, ``|a|``
    and ``1 / (3 + cos a)``.
    """
    leaves = st.one_of(st.sampled_from(list(symbols) * 2),
                       st.integers(-3, 3).map(sp.Integer),
                       st.sampled_from(list(constants)))

    def nodes(c):
        options = [
            st.tuples(c, c).map(lambda t: t[0] + t[1]),
            st.tuples(c, c).map(lambda t: t[0] - t[1]),
            st.tuples(c, c).map(lambda t: t[0] * t[1]),
            st.tuples(c, st.integers(*powers)).map(lambda t: t[0] ** t[1]),
            c.map(sp.sin),
            c.map(sp.cos),
            c.map(lambda a: -a),
            st.tuples(c, st.sampled_from([2, 3, sp.Rational(1, 2)])).map(lambda t: t[1] * t[0]),
            st.tuples(c, c).map(lambda t: t[0] / (2 + t[1] ** 2)),
            c.map(lambda a: sp.sqrt(1 + a ** 2)),
        ]
        if rich:
            options += [c.map(lambda a: sp.exp(sp.sin(a))), c.map(sp.Abs),
                        c.map(lambda a: 1 / (3 + sp.cos(a)))]
        return st.one_of(*options)

    return st.recursive(leaves, nodes, max_leaves=max_leaves)
