"""Zone-to-segment mapping: which column of an export is which segment, quantity and component.

Automatic for the common names (``seg01``, ``segment_1``, ``arm-seg-1``, ``forces_seg01``,
and per-component Fluent reports ``fx-seg01``, ``seg01-fy``, ``force-z-segment3``); explicit
with ``ZONE=SEGMENT`` (``ZONE=SEGMENT:COMPONENT`` for a scalar report whose name does not
say its direction, ``ZONE=none`` for a zone that is no segment). Zones that map to no
segment are kept apart, never mixed into one.
"""

from __future__ import annotations

import dataclasses
import re
from re import _parser  # the re module's own parser (Python >= 3.11): the pattern's structure

import numpy as np

from dragfit.errors import InputError, ParameterError
from dragfit.geometry import patch_name

# ASCII digits only: \d also takes '٣' (Arabic-Indic three), which int() reads as 3
_SEGMENT = re.compile(r"(?<![a-z0-9])(?:arm[-_ ]?)?seg(?:ment)?[-_ ]?0*(\d+)(?![0-9])", re.ASCII)
_TOKEN_SPLIT = re.compile(r"[-_ .:/]+")
_FORCE_TOKENS = {"force", "forces", "f"}
_MOMENT_TOKENS = {"moment", "moments", "m", "torque"}
_PART_TOKENS = {"pressure": "pressure", "viscous": "viscous", "porous": "porous"}
_BIN = re.compile(r"^(?P<object>.+):bin(?P<k>\d+)$", re.ASCII)
_NO_SEGMENT = {"none", "-", "unmapped", ""}


@dataclasses.dataclass(frozen=True)
class Target:
    """Where one column goes: ``segment`` (1..n) or ``None`` for an unmapped ``zone``."""

    segment: int | None
    zone: str
    quantity: str
    component: str | None


def segment_zones(forces) -> dict[str, np.ndarray]:
    """Return ``{"seg01": (n_time, 3) float, ...}`` from ``forces : (n_time, n_segment, 3) float`` [N].

    The ``forces_by_zone`` argument of the writers (``openfoam_forces.write``,
    ``fluent_report.write``), with the patch names of ``dragfit.geometry.patch_name``.
    """
    forces = np.asarray(forces, dtype=float)
    if forces.ndim != 3 or forces.shape[2] != 3:
        raise InputError(f"forces: shape {forces.shape}; expected (n_time, n_segment, 3)")
    n = forces.shape[1]
    return {patch_name(i + 1, n): forces[:, i, :] for i in range(n)}


def parse_map(items: list[str] | dict | None) -> dict[str, tuple[int | None, str | None]]:
    """Return ``{zone: (segment or None, component or None)}`` from ``ZONE=SEGMENT[:COMPONENT]`` items."""
    if items is None:
        return {}
    if isinstance(items, dict):
        items = [f"{k}={'none' if v is None else v}" for k, v in items.items()]
    result: dict[str, tuple[int | None, str | None]] = {}
    for item in items:
        zone, sep, target = str(item).rpartition("=")
        if not sep or not zone:
            raise ParameterError("mapping", f" {item!r}: expected ZONE=SEGMENT, ZONE=SEGMENT:COMPONENT or ZONE=none")
        segment_text, _, component = target.partition(":")
        component = component.strip().lower() or None
        if component is not None and component not in ("x", "y", "z"):
            raise ParameterError("mapping", f" {item!r}: component {component!r}: expected x, y or z")
        if segment_text.strip().lower() in _NO_SEGMENT:
            segment = None
        else:
            try:
                segment = int(segment_text)
            except ValueError:
                raise ParameterError("mapping", f" {item!r}: segment {segment_text!r}: expected an integer 1..n or "
                                     "'none'") from None
            if segment < 1:
                raise ParameterError("mapping", f" {item!r}: segment {segment}: expected 1..n (1 = base segment)")
        if zone in result:
            raise ParameterError("mapping", f"zone {zone!r} given twice")
        result[zone] = (segment, component)
    return result


def auto_segment(name: str) -> int | None:
    """Return the segment number a zone name carries (``seg01`` -> 1), or None."""
    found = {int(m) for m in _SEGMENT.findall(name.lower())}
    if len(found) > 1:
        raise InputError(f"zone {name!r}: names several segments {sorted(found)}; give it with mapping", options=("mapping",))
    return found.pop() if found else None


def split_report_name(name: str) -> tuple[str | None, str | None, str]:
    """Return ``(quantity, component, zone)`` read from a scalar report's name.

    ``fx-seg01`` -> ("force", "x", "seg01"); ``seg02_pressure_y`` -> ("force_pressure", "y",
    "seg02"); ``mz-base`` -> ("moment", "z", "base"); ``drag-seg01`` -> (None, None, "drag-seg01").
    """
    tokens = [t for t in _TOKEN_SPLIT.split(name.strip().lower()) if t]
    kind = part = component = None
    rest = []
    for token in tokens:
        if component is None and len(token) == 2 and token[0] in "fm" and token[1] in "xyz":
            kind, component = ("force" if token[0] == "f" else "moment"), token[1]
        elif component is None and token in ("x", "y", "z"):
            component = token
        elif token in _FORCE_TOKENS and kind is None:
            kind = "force"
        elif token in _MOMENT_TOKENS and kind is None:
            kind = "moment"
        elif token in _PART_TOKENS and part is None:
            part = _PART_TOKENS[token]
        else:
            rest.append(token)
    if component is None:
        return None, None, name
    quantity = (kind or "force") + (f"_{part}" if part else "")
    return quantity, component, "-".join(rest) or name


