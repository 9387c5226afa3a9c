"""``cuik plan MODEL --from A --to B``: a certified path between two configurations of a
mechanism, or a proof that none exists (:mod:`mechanisms.plan`, :mod:`mechanisms.surface`).

``--from`` and ``--to`` are joint values ``NAME=VALUE,...``. The first ``d`` joints
named (``d`` the degrees of freedom) are held at their values and the loop is solved
for the others (:class:`cuik.Solver`); among the configurations found, the one nearest
to the other values given is taken (an error lists them when they are several and
nothing else tells them apart). Then the model is solved with certified manifold
boxes and, for one dof, the curve traced (:func:`mechanisms.trace.trace`) and
:func:`mechanisms.plan.plan` answers; for ``d ≥ 2`` the boxes' adjacency graph gives
the path (:func:`mechanisms.surface.plan_surface`), the solve starting from the box of
the ``--limits``.

Output: a table (or ``--json``: the verdict, the path's configurations by joint, its
largest loop residual), ``--animate FILE.gif|.html|.mp4`` (the mechanism moving along
the path, :mod:`mechanisms.animate`: a planar mechanism, or a spatial linkage in 3-D).
Exit status 0 with a path, 1 when no path is proved, 3 when undecided or cut short (a
timeout), 2 on bad input.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys

from cuik.core.errors import CuikInputError
from cuik.core.sigint import sigint_held


def configure(parser: argparse.ArgumentParser) -> None:
    """The flags of ``cuik plan``."""
    from cuik.app.arguments import add_solving_flags

    parser.add_argument("model", help="a mechanism with one or more degrees of freedom")
    add_solving_flags(parser)
    parser.add_argument("--from", dest="start", required=True, metavar="J=V,...",
                        help="the start configuration: joint values (the first d are held, d the degrees of "
                             "freedom; the others choose)")
    parser.add_argument("--to", dest="goal", required=True, metavar="J=V,...", help="the goal configuration")
    parser.add_argument("--avoid-singular", action="store_true",
                        help="no singular point on the path (nor a turning point of --inputs)")
    parser.add_argument("--inputs", metavar="J,...",
                        help="input joints: their turning points are singular too (d >= 2: d joints, "
                             "det J_-inputs = 0 is)")
    parser.add_argument("--animate", metavar="FILE", help="the mechanism moving along the path (.gif, .html, .mp4)")
    parser.add_argument("--limits", metavar="J=LO:HI,...",
                        help="joint limits narrower than the model's ranges (the path stays inside them)")
    parser.add_argument("--step", type=float, default=0.05,
                        help="the trace's largest step (d >= 2: of the path's parameters; default 0.05)")


def parse_values(text: str, names: list[str], flag: str) -> list[tuple[int, float]]:
    """``NAME=VALUE,...`` as ``[(column, value)]``, in the order written.

    Examples
    --------
    >>> parse_values("O2=0.5, B=-1", ["O2", "A", "B", "O4"], "--from")
    [(0, 0.5), (2, -1.0)]
    """
    out = []
    for part in [p.strip() for p in text.split(",") if p.strip()]:
        name, sep, value = part.partition("=")
        name = name.strip()
        try:
            v = float(value)
        except ValueError:
            v = math.nan
        if not sep or not math.isfinite(v):
            raise CuikInputError(f"expected NAME=VALUE,..., got {text!r}", field=flag)
        if name not in names:
            raise CuikInputError(f"no joint {name!r} (the unknowns are {', '.join(names)})", field=flag)
        if any(c == names.index(name) for c, _ in out):
            raise CuikInputError(f"{name} given twice", field=flag)
        out.append((names.index(name), v))
    if not out:
        raise CuikInputError("expected NAME=VALUE,...: no joint given", field=flag)
    return out


def parse_limits(text: str, store) -> dict:
    """``J=LO:HI,...`` as ``{column: (lo, hi)}``, each inside the joint's range.

    Examples
    --------
    >>> from cuik import ConstraintStore
    >>> s = ConstraintStore()
    >>> _ = s.add_variable("a", -3, 3), s.add_variable("b", -3, 3)
    >>> parse_limits("b=-1:0.5", s)
    {1: (-1.0, 0.5)}
    """
    names = store.names
    out = {}
    for part in [p.strip() for p in text.split(",") if p.strip()]:
        name, sep, rng = part.partition("=")
        lo_s, sep2, hi_s = rng.partition(":")
        try:
            lo, hi = float(lo_s), float(hi_s)
        except ValueError:
            lo = hi = math.nan
        if not (sep and sep2 and math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise CuikInputError(f"expected J=LO:HI with LO < HI, got {part!r}", field="--limits")
        name = name.strip()
        if name not in names:
            raise CuikInputError(f"no joint {name!r} (the unknowns are {', '.join(names)})", field="--limits")
        v = store.variables[names.index(name)]
        if hi <= v.lo or lo >= v.hi:
            raise CuikInputError(f"{name}: [{lo:g}, {hi:g}] misses its range [{v.lo:g}, {v.hi:g}]",
                                 field="--limits")
        out[names.index(name)] = (lo, hi)
    return out


def configuration(store, values, flag: str, options=None, *, held: int = 1, box=None):
    """The configuration with the first ``held`` joints of ``values`` held, nearest to the
    other values, inside ``box`` (the joint limits; default the store's ranges)."""
    import numpy as np

    from cuik.core.solver import Solver

    lo, hi = (np.array(a, dtype=float) for a in (box if box is not None else store.initial_box()))
    lim_lo, lim_hi = lo.copy(), hi.copy()
    names = store.names
    if len(values) < held:
        raise CuikInputError(f"a mechanism with {held} degrees of freedom: give at least {held} joint values "
                             f"(the first {held} are held)", field=flag)
    for k, v in values[:held]:
        var = store.variables[k]
        vv = v
        if var.periodic:
            vv = var.lo + math.fmod(v - var.lo, 2 * math.pi) % (2 * math.pi)
            if box is not None and not lo[k] <= vv <= hi[k]:      # a limit of a whole turn: its own frame
                vv = lo[k] + math.fmod(v - lo[k], 2 * math.pi) % (2 * math.pi)
        if not lo[k] <= vv <= hi[k]:
            raise CuikInputError(f"{names[k]} = {v:g} is outside its range [{lo[k]:g}, {hi[k]:g}]", field=flag)
        lo[k] = hi[k] = vv
    heldcols = [k for k, _ in values[:held]]
    held_text = ", ".join(f"{names[k]} = {v:g}" for k, v in values[:held])
    opts = dataclasses.replace(options, manifold=False, timeout=None) if options is not None else None
    result = Solver(store, opts).solve(initial=(lo, hi)) if opts is not None else Solver(store).solve(
        initial=(lo, hi))
    points = [_polish(store, 0.5 * (np.asarray(c.lo) + np.asarray(c.hi)), heldcols) for c in result.solutions]
    points = [p for p in points if p is not None]
    if not points:
        raise CuikInputError(f"no configuration has {held_text} (the loop cannot close there, "
                             "inside the ranges and limits)", field=flag)
    if len(values) == held and len(points) > 1:
        listed = "; ".join(", ".join(f"{n} = {x:.4g}" for n, x in zip(names, _wrap(store, p))) for p in points)
        raise CuikInputError(f"{len(points)} configurations have {held_text} ({listed}): "
                             "give another joint to choose", field=flag)

    def miss(p):
        return max((abs(math.remainder(p[c] - w, 2 * math.pi)) if store.variables[c].periodic else abs(p[c] - w))
                   for c, w in values[held:]) if len(values) > held else 0.0

    best = min(points, key=miss)
    for j, var in enumerate(store.variables):   # inside every limit, not only the held joints'
        x = best[j]
        if var.periodic:
            if box is None:
                continue
            x = lim_lo[j] + math.fmod(x - lim_lo[j] + 1e-12, 2 * math.pi) % (2 * math.pi) - 1e-12
        if not lim_lo[j] - 1e-12 <= x <= lim_hi[j] + 1e-12:
            raise CuikInputError(f"the configuration has {names[j]} = {best[j]:.6g}, outside its limits "
                                 f"[{lim_lo[j]:g}, {lim_hi[j]:g}]", field=flag)
    return best


def _wrap(store, x):
    return [math.remainder(v, 2 * math.pi) if var.periodic else v for v, var in zip(x, store.variables)]


def _polish(store, x, held):
    """Newton on the loop with the joints ``held`` (a column or a list) fixed, from ``x``; None
    if it does not converge."""
    import numpy as np
    import sympy as sp

    store = store.as_sympy()  # an equations or Minibex model holds the engine's own expressions
    eqs = [e.expr for e in store.primary_equations()]
    f = sp.lambdify(store.symbols, eqs, "math")
    J = sp.lambdify(store.symbols, sp.Matrix(eqs).jacobian(store.symbols).tolist(), "math")
    y = np.array(x, dtype=float)
    held = {held} if isinstance(held, int) else set(held)
    free = [j for j in range(len(y)) if j not in held]
    for _ in range(30):
        F = np.array(f(*y), dtype=float)
        if np.max(np.abs(F)) < 1e-15:
            break
        A = np.array(J(*y), dtype=float)[:, free]
        try:
            d = np.linalg.lstsq(A, F, rcond=None)[0]
        except np.linalg.LinAlgError:
            return None
        y[free] -= d
    return y if np.max(np.abs(np.array(f(*y), dtype=float))) < 1e-12 else None


def run(args) -> int:
    """``cuik plan``: solve, trace, plan; table or JSON; the animation; the exit status."""

    from cuik.app.cli import command_timeout, remaining, solver_options
    from cuik.app.loading import load_model
    from cuik.core.solver import Solver

    from .animate import check_animation_path
    from .plan import plan
    from .trace import MIN_STEP, StepError, check_step, trace

    if args.animate:
        check_animation_path(args.animate)
    if not (args.step >= MIN_STEP and math.isfinite(args.step)):
        raise CuikInputError(f"{args.step:g} is below {MIN_STEP:g}, the smallest step the trace tries",
                             field="--step")
    model = load_model(args.model, solvable=True)
    store = model.store
    n, m = len(store.variables), len(store.primary_equations())
    if n - m < 1:
        raise CuikInputError(f"cuik plan moves mechanisms with degrees of freedom: {m} equations in {n} unknowns "
                             f"leave {n - m}", file=args.model)
    if n - m > 1:
        return _run_surface(args, model, n - m)
    names = store.names
    if args.limits:
        from .plan import limited_store

        store = limited_store(store, parse_limits(args.limits, store))
    start_values = parse_values(args.start, names, "--from")
    goal_values = parse_values(args.goal, names, "--to")
    inputs = [] if not args.inputs else [c for c, _ in parse_values(
        ",".join(f"{p.strip()}=0" for p in args.inputs.split(",")), names, "--inputs")]
    mech = _mechanism(args, model)
    opts = solver_options(args, model)
    start = configuration(store, start_values, "--from", opts)
    goal = configuration(store, goal_values, "--to", opts)
    result = Solver(store, dataclasses.replace(opts, manifold=True)).solve()
    try:
        check_step(store, result, args.step)
    except StepError as exc:
        raise CuikInputError(str(exc), file=args.model, field="--step") from None
    timeout = None if opts.timeout is None else max(remaining(command_timeout(args, model), args), 0.5)
    curve = trace(store, result, max_step=args.step, timeout=timeout)
    p = plan(store, result, curve, start, goal, avoid_singular=args.avoid_singular, inputs=inputs)
    return _report(args, model, mech, p, start, goal, result)


def _run_surface(args, model, d: int) -> int:
    """``cuik plan`` on a mechanism with ``d ≥ 2`` degrees of freedom (:mod:`mechanisms.surface`)."""
    import numpy as np

    from cuik.app.cli import solver_options
    from cuik.core.solver import Solver

    from .surface import plan_surface

    store = model.store
    names = store.names
    lo, hi = (np.array(a, dtype=float) for a in store.initial_box())
    for j, (a, b) in (parse_limits(args.limits, store) if args.limits else {}).items():
        lo[j], hi[j] = max(a, lo[j]), min(b, hi[j])
    start_values = parse_values(args.start, names, "--from")
    goal_values = parse_values(args.goal, names, "--to")
    inputs = [] if not args.inputs else [c for c, _ in parse_values(
        ",".join(f"{p.strip()}=0" for p in args.inputs.split(",")), names, "--inputs")]
    if inputs and len(inputs) != d:
        raise CuikInputError(f"a mechanism with {d} degrees of freedom has {d} inputs, got {len(inputs)}",
                             field="--inputs")
    mech = _mechanism(args, model)
    opts = solver_options(args, model)
    start = configuration(store, start_values, "--from", opts, held=d, box=(lo, hi))
    goal = configuration(store, goal_values, "--to", opts, held=d, box=(lo, hi))
    result = Solver(store, dataclasses.replace(opts, manifold=True)).solve(initial=(lo, hi))
    p = plan_surface(store, result, start, goal, limits=(lo, hi), avoid_singular=args.avoid_singular,
                     inputs=inputs, step=args.step)
    return _report(args, model, mech, p, start, goal, result)


def _mechanism(args, model):
    """The model's mechanism (None for a model without one), refused at once where
    ``--animate`` asks for a drawing it cannot make."""
    from .animate import drawable

    mech = model.extra.get("mechanism")
    if args.animate and not drawable(mech):
        raise CuikInputError("--animate draws planar mechanisms and spatial linkages (a linkage model)",
                             field="--animate")
    return mech


def _report(args, model, mech, p, start, goal, result) -> int:
    """Write a plan (table or JSON, with the loop residual of its configurations where the
    model has a mechanism), animate it on request, and return the exit status: 0 a
    path, 1 a proof that there is none, 3 undecided (or the animation stopped by the limit:
    :func:`cuik.app.deadline.draw_within`)."""
    from cuik.app.cli import command_timeout
    from cuik.app.deadline import draw_within
    from cuik.app.exit_codes import EXIT_INFEASIBLE, EXIT_LIMIT, EXIT_OK

    from .animate import animate

    residual = max((mech.loop_residual(x) for x in p.points), default=0.0) if mech is not None else None
    with sigint_held():
        if args.json:
            print(json.dumps(plan_json(model, p, start, goal, residual, result)))
        else:
            print(plan_table(model, p, start, goal, residual, result))
        sys.stdout.flush()
    if args.animate and p.verdict == "path":   # after the output, within the --timeout too
        title = f"{model.name}: a certified path"
        if not draw_within(args.animate, lambda: animate(mech, p.points, args.animate, title=title),
                           args.started, command_timeout(args, model)):
            return EXIT_LIMIT
        if not args.json:
            print(f"animation written to {args.animate}")
    if p.verdict == "path":
        return EXIT_OK
    if p.verdict == "no-path":
        return EXIT_INFEASIBLE
    return EXIT_LIMIT


def plan_json(model, p, start, goal, residual, result) -> dict:
    """The ``cuik plan --json`` document."""
    from cuik.app.jsonio import box_to_lists

    names = model.store.names
    return {"model": model.name, "verdict": p.verdict, "reason": p.reason, "variables": list(names),
            "from": _wrap(model.store, start), "to": _wrap(model.store, goal),
            "path": p.points.tolist(), "singular": p.singular,
            "boxes": [None if b is None else box_to_lists(*b) for b in p.boxes],
            "components": [sorted(p.components[0]), sorted(p.components[1])],
            "max_loop_residual": residual, "solve": {"status": result.status.value, **result.stats},
            "stats": p.stats}


def plan_table(model, p, start, goal, residual, result) -> str:
    """The verdict and the path, in lines of text."""
    names = model.store.names

    def at(x):
        return ", ".join(f"{nm} = {v:.6g}" for nm, v in zip(names, _wrap(model.store, x)))

    out = [f"model {model.name} ({model.kind}): from {at(start)}", f"{' ' * (len(model.name) + 10)}to   {at(goal)}",
           f"{p.verdict}: {p.reason}"]
    if p.verdict == "path":
        out.append(f"{len(p.points)} configurations, {len(p.boxes)} steps"
                   + (f", through singular points at steps {', '.join(str(i) for i in p.singular)}"
                      if p.singular else "")
                   + (f"; largest loop residual {residual:.2g}" if residual is not None else ""))
    out.append(f"solve {result.status.value}, {len(result.manifold)} certified manifold boxes, "
               f"{len(result.solutions)} components"
               + (f"; {p.stats['nodes']} boxes in the graph, {p.stats['edges']} proved joins"
                  if "edges" in p.stats else ""))
    return "\n".join(out)
