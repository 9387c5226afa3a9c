"""``python -m cuik`` and the ``cuik`` console script.

A Ctrl-C while the command's modules are still being imported ends it as an
interrupted run (exit 3), not with a traceback; once the output is written, a
late Ctrl-C no longer changes the exit status. Where a Ctrl-C is delivered, and
why some places must wait, is :mod:`cuik.app.interrupts`.
"""

import time

#: when the command started, before any of cuik is imported: ``--timeout`` bounds the
#: whole command, its imports included (a large model's start is seconds on a loaded
#: machine), so the command's clock starts here (:func:`cuik.app.cli.main`)
STARTED = time.perf_counter()

import os  # noqa: E402
import signal  # noqa: E402
import sys  # noqa: E402


def main(argv=None, started=None) -> int:
    """Run the ``cuik`` command; returns its exit status (``started``: when the command's
    clock started, ``time.perf_counter()``; default now)."""
    try:
        from cuik.app.cli import main as run
    except KeyboardInterrupt:
        print("cuik: interrupted", file=sys.stderr)
        return 3
    return run(argv, started=started)


def script() -> None:
    """The console script: :func:`main`, then exit with its status.

    A Ctrl-C that lands as the command returns (its output written) would otherwise
    escape as a KeyboardInterrupt and end the process by the signal: it means
    "interrupted" (3), or, once the command has returned, changes nothing.
    """
    status, interrupts = 3, None
    # numpy's OpenBLAS starts a thread per core as numpy is imported, and those threads
    # spin: 0.08 s of CPU on every command (0.23 -> 0.15 s user for a one-box Minibex
    # solve, the same wall time). The command's linear algebra is on matrices of a few
    # rows (the search runs in the compiled engine), so one thread loses nothing; a
    # user's own setting wins. Dask's workers, started from here, inherit it.
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
    try:
        try:
            from cuik.app import interrupts
            interrupts.install()
            status = main(started=STARTED)
        finally:
            signal.signal(signal.SIGINT, signal.SIG_IGN)  # output written: the exit status is the command's
    except KeyboardInterrupt:
        pass
    # every interrupt has been handled: the status says so, not a stale flag of CPython's
    if interrupts is not None:
        interrupts.clear_stale_flag()
    # and the process ends now: the output is written, every file the command wrote is
    # closed (a Dask cluster it opened is closed by the solve), and tearing the
    # interpreter down object by object takes seconds after a large model (1.6 s after a
    # 1,000-unknown Minibex file), which the --timeout would not bound
    try:
        sys.stdout.flush()
    except (BrokenPipeError, ValueError):
        pass
    try:
        sys.stderr.flush()
    except (BrokenPipeError, ValueError):
        pass
    os._exit(status)


if __name__ == "__main__":
    script()
