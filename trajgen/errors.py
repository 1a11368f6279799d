"""Errors raised for bad input and for constructions that cannot be carried out.

Every user-facing error is a ``ValueError`` subclass whose message is one line saying what is wrong,
where, and how to fix it; the CLI prints that line and exits with code 2.
"""


class TrajgenError(ValueError):
    """Base class of the errors trajgen raises for input it cannot use."""


class InputError(TrajgenError):
    """Input data (points, quaternions, times, limits, files) is malformed or inconsistent."""


class InfeasibleSplineError(TrajgenError):
    """The requested spline construction does not exist for this data (e.g. condition (9) fails)."""


class UnreachableError(TrajgenError):
    """A trajectory leaves the wrist's reachable set or breaks its joint limits."""


class MissingExtraError(ImportError):
    """An optional dependency is not installed; the message is one line naming the ``pip install`` command.

    An ``ImportError`` rather than a :class:`TrajgenError`: the input is fine, the installation lacks an
    extra. The command line reports it like bad input (one line, exit 2).
    """
