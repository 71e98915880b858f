"""Tethered runs and the closed forms of the quadratic drag law on straight arms."""

import math
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from dragfit.sim import ArmMount, Sculling, SwimmerParameters, steady_state_batch, tether
from dragfit.sim.gaits import FIG9
from tests.roundoff import ulps

deg = math.radians


@dataclass(frozen=True)
class ConstantRate:
    """A user gait: joint 1 turns at a constant rate, the arm stays straight (period 2 pi / rate)."""

    start: float
    rate: float
    n_joints: int = 10
    breakpoints = ()

    @property
    def period(self):
        return 2 * math.pi / abs(self.rate)

    def phi(self, t):
        out = np.zeros(np.shape(t) + (self.n_joints,))
        out[..., 0] = self.start + self.rate * np.asarray(t)
        return out

    def phi_dot(self, t):
        out = np.zeros(np.shape(t) + (self.n_joints,))
        out[..., 0] = self.rate
        return out


def _radii(params):
    return (np.arange(params.n_segments) + 0.5) * params.arm.segment_length


@pytest.mark.parametrize("rate", [1.0, -2.5])
def test_single_straight_arm_at_constant_rate_gives_the_summed_quadratic_law(strip, rate):
    # Closed form: segment j at r_j = (j - 1/2) l moves normal to the arm at r_j |rate|, no tangential
    # velocity, so |F| = rate^2 sum lambda_N,j r_j^2 against the motion and the moment about the base
    # is -sgn(alpha_dot) rate^2 sum lambda_N,j r_j^3. Quadrature-free, so only rounding: 1e-12.
    params = SwimmerParameters(mounts=(ArmMount((0.0, 0.0), math.pi, 1),))
    run = tether(ConstantRate(0.3, rate), params, strip, steps_per_cycle=64)
    r = _radii(params)
    K2, K3 = (strip.lambda_N * r**2).sum(), (strip.lambda_N * r**3).sum()
    alpha = math.pi - (0.3 + rate * run.time)           # arm direction, body frame
    alpha_dot = -rate
    motion = np.sign(alpha_dot) * np.stack([-np.sin(alpha), np.cos(alpha)], -1)
    # atol for the components crossing zero: the sum over 10 segments and sin, cos, some 64 roundings
    # of the force's magnitude K2 rate^2 (tests/roundoff.py)
    np.testing.assert_allclose(run.force[:, :2], -K2 * rate**2 * motion, rtol=1e-12, atol=ulps(64, K2 * rate**2))
    np.testing.assert_allclose(run.force[:, 2], -np.sign(alpha_dot) * K3 * rate**2, rtol=1e-12)


def sculling_thrust(lambda_N, radii, A, psi, omega):
    """Closed form of the tethered sculling thrust of two straight arms [N] (derivation below).

    Each arm, at angle phi (outward-positive, arm along (-cos phi, +-sin phi)), moving at phi_dot,
    feels on segment j the normal drag lambda_j r_j^2 phi_dot^2 against its motion, whose axial
    component is F_x = -K phi_dot |phi_dot| sin phi, K = sum lambda_j r_j^2. Changing variable to
    phi (dt = dphi / |phi_dot|) over each stroke of constant rate:
      power (phi_dot = -6 omega, psi + A -> psi - A): +K 6 omega (cos(psi - A) - cos(psi + A))
      recovery (phi_dot = +omega):                    -K omega (cos(psi - A) - cos(psi + A))
    so per period 10 K omega sin psi sin A; divided by T = 7A / (3 omega) and doubled for the two
    arms: F = 60 K omega^2 sin psi sin A / (7 A). The inertial part of the support force is -dP/dt,
    whose period integral P(T) - P(0) vanishes (P depends on the shape and its rate only, both
    periodic; the impulses at the reversals are part of that difference), so it adds nothing.
    """
    K = (lambda_N * radii**2).sum()
    return 60 * K * omega**2 * math.sin(psi) * math.sin(A) / (7 * A)


