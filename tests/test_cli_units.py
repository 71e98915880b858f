"""The command line's unit rule, its help, its start-up and the small JSON defects of issue 14.

Each check names what it guards. No timing here (benchmarks/bench_cli.py measures the start-up);
what is checked is the cause of a slow start: which modules `dragfit --help`, `import dragfit.sim`
and `dragfit simulate` import.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pytest

import dragfit
from dragfit.cli import COMMANDS, build_parser, docs_path, main, negative_values
from dragfit.cli.units import ANGLE, RATE, RULE, in_unit, quantity, split_unit
from dragfit.errors import InputError
from tests.roundoff import ulps


@pytest.mark.parametrize("text, units, default, expected", [
    ("20", ANGLE, "deg", math.radians(20)),           # bare: the option's unit
    ("20deg", ANGLE, "deg", math.radians(20)),
    ("0.35rad", ANGLE, "deg", 0.35),
    ("1", RATE, "rad/s", 1.0),                        # every --omega: rad/s
    ("57.3deg/s", RATE, "rad/s", math.radians(57.3)),
    ("1rad/s", RATE, "deg/s", 1.0),
    ("-1.5e1 deg", ANGLE, "deg", math.radians(-15)),  # exponent and a space are no unit
    ("1e-3", RATE, "rad/s", 1e-3),
])
def test_quantity_converts_to_si(text, units, default, expected):
    # one multiplication by the factor, against math.radians' own: a few roundings (tests/roundoff.py)
    assert quantity(text, "--x", units, default) == pytest.approx(expected, rel=ulps(4))


@pytest.mark.parametrize("text, message", [
    ("20m", "--x: unknown unit 'm', expected one of deg, rad"),
    ("20deg/s", "--x: unknown unit 'deg/s'"),          # a rate is no angle
    ("abc", "--x: expected a number with an optional unit"),
    ("inf", "--x: expected a finite number"),
])
def test_quantity_rejects_with_the_field(text, message):
    with pytest.raises(InputError, match=message.replace("(", r"\(").replace("/", "/")):
        quantity(text, "--x", ANGLE, "deg")


def test_split_unit_and_rounding():
    assert split_unit("5:25:5deg") == ("5:25:5", "deg")
    assert split_unit("0.7,1rad/s") == ("0.7,1", "rad/s")
    assert split_unit("nan") == ("nan", None)
    # degrees(radians(30)) is 29.999999999999996; 12 significant digits give 30 back
    assert in_unit(math.radians(30), ANGLE, "deg") == 30.0


def test_negative_values_join_their_option():
    # argparse reads "-5:5:5" as an option ("expected one argument"); joined it is a value
    assert negative_values(["sweep", "--amplitude", "-5:5:5", "--json"]) == ["sweep", "--amplitude=-5:5:5", "--json"]
    assert negative_values(["--offset=-3", "-h"]) == ["--offset=-3", "-h"]


def test_negative_list_gets_dragfit_message(capsys, tmp_path):
    code = main(["sweep", "--amplitude", "-5:5:5", "--offset", "30", "--omega", "40deg/s", "--out", str(tmp_path / "s.nc")])
    err = capsys.readouterr().err
    assert code == 2 and err.startswith("dragfit: error: --amplitude: expected a positive value [deg]")
    assert "expected one argument" not in err and not (tmp_path / "s.nc").exists()


def _actions(parser: argparse.ArgumentParser, prog=""):
    for action in parser._actions:  # argparse keeps no public list of a parser's options
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                yield from _actions(sub, f"{prog} {name}")
        else:
            yield prog, action


#: metavars of options that take a number (the rest take names, paths or lists of names)
NUMERIC = {"DEG", "DEG_PER_S", "RAD_S", "RAD_PER_S", "N", "TOL", "SECONDS", "KG_PER_M3", "WAVES", "LEVEL"}


def test_every_number_shows_its_unit():
    """`--help` of every command gives the unit of every number in brackets ([-] for pure numbers)."""
    checked = 0
    for prog, action in _actions(build_parser()):
        if action.metavar in NUMERIC or (action.metavar == "LIST" and "sweep" in prog and action.dest != "format"):
            checked += 1
            assert "[" in action.help and "]" in action.help, f"dragfit{prog} {action.option_strings}: {action.help}"
    assert checked >= 25  # every numeric option of the eight commands was looked at


def test_rule_in_top_level_help_and_docs(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert " ".join(RULE.split()) in out
    assert "docs/" in out and str(docs_path()) in out  # the source tree's docs folder, found from the package
    for name in COMMANDS:
        assert name in out


def test_help_of_a_wheel_install_says_where_the_pages_are(monkeypatch, capsys):
    # a wheel carries no docs/: the help names the sdist of this version, how to fetch it, and the page
    # this command line's reference prints (it once said "docs/ of the source tree" and no more)
    import dragfit
    import dragfit.cli as cli

    monkeypatch.setattr(cli, "docs_path", lambda: None)
    with pytest.raises(SystemExit):
        main(["--help"])
    out = " ".join(capsys.readouterr().out.split())
    assert f"docs/ of dragfit-{dragfit.__version__}.tar.gz" in out
    assert f"pip download --no-deps --no-binary :all: dragfit=={dragfit.__version__}" in out
    assert "python3 -m dragfit.cli.reference" in out


def test_help_imports_no_heavy_stack():
    """`dragfit --help` must not import the numeric stack: the cause of its 1.8 s start (issue 14)."""
    code = ("import sys, contextlib, io\nfrom dragfit.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n    try: main(['--help'])\n    except SystemExit: pass\n"
            "print(json.dumps(sorted(m for m in ('numpy', 'pandas', 'xarray', 'trimesh', 'numba', 'scipy', 'matplotlib')"
            " if m in sys.modules)))")
    out = subprocess.run([sys.executable, "-c", "import json\n" + code], capture_output=True, text=True, check=True)
    assert json.loads(out.stdout) == []


#: What a simulation never uses: the fits (scipy.optimize), the statistics (scipy.stats) and NetCDF
#: (xarray, which brings its file engines). Imported at start-up they cost over 1 s (-X importtime),
#: all that a whole `dragfit simulate` process of the Fig. 9 gait may take (benchmarks/bench_cli.py).
NOT_FOR_A_SIMULATION = ("scipy.optimize", "scipy.stats", "xarray")


def _modules_after(code: str) -> list[str]:
    """Return ``sorted(sys.modules)`` of a fresh interpreter after ``code``, on the dragfit under test."""
    root = str(Path(dragfit.__file__).resolve().parents[1])
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(p for p in (root, os.environ.get("PYTHONPATH")) if p)}
    code += "\nimport json, sys\nprint(json.dumps(sorted(m for m in sys.modules)))"
    out = subprocess.run([sys.executable, "-c", code], env=env, cwd=root, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.splitlines()[-1])


def test_import_sim_loads_no_fit_statistics_or_netcdf():
    """`import dragfit.sim` (the swimmer of docs/model.md sections 5-6) imports none of
    NOT_FOR_A_SIMULATION: the laws it evaluates import their fits' scipy.optimize, and the
    coefficient package its NetCDF reader's xarray, inside the functions that fit or read.
    ``python3 -X importtime -c "import dragfit.sim"`` shows what brought one in."""
    modules = _modules_after("import dragfit.sim")
    assert "dragfit.sim" in modules
    assert [m for m in NOT_FOR_A_SIMULATION if m in modules] == []


def test_simulate_loads_no_fit_statistics_or_netcdf_under_any_bundled_model():
    """`dragfit simulate` (docs/cli.md, dragfit simulate) of the Fig. 9 gait, through the console
    script's entry point (``dragfit.cli:main`` reading sys.argv), under the table's best model and
    under every model the bundled table carries (``--law NAME``), imports none of
    NOT_FOR_A_SIMULATION: it reads the JSON table and integrates, it fits nothing, makes no
    interval and writes no NetCDF. Each run takes two periods (``--max-cycles 2``): the same
    short-run path on the numpy integrator as the Fig. 9 run to steady state, in a fraction of
    its time."""
    from dragfit.coefficients import load_table, table_models

    runs = [[], *(["--law", name] for name in table_models(load_table("bundled")))]
    fig9 = ["simulate", "--amplitude", "20", "--offset", "30", "--omega", "40deg/s", "--max-cycles", "2", "--json"]
    code = ("import contextlib, io, sys\nfrom dragfit.cli import main\n"
            f"for extra in {runs!r}:\n"
            f"    sys.argv = ['dragfit', *{fig9!r}, *extra]\n"
            "    with contextlib.redirect_stdout(io.StringIO()):\n"
            "        assert main() == 0, extra")
    modules = _modules_after(code)
    assert "dragfit.sim.swim" in modules and len(runs) > 2
    assert [m for m in NOT_FOR_A_SIMULATION if m in modules] == []


def test_units_give_the_same_run(capsys):
    """20deg / 30deg / 40deg/s and the same values in rad, rad/s give the identical run (JSON in SI)."""
    main(["simulate", "--amplitude", "20", "--offset", "30", "--omega", "40deg/s", "--coefficients", "strip", "--json"])
    bare = json.loads(capsys.readouterr().out)
    main(["simulate", "--amplitude", "20deg", "--offset", f"{math.radians(30)!r}rad",
          "--omega", f"{math.radians(40)!r}rad/s", "--coefficients", "strip", "--json"])
    units = json.loads(capsys.readouterr().out)
    assert units == bare
    assert bare["offset_deg"] == 30.0 and bare["omega_deg_s"] == 40.0   # not 29.999999999999996


def test_tethered_json_has_no_swimming_speed(capsys):
    main(["simulate", "--amplitude", "20", "--offset", "30", "--omega", "57.3deg/s", "--tethered",
          "--coefficients", "strip", "--json"])
    run = json.loads(capsys.readouterr().out)
    assert "V_over_L" not in run and "V" not in run and run["mean_axial_force"] > 0


def test_single_run_starts_on_numpy_and_hands_long_runs_to_the_kernel():
    """`dragfit simulate` integrates a short run on numpy (no numba start-up) and a run that needs
    more than QUICK_STEPS on the compiled kernel; either way the run is swim()'s to 1e-12 (the
    engines' agreement, tests/sim/test_dynamics.py) with the same period count."""
    from argparse import Namespace

    from dragfit.cli.simulate import QUICK_STEPS, swim_once
    from dragfit.coefficients import load_table
    from dragfit.sim.gaits import FIG9
    from dragfit.sim.swim import swim

    table = load_table("strip")
    for steps in (140, 560):  # 16 quick periods at 140 steps, 4 at 560: Fig. 9 settles in 8
        args = Namespace(added_mass=False, law=None, steps=steps, max_cycles=60)
        got = swim_once(FIG9, table, args, 1e-6)
        ref = swim(FIG9, coefficients=table, steps_per_cycle=steps, max_cycles=60)
        assert got.cycles == ref.cycles == 8 and got.converged
        assert got.V == pytest.approx(ref.V, rel=1e-12)
        assert (got.cycles <= QUICK_STEPS // steps) == (steps == 140)


def test_sweep_json_degrees_as_given_and_tethered_rows_without_speed(capsys, tmp_path):
    main(["sweep", "--amplitude", "20", "--offset", "30", "--omega", "40deg/s", "--coefficients", "strip",
          "--out", str(tmp_path / "s.nc"), "--json"])
    run = json.loads(capsys.readouterr().out)["runs"][0]
    assert (run["amplitude_deg"], run["offset_deg"], run["omega_deg_s"]) == (20.0, 30.0, 40.0)
    main(["sweep", "--amplitude", "10", "--offset", "20,30", "--omega", "57.3deg/s", "--tethered", "--coefficients",
          "strip", "--out", str(tmp_path / "t.nc"), "--json"])
    rows = json.loads(capsys.readouterr().out)["runs"]
    assert all("V_over_L" not in r and r["mean_axial_force"] > 0 for r in rows)


def _omega_options(parser, prog=""):
    for prog, action in _actions(parser):
        if action.dest == "omega":
            yield prog.strip(), action


def test_a_bare_omega_means_rad_s_in_every_command():
    """The unit rule (issue 22.3): every --omega of every command names rad/s in its help, and the
    commands that take a gait read a bare number as rad/s: the same run as 'rad/s' spelled out."""
    found = dict(_omega_options(build_parser()))
    assert set(found) == {"ingest", "cfd setup", "simulate", "sweep"}
    for prog, action in found.items():
        assert "[rad/s]" in action.help and "deg/s]" not in action.help, (prog, action.help)
        assert "RAD" in (action.metavar or "LIST") or action.metavar == "LIST", (prog, action.metavar)


def test_bare_and_rad_s_give_the_same_run_and_deg_s_needs_its_unit(capsys, tmp_path):
    base = ["--amplitude", "20", "--offset", "30", "--coefficients", "strip", "--tethered", "--json"]
    runs = {}
    for label, omega in (("bare", "0.7"), ("rad/s", "0.7rad/s"), ("deg/s", f"{math.degrees(0.7)!r}deg/s")):
        assert main(["simulate", *base, "--omega", omega]) == 0
        runs[label] = json.loads(capsys.readouterr().out)
    assert runs["bare"] == runs["rad/s"]
    assert runs["deg/s"]["omega_rad_s"] == pytest.approx(0.7, rel=ulps(4))  # to degrees and back: a few roundings
    assert main(["sweep", *base[:-1], "--omega", "0.7", "--out", str(tmp_path / "s.nc"), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["runs"][0]["omega_deg_s"] == pytest.approx(math.degrees(0.7), rel=1e-11)


def test_a_bare_omega_that_looks_like_degrees_is_warned(capsys):
    """--omega 40 is 40 rad/s now: a run of its own, with a warning naming the paper's spelling."""
    assert main(["simulate", "--amplitude", "20", "--offset", "30", "--omega", "40", "--tethered",
                 "--coefficients", "strip"]) == 0
    err = capsys.readouterr().err
    assert "dragfit: warning: --omega 40: read as 40 rad/s (2292 deg/s)" in err and "--omega 40deg/s" in err
    assert main(["simulate", "--amplitude", "20", "--offset", "30", "--omega", "40deg/s", "--tethered",
                 "--coefficients", "strip"]) == 0
    assert "warning" not in capsys.readouterr().err


@pytest.mark.parametrize("argv, message", [
    (["simulate", "--amplitude", "20", "--ofset", "30", "--omega", "1"], "simulate: unknown option --ofset; did you "
                                                                          "mean --offset?"),
    (["cfd", "setup", "straight", "--omega", "1", "--resolutoin", "smoke", "--out", "c"], "cfd setup: unknown option "
                                                                                          "--resolutoin; did you mean "
                                                                                          "--resolution?"),
    (["mesh", "straight", "--zzz", "1"], "mesh: unknown option --zzz; see 'dragfit mesh --help'"),
    (["ingest", "README.md", "--out", "x.nc"], "README.md: not a force file"),  # not "--omega: missing"
])
def test_a_mistyped_option_or_a_wrong_file_says_so_first(capsys, argv, message):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"dragfit: error: {message}") and err.count("\n") == 1, err


def test_np_has_one_default_the_case_keeps(tmp_path):
    """`--np` was 2 at set-up and 1 at run; now set-up writes 1 unless told, and run takes what the case says."""
    from dragfit.cfd.openfoam_run import set_up_ranks

    parser = build_parser(["cfd"])
    setup = parser.parse_args(["cfd", "setup", "straight", "--omega", "1", "--out", str(tmp_path / "a")])
    run = parser.parse_args(["cfd", "run", str(tmp_path / "a")])
    assert setup.np == "1" and run.np is None
    for ranks in ("1", "3"):
        assert main(["cfd", "setup", "straight", "--omega", "1", "--resolution", "smoke", "--set", "n_sucker_pairs=0",
                     "--np", ranks, "--out", str(tmp_path / ranks)]) == 0
        assert set_up_ranks(tmp_path / ranks) == int(ranks)
