"""Swimmer masses, chain kinematics and the momentum map (docs/model.md section 5)."""

import math

import numpy as np
import pytest

from dragfit.errors import InputError
from dragfit.sim import ArmMount, SwimmerParameters, body_masses, chain_kinematics, momentum_map
from dragfit.sim.model import arm_angles, segment_diameters
from tests.roundoff import ulps


def test_masses_match_the_documented_defaults(params):
    # Analytic values of docs/model.md section 5: block 0.05 x 0.10 x 0.02 m at 1000 kg/m^3 is 0.1 kg with
    # m (a^2 + b^2) / 12; the arm is a stack of cylinders of diameter D (1 - 0.9 (i - 1/2) / n).
    mass, inertia = body_masses(params)
    assert mass[0] == pytest.approx(0.1, rel=1e-12)
    assert inertia[0] == pytest.approx(0.1 * (0.05**2 + 0.10**2) / 12, rel=1e-12)
    d = 0.02 * (1 - 0.9 * (np.arange(10) + 0.5) / 10)
    np.testing.assert_allclose(segment_diameters(params.arm), d, rtol=1e-12)
    m = 1000 * math.pi * d**2 / 4 * 0.02
    np.testing.assert_allclose(mass[1:11], m, rtol=1e-12)
    np.testing.assert_allclose(mass[11:], m, rtol=1e-12)
    np.testing.assert_allclose(inertia[1:11], m * (3 * (d / 2) ** 2 + 0.02**2) / 12, rtol=1e-12)
    assert params.n_bodies == 21


def test_straight_arm_geometry_and_mirror_symmetry(params):
    # Exact geometry: with phi_1 = psi and phi_i = 0 the left arm is a straight line from its anchor
    # along (-cos psi, sin psi); the right arm is its mirror image in the body axis (y -> -y).
    psi = math.radians(30)
    phi = np.zeros((2, 10))
    phi[:, 0] = psi
    c, cd, t, ad = chain_kinematics(params, phi, np.zeros_like(phi))
    s = (np.arange(10) + 0.5) * 0.02
    left = np.array([-0.025, 0.05]) + s[:, None] * np.array([-math.cos(psi), math.sin(psi)])
    # the chain sums ten segments' offsets (cos, sin: a few ulps each) on coordinates up to 0.25 m, the
    # mirror arm its own angles: some 32 roundings of 0.25 m, and a few of the unit tangents (tests/roundoff.py)
    np.testing.assert_allclose(c[1:11], left, atol=ulps(32, 0.25))
    np.testing.assert_allclose(c[11:], left * [1, -1], atol=ulps(32, 0.25))
    np.testing.assert_allclose(t[11:], t[1:11] * [1, -1], atol=ulps(4))
    assert np.all(cd == 0) and np.all(ad == 0)


def test_shape_velocity_is_the_time_derivative_of_the_shape(params):
    # Second method: central finite differences of the centres along a random joint path; the
    # O(dt^2) truncation error at dt = 1e-6 s is ~1e-12 m/s, so 1e-8 is a safe bound.
    rng = np.random.default_rng(1)
    phi0, rate = rng.normal(size=(2, 10)) * 0.3, rng.normal(size=(2, 10))
    dt = 1e-6
    c_plus = chain_kinematics(params, phi0 + rate * dt, rate)[0]
    c_minus = chain_kinematics(params, phi0 - rate * dt, rate)[0]
    c, cd, t, ad = chain_kinematics(params, phi0, rate)
    np.testing.assert_allclose(cd, (c_plus - c_minus) / (2 * dt), atol=1e-8)
    ang = lambda tt: np.arctan2(tt[..., 1], tt[..., 0])
    t_plus, t_minus = chain_kinematics(params, phi0 + rate * dt, rate)[2], chain_kinematics(params, phi0 - rate * dt, rate)[2]
    np.testing.assert_allclose(ad[1:], np.angle(np.exp(1j * (ang(t_plus) - ang(t_minus))))[1:] / (2 * dt), atol=1e-6)


@pytest.mark.parametrize("added", [False, True])
def test_momentum_map_equals_direct_sum_of_body_momenta(params, added):
    # Second method: sum m_k w_k and sum (m_k c_k x w_k + I_k Omega_k) body by body, with the
    # added-mass tensor aT t t^T + aN n n^T written out; agreement to rounding (1e-12 relative).
    rng = np.random.default_rng(2)
    phi, rate = rng.normal(size=(2, 10)) * 0.4, rng.normal(size=(2, 10))
    c, cd, t, ad = chain_kinematics(params, phi, rate)
    mass, inertia = body_masses(params)
    aT, aN, aJ = (rng.uniform(0, 0.01, 21) for _ in range(3)) if added else (np.zeros(21),) * 3
    matrix, g = momentum_map(c, t, cd, ad, mass, inertia, aT, aN, aJ)
    xi = rng.normal(size=3)
    w = xi[:2] + xi[2] * np.stack([-c[:, 1], c[:, 0]], -1) + cd
    n = np.stack([-t[:, 1], t[:, 0]], -1)
    M = (mass[:, None, None] * np.eye(2) + aT[:, None, None] * t[:, :, None] * t[:, None, :]
         + aN[:, None, None] * n[:, :, None] * n[:, None, :])
    p = np.einsum("kij,kj->ki", M, w)
    h = (c[:, 0] * p[:, 1] - c[:, 1] * p[:, 0]).sum() + ((inertia + aJ) * (xi[2] + ad)).sum()
    # two sums over 21 bodies of momenta in another order (BLAS for the map): a few roundings per body of
    # the largest term, |c| |p| for the angular one (tests/roundoff.py)
    scale = np.abs(p).max() * (1 + np.abs(c).max()) + np.abs((inertia + aJ) * (xi[2] + ad)).max()
    np.testing.assert_allclose(matrix @ xi + g, [*p.sum(0), h], rtol=0, atol=ulps(8 * 21, scale))
    # each entry and its mirror are the same sum over the bodies, maybe in another order
    np.testing.assert_allclose(matrix, matrix.T, rtol=0, atol=ulps(8 * 21, np.abs(matrix).max()))
    assert np.all(np.linalg.eigvalsh(matrix) > 0)


def test_arm_count_and_anchors_are_parameters():
    # Four arms (the paper's future work generalises to eight): the body count follows, and each
    # arm's first segment sits at its own anchor's lateral position (exact, phi = 0: arms trailing).
    mounts = tuple(ArmMount((-0.025, y), math.pi, 1 if y > 0 else -1) for y in (0.05, 0.02, -0.02, -0.05))
    p = SwimmerParameters(mounts=mounts)
    assert p.n_bodies == 41
    c = chain_kinematics(p, arm_angles(p, np.zeros((1, 10)))[0], np.zeros((4, 10)))[0]
    # the anchor's y plus half a segment times sin(pi) = 1.2e-16 (pi is rounded): a few roundings of 0.05 m
    np.testing.assert_allclose(c[1::10][:, 1], [0.05, 0.02, -0.02, -0.05], atol=ulps(8, 0.05))


def test_bad_shapes_and_parameters_raise_input_errors(params):
    with pytest.raises(InputError, match="joint angles"):
        chain_kinematics(params, np.zeros((3, 10)), np.zeros((3, 10)))
    with pytest.raises(InputError, match="gait"):
        arm_angles(params, np.zeros((5, 3, 4, 10)))
    with pytest.raises(InputError, match="body_length"):
        SwimmerParameters(body_length=-1.0)
    with pytest.raises(InputError, match="sense"):
        ArmMount((0.0, 0.0), math.pi, 2)
