"""The fitted-exponent drag law as a simulator variant (issue 15, item 6): n = 2 is eq. 1 exactly, and
n != 2 breaks the exact V proportional to omega scaling of the quadratic law."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from dragfit.cli import main
from dragfit.laws import FluidModel, PowerLawDrag, QuadraticDrag
from dragfit.laws.formulas import ROW
from dragfit.sim import swim
from dragfit.sim.gaits import FIG9, Sculling
from dragfit.sim.integrate import fluid_loads


def exponent_doc(n_N, n_T, table):
    """Return a dragfit.exponent/1 document with exponents n_N, n_T on every segment (lambda_n = the table's)."""
    rows = {c: [{"segment": i + 1, "n": float(n), "lambda_n": float(lam)} for i, (n, lam) in
                enumerate(zip(np.broadcast_to(n_c, (10,)), getattr(table, f"lambda_{c}")))]
            for c, n_c in (("N", n_N), ("T", n_T))}
    return {"schema": "dragfit.exponent/1", "F_N": {"segments": rows["N"]}, "F_T": {"segments": rows["T"]}}


def test_exponent_two_is_the_quadratic_law():
    # the power law at n = 2 against eq. 1, on random velocities: the same bytes (the signed power is
    # x|x| by multiplication at n = 2, not pow)
    rng = np.random.default_rng(0)
    w, angle = rng.standard_normal((5, 21, 2)), rng.uniform(0, 2 * np.pi, (5, 21))
    tangent = np.stack([np.cos(angle), np.sin(angle)], axis=-1)
    lam_T, lam_N = rng.uniform(0, 1, 21), rng.uniform(0, 1, 21)
    power = FluidModel("law_n", (PowerLawDrag(lam_N, lam_T, np.full(21, 2.0), np.full(21, 2.0)),))
    quadratic = FluidModel("law1", (QuadraticDrag(lam_N, lam_T),))
    rows = [np.broadcast_to(m.rows(np.zeros(21)), (5, 21, len(ROW))) for m in (power, quadratic)]
    np.testing.assert_array_equal(fluid_loads(w, tangent, rows[0], np.zeros((5, 21)))[0],
                                  fluid_loads(w, tangent, rows[1], np.zeros((5, 21)))[0])


def test_fitted_law_at_n2_swims_as_the_table(params, strip):
    # the power law at n = 2 is law (1): the same run
    doc = exponent_doc(2.0, 2.0, strip)
    assert swim(FIG9, params, strip, exponents=doc).V == pytest.approx(swim(FIG9, params, strip).V, rel=1e-12)


def test_exponents_below_two_break_the_omega_scaling(params, strip):
    # eq. 1 makes V exactly proportional to omega (time rescales, forces scale as v^2); a law with
    # n = 1.8 does not: doubling omega then less than doubles V
    doc = exponent_doc(1.8, 1.5, strip)
    gaits = [Sculling(math.radians(20), math.radians(30), math.radians(w)) for w in (40, 80)]
    quadratic = [swim(g, params, strip).V for g in gaits]
    power = [swim(g, params, strip, exponents=doc).V for g in gaits]
    assert quadratic[1] / quadratic[0] == pytest.approx(2.0, rel=1e-5)
    assert abs(power[1] / power[0] - 2.0) > 0.01


def test_simulate_takes_an_exponent_file(strip, tmp_path, capsys):
    path = tmp_path / "exponent.json"
    path.write_text(json.dumps(exponent_doc(1.8, 1.5, strip)))
    args = ["simulate", "--coefficients", "strip", "--amplitude", "20", "--offset", "30", "--omega", "40deg/s", "--json"]
    assert main([*args, "--exponent", str(path)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["law"] == "law_n"
    assert main([*args, "--exponent", str(tmp_path / "missing.json")]) == 2
    assert "missing.json: no such file; expected a speed-exponent fit" in capsys.readouterr().err


@pytest.mark.parametrize("command", [["simulate", "--amplitude", "20", "--offset", "30", "--omega", "1"],
                                     ["sweep", "--amplitude", "20", "--offset", "30", "--omega", "1", "--out", "s.nc"],
                                     ["export", "mujoco", "--coefficients", "bundled", "--out", "mj"]])
def test_law_n_without_its_exponents_names_the_option(command, tmp_path, monkeypatch, capsys):
    # the message once ended "...: exponents", a library parameter; the command line names its option
    from dragfit.cli import main

    monkeypatch.chdir(tmp_path)
    assert main([*command, "--law", "law_n"]) == 2
    lines = capsys.readouterr().err.splitlines()  # sweep's count of runs may come first
    assert lines[-1].startswith("dragfit: error: --law: 'law_n' needs the exponent fit (dragfit.exponent/1): "
                                "--exponent FILE") and len(lines) <= 2
    assert list(tmp_path.iterdir()) == []
