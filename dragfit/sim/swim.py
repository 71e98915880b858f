"""Free swimming and tethered runs of the swimmer to steady state, with a results object.

Free run (docs/model.md section 5): from rest, the cycle-mean forward velocity
V_k = (x(kT) - x((k-1)T)) / T along the world x axis (the initial heading) is tracked until
|V_k - V_{k-1}| <= rtol |V_k| + atol; V is that V_k, reported with k (the cycle count).

Tethered run: the body is held at rest, so the arms' motion alone sets the flow velocities and
one period is exactly periodic. Towed run (``tether(..., towed=U)``): the body is held at a
constant forward speed U, the arms sculling: the same with every body's velocity through the
water shifted by U along the body's axis; U = 0 is the tethered run. The force on the support has the fluid part and the inertial
part -dP/dt; over a period P returns to its start value, impulses at the velocity jumps
included, so the mean axial force (thrust, positive forward) is the period mean of the fluid
force on the mechanism, sum of F_x over all bodies, taken with Simpson's rule per step.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np

from dragfit.errors import InputError
from dragfit.sim import _kernel, integrate as _int
from dragfit.sim.forces import added_mass_kind, on_swimmer, segment_model
from dragfit.sim.model import SwimmerParameters, arm_angles, chain_kinematics

#: Default RK4 steps per period: a multiple of 7 (stroke reversals on step boundaries) at which
#: halving the step changes V/L by at most 3.3e-8 relative over the Fig. 10 grid and 2.2e-7 for
#: the Fig. 12 undulation (tests/sim/test_dynamics.py, benchmarks/bench_sim.py), law (1). The runs'
#: default (``steps_per_cycle=None``) is this, or more where a memory's relaxation needs them for the
#: same accuracy (:func:`dragfit.sim.integrate.cycle_shape`: 532 for the bundled inflow on the Fig. 9 gait).
DEFAULT_STEPS = _int.AUTO_STEPS
DEFAULT_RTOL = 1e-6
DEFAULT_ATOL = 1e-9        # [m/s]
DEFAULT_MAX_CYCLES = 200


def resolve_fluid(params: SwimmerParameters, coefficients="bundled", fluid=None, added_mass: bool | str = False,
                  law: str | None = None, exponents=None):
    """Return ``(fluid_model, coefficients_name)``: a :class:`~dragfit.laws.FluidModel` on the swimmer's bodies.

    coefficients : CoefficientTable, str or path
        A table or a name for ``dragfit.coefficients.load_table`` ("bundled", "strip", or a file).
    fluid : FluidModel or None
        Used as given when not None (over the swimmer's n_body bodies); coefficients is ignored.
    added_mass : bool or str
        ``none`` (False: the model as it is), ``strip`` (True: strip theory, C_a = 1) or ``table``
        (the table's identified ``added_mass_N``), exact in the locked inertia.
    law : str or None
        The model (:func:`dragfit.sim.forces.segment_model`): ``law1``, ``law_n`` or one the table
        carries; None: the table's best (``law1`` for a table that carries no laws).
    exponents : dict or None
        The ``dragfit.exponent/1`` document of ``law_n``.
    """
    if fluid is not None:
        return fluid, getattr(fluid, "name", type(fluid).__name__)
    from dragfit.coefficients import best_model, load_table

    table = load_table(coefficients) if isinstance(coefficients, str) or hasattr(coefficients, "__fspath__") \
        else coefficients
    name = law or ("law_n" if exponents is not None else best_model(table))
    model = segment_model(table, name, added_mass, exponents, params)
    return on_swimmer(params, model, table), str(getattr(table, "name", "table"))


@dataclass
class SwimResult:
    """One run of the swimmer. Units SI; time series sampled at the start of every RK4 step.

    time : (n_t,) float  [s]
    pose : (n_t, 3) float  x, y [m], theta [rad], world frame
    velocity : (n_t, 3) float  body centre v_x, v_y [m/s] (world) and yaw rate [rad/s]; right
        limits at the stroke reversals
    drag_power : (n_t, 2) float  sum of F . v over all bodies, right and left limit at each
        sample time (the left one from the end of the previous step) [W]
    cycle_velocity : (n_cycle,) float  V_k [m/s] (free runs)
    force : (n_t, 3) float  tethered: fluid force F_x, F_y [N] and moment about the body
        centre [N m] on the held swimmer
    """

    gait: object
    params: SwimmerParameters
    tethered: bool
    steps_per_cycle: int
    coefficients: str
    time: np.ndarray
    pose: np.ndarray
    velocity: np.ndarray
    drag_power: np.ndarray
    cycle_velocity: np.ndarray = field(default_factory=lambda: np.zeros(0))
    converged: bool = True
    rtol: float = DEFAULT_RTOL
    atol: float = DEFAULT_ATOL
    force: np.ndarray | None = None
    mean_force: tuple[float, float, float] | None = None
    added_mass: str = "none"        # none, strip, table, or model (the model's own, e.g. the inflow model's)
    law: str = "law1"
    towed: float = 0.0              # [m/s] a held run's forward speed: 0 tethered, U > 0 towed
    mean_axial_parts: dict | None = None  # held runs: {"arms", "body"} cycle-mean axial force [N]

    @property
    def V(self) -> float:
        """Mean steady forward velocity. [m/s] (0 for a tethered run)"""
        return float(self.cycle_velocity[-1]) if len(self.cycle_velocity) else 0.0

    @property
    def V_over_L(self) -> float:
        """V / L. [1/s]"""
        return self.V / self.params.L

    @property
    def cycles(self) -> int:
        return int(len(self.cycle_velocity)) if not self.tethered else 1

    @property
    def mean_axial_force(self) -> float | None:
        """Tethered: period-mean axial force on the support, positive forward. [N]"""
        return None if self.mean_force is None else float(self.mean_force[0])

    def summary(self) -> dict:
        """Return the JSON-ready figures of docs/cli.md (V_over_L, V, cycles, converged, ...)."""
        # a tethered body does not swim: no V, V/L or steady-state count to report
        swims = {} if self.tethered else {"V_over_L": self.V_over_L, "V": self.V, "cycles": self.cycles,
                                           "converged": bool(self.converged)}
        out = {**swims, "tethered": self.tethered, "period_s": self.gait.period,
               "steps_per_cycle": self.steps_per_cycle,
               "coefficients": self.coefficients, "law": self.law, "added_mass": self.added_mass,
               **_describe(self.gait)}
        if self.tethered:
            out.update(towed_speed=self.towed, mean_axial_force=self.mean_force[0],
                       mean_axial_force_arms=self.mean_axial_parts["arms"],
                       mean_axial_force_body=self.mean_axial_parts["body"],
                       mean_lateral_force=self.mean_force[1], mean_yaw_moment=self.mean_force[2])
        return out

    def to_pandas(self):
        """Return the time series as a DataFrame indexed by time_s (columns with units)."""
        import pandas as pd

        cols = {"x_m": self.pose[:, 0], "y_m": self.pose[:, 1], "theta_rad": self.pose[:, 2],
                "v_x_m_s": self.velocity[:, 0], "v_y_m_s": self.velocity[:, 1], "yaw_rate_rad_s": self.velocity[:, 2],
                "drag_power_W": self.drag_power[:, 0]}
        if self.force is not None:
            cols.update(force_x_N=self.force[:, 0], force_y_N=self.force[:, 1], moment_N_m=self.force[:, 2])
        return pd.DataFrame(cols, index=pd.Index(self.time, name="time_s"))

    def to_xarray(self):
        """Return the run as an xarray Dataset (dims time, cycle; units in attrs)."""
        import xarray as xr

        v = {"x": (("time",), self.pose[:, 0], {"units": "m"}),
             "y": (("time",), self.pose[:, 1], {"units": "m"}),
             "theta": (("time",), self.pose[:, 2], {"units": "rad"}),
             "v_x": (("time",), self.velocity[:, 0], {"units": "m/s", "long_name": "body axial velocity v_b"}),
             "v_y": (("time",), self.velocity[:, 1], {"units": "m/s"}),
             "yaw_rate": (("time",), self.velocity[:, 2], {"units": "rad/s"}),
             "drag_power": (("time", "limit"), self.drag_power, {"units": "W"}),
             "cycle_velocity": (("cycle",), self.cycle_velocity, {"units": "m/s", "long_name": "V_k"})}
        if self.force is not None:
            v["force_x"] = (("time",), self.force[:, 0], {"units": "N"})
            v["force_y"] = (("time",), self.force[:, 1], {"units": "N"})
            v["moment"] = (("time",), self.force[:, 2], {"units": "N m"})
        phi = arm_angles(self.params, self.gait.phi(self.time))
        v["phi"] = (("time", "arm", "joint"), phi, {"units": "rad", "long_name": "joint angles, outward-positive"})
        attrs = {k: (json.dumps(x) if isinstance(x, (dict, list)) else (int(x) if isinstance(x, bool) else x))
                 for k, x in self.summary().items() if x is not None}
        attrs.update(schema="dragfit.run/1", L_m=self.params.L, rtol=self.rtol, atol_m_s=self.atol)
        return xr.Dataset(v, coords={"time": (("time",), self.time, {"units": "s"}),
                                     "cycle": np.arange(1, len(self.cycle_velocity) + 1),
                                     "arm": np.arange(self.params.n_arms), "joint": np.arange(1, phi.shape[-1] + 1),
                                     "limit": ["right", "left"]},
                          attrs=attrs)


def _describe(gait) -> dict:
    return gait.describe() if hasattr(gait, "describe") else {"gait": type(gait).__name__, "period_s": gait.period}


def converged_at(x_ends, period, rtol, atol):
    """Return (V, k, converged) from the positions x(kT), k = 0..K, of one run. [m/s]"""
    V = np.diff(x_ends) / period
    for k in range(1, len(V)):
        if abs(V[k] - V[k - 1]) <= rtol * abs(V[k]) + atol:
            return V[k], k + 1, True
    return (V[-1] if len(V) else float("nan")), len(V), False


def swim(gait, params: SwimmerParameters | None = None, coefficients="bundled", fluid=None, *,
         added_mass: bool | str = False, law: str | None = None, exponents=None,
         steps_per_cycle: int | None = None, rtol: float = DEFAULT_RTOL, atol: float = DEFAULT_ATOL,
         max_cycles: int = DEFAULT_MAX_CYCLES, engine: str = "auto") -> SwimResult:
    """Return the free-swimming run of ``gait`` from rest to steady state (or ``max_cycles``).

    law, exponents : the model, as :func:`resolve_fluid`;  engine : "auto", "numba" or "numpy",
    as :func:`steady_state_batch` (same numbers).
    """
    params = params or SwimmerParameters()
    model, name = resolve_fluid(params, coefficients, fluid, added_mass, law, exponents)
    _check_run(rtol, atol, max_cycles)
    shape = _int.cycle_shape(params, [gait], model, steps_per_cycle)
    if _compiled(engine):
        S, W, cycles, converged = _kernel.record_run(shape, rtol, atol, max_cycles)
        x_ends = S[::shape.steps_per_cycle, 0]
    else:
        S, W, x_ends, cycles, converged = _record_numpy(shape, gait.period, rtol, atol, max_cycles)
    N = shape.steps_per_cycle
    power = _drag_power(S, W, shape)
    c, s = np.cos(S[:-1, 2]), np.sin(S[:-1, 2])
    vel = np.stack([c * W[:, 0] - s * W[:, 1], s * W[:, 0] + c * W[:, 1], W[:, 2]], axis=-1)
    cyc = np.diff(np.asarray(x_ends)) / gait.period
    return SwimResult(gait, params, False, N, name, np.arange(len(W)) * shape.step[0], S[:-1, :3], vel, power,
                      cyc[:cycles], converged, rtol, atol, added_mass=_added_mass_label(added_mass, model),
                      law=model.name)


def _added_mass_label(option, model) -> str:
    """Return the run's added mass as results say it: the option, or ``model`` where the model brings its own."""
    kind = added_mass_kind(option)
    return "model" if kind == "none" and model.added_mass is not None else kind


def _compiled(engine) -> bool:
    """Return True for the compiled kernel: "numba", or "auto" where numba imports (see steady_state_batch)."""
    if engine not in ("auto", "numba", "numpy"):
        raise InputError(f"engine: expected 'auto', 'numba' or 'numpy', got {engine!r}")
    if engine == "numba" and not _kernel.available():
        raise InputError("engine 'numba': numba is not installed; expected engine 'numpy' or 'auto'")
    return engine != "numpy" and _kernel.available()


def _record_numpy(shape, period, rtol, atol, max_cycles):
    X = _int.initial_state(shape)
    states, twists, x_ends = [], [], [0.0]
    def rec(n, Xn, xi):  # the integrator's callback at every step: keep the first run's state and twist
        states.append(Xn[0].copy())
        twists.append(xi[0].copy())

    converged, cycles = False, 0
    for k in range(1, max_cycles + 1):
        X = _int.rk4_cycle(X, shape, record=rec)
        x_ends.append(X[0, 0])
        V, cycles, converged = converged_at(np.array(x_ends), period, rtol, atol)
        if converged:
            break
    states.append(X[0].copy())
    return np.array(states), np.array(twists), x_ends, cycles, converged


def _drag_power(S, W, shape):
    """Return the drag power [W] (n_t, 2): right limit at each step start (state S[i]) and left
    limit there (from the end of step i-1, state S[i]); n_t = len(W), S has n_t + 1 states."""
    n = np.arange(len(W)) % shape.steps_per_cycle
    ends = np.empty((len(W), 2))
    for j, (X, s) in enumerate(((S[:-1], 0), (S[1:], 2))):      # step starts, step ends
        xi = _int.body_twist(X, shape.inv_inertia[n, s, 0], shape.shape_momentum[n, s, 0])
        w, Om = _int.body_velocities(xi, shape.rot_centre[n, s, 0], shape.centre_dot[n, s, 0],
                                     shape.angle_dot[n, s, 0])
        u = X[:, 6:] if shape.memory else np.zeros(w.shape[:2])
        f, tau, _ = _int.fluid_loads(w, shape.tangent[n, s, 0], shape.rows[0], u)
        ends[:, j] = (f * w).sum(axis=(-1, -2)) + (tau * Om).sum(axis=-1)
    return np.stack([ends[:, 0], np.concatenate([ends[:1, 0], ends[:-1, 1]])], axis=-1)


def tether(gait, params: SwimmerParameters | None = None, coefficients="bundled", fluid=None, *,
           added_mass: bool | str = False, law: str | None = None, exponents=None,
           steps_per_cycle: int | None = None, towed: float = 0.0) -> SwimResult:
    """Return the held run of ``gait``: one period of fluid loads (its periodic state).

    towed : the body's constant forward speed U >= 0 [m/s] (docs/model.md, "The towed swimmer"):
        0 holds it at rest (tethered); U > 0 tows it forward through still water, its arms
        sculling, as the towed CFD cases do. The result's ``mean_force`` is the whole swimmer's,
        ``mean_axial_parts`` the arms' and the main body's cycle-mean axial force, positive forward.
    """
    if isinstance(towed, bool) or not isinstance(towed, (int, float)) or not math.isfinite(towed) or towed < 0:
        raise InputError(f"towed: expected a towing speed >= 0 m/s, got {towed!r}")
    params = params or SwimmerParameters()
    model, name = resolve_fluid(params, coefficients, fluid, added_mass, law, exponents)
    shape = _int.cycle_shape(params, [gait], model, steps_per_cycle)
    F, M, F_body = _int.tethered_loads(shape, float(towed))
    mean = _int.simpson_mean(np.concatenate([F, M[..., None]], axis=-1), shape.step, shape.period)[0]
    body = float(_int.simpson_mean(F_body[..., 0], shape.step, shape.period)[0])
    N = shape.steps_per_cycle
    loads = np.concatenate([F[:, 0, 0], M[:, 0, 0, None]], axis=-1)
    zeros = np.zeros((N, 3))
    pose = zeros.copy()
    pose[:, 0] = float(towed) * np.arange(N) * shape.step[0]
    velocity = zeros.copy()
    velocity[:, 0] = float(towed)
    return SwimResult(gait, params, True, N, name, np.arange(N) * shape.step[0], pose, velocity, np.zeros((N, 2)),
                      np.zeros(0), True, force=loads, mean_force=tuple(float(m) for m in mean),
                      added_mass=_added_mass_label(added_mass, model), law=model.name, towed=float(towed),
                      mean_axial_parts={"arms": float(mean[0]) - body, "body": body})


def towed_forces(gait, speeds, params: SwimmerParameters | None = None, coefficients="bundled", fluid=None, *,
                 added_mass: bool | str = False, law: str | None = None, exponents=None,
                 steps_per_cycle: int | None = None) -> dict:
    """Return the towed swimmer's cycle-mean axial forces at many speeds, integrated together.

    speeds : (k,) float, forward speeds U >= 0 [m/s] (docs/model.md, "The towed swimmer").
    Returns ``{"speed_m_s": (k,), "whole_N", "arms_N", "body_N": (k,) float, "law": name}``: the
    cycle-mean axial force (positive forward) of the whole swimmer, of its arms and of its main
    body, each :func:`tether` with ``towed=U`` (the same numbers, vectorised over the speeds).
    """
    speeds = np.asarray(speeds, dtype=float).reshape(-1)
    if speeds.size == 0 or not np.isfinite(speeds).all() or (speeds < 0).any():
        raise InputError(f"speeds: expected towing speeds >= 0 m/s, got {speeds.tolist()}")
    params = params or SwimmerParameters()
    model, _ = resolve_fluid(params, coefficients, fluid, added_mass, law, exponents)
    shape = _int.cycle_shape(params, [gait] * speeds.size, model, steps_per_cycle)
    F, _, F_body = _int.tethered_loads(shape, speeds)
    whole = _int.simpson_mean(F[..., 0], shape.step, shape.period)
    body = _int.simpson_mean(F_body[..., 0], shape.step, shape.period)
    return {"speed_m_s": speeds, "whole_N": whole, "arms_N": whole - body, "body_N": body, "law": model.name}


def steady_state_batch(gaits, params: SwimmerParameters | None = None, coefficients="bundled", fluid=None, *,
                       tethered: bool = False, added_mass: bool | str = False, law: str | None = None,
                       exponents=None, steps_per_cycle: int | None = None, rtol: float = DEFAULT_RTOL,
                       atol: float = DEFAULT_ATOL, max_cycles: int = DEFAULT_MAX_CYCLES, chunk: int = 50,
                       engine: str = "auto") -> dict:
    """Return the steady state of many runs, integrated together (vectorised over runs).

    Returns a dict of (n_run,) arrays: ``V`` [m/s], ``V_over_L`` [1/s], ``cycles``,
    ``converged``, ``steps_per_cycle`` (the steps each run took), and ``mean_axial_force``,
    ``mean_lateral_force`` [N], ``mean_yaw_moment`` [N m] (tethered: the free-run fields are 0 / 1 / True).

    law, exponents : the model, as :func:`resolve_fluid`.
    engine : "auto", "numba" or "numpy"
        Free runs use the compiled kernel of :mod:`dragfit.sim._kernel` under "auto" (every model:
        it evaluates the same laws), "numpy" the reference numpy integrator. Both give the same
        numbers to rounding.
    """
    params = params or SwimmerParameters()
    model, _ = resolve_fluid(params, coefficients, fluid, added_mass, law, exponents)
    _check_run(rtol, atol, max_cycles)
    gaits = list(gaits)
    R = len(gaits)
    compiled = _compiled(engine)
    out = {"V": np.zeros(R), "cycles": np.ones(R, dtype=int), "converged": np.ones(R, dtype=bool),
           "steps_per_cycle": np.zeros(R, dtype=int),
           "mean_axial_force": np.full(R, np.nan), "mean_lateral_force": np.full(R, np.nan),
           "mean_yaw_moment": np.full(R, np.nan)}
    for idx, steps in _batches(params, gaits, model, steps_per_cycle, chunk):
        shape = _int.cycle_shape(params, [gaits[i] for i in idx], model, steps)
        out["steps_per_cycle"][idx] = shape.steps_per_cycle
        if tethered:
            F, M, _ = _int.tethered_loads(shape)
            mean = _int.simpson_mean(np.concatenate([F, M[..., None]], axis=-1), shape.step, shape.period)
            out["mean_axial_force"][idx], out["mean_lateral_force"][idx], out["mean_yaw_moment"][idx] = mean.T
        elif compiled:
            out["V"][idx], out["cycles"][idx], out["converged"][idx] = _kernel.run_free(shape, rtol, atol, max_cycles)
        else:
            _free_batch(shape, idx, out, rtol, atol, max_cycles)
    out["V_over_L"] = out["V"] / params.L
    return out


def _batches(params, gaits, model, steps_per_cycle, chunk: int):
    """Yield ``(indices, steps)`` of the runs integrated together: at most ``chunk`` runs of one step count.

    With automatic steps (``steps_per_cycle`` None) each run takes its own gait's count (a memory whose
    relaxation length is fixed needs more steps at larger amplitudes), never a batch's largest, so a
    run's numbers do not depend on the runs beside it (Fig. 10b's time-scaling check compares runs
    to 1e-9).
    """
    if steps_per_cycle is not None:
        counts = np.full(len(gaits), int(steps_per_cycle))
    else:
        counts = np.array([_int.cycle_shape(params, [g], model, None).steps_per_cycle for g in gaits])
    for count in np.unique(counts):
        runs = np.flatnonzero(counts == count)
        for start in range(0, runs.size, chunk):
            yield runs[start:start + chunk], int(count)


def _free_batch(shape, idx, out, rtol, atol, max_cycles):
    """The numpy path: integrate the runs ``idx`` together, recording each at its convergence.
    Converged runs ride along until a third of the batch is done, then the batch is compacted
    (copying the shape arrays at every convergence would cost more than the extra arithmetic)."""
    X = _int.initial_state(shape)
    active = np.arange(len(idx))
    finished = np.zeros(len(idx), dtype=bool)
    x_prev = np.zeros(len(idx))
    V_prev = np.full(len(idx), np.nan)
    out["converged"][idx] = False
    for k in range(1, max_cycles + 1):
        X = _int.rk4_cycle(X, shape)
        V = (X[:, 0] - x_prev) / shape.period
        done = ~finished & (np.abs(V - V_prev) <= rtol * np.abs(V) + atol)
        last = ~finished if k == max_cycles else done
        out["V"][idx[active[last]]], out["cycles"][idx[active[last]]] = V[last], k
        out["converged"][idx[active[done]]] = True
        finished |= last
        if finished.all():
            break
        x_prev, V_prev = X[:, 0].copy(), V
        if (~finished).sum() <= 2 * len(finished) // 3:
            keep = ~finished
            active, X, x_prev, V_prev = active[keep], X[keep], x_prev[keep], V_prev[keep]
            shape, finished = shape.subset(keep), np.zeros(keep.sum(), dtype=bool)


def _check_run(rtol, atol, max_cycles):
    if not (math.isfinite(rtol) and rtol >= 0 and math.isfinite(atol) and atol >= 0 and rtol + atol > 0):
        raise InputError(f"tolerance: expected rtol, atol >= 0, not both 0, got {rtol}, {atol}")
    if int(max_cycles) != max_cycles or max_cycles < 2:
        raise InputError(f"max_cycles: expected a whole number >= 2, got {max_cycles!r}")


def snapshot(result: SwimResult, times) -> dict:
    """Return the mechanism's world-frame geometry and velocities at ``times`` of a free run.

    times : (k,) float  [s], within the run. Returns a dict of arrays: ``centre``, ``velocity``,
    ``tangent`` (k, n_body, 2) [m], [m/s], [-], ``length`` (n_body,) [m] and ``body`` (k, 3)
    pose. Velocities are interpolated from the recorded body velocity (nearest sample).
    """
    times = np.atleast_1d(np.asarray(times, dtype=float))
    i = np.clip(np.searchsorted(result.time, times - 1e-12), 0, len(result.time) - 1)
    t = result.time[i]
    phi, phi_dot = arm_angles(result.params, result.gait.phi(t)), arm_angles(result.params, result.gait.phi_dot(t))
    c, cd, tg, _ = chain_kinematics(result.params, phi, phi_dot)
    pose, vel = result.pose[i], result.velocity[i]
    cs, sn = np.cos(pose[:, 2])[:, None], np.sin(pose[:, 2])[:, None]
    def rot(v):  # body frame -> world frame: planar rotation by the body's heading
        return np.stack([cs * v[..., 0] - sn * v[..., 1], sn * v[..., 0] + cs * v[..., 1]], axis=-1)

    rc = rot(c)
    world_c = pose[:, None, :2] + rc
    w = vel[:, None, :2] + vel[:, 2, None, None] * np.stack([-rc[..., 1], rc[..., 0]], axis=-1) + rot(cd)
    length = np.concatenate([[result.params.body_length], np.full(result.params.n_bodies - 1,
                                                                   result.params.arm.segment_length)])
    return {"time": t, "centre": world_c, "velocity": w, "tangent": rot(tg), "length": length, "body": pose}
