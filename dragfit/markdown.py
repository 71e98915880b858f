"""Markdown pipe tables, as every report dragfit writes has them (report.md, validation.md, docs/cli.md).

One writer and one reader of a table row, so that a cell holding a ``|`` (the fitted law
``|F| = lambda_n |v|^n``, a case name) stays one cell: written as ``\\|``, which GitHub, mkdocs
and :mod:`dragfit.validate.html` read back as a ``|`` inside its cell.
"""

from __future__ import annotations

import re

_UNESCAPED_PIPE = re.compile(r"(?<!\\)\|")


def cell(value) -> str:
    """Return ``value`` as the text of one table cell: one line, every ``|`` escaped."""
    return " ".join(str(value).split()).replace("\\|", "|").replace("|", "\\|")


def row(values) -> str:
    """Return one table row of the cells ``values`` (each escaped by :func:`cell`)."""
    return "| " + " | ".join(cell(v) for v in values) + " |"


def pipe_table(header, rows) -> list[str]:
    """Return the lines of a pipe table: the header row, its rule and one line per row of cells."""
    header = list(header)
    return [row(header), "|" + "---|" * len(header), *(row(r) for r in rows)]


def split_row(line: str) -> list[str]:
    """Return the cells of one table row, ``\\|`` read back as ``|`` (the inverse of :func:`row`)."""
    inner = line.strip()
    inner = inner[1:] if inner.startswith("|") else inner
    inner = inner[:-1] if inner.endswith("|") and not inner.endswith("\\|") else inner
    return [part.strip().replace("\\|", "|") for part in _UNESCAPED_PIPE.split(inner)]
