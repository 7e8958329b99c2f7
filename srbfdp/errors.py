"""One family of domain errors. The CLI maps them to exit codes in one place (``cli.py``).

Every error carries *where* (a file, a column or a field) and *what* is wrong, so the one
line a user sees says what to fix.
"""

from __future__ import annotations

import reprlib


class SrbfdpError(Exception):
    """Base of all domain errors. ``exit_code`` is what the CLI returns for it."""

    exit_code = 1

    def __init__(self, message: str, *, source: str | None = None, field: str | None = None):
        self.message = message
        self.source = source
        self.field = field
        super().__init__(self.one_line())

    def one_line(self) -> str:
        where = []
        if self.source:
            where.append(str(self.source))
        if self.field:
            where.append(str(self.field))
        prefix = ": ".join(where)
        return f"{prefix}: {self.message}" if prefix else self.message


class InputError(SrbfdpError):
    """Bad input or usage: a file, a column, a design field or an option. Exit code 2."""

    exit_code = 2


class FiringFileError(InputError):
    """A firing file that cannot be read or does not hold a usable trace."""


class DesignError(InputError):
    """A motor design file that is not valid (typo, missing field, impossible value)."""


class UnitError(InputError):
    """A unit string that does not parse or does not convert to the expected dimension."""


class OptionError(InputError):
    """A command-line option with an impossible value or combination."""


class ReportExistsError(InputError):
    """The report folder exists already and ``--force`` was not given."""


class ConvergenceError(SrbfdpError):
    """A numerical method did not converge (self-consistent iteration, inference, solver)."""

    exit_code = 1


class _ShortRepr(reprlib.Repr):
    """reprlib with small bounds; never converts a huge integer to text in full."""

    def __init__(self):
        super().__init__()
        self.maxlevel = 3
        self.maxlist = self.maxtuple = self.maxset = self.maxfrozenset = self.maxdeque = 4
        self.maxdict = 4
        self.maxstring = 60
        self.maxlong = 40
        self.maxother = 60

    def repr_int(self, x, level):
        if abs(x).bit_length() > 3 * self.maxlong:  # repr() of > 4300 digits raises ValueError
            return f"<an integer of about {int(abs(x).bit_length() * 0.30103) + 1} digits>"
        return super().repr_int(x, level)


_SHORT = _ShortRepr()

#: Characters of an offending value that an error message shows (one of the input limits,
#: docs/bad_inputs.md 'Limits'; :mod:`srbfdp.io.limits` lists it with the others).
MAX_REPR_CHARS = 80


def short_repr(value, limit: int | None = None) -> str:
    """A bounded repr of ``value`` for an error message: at most ``limit`` characters (default
    :data:`MAX_REPR_CHARS`), whatever its size or nesting."""
    if limit is None:
        limit = MAX_REPR_CHARS
    try:
        text = _SHORT.repr(value)
    except Exception:  # a broken __repr__
        text = f"<{type(value).__name__}>"
    text = " ".join(text.splitlines())
    return text if len(text) <= limit else text[: max(limit - 3, 1)] + "..."
