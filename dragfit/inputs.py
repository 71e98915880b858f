"""The one loader of every file dragfit reads as bytes, text or JSON (docs/limits.md, "Inputs").

Whatever the file (a force export, a case manifest, a coefficient table, an exponent or
convergence report, a centreline, a surface export), it is read here, and so:

- only a regular file is read: a folder, a device (``/dev/zero``), a pipe (a FIFO, which would
  block the reader forever) or a socket is refused before a byte is read; the file is opened
  non-blocking and checked on the open descriptor, so no name can be swapped in between;
- its size is checked against a limit of :mod:`dragfit.limits` before it is read;
- JSON is parsed within the depth limit (Python's parser recurses), with duplicate keys
  refused (the standard library keeps the last one silently) and NaN or Infinity refused by
  field (JSON has neither);
- a document's fields are checked against a schema of :class:`Field` (type, range, unit) by
  :func:`check_fields`, so a string where a number belongs is one line naming the field, never
  an internal error further on.
"""

from __future__ import annotations

import dataclasses
import json
import math
import numbers
import os
import re
from pathlib import Path
from stat import S_ISDIR, S_ISREG
from typing import Mapping

from dragfit.errors import FormatError, InputError
from dragfit.limits import check
from dragfit.outputs import first_non_finite


def _open(path: Path, what: str, error) -> tuple[int, os.stat_result]:
    """Return ``(descriptor, stat)`` of the regular file ``path``, opened for reading without blocking.

    Checked twice: by name before opening (a device is never opened, some act on it) and on the
    open descriptor (what was opened is what is read, whatever was renamed in between).
    """
    try:
        if not S_ISREG(os.stat(path).st_mode):
            raise error(f"{path}: " + ("is a folder" if os.path.isdir(path) else
                                       "not a regular file (a device, pipe or socket)") + f"; expected {what}")
        fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_CLOEXEC", 0))
    except FileNotFoundError:
        raise error(f"{path}: no such file; expected {what}") from None
    except IsADirectoryError:
        raise error(f"{path}: is a folder; expected {what}") from None
    except OSError as exc:  # a socket (ENXIO), a permission, a symbolic-link loop
        raise error(f"{path}: {exc.strerror}; expected {what}") from None
    st = os.fstat(fd)
    if S_ISREG(st.st_mode):
        return fd, st
    os.close(fd)
    if S_ISDIR(st.st_mode):
        raise error(f"{path}: is a folder; expected {what}")
    raise error(f"{path}: not a regular file (a device, pipe or socket); expected {what}")


def regular_size(path, what: str, error=FormatError) -> int:
    """Return the size [bytes] of the regular file ``path``; ``error`` naming it and ``what`` was
    expected for a missing file, a folder, a device, pipe or socket, or one that cannot be read.

    For paths handed to a library that opens them itself (HDF5, trimesh, meshio).
    """
    fd, st = _open(Path(path), what, error)
    os.close(fd)
    return st.st_size


def read_bytes(path, what: str, limit: str = "file_bytes", error=FormatError) -> bytes:
    """Return the bytes of the regular file ``path``, refused beyond the limit ``limit`` [bytes]."""
    path = Path(path)
    fd, st = _open(path, what, error)
    try:
        check(limit, st.st_size, str(path))
        with os.fdopen(fd, "rb", closefd=False) as handle:
            return handle.read(st.st_size + 1)  # a file that grows while read is cut at its stat size + 1
    finally:
        os.close(fd)


def read_head(path, what: str, size: int = 8192, error=FormatError) -> bytes:
    """Return the first ``size`` bytes of the regular file ``path`` (to sniff its layout)."""
    fd, _ = _open(Path(path), what, error)
    try:
        with os.fdopen(fd, "rb", closefd=False) as handle:
            return handle.read(size)
    finally:
        os.close(fd)


def read_text(path, what: str, limit: str = "file_bytes", error=FormatError) -> str:
    """Return the UTF-8 text of the regular file ``path`` (see :func:`read_bytes`)."""
    data = read_bytes(path, what, limit, error)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise FormatError(f"{path}: not a UTF-8 text file ({exc.reason}); expected {what}") from None


_STRING = re.compile(r'"(?:[^"\\]|\\.)*"')
_BRACKETS = re.compile(r"[\[\]{}]")


def json_depth(text: str) -> int:
    """Return the deepest nesting of arrays and objects in JSON ``text`` (strings ignored)."""
    depth = deepest = 0
    for match in _BRACKETS.finditer(_STRING.sub("", text)):
        depth += 1 if match.group() in "[{" else -1
        deepest = max(deepest, depth)
    return deepest


class _DuplicateKey(ValueError):
    pass


def _unique(pairs: list[tuple[str, object]]) -> dict:
    out = {}
    for key, value in pairs:
        if key in out:
            raise _DuplicateKey(key)
        out[key] = value
    return out


