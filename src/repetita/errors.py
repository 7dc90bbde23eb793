"""Error types shared by the library and the command line.

The CLI turns :class:`InputError` into a one-line message and exit status 2,
and :class:`UnsoundCertificate` into exit status 3. Library users catch them
like any ``ValueError`` / ``RuntimeError``.
"""

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_DIVERGED",
    "EXIT_UNSOUND",
    "ConvergenceError",
    "InputError",
]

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
