"""The momentum-formulation dynamics: conservation, dissipation, symmetry, convergence, and a
second integrator (docs/model.md sections 5-6)."""

import math
from dataclasses import dataclass

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from dragfit.laws import FluidModel, QuadraticDrag
from dragfit.sim import Sculling, body_masses, chain_kinematics, momentum_map, steady_state_batch, swim
from dragfit.sim import integrate as I
from dragfit.sim.forces import cylinder_added_mass, drag_from_table
from dragfit.sim.gaits import FIG9, FIG12
from dragfit.sim.model import arm_angles

deg = math.radians


@dataclass(frozen=True)
class Asymmetric:
    """A user gait (the documented gait interface) that moves the two arms differently, so that
    it drives lateral and yaw motion: left arm sculls, right arm waves at another frequency."""

    base: Sculling = Sculling(deg(20), deg(30), deg(40))

    @property
    def period(self):
        return self.base.period

    breakpoints = property(lambda self: self.base.breakpoints)

    def phi(self, t):
        left = self.base.phi(t)
        right = np.zeros_like(left)
        right[..., 0] = deg(20) + deg(15) * np.sin(4 * math.pi * np.asarray(t) / self.period)
        right[..., 1:] = deg(8) * np.sin(2 * math.pi * np.asarray(t)[..., None] / self.period - np.arange(9))
        return np.stack([left, right], axis=-2)

    def phi_dot(self, t):
        left = self.base.phi_dot(t)
        right = np.zeros_like(left)
        w = 2 * math.pi / self.period
        right[..., 0] = deg(15) * 2 * w * np.cos(2 * w * np.asarray(t))
        right[..., 1:] = deg(8) * w * np.cos(w * np.asarray(t)[..., None] - np.arange(9))
        return np.stack([left, right], axis=-2)


def world_momentum(result, params, added=None):
    """Independent check: (P_x, P_y, H_O) and the centre of mass, summed body by body from the
    recorded pose and body velocity and the gait's shape (no momentum map, no solve)."""
    h = result.time[1] - result.time[0]
    t = result.time + 1e-9 * h                       # right limits, as the recorded velocities
    c, cd, tg, ad = chain_kinematics(params, arm_angles(params, result.gait.phi(t)),
                                     arm_angles(params, result.gait.phi_dot(t)))
    mass, inertia = body_masses(params)
    th = result.pose[:, 2]
    R = np.stack([np.stack([np.cos(th), -np.sin(th)], -1), np.stack([np.sin(th), np.cos(th)], -1)], -2)
    rc = np.einsum("tij,tkj->tki", R, c)
    r = result.pose[:, None, :2] + rc
    om = result.velocity[:, 2]
    v = result.velocity[:, None, :2] + om[:, None, None] * np.stack([-rc[..., 1], rc[..., 0]], -1) \
        + np.einsum("tij,tkj->tki", R, cd)
    p = mass[:, None] * v
    P = p.sum(1)
    H = (r[..., 0] * p[..., 1] - r[..., 1] * p[..., 0]).sum(1) + (inertia * (om[:, None] + ad)).sum(1)
    com = (mass[:, None] * r).sum(1) / mass.sum()
    scale = (mass * np.linalg.norm(cd, axis=-1)).sum(1).max()   # momentum of the shape change
    return P, H, com, scale


@pytest.mark.parametrize("gait", [FIG9, FIG12, Asymmetric()], ids=["fig9", "fig12", "asymmetric"])
def test_without_drag_momentum_stays_zero_and_the_centre_of_mass_stays_put(params, gait):
    # Conservation law: no external force, so P and H_O keep their initial value 0. Checked by direct
    # summation over bodies (not the integrator's own state) to 1e-10 of the shape-change momentum
    # (the solve's rounding is ~1e-15). The centre of mass then stays put up to the RK4 truncation
    # of the pose: measured 4e-10 L over 3 cycles for the turning gait at 140 steps, so 2e-9 L.
    run = swim(gait, params, fluid=FluidModel("none", (QuadraticDrag(np.zeros(21), np.zeros(21)),)), max_cycles=3)
    P, H, com, scale = world_momentum(run, params)
    assert np.abs(P).max() < 1e-10 * scale
    assert np.abs(H).max() < 1e-10 * scale * params.L
    assert np.abs(com - com[0]).max() < 2e-9 * params.L
    if isinstance(gait, Asymmetric):
        assert np.abs(run.pose[:, 2]).max() > 1e-3      # the body does turn (the test is not vacuous)


