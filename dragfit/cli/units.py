"""Numbers with units at the command line: one rule for every option of every command (docs/cli.md).

A bare number means the same in every command: an angle in deg, an angular speed (every
``--omega``: the CFD rotation rate, the gait's recovery stroke, ingest's rate) in rad/s, a length
in m, a time in s; the option's help names the unit in brackets. The paper's deg/s (Fig. 9's
40 deg/s) is given with its unit: ``--omega 40deg/s``; an angle may carry its unit too
(``20deg``, ``0.35rad``). Everything past the command line is SI (rad, rad/s).
"""

from __future__ import annotations

import math
import re

from dragfit.errors import InputError
from dragfit.stroke import likely_degrees_note

#: the unit rule, printed by ``dragfit --help`` and quoted in docs/cli.md
RULE = ("Units: a bare number means the same in every command: angles [deg], angular speeds [rad/s] (every "
        "--omega), speeds [m/s] (--tow, --towed), lengths [m], times [s]. The paper's degrees per second take their unit: --omega 40deg/s (Fig. 9); "
        "an angle may carry one too: 20deg, 0.35rad. Files and JSON are SI (rad, rad/s), the unit in every name.")
#: the unit of a bare angular speed, in every command
RATE_UNIT = "rad/s"
#: the unit of a bare angle, in every command
ANGLE_UNIT = "deg"

#: factor to SI of each unit an angle may carry [rad per unit]
ANGLE = {"deg": math.pi / 180.0, "rad": 1.0}
#: factor to SI of each unit an angular speed may carry [rad/s per unit]
RATE = {"deg/s": math.pi / 180.0, "rad/s": 1.0}
#: the unit of a bare speed, in every command
SPEED_UNIT = "m/s"
#: factor to SI of each unit a speed may carry [m/s per unit]
SPEED = {"m/s": 1.0, "cm/s": 0.01, "mm/s": 0.001}

_SUFFIX = re.compile(r"^(?P<number>.*?)\s*(?P<unit>[a-z]+(?:/s)?)$")


def split_unit(text: str) -> tuple[str, str | None]:
    """Return ``text`` split into its number part and its unit suffix (None without one)."""
    text = text.strip()
    match = _SUFFIX.match(text)
    # 'inf', 'nan' and exponents ('1e-3') end in letters but are no units
    if match is None or match["unit"] in ("inf", "nan", "infinity") or not match["number"]:
        return text, None
    return match["number"], match["unit"]


def to_si(number: float, unit: str | None, field: str, units: dict[str, float], default: str) -> float:
    """Return ``number`` given in ``unit`` (``default`` when None) in SI; raise InputError for a foreign unit."""
    unit = default if unit is None else unit
    if unit not in units:
        raise InputError(f"{field}: unknown unit {unit!r}, expected one of {', '.join(units)} "
                         f"(a bare number is in {default})")
    return number * units[unit]


def quantity(text: str, field: str, units: dict[str, float], default: str) -> float:
    """Return the finite number ``text`` (bare: in ``default``, else in its suffix unit) in SI [rad or rad/s]."""
    number, unit = split_unit(str(text))
    try:
        value = float(number)
    except ValueError:
        raise InputError(f"{field}: expected a number with an optional unit ({', '.join(units)}), "
                         f"got {text!r}") from None
    if not math.isfinite(value):
        raise InputError(f"{field}: expected a finite number, got {text!r}")
    return to_si(value, unit, field, units, default)


def in_unit(si_value: float, units: dict[str, float], unit: str) -> float:
    """Return ``si_value`` [rad or rad/s] in ``unit``, rounded as :func:`rounded`."""
    return rounded(si_value / units[unit])


def rounded(value: float) -> float:
    """Return ``value`` to 12 significant digits: a number given in degrees comes back as given
    (degrees(radians(30)) is 29.999999999999996), far above the precision of any result."""
    return float(f"{value:.12g}")


def rate_warning(text: str, field: str) -> str | None:
    """Return a warning for a bare angular speed ``text`` above :data:`dragfit.stroke.LIKELY_DEGREES`, else None."""
    number, unit = split_unit(str(text))
    try:
        values = [abs(float(v)) for v in number.replace(":", ",").split(",") if v.strip()]
    except ValueError:
        return None
    if unit is not None or not values:
        return None
    return likely_degrees_note(field, text, max(values))
