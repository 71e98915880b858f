"""Momentum-formulation integrator of the swimmer, vectorised over a batch of runs.

State per run: the body pose (x, y, theta) in the world frame and the total linear momentum
P and angular momentum H_O of swimmer (plus added fluid impulse) about the world origin O, and,
for a fluid model with memory, the memory state u of every body (:mod:`dragfit.laws.inflow`).
Their rates are the external fluid forces, dP/dt = sum F_k and dH_O/dt = sum (r_k x F_k + tau_k);
the body twist is recovered at every stage from the momentum and the prescribed shape through
the locked inertia (a 3x3 solve). Nothing needs phi_ddot, so the velocity jumps of the sculling
law are exact: the momentum is continuous across them, the twist jumps.

Integrator: classic RK4 (:func:`dragfit.laws.formulas.rk4`, the one every path uses) with a
fixed step h = T / steps_per_cycle, the gait's breakpoints
(stroke reversals) on step boundaries, so that no step straddles a velocity jump. Inside a step
the right-hand side is smooth except where a velocity component crosses zero (v|v| has a jump in
its second derivative there), which is why the measured order is about 3 rather than 4.
phi_dot is evaluated a hair (1e-9 h) inside the step at its two ends, so each step sees the
one-sided limits of its own stroke, and floating-point rounding of t cannot pick the wrong one.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from dragfit import limits
from dragfit.errors import InputError, ParameterError
from dragfit.laws import formulas
from dragfit.laws.formulas import ROW, STATE
from dragfit.sim.forces import arm_radii, shape_strokes
from dragfit.sim.model import arm_angles, body_masses, chain_kinematics, momentum_map

#: RK4 sample points inside a step (c = 0, 1/2, 1).
_C = np.array([0.0, 0.5, 1.0])
_INSIDE = 1e-9


@dataclass
class CycleShape:
    """The prescribed shape of a batch of runs at the RK4 sample times of one period.

    Arrays are laid out (step, sample, run, ...) with sample 0, 1, 2 at t_n, t_n + h/2, t_n + h.

    centre, centre_dot, tangent, rot_centre : (N, 3, R, n_body, 2) float
        Body-frame centres [m], their shape velocity [m/s], unit axes [-], J centre [m].
    angle_dot : (N, 3, R, n_body) float  [rad/s]
    inv_inertia : (N, 3, R, 3, 3) float  inverse locked inertia [1/kg, ...]
    shape_momentum : (N, 3, R, 3) float  momentum of the shape change, body frame [kg m/s, kg m^2/s]
    period, step : (R,) float  [s]
    rows : (R, n_body, len(ROW)) float  the fluid model's drag rows per run (a memory's relaxation
        length may depend on each gait's stroke) [units of :data:`~dragfit.laws.formulas.ROW`]
    memory : bool  the state carries a memory state u per body after the six rigid-body entries
    """

    centre: np.ndarray
    centre_dot: np.ndarray
    tangent: np.ndarray
    rot_centre: np.ndarray
    angle_dot: np.ndarray
    inv_inertia: np.ndarray
    shape_momentum: np.ndarray
    period: np.ndarray
    step: np.ndarray
    rows: np.ndarray
    memory: bool = False

    @property
    def steps_per_cycle(self) -> int:
        return self.centre.shape[0]

    @property
    def n_state(self) -> int:
        """Entries of a run's state: 6, plus one memory state per body with memory."""
        return 6 + (self.rows.shape[1] if self.memory else 0)

    def subset(self, index) -> "CycleShape":
        """Return the shape of the runs ``index`` only."""
        return CycleShape(*(getattr(self, f)[:, :, index] for f in
                            ("centre", "centre_dot", "tangent", "rot_centre", "angle_dot",
                             "inv_inertia", "shape_momentum")), self.period[index], self.step[index],
                          self.rows[index], self.memory)


