"""The compiled fast path of the free-run integrator (numba), for the quadratic drag law.

Same equations, state and RK4 scheme as :mod:`dragfit.sim.integrate` (the reference numpy
path; tests/sim checks they agree to rounding), with the drag law inlined, so one stage is a
few hundred flops with no Python in the loop. Runs go in parallel threads (numba prange).
"""

from __future__ import annotations

import math

import numpy as np

numba = None          # imported on first use (keeps `import dragfit` and the CLI start fast)
free_runs = None      # the compiled driver, built by compiled()
_COMPILED = {}


def _rates_py(X, c, cd, tg, lam, Minv, g, out):
    """dX/dt of one run at one sample: c, cd, tg (n_body, 2) centre, shape velocity, tangent."""
    cs, sn = math.cos(X[2]), math.sin(X[2])
    r0 = cs * X[3] + sn * X[4] - g[0]
    r1 = -sn * X[3] + cs * X[4] - g[1]
    r2 = X[5] - (X[0] * X[4] - X[1] * X[3]) - g[2]
    ux = Minv[0, 0] * r0 + Minv[0, 1] * r1 + Minv[0, 2] * r2
    uy = Minv[1, 0] * r0 + Minv[1, 1] * r1 + Minv[1, 2] * r2
    om = Minv[2, 0] * r0 + Minv[2, 1] * r1 + Minv[2, 2] * r2
    q0 = 0.0
    q1 = 0.0
    q2 = 0.0
    for b in range(c.shape[0]):
        wx = ux - om * c[b, 1] + cd[b, 0]
        wy = uy + om * c[b, 0] + cd[b, 1]
        tx, ty = tg[b, 0], tg[b, 1]
        vt = wx * tx + wy * ty
        vn = wy * tx - wx * ty
        ft = -lam[b, 0] * vt * abs(vt)
        fn = -lam[b, 1] * vn * abs(vn)
        fx = ft * tx - fn * ty
        fy = ft * ty + fn * tx
        q0 += fx
        q1 += fy
        q2 += c[b, 0] * fy - c[b, 1] * fx
    Fx = cs * q0 - sn * q1
    Fy = sn * q0 + cs * q1
    out[0] = cs * ux - sn * uy
    out[1] = sn * ux + cs * uy
    out[2] = om
    out[3] = Fx
    out[4] = Fy
    out[5] = X[0] * Fy - X[1] * Fx + q2


