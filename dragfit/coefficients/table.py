"""The coefficient table ``dragfit.coefficients/1`` (docs/coefficients.md) and its checks.

One :class:`CoefficientTable` per arm model: per-segment drag coefficients lambda_N, lambda_T
[kg/m] of the quadratic law F = lambda v^2 (docs/model.md section 4), their normalised values
lambda / c_i, spreads, and where each lambda_T came from. Every table, whether read from a file
or built in memory, passes the same validation (:func:`validate_document`): the shipped JSON
Schema, then the checks the schema cannot express (finite numbers, indices 1..n once each,
the segment count of ``arm.n_segments``).
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from datetime import datetime, timezone
from functools import lru_cache
from importlib import resources
from typing import TYPE_CHECKING

import numpy as np

from dragfit.coefficients.laws import check_laws
from dragfit.errors import FormatError
from dragfit.laws.base import BODY_LAMBDA  # the main body's drag of Section V [kg/m], a table's default
from dragfit.limits import check

if TYPE_CHECKING:
    import pandas as pd

SCHEMA = "dragfit.coefficients/1"

#: Interval columns of :attr:`CoefficientTable.segments`: the bounds of ``lambda_N_ci`` and
#: ``lambda_T_ci`` (JSON pairs [low, high], kg/m), NaN where a table has none (a v1 table).
CI_COLUMNS = ("lambda_N_ci_low", "lambda_N_ci_high", "lambda_T_ci_low", "lambda_T_ci_high")

#: Columns of :attr:`CoefficientTable.segments`, the per-segment fields of docs/coefficients.md.
#: l, d [m]; c [-]; every lambda [kg/m]; lambda_T_source "cfd" or "extrapolated".
COLUMNS = ("index", "l", "d", "c", "lambda_N", "lambda_T", "lambda_N_norm", "lambda_T_norm",
           "lambda_N_std", "lambda_T_std", "lambda_T_source", *CI_COLUMNS)
NUMERIC = tuple(c for c in COLUMNS[1:] if c != "lambda_T_source")
#: Columns that may be empty (NaN in memory, null in JSON): spreads and interval bounds.
OPTIONAL = ("lambda_N_std", "lambda_T_std", *CI_COLUMNS)
#: Optional per-segment fields (issue 15): the normal added mass m_a,N [kg] of the Morison fit and
#: C_a,N = m_a,N / (rho pi d^2 l / 4) [-]. A table carries both or neither; null where not identified.
ADDED_MASS = ("added_mass_N", "C_a_N")
SOURCES = ("cfd", "extrapolated")

#: The largest drag coefficient a table may hold [kg/m]: lambda = rho C d / 2 is 1.5e3 kg/m for a
#: 1 m wide bluff body (C = 3) in water, and the paper's arm has 0.03-0.6; larger values are a
#: unit error or would overflow the simulator's v^2 terms, so they are refused on entry.
MAX_LAMBDA = 1.0e4


UNITS = {"length": "m", "lambda": "kg/m"}


@lru_cache(maxsize=1)
def json_schema() -> dict:
    """Return the JSON Schema of ``dragfit.coefficients/1`` shipped with the package."""
    text = resources.files("dragfit.coefficients").joinpath("schema.json").read_text(encoding="utf-8")
    return json.loads(text)


# eq=False: a DataFrame field has no boolean equality; compare tables with ``to_dict()``.
@dataclass(frozen=True, eq=False)
class CoefficientTable:
    """Per-segment drag coefficients of one arm model (docs/coefficients.md).

    name : str
        Table name, e.g. ``"octopus-arm-D20mm"``.
    D, L : float
        Base diameter and length of the arm. [m]
    segments : pandas.DataFrame
        One row per segment, base (1) to tip (n), columns :data:`COLUMNS`. Missing
        ``lambda_*_norm`` are computed as lambda / c; missing ``lambda_*_std`` are NaN; a missing
        ``lambda_T_source`` is ``"cfd"``.
    body_lambda_N, body_lambda_T : float
        Main-body drag coefficients. [kg/m] Default 0.19 (Section V).
    method, provenance : dict
        Informative: how the table was made; inputs with sha256, version, creation time.
    laws : dict
        Optional: the force-law models fitted with the table, ``{"models": [...], "best": name}``
        (:mod:`dragfit.coefficients.laws`); empty for a v1 table, and ignored by v1 readers.

    The table is checked on construction exactly like a file being read; a bad one raises
    :class:`~dragfit.errors.FormatError` naming the field.
    """

    name: str
    D: float
    L: float
    segments: pd.DataFrame
    body_lambda_N: float = BODY_LAMBDA
    body_lambda_T: float = BODY_LAMBDA
    method: dict = field(default_factory=dict)
    provenance: dict = field(default_factory=dict)
    laws: dict = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "segments", _normalise_segments(self.segments))
        object.__setattr__(self, "method", dict(self.method or {}))
        object.__setattr__(self, "provenance", dict(self.provenance or {}))
        object.__setattr__(self, "laws", dict(self.laws or {}))
        validate_document(self.to_dict(), "CoefficientTable")

    @property
    def n_segments(self) -> int:
        """Number of arm segments n. [-]"""
        return len(self.segments)

    @property
    def lambda_N(self) -> np.ndarray:
        """lambda_N : (n,) float. Normal drag coefficient of each segment, base to tip. [kg/m]"""
        return self.segments["lambda_N"].to_numpy(dtype=float)

    @property
    def lambda_T(self) -> np.ndarray:
        """lambda_T : (n,) float. Tangential drag coefficient of each segment, base to tip. [kg/m]"""
        return self.segments["lambda_T"].to_numpy(dtype=float)

    def ci(self, kind: str = "N", normalised: bool = False) -> np.ndarray:
        """Return (n, 2) float: the interval [low, high] of lambda_N (``kind="N"``) or lambda_T, NaN if none. [kg/m]

        normalised : bool
            The interval of lambda / c instead.
        """
        bounds = self.segments[[f"lambda_{kind}_ci_low", f"lambda_{kind}_ci_high"]].to_numpy(dtype=float)
        return bounds / self.c[:, None] if normalised else bounds

    @property
    def added_mass_N(self) -> np.ndarray | None:
        """added_mass_N : (n,) float or None. Normal added mass of each segment (NaN: not identified). [kg]"""
        return self.segments["added_mass_N"].to_numpy(dtype=float) if "added_mass_N" in self.segments else None

    @property
    def columns(self) -> tuple[str, ...]:
        """The per-segment fields this table has: :data:`COLUMNS` and those of :data:`ADDED_MASS` present."""
        return COLUMNS + tuple(c for c in ADDED_MASS if c in self.segments)

    @property
    def c(self) -> np.ndarray:
        """c : (n,) float. Aspect-ratio factor (l_i D)/(d_i L) of each segment. [-]"""
        return self.segments["c"].to_numpy(dtype=float)

    def to_dict(self) -> dict:
        """Return the table as a ``dragfit.coefficients/1`` JSON document (NaN spreads as None)."""
        rows = []
        for record in self.segments.to_dict(orient="records"):
            row = {"index": int(record["index"])}
            for name in NUMERIC:
                if name in CI_COLUMNS:
                    continue
                value = float(record[name])
                if name in OPTIONAL and math.isnan(value):
                    value = None
                row[name] = value
            row["lambda_T_source"] = str(record["lambda_T_source"])
            for name in ADDED_MASS:
                if name in record:
                    value = float(record[name])
                    row[name] = None if math.isnan(value) else value
            for kind in ("N", "T"):
                low, high = float(record[f"lambda_{kind}_ci_low"]), float(record[f"lambda_{kind}_ci_high"])
                if math.isfinite(low) and math.isfinite(high):
                    row[f"lambda_{kind}_ci"] = [low, high]
                    row[f"lambda_{kind}_norm_ci"] = [low / float(record["c"]), high / float(record["c"])]
            rows.append(row)
        return {
            "schema": SCHEMA,
            "name": self.name,
            "units": dict(UNITS),
            "arm": {"D": float(self.D), "L": float(self.L), "n_segments": len(rows)},
            "segments": rows,
            "body": {"lambda_N": float(self.body_lambda_N), "lambda_T": float(self.body_lambda_T)},
            "method": _plain(self.method),
            "provenance": _plain(self.provenance),
            **({"laws": _plain(self.laws)} if self.laws else {}),
        }

    def to_pandas(self) -> pd.DataFrame:
        """Return a copy of the per-segment table (columns :data:`COLUMNS`)."""
        return self.segments.copy()


def _normalise_segments(segments) -> pd.DataFrame:
    """Return the segment table with every column of :data:`COLUMNS` (and of :data:`ADDED_MASS` given), sorted."""
    import pandas as pd  # here, where a table is made: importing dragfit.coefficients does not load pandas

    if not isinstance(segments, pd.DataFrame):
        segments = pd.DataFrame(segments)
    frame = segments.copy().reset_index(drop=True)
    for kind in ("N", "T"):  # JSON pairs [low, high] -> two columns; the normalised pairs are derived
        pair = f"lambda_{kind}_ci"
        if pair in frame.columns:
            bounds = [(np.nan, np.nan) if v is None or (isinstance(v, float) and math.isnan(v)) else v
                      for v in frame[pair]]
            frame[f"{pair}_low"] = [b[0] for b in bounds]
            frame[f"{pair}_high"] = [b[1] for b in bounds]
        for column in (f"{pair}_low", f"{pair}_high"):
            if column not in frame.columns:
                frame[column] = np.nan
    missing = [c for c in ("index", "l", "d", "c", "lambda_N", "lambda_T") if c not in frame.columns]
    if missing:
        raise FormatError(f"CoefficientTable: field 'segments': missing columns {missing}; expected {list(COLUMNS)}")
    for kind in ("N", "T"):
        if f"lambda_{kind}_norm" not in frame.columns:
            frame[f"lambda_{kind}_norm"] = frame[f"lambda_{kind}"].astype(float) / frame["c"].astype(float)
        if f"lambda_{kind}_std" not in frame.columns:
            frame[f"lambda_{kind}_std"] = np.nan
    if "lambda_T_source" not in frame.columns:
        frame["lambda_T_source"] = "cfd"
    optional = [c for c in ADDED_MASS if c in frame.columns]
    if optional and len(optional) != len(ADDED_MASS):
        raise FormatError(f"CoefficientTable: field 'segments': has {optional} without "
                          f"{sorted(set(ADDED_MASS) - set(optional))}; expected both or neither")
    frame = frame[list(COLUMNS) + optional]
    for name in (*NUMERIC, *optional):
        frame[name] = pd.to_numeric(frame[name], errors="coerce").astype(float)
    frame["lambda_T_source"] = frame["lambda_T_source"].astype(object)
    return frame.sort_values("index", kind="stable").reset_index(drop=True)


def _plain(obj):
    """Return ``obj`` with numpy scalars and arrays turned into JSON builtins."""
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _plain(obj.tolist())
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


# --- validation -------------------------------------------------------------------------------

def _field_name(path) -> str:
    """Return a JSON path like ``segments[3].lambda_N`` (list positions are 0-based)."""
    text = ""
    for part in path:
        text += f"[{part}]" if isinstance(part, int) else (f".{part}" if text else str(part))
    return text or "(document)"


def _numbers(obj, path=()):
    """Yield ``(path, value)`` of every float in a JSON-like object."""
    if isinstance(obj, dict):
        for key, value in obj.items():
            yield from _numbers(value, (*path, key))
    elif isinstance(obj, list):
        for k, value in enumerate(obj):
            yield from _numbers(value, (*path, k))
    elif isinstance(obj, float):
        yield path, obj


def _non_finite(obj, path=()):
    """Yield the paths of NaN and infinite numbers in a JSON-like object."""
    return ((p, v) for p, v in _numbers(obj, path) if not math.isfinite(v))


def _which(doc: dict, path) -> str:
    """Return `` (segment i)`` for a path into ``segments`` (list positions are 0-based, indices 1-based)."""
    path = list(path)
    if len(path) >= 2 and path[0] == "segments" and isinstance(path[1], int):
        try:
            return f" (segment index {doc['segments'][path[1]]['index']})"
        except (KeyError, IndexError, TypeError):
            return ""
    return ""


def _schema_message(error) -> str:
    """Return a one-line message naming the field for a jsonschema ValidationError."""
    where = _field_name(error.absolute_path)
    kind, expected, found = error.validator, error.validator_value, error.instance
    if kind == "required":
        missing = [name for name in expected if name not in found]
        name = _field_name([*error.absolute_path, missing[0]]) if missing else where
        return f"field '{name}': missing; a required field of {SCHEMA}"
    if kind == "const":
        return f"field '{where}': expected {expected!r}, got {found!r}"
    if kind == "enum":
        return f"field '{where}': expected one of {', '.join(map(repr, expected))}, got {found!r}"
    if kind in ("exclusiveMinimum", "minimum"):
        relation = "positive" if kind == "exclusiveMinimum" and expected == 0 else f">= {expected}"
        return f"field '{where}': expected a {relation} number, got {found!r}"
    if kind == "type":
        return f"field '{where}': expected {expected if isinstance(expected, str) else ' or '.join(expected)}, got {found!r}"
    if kind == "minItems":
        return f"field '{where}': expected at least {expected} entries, got {len(found)}"
    return f"field '{where}': {error.message}"


def validate_document(doc, source: str) -> dict:
    """Return ``doc`` if it is a valid ``dragfit.coefficients/1`` document, else raise.

    doc : dict
        The parsed JSON document.
    source : str
        The file (or object) it came from, named in every message.

    Raises :class:`~dragfit.errors.FormatError` with one line naming ``source`` and the field:
    a wrong or missing ``schema``, non-finite numbers, anything the JSON Schema rejects
    (a missing or non-positive lambda, ...), duplicate or missing segment indices, a segment
    count that differs from ``arm.n_segments``.
    """
    import jsonschema  # lazily: only readers need it

    if not isinstance(doc, dict):
        raise FormatError(f"{source}: expected a JSON object with schema {SCHEMA!r}, got {type(doc).__name__}")
    if doc.get("schema") != SCHEMA:
        found = "missing" if "schema" not in doc else f"got {doc['schema']!r}"
        raise FormatError(f"{source}: field 'schema': expected {SCHEMA!r}, {found}")
    for path, value in _non_finite(doc):
        raise FormatError(f"{source}: field '{_field_name(path)}'{_which(doc, path)}: expected a finite number, "
                          f"got {value}")
    for path, value in _numbers(doc):
        if path[-1] in ("lambda_N", "lambda_T") and abs(value) > MAX_LAMBDA:
            raise FormatError(f"{source}: field '{_field_name(path)}'{_which(doc, path)}: {value:g} kg/m; expected "
                              f"a drag coefficient below {MAX_LAMBDA:g} kg/m")
    validator = jsonschema.Draft202012Validator(json_schema())
    errors = sorted(validator.iter_errors(doc), key=lambda e: (list(map(str, e.absolute_path)), e.validator))
    if errors:
        more = f" (and {len(errors) - 1} more problems)" if len(errors) > 1 else ""
        raise FormatError(f"{source}: {_schema_message(errors[0])}{_which(doc, errors[0].absolute_path)}{more}")
    indices = [row["index"] for row in doc["segments"]]
    for where, value in (("arm.n_segments", doc["arm"]["n_segments"]),
                         *((f"segments[{k}].index", index) for k, index in enumerate(indices))):
        if isinstance(value, bool) or not isinstance(value, int):  # JSON Schema's integer takes 10.0
            raise FormatError(f"{source}: field '{where}': {value!r}; expected a whole number written as one (10)")
    seen = set()
    for k, index in enumerate(indices):
        if index in seen:
            raise FormatError(f"{source}: field 'segments[{k}].index': duplicate segment index {index}")
        seen.add(index)
    n = doc["arm"]["n_segments"]
    check("segments", n, f"{source}: field 'arm.n_segments'")
    if len(indices) != n:
        raise FormatError(f"{source}: field 'arm.n_segments': says {n} segments, but 'segments' lists {len(indices)}")
    missing = sorted(set(range(1, n + 1)) - seen)
    if missing:
        raise FormatError(f"{source}: field 'segments': missing segment indices {missing}; expected 1..{n} once each")
    if indices != sorted(indices):
        raise FormatError(f"{source}: field 'segments': expected segments ordered base (1) to tip ({n}), got {indices}")
    for k, row in enumerate(doc["segments"]):
        _check_relations(row, doc["arm"], f"{source}: field 'segments[{k}]", f" (segment index {row['index']})")
    total = sum(row["l"] for row in doc["segments"])
    if not _agrees(total, doc["arm"]["L"]):
        raise FormatError(f"{source}: field 'segments': the segment lengths l sum to {total:.6g} m, but the arm's L is "
                          f"{doc['arm']['L']:.6g} m; expected the segments to cover the arm once")
    return doc


#: Relative tolerance of the table's derived fields [-]: written at full precision they agree to
#: round-off (1e-16); 1e-6 leaves room for a table typed with seven digits, and none for a c of 1000.
RELATION_RTOL = 1e-6


def _agrees(value: float, expected: float) -> bool:
    return abs(value - expected) <= RELATION_RTOL * abs(expected)


def _check_relations(row: dict, arm: dict, where: str, which: str) -> None:
    """Raise FormatError if a segment's derived fields contradict the fields they derive from.

    c = (l D)/(d L); lambda_norm = lambda / c; an interval [low, high] has low <= value <= high
    (within :data:`RELATION_RTOL`), and its normalised twin is the interval over c.
    """
    c = row["l"] * arm["D"] / (row["d"] * arm["L"])
    if not _agrees(row["c"], c):
        raise FormatError(f"{where}.c'{which}: {row['c']:g}, but (l D)/(d L) = {c:.6g} from l, d and the arm's D, L; "
                          "expected them to agree (c is derived from them)")
    for kind in ("N", "T"):
        value = row[f"lambda_{kind}"]
        norm = row.get(f"lambda_{kind}_norm")
        if norm is not None and not _agrees(norm, value / row["c"]):
            raise FormatError(f"{where}.lambda_{kind}_norm'{which}: {norm:g}, but lambda_{kind} / c = "
                              f"{value / row['c']:.6g}; expected them to agree (lambda~ = lambda / c)")
        ci = row.get(f"lambda_{kind}_ci")
        if ci is not None:
            low, high = ci
            if not (low <= high and low - RELATION_RTOL * abs(value) <= value <= high + RELATION_RTOL * abs(value)):
                raise FormatError(f"{where}.lambda_{kind}_ci'{which}: [{low:g}, {high:g}] does not hold lambda_{kind} = "
                                  f"{value:g}; expected an interval [low, high] around the value")
            norm_ci = row.get(f"lambda_{kind}_norm_ci")
            if norm_ci is not None and not (_agrees(norm_ci[0], low / row["c"]) and _agrees(norm_ci[1], high / row["c"])):
                raise FormatError(f"{where}.lambda_{kind}_norm_ci'{which}: {norm_ci}, but lambda_{kind}_ci / c = "
                                  f"[{low / row['c']:.6g}, {high / row['c']:.6g}]; expected them to agree")


def table_from_dict(doc, source: str = "table") -> CoefficientTable:
    """Return the :class:`CoefficientTable` of a validated ``dragfit.coefficients/1`` document."""
    import pandas as pd

    validate_document(doc, source)
    if "laws" in doc:
        mass = [row.get("added_mass_N") for row in doc["segments"]]
        check_laws(doc["laws"], source, doc["arm"]["n_segments"], all(m is not None for m in mass), MAX_LAMBDA)
    body = doc.get("body") or {}
    return CoefficientTable(
        name=doc["name"], D=float(doc["arm"]["D"]), L=float(doc["arm"]["L"]),
        segments=pd.DataFrame(doc["segments"]),
        body_lambda_N=float(body.get("lambda_N", BODY_LAMBDA)),
        body_lambda_T=float(body.get("lambda_T", BODY_LAMBDA)),
        method=doc.get("method") or {}, provenance=doc.get("provenance") or {}, laws=doc.get("laws") or {})


def make_table(name: str, params, lambda_N, lambda_T, *, lambda_N_std=None, lambda_T_std=None,
               lambda_T_source=None, lambda_N_ci=None, lambda_T_ci=None, method=None, provenance=None, l=None,
               d=None, added_mass_N=None, C_a_N=None) -> CoefficientTable:
    """Return a table for an arm of :class:`~dragfit.geometry.ArmParameters` ``params``.

    lambda_N, lambda_T : (n,) float
        Drag coefficients, base to tip. [kg/m]
    lambda_N_std, lambda_T_std : (n,) float, optional
        Their spreads (NaN where undefined). [kg/m]
    lambda_T_source : (n,) str, optional
        ``"cfd"`` or ``"extrapolated"`` per segment; default all ``"cfd"``.
    lambda_N_ci, lambda_T_ci : (n, 2) float, optional
        Intervals [low, high] of the coefficients (issue 10's uncertainty budget). [kg/m]
    l, d : (n,) float, optional
        Segment lengths and centre diameters [m]; default those of ``params`` (equal-arclength
        segments of the frustum, the same for every configuration since bending keeps arclength).
    added_mass_N, C_a_N : (n,) float, optional
        Normal added mass [kg] and its coefficient [-] (both or neither; NaN where not identified).

    ``c`` and the normalised values are computed here; ``provenance`` gets ``dragfit_version``
    and ``created`` unless it has them.
    """
    import pandas as pd

    from dragfit import __version__
    from dragfit.geometry import aspect_factor

    n = params.n_segments
    s_mid = (np.arange(n) + 0.5) * params.segment_length
    l = np.full(n, params.segment_length) if l is None else np.asarray(l, dtype=float)
    d = params.diameter(s_mid) if d is None else np.asarray(d, dtype=float)
    c = aspect_factor(l, d, params.D, params.L)
    lam_n = np.asarray(lambda_N, dtype=float).reshape(-1)
    lam_t = np.asarray(lambda_T, dtype=float).reshape(-1)
    for label, values in (("lambda_N", lam_n), ("lambda_T", lam_t)):
        if values.shape != (n,):
            raise FormatError(f"{name}: field '{label}': expected {n} values (one per segment), got {values.size}")
    nan = np.full(n, np.nan)
    segments = pd.DataFrame({
        "index": np.arange(1, n + 1), "l": l, "d": d, "c": c,
        "lambda_N": lam_n, "lambda_T": lam_t, "lambda_N_norm": lam_n / c, "lambda_T_norm": lam_t / c,
        "lambda_N_std": nan if lambda_N_std is None else np.asarray(lambda_N_std, dtype=float),
        "lambda_T_std": nan if lambda_T_std is None else np.asarray(lambda_T_std, dtype=float),
        "lambda_T_source": ["cfd"] * n if lambda_T_source is None else list(lambda_T_source),
    })
    if added_mass_N is not None or C_a_N is not None:
        segments["added_mass_N"] = np.full(n, np.nan) if added_mass_N is None else np.asarray(added_mass_N, float)
        segments["C_a_N"] = np.full(n, np.nan) if C_a_N is None else np.asarray(C_a_N, float)
    for kind, ci in (("N", lambda_N_ci), ("T", lambda_T_ci)):
        bounds = np.full((n, 2), np.nan) if ci is None else np.asarray(ci, dtype=float).reshape(n, 2)
        segments[f"lambda_{kind}_ci_low"], segments[f"lambda_{kind}_ci_high"] = bounds[:, 0], bounds[:, 1]
    provenance = dict(provenance or {})
    provenance.setdefault("dragfit_version", __version__)
    provenance.setdefault("created", datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"))
    return CoefficientTable(name=name, D=params.D, L=params.L, segments=segments,
                            method=dict(method or {}), provenance=provenance)
