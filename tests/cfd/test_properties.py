"""Property-based tests (hypothesis) of the parsers: generated files, parsed values or a typed error.

Reference: each generated number is parsed independently with Python's ``float`` (correctly
rounded). pandas' C parser is compared with it to 4 ulps (tests/roundoff.py): a parse, not a sum; both
are correctly rounded in practice, the tolerance only guards against a last-bit difference.
"""

import re
import tempfile
import warnings
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

from dragfit.cfd import ingest, openfoam_forces
from dragfit.cfd.ingest import UnmappedZoneWarning
from dragfit.errors import FormatError
from dragfit.geometry import ArmParameters, geometry_record
from tests.roundoff import ulps

SETTINGS = settings(max_examples=50, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
STYLES = ["f{c}-seg{s:02d}", "seg{s:02d}-f{c}", "force-{c}-segment_{s}", "arm-seg-{s}-f{c}", "seg{s}_{c}"]
FORMATS = {"repr": repr, "%.5e": lambda v: "%.5e" % v, "%.7g": lambda v: "%.7g" % v,
           "float32": lambda v: repr(float(np.float32(v)))}
finite = st.floats(-1e6, 1e6, allow_nan=False, allow_infinity=False, width=64)


def _geometry(n):
    return geometry_record("straight", ArmParameters(n_segments=n))


def _ingest(path, n):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnmappedZoneWarning)
        return ingest([path], omega=1.0, geometry=_geometry(n))


@st.composite
def reports(draw):
    n_seg = draw(st.integers(1, 3))
    n_steps = draw(st.integers(1, 6))
    style = draw(st.sampled_from(STYLES))
    fmt = draw(st.sampled_from(sorted(FORMATS)))
    names = [style.format(c=c, s=s) for s in range(1, n_seg + 1) for c in "xyz"]
    order = draw(st.permutations(names + ["flow-time"]))
    dt = draw(st.sampled_from([1e-3, 2.5e-4, 0.01]))
    restart = draw(st.one_of(st.none(), st.integers(1, n_steps)))
    runs = [(1, n_steps)] + ([(restart, n_steps)] if restart else [])
    values = {run: np.array(draw(st.lists(st.lists(finite, min_size=len(names), max_size=len(names)),
                                          min_size=run[1] - run[0] + 1, max_size=run[1] - run[0] + 1)))
              for run in runs}
    newline = draw(st.sampled_from(["\n", "\r\n"]))
    final_newline = draw(st.booleans())
    return n_seg, names, order, dt, runs, values, FORMATS[fmt], newline, final_newline


def _write_report(path, n_seg, names, order, dt, runs, values, fmt, newline, final_newline):
    """Write the file and return the expected forces (n_steps, n_seg, 3) as Python's float parses them."""
    header = ['"generated"', f'"Time Step" "{order[0]} etc.."', "(" + " ".join(f'"{n}"' for n in ["Time Step", *order]) + ")"]
    lines = [*header, " ".join(["0"] * (len(order) + 1))]
    expected = {}
    for (first, last) in runs:
        for row, step in zip(values[(first, last)], range(first, last + 1)):
            text = {n: fmt(float(v)) for n, v in zip(names, row)}
            text["flow-time"] = "%.7g" % (step * dt)
            lines.append(" ".join([str(step), *(text[n] for n in order)]))
            expected[step] = [float(text[n]) for n in names]
    path.write_bytes((newline.join(lines) + (newline if final_newline else "")).encode())
    steps = sorted(expected)
    return np.array([expected[k] for k in steps]).reshape(len(steps), n_seg, 3), np.array(steps) * dt


@SETTINGS
@given(case=reports())
def test_generated_fluent_reports_parse_to_the_written_values(tmp_path, case):
    n_seg = case[0]
    path = tmp_path / "generated.out"
    expected, time = _write_report(path, *case)
    ds = _ingest(path, n_seg)
    np.testing.assert_allclose(ds["force"].values, expected, rtol=ulps(4), atol=0)
    np.testing.assert_allclose(ds["time"].values, [float("%.7g" % t) for t in time], rtol=ulps(4))


@SETTINGS
@given(case=reports(), corruption=st.sampled_from(["text", "nan", "inf", "short", "long"]), where=st.integers(0, 100))
def test_a_corrupted_row_is_a_format_error_naming_its_line(tmp_path, case, corruption, where):
    n_seg = case[0]
    path = tmp_path / "corrupt.out"
    _write_report(path, *case)
    newline = case[7]
    lines = path.read_bytes().decode().split(newline)
    data_rows = [i for i, ln in enumerate(lines) if i >= 4 and ln.strip()]
    i = data_rows[where % len(data_rows)]
    fields = lines[i].split(" ")
    if corruption == "short":
        fields = fields[:-2]
    elif corruption == "long":  # an extra value: pandas would drop it silently on a first row
        fields = fields + ["1.5"]
    else:
        fields[1 + where % (len(fields) - 1)] = {"text": "1.2.3", "nan": "nan", "inf": "-inf"}[corruption]
    lines[i] = " ".join(fields)
    path.write_bytes(newline.join(lines).encode())
    with pytest.raises(FormatError, match=rf"generated.out|corrupt.out: line {i + 1}: "):
        _ingest(path, n_seg)


@SETTINGS
@given(n_time=st.integers(2, 12), layout=st.sampled_from(["v1912", "v2206", "foundation"]),
       cuts=st.lists(st.integers(1, 11), max_size=2), final_newline=st.booleans(), seed=st.integers(0, 2**32 - 1))
def test_generated_openfoam_restarts_keep_the_later_run(n_time, layout, cuts, final_newline, seed):
    with tempfile.TemporaryDirectory() as folder:  # a fresh case per example: restarts must not pile up
        _check_openfoam_restarts(Path(folder), n_time, layout, cuts, final_newline, seed)


def _check_openfoam_restarts(tmp_path, n_time, layout, cuts, final_newline, seed):
    rng = np.random.default_rng(seed)
    time = np.arange(1, n_time + 1) * 3e-5  # mixes notations: 3e-05, 6e-05, 9e-05, 0.00012, ...
    truth = rng.standard_normal((n_time, 3))
    openfoam_forces.write(tmp_path, time, {"seg01": truth}, layout=layout)
    expected = truth.copy()
    # restarts from later and later times (the order of <startTime> folders is the order of the runs);
    # each earlier run went on to the end, and the later one must win where they overlap
    for start in sorted(cuts):
        start = min(start, n_time - 1)
        new = rng.standard_normal((n_time - start, 3))
        openfoam_forces.write(tmp_path, time[start:], {"seg01": new}, layout=layout, start_time=time[start])
        expected[start:] = new
    if not final_newline:
        for path in (tmp_path / "postProcessing").rglob("*.dat"):
            path.write_bytes(path.read_bytes().rstrip(b"\n"))
    ds = _ingest(tmp_path, 1)
    np.testing.assert_array_equal(ds["time"].values, time)
    exact = layout != "foundation"  # Foundation: total = pressure + viscous(= 0), still exact
    np.testing.assert_array_equal(ds["force"].values[:, 0, :], expected) if exact else \
        np.testing.assert_allclose(ds["force"].values[:, 0, :], expected, rtol=ulps(4))
    assert re.search(r"OpenFOAM", ds.attrs["solver"])
