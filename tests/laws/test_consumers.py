"""Every force law through every consumer: the same force to round-off (issue 20, item 1).

The laws are defined once (:mod:`dragfit.laws`); this drives each model (law (1), law (1) + added
mass, the fitted |v|^n law, law (1) with the tangential law, law (1) + coupling, the present wake
model and the dynamic inflow, each a sum of terms) through every path that evaluates a fluid force
and checks they agree:

- prescribed kinematics (the synthetic data's and the validation's path: ``FluidModel.forces``,
  which ``validate.sculling`` calls for every model, and ``model_motion_forces``) against the
  formulas written out by hand below, on a convex arm's sculling motion;
- the simulator's numpy rates, its compiled kernel's rates and MuJoCo's passive callback
  (``simulate.py`` of ``dragfit export mujoco``), at the same swimmer state with random wake states.

Equality is to 1e-12-1e-13 of the force scale, not bitwise: the paths sum the same products in
another order (numpy over bodies, numba in a loop, MuJoCo through its Jacobians), a few thousand
ulps of the largest term at most. The memory state's history is a different matter (sub-stepped
RK4 on sampled kinematics, RK4 with the motion in the simulator): the two integrators are compared
against each other to their own error in tests/laws/test_inflow.py.
"""

import math
import sys

import numpy as np
import pytest

from dragfit.cfd.motion import Sculling as SculledMotion
from dragfit.identify.synthetic import model_motion_forces, motion_kinematics
from dragfit.laws import (AddedMass, Coupling, FluidModel, Inflow, PowerLawDrag, QuadraticDrag, TangentialLaw,
                          WakeDrag, kinematic_radii, kinematic_strokes, state_history)
from dragfit.laws.formulas import ROW, STATE
from dragfit.sim import _kernel, integrate
from dragfit.sim.forces import arm_radii, on_swimmer, shape_strokes
from dragfit.sim.gaits import FIG9
from dragfit.sim.model import SwimmerParameters

RNG = np.random.default_rng(20)
N = 10


def models(table) -> dict:
    """Return every model over a table's segments, with parameters far from the defaults (so a dropped term shows)."""
    law1 = QuadraticDrag(table.lambda_N, table.lambda_T)
    mass = AddedMass.of_segments(np.linspace(2e-3, 1e-4, N), np.full(N, 0.02))
    tangential = TangentialLaw(1.3 * table.lambda_T, np.linspace(1.4, 1.9, N), np.linspace(0.05, 0.002, N))
    coupling = Coupling(np.linspace(0.05, -0.002, N))
    wake = WakeDrag(table.lambda_N, np.linspace(-0.3, 0.4, N), np.linspace(0.1, 0.6, N))
    inflow = Inflow(table.lambda_N, np.linspace(0.05, 0.5, N), np.linspace(0.6, 0.3, N))
    return {"law1": FluidModel("law1", (law1,)),
            "law1+added_mass": FluidModel("law1+added_mass", (law1, mass)),
            "law_n": FluidModel("law_n", (PowerLawDrag(table.lambda_N, table.lambda_T, np.linspace(1.6, 2.1, N),
                                                       np.linspace(1.5, 1.8, N)),)),
            "law1_tangential": FluidModel("law1_tangential", (law1, tangential)),
            "law1+coupling": FluidModel("law1+coupling", (law1, coupling)),
            "wake": FluidModel("wake", (wake, tangential, mass)),
            "inflow": FluidModel("inflow", (inflow, coupling, mass, law1))}


NAMES = ["law1", "law1+added_mass", "law_n", "law1_tangential", "law1+coupling", "wake", "inflow"]


def by_hand(model, v_T, v_N, u, dvdt_N, omega):
    """Return (F_N, F_T) [N] of ``model``, each law's formula written out here (the independent reference)."""
    F_N = F_T = 0.0
    w = v_N - (u if model.memory else 0.0)
    for law in model.laws:
        if isinstance(law, QuadraticDrag) and not model.memory:
            F_N = F_N - law.lambda_N * v_N * abs(v_N)
        if isinstance(law, QuadraticDrag) and model.law("tangential") is None:
            F_T = F_T - law.lambda_T * v_T * abs(v_T)
        elif isinstance(law, PowerLawDrag):
            F_N = F_N - law.lambda_N * np.sign(v_N) * abs(v_N) ** law.n_N
            F_T = F_T - law.lambda_T * np.sign(v_T) * abs(v_T) ** law.n_T
        elif isinstance(law, (WakeDrag, Inflow)):
            F_N = F_N - law.lambda_N / (1 - law.alpha) ** 2 * w * abs(w)
        elif isinstance(law, TangentialLaw):
            F_T = F_T - law.lambda_T * np.sign(v_T) * abs(v_T) ** law.n_T + law.kappa_c * w ** 2
        elif isinstance(law, Coupling):
            F_T = F_T + law.kappa_c * w ** 2
        elif isinstance(law, AddedMass):
            F_N, F_T = F_N - law.m_N * dvdt_N, F_T + law.m_N * omega * v_N
    return F_N, F_T


