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
