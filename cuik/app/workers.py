"""``cuik solve --workers N`` and ``--scheduler ADDRESS``: the solve on a Dask cluster.

Without either flag nothing here runs and Dask is never imported. With one, the
solve is a :class:`~cuik.core.distributed.DistributedSolver` (``docs/distributed.md``);
a missing ``dask[distributed]`` or an unreachable scheduler is a one-line error
(exit 2).
"""

from __future__ import annotations

from cuik.core.errors import CuikInputError


def wants_workers(args) -> bool:
    """True when the command line asked for a cluster."""
    return getattr(args, "workers", None) is not None or getattr(args, "scheduler", None) is not None


def distributed_solver(solver, args):
    """The :class:`~cuik.core.distributed.DistributedSolver` of the flags, on ``solver``'s store and options.

    Raises
    ------
    CuikInputError
        Both flags given, or Dask's distributed scheduler not installed.
    """
    flag = "--workers" if args.workers is not None else "--scheduler"
    if args.workers is not None and args.scheduler is not None:
        raise CuikInputError("give --workers N (a local cluster) or --scheduler ADDRESS (a running one), not both",
                             field="--scheduler")
    from cuik.core.distributed import DistributedSolver, check_address, require_distributed

    try:
        require_distributed()
        scheduler = None if args.scheduler is None else check_address(args.scheduler)
    except CuikInputError as exc:
        raise CuikInputError(exc.message, field=flag) from None
    return DistributedSolver(solver.store, solver.options, workers=args.workers, scheduler=scheduler)
