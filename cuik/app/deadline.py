"""The command's ``--timeout`` outside the solver's own clock: reading and compiling a model.

The solver looks at the clock between batches of boxes; nothing looks at it while
a model is parsed (a 1 MB equation takes seconds) or compiled into tapes and
derivatives. :func:`alarm` arms a timer that raises :class:`Deadline` in the main
thread when the time is up, so that ``cuik solve --timeout T`` stops there too,
with the limit status (exit 3) and the initial box reported as unfinished
(:func:`stopped_result`): nothing is dropped, and nothing was solved.

A picture or an animation drawn after a command's output (``--plot``, ``--animate``)
is bounded the same way, by :func:`draw_within`, the one place every command draws
through: a drawing the limit (or Ctrl-C) stops leaves no new file, a one-line note,
and the command ends with the limit status, what it printed before kept.

The timer is ``SIGALRM`` (POSIX, main thread only); elsewhere :func:`alarm` does nothing
and the command keeps going to the solver's own checks.
"""

from __future__ import annotations

import signal
import sys
import threading
import time
from contextlib import contextmanager

from cuik.core.errors import Deadline  # noqa: F401 (this module's name for it, as before)

#: how long past its timeout a command may run before the alarm stops it: half of
#: the promise, a command of T seconds ends by T + max(1 s, 5 %); the other half is
#: for the output (the solver's end keeps to the same half: FINISH_GRACE)
GRACE = 0.5
GRACE_RATIO = 0.025

#: a timeout longer than this (about three years) arms no timer (the system's timer
#: cannot hold ``--timeout 1e22``): the solver's own clock is the only one
MAX_DELAY = 1e8

#: when an alarm's exception is lost (raised in a finaliser), the next one comes this much later
AGAIN = 0.1


def hard_limit(timeout: float) -> float:
    """The seconds after which the alarm ends a command of ``timeout`` seconds.

    Examples
    --------
    >>> hard_limit(5.0), hard_limit(100.0)
    (5.5, 102.5)
    """
    return timeout + max(GRACE, GRACE_RATIO * timeout)


@contextmanager
def alarm(at: float | None):
    """Raise :class:`Deadline` when ``time.perf_counter()`` reaches ``at`` (None: never),
    while the block runs; the previous ``SIGALRM`` handler comes back after it.

    Examples
    --------
    >>> import time
    >>> try:
    ...     with alarm(time.perf_counter() + 0.05):
    ...         time.sleep(5)
    ... except Deadline:
    ...     print("stopped")
    stopped
    """
    delay = None if at is None else max(at - time.perf_counter(), 1e-3)
    if (delay is None or delay > MAX_DELAY or not hasattr(signal, "setitimer")
            or threading.current_thread() is not threading.main_thread()):
        yield
        return

    def ring(signum, frame):
        # a handler runs wherever the interpreter is: in a finaliser or a weakref callback
        # (numba has some) the exception is lost, so ring again shortly until one lands
        signal.setitimer(signal.ITIMER_REAL, AGAIN)
        raise Deadline()

    def unraisable(hook_args):  # a Deadline lost in a finaliser: not a traceback on stderr
        if not isinstance(hook_args.exc_value, Deadline):
            previous_hook(hook_args)

    previous_hook = sys.unraisablehook
    previous = signal.signal(signal.SIGALRM, ring)
    sys.unraisablehook = unraisable
    try:
        signal.setitimer(signal.ITIMER_REAL, delay)
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        sys.unraisablehook = previous_hook


def draw_within(file, draw, started: float, timeout: float | None) -> bool:
    """Call ``draw()``, which writes ``file``, within the command's limit: the alarm
    ends it at ``started + hard_limit(timeout)`` (``started`` the command's
    :func:`time.perf_counter` start, ``timeout`` its timeout in seconds, None: no limit).

    Returns False when the limit came first (or Ctrl-C): a one-line note on stderr
    names the file, and a file the drawing had begun is removed (one that was there
    before is left as it was, or as far as the drawing got); the caller then ends
    with the limit status (exit 3), what it printed before staying printed. A drawing
    the time is already up for is not begun. True when ``draw()`` returned.

    Examples
    --------
    >>> import os, tempfile, time
    >>> def slow():
    ...     with open(path, "w") as f:
    ...         print("half a picture", file=f, flush=True)
    ...         time.sleep(5)
    >>> path = os.path.join(tempfile.mkdtemp(), "p.png")
    >>> draw_within(path, slow, time.perf_counter(), 0.01)
    False
    >>> os.path.exists(path)
    False
    """
    from pathlib import Path

    at = None if timeout is None else started + hard_limit(timeout)
    if at is not None and time.perf_counter() >= at:
        print(f"cuik: note: {file}: the timeout came before it was drawn: not written", file=sys.stderr)
        return False
    path = Path(file)
    existed = path.exists()
    try:
        with alarm(at):
            draw()
    except (Deadline, KeyboardInterrupt) as exc:
        if not existed:
            path.unlink(missing_ok=True)
        why = "the timeout came" if isinstance(exc, Deadline) else "interrupted"
        print(f"cuik: note: {file}: {why} while it was drawn: not written", file=sys.stderr)
        return False
    return True


def stopped_result(store, options, seconds: float = 0.0, status=None):
    """The result of a solve that a timeout stopped before it began, ``seconds`` into the
    command: status :attr:`~cuik.core.result.Status.TIME_LIMIT` (or ``status``), no
    solution, the initial box unfinished."""
    from cuik.core.result import SolveResult, Status

    lo, hi = store.initial_box()
    unfinished = [(lo, hi)] if len(lo) else []
    stats = {"boxes_processed": 0, "bisections": 0, "empty_boxes": 0, "solution_boxes": 0,
             "certified_boxes": 0, "seconds": round(seconds, 6)}
    return SolveResult(status or Status.TIME_LIMIT, store.names, [], unfinished, stats, options.bisect,
                       options.epsilon)