def _free_runs_py(c, cd, tg, lam, Minv, g, step, period, rtol, atol, max_cycles, V, cycles, converged):
    N, R = c.shape[0], c.shape[2]
    for r in numba.prange(R):
        X = np.zeros(6)
        Y = np.zeros(6)
        k1 = np.zeros(6)
        k2 = np.zeros(6)
        k3 = np.zeros(6)
        k4 = np.zeros(6)
        h = step[r]
        x_prev = 0.0
        V_prev = np.nan
        converged[r] = False
        for cycle in range(1, max_cycles + 1):
            for n in range(N):
                _rates(X, c[n, 0, r], cd[n, 0, r], tg[n, 0, r], lam, Minv[n, 0, r], g[n, 0, r], k1)
                for i in range(6):
                    Y[i] = X[i] + 0.5 * h * k1[i]
                _rates(Y, c[n, 1, r], cd[n, 1, r], tg[n, 1, r], lam, Minv[n, 1, r], g[n, 1, r], k2)
                for i in range(6):
                    Y[i] = X[i] + 0.5 * h * k2[i]
                _rates(Y, c[n, 1, r], cd[n, 1, r], tg[n, 1, r], lam, Minv[n, 1, r], g[n, 1, r], k3)
                for i in range(6):
                    Y[i] = X[i] + h * k3[i]
                _rates(Y, c[n, 2, r], cd[n, 2, r], tg[n, 2, r], lam, Minv[n, 2, r], g[n, 2, r], k4)
                for i in range(6):
                    X[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
            Vk = (X[0] - x_prev) / period[r]
            V[r] = Vk
            cycles[r] = cycle
            if abs(Vk - V_prev) <= rtol * abs(Vk) + atol:
                converged[r] = True
                break
            x_prev = X[0]
            V_prev = Vk


def _record_run_py(c, cd, tg, lam, Minv, g, h, period, rtol, atol, max_cycles, S, W):
    """One run from rest, storing the state at every step start and end in S (K N + 1, 6) and the
    body twist (u_x, u_y, omega) at every step start in W (K N, 3); returns (cycles, converged)."""
    N = c.shape[0]
    X = np.zeros(6)
    Y = np.zeros(6)
    k1 = np.zeros(6)
    k2 = np.zeros(6)
    k3 = np.zeros(6)
    k4 = np.zeros(6)
    x_prev = 0.0
    V_prev = np.nan
    i = 0
    for cycle in range(1, max_cycles + 1):
        for n in range(N):
            for m in range(6):
                S[i, m] = X[m]
            _rates(X, c[n, 0, 0], cd[n, 0, 0], tg[n, 0, 0], lam, Minv[n, 0, 0], g[n, 0, 0], k1)
            cs, sn = math.cos(X[2]), math.sin(X[2])
            W[i, 0] = cs * k1[0] + sn * k1[1]          # back to the body frame
            W[i, 1] = -sn * k1[0] + cs * k1[1]
            W[i, 2] = k1[2]
            for m in range(6):
                Y[m] = X[m] + 0.5 * h * k1[m]
            _rates(Y, c[n, 1, 0], cd[n, 1, 0], tg[n, 1, 0], lam, Minv[n, 1, 0], g[n, 1, 0], k2)
            for m in range(6):
                Y[m] = X[m] + 0.5 * h * k2[m]
            _rates(Y, c[n, 1, 0], cd[n, 1, 0], tg[n, 1, 0], lam, Minv[n, 1, 0], g[n, 1, 0], k3)
            for m in range(6):
                Y[m] = X[m] + h * k3[m]
            _rates(Y, c[n, 2, 0], cd[n, 2, 0], tg[n, 2, 0], lam, Minv[n, 2, 0], g[n, 2, 0], k4)
            for m in range(6):
                X[m] += h / 6.0 * (k1[m] + 2.0 * k2[m] + 2.0 * k3[m] + k4[m])
            i += 1
        Vk = (X[0] - x_prev) / period
        if abs(Vk - V_prev) <= rtol * abs(Vk) + atol:
            for m in range(6):
                S[i, m] = X[m]
            return cycle, True
        x_prev = X[0]
        V_prev = Vk
    for m in range(6):
        S[i, m] = X[m]
    return max_cycles, False


_rates = _rates_py


def available() -> bool:
    """Return True if numba can be imported (the compiled path is usable)."""
    try:
        import numba as _  # noqa: F401
    except ImportError:  # pragma: no cover - numba is a dependency; the numpy path still works
        return False
    return True


def compiled():
    """Return the compiled free-run driver, compiling (or loading from numba's cache) once."""
    global numba, _rates, free_runs
    if free_runs is None:
        import numba as nb

        numba = nb
        _rates = nb.njit(cache=True)(_rates_py)           # a global of _free_runs_py, resolved at compile
        free_runs = nb.njit(cache=True, parallel=True)(_free_runs_py)
        _COMPILED["record"] = nb.njit(cache=True)(_record_run_py)
    return free_runs


def set_threads(n: int) -> int:
    """Set numba's thread count for the kernel; return the previous count."""
    compiled()
    before = numba.get_num_threads()
    numba.set_num_threads(int(n))
    return before


def drag_lambdas(fluid):
    """Return (n_body, 2) [kg/m] (lambda_T, lambda_N) if ``fluid`` is quadratic drag, possibly
    combined with added mass (which only changes the inertia), else None (generic path)."""
    from dragfit.sim.forces import AddedMass, Combined, QuadraticDrag

    models = fluid.models if isinstance(fluid, Combined) else (fluid,)
    drags = [m for m in models if type(m) is QuadraticDrag]
    if len(drags) != 1 or any(type(m) not in (QuadraticDrag, AddedMass) for m in models):
        return None
    return np.stack([drags[0].lambda_T, drags[0].lambda_N], axis=-1)


def run_free(shape, lam, rtol, atol, max_cycles):
    """Return (V [m/s], cycles, converged), (R,) each, for the runs of ``shape`` from rest."""
    R = shape.period.shape[0]
    V, cycles, conv = np.zeros(R), np.zeros(R, dtype=np.int64), np.zeros(R, dtype=np.bool_)
    compiled()(shape.centre, shape.centre_dot, shape.tangent, np.ascontiguousarray(lam), shape.inv_inertia,
                shape.shape_momentum, shape.step.copy(), shape.period.copy(), float(rtol), float(atol),
                int(max_cycles), V, cycles, conv)
    return V, cycles, conv


def record_run(shape, lam, rtol, atol, max_cycles):
    """Return (states (K N + 1, 6), twists (K N, 3), cycles, converged) of the single run of
    ``shape`` from rest, states at every step start plus the final one (as the numpy path)."""
    compiled()
    N = shape.steps_per_cycle
    S = np.zeros((max_cycles * N + 1, 6))
    W = np.zeros((max_cycles * N, 3))
    cycles, conv = _COMPILED["record"](shape.centre, shape.centre_dot, shape.tangent, np.ascontiguousarray(lam),
                                       shape.inv_inertia, shape.shape_momentum, float(shape.step[0]),
                                       float(shape.period[0]), float(rtol), float(atol), int(max_cycles), S, W)
    return S[:cycles * N + 1], W[:cycles * N], int(cycles), bool(conv)
