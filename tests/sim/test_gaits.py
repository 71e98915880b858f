"""Gaits of docs/model.md section 6: sculling (eq. 3) and sculling with undulation (eq. 4)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from dragfit.errors import InputError
from dragfit.sim import Sculling, Undulation
from tests.roundoff import ulps

deg = math.radians


def test_sculling_stroke_end_points_period_and_rates():
    # Exact values of eq. 3 read with the text (docs/model.md 6): psi + A -> psi - A in T/7 (power,
    # inward, 6 omega), back in 6T/7 (recovery, omega), T = 7A / (3 omega).
    g = Sculling(deg(20), deg(30), deg(40))
    T = g.period
    assert T == pytest.approx(7 * 20 / (3 * 40), rel=ulps(8))  # from radians, in another order (tests/roundoff.py)
    phi = g.phi(np.array([0.0, T / 7, T, 2 * T / 7]))[:, 0]
    np.testing.assert_allclose(phi[:3], [deg(50), deg(10), deg(50)], rtol=1e-12)
    rates = g.phi_dot(np.array([0.0, T / 14, T / 7, T / 2]))[:, 0]
    # 2A over the stroke's duration, from T: a few roundings (tests/roundoff.py)
    np.testing.assert_allclose(rates, [-6 * deg(40), -6 * deg(40), deg(40), deg(40)], rtol=ulps(16))
    assert np.all(g.phi(np.linspace(0, T, 50))[:, 1:] == 0)
    assert g.breakpoints == (0.0, T / 7)


@pytest.mark.parametrize("gait", [Sculling(deg(10), deg(25), deg(60)),
                                  Undulation(deg(5), deg(20), deg(40), deg(10), 0.8, deg(20)),
                                  Undulation(deg(5), deg(20), deg(40), deg(10), 0.8, deg(20), "base")])
def test_phi_dot_is_the_derivative_of_phi(gait):
    # Second method: central differences away from the reversals; truncation ~ phi''' dt^2 ~ 1e-10.
    T = gait.period
    t = np.linspace(0.01 * T, 0.99 * T, 200)
    t = t[np.abs(t - T / 7) > 1e-3 * T]
    dt = 1e-6 * T
    fd = (gait.phi(t + dt) - gait.phi(t - dt)) / (2 * dt)
    np.testing.assert_allclose(gait.phi_dot(t), fd, atol=1e-6)


def test_undulation_wave_travels_toward_the_tips_by_default():
    # The travelling wave's phase at joint i is 2 pi t / T - (i - 2) k 2 pi / n + chi (docs/model.md 6):
    # joint i+1 reaches a given phase later by k T / n for "tip", earlier for "base".
    k, n = 0.8, 10
    for direction, sign in (("tip", 1), ("base", -1)):
        g = Undulation(deg(5), deg(20), deg(40), deg(10), k, 0.0, direction)
        T = g.period
        lag = sign * k * T / n
        t = np.linspace(0, T, 7)
        np.testing.assert_allclose(g.phi(t + lag)[:, 3], g.phi(t)[:, 2], atol=1e-12)


@settings(max_examples=40, deadline=None)
@given(A=st.floats(1, 40), psi=st.floats(-40, 60), omega=st.floats(10, 200), B=st.floats(0, 30),
       k=st.floats(0, 3), chi=st.floats(-180, 180), t=st.floats(0, 50))
def test_gaits_are_periodic_and_continuous(A, psi, omega, B, k, chi, t):
    # Periodicity phi(t + T) = phi(t) (the steady-state runs rely on it) and continuity of phi at the
    # reversal (only phi_dot jumps): both exact up to rounding of t mod T.
    g = Undulation(deg(A), deg(psi), deg(omega), deg(B), k, deg(chi))
    T = g.period
    np.testing.assert_allclose(g.phi(np.array([t + T])), g.phi(np.array([t])), atol=1e-9)
    eps = 1e-9 * T
    np.testing.assert_allclose(g.phi(np.array([T / 7 - eps])), g.phi(np.array([T / 7 + eps])), atol=1e-6)


def test_bad_gait_parameters_raise_input_errors():
    with pytest.raises(InputError, match="amplitude"):
        Sculling(0.0, 0.3, 1.0)
    with pytest.raises(InputError, match="omega"):
        Sculling(0.3, 0.3, -1.0)
    with pytest.raises(InputError, match="direction"):
        Undulation(0.1, 0.3, 1.0, 0.1, 0.8, 0.0, "sideways")
    with pytest.raises(InputError, match="k"):
        Undulation(0.1, 0.3, 1.0, 0.1, float("nan"))
