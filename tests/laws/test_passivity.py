"""Passive by construction (docs/model.md section 4): random closed pumping cycles never get work out of the water.

The inflow model stores S = 1/2 m_w u^2 in the water it set moving, and the power into the water
less dS/dt is lambda'_N |w|^3 + m_w (|v| / L) u^2 >= 0; the coupling's work is bounded by the drag's
dissipation while |kappa_c|^3 <= (27/4) lambda_T lambda'_N^2. So from still water the work the water
has received, the integral of P_in = -(F_N v_N + F_T v_T) from 0 to t, is never negative (it is at
least S(t) >= 0), whatever the motion. This drives random closed cycles through every path that
integrates the memory state, with the coupling at 0.999 of its bound and alpha up to 0.95 (the fit's
bound): the prescribed kinematics of the fits and the validation (hypothesis), the simulator's
numpy and compiled free swimmer and its held (tethered and towed) swimmer, the MuJoCo script and
the PyElastica forcing. The same check finds work out of the water for the present memory at
alpha = 0.95 on a cycle found by a search, and for a coupling 1.5 times its bound: it can fail.

The tolerance of "never negative" is 1e-9 of the work received by the end: the trapezoid rule on
the sampled power (and the integrators' own error) is below that at these samplings, while a
violation is of order one (the negative controls lose 29 % and more of their gross work).
"""

import math
import sys

import numpy as np
import pytest
import xarray as xr
from hypothesis import given, settings, strategies as st

from dragfit.coefficients import load_table
from dragfit.laws import Coupling, FluidModel, Inflow, QuadraticDrag, WakeDrag
from dragfit.sim import integrate
from dragfit.sim.gaits import Sculling, Undulation
from dragfit.sim.model import SwimmerParameters
from dragfit.sim.swim import swim

N = 10
#: Relative slack of "the work received is never negative": far below a violation (order one).
SLACK = 1e-9


@pytest.fixture(scope="module")
def table():
    return load_table("bundled")


def coupling_bound(lambda_T, lambda_N) -> np.ndarray:
    """Return the largest |kappa_c| [kg/m] the proof allows with lambda'_N >= lambda_N: ((27/4) lambda_T lambda_N^2)^(1/3)."""
    return (27.0 / 4.0 * np.asarray(lambda_T) * np.asarray(lambda_N) ** 2) ** (1.0 / 3.0)


def random_model(table, rng, n=N, factor=0.999, alpha_max=0.95, kappa_min=0.05) -> FluidModel:
    """The inflow model with random alpha in [0, alpha_max], kappa in [kappa_min, 3] and the coupling at ``factor``
    of its bound. The simulator's paths take alpha <= 0.6, kappa >= 0.2 (the fitted 0.16-0.41 and 0.16-0.42): at
    alpha = 0.95 and kappa = 0.05 its automatic RK4 steps follow a memory some 10^4 times stiffer, millions a period."""
    lam_N, lam_T = np.resize(table.lambda_N, n), np.resize(table.lambda_T, n)
    alpha = rng.uniform(0.0, alpha_max, n)
    kappa = np.exp(rng.uniform(math.log(kappa_min), math.log(3.0), n))
    sign = rng.choice([-1.0, 1.0], n)
    return FluidModel("inflow", (QuadraticDrag(lam_N, lam_T), Inflow(lam_N, alpha, kappa),
                                 Coupling(factor * sign * coupling_bound(lam_T, lam_N))))


def random_cycle(rng, t, period, n, scale=0.2):
    """Return v_N, v_T (time, n) [m/s]: periodic, four random harmonics and a random mean each."""
    out = []
    for _ in range(2):
        k = np.arange(1, 5)[:, None, None]
        a, b = rng.normal(size=(2, 4, 1, n)) / k
        phase = 2.0 * np.pi * k * t[None, :, None] / period
        out.append(scale * (rng.normal(0.0, 0.5, n) + (a * np.sin(phase) + b * np.cos(phase)).sum(axis=0)))
    return out


def kinematics(t, v_N, v_T, radius) -> xr.Dataset:
    """The prescribed kinematics FluidModel.forces reads, for bodies at ``radius`` [m] from their base."""
    zeros = np.zeros_like(v_N)
    return xr.Dataset({"velocity_N": (("time", "segment"), v_N), "velocity_T": (("time", "segment"), v_T),
                       "dvdt_N": (("time", "segment"), zeros), "omega": ("time", np.zeros(t.size)),
                       "centre_x": ("segment", radius), "centre_y": ("segment", np.zeros(radius.size))},
                      coords={"time": t}, attrs={"stroke_rad": 1.0})