def parse_patterns(patterns: list[str] | None) -> list[re.Pattern]:
    """Return compiled ``--map-pattern`` regexes; each needs a ``(?P<segment>...)`` group.

    An optional ``(?P<component>...)`` group gives the component (``x``, ``fy``, ``Z``), e.g.
    ``'(?P<component>f[xyz])-wall(?P<segment>\\d+)'`` for reports named ``fx-wall3``.
    """
    compiled = []
    for text in patterns or []:
        try:
            pattern = re.compile(text)
        except re.error as exc:
            raise ParameterError("patterns", f" {text!r}: not a regular expression ({exc})") from None
        if "segment" not in pattern.groupindex:
            raise ParameterError("patterns", f" {text!r}: expected a named group (?P<segment>...) for the segment number")
        if nested_repeat(text):
            raise ParameterError("patterns", f" {text!r}: a repeat inside a repeat (such as (\\d+)+), which can take "
                                 "exponential time on a zone name; expected a pattern without nested quantifiers")
        compiled.append(pattern)
    return compiled


def nested_repeat(text: str) -> bool:
    """Return True if the regular expression ``text`` repeats (``*``, ``+``, ``{m,n}``, n > 1) a part that
    itself holds such a repeat: the shape of catastrophic backtracking, ``(?P<segment>(\\d+)+)x``, which
    hung on a zone name of 30 digits."""
    def walk(items, inside: bool) -> bool:
        for op, value in items:
            name = str(op)
            if name in ("MAX_REPEAT", "MIN_REPEAT", "POSSESSIVE_REPEAT"):
                low, high, sub = value
                repeats = high is _parser.MAXREPEAT or high > 1
                if repeats and inside:
                    return True
                if walk(sub, inside or repeats):
                    return True
            elif name in ("SUBPATTERN", "ASSERT", "ASSERT_NOT"):  # (..., subpattern)
                if walk(value[-1], inside):
                    return True
            elif name == "ATOMIC_GROUP":
                if walk(value, inside):
                    return True
            elif name == "BRANCH":
                if any(walk(branch, inside) for branch in value[1]):
                    return True
        return False

    return walk(_parser.parse(text), False)


def _by_pattern(zone: str, patterns: list[re.Pattern]) -> tuple[int, str | None] | None:
    for pattern in patterns:
        match = pattern.fullmatch(zone)
        if match:
            text = match["segment"]
            if text is None or not re.fullmatch(r"[0-9]+", text):  # an empty group, or digits of another script
                raise InputError(f"zone {zone!r}: patterns {pattern.pattern!r} gives segment {text!r}; expected a "
                                 "number in ASCII digits (0-9)", options=("patterns",))
            try:
                segment = int(text)
            except ValueError:
                raise InputError(f"zone {zone!r}: patterns {pattern.pattern!r} gives segment "
                                 f"{match['segment']!r}; expected an integer", options=("patterns",)) from None
            component = match.groupdict().get("component")
            component = component.strip().lower()[-1:] if component else None
            if component is not None and component not in "xyz":
                raise InputError(f"zone {zone!r}: patterns {pattern.pattern!r} gives component "
                                 f"{match['component']!r}; expected x, y or z", options=("patterns",))
            return segment, component
    return None


def resolve_column(key: tuple[str, str, str], explicit: dict[str, tuple[int | None, str | None]],
                   auto: bool = True, patterns: list[re.Pattern] | None = None) -> Target:
    """Return the target of one column ``(zone, quantity, component)`` of a :class:`RawForces` table.

    The explicit map is looked up by the column's full zone name, then by the zone name left
    once the component tokens are removed (``--map fx-wall7=3`` or ``--map wall7=3``); then
    the ``--map-pattern`` regexes (full match of the zone name); then the automatic names.
    """
    zone, quantity, component = key
    if not quantity:
        q, c, bare = split_report_name(zone)
        quantity, component, bare_zone = q, c, bare
    else:
        bare_zone = zone
    segment = None
    for name in (zone, bare_zone):
        if name in explicit:
            segment, forced_component = explicit[name]
            if forced_component is not None:
                component = forced_component
                quantity = quantity or "force"
            return Target(segment, bare_zone if segment is None else zone, quantity or "", component)
    found = _by_pattern(zone, patterns or [])
    if found is not None:
        segment, forced_component = found
        if forced_component is not None:
            component, quantity = forced_component, quantity or "force"
        return Target(segment, zone, quantity or "", component)
    if auto:
        binned = _BIN.match(zone)
        if binned:  # bins of a whole-arm object are the segments; bins of one segment's patch are its parts
            segment = None if auto_segment(binned["object"]) is not None else int(binned["k"])
        else:
            segment = auto_segment(zone)
    return Target(segment, bare_zone, quantity or "", component)
