"""The force laws' formulas and the RK4 step, written once for every consumer (docs/model.md section 4).

Every path that evaluates a fluid force calls these functions: the identification and the
synthetic data (numpy arrays of samples), the validation, the simulator's numpy integrator
(arrays over runs and bodies), its compiled kernel (numba compiles the same functions for
scalars) and the MuJoCo export (``dragfit export mujoco`` copies this file beside its script,
which needs only numpy and mujoco). So the module imports nothing but numpy and uses only what
numba compiles: ufuncs, arithmetic, no array-only methods.

**The general drag of one body.** Its parameter row, :data:`ROW`:

    w   = v_N - u                                       (u: the wake state, 0 without memory)
    F_N = -lambda_N sgn(w) |w|^n_N
    F_T = -lambda_T sgn(v_T) |v_T|^n_T + kappa_c w^2
    du/dt = inv_length |v_N| (alpha v_N - u)

Law (1) is the row (lambda_N, lambda_T, 2, 2, 0, 0, 0); the fitted |v|^n law sets n_N, n_T; the
tangential law lambda_T, n_T, kappa_c (the straight arm's normal-to-tangential coupling, Section
IV-A); the wake model alpha and inv_length = 1 / (kappa l_stroke). Velocities [m/s], lambda
[N (s/m)^n] (kg/m at n = 2), kappa_c [kg/m], inv_length [1/m], forces [N]. At n = 2 the signed
power is x |x| by multiplication, not by pow (whose last bit differs between libms and SIMD
paths), so law (1) gives the same bytes on every CPU and in every path.
"""

from __future__ import annotations

import numpy as np

#: The columns of a body's drag parameter row, in order (see the module docstring).
ROW = ("lambda_N", "lambda_T", "n_N", "n_T", "kappa_c", "alpha", "inv_length")
#: Law (1)'s row without its two coefficients: exponents 2, no coupling, no memory.
QUADRATIC_TAIL = (2.0, 2.0, 0.0, 0.0, 0.0)

#: The classic Runge-Kutta scheme's nodes c_s (fractions of the step) and weights b_s.
RK4_NODES = (0.0, 0.5, 0.5, 1.0)
RK4_WEIGHTS = (1.0 / 6.0, 1.0 / 3.0, 1.0 / 3.0, 1.0 / 6.0)


def signed_power(x, n):
    """Return sgn(x) |x|^n [units of x^n]: x |x| exactly where n = 2, else x |x|^(n - 1).

    The two branches are blended by the 0/1 weight of n == 2 (1 x + 0 y = x exactly), which works
    alike on numpy arrays and on numba's scalars.
    """
    quadratic = n == 2.0
    return quadratic * (x * np.abs(x)) + (1.0 - quadratic) * (x * np.abs(x) ** (n - 1.0))


def drag_force(v_T, v_N, u, lambda_N, lambda_T, n_N, n_T, kappa_c):
    """Return ``(F_T, F_N)`` [N] of the general drag of one body (or arrays of bodies, broadcast).

    v_T, v_N : velocity of the body's centre along its tangent and normal, still water. [m/s]
    u : the wake state, the normal velocity of the water the body set moving (0: none). [m/s]
    lambda_N, lambda_T [N (s/m)^n], n_N, n_T [-], kappa_c [kg/m]: the row of :data:`ROW`.
    """
    w = v_N - u
    return -lambda_T * signed_power(v_T, n_T) + kappa_c * w * w, -lambda_N * signed_power(w, n_N)


def wake_rate(v_N, u, alpha, inv_length):
    """Return du/dt [m/s^2]: the water relaxing toward alpha v_N over the length 1 / inv_length [m]."""
    return inv_length * np.abs(v_N) * (alpha * v_N - u)


def wake_relax(u, v_N, alpha, inv_length, h):
    """Return u after ``h`` [s] at the constant velocity v_N [m/s]: the exact solution of :func:`wake_rate`.

    u(h) = alpha v_N + (u - alpha v_N) exp(-inv_length |v_N| h); for sampled kinematics (the CFD's
    time steps), where the relaxation may be much faster than the sampling (any kappa in a fit).
    """
    target = alpha * v_N
    return target + (u - target) * np.exp(-inv_length * np.abs(v_N) * h)


def rotation_added_mass_force(m_a, v_N, dvdt_N, omega):
    """Return ``(F_T, F_N)`` [N] of a normal added mass m_a [kg] on a body turning at omega [rad/s].

    -d/dt (m_a v_N n) with dn/dt = -omega t: F_N = -m_a dv_N/dt (the Morison term) and
    F_T = +m_a omega v_N; v_N [m/s], dv_N/dt its rate in the body's frame [m/s^2]. (The free
    swimmer carries added mass in its locked inertia instead, exact through velocity jumps.)
    """
    return m_a * omega * v_N, -m_a * dvdt_N


def axpy(out, x, a, y):
    """Write x + a y into ``out`` (arrays of one shape; ``out`` may be ``x``) and return it."""
    return np.add(x, a * y, out)


def rk4(rates, combine=axpy):
    """Return the classic RK4 step of dx/dt = rates(x, c, args): ``step(x, h, args, k, y, out)``.

    rates(x, c, args, dxdt) writes dx/dt at the fraction c of the step (0, 1/2, 1) into ``dxdt``:
    the caller knows the step's time and whatever the right-hand side needs at c. The step writes
    x(t + h) into ``out`` (not aliasing ``x``), with ``k`` and ``y`` as work arrays of x's shape.
    combine(out, x, a, y) writes x + a y: numpy's ufuncs by default (arrays of runs), an element
    loop in the compiled kernel (numba compiles ``rk4(rates, combine)`` with njit functions), so the
    scheme itself, its nodes and weights, are written here once for every path.
    """
    def step(x, h, args, k, y, out):
        rates(x, RK4_NODES[0], args, k)
        combine(out, x, h * RK4_WEIGHTS[0], k)
        for s in range(1, 4):
            combine(y, x, RK4_NODES[s] * h, k)
            rates(y, RK4_NODES[s], args, k)
            combine(out, out, h * RK4_WEIGHTS[s], k)
        return out
    return step
