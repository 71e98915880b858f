"""OpenFOAM dictionary syntax: Python values -> the text of a dictionary file (ESI v1912).

Numbers, verbatim strings, lists ``( )`` and sub-dictionaries ``{ }``; :func:`foam_file` adds
the banner and the ``FoamFile`` header. Every file the case writer emits goes through here, so
``foamDictionary`` reads them all back (tests/openfoam).
"""

from __future__ import annotations

import numpy as np

from dragfit import __version__

OPENFOAM_VERSION = "v1912"


def foam_value(value, indent: int = 0) -> str:
    """Return an OpenFOAM dictionary value: numbers, verbatim strings, lists ``( )``, dicts ``{ }``."""
    pad = "    " * indent
    if isinstance(value, dict):
        return "\n" + pad + "{\n" + foam_entries(value, indent + 1) + pad + "}"
    if isinstance(value, (list, tuple, np.ndarray)):
        items = list(value)
        if any(isinstance(v, (dict, list, tuple)) for v in items):
            inner = "".join(f"{pad}    {foam_value(v, indent + 1).lstrip()}\n" for v in items)
            return "\n" + pad + "(\n" + inner + pad + ")"
        return "(" + " ".join(foam_value(v) for v in items) + ")"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    return str(value)


def foam_entries(entries: dict, indent: int = 0) -> str:
    """Return the ``key value;`` lines of a dictionary (sub-dicts without the semicolon)."""
    pad = "    " * indent
    lines = []
    for key, value in entries.items():
        text = foam_value(value, indent)
        if isinstance(value, dict):
            lines.append(f"{pad}{key}{text}\n")
        elif text.startswith("\n"):
            lines.append(f"{pad}{key}{text};\n")
        else:
            lines.append(f"{pad}{key:<16s}{text};\n" if len(key) < 16 else f"{pad}{key} {text};\n")
    return "".join(lines)


def foam_file(obj: str, entries: dict, cls: str = "dictionary", location: str | None = None) -> str:
    """Return a complete dictionary file: banner, ``FoamFile`` header and entries."""
    header = {"version": "2.0", "format": "ascii", "class": cls}
    if location:
        header["location"] = f'"{location}"'
    header["object"] = obj
    return (f"// Written by dragfit {__version__} for OpenFOAM {OPENFOAM_VERSION} (ESI)\n"
            + "FoamFile" + foam_value(header) + "\n\n" + foam_entries(entries))


def vec(v) -> str:
    """Return a vector as ``(x y z)``."""
    return "(" + " ".join(f"{float(c):.9g}" for c in v) + ")"
