"""The paper's qualitative findings (docs/model.md section 7) as regression tests on the paper's model.

Parametrised over the coefficient tables: the CFD-identified table shipped with the package
("bundled", from cfd_data/) and the strip-theory estimate ("strip"), each under law (1), the paper's
model (the bundled table's best model, the inflow model, moves Fig. 10's optimum offset to 20 deg:
the demo's findings table reports every finding under it, tests/demo). The bundled table's numbers
(V/L of Fig. 9 and the rest) are in tests/demo/expected_results.json, checked by the demo test;
here only the paper's qualitative claims are tested.
"""

import dataclasses
import math

import numpy as np
import pytest

from dragfit.coefficients import load_table, write_table
from dragfit.sim import Sculling, Undulation, steady_state_batch, swim
from dragfit.sim.gaits import FIG9, FIG10_GRID, FIG12

TABLES = ["bundled", "strip"]
deg = math.radians


@pytest.fixture(scope="module", params=TABLES)
def table(request):
    return load_table(request.param)


@pytest.fixture(scope="module")
def fig10(table):
    """V/L (A, psi, omega) over the Fig. 10 grid with psi extended to 45 deg to locate the optimum."""
    A, omega = FIG10_GRID["amplitude"], FIG10_GRID["omega"]
    psi = np.radians(np.arange(10, 46, 5.0))
    gaits = [Sculling(a, p, o) for a in A for p in psi for o in omega]
    out = steady_state_batch(gaits, coefficients=table, law="law1")
    assert out["converged"].all()
    return np.degrees(psi), out["V_over_L"].reshape(len(A), len(psi), len(omega))


def test_fig9_swims_forward_with_positive_velocity_throughout(table):
    # Fig. 9b: positive mean in steady state and, for these parameters, v_b > 0 at every instant of
    # the steady cycle; straight path (y stays at rounding level).
    run = swim(FIG9, coefficients=table)
    last = run.time >= run.time[-1] - FIG9.period + 1e-12
    assert run.converged and run.V > 0
    assert run.velocity[last, 0].min() > 0
    assert np.abs(run.pose[:, 1]).max() < 1e-12 * run.params.L


def test_fig10_velocity_rises_with_omega(fig10):
    # Fig. 10b: V rises with the overall frequency, at every (A, psi) of the grid. A structural check:
    # quadratic drag plus inertia make V proportional to omega for any positive table (time scaling).
    _, V = fig10
    assert np.all(np.diff(V, axis=2) > 0)


def test_fig10_optimum_offset_is_near_30_deg(fig10):
    # Fig. 10a: the maximum over psi (searched over 10..45 deg) lies within 5 deg of 30 deg
    # everywhere, the finding's own criterion (validate/findings.py). Measured with the bundled
    # layered k=-1 table: 30 deg for A = 5..20 deg, 35 deg for A = 25 deg, where V/L at 30 and
    # 35 deg differ by 0.1 % (the curve is flat there).
    psi, V = fig10
    best = psi[V.argmax(axis=1)]
    assert np.all((best >= 25) & (best <= 35))


def test_fig10_amplitude_matters_much_less_than_offset(fig10):
    # Fig. 10a: "a very limited effect" of A. Measured as the relative spread of V/L over A (at fixed
    # psi, omega, psi within the paper's 10..30 deg) against the spread over psi (fixed A, omega):
    # the A effect must be less than half the psi effect (bundled 13 % / 27 %, strip 8 % / 26 %).
    psi, V = fig10
    V = V[:, psi <= 30]
    spread_A = ((V.max(0) - V.min(0)) / V.mean(0)).mean()
    spread_psi = ((V.max(1) - V.min(1)) / V.mean(1)).mean()
    assert spread_A < 0.5 * spread_psi


def test_fig11_undulation_beats_sculling_for_suitable_k_and_B(table):
    # Fig. 11 / 12: at A = 5 deg, psi = 20 deg, omega = 40 deg/s some (k, B) swims faster than
    # sculling alone, and the Fig. 12 parameters do.
    base = steady_state_batch([Sculling(deg(5), deg(20), deg(40))], coefficients=table)["V_over_L"][0]
    grid = [Undulation(deg(5), deg(20), deg(40), deg(B), k, deg(20)) for B in (5, 10, 15) for k in (0.4, 0.8, 1.2)]
    und = steady_state_batch(grid, coefficients=table)["V_over_L"]
    assert und.max() > 1.5 * base
    assert steady_state_batch([FIG12], coefficients=table)["V_over_L"][0] > base


def test_the_simulator_reads_the_table(tmp_path, table):
    # A table with other coefficients changes the result; the same table through a file gives the
    # same result bit for bit (the simulator takes nothing else from elsewhere).
    path = write_table(table, tmp_path / "t.json")
    same = steady_state_batch([FIG9], coefficients=str(path))["V"][0]
    assert same == steady_state_batch([FIG9], coefficients=table)["V"][0]
    seg = table.segments.copy()
    seg["lambda_N"] = seg["lambda_N"] * 2
    for column in ("lambda_N_norm", "lambda_N_ci_low", "lambda_N_ci_high"):  # the derived columns with it
        seg[column] = seg[column] * 2
    heavier = dataclasses.replace(table, segments=seg, laws={})   # laws fitted with other coefficients go
    assert steady_state_batch([FIG9], coefficients=heavier)["V"][0] != pytest.approx(same, rel=1e-3)
