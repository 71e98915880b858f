"""The force laws' formulas and the RK4 step, written once for every consumer (docs/model.md section 4).

Every path that evaluates a fluid force calls these functions: the identification and the
synthetic data (numpy arrays of samples), the validation, the simulator's numpy integrator
(arrays over runs and bodies), its compiled kernel (numba compiles the same functions for
scalars) and the MuJoCo export (``dragfit export mujoco`` copies this file beside its script,
which needs only numpy and mujoco). So the module imports nothing but numpy and uses only what
numba compiles: ufuncs, arithmetic, no array-only methods.

**The general drag of one body.** Its parameter row, :data:`ROW`:

    w   = v_N - u                                       (u: the memory state, 0 without memory)
    F_N = -lambda_N sgn(w) |w|^n_N
    F_T = -lambda_T sgn(v_T) |v_T|^n_T + kappa_c w^2
    du/dt = drive w|w| + entrain |v_N| v_N - (decay_N |v_N| + decay_V |v|) u,   |v| = sqrt(v_N^2 + v_T^2)

Law (1) is the row (lambda_N, lambda_T, 2, 2, 0, 0, 0, 0, 0); the fitted |v|^n law sets n_N, n_T;
the coupling kappa_c (the straight arm's normal-to-tangential coupling, Section IV-A); a memory
the last four: the dynamic inflow (:mod:`dragfit.laws.inflow`: the water's momentum driven by the
force, decaying at the speed through the water) drive and decay_V, the present wake memory
(:mod:`dragfit.laws.wake`: relaxing toward alpha v_N at the normal speed) entrain and decay_N.
Velocities [m/s] relative to the far-field water, lambda [N (s/m)^n] (kg/m at n = 2), kappa_c
[kg/m], the state columns [1/m], forces [N]. At n = 2 the signed power is x |x| by multiplication,
not by pow (whose last bit differs between libms and SIMD paths), so law (1) gives the same bytes
on every CPU and in every path.
"""

from __future__ import annotations

import numpy as np

#: The columns of a body's drag parameter row, in order (see the module docstring).
ROW = ("lambda_N", "lambda_T", "n_N", "n_T", "kappa_c", "drive", "entrain", "decay_N", "decay_V")
#: The columns of the memory state's rate (:func:`state_rate`), the last of :data:`ROW`. [1/m]
STATE = ROW[5:]
#: Law (1)'s row without its two coefficients: exponents 2, no coupling, no memory.
QUADRATIC_TAIL = (2.0, 2.0, 0.0, 0.0, 0.0, 0.0, 0.0)
#: The largest stiffness times sub-step of :func:`state_step` (RK4's per-step error on exp(-z) is
#: below 1e-5 of the change there; its stability limit on the real axis is 2.79). [-]
SUBSTEP = 0.25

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

    v_T, v_N : velocity of the body's centre along its tangent and normal, relative to the far-field water. [m/s]
    u : the memory state, the normal velocity of the water the body set moving (0: none). [m/s]
    lambda_N, lambda_T [N (s/m)^n], n_N, n_T [-], kappa_c [kg/m]: the row of :data:`ROW`.
    """
    w = v_N - u
    return -lambda_T * signed_power(v_T, n_T) + kappa_c * w * w, -lambda_N * signed_power(w, n_N)


def state_rate(v_T, v_N, u, drive, entrain, decay_N, decay_V):
    """Return du/dt [m/s^2] of the memory state u [m/s] (the row's :data:`STATE` columns [1/m]).

    drive w|w| (the force's momentum given to the water, w = v_N - u) + entrain |v_N| v_N (the
    water pulled toward alpha v_N) - (decay_N |v_N| + decay_V |v|) u (the water left behind, at the
    normal speed or at the speed through the water |v| = sqrt(v_N^2 + v_T^2)); velocities [m/s].
    """
    w = v_N - u
    speed = np.sqrt(v_N * v_N + v_T * v_T)
    return drive * (w * np.abs(w)) + entrain * (v_N * np.abs(v_N)) - (decay_N * np.abs(v_N) + decay_V * speed) * u


def state_stiffness(v_T, v_N, u, drive, decay_N, decay_V):
    """Return |d(du/dt)/du| [1/s] of :func:`state_rate` at (v_T, v_N, u): 2 drive |w| + decay_N |v_N| + decay_V |v|."""
    return 2.0 * drive * np.abs(v_N - u) + decay_N * np.abs(v_N) + decay_V * np.sqrt(v_N * v_N + v_T * v_T)


def state_step(u, v_T, v_N, drive, entrain, decay_N, decay_V, h):
    """Return u after ``h`` [s] at the constant velocity (v_T, v_N) [m/s]: RK4 in equal sub-steps.

    For sampled kinematics (the CFD's time steps, scalars: the sample loop's), where the memory
    may relax much faster than the sampling (any kappa in a fit): the sub-steps keep
    :func:`state_stiffness` times the sub-step within :data:`SUBSTEP` at the start of the step
    (|w| and so the stiffness only fall as u relaxes toward its fixed point at a constant velocity).
    """
    m = max(1, int(np.ceil(h * state_stiffness(v_T, v_N, u, drive, decay_N, decay_V) / SUBSTEP)))
    hs = h / m
    for _ in range(m):
        k1 = state_rate(v_T, v_N, u, drive, entrain, decay_N, decay_V)
        k2 = state_rate(v_T, v_N, u + 0.5 * hs * k1, drive, entrain, decay_N, decay_V)
        k3 = state_rate(v_T, v_N, u + 0.5 * hs * k2, drive, entrain, decay_N, decay_V)
        k4 = state_rate(v_T, v_N, u + hs * k3, drive, entrain, decay_N, decay_V)
        u = u + hs / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return u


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