@pytest.mark.parametrize("A, psi, omega", [(20, 30, 40), (10, 25, 57.29577951308232), (25, 10, 75), (5, 35, 60)])
def test_tethered_sculling_thrust_matches_its_closed_form(params, strip, A, psi, omega):
    # Simpson's rule per step is exact for phi_dot^2 sin(phi) up to O(h^4): 1e-8 relative at 140 steps.
    run = tether(Sculling(deg(A), deg(psi), deg(omega)), params, strip)
    expected = sculling_thrust(strip.lambda_N, _radii(params), deg(A), deg(psi), deg(omega))
    assert run.mean_axial_force == pytest.approx(expected, rel=1e-8)
    assert expected > 0
    # mirror symmetry: no mean side force or yaw moment (rounding only)
    assert abs(run.mean_force[1]) < 1e-12 * expected
    assert abs(run.mean_force[2]) < 1e-12 * expected * params.L


def test_tethered_thrust_against_offset_follows_sin_psi(params, strip):
    # Fig. 14's set-up (1 rad/s recovery, 6 rad/s power, A = 10 and 20 deg, offsets 20-35 deg): the
    # quadratic-drag model on rigid straight arms gives thrust proportional to sin(psi) sin(A) / A, so
    # it rises monotonically over 20-35 deg; it does NOT reproduce the experiment's maximum at 30 deg
    # (recorded in the issue report). The batch path equals tether() run by run.
    offsets = [20, 25, 30, 35]
    gaits = [Sculling(deg(A), deg(p), 1.0) for A in (10, 20) for p in offsets]
    out = steady_state_batch(gaits, params, strip, tethered=True)
    F = out["mean_axial_force"].reshape(2, 4)
    assert np.all(np.diff(F, axis=1) > 0)
    ratio = np.sin(np.radians(offsets[1:])) / np.sin(deg(20))
    np.testing.assert_allclose(F[:, 1:] / F[:, :1], np.broadcast_to(ratio, (2, 3)), rtol=1e-8)
    # the batch and tether() may run on different engines, which agree to 1e-12 (tests/sim/test_dynamics.py)
    assert F[0, 0] == pytest.approx(tether(gaits[0], params, strip).mean_axial_force, rel=1e-12)


def test_tethered_run_has_no_transient(params, strip):
    # Body held still: the loads depend on the prescribed shape only, so one period is the steady
    # state (cycles = 1) and the result carries the period's load history in N.
    run = tether(FIG9, params, strip)
    assert run.cycles == 1 and run.tethered
    assert run.force.shape == (140, 3)
    assert run.mean_axial_force == pytest.approx(run.summary()["mean_axial_force"])
    # power stroke (first T/7) pushes forward, recovery pulls back (signs of the closed-form integrand)
    assert run.force[:20, 0].min() > 0 and run.force[20:, 0].max() < 0


@settings(max_examples=25, deadline=None)
@given(A=st.floats(2, 40), psi=st.floats(-30, 80), omega=st.floats(10, 400))
def test_tethered_closed_form_holds_over_the_parameter_space(params, strip, A, psi, omega):
    # Property form of the closed form above, over amplitudes, offsets (arms crossing the axis
    # included: there is no contact model) and speeds; Simpson error ~1e-9 relative at 140 steps,
    # so 1e-7 relative plus an absolute floor for psi near 0 where the thrust vanishes.
    run = tether(Sculling(deg(A), deg(psi), deg(omega)), params, strip)
    expected = sculling_thrust(strip.lambda_N, _radii(params), deg(A), deg(psi), deg(omega))
    scale = sculling_thrust(strip.lambda_N, _radii(params), deg(A), math.pi / 2, deg(omega))
    assert abs(run.mean_axial_force - expected) <= 1e-7 * abs(expected) + 1e-12 * scale
