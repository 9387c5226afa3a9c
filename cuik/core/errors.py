"""The exception hierarchy of cuik, in one place.

Every error a user can cause by a bad file or flag is a :class:`CuikInputError`;
the command line prints its one-line message and exits with status 2.
"""

from __future__ import annotations


class CuikError(Exception):
    """Base class of every error raised on purpose by cuik."""


class CuikInputError(CuikError):
    """Bad input: a model file, a field in it, or a command-line flag.

    Parameters
    ----------
    message : str
        What is wrong, in one line.
    file : str, optional
        The file at fault (as the user named it).
    field : str, optional
        The field at fault, dotted (``joints[2].bodies``), or ``line N``.

    Examples
    --------
    >>> str(CuikInputError("empty range [3, 1]", file="m.toml", field="variables.x"))
    'm.toml: variables.x: empty range [3, 1]'
    """

    def __init__(self, message: str, *, file: str | None = None, field: str | None = None):
        self.message = " ".join(str(message).split())  # always one line
        self.file = file
        self.field = field
        super().__init__(str(self))

    def __str__(self) -> str:
        parts = [p for p in (self.file, self.field) if p]
        return ": ".join(parts + [self.message])


class ModelError(CuikInputError):
    """A model file that cannot be read or does not follow its format."""


class ExpressionError(CuikInputError):
    """An equation string that does not parse or uses something not allowed."""


class Deadline(BaseException):
    """The command's ``--timeout`` came (:func:`cuik.app.deadline.alarm`) while a stage
    that does not look at the clock itself was running: reading, compiling, or a solve.

    A ``BaseException``, as ``KeyboardInterrupt`` is: no ``except Exception`` on the
    way (sympy's, a library's) may swallow it. It lives in the core so that the
    solver can keep every box it found when the alarm lands in its loop: the loop
    ends as stopped by the timeout, and the boxes are reported.
    """


def caused_by_interrupt(exc: BaseException | None) -> bool:
    """True when ``exc`` is a KeyboardInterrupt or was raised while handling one
    (its ``__cause__`` or ``__context__`` chain holds one).

    Python wraps some exceptions: a Ctrl-C inside a ``__set_name__`` (a class being
    built while a module is imported) comes out as a ``RuntimeError``, and it means
    "interrupted", not a bug.

    Examples
    --------
    >>> try:
    ...     try:
    ...         raise KeyboardInterrupt
    ...     except KeyboardInterrupt as inner:
    ...         raise RuntimeError("wrapped") from inner
    ... except RuntimeError as exc:
    ...     caused_by_interrupt(exc), caused_by_interrupt(ValueError())
    (True, False)
    """
    seen = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False
