"""The drag law (eq. 1), the force interface and the coefficient-table adapter."""

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from dragfit.errors import InputError
from dragfit.sim import AddedMass, Combined, QuadraticDrag, drag_from_coefficients, drag_from_table, quadratic_drag


def test_pure_normal_and_pure_tangential_flow_give_eq1():
    # Eq. 1 by hand: a segment along t = (cos a, sin a) moving along its normal at v feels
    # -lambda_N v|v| along that normal, and along its axis -lambda_T v|v|.
    a = 0.7
    t = np.array([[np.cos(a), np.sin(a)]])
    n = np.array([[-np.sin(a), np.cos(a)]])
    f = quadratic_drag(0.3 * n, t, np.array([0.05]), np.array([0.2]))
    np.testing.assert_allclose(f, -0.2 * 0.09 * n, rtol=1e-14)
    f = quadratic_drag(-0.3 * t, t, np.array([0.05]), np.array([0.2]))
    np.testing.assert_allclose(f, 0.05 * 0.09 * t, rtol=1e-14)


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.floats(-5, 5), st.floats(-5, 5), st.floats(-np.pi, np.pi),
                          st.floats(0, 1), st.floats(0, 1)), min_size=1, max_size=8))
def test_drag_never_creates_energy(rows):
    # Dissipation: f . w = -lambda_T |v_T|^3 - lambda_N |v_N|^3 <= 0 for any velocity and axis.
    r = np.array(rows)
    w, t = r[:, :2], np.stack([np.cos(r[:, 2]), np.sin(r[:, 2])], -1)
    f = quadratic_drag(w, t, r[:, 3], r[:, 4])
    assert np.all((f * w).sum(-1) <= 1e-15)


def test_added_mass_is_inertia_only_and_combines_with_drag():
    # The interface contract: AddedMass adds no force, QuadraticDrag no inertia; Combined sums both.
    drag = QuadraticDrag(np.full(3, 0.1), np.full(3, 0.3))
    added = AddedMass(np.zeros(3), np.full(3, 0.01), np.full(3, 1e-4))
    both = Combined(drag, added)
    w, t, om = np.ones((3, 2)), np.tile([1.0, 0.0], (3, 1)), np.ones(3)
    np.testing.assert_array_equal(both.forces(w, t, om)[0], drag.forces(w, t, om)[0])
    np.testing.assert_array_equal(both.added_inertia(3)[1], np.full(3, 0.01))
    assert np.all(added.forces(w, t, om)[0] == 0) and np.all(drag.added_inertia(3)[1] == 0)


def test_table_adapter_puts_the_body_first_and_repeats_the_arm(params, strip):
    drag = drag_from_table(params, strip)
    assert drag.lambda_N[0] == strip.body_lambda_N == 0.19
    np.testing.assert_array_equal(drag.lambda_N[1:11], strip.lambda_N)
    np.testing.assert_array_equal(drag.lambda_T[11:], strip.lambda_T)


def test_bad_coefficients_raise_input_errors(params):
    with pytest.raises(InputError, match="segments"):
        drag_from_coefficients(params, np.ones(8), np.ones(8))
    with pytest.raises(InputError, match="non-negative"):
        QuadraticDrag(np.full(3, -0.1), np.ones(3))