def rate_by_hand(model, v_T, v_N, u, stroke, radius):
    """Return du/dt [m/s^2] of ``model``'s memory, its formula written out here."""
    law = model.memory_law
    w = v_N - u
    if isinstance(law, WakeDrag):
        with np.errstate(invalid="ignore"):   # the main body: kappa infinite, stroke 0, no memory
            length = law.kappa * stroke
        return np.where(np.isfinite(length) & (length > 0), abs(v_N) * (law.alpha * v_N - u) / length, 0.0)
    with np.errstate(invalid="ignore", divide="ignore"):
        length = law.kappa * radius
        speed = np.hypot(v_N, v_T)
        rate = (law.alpha / (1 - law.alpha) ** 2 * w * abs(w) - speed * u) / length
    return np.where(np.isfinite(length) & (length > 0), rate, 0.0)


@pytest.fixture(scope="module")
def table():
    from dragfit.coefficients import load_table

    return load_table("bundled")


@pytest.fixture(scope="module")
def convex_motion():
    """Kinematics of a convex arm sculling (tangential velocity on the bent tip, and reversals)."""
    motion = SculledMotion(20.0, 1.0, cycles=2)
    time = np.linspace(0.0, motion.end_time, 3001)
    return motion, time, motion_kinematics(motion, time, configuration="convex")


@pytest.mark.parametrize("name", NAMES)
def test_prescribed_kinematics_paths_equal_the_formulas(table, convex_motion, name):
    motion, time, kin = convex_motion
    model = models(table)[name]
    F_N, F_T = model.forces(kin)
    v_T, v_N = kin["velocity_T"].values, kin["velocity_N"].values
    rows = model.rows(kinematic_strokes(kin), kinematic_radii(kin))
    u = state_history(time, v_T, v_N, rows[:, ROW.index(STATE[0]):]) if model.memory else 0.0
    ref_N, ref_T = by_hand(model, v_T, v_N, u, kin["dvdt_N"].values, kin["omega"].values[:, None])
    # 1e-13 of the largest load, some 450 roundings: the same formulas in another order, and the wake
    # history's sums over the time steps (tests/roundoff.py); a wrong term errs by order one
    scale = np.abs(ref_N).max()
    np.testing.assert_allclose(F_N, ref_N, rtol=0, atol=1e-13 * scale)
    np.testing.assert_allclose(F_T, ref_T, rtol=0, atol=1e-13 * scale)
    # the synthetic data's path: the same forces, rotated to the CFD frame (so their norm is kept)
    synthetic = model_motion_forces(motion, time, model, configuration="convex")
    np.testing.assert_allclose(np.linalg.norm(synthetic, axis=-1), np.hypot(F_N, F_T), rtol=0, atol=1e-13 * scale)


def swimmer_state(shape, memory: bool):
    """Return a state (1, n_state): a pose, momenta of a moving swimmer, and wake states of a few cm/s."""
    X = np.zeros((1, shape.n_state))
    X[0, :6] = [0.03, -0.01, 0.2, 0.02, 0.003, 1e-4]
    if memory:
        X[0, 6:] = 0.05 * RNG.standard_normal(shape.n_state - 6)
    return X


STEP, FRACTION = 37, 0.5   # a step of the recovery (the power stroke is steps 0-19 of 140), its middle


