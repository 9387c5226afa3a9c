"""Plain-text tables of solver results, for the command line.

Counts agree with their nouns (``1 box``, ``2 boxes``: :func:`plural`); an interval is
its midpoint to 10 digits or more and its radius to 2, rounded up so that
the text holds the interval (:func:`interval_text`).
"""

from __future__ import annotations

import math

from cuik.core.result import SolveResult

from .fixed import with_fixed
from .jsonio import STOPPED_BY, status_field


def plural(count: int, noun: str, nouns: str | None = None) -> str:
    """``count`` and the noun that agrees with it (``nouns``, default ``noun + "s"``, or
    ``"es"`` after ``s``, ``x``, ``ch``, ``sh``, and ``"ies"`` for a final consonant + ``y``).

    Examples
    --------
    >>> plural(1, "box"), plural(2, "box"), plural(0, "cycle"), plural(3, "inequality")
    ('1 box', '2 boxes', '0 cycles', '3 inequalities')
    >>> plural(2, "solution cluster"), plural(1, "equation"), plural(2, "child", "children")
    ('2 solution clusters', '1 equation', '2 children')
    """
    if count == 1:
        return f"{count} {noun}"
    if nouns is None:
        if noun.endswith(("s", "x", "ch", "sh")):
            nouns = noun + "es"
        elif noun.endswith("y") and noun[-2:-1] not in ("a", "e", "i", "o", "u"):
            nouns = noun[:-1] + "ies"
        else:
            nouns = noun + "s"
    return f"{count} {nouns}"


def interval_text(lo: float, hi: float, *, mid: float | None = None) -> str:
    """``[lo, hi]`` as ``mid ± radius`` that holds it: ``mid`` to 10 significant digits
    (more where 10 would widen the radius by over a tenth), the radius rounded *up* to 2;
    the value alone for a point; ``mid`` may be given (an angle shown in another turn:
    ``[lo, hi]`` is then moved by ``mid`` minus its own midpoint before the check).

    The printed interval ``[m - r, m + r]`` (the decimals read exactly) contains
    ``[lo, hi]``: a table never shows a range that misses a root of its box. A midpoint
    a million million times smaller than the radius shows as ``0`` (its digits are
    rounding); the JSON output keeps the exact bounds.

    Examples
    --------
    >>> interval_text(1.0, 1.0), interval_text(1.0, 2.0), interval_text(-5.9e-321, 5.9e-321)
    ('1', '1.5 ± 0.5', '0 ± 5.9e-321')
    >>> interval_text(-3.141592653589793, 3.141592653589794)
    '0 ± 3.2'
    >>> interval_text(-2.680243775168357, -2.680243775168208)   # 10 digits would miss the box
    '-2.68024377516828 ± 7.7e-14'
    >>> interval_text(0.1, 0.1)      # a point: its shortest exact decimal
    '0.1'
    """
    from decimal import Decimal

    if lo == hi:
        text = f"{lo:.10g}"
        return text if float(text) == lo else repr(float(lo))
    own_mid = 0.5 * lo + 0.5 * hi  # no overflow near the largest floats
    if mid is None:
        mid = own_mid
    rad = 0.5 * hi - 0.5 * lo
    if not (math.isfinite(mid) and math.isfinite(rad) and math.isfinite(lo) and math.isfinite(hi)):
        return f"{mid:.10g} ± {rad:.2g}"
    shift = Decimal(mid) - Decimal(own_mid)
    dlo, dhi = Decimal(lo) + shift, Decimal(hi) + shift
    best = None
    for digits in range(10, 18):
        m_text = "0" if abs(mid) < 1e-12 * rad else f"{mid:.{digits}g}"
        need = max(dhi - Decimal(m_text), Decimal(m_text) - dlo)
        r_text = _round_up(need)
        best = (m_text, r_text)
        if Decimal(r_text) <= Decimal(rad) * Decimal("1.1") or m_text == "0":
            break
    return f"{best[0]} ± {best[1]}"