@pytest.mark.parametrize("gait", [FIG9, FIG12, Asymmetric()], ids=["fig9", "fig12", "asymmetric"])
def test_drag_power_is_never_positive(params, strip, gait):
    # Dissipation: sum F . v = -sum (lambda_T |v_T|^3 + lambda_N |v_N|^3) <= 0, at both one-sided
    # limits of every sample, through the velocity jumps (rounding allowance 1e-15 W).
    run = swim(gait, params, strip, max_cycles=6)
    assert np.all(run.drag_power <= 1e-15)
    assert run.drag_power.min() < -1e-3


@pytest.mark.parametrize("gait", [FIG9, FIG12], ids=["fig9", "fig12"])
def test_mirror_symmetric_gaits_swim_straight(params, strip, gait):
    # Symmetry: the two arms are mirror images, so the side forces and yaw moments cancel exactly;
    # what remains is rounding, bound 1e-12 L (issue 4).
    run = swim(gait, params, strip)
    assert np.abs(run.pose[:, 1]).max() < 1e-12 * params.L
    assert np.abs(run.pose[:, 2]).max() * params.L < 1e-12 * params.L
    assert run.V > 0


@pytest.mark.parametrize("gait", [FIG9, FIG12], ids=["fig9", "fig12"])
def test_halving_the_step_changes_V_by_less_than_1e6(params, strip, gait):
    # Convergence (issue 4): the default step and half of it, steady state to 1e-12 so that only the
    # step differs. Against a 1120-step reference the error falls ~8x per halving (measured: third
    # order, RK4 losing one order where a velocity component crosses zero and v|v| has a jump in its
    # second derivative); the test asks for at least 4x, i.e. a genuinely converging scheme.
    V = {N: steady_state_batch([gait], params, strip, steps_per_cycle=N, rtol=1e-12, atol=0)["V"][0]
         for N in (70, 140, 280, 1120)}
    assert abs(V[140] / V[280] - 1) < 1e-6
    err = {N: abs(V[N] / V[1120] - 1) for N in (70, 140, 280)}
    assert err[70] / err[140] > 4 and err[140] / err[280] > 4


def wake_model(params, table):
    """Return a wake model on the swimmer (alpha 0.3, kappa 0.3 on every segment) with the table's law (1)."""
    from dragfit.laws import TangentialLaw, WakeDrag

    n = params.n_segments
    law = FluidModel("wake", (WakeDrag(table.lambda_N, np.full(n, 0.3), np.full(n, 0.3)),
                              TangentialLaw(table.lambda_T, np.full(n, 2.0), 0.1 * table.lambda_T)))
    return law.swimmer(params.n_arms)


@pytest.mark.parametrize("memory", [False, True], ids=["law1", "wake"])
def test_rk4_agrees_with_an_adaptive_integrator_through_the_reversals(params, strip, memory):
    # Second method: scipy's DOP853 at rtol 1e-12 on the same equations written in continuous time
    # (shape from the gait at each t, momentum map solved at each call; the wake states beside the
    # momenta), restarted at every stroke reversal; RK4 at the default step must agree to 1e-7 of the
    # distance swum after two cycles (law (1)); with the wake's relaxation, whose rate times the step
    # reaches 0.2 here, RK4's local error is larger: 1e-6.
    gait = FIG9
    fluid = wake_model(params, strip) if memory else drag_from_table(params, strip)
    rows = I.cycle_shape(params, [gait], fluid, 140).rows[0]
    mass, inertia = body_masses(params)

    def rhs(t, X, lo, hi):
        tr = min(max(t, lo + 1e-9 * (hi - lo)), hi - 1e-9 * (hi - lo))
        c, cd, tg, ad = chain_kinematics(params, arm_angles(params, gait.phi(np.array([t])))[0],
                                         arm_angles(params, gait.phi_dot(np.array([tr])))[0])
        M, g = momentum_map(c, tg, cd, ad, mass, inertia)
        cs, sn = math.cos(X[2]), math.sin(X[2])
        rhs_m = np.array([cs * X[3] + sn * X[4], -sn * X[3] + cs * X[4], X[5] - (X[0] * X[4] - X[1] * X[3])]) - g
        u = np.linalg.solve(M, rhs_m)
        w = u[:2] + u[2] * np.stack([-c[:, 1], c[:, 0]], -1) + cd
        wake = X[6:] if memory else np.zeros(params.n_bodies)
        f, tau, du = (a[0] for a in I.fluid_loads(w[None], tg[None], rows[None], wake[None]))
        F, Mb = f.sum(0), (c[:, 0] * f[:, 1] - c[:, 1] * f[:, 0]).sum() + tau.sum()
        Fw = np.array([cs * F[0] - sn * F[1], sn * F[0] + cs * F[1]])
        dX = [cs * u[0] - sn * u[1], sn * u[0] + cs * u[1], u[2], *Fw, X[0] * Fw[1] - X[1] * Fw[0] + Mb]
        return [*dX, *du] if memory else dX

    T = gait.period
    edges = [0, T / 7, T, 8 * T / 7, 2 * T]
    shape = I.cycle_shape(params, [gait], fluid, 140)
    X = np.zeros(shape.n_state)
    for lo, hi in zip(edges[:-1], edges[1:]):
        X = solve_ivp(rhs, (lo, hi), X, method="DOP853", rtol=1e-12, atol=1e-15, args=(lo, hi)).y[:, -1]
    Y = I.initial_state(shape)
    for _ in range(2):
        Y = I.rk4_cycle(Y, shape)
    tol = 1e-6 if memory else 1e-7
    assert abs(Y[0, 0] - X[0]) < tol * abs(X[0])
    np.testing.assert_allclose(Y[0, 3:5], X[3:5], atol=tol * np.abs(X[3]))


