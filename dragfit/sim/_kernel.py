"""The compiled fast path of the free-run integrator (numba), for every fluid model.

Same equations, state and RK4 step as :mod:`dragfit.sim.integrate` (the reference numpy path;
tests/sim checks they agree to rounding): numba compiles the very functions the numpy path
calls, :func:`dragfit.laws.formulas.drag_force`, :func:`~dragfit.laws.formulas.state_rate` and the
step of :func:`~dragfit.laws.formulas.rk4`, so a law is never re-derived here. Every model runs:
each is a drag row per body (:data:`~dragfit.laws.formulas.ROW`) plus the added mass in the
locked inertia, and a memory state per body when it has memory. Runs go in parallel threads (numba
prange).
"""

from __future__ import annotations

import math

import numpy as np

from dragfit.laws import formulas
from dragfit.laws.base import compiled_formulas

numba = None          # imported on first use (keeps `import dragfit` and the CLI start fast)
_COMPILED = {}


def _rates_py(X, c, args, out):
    """Write dX/dt of run r at the fraction c of step n into ``out``; args = (centre, centre_dot, tangent,
    rows, inv_inertia, shape_momentum, n, r), the CycleShape's arrays whole (indexing them element by
    element is three times faster in numba than taking each step's slices)."""
    centre, centre_dot, tangent, rows_all, Minv_all, g_all, n, r = args
    s = int(2.0 * c)
    Minv, g = Minv_all[n, s, r], g_all[n, s, r]
    rows = rows_all[r]
    cs, sn = math.cos(X[2]), math.sin(X[2])
    r0 = cs * X[3] + sn * X[4] - g[0]
    r1 = -sn * X[3] + cs * X[4] - g[1]
    r2 = X[5] - (X[0] * X[4] - X[1] * X[3]) - g[2]
    ux = Minv[0, 0] * r0 + Minv[0, 1] * r1 + Minv[0, 2] * r2
    uy = Minv[1, 0] * r0 + Minv[1, 1] * r1 + Minv[1, 2] * r2
    om = Minv[2, 0] * r0 + Minv[2, 1] * r1 + Minv[2, 2] * r2
    memory = X.size > 6
    q0 = 0.0
    q1 = 0.0
    q2 = 0.0
    for b in range(centre.shape[3]):
        cx, cy = centre[n, s, r, b, 0], centre[n, s, r, b, 1]
        wx = ux - om * cy + centre_dot[n, s, r, b, 0]
        wy = uy + om * cx + centre_dot[n, s, r, b, 1]
        tx, ty = tangent[n, s, r, b, 0], tangent[n, s, r, b, 1]
        vt = wx * tx + wy * ty
        vn = wy * tx - wx * ty
        u = X[6 + b] if memory else 0.0
        ft, fn = _drag(vt, vn, u, rows[b, 0], rows[b, 1], rows[b, 2], rows[b, 3], rows[b, 4])
        if memory:
            out[6 + b] = _state(vt, vn, u, rows[b, 5], rows[b, 6], rows[b, 7], rows[b, 8])
        fx = ft * tx - fn * ty
        fy = ft * ty + fn * tx
        q0 += fx
        q1 += fy
        q2 += cx * fy - cy * fx
    Fx = cs * q0 - sn * q1
    Fy = sn * q0 + cs * q1
    out[0] = cs * ux - sn * uy
    out[1] = sn * ux + cs * uy
    out[2] = om
    out[3] = Fx
    out[4] = Fy
    out[5] = X[0] * Fy - X[1] * Fx + q2
    return out


def _combine_py(out, x, a, y):
    """out = x + a y, element by element (the compiled kernel's combine of formulas.rk4)."""
    for i in range(x.size):
        out[i] = x[i] + a * y[i]
    return out


def _twist_py(X, Minv, g):
    """Body twist (u_x, u_y, omega) in the body frame from the momentum state (as integrate.body_twist)."""
    cs, sn = math.cos(X[2]), math.sin(X[2])
    r0 = cs * X[3] + sn * X[4] - g[0]
    r1 = -sn * X[3] + cs * X[4] - g[1]
    r2 = X[5] - (X[0] * X[4] - X[1] * X[3]) - g[2]
    return (Minv[0, 0] * r0 + Minv[0, 1] * r1 + Minv[0, 2] * r2, Minv[1, 0] * r0 + Minv[1, 1] * r1 + Minv[1, 2] * r2,
            Minv[2, 0] * r0 + Minv[2, 1] * r1 + Minv[2, 2] * r2)


def _args(c, cd, tg, rows, Minv, g, n, r):
    return c, cd, tg, rows, Minv, g, n, r          # a tuple: the right-hand side's args of formulas.rk4


