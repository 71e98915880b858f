"""``--added-mass table|strip|none`` of simulate and sweep: the table's identified added mass in the locked
inertia, checked against the strip option it must reproduce when the table carries strip theory's values."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from dragfit.coefficients import make_table, write_table
from dragfit.cli import main
from dragfit.errors import InputError
from dragfit.sim import swim
from dragfit.sim.gaits import FIG9
from dragfit.sim.model import segment_diameters
from dragfit.sim.swim import steady_state_batch, tether
from dragfit.sim.sweep import run_sweep


def with_added_mass(strip, params, C_a=1.0):
    """Return the strip table carrying C_a times strip theory's rho pi d^2 l / 4 as added_mass_N. [kg]"""
    arm = params.arm
    mass = C_a * 1000.0 * math.pi * segment_diameters(arm) ** 2 / 4.0 * arm.segment_length
    return make_table("strip+added", arm, strip.lambda_N, strip.lambda_T, added_mass_N=mass,
                      C_a_N=np.full(arm.n_segments, C_a))


def test_table_with_strip_values_reproduces_the_strip_option(params, strip):
    # second method: --added-mass strip builds the same inertia from the geometry; a table holding
    # exactly those masses must give the same run to rounding (1e-12), free and tethered
    table = with_added_mass(strip, params)
    a, b = swim(FIG9, params, table, added_mass="table"), swim(FIG9, params, table, added_mass="strip")
    assert a.V == pytest.approx(b.V, rel=1e-12) and a.cycles == b.cycles and a.added_mass == "table"
    assert a.V != pytest.approx(swim(FIG9, params, table).V, rel=1e-4)  # the option is live
    ta, tb = tether(FIG9, params, table, added_mass="table"), tether(FIG9, params, table, added_mass=True)
    assert ta.mean_axial_force == pytest.approx(tb.mean_axial_force, rel=1e-12)


def test_more_added_mass_slows_the_start_more(params, strip):
    # physical expectation: a heavier fluid load lowers the first cycle's mean speed monotonically
    first = [swim(FIG9, params, with_added_mass(strip, params, C_a), added_mass="table").cycle_velocity[0]
             for C_a in (0.5, 1.0, 2.0)]
    assert first[0] > first[1] > first[2]


def test_sweep_takes_the_table_option(params, strip):
    table = with_added_mass(strip, params)
    grid = {"amplitude": [math.radians(20)], "offset": [math.radians(30)], "omega": [math.radians(40)]}
    ds = run_sweep(grid, "sculling", params, table, added_mass="table")
    batch = steady_state_batch([FIG9], params, table, added_mass="strip")
    assert ds.attrs["added_mass"] == "table"
    assert float(ds["V"].values.ravel()[0]) == pytest.approx(batch["V"][0], rel=1e-12)


def test_table_without_added_mass_is_refused(params, strip):
    with pytest.raises(InputError, match="added_mass table: table 'strip-theory.*' has no added_mass_N"):
        swim(FIG9, params, strip, added_mass="table")
    with pytest.raises(InputError, match="added_mass: expected one of none, strip, table"):
        swim(FIG9, params, strip, added_mass="potential")


def test_cli_added_mass_choices(params, strip, tmp_path, capsys):
    path = write_table(with_added_mass(strip, params), tmp_path / "t.json")
    base = ["simulate", "--coefficients", str(path), "--amplitude", "20", "--offset", "30", "--omega", "40deg/s", "--json"]
    assert main([*base, "--added-mass", "table"]) == 0
    table_run = json.loads(capsys.readouterr().out)
    assert main([*base, "--added-mass"]) == 0  # alone: strip, as before
    strip_run = json.loads(capsys.readouterr().out)
    assert (table_run["added_mass"], strip_run["added_mass"]) == ("table", "strip")
    assert table_run["V_over_L"] == pytest.approx(strip_run["V_over_L"], rel=1e-12)
    assert main(["simulate", "--amplitude", "20", "--offset", "30", "--omega", "40deg/s", "--coefficients", "strip",
                 "--added-mass", "table"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "has no added_mass_N" in err[0]
