"""Shared text handling of the readers: whole-file bytes, line endings, numeric blocks.

Numeric blocks go through pandas' C parser in one call; only when that parse shows a problem
(text, NaN/inf, a short or long row) do we walk the lines in Python, to name the first bad one.
"""

from __future__ import annotations

import io
import math
import re
from pathlib import Path

import numpy as np
import pandas as pd

from dragfit.errors import FormatError

_PARSER_LINE = re.compile(r"line (\d+), saw (\d+)")


def read_text_bytes(path: Path) -> bytes:
    """Return the file's bytes with CRLF/CR turned into LF; reject empty and binary files."""
    try:
        data = Path(path).read_bytes()
    except FileNotFoundError:
        raise FormatError(f"{path}: no such file") from None
    except IsADirectoryError:
        raise FormatError(f"{path}: is a folder; expected a force file") from None
    if not data.strip():
        raise FormatError(f"{path}: empty file; expected a force export")
    head = data[:4096]
    if b"\x00" in head or _undecodable(head):
        raise FormatError(f"{path}: binary data; expected a text force export")
    if b"\r" in data:
        data = data.replace(b"\r\n", b"\n").replace(b"\r", b"\n")
    return data


def _undecodable(head: bytes) -> bool:
    try:
        head.decode("utf-8")
    except UnicodeDecodeError as exc:
        return exc.start < len(head) - 4  # a multi-byte character cut by the 4 KiB window is fine
    return False


def line_of(data: bytes, offset: int) -> int:
    """Return the 1-based line number of byte ``offset``."""
    return data.count(b"\n", 0, offset) + 1


def parse_numeric_block(block: bytes, ncol: int, path: Path, first_line: int, what: str = "values",
                        sep: str = r"\s+") -> np.ndarray:
    """Return ``(n_row, ncol)`` float of whitespace-separated numbers; FormatError names the first bad line.

    block : the data lines (LF endings); ``first_line`` is the file line number of its first line.
    """
    if not block.strip():
        return np.empty((0, ncol))
    try:
        frame = pd.read_csv(io.BytesIO(block), sep=sep, header=None, names=range(ncol), engine="c",
                            skip_blank_lines=True, index_col=False, dtype=np.float64)
        values = frame.to_numpy()
        if values.shape[1] == ncol and np.isfinite(values).all():
            return values
    except (ValueError, pd.errors.ParserError):
        pass
    _raise_first_bad_line(block, ncol, path, first_line, what, None if sep == r"\s+" else sep.encode())
    raise FormatError(f"{path}: line {first_line}: unreadable numeric block; expected {ncol} {what} per row")


def _raise_first_bad_line(block: bytes, ncol: int, path: Path, first_line: int, what: str,
                          sep: bytes | None) -> None:
    lines = block.split(b"\n")
    last = len(lines) - 1
    while last >= 0 and not lines[last].strip():
        last -= 1
    for i, raw in enumerate(lines[: last + 1]):
        fields = [f.strip() for f in raw.split(sep)] if sep else raw.split()
        if not raw.strip():
            continue
        where = f"{path}: line {first_line + i}"
        text = raw.decode("utf-8", "replace").strip()
        if len(fields) != ncol:
            kind = "truncated last row" if i == last and len(fields) < ncol else "row"
            raise FormatError(f"{where}: {kind} has {len(fields)} {what}, expected {ncol}: {text[:80]!r}")
        for field in fields:
            try:
                value = float(field)
            except ValueError:
                raise FormatError(f"{where}: {field.decode('utf-8', 'replace')!r} is not a number; "
                                  f"expected {ncol} numeric {what}") from None
            if not math.isfinite(value):
                raise FormatError(f"{where}: {field.decode()!r}: expected a finite number (NaN/inf found)")
