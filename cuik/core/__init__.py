"""The engine core: intervals, expressions and tapes, the store, contractors, propagation, the solver.

Imports nothing above it (no kinematics, no application, no front end)::

    errors      the exception hierarchy
    interval    rigorous interval arithmetic over numpy arrays, rounded outward
    parse       equation strings to sympy, without eval
    tape        sympy expressions to flat tapes of interval operations
    store       ConstraintStore: variables, equations, contractors
    hc4         HC4 forward-backward contractor
    newton      interval Newton: Krawczyk, Hansen-Sengupta
    propagate   agenda-based propagation to a fixpoint
    cid         CID shaving
    bisection   which variable to split, and where
    clusters    solution boxes grouped, hulls certified
    polish      stronger contraction of uncertified solution boxes
    result      Status, Cluster, SolveResult
    solver      SolverOptions, Solver: branch-and-prune
    kernel      the compiled engine's Python side: tapes as data, run by cuik.core._engine (kernel_ops)
    xtaylor     the X-Taylor linear relaxation, LPs with safe bounds
    quadratic_relaxation  Cuik's linear relaxation of quadratic systems (--relax)
    inequality  proofs of the inequalities on a box
    manifold    boxes proved crossed by a solution manifold
    identities  equations that hold everywhere (sin² + cos² = 1), found and set aside
    distributed the branch-and-prune on a Dask cluster
    sigint      Ctrl-C held back while results are put together
"""