def _free_runs_py(c, cd, tg, rows, Minv, g, step, period, n_state, rtol, atol, max_cycles, V, cycles, converged):
    N, R = c.shape[0], c.shape[2]
    for r in numba.prange(R):
        X, X1 = np.zeros(n_state), np.zeros(n_state)
        k, y = np.zeros(n_state), np.zeros(n_state)
        h = step[r]
        x_prev = 0.0
        V_prev = np.nan
        converged[r] = False
        for cycle in range(1, max_cycles + 1):
            for n in range(N):
                _step(X, h, _args(c, cd, tg, rows, Minv, g, n, r), k, y, X1)
                X, X1 = X1, X
            Vk = (X[0] - x_prev) / period[r]
            V[r] = Vk
            cycles[r] = cycle
            if abs(Vk - V_prev) <= rtol * abs(Vk) + atol:
                converged[r] = True
                break
            x_prev = X[0]
            V_prev = Vk


def _record_run_py(c, cd, tg, rows, Minv, g, h, period, rtol, atol, max_cycles, S, W):
    """One run from rest, storing the state at every step start and end in S (K N + 1, n_state) and the
    body twist (u_x, u_y, omega) at every step start in W (K N, 3); returns (cycles, converged)."""
    N = c.shape[0]
    X, X1 = np.zeros(S.shape[1]), np.zeros(S.shape[1])
    k, y = np.zeros(S.shape[1]), np.zeros(S.shape[1])
    x_prev = 0.0
    V_prev = np.nan
    i = 0
    for cycle in range(1, max_cycles + 1):
        for n in range(N):
            S[i] = X
            W[i, 0], W[i, 1], W[i, 2] = _twist_py(X, Minv[n, 0, 0], g[n, 0, 0])
            _step(X, h, _args(c, cd, tg, rows, Minv, g, n, 0), k, y, X1)
            X, X1 = X1, X
            i += 1
        Vk = (X[0] - x_prev) / period
        if abs(Vk - V_prev) <= rtol * abs(Vk) + atol:
            S[i] = X
            return cycle, True
        x_prev = X[0]
        V_prev = Vk
    S[i] = X
    return max_cycles, False


_drag = formulas.drag_force
_state = formulas.state_rate
_step = formulas.rk4(_rates_py, _combine_py)


def available() -> bool:
    """Return True if numba can be imported (the compiled path is usable)."""
    try:
        import numba as _  # noqa: F401
    except ImportError:  # pragma: no cover - numba is a dependency; the numpy path still works
        return False
    return True


def compiled():
    """Compile (or load from numba's cache) the kernel once; return the free-run driver."""
    global numba, _drag, _state, _step, _twist_py, _args
    if "free" not in _COMPILED:
        import numba as nb

        numba = nb
        jit = nb.njit(cache=True)
        # globals of the functions below, resolved when they compile: the laws' own formulas
        laws = compiled_formulas()
        _drag, _state = laws["drag_force"], laws["state_rate"]
        _twist_py, _args = jit(_twist_py), jit(_args)
        rates = _COMPILED["rates"] = jit(_rates_py)
        _step = jit(formulas.rk4(rates, jit(_combine_py)))
        _COMPILED["free"] = nb.njit(cache=True, parallel=True)(_free_runs_py)
        _COMPILED["record"] = jit(_record_run_py)
    return _COMPILED["free"]


def set_threads(n: int) -> int:
    """Set numba's thread count for the kernel; return the previous count."""
    compiled()
    before = numba.get_num_threads()
    numba.set_num_threads(int(n))
    return before


def _arrays(shape):
    return (shape.centre, shape.centre_dot, shape.tangent, np.ascontiguousarray(shape.rows), shape.inv_inertia,
            shape.shape_momentum)


def rates_at(shape, X, c: float, n: int, r: int = 0) -> np.ndarray:
    """Return the compiled dX/dt (n_state,) of run ``r`` at the fraction c of step n (for comparisons)."""
    compiled()
    X = np.asarray(X, dtype=float)
    return _COMPILED["rates"](X, float(c), _args(*_arrays(shape), int(n), int(r)), np.zeros(X.size))


def run_free(shape, rtol, atol, max_cycles):
    """Return (V [m/s], cycles, converged), (R,) each, for the runs of ``shape`` from rest."""
    R = shape.period.shape[0]
    V, cycles, conv = np.zeros(R), np.zeros(R, dtype=np.int64), np.zeros(R, dtype=np.bool_)
    compiled()(*_arrays(shape), shape.step.copy(), shape.period.copy(), int(shape.n_state), float(rtol), float(atol),
               int(max_cycles), V, cycles, conv)
    return V, cycles, conv


def record_run(shape, rtol, atol, max_cycles):
    """Return (states (K N + 1, n_state), twists (K N, 3), cycles, converged) of the single run of
    ``shape`` from rest, states at every step start plus the final one (as the numpy path)."""
    compiled()
    N = shape.steps_per_cycle
    S = np.zeros((max_cycles * N + 1, shape.n_state))
    W = np.zeros((max_cycles * N, 3))
    cycles, conv = _COMPILED["record"](*_arrays(shape), float(shape.step[0]), float(shape.period[0]), float(rtol),
                                       float(atol), int(max_cycles), S, W)
    return S[:cycles * N + 1], W[:cycles * N], int(cycles), bool(conv)
