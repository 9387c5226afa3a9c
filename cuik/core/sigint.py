"""Holding Ctrl-C (SIGINT) back while results are assembled or written.

A KeyboardInterrupt that lands while the boxes found are being put together
(clusters, the result, the JSON document) would end the command with nothing
written: every box lost. :class:`sigint_held` blocks SIGINT for such a stretch
and tells, at its end, whether one came; the caller reports the run as
interrupted, with everything it found.
"""

from __future__ import annotations


class sigint_held:
    """A context that holds Ctrl-C (SIGINT) back while boxes are assembled or
    written, so that they are never lost half-made; a SIGINT that came meanwhile
    is consumed on exit and ``interrupted`` is True.

    Where SIGINT cannot be blocked (not the main thread, no ``pthread_sigmask``)
    it is a no-op and a Ctrl-C raises :class:`KeyboardInterrupt` as usual.

    Examples
    --------
    >>> with sigint_held() as held:
    ...     pass
    >>> held.interrupted
    False
    """

    def __init__(self):
        self.interrupted = False
        self._mask = None

    def __enter__(self):
        import signal
        import threading
        if hasattr(signal, "pthread_sigmask") and threading.current_thread() is threading.main_thread():
            self._mask = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        return self

    def __exit__(self, *exc):
        import signal
        if self._mask is not None:
            if signal.SIGINT in signal.sigpending():
                signal.sigwait({signal.SIGINT})   # consume it while still blocked
                self.interrupted = True
            signal.pthread_sigmask(signal.SIG_SETMASK, self._mask)
        return False
