"""Plain-text tables of solver results, for the command line."""

from __future__ import annotations

from cuik.core.result import SolveResult

from .jsonio import STOPPED_BY, status_field


def _interval(lo: float, hi: float) -> str:
    if lo == hi:
        return f"{lo:.10g}"
    mid, rad = 0.5 * lo + 0.5 * hi, 0.5 * hi - 0.5 * lo  # no overflow near the largest floats
    return f"{mid:.10g} ± {rad:.2g}"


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
    return (f"{len(result.solutions)} solution cluster(s), {cert} certified, "
            f"{len(result.unfinished)} unfinished; status {_status(result)}; "
            f"{s['boxes_processed']} boxes processed, {s['bisections']} bisections, "
            f"{s['seconds']:.3g} s")


def solve_table(model, result: SolveResult) -> str:
    """One row per solution cluster: its boxes, certification, and every variable."""
    out = [f"model {model.name} ({model.kind}), {len(result.variables)} unknowns, "
           f"bisection {'on' if result.bisect else 'off'}, epsilon {result.epsilon:g}"]
    if result.solutions:
        header = ["#", "boxes", "certified"] + list(result.variables)
        rows = [[str(k + 1), str(c.boxes), "yes" if c.certified else "no"]
                + [_interval(a, b) for a, b in zip(c.lo, c.hi)]
                for k, c in enumerate(result.solutions)]
        out.append(_table(header, rows))
    else:
        out.append("no solution" + ("" if result.unfinished else ": every box was discarded"))
    if model.describe is not None and result.solutions:
        out += model.describe(result)
    if result.unfinished:
        out.append(f"{len(result.unfinished)} box(es) left unfinished by a limit; "
                   "a solution may lie in them (see --json)")
    out.append(_summary(result))
    return "\n".join(out)


def compare_table(model, runs: list[SolveResult]) -> str:
    """The runs without and with bisection, side by side."""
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
        vrows.append([name] + [_interval(c.lo[j], c.hi[j]) for c in columns])
    if columns:
        out.append(_table(vheader, vrows))
    return "\n".join(out)


def _short_numbers(expr):
    """``expr`` with its floats shown to double precision (the store keeps 40 digits,
    the exact binary value of each constant: 0.7 is 0.69999999999999995559…)."""
    import sympy as sp

    return expr.xreplace({f: sp.Float(float(f), 15) for f in expr.atoms(sp.Float)})


def equations_listing(model) -> str:
    """The unknowns with their ranges, then every equation ``expr = 0`` and inequality ``expr <= 0``."""
    store = model.store
    inequalities = len(store.inequalities())
    count = f"{len(store.equations) - inequalities} equations ({len(store.primary_equations())} primary)"
    if inequalities:
        count += f", {inequalities} inequalit{'y' if inequalities == 1 else 'ies'}"
    out = [f"model {model.name} ({model.kind}): {len(store.variables)} unknowns, {count}", "", "unknowns:"]
    for v in store.variables:
        out.append(f"  {v.name} in [{v.lo:.10g}, {v.hi:.10g}]")
    out += ["", "equations (expr = 0)" + (" and inequalities (expr <= 0):" if inequalities else ":")]
    for e in store.equations:
        tag = "" if e.primary or e.is_inequality else "  [pruning only]"
        out.append(f"  {e.name}: {_short_numbers(e.expr)} {e.relation} 0{tag}")
    if store.contractors:
        out += ["", f"plus {len(store.contractors)} dedicated contractor(s)"]
    return "\n".join(out)
