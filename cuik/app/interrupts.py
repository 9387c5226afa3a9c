"""Ctrl-C (SIGINT) for the ``cuik`` command: delivered where it is safe, never lost,
never turned into a crash or into a wrong exit status.

Python's own SIGINT handler raises :class:`KeyboardInterrupt` at the next bytecode
of the main thread, wherever that is. Three places of a ``cuik`` run are bad ones,
all found by the adversarial tests of ``tests/app/test_signals.py``:

- **inside llvmlite** (numba's code generator and its on-disk cache), in a
  ``ctypes`` callback or a ``__del__``: Python reports the exception as
  "Exception ignored in ..." with a traceback and goes on, and the Ctrl-C is lost;
  raised halfway through llvmlite's set-up it has ended a run with a segmentation
  fault at exit;
- **inside code run by** ``exec`` **of a string** (libraries generate code this way
  while they are imported): CPython 3.11 then sets a flag
  (``_Py_UnhandledKeyboardInterrupt``) that is never cleared, even when the
  exception is caught, and at exit the process kills itself with SIGINT: the
  output already written, the exit status -2 instead of 3.

:func:`install` replaces the handler by :func:`handler`, which defers a Ctrl-C that
lands while llvmlite is on the main thread's stack: a watcher thread delivers it
again (:func:`signal.pthread_kill`) as soon as llvmlite has returned. A
KeyboardInterrupt swallowed anywhere else as "Exception ignored" (a ``__del__`` or
a callback of another library) is caught by :func:`unraisable` and delivered again
the same way.
:func:`clear_stale_flag` clears CPython's flag once the command's status is known.
Only the console script calls them: a library user's process keeps its own handler.
"""

from __future__ import annotations

import signal
import sys
import threading
import time

#: the packages in which a KeyboardInterrupt is swallowed or leaves a broken state
UNSAFE = ("llvmlite",)
#: how often the watcher looks whether the main thread has left them (seconds)
POLL = 0.01

#: a deferred interrupt is sent again every RESEND_AFTER seconds, RESENDS times at most,
#: until it is handled; a repeat within REPEAT_WINDOW of its KeyboardInterrupt is dropped
RESEND_AFTER = 0.05
RESENDS = 40
REPEAT_WINDOW = 0.5

_pending = threading.Event()
_sent = threading.Event()
_last_raise = [-1e9]
_raised = threading.Event()
_lock = threading.Lock()
_watcher: list[threading.Thread] = []
_previous_hook = [sys.unraisablehook]


def in_unsafe_code(frame) -> bool:
    """True when a frame of :data:`UNSAFE` is on the stack that ends at ``frame``.

    Examples
    --------
    >>> import sys
    >>> in_unsafe_code(sys._getframe())
    False
    """
    while frame is not None:
        name = frame.f_globals.get("__name__") or ""
        if name.partition(".")[0] in UNSAFE:
            return True
        frame = frame.f_back
    return False


def handler(signum, frame):
    """The SIGINT handler: :class:`KeyboardInterrupt`, unless the main thread is in
    :data:`UNSAFE` code; then the interrupt waits for it to return (see the module).

    A repeat of a deferred interrupt (:func:`_watch` sends it again until it is
    handled) that comes within :data:`REPEAT_WINDOW` of its KeyboardInterrupt is
    the same Ctrl-C, and is ignored.
    """
    if in_unsafe_code(frame):
        _defer()
        return
    if not _sent.is_set() and time.monotonic() - _last_raise[0] < REPEAT_WINDOW:
        return
    _sent.clear()
    _raised.set()
    _last_raise[0] = time.monotonic()
    raise KeyboardInterrupt


def interrupted() -> bool:
    """True once :func:`handler` has raised a KeyboardInterrupt in this process."""
    return _raised.is_set()


def _defer() -> None:
    """Deliver the interrupt again later, from the watcher thread (started once)."""
    _pending.set()
    with _lock:
        if not _watcher:
            thread = threading.Thread(target=_watch, name="cuik-sigint", daemon=True)
            _watcher.append(thread)
            thread.start()


def _watch() -> None:
    """For ever: once an interrupt is pending and the main thread is out of unsafe
    code, send it SIGINT again."""
    main = threading.main_thread().ident
    while True:
        _pending.wait()
        time.sleep(POLL)
        frame = sys._current_frames().get(main)
        if frame is None:
            return                      # the main thread has ended: nothing to interrupt
        if not in_unsafe_code(frame):
            _pending.clear()
            _sent.set()
            # a signal that lands just before the main thread enters a blocking call
            # (a sleep, a wait on workers) is only handled once the call returns:
            # send it again until the handler has run
            for _ in range(RESENDS):
                _send(main)
                time.sleep(RESEND_AFTER)
                if not _sent.is_set() or _pending.is_set():
                    break


def _send(main: int) -> None:
    # a real signal, not _thread.interrupt_main(): it also ends a blocking call;
    # :func:`handler` runs again and may defer again
    if hasattr(signal, "pthread_kill"):
        signal.pthread_kill(main, signal.SIGINT)
    else:                       # no POSIX threads' signals (Windows)
        import _thread
        _thread.interrupt_main()


def unraisable(hook_args) -> None:
    """``sys.unraisablehook``: a KeyboardInterrupt that Python could not raise (it came
    in a ``__del__``, a callback from C, a weakref callback) is not printed as
    "Exception ignored" and lost, but delivered again; anything else goes to the
    previous hook."""
    if isinstance(hook_args.exc_value, KeyboardInterrupt) or (
            hook_args.exc_type is not None and issubclass(hook_args.exc_type, KeyboardInterrupt)):
        _defer()
        return
    _previous_hook[0](hook_args)


def install() -> None:
    """Make :func:`handler` the SIGINT handler (the main thread only; a no-op elsewhere,
    and where SIGINT is ignored, as in a background job)."""
    if threading.current_thread() is not threading.main_thread():
        return
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        return
    signal.signal(signal.SIGINT, handler)
    if sys.unraisablehook is not unraisable:
        _previous_hook[0] = sys.unraisablehook
        sys.unraisablehook = unraisable


def clear_stale_flag() -> bool:
    """Clear CPython's ``_Py_UnhandledKeyboardInterrupt`` (see the module): the
    command has handled every interrupt, and its exit status says so.

    Returns False where the flag is not visible (another interpreter or version,
    where it may live in a private structure): the caller then ends the process
    with :func:`os._exit` if an interrupt was raised.
    """
    try:
        import ctypes

        flag = ctypes.c_int.in_dll(ctypes.pythonapi, "_Py_UnhandledKeyboardInterrupt")
    except (ImportError, AttributeError, ValueError, OSError):
        return False
    flag.value = 0
    return True