def loads_json(text: str, source) -> object:
    """Return the JSON document ``text``; FormatError naming ``source`` for bad JSON.

    Checked: the size and depth limits (before parsing: the parser recurses), duplicate keys
    (the standard parser keeps the last one silently), NaN and Infinity (no JSON number; named
    by field).
    """
    check("json_bytes", len(text), str(source))
    check("json_depth", json_depth(text), str(source))
    try:
        doc = json.loads(text, object_pairs_hook=_unique)
    except _DuplicateKey as exc:
        raise FormatError(f"{source}: key {exc.args[0]!r} appears twice in one object; expected each key once "
                          "(which one holds?)") from None
    except json.JSONDecodeError as exc:
        raise FormatError(f"{source}: line {exc.lineno}: not valid JSON ({exc.msg})") from None
    where = first_non_finite(doc)
    if where is not None:
        raise FormatError(f"{source}: field '{where}': NaN or Infinity, which JSON does not allow; expected a "
                          "finite number")
    return doc


def read_json(path, what: str, error=InputError) -> object:
    """Return the JSON document of the regular file ``path`` (see :func:`loads_json`).

    what : what the file should be, for the messages ("a dragfit case manifest").
    """
    return loads_json(read_text(path, what, "json_bytes", error), Path(path))


def read_json_object(path, what: str, error=InputError) -> dict:
    """Return the JSON object of the file ``path``; FormatError if the document is no object."""
    doc = read_json(path, what, error)
    if not isinstance(doc, dict):
        raise FormatError(f"{path}: a JSON {type(doc).__name__}; expected {what} (a JSON object)")
    return doc


# --- fields -----------------------------------------------------------------------------------

_KINDS = {"number": "a number", "integer": "a whole number", "string": "a string", "boolean": "true or false",
          "object": "a JSON object", "array": "a JSON array", "any": "a value"}


@dataclasses.dataclass(frozen=True)
class Field:
    """What one field of a JSON document must be.

    kind : ``number``, ``integer``, ``string``, ``boolean``, ``object``, ``array`` or ``any``
    unit : the field's unit, for the message (``s``, ``rad/s``, ``kg/m^3``)
    low, high : the range of a number; ``open_low``/``open_high`` exclude the bound
    choices : the values a string may take
    required : the document must have the field; ``nullable``: null is allowed
    """

    kind: str
    unit: str = ""
    low: float | None = None
    high: float | None = None
    open_low: bool = False
    open_high: bool = False
    choices: tuple = ()
    required: bool = False
    nullable: bool = False

    def expected(self) -> str:
        """Return what the field must be, in words (``a number [s] > 0``)."""
        text = _KINDS[self.kind] + (f" [{self.unit}]" if self.unit else "")
        if self.choices:
            text = "one of " + ", ".join(map(repr, self.choices))
        if self.low is not None and self.high is not None:
            text += f" in {'(' if self.open_low else '['}{self.low:g}, {self.high:g}{')' if self.open_high else ']'}"
        elif self.low is not None:
            text += f" {'>' if self.open_low else '>='} {self.low:g}"
        elif self.high is not None:
            text += f" {'<' if self.open_high else '<='} {self.high:g}"
        return text + (" or null" if self.nullable else "")

    def accepts(self, value) -> bool:
        """Return True if ``value`` is of this field's kind and within its range and choices."""
        if value is None:
            return self.nullable
        if self.kind == "any":
            return True
        if self.kind in ("number", "integer"):  # numbers.Real: numpy's scalars too (NetCDF attributes)
            if isinstance(value, bool) or type(value).__name__ == "bool_" or not isinstance(value, numbers.Real):
                return False
            if self.kind == "integer" and not isinstance(value, numbers.Integral):
                return False
            if not math.isfinite(value):
                return False
            low_ok = self.low is None or (value > self.low if self.open_low else value >= self.low)
            high_ok = self.high is None or (value < self.high if self.open_high else value <= self.high)
            return low_ok and high_ok
        python = {"string": str, "boolean": bool, "object": dict, "array": list}[self.kind]
        return isinstance(value, python) and (not self.choices or value in self.choices)


def check_fields(doc, fields: Mapping[str, Field], source, prefix: str = "", what: str = "field") -> dict:
    """Return ``doc`` if every field named in ``fields`` is as its :class:`Field` says; raise FormatError.

    Fields the schema does not name are left alone (informative fields, later additions);
    ``prefix`` is the path of ``doc`` in its document, for the message (``motion.``); ``what``
    names a field there (``attribute`` for a NetCDF file's).
    """
    if not isinstance(doc, Mapping):
        raise FormatError(f"{source}: {what} '{prefix.rstrip('.') or '(document)'}': expected a JSON object, "
                          f"got {_shown(doc)}")
    for name, spec in fields.items():
        if name not in doc:
            if spec.required:
                raise FormatError(f"{source}: {what} '{prefix}{name}': missing; expected {spec.expected()}")
            continue
        if not spec.accepts(doc[name]):
            raise FormatError(f"{source}: {what} '{prefix}{name}': expected {spec.expected()}, "
                              f"got {_shown(doc[name])}")
    return doc


def _shown(value) -> str:
    if hasattr(value, "tolist"):  # a numpy scalar or array (NetCDF attributes)
        value = value.tolist()
    text = json.dumps(value) if isinstance(value, (dict, list, str, bool)) or value is None else repr(value)
    return text if len(text) <= 60 else text[:57] + "..."
