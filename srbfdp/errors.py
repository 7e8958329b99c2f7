"""One family of domain errors. The CLI maps them to exit codes in one place (``cli.py``).

Every error carries *where* (a file, a column or a field) and *what* is wrong, so the one
line a user sees says what to fix.
"""

from __future__ import annotations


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