def received(t, power) -> np.ndarray:
    """Return the work the water has received from t[0] [J], trapezoids of the power into it (time, ...) [W]."""
    steps = 0.5 * (power[1:] + power[:-1]) * np.diff(t).reshape(-1, *([1] * (power.ndim - 1)))
    return np.concatenate([np.zeros((1, *power.shape[1:])), np.cumsum(steps, axis=0)])


def assert_never_negative(work):
    """The received work (time, ...) is never below -SLACK of its end value, body by body."""
    work = np.asarray(work)
    floor = -SLACK * np.abs(work[-1])
    assert np.all(work[-1] > 0) and np.all(work >= floor), float(np.min(work / np.abs(work[-1])))


@settings(max_examples=20, deadline=None)
@given(seed=st.integers(0, 2 ** 32 - 1))
def test_prescribed_kinematics_never_give_work_out(table, seed):
    # the path of the fits and the validation (FluidModel.forces: the sampled state history)
    rng = np.random.default_rng(seed)
    period = rng.uniform(0.2, 2.0)
    t = np.linspace(0.0, 3.0 * period, 6001)
    model = random_model(table, rng)
    v_N, v_T = random_cycle(rng, t, period, N)
    F_N, F_T = model.forces(kinematics(t, v_N, v_T, rng.uniform(0.01, 0.2, N)))
    assert_never_negative(received(t, -(F_N * v_N + F_T * v_T)))


#: A cycle on which the present memory at alpha = 0.95 gets net work out of the water (found by a
#: Nelder-Mead search over the mean, four harmonics of v_N [0.1 m/s] and the relaxation length's log):
#: the period's net work is -29.5 % of its gross work; at alpha = 0.9 the search came within 0.3 %
#: of zero but not below (docs/model.md section 4).
COUNTEREXAMPLE = {"log_length": -2.92, "mean": 3.34, "harmonics": [0.38, -2.53, 0.97, -0.59, -0.32, 0.30, -0.79, 0.10]}


def counterexample_cycle(t):
    c = COUNTEREXAMPLE
    v = c["mean"] + sum(c["harmonics"][2 * k] * np.sin(2 * np.pi * (k + 1) * t) +
                        c["harmonics"][2 * k + 1] * np.cos(2 * np.pi * (k + 1) * t) for k in range(4))
    return 0.1 * v[:, None]


def test_the_check_finds_work_out_of_the_water_where_there_is_some():
    # the present memory at alpha = 0.95 on the counterexample (period 1 s, its relaxation length
    # kappa 2A r = exp(-2.92) m) and a coupling 1.5 times its bound on a mostly tangential cycle: the
    # last period's net work is negative; the inflow model on the same cycle, and the coupling at its
    # bound, get none out
    t = np.linspace(0.0, 3.0, 30001)
    v = counterexample_cycle(t)
    last = t >= 2.0
    net = {}
    for law in (WakeDrag([0.1], [0.95], [math.exp(COUNTEREXAMPLE["log_length"])]),
                Inflow([0.1], [0.95], [math.exp(COUNTEREXAMPLE["log_length"])])):
        model = FluidModel(law.name, (QuadraticDrag([0.1], [0.05]), law))
        kin = kinematics(t, v, np.zeros_like(v), np.ones(1))
        power = -(model.forces(kin)[0] * v)[:, 0]
        net[law.name] = np.trapezoid(power[last], t[last]) / np.trapezoid(np.abs(power[last]), t[last])
    assert net["wake"] < -0.25 and net["inflow"] > 0.25
    # the coupling: v_T = s v_N with s = sqrt(|kappa_c| / (3 lambda_T)), where kappa_c w^2 v_T beats the drag most
    lam_N, lam_T = 0.1, 0.05
    for factor, sign in ((1.5, -1.0), (0.999, 1.0)):
        kappa = factor * coupling_bound(lam_T, lam_N)
        v_N = 0.1 * np.sin(2 * np.pi * t)[:, None]
        v_T = math.sqrt(kappa / (3 * lam_T)) * np.abs(v_N)
        model = FluidModel("coupled", (QuadraticDrag([lam_N], [lam_T]), Coupling([kappa])))
        F_N, F_T = model.forces(kinematics(t, v_N, v_T, np.ones(1)))
        work = received(t, -(F_N * v_N + F_T * v_T))[-1, 0]
        assert np.sign(work) == sign, factor