def check_steps(gait, steps_per_cycle: int) -> None:
    """Raise InputError unless every breakpoint of ``gait`` falls on a step boundary."""
    if int(steps_per_cycle) != steps_per_cycle or steps_per_cycle < 1:
        raise InputError(f"steps_per_cycle: expected a whole number >= 1, got {steps_per_cycle!r}")
    for b in getattr(gait, "breakpoints", ()):
        k = b / gait.period * steps_per_cycle
        if abs(k - round(k)) > 1e-9:
            raise InputError(f"steps_per_cycle: {steps_per_cycle} puts the gait's breakpoint at t = {b:.6g} s "
                             f"between steps; use a multiple of {_multiple(gait)}")


def _multiple(gait) -> int:
    for m in range(1, 1001):
        if all(abs(b / gait.period * m - round(b / gait.period * m)) < 1e-9 for b in gait.breakpoints):
            return m
    return 1


def cycle_shape(params, gaits, fluid, steps_per_cycle: int | None) -> CycleShape:
    """Return the shape samples of one period for every gait of ``gaits`` (a batch of runs).

    steps_per_cycle : int, or None for automatic: :data:`AUTO_STEPS`, raised to the next multiple
    that puts every gait's breakpoints on step boundaries where a memory state needs more steps for
    the accuracy of law (1)'s default (:data:`AUTO_RELAXATION_STEP`); a number given is kept, and
    too few for the memory's stability (:func:`check_relaxation`) raise ParameterError.
    """
    if steps_per_cycle is not None:
        return _cycle_shape(params, gaits, fluid, int(steps_per_cycle), False)
    multiple = math.lcm(*(_multiple(g) for g in gaits))
    shape = _cycle_shape(params, gaits, fluid, AUTO_STEPS, True)
    for _ in range(3):  # the finer sampling may meet a faster instant: check again
        need = steps_needed(shape, AUTO_RELAXATION_STEP, relative=1.0)
        if need <= shape.steps_per_cycle:
            return shape
        steps = -(-need // multiple) * multiple  # a wake of kappa near 0 asked for gigabytes, unchecked
        limits.check("steps", steps, f"fluid model {fluid.name!r}: the steps per period its wake's relaxation needs")
        shape = _cycle_shape(params, gaits, fluid, steps, True)
    check_relaxation(shape)
    return shape


def _cycle_shape(params, gaits, fluid, steps_per_cycle: int, automatic: bool) -> CycleShape:
    N = int(steps_per_cycle)
    for gait in gaits:
        check_steps(gait, N)
    if fluid.n != params.n_bodies:
        raise InputError(f"fluid model {fluid.name!r}: {fluid.n} bodies; the swimmer has {params.n_bodies}")
    mass, inertia = body_masses(params)
    added = fluid.added_mass
    aT, aN, aJ = (None, None, None) if added is None else (added.m_T, added.m_N, added.J)
    period = np.array([g.period for g in gaits], dtype=float)
    step = period / N
    t = (np.arange(N)[:, None, None] + _C[:, None]) * step                # (N, 3, R)
    t_rate = t + np.array([_INSIDE, 0.0, -_INSIDE])[:, None] * step
    def per_run(f, times):  # one gait's joint angles at its times, as (N, 3, n_arms, n_joints)
        return arm_angles(params, f(times.ravel())).reshape(N, 3, params.n_arms, -1)

    phi = np.stack([per_run(g.phi, t[:, :, r]) for r, g in enumerate(gaits)], axis=2)
    phi_dot = np.stack([per_run(g.phi_dot, t_rate[:, :, r]) for r, g in enumerate(gaits)], axis=2)
    c, cd, tg, ad = chain_kinematics(params, phi, phi_dot)
    matrix, g = momentum_map(c, tg, cd, ad, mass, inertia, aT, aN, aJ)
    strokes = shape_strokes(cd, tg, period[:, None])                         # (R, n_body) [m]
    radii = arm_radii(params)
    rows = np.stack([fluid.rows(stroke, radii) for stroke in strokes])
    shape = CycleShape(c, cd, tg, np.stack([-c[..., 1], c[..., 0]], axis=-1), ad, np.linalg.inv(matrix), g,
                       period, step, rows, fluid.memory)
    if not automatic:
        check_relaxation(shape)
    return shape


#: The largest stiffness times step the memory state may have: RK4's stability limit on the
#: real axis is 2.79; below 1.5 its per-step error on exp(-z) is under 1.5 %. [-]
MAX_RELAXATION_STEP = 1.5
#: The stiffness times step the automatic steps keep to (|w| bounded by |v|, :func:`_relaxation_step`):
#: the accuracy of law (1)'s default (halving the step changes V/L by under 1e-6). Measured on the
#: present wake over the Fig. 10 (A, psi) grid: V/L against a run at 1,120 steps differs by 7.1e-5 at
#: 140 steps (0.67 per step), 3.6e-6 at 280, 6.6e-7 at 420 (0.22), 1.9e-7 at 560; 0.2 gives 469 steps.
#: The bundled inflow: 532 steps on the Fig. 9 gait, 658 at A = 25 deg, V/L within 1.6e-8 of 2,800. [-]
AUTO_RELAXATION_STEP = 0.2
#: The automatic number of steps per period before a memory asks for more (the default of the runs).
AUTO_STEPS = 140


def _relaxation_step(shape: CycleShape, relative: float = 2.0) -> float:
    """Return the largest stiffness of the memory times step, at the shape's own speeds. [-]

    The stiffness (:func:`~dragfit.laws.formulas.state_stiffness`) is bounded with |w| <= relative |v|,
    |v| the largest shape speed of the body: 2 for stability (the water the body set moving does not
    outrun it), 1 for the automatic steps' accuracy (|w| reaches about 1.1 |v| at the power stroke's
    start, briefly; the steps so chosen keep V/L within 1e-8 of a run at three times as many).
    """
    if not shape.memory:
        return 0.0
    state = {c: shape.rows[..., ROW.index(c)] for c in STATE}                        # (R, n_body)
    speed = np.linalg.norm(shape.centre_dot, axis=-1).max(axis=(0, 1))              # (R, n_body)
    stiffness = (2.0 * relative * state["drive"] + state["decay_N"] + state["decay_V"]) * speed
    return float(np.max(stiffness * shape.step[:, None]))


def steps_needed(shape: CycleShape, limit: float = MAX_RELAXATION_STEP, relative: float = 2.0) -> int:
    """Return the fewest steps per period that keep every memory's stiffness x step within ``limit`` [-]
    (its |w| bounded by ``relative`` |v|, :func:`_relaxation_step`)."""
    return int(np.ceil(_relaxation_step(shape, relative) / limit * shape.steps_per_cycle))


def check_relaxation(shape: CycleShape) -> None:
    """Raise ParameterError when a memory relaxes faster than the RK4 step can follow (at the shape's own speeds)."""
    worst = _relaxation_step(shape)
    if worst > MAX_RELAXATION_STEP:
        raise ParameterError("steps_per_cycle", f"{shape.steps_per_cycle} steps let the memory state relax by "
                             f"{worst:.3g} times its rate in one step (at most {MAX_RELAXATION_STEP:g}); expected at "
                             f"least {steps_needed(shape)}")


def body_twist(X, inv_inertia, shape_momentum):
    """Return the body twist (u_x, u_y, omega) in the body frame from the momentum state.

    X : (R, 6) float  x, y [m], theta [rad], P_x, P_y [kg m/s], H_O [kg m^2/s]
    Returns (R, 3) float  [m/s, m/s, rad/s]
    """
    c, s = np.cos(X[:, 2]), np.sin(X[:, 2])
    px = c * X[:, 3] + s * X[:, 4]
    py = -s * X[:, 3] + c * X[:, 4]
    hb = X[:, 5] - (X[:, 0] * X[:, 4] - X[:, 1] * X[:, 3])   # about the body centre
    rhs = np.stack([px, py, hb], axis=-1) - shape_momentum
    return np.einsum("rij,rj->ri", inv_inertia, rhs)


def body_velocities(xi, rot_centre, centre_dot, angle_dot):
    """Return each body's centre velocity [m/s] (R, n_body, 2) and angular velocity [rad/s]
    (R, n_body), body frame, from the body twist xi (R, 3)."""
    w = xi[:, None, :2] + xi[:, 2, None, None] * rot_centre + centre_dot
    return w, xi[:, 2, None] + angle_dot


def external_load(f, tau, centre):
    """Return the total fluid force (R, 2) [N] and moment about the body centre (R,) [N m],
    body frame, from the per-body forces f (R, n_body, 2) and moments tau (R, n_body)."""
    F = f.sum(axis=1)
    M = (centre[..., 0] * f[..., 1] - centre[..., 1] * f[..., 0]).sum(axis=1) + tau.sum(axis=1)
    return F, M


def fluid_loads(w, tangent, rows, u):
    """Return each body's fluid force f (R, n_body, 2) [N], moment (R, n_body) [N m] and memory rate [m/s^2].

    w, tangent : (R, n_body, 2) body velocities through the water [m/s] and unit axes [-];
    rows : (R, n_body, len(ROW));  u : (R, n_body) memory state [m/s] (zeros without memory).
    """
    tx, ty = tangent[..., 0], tangent[..., 1]
    v_T = w[..., 0] * tx + w[..., 1] * ty
    v_N = w[..., 1] * tx - w[..., 0] * ty          # along n = (-ty, tx)
    p = np.moveaxis(rows, -1, 0)
    first = ROW.index(STATE[0])
    F_T, F_N = formulas.drag_force(v_T, v_N, u, *p[:first])
    du = formulas.state_rate(v_T, v_N, u, *p[first:])
    return np.stack([F_T * tx - F_N * ty, F_T * ty + F_N * tx], axis=-1), np.zeros(v_N.shape), du


def _wake(X, shape):
    return X[:, 6:] if shape.memory else np.zeros(shape.rows.shape[:2])


def rates(X, c, args, dX=None):
    """Return dX/dt (R, n_state) at the fraction ``c`` (0, 1/2, 1) of step ``n``, written into ``dX`` if
    given; args = (shape, n)."""
    shape, n = args
    s = int(2.0 * c)
    xi = body_twist(X, shape.inv_inertia[n, s], shape.shape_momentum[n, s])
    w, Om = body_velocities(xi, shape.rot_centre[n, s], shape.centre_dot[n, s], shape.angle_dot[n, s])
    f, tau, du = fluid_loads(w, shape.tangent[n, s], shape.rows, _wake(X, shape))
    Fb, Mb = external_load(f, tau, shape.centre[n, s])
    cs, si = np.cos(X[:, 2]), np.sin(X[:, 2])
    Fx, Fy = cs * Fb[:, 0] - si * Fb[:, 1], si * Fb[:, 0] + cs * Fb[:, 1]
    dX = np.empty_like(X) if dX is None else dX
    dX[:, 0] = cs * xi[:, 0] - si * xi[:, 1]
    dX[:, 1] = si * xi[:, 0] + cs * xi[:, 1]
    dX[:, 2] = xi[:, 2]
    dX[:, 3], dX[:, 4] = Fx, Fy
    dX[:, 5] = X[:, 0] * Fy - X[:, 1] * Fx + Mb
    if shape.memory:
        dX[:, 6:] = du
    return dX


_step = formulas.rk4(rates)


def rk4_cycle(X, shape: CycleShape, record=None):
    """Advance the state X (R, n_state) by one period; return the new state.

    record : callable(n, X, xi) or None, called at the start of every step with the state and
    the body twist there (right limit at a velocity jump).
    """
    h = shape.step[:, None]
    k, y = np.empty_like(X), np.empty_like(X)
    for n in range(shape.steps_per_cycle):
        if record is not None:
            record(n, X, body_twist(X, shape.inv_inertia[n, 0], shape.shape_momentum[n, 0]))
        X = _step(X, h, (shape, n), k, y, np.empty_like(X))
    return X


def initial_state(shape: CycleShape) -> np.ndarray:
    """Return the state at rest: body at the origin, theta = 0, zero momentum, still water. (R, n_state) float"""
    return np.zeros((shape.period.shape[0], shape.n_state))


#: Periods a tethered run with memory is integrated at most, and the change of the memory state
#: over a period [m/s] below which it counts as periodic.
TETHER_MAX_CYCLES = 200
TETHER_ATOL = 1e-12


def held_twist(shape: CycleShape, speed=0.0) -> np.ndarray:
    """Return the body twist (R, 3) of the held swimmer: at rest (tethered) or towed forward at ``speed``.

    speed : float or (R,) float, the body's constant forward speed U through still water [m/s]
    (0: tethered). The twist is (U, 0, 0) in the body frame: no yaw, no sideslip.
    """
    xi = np.zeros((shape.period.shape[0], 3))
    xi[:, 0] = speed
    return xi


def _tether_rates(U, c, args, dU=None):
    """d(memory state)/dt (R, n_body) of the held swimmer at the fraction c of step n, into ``dU`` if given;
    args = (shape, n, twist)."""
    shape, n, twist = args
    s = int(2.0 * c)
    w, _ = body_velocities(twist, shape.rot_centre[n, s], shape.centre_dot[n, s], shape.angle_dot[n, s])
    rate = fluid_loads(w, shape.tangent[n, s], shape.rows, U)[2]
    if dU is None:
        return rate
    dU[...] = rate
    return dU


_tether_step = formulas.rk4(_tether_rates)


def tethered_wake(shape: CycleShape, speed=0.0) -> np.ndarray:
    """Return the memory states (N, 3, R, n_body) [m/s] of the held swimmer's periodic state at the samples.

    speed : the towed swimmer's forward speed [m/s] (:func:`held_twist`); 0: tethered.

    From still water, periods are integrated with RK4 until the state at the period's start
    changes by at most :data:`TETHER_ATOL` (or :data:`TETHER_MAX_CYCLES` periods); at the step's
    middle the state is the cubic Hermite value from both ends and their rates (error O(h^4), the
    order of the step). Without memory: zeros.
    """
    N, R, nb = shape.steps_per_cycle, shape.period.shape[0], shape.rows.shape[1]
    U = np.zeros((R, nb))
    out = np.zeros((N, 3, R, nb))
    if not shape.memory:
        return out
    h = shape.step[:, None]
    twist = held_twist(shape, speed)
    k, y = np.empty_like(U), np.empty_like(U)
    for _ in range(TETHER_MAX_CYCLES):
        start = U.copy()
        for n in range(N):
            U1 = _tether_step(U, h, (shape, n, twist), k, y, np.empty_like(U))
            slope = _tether_rates(U, 0.0, (shape, n, twist)) - _tether_rates(U1, 1.0, (shape, n, twist))
            out[n, 0], out[n, 1], out[n, 2] = U, 0.5 * (U + U1) + h / 8.0 * slope, U1
            U = U1
        if np.max(np.abs(U - start)) <= TETHER_ATOL:
            break
    return out


def tethered_loads(shape: CycleShape, speed=0.0):
    """Return the fluid load on the held swimmer at the sample times of one period (its periodic state).

    speed : float or (R,) float, the towed swimmer's constant forward speed U [m/s] (0: tethered,
        the body at rest): the body moves at (U, 0) through still water, its arms sculling.
    Returns (F, M, F_body): (N, 3, R, 2) float [N] body frame (= world frame, theta = 0),
    (N, 3, R) float [N m] about the body centre, and the main body's own part of F,
    (N, 3, R, 2) float [N] (the arms' part is F - F_body).
    """
    N = shape.steps_per_cycle
    R = shape.period.shape[0]
    F = np.empty((N, 3, R, 2))
    F_body = np.empty((N, 3, R, 2))
    M = np.empty((N, 3, R))
    twist = held_twist(shape, speed)
    wake = tethered_wake(shape, speed)
    for n in range(N):
        for s in range(3):
            w, Om = body_velocities(twist, shape.rot_centre[n, s], shape.centre_dot[n, s], shape.angle_dot[n, s])
            f, tau, _ = fluid_loads(w, shape.tangent[n, s], shape.rows, wake[n, s])
            F[n, s], M[n, s] = external_load(f, tau, shape.centre[n, s])
            F_body[n, s] = f[:, 0]
    return F, M, F_body


def simpson_mean(values, step, period):
    """Return the period mean of samples at (t_n, t_n + h/2, t_n + h) by Simpson's rule per step.

    values : (N, 3, R, ...) float;  step, period : (R,) float [s]
    """
    per_step = (values[:, 0] + 4.0 * values[:, 1] + values[:, 2]) / 6.0
    scale = (step / period).reshape((-1,) + (1,) * (per_step.ndim - 2))
    return per_step.sum(axis=0) * scale