@pytest.mark.parametrize("name", NAMES)
def test_simulator_numpy_kernel_and_mujoco_give_the_same_loads(table, name, tmp_path):
    params = SwimmerParameters()
    model = on_swimmer(params, models(table)[name], table)
    shape = integrate.cycle_shape(params, [FIG9], model, 140)
    X = swimmer_state(shape, model.memory)
    n, c, s = STEP, FRACTION, 1
    numpy_rates = integrate.rates(X, c, (shape, n))[0]
    kernel_rates = _kernel.rates_at(shape, X[0], c, n)
    # 1e-13 of the largest rate (some 450 roundings): the sums over 21 bodies and the momentum map's
    # solve in another order on each path (tests/roundoff.py); a wrong load errs by order one
    scale = np.abs(numpy_rates[3:]).max()
    np.testing.assert_allclose(kernel_rates, numpy_rates, rtol=1e-12, atol=1e-13 * scale)
    # the loads by hand: the same body velocities through this file's formulas, summed here
    xi = integrate.body_twist(X, shape.inv_inertia[n, s], shape.shape_momentum[n, s])
    w = integrate.body_velocities(xi, shape.rot_centre[n, s], shape.centre_dot[n, s], shape.angle_dot[n, s])[0][0]
    t, centre = shape.tangent[n, s, 0], shape.centre[n, s, 0]
    v_T, v_N = (w * t).sum(-1), w[:, 1] * t[:, 0] - w[:, 0] * t[:, 1]
    u = X[0, 6:] if model.memory else 0.0
    F_N, F_T = by_hand(model, v_T, v_N, u, 0.0, 0.0)   # drag only: the added mass is inertia here
    f = np.stack([F_T * t[:, 0] - F_N * t[:, 1], F_T * t[:, 1] + F_N * t[:, 0]], axis=-1)
    force, moment = f.sum(axis=0), (centre[:, 0] * f[:, 1] - centre[:, 1] * f[:, 0]).sum()
    cs, sn = math.cos(X[0, 2]), math.sin(X[0, 2])
    world = np.array([cs * force[0] - sn * force[1], sn * force[0] + cs * force[1],
                      X[0, 0] * (sn * force[0] + cs * force[1]) - X[0, 1] * (cs * force[0] - sn * force[1]) + moment])
    np.testing.assert_allclose(numpy_rates[3:6], world, rtol=0, atol=1e-13 * scale)
    if model.memory:
        stroke = shape_strokes(shape.centre_dot, shape.tangent, shape.period[:, None])[0]
        expected = rate_by_hand(model, v_T, v_N, u, stroke, arm_radii(params))
        np.testing.assert_allclose(numpy_rates[6:], expected, rtol=0, atol=1e-12 * np.abs(numpy_rates[6:]).max())
    mujoco_loads(table, model, params, shape, X, numpy_rates, tmp_path)


def mujoco_loads(table, model, params, shape, X, numpy_rates, tmp_path):
    """MuJoCo's passive callback at the same state: its generalized force on (x, y, yaw), the wake rates."""
    mujoco = pytest.importorskip("mujoco", reason="mujoco not installed (pip install 'dragfit[mujoco]')")
    from dragfit.sim.mujoco_export import export_mujoco

    written = export_mujoco(table, tmp_path, fluid=model)
    exported = ("simulate", "dragfit_formulas", "dragfit_stroke")
    sys.path.insert(0, str(tmp_path))
    try:
        import importlib

        for name in exported:
            sys.modules.pop(name, None)
        simulate = importlib.import_module("simulate")
    finally:
        sys.path.remove(str(tmp_path))
    try:
        return _mujoco_rates(simulate, written, shape, X, numpy_rates)
    finally:  # MuJoCo's callback is global: a later model (another test's) must not meet this one's
        mujoco.set_mjcb_passive(None)
        for name in exported:
            sys.modules.pop(name, None)


def _mujoco_rates(simulate, written, shape, X, numpy_rates):
    mj = simulate.load_model(written["mjcf"])
    gait = simulate.Sculling(FIG9.amplitude, FIG9.offset, FIG9.omega)
    simulate.FLUID = simulate.Fluid(mj, gait)
    sw = simulate.Swimmer(mj)
    (power_s, start_p, rate_p), (_, start_r, rate_r) = gait.pieces
    tau = (STEP + FRACTION) * shape.step[0] - power_s      # into the recovery
    piece = (start_r, rate_r)
    # dragfit's body velocity, and the momentum MuJoCo's mass matrix gives it (p_b = M_bb v_b + M_bj v_j)
    xi = integrate.body_twist(X, shape.inv_inertia[STEP, 1], shape.shape_momentum[STEP, 1])[0]
    cs, sn = math.cos(X[0, 2]), math.sin(X[0, 2])
    v_world = np.array([cs * xi[0] - sn * xi[1], sn * xi[0] + cs * xi[1], xi[2]])
    qj, vj = sw.joints(start_r + rate_r * tau, rate_r)
    M = sw.mass_matrix(X[0, :3], qj)
    bodies = simulate.FLUID.bodies - 1                      # MuJoCo's body 0 is the world
    wake = X[0, 6 + bodies] if shape.memory else np.zeros(bodies.size)
    x = np.concatenate([X[0, :3], M[:3, :3] @ v_world + M[:3, 3:] @ vj, wake])
    out = sw.rates(x, 0.0, (piece, tau, 1.0))
    scale = np.abs(numpy_rates[3:]).max()
    np.testing.assert_allclose(out[:3], v_world, rtol=1e-9, atol=1e-12)
    # MuJoCo's yaw force is the moment about the body centre, dragfit's rate of H about the origin
    moment = numpy_rates[5] - (X[0, 0] * numpy_rates[4] - X[0, 1] * numpy_rates[3])
    np.testing.assert_allclose(out[3:6], [numpy_rates[3], numpy_rates[4], moment], rtol=0, atol=1e-12 * scale)
    if shape.memory:
        np.testing.assert_allclose(out[6:], numpy_rates[6 + bodies], rtol=0, atol=1e-12 * np.abs(out[6:]).max())
