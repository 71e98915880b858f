"""Zone-name mapping: the automatic patterns and the explicit --map syntax."""

import pytest

from dragfit.cfd.mapping import auto_segment, parse_map, parse_patterns, resolve_column, split_report_name
from dragfit.errors import InputError


@pytest.mark.parametrize("name, segment", [
    ("seg01", 1), ("seg10", 10), ("segment_1", 1), ("Segment-3", 3), ("arm-seg-1", 1), ("arm_seg_07", 7),
    ("fx-seg01", 1), ("forces_seg02", 2), ("wall-seg04-shadow", 4), ("base", None), ("arm-total", None),
    ("forces_base", None), ("cd-1", None), ("vessel12", None), ("myseg3", None),
])
def test_auto_segment(name, segment):
    assert auto_segment(name) == segment


def test_a_name_with_two_segments_is_an_error():
    with pytest.raises(InputError, match=r"names several segments \[1, 2\]"):
        auto_segment("seg01-seg02")


@pytest.mark.parametrize("name, expected", [
    ("fx-seg01", ("force", "x", "seg01")), ("seg01-fy", ("force", "y", "seg01")),
    ("force-z-segment_3", ("force", "z", "segment-3")), ("seg02_pressure_y", ("force_pressure", "y", "seg02")),
    ("mz-base", ("moment", "z", "base")), ("seg01_x", ("force", "x", "seg01")),
    ("drag-seg01", (None, None, "drag-seg01")), ("cd-1", (None, None, "cd-1")),
])
def test_split_report_name(name, expected):
    assert split_report_name(name) == expected


def test_parse_map():
    assert parse_map(["armA=1", "tip=10:z", "cap=none", "a=b=3"]) == {
        "armA": (1, None), "tip": (10, "z"), "cap": (None, None), "a=b": (3, None)}
    for bad, message in [("seg01", "expected ZONE=SEGMENT"), ("x=0", "expected 1..n"), ("x=two", "an integer"),
                         ("x=1:w", "component 'w'")]:
        with pytest.raises(InputError, match=message):
            parse_map([bad])
    with pytest.raises(InputError, match="given twice"):
        parse_map(["a=1", "a=2"])


def test_explicit_map_wins_over_the_name_and_by_bare_zone():
    explicit = parse_map(["seg01=2", "wall7=3", "cap=none"])
    assert resolve_column(("seg01", "force", "x"), explicit).segment == 2
    target = resolve_column(("fy-wall7", "", ""), explicit)  # the map names the zone, the name the component
    assert (target.segment, target.quantity, target.component) == (3, "force", "y")
    assert resolve_column(("fx-seg01-cap", "", ""), parse_map(["fx-seg01-cap=none"])).segment is None
    assert resolve_column(("forces_arm:bin3", "force", "x"), {}).segment == 3  # bins of a whole-arm object
    assert resolve_column(("forces_seg01:bin3", "force", "x"), {}).segment is None  # parts of one segment


def test_map_pattern_for_names_the_rules_do_not_know(tmp_path):
    patterns = parse_patterns([r"(?P<component>f[xyz])-wall(?P<segment>\d+)", r"blade_(?P<segment>\d+)"])
    target = resolve_column(("fz-wall12", "", ""), {}, patterns=patterns)
    assert (target.segment, target.quantity, target.component) == (12, "force", "z")
    target = resolve_column(("blade_3", "force_pressure", "y"), {}, patterns=patterns)
    assert (target.segment, target.quantity, target.component) == (3, "force_pressure", "y")
    assert resolve_column(("wall12", "force", "x"), {}, patterns=patterns).segment is None  # full match only
    for bad, message in [("wall(\\d+)", "named group"), ("(?P<segment>", "not a regular expression")]:
        with pytest.raises(InputError, match=message):
            parse_patterns([bad])