def _round_up(value) -> str:
    """A positive ``Decimal`` rounded up to 2 significant digits, as text (``2.3e-16``).

    Examples
    --------
    >>> from decimal import Decimal
    >>> _round_up(Decimal("2.2204e-16")), _round_up(Decimal(3)), _round_up(Decimal("0.5"))
    ('2.3e-16', '3', '0.5')
    """
    from decimal import ROUND_CEILING, Decimal

    if value <= 0:
        return "0"
    exponent = value.adjusted() - 1           # keep two digits
    q = value.scaleb(-exponent).to_integral_value(rounding=ROUND_CEILING).scaleb(exponent)
    return f"{float(q):.2g}" if Decimal(f"{float(q):.2g}") >= value else f"{q:.2E}"


def _table(header: list[str], rows: list[list[str]]) -> str:
    widths = [max(len(str(r[k])) for r in [header] + rows) for k in range(len(header))]
    lines = ["  ".join(str(c).ljust(w) for c, w in zip(header, widths)).rstrip()]
    lines.append("  ".join("-" * w for w in widths))
    lines += ["  ".join(str(c).ljust(w) for c, w in zip(r, widths)).rstrip() for r in rows]
    return "\n".join(lines)


def _status(result: SolveResult) -> str:
    """``solved``, ``infeasible``, or ``limit (timeout)`` and the like."""
    why = STOPPED_BY.get(result.status)
    return status_field(result.status) + (f" ({why})" if why else "")


def _summary(result: SolveResult) -> str:
    s = result.stats
    cert = sum(c.certified for c in result.solutions)
    return (f"{plural(len(result.solutions), 'solution cluster')}, {cert} certified, "
            f"{len(result.unfinished)} unfinished; status {_status(result)}; "
            f"{plural(s['boxes_processed'], 'box')} processed, {plural(s['bisections'], 'bisection')}, "
            f"{s['seconds']:.3g} s")


def _manifold_line(result: SolveResult) -> str:
    """What a run with fewer equations than unknowns proved: its certified manifold boxes."""
    return (f"{plural(len(result.manifold), 'certified manifold box')} (each crossed by the solution set: "
            f"for every value of its parameters, exactly one solution), "
            f"{len(result.boundary)} boundary and {plural(len(result.unknown), 'unknown box')} at epsilon")


def _cell(model, name: str, lo: float, hi: float) -> str:
    """Component ``name`` of a box, as the model's front end shows it (``Model.cell``) or plainly."""
    cell = getattr(model, "cell", None)
    text = cell(name, lo, hi) if cell is not None else None
    return interval_text(lo, hi) if text is None else text


def _unknowns(model, result: SolveResult) -> str:
    """``2 unknowns``, and the fixed variables the table also shows (``1 unknown, c fixed``)."""
    fixed = getattr(model, "fixed", [])
    text = plural(len(result.variables), "unknown")
    if fixed:
        text += ", " + ", ".join(name for _, name, _ in fixed) + " fixed"
    return text


def solve_table(model, result: SolveResult) -> str:
    """One row per solution cluster: its boxes, certification, and every variable
    (the model's fixed variables included, in their declared places)."""
    out = [f"model {model.name} ({model.kind}), {_unknowns(model, result)}, "
           f"bisection {'on' if result.bisect else 'off'}, epsilon {result.epsilon:g}"]
    result = with_fixed(result, getattr(model, "fixed", []))
    if result.solutions:
        header = ["#", "boxes", "certified"] + list(result.variables)
        rows = [[str(k + 1), str(c.boxes), "yes" if c.certified else "no"]
                + [_cell(model, v, a, b) for v, a, b in zip(result.variables, c.lo, c.hi)]
                for k, c in enumerate(result.solutions)]
        out.append(_table(header, rows))
    else:
        out.append("no solution" + ("" if result.unfinished else ": every box was discarded"))
    if model.describe is not None and result.solutions:
        out += model.describe(result)
    if getattr(result, "manifold", None) or getattr(result, "boundary", None) or getattr(result, "unknown", None):
        out.append(_manifold_line(result))
    if result.unfinished:
        out.append(f"{plural(len(result.unfinished), 'box')} left unfinished by a limit; "
                   f"a solution may lie in {'it' if len(result.unfinished) == 1 else 'them'} (see --json)")
    if result.stats.get("grouped") is False:
        out.append("the timeout came while the solution boxes were grouped: each box is a cluster of its own "
                   "(every box found is here; two may touch)")
    out.append(_summary(result))
    return "\n".join(out)


