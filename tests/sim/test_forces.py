"""The drag law (eq. 1) as the simulator evaluates it, the model interface and the coefficient-table adapter."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from dragfit.errors import InputError
from dragfit.laws import AddedMass, FluidModel, QuadraticDrag
from dragfit.sim import drag_from_coefficients, drag_from_table
from dragfit.sim.integrate import fluid_loads
from tests.roundoff import ulps


def loads(model, w, tangent):
    """Return the per-body forces (n, 2) [N] of ``model`` at body velocities w (n, 2) [m/s] and axes."""
    return fluid_loads(w[None], tangent[None], model.rows(np.zeros(model.n))[None], np.zeros((1, model.n)))[0][0]


def test_pure_normal_and_pure_tangential_flow_give_eq1():
    # Eq. 1 by hand: a segment along t = (cos a, sin a) moving along its normal at v feels
    # -lambda_N v|v| along that normal, and along its axis -lambda_T v|v|.
    a = 0.7
    t = np.array([[np.cos(a), np.sin(a)]])
    n = np.array([[-np.sin(a), np.cos(a)]])
    model = FluidModel("law1", (QuadraticDrag(np.array([0.2]), np.array([0.05])),))
    # projections on (t, n) and back, a square and products: a dozen roundings (tests/roundoff.py)
    np.testing.assert_allclose(loads(model, 0.3 * n, t), -0.2 * 0.09 * n, rtol=ulps(16))
    np.testing.assert_allclose(loads(model, -0.3 * t, t), 0.05 * 0.09 * t, rtol=ulps(16))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(-5, 5), st.floats(-5, 5), st.floats(-np.pi, np.pi),
                          st.floats(0, 1), st.floats(0, 1)), min_size=1, max_size=8))
def test_drag_never_creates_energy(rows):
    # Dissipation: f . w = -lambda_T |v_T|^3 - lambda_N |v_N|^3 <= 0 for any velocity and axis.
    r = np.array(rows)
    w, t = r[:, :2], np.stack([np.cos(r[:, 2]), np.sin(r[:, 2])], -1)
    f = loads(FluidModel("law1", (QuadraticDrag(r[:, 4], r[:, 3]),)), w, t)
    # <= 0 up to the round-off of the projections and the two-term sum, on |f| |w| (up to 3e2 W here)
    assert np.all((f * w).sum(-1) <= ulps(16, 1.0) * np.linalg.norm(f, axis=-1) * np.linalg.norm(w, axis=-1))


def test_added_mass_is_inertia_only():
    # The interface contract: an added mass sets no drag column, so a model's rows are its drag's alone.
    drag = QuadraticDrag(np.full(3, 0.1), np.full(3, 0.3))
    both = FluidModel("both", (drag, AddedMass(np.full(3, 0.01), np.zeros(3), np.full(3, 1e-4))))
    np.testing.assert_array_equal(both.rows(np.ones(3)), FluidModel("drag", (drag,)).rows(np.ones(3)))
    np.testing.assert_array_equal(both.added_mass.m_N, np.full(3, 0.01))


def test_table_adapter_puts_the_body_first_and_repeats_the_arm(params, strip):
    law = drag_from_table(params, strip).law("law1")
    assert law.lambda_N[0] == strip.body_lambda_N == 0.19
    np.testing.assert_array_equal(law.lambda_N[1:11], strip.lambda_N)
    np.testing.assert_array_equal(law.lambda_T[11:], strip.lambda_T)


def test_bad_coefficients_raise_input_errors(params):
    with pytest.raises(InputError, match="segments"):
        drag_from_coefficients(params, np.ones(8), np.ones(8))
    with pytest.raises(InputError, match="non-negative"):
        QuadraticDrag(np.full(3, -0.1), np.ones(3))
    with pytest.raises(InputError, match="lambda_N is set by"):
        FluidModel("twice", (QuadraticDrag(np.ones(3), np.ones(3)), QuadraticDrag(np.ones(3), np.ones(3))))
