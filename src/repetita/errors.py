"""Error types shared by the library and the command line.

The CLI turns :class:`InputError` into a one-line message and exit status 2,
an unsound certificate into exit status 3 and :class:`DivergenceError` into
exit status 4. Library users catch them like any ``ValueError`` /
``RuntimeError``.
"""

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_DESIGN_FAILED",
    "EXIT_DIVERGED",
    "EXIT_UNSOUND",
    "ConvergenceError",
    "DivergenceError",
    "InputError",
    "needs_extra",
]

#: Exit status for a design that failed (IPOPT did not converge, a bound is exceeded, ...).
EXIT_DESIGN_FAILED = 1
#: Exit status for bad input: a missing column, NaN, an unknown key, ...
EXIT_BAD_INPUT = 2
#: Exit status for a certificate that the audit refutes.
EXIT_UNSOUND = 3
#: Exit status for learning that diverged or a simulation that blew up.
EXIT_DIVERGED = 4


class InputError(ValueError):
    """The user's input (file, option, parameter) is invalid.

    The message is one line and names the problem, for example
    ``"cycle.csv: column 'q2' is missing"``.
    """


class ConvergenceError(RuntimeError):
    """A numerical search (shooting, optimisation) did not converge."""


class DivergenceError(RuntimeError):
    """A simulation blew up: the state became non-finite or left every sane bound.

    The message is one line and names the time, for example
    ``"the state is not finite at t = 1.204 s"``. The command line prints it
    and exits with :data:`EXIT_DIVERGED`.
    """


def needs_extra(what: str, packages: str, extra: str) -> str:
    """The one wording of "install this extra": ``'<what> needs <packages>: pip install ...'``.

    Double quotes, so that the command works as printed in POSIX shells and on Windows.

    Parameters
    ----------
    what : str
        What needs it, e.g. ``"demo payload"``.
    packages : str
        The missing packages, e.g. ``"MuJoCo"``.
    extra : str
        The extra (or extras, comma-separated) of ``repetita`` that installs them.

    Returns
    -------
    str
        One line.
    """
    return f'{what} needs {packages}: pip install "repetita[{extra}]"'