@pytest.mark.parametrize("engine", ["numpy", "numba"])
def test_the_free_swimmer_never_gives_work_out(table, engine):
    # the simulator's free runs (the memory integrated with the swimmer's motion, through the water):
    # random undulating gaits, the fluid's power on the bodies recorded at every step, both limits at
    # each step start; the water's received work by trapezoids per step
    rng = np.random.default_rng(28)
    params = SwimmerParameters()
    for _ in range(2):
        model = random_model(table, rng, alpha_max=0.6, kappa_min=0.2).swimmer(params.n_arms)
        gait = Undulation(*np.radians(rng.uniform([5, 10, 30], [25, 40, 80])), np.radians(rng.uniform(5, 20)),
                          rng.uniform(0.2, 2.0), np.radians(rng.uniform(0, 90)))
        run = swim(gait, params, fluid=model, steps_per_cycle=None, max_cycles=4, rtol=0.0, atol=1e-12,
                   engine=engine)
        h = run.time[1] - run.time[0]
        right, left = run.drag_power[:, 0], run.drag_power[:, 1]
        work = np.concatenate([[0.0], np.cumsum(-0.5 * h * (right[:-1] + left[1:]))])
        assert_never_negative(work)


def test_the_held_swimmer_never_gives_work_out(table):
    # the tethered and towed swimmer's periodic state (dragfit.sim.integrate.tethered_wake): the mean
    # power into the water over the period, body by body (its storage returns to its start)
    rng = np.random.default_rng(280)
    params = SwimmerParameters()
    model = random_model(table, rng, alpha_max=0.6, kappa_min=0.2).swimmer(params.n_arms)
    gaits = [Undulation(*np.radians(rng.uniform([5, 10, 30], [25, 40, 80])), np.radians(rng.uniform(5, 20)),
                        rng.uniform(0.2, 2.0), np.radians(rng.uniform(0, 90))) for _ in range(2)]
    shape = integrate.cycle_shape(params, gaits, model, None)
    speeds = np.array([0.0, 0.1])                                           # tethered, towed
    wake = integrate.tethered_wake(shape, speeds)
    twist = integrate.held_twist(shape, speeds)
    power = np.empty(shape.centre.shape[:4])
    for n in range(shape.steps_per_cycle):
        for s in range(3):
            w, _ = integrate.body_velocities(twist, shape.rot_centre[n, s], shape.centre_dot[n, s],
                                             shape.angle_dot[n, s])
            f, _, _ = integrate.fluid_loads(w, shape.tangent[n, s], shape.rows, wake[n, s])
            power[n, s] = -(f * w).sum(axis=-1)
    mean = integrate.simpson_mean(power, shape.step, shape.period)            # (R, n_body) [W]
    assert np.all(mean.sum(axis=1) > 0)
    assert np.all(mean >= -SLACK * mean.sum(axis=1, keepdims=True))          # the tethered body: 0


def test_mujoco_never_gives_work_out(table, tmp_path):
    # the MuJoCo script's free swimmer (its own RK4 on the memory states, the fluid's power on the
    # bodies from its passive callback at every step start)
    pytest.importorskip("mujoco", reason="mujoco not installed (pip install 'dragfit[mujoco]')")
    import mujoco

    from dragfit.sim.mujoco_export import export_mujoco

    rng = np.random.default_rng(2800)
    params = SwimmerParameters()
    model = random_model(table, rng, alpha_max=0.6, kappa_min=0.2).swimmer(params.n_arms)
    written = export_mujoco(table, tmp_path, fluid=model)
    sys.path.insert(0, str(tmp_path))
    try:
        import importlib

        for name in ("simulate", "dragfit_formulas", "dragfit_stroke"):
            sys.modules.pop(name, None)
        simulate = importlib.import_module("simulate")
        mj = simulate.load_model(written["mjcf"])
        gait = simulate.Sculling(*np.radians(rng.uniform([10, 10], [25, 40])), rng.uniform(0.5, 1.5))
        trace = []
        simulate.run(mj, gait, steps=simulate.model_steps(mj, gait), trace=trace, cycles=2)
    finally:
        sys.path.remove(str(tmp_path))
        mujoco.set_mjcb_passive(None)
        for name in ("simulate", "dragfit_formulas", "dragfit_stroke"):
            sys.modules.pop(name, None)
    t, power = np.array(trace).T
    assert_never_negative(received(t, -power))


def test_pyelastica_never_gives_work_out(table):
    # the PyElastica forcing with the model (its memory state advanced at every force evaluation): the
    # rigid rod's fluid dissipation over the cycles after the first is positive
    pytest.importorskip("elastica", reason="pyelastica not installed (pip install 'dragfit[elastica]')")
    from dragfit.cfd.motion import Sculling as Motion
    from dragfit.sim.soft_arm import arm_rod, run_tethered

    rng = np.random.default_rng(28000)
    model = random_model(table, rng, alpha_max=0.6, kappa_min=0.2)
    result = run_tethered(table, Motion(float(rng.uniform(10, 25)), float(rng.uniform(0.5, 1.5)), cycles=2),
                          arm_rod(table, 3.0e10), model=model)
    assert result["fluid_dissipation_W"] > 0