def compare_table(model, runs: list[SolveResult]) -> str:
    """The runs without and with bisection, side by side (fixed variables included)."""
    runs = [with_fixed(r, getattr(model, "fixed", [])) for r in runs]
    header = ["run", "clusters", "certified", "unfinished", "boxes", "bisections", "seconds"]
    rows = []
    for r in runs:
        rows.append(["bisect" if r.bisect else "prune only", str(len(r.solutions)),
                     str(sum(c.certified for c in r.solutions)), str(len(r.unfinished)),
                     str(r.stats["boxes_processed"]), str(r.stats["bisections"]),
                     f"{r.stats['seconds']:.3g}"])
    out = [f"model {model.name} ({model.kind}): prune only against branch-and-prune",
           _table(header, rows), ""]
    vheader = ["variable"]
    columns = []
    for r in runs:
        for k, c in enumerate(r.solutions):
            vheader.append(("pruned box" if not r.bisect else f"cluster {k + 1}"))
            columns.append(c)
    vrows = []
    for j, name in enumerate(runs[0].variables):
        vrows.append([name] + [_cell(model, name, c.lo[j], c.hi[j]) for c in columns])
    if columns:
        out.append(_table(vheader, vrows))
    return "\n".join(out)


#: an expression of more nodes than this is printed with its terms in their stored order:
#: sympy's sorted printing builds a monomial over every function in the sum for each term
#: (50,000 terms: tens of gigabytes)
SORTED_PRINT_MAX_NODES = 2000


def expr_text(expr) -> str:
    """``str(expr)``, or for a large expression its text with the terms unsorted (quick).

    Examples
    --------
    >>> import sympy as sp
    >>> x = sp.Symbol("x")
    >>> expr_text(x**2 - 2)
    'x**2 - 2'
    """
    from cuik.core.expr import Expr
    from cuik.core.tape import tree_size

    if isinstance(expr, Expr):  # the engine's own: printed in its stored order, whatever its size
        return str(expr)
    import sympy as sp

    if tree_size([expr], SORTED_PRINT_MAX_NODES) <= SORTED_PRINT_MAX_NODES:
        return str(expr)
    return sp.sstr(expr, order="none")


def _short_numbers(expr):
    """``expr`` with its floats shown to double precision (the store keeps 40 digits,
    the exact binary value of each constant: 0.7 is 0.69999999999999995559…)."""
    from cuik.core.expr import Expr

    if isinstance(expr, Expr):  # exact rationals, no floats
        return expr
    import sympy as sp

    floats = expr.atoms(sp.Float)
    return expr.xreplace({f: sp.Float(float(f), 15) for f in floats}) if floats else expr


def equations_listing(model) -> str:
    """The unknowns with their ranges (and the fixed variables with their values), then every
    equation ``expr = 0`` and inequality ``expr <= 0``."""
    store = model.store
    inequalities = len(store.inequalities())
    count = (f"{plural(len(store.equations) - inequalities, 'equation')} "
             f"({len(store.primary_equations())} primary)")
    if inequalities:
        count += f", {plural(inequalities, 'inequality')}"
    out = [f"model {model.name} ({model.kind}): {plural(len(store.variables), 'unknown')}, {count}", "", "unknowns:"]
    for v in store.variables:
        out.append(f"  {v.name} in [{v.lo:.10g}, {v.hi:.10g}]")
    fixed = getattr(model, "fixed", [])
    if fixed:
        out += ["", "fixed (constants, put into the equations):"]
        out += [f"  {name} = {int(value) if value.is_integer() and abs(value) < 1e16 else value!r}"
                for _, name, value in fixed]
    out += ["", "equations (expr = 0)" + (" and inequalities (expr <= 0):" if inequalities else ":")]
    for e in store.equations:
        tag = "" if e.primary or e.is_inequality else "  [pruning only]"
        out.append(f"  {e.name}: {expr_text(_short_numbers(e.expr))} {e.relation} 0{tag}")
    if store.contractors:
        out += ["", f"plus {plural(len(store.contractors), 'dedicated contractor')}"]
    return "\n".join(out)