def test_compiled_kernel_equals_the_numpy_integrator(params, strip):
    # Two implementations of the same scheme (numba kernel, numpy batch): equal to rounding, same
    # cycle counts; with added mass too (the kernel takes the inertia from the same precompute).
    gaits = [FIG9, FIG12, Sculling(deg(5), deg(10), deg(75))]
    drag = drag_from_table(params, strip)
    for fluid in (drag, drag.with_laws("law1 + strip added mass", cylinder_added_mass(params))):
        a = steady_state_batch(gaits, params, fluid=fluid, engine="numba")
        b = steady_state_batch(gaits, params, fluid=fluid, engine="numpy")
        np.testing.assert_allclose(a["V"], b["V"], rtol=1e-12)
        np.testing.assert_array_equal(a["cycles"], b["cycles"])


def test_batch_runs_equal_single_runs(params, strip):
    # A batch of two (the size of the arm axis, which once confused the broadcasting) gives each
    # run's own result, as swim() does one at a time: the batch on numpy, swim() on the compiled kernel,
    # which agree to 1e-12 (test_recorded_time_series_are_the_same_on_both_engines).
    gaits = [FIG9, Sculling(deg(10), deg(20), deg(60))]
    batch = steady_state_batch(gaits, params, strip, engine="numpy")
    for i, g in enumerate(gaits):
        one = swim(g, params, strip)
        assert batch["V"][i] == pytest.approx(one.V, rel=1e-12)
        assert batch["cycles"][i] == one.cycles


def test_added_mass_slows_the_start_but_is_off_by_default(params, strip):
    # Added fluid inertia raises the effective mass: the first cycle's mean speed drops (physical
    # expectation); the steady state differs (the option is live), and the default has none.
    plain = swim(FIG9, params, strip)
    heavy = swim(FIG9, params, strip, added_mass=True)
    assert heavy.cycle_velocity[0] < plain.cycle_velocity[0]
    assert heavy.V != pytest.approx(plain.V, rel=1e-3)
    assert np.all(heavy.drag_power <= 1e-15)


def test_a_run_that_does_not_settle_says_so(params, strip):
    # Two periods cannot meet a 1e-12 tolerance from rest (the first cycles differ by percents): the
    # result reports converged = False with the last cycle mean and the count, on both engines.
    for engine in ("numba", "numpy"):
        out = steady_state_batch([FIG9], params, strip, rtol=1e-12, atol=0.0, max_cycles=2, engine=engine)
        assert not out["converged"][0] and out["cycles"][0] == 2 and out["V"][0] > 0
    run = swim(FIG9, params, strip, rtol=1e-12, atol=0.0, max_cycles=2)
    assert not run.converged and run.cycles == 2 and run.summary()["converged"] is False


@pytest.mark.parametrize("gait", [FIG9, FIG12, Asymmetric()], ids=["fig9", "fig12", "asymmetric"])
def test_recorded_time_series_are_the_same_on_both_engines(params, strip, gait):
    # swim() records the pose and body velocity at every step with the compiled kernel by default;
    # the numpy integrator is the reference. Same arithmetic in another order: 1e-12 relative.
    a = swim(gait, params, strip, engine="numba", max_cycles=20)
    b = swim(gait, params, strip, engine="numpy", max_cycles=20)
    assert a.cycles == b.cycles and a.converged == b.converged
    # atol: the same 1e-12 (1e-10) of each quantity's largest value, for its components that cross zero
    np.testing.assert_allclose(a.pose, b.pose, rtol=1e-12, atol=1e-12 * np.abs(b.pose).max())
    np.testing.assert_allclose(a.velocity, b.velocity, rtol=1e-12, atol=1e-12 * np.abs(b.velocity).max())
    np.testing.assert_allclose(a.drag_power, b.drag_power, rtol=1e-10, atol=1e-10 * np.abs(b.drag_power).max())
