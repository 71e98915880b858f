"""Helpers shared by the subcommands: JSON output, progress, value parsing."""

from __future__ import annotations

import errno
import json
import math
import os
import sys

from dragfit.errors import InputError, NonFiniteError, OutputError
from dragfit.outputs import first_non_finite


def emit_json(obj) -> None:
    """Print exactly one JSON object on stdout (numpy scalars and arrays converted); never NaN."""
    require_finite(obj, "the JSON output")
    text = json.dumps(obj, default=_to_builtin, allow_nan=False)
    try:
        print(text)
    except OSError as exc:
        raise stdout_error(exc) from None


def require_finite(obj, what: str) -> None:
    """Raise NonFiniteError naming the first NaN/inf field of ``obj``: a result that is no result."""
    field = first_non_finite(obj)
    if field is not None:
        raise NonFiniteError(f"{what}: field {field!r} is not finite (NaN or inf); the computation overflowed or "
                             "diverged for these inputs, so nothing is reported or written")


def _to_builtin(value):
    # numpy scalars and arrays by their methods, so that the CLI layer does not import numpy
    if hasattr(value, "tolist"):
        return value.tolist()
    if hasattr(value, "item"):
        return value.item()
    return str(value)


def flush_stdout() -> None:
    """Flush stdout; OutputError if it cannot take the output (a full disk, /dev/full, a closed pipe).

    Its file descriptor is then pointed at /dev/null, so that the interpreter's own flush at exit
    does not fail a second time (an ignored exception and exit code 120 after dragfit's line).
    """
    try:
        sys.stdout.flush()
    except OSError as exc:
        raise stdout_error(exc) from None


#: The errors of a write that cannot go on: a full disk or /dev/full, a quota, a file-size limit, a
#: closed pipe, a device error.
WRITE_ERRNOS = (errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EPIPE, errno.EIO)


def stdout_error(exc: OSError) -> OutputError:
    """Return the OutputError of a failed write to stdout, its file descriptor pointed at /dev/null
    first (the interpreter flushes stdout again at exit, which would fail a second time)."""
    try:
        null = os.open(os.devnull, os.O_WRONLY)
        os.dup2(null, sys.stdout.fileno())
        os.close(null)
    except (OSError, ValueError, AttributeError):  # a stdout of no file descriptor (a test's capture)
        pass
    return OutputError(f"stdout: {exc.strerror or exc}; the command's output could not be written")


def progress(message: str) -> None:
    """Write one progress line on stderr."""
    print(message, file=sys.stderr, flush=True)


def parse_float(text: str, field: str) -> float:
    """Return ``text`` as a finite float, or raise an InputError naming ``field``."""
    try:
        value = float(text)
    except ValueError:
        raise InputError(f"{field}: expected a number, got {text!r}") from None
    if not math.isfinite(value):
        raise InputError(f"{field}: expected a finite number, got {text!r}")
    return value


def parse_count(text: str, field: str) -> int:
    """Return ``text`` as a whole number >= 1, or raise an InputError naming ``field``."""
    try:
        value = int(text)
    except ValueError:
        raise InputError(f"{field}: expected a whole number, got {text!r}") from None
    if value < 1:
        raise InputError(f"{field}: expected a whole number >= 1, got {text!r}")
    return value
