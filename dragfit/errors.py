"""Typed errors of dragfit.

Every error caused by a user's input (a file, a field, a command-line value) is an
:class:`InputError`; the command line prints its message as one line and exits with 2.
Anything else that escapes is a bug (exit 1).
"""


class DragfitError(Exception):
    """Base class of all dragfit errors."""


class InputError(DragfitError, ValueError):
    """Bad user input: the message names the file, line or field, what was found and what was expected.

    options : the library parameters the message names (a remedy: ``mapping``, ``allow_incomplete``),
        spelled as Python spells them; the command line shows each as its option.
    """

    def __init__(self, *args, options: tuple[str, ...] = ()):
        super().__init__(*args)
        self.options = tuple(options)


class ParameterError(InputError):
    """A bad value of a named parameter of a library function.

    The message begins with the parameter's name as Python spells it (``omega: expected a
    positive rate [rad/s], got 0``); ``also`` names the other parameters the message mentions
    (a remedy: ``allow_incomplete``). The command line shows each as its option instead
    (``--omega``, ``--allow-incomplete``): a library never names a command-line flag.
    """

    def __init__(self, parameter: str, detail: str, also: tuple[str, ...] = ()):
        super().__init__(f"{parameter}{'' if detail[:1] in (' ', ':') else ': '}{detail}", options=tuple(also))
        self.parameter = parameter


class FormatError(InputError):
    """A file whose content does not match the format it is read as."""


class FitError(DragfitError, ValueError):
    """An identification that cannot be done (no usable samples, a zero velocity, an ill-conditioned system)."""


class NonFiniteError(DragfitError, ArithmeticError):
    """A result that is NaN or infinite (an overflow, a diverged run): reported as an error, never as a value."""


class SolverNotFoundError(DragfitError, RuntimeError):
    """An external solver (OpenFOAM) that is needed but not installed."""


class OutputError(DragfitError, OSError):
    """An output that cannot be written (full disk, read-only file system, permission); exit 2."""


class Terminated(BaseException):
    """SIGTERM or SIGHUP received: raised like KeyboardInterrupt, so clean-ups run (dragfit.outputs)."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


class DragfitWarning(UserWarning):
    """A warning meant for the user (printed on stderr as ``dragfit: warning: ...``)."""


class SuspectResultWarning(DragfitWarning):
    """A result computed as asked that the physics does not vouch for: the message says why and what would."""
