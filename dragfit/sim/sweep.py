"""Sweeps over grids of gait parameters: vectorised batches, a local process pool or a Dask
cluster, results as an xarray Dataset with one dimension per gait parameter.

Grid values are SI (rad, rad/s); the command line's lists of values with units are read by
:mod:`dragfit.cli.sweep`.
"""

from __future__ import annotations

import itertools
import math
import socket
from dataclasses import dataclass

import numpy as np

from dragfit.errors import InputError, ParameterError
from dragfit.sim.forces import added_mass_kind
from dragfit.sim.gaits import Sculling, Undulation
from dragfit.sim.swim import DEFAULT_ATOL, DEFAULT_MAX_CYCLES, DEFAULT_RTOL, steady_state_batch

#: Seconds to wait for a Dask scheduler before giving up.
_CONNECT_TIMEOUT_S = 30
#: Seconds a first plain TCP connection to the scheduler may take: a closed port answers at once,
#: and Dask itself would retry it for the whole _CONNECT_TIMEOUT_S.
_PROBE_TIMEOUT_S = 5
#: The address schemes of Dask's communications a scheduler listens on.
_SCHEMES = ("tcp", "tls", "ws", "wss", "inproc", "ucx")


def check_scheduler(address: str) -> None:
    """Raise ParameterError unless ``address`` is a scheduler address (``tcp://HOST:PORT``) where something
    listens: a text that is no address, or a closed port, is one line at once, not Dask's error or a
    30 s wait."""
    text = str(address).strip()
    scheme, _, rest = text.partition("://") if "://" in text else ("tcp", "", text)
    host, colon, port = rest.rpartition(":")
    network = scheme != "inproc"  # an in-process scheduler's address has no port
    if scheme not in _SCHEMES or not rest or any(c.isspace() for c in text) or \
            (network and (not colon or not host or not port.isdigit() or not 0 < int(port) < 65536)):
        raise ParameterError("scheduler", f" {address!r}: expected a Dask scheduler's address, tcp://HOST:PORT "
                             "(e.g. tcp://127.0.0.1:8786)")
    if scheme != "tcp":
        return
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=_PROBE_TIMEOUT_S).close()
    except OSError as exc:
        raise ParameterError("scheduler", f" {address}: cannot connect ({exc.strerror or exc}); expected a running "
                             "Dask scheduler there") from None

#: Parameters of each gait, in dimension order, with units (SI) for the Dataset.
GAIT_PARAMETERS = {"sculling": ("amplitude", "offset", "omega"),
                   "undulation": ("amplitude", "offset", "omega", "B", "k", "chi")}
UNITS = {"amplitude": "rad", "offset": "rad", "omega": "rad/s", "B": "rad", "k": "1", "chi": "rad"}
RESULTS = {"V": "m/s", "V_over_L": "1/s", "cycles": "1", "converged": "1",
           "mean_axial_force": "N", "mean_lateral_force": "N", "mean_yaw_moment": "N m"}


def make_gait(kind: str, values: dict, direction: str = "tip", n_joints: int = 10):
    """Return the gait ``kind`` ("sculling" or "undulation") for one point of the grid (SI)."""
    if kind == "sculling":
        return Sculling(values["amplitude"], values["offset"], values["omega"], n_joints)
    if kind == "undulation":
        return Undulation(values["amplitude"], values["offset"], values["omega"], values["B"], values["k"],
                          values.get("chi", 0.0), direction, n_joints)
    raise InputError(f"gait: expected one of {', '.join(GAIT_PARAMETERS)}, got {kind!r}")


@dataclass(frozen=True)
class SweepJob:
    """One chunk of a sweep, picklable for a process pool or a Dask worker."""

    kind: str
    points: tuple                # tuple of dicts of SI values
    direction: str
    params: object
    coefficients: object          # a table (picklable) or a name
    tethered: bool
    steps_per_cycle: int | None
    rtol: float
    atol: float
    max_cycles: int
    threads: int = 0              # numba threads in a worker (0: leave as is)
    added_mass: bool | str = False
    law: str | None = None        # the model (None: the table's best)
    exponents: dict | None = None  # the dragfit.exponent/1 document of law_n


def run_job(job: SweepJob) -> dict:
    """Return the steady states of one chunk (dict of (n,) arrays, as steady_state_batch)."""
    from dragfit.sim import _kernel

    gaits = [make_gait(job.kind, p, job.direction, job.params.n_segments) for p in job.points]
    before = _kernel.set_threads(job.threads) if (job.threads and _kernel.available()) else None
    # one thread per worker above: the pool is the parallelism
    try:
        return steady_state_batch(gaits, job.params, job.coefficients, tethered=job.tethered, added_mass=job.added_mass,
                                  law=job.law, exponents=job.exponents, steps_per_cycle=job.steps_per_cycle,
                                  rtol=job.rtol, atol=job.atol, max_cycles=job.max_cycles)
    finally:
        if before is not None:
            _kernel.set_threads(before)


def run_sweep(grid: dict, gait: str = "sculling", params=None, coefficients="bundled", *, tethered: bool = False,
              direction: str = "tip", steps_per_cycle: int | None = None, rtol: float = DEFAULT_RTOL,
              atol: float = DEFAULT_ATOL, max_cycles: int = DEFAULT_MAX_CYCLES, workers: int = 1,
              scheduler: str | None = None, chunk: int = 50, progress=None, added_mass: bool | str = False,
              law: str | None = None, exponents=None, scale_omega: bool | None = None):
    """Return the sweep over every combination of ``grid`` as an xarray Dataset.

    grid : dict name -> (k,) float
        Values of the gait's parameters (GAIT_PARAMETERS[gait]) in SI; chi defaults to [0] for
        undulation; every parameter becomes a dimension (of length 1 when not swept).
    workers : int
        Processes of a local pool (1: in this process, numba threads over runs).
    scheduler : str or None
        Address of a Dask distributed scheduler; the chunks run there (needs dask[distributed]).
    progress : callable(done, total) or None
        Called as chunks complete (the CLI prints to stderr).
    added_mass, law, exponents : the model, as :func:`dragfit.sim.swim.resolve_fluid` (``law`` None:
        the table's best; ``added_mass`` ``none``, ``strip`` or ``table``).
    scale_omega : bool or None
        Use the omega-axis invariance (:func:`omega_scaled`): one run per point of the other axes, at
        the grid's largest omega, rescaled to every omega. None (default): whenever the fluid model
        is homogeneous in the rates (``model.homogeneous``: law (1), the memories; not a fitted
        exponent other than 2); False: run every point.
    """
    from dragfit.sim.model import SwimmerParameters
    from dragfit.sim.swim import resolve_fluid

    params = params or SwimmerParameters()
    names = GAIT_PARAMETERS.get(gait)
    if names is None:
        raise InputError(f"gait: expected one of {', '.join(GAIT_PARAMETERS)}, got {gait!r}")
    grid = {k: np.atleast_1d(np.asarray(v, dtype=float)) for k, v in grid.items()}
    if gait == "undulation":
        grid.setdefault("chi", np.zeros(1))
    unknown = sorted(set(grid) - set(names))
    if unknown:
        raise InputError(f"{', '.join(unknown)}: not a parameter of the {gait} gait ({', '.join(names)})")
    missing = [n for n in names if n not in grid]
    if missing:
        raise InputError(f"{', '.join(missing)}: needed by the {gait} gait")
    if int(workers) != workers or workers < 1:
        raise InputError(f"workers: expected a whole number >= 1, got {workers!r}")
    table = _table(params, coefficients)
    model, _ = resolve_fluid(params, table, added_mass=added_mass, law=law, exponents=exponents)  # fails early
    scaled = omega_scalable(model, grid) if scale_omega is None else bool(scale_omega) and omega_scalable(model, grid)
    run_grid = {**grid, "omega": grid["omega"].max(keepdims=True)} if scaled else grid
    points = [dict(zip(names, combo)) for combo in itertools.product(*(run_grid[n] for n in names))]
    for p in points[:1] + points[-1:]:
        make_gait(gait, p, direction)                    # validate (e.g. A > 0) before any work
    jobs = [SweepJob(gait, tuple(points[i:i + chunk]), direction, params, table, tethered, steps_per_cycle,
                     rtol, atol, max_cycles, threads=1 if (workers > 1 or scheduler) else 0, added_mass=added_mass,
                     law=law, exponents=exponents)
            for i in range(0, len(points), chunk)]
    results = _execute(jobs, workers, scheduler, progress, len(points))
    merged = {k: np.concatenate([r[k] for r in results]) for k in results[0]}
    if scaled:
        merged = omega_scaled(merged, run_grid, grid, names)
    ds = _dataset(grid, names, merged, gait, direction, tethered, params, table, int(merged["steps_per_cycle"].max()),
                  rtol, atol)
    ds.attrs["added_mass"] = "model" if added_mass_kind(added_mass) == "none" and model.added_mass is not None \
        else added_mass_kind(added_mass)
    ds.attrs["law"] = model.name
    ds.attrs["omega_axis"] = (f"scaled from one run per point at omega = {run_grid['omega'][0]:g} rad/s (a fluid model "
                              "homogeneous in the rates: V ~ omega, forces ~ omega^2)" if scaled else "one run per point")
    return ds


def omega_scalable(model, grid) -> bool:
    """Return True when the sweep's omega axis follows from one omega: a model homogeneous in the rates, omega > 0.

    Quadratic drag plus inertia is invariant under a rescaling of time: the gait at omega s is the
    gait at omega with time divided by s, so V scales with s and every mean force with s^2 (the
    integrator's steps per cycle scale with the period, so even the discretisation is the same).
    A memory keeps it (its relaxation is over a length, its time scale length / speed); a
    fitted exponent other than 2 breaks it, and the sweep then runs every omega.
    """
    omega = np.asarray(grid["omega"], dtype=float)
    return bool(model.homogeneous) and omega.size > 1 and bool(np.all(omega > 0))


def omega_scaled(merged: dict, run_grid: dict, grid: dict, names) -> dict:
    """Return the results of every omega of ``grid`` from the runs at ``run_grid``'s single omega.

    merged : dict of (n_run,) arrays
        :func:`steady_state_batch` results over ``run_grid`` (omega of length 1).
    V [m/s] and V_over_L [1/s] scale with omega / omega_run, mean forces [N] and the yaw moment
    [N m] with its square; cycles and convergence are the run's. The steady-state test's atol
    [m/s] is the one part that is not scale-free: taking the largest omega as the run makes its
    test the strictest, so every rescaled V is at least as converged as a run of its own.
    """
    axis = names.index("omega")
    shape = tuple(len(run_grid[n]) for n in names)
    ratio = np.asarray(grid["omega"], dtype=float) / run_grid["omega"][0]
    view = [1] * len(names)
    view[axis] = ratio.size
    ratio = ratio.reshape(view)
    power = {"V": 1, "V_over_L": 1, "mean_axial_force": 2, "mean_lateral_force": 2, "mean_yaw_moment": 2}
    out = {}
    for key, values in merged.items():
        values = values.reshape(shape)
        full = np.repeat(values, ratio.size, axis=axis)
        out[key] = (full * ratio ** power[key] if key in power else full).reshape(-1)
    return out


def _table(params, coefficients):
    if isinstance(coefficients, str) or hasattr(coefficients, "__fspath__"):
        from dragfit.coefficients import load_table

        return load_table(coefficients)
    return coefficients


def _execute(jobs, workers, scheduler, progress, total):
    done = 0
    results = [None] * len(jobs)

    def report(i, res):
        nonlocal done
        results[i] = res
        done += len(jobs[i].points)
        if progress is not None:
            progress(done, total)

    if scheduler:
        try:
            from dask.distributed import Client, as_completed
        except ImportError:
            raise ParameterError("scheduler", "needs dask[distributed] (pip install 'dragfit[dask]')") from None
        check_scheduler(scheduler)
        try:
            client = Client(scheduler, timeout=_CONNECT_TIMEOUT_S)
        except (OSError, TimeoutError) as exc:
            raise ParameterError("scheduler", f" {scheduler}: cannot connect ({exc})") from None
        try:
            futures = client.map(run_job, jobs, pure=False)
            index = {f.key: i for i, f in enumerate(futures)}
            for future in as_completed(futures):
                report(index[future.key], future.result())
        finally:
            client.close()
    elif workers > 1:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor, as_completed as done_order

        # spawn, not fork: numba's OpenMP threads in this process make fork unsafe
        with ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
            futures = {pool.submit(run_job, job): i for i, job in enumerate(jobs)}
            for future in done_order(futures):
                report(futures[future], future.result())
    else:
        for i, job in enumerate(jobs):
            report(i, run_job(job))
    return results


def _dataset(grid, names, merged, gait, direction, tethered, params, table, steps, rtol, atol):
    import xarray as xr

    shape = tuple(len(grid[n]) for n in names)
    keys = [k for k in RESULTS if k in merged and (tethered or not k.startswith("mean_"))]
    if tethered:
        keys = [k for k in keys if k.startswith("mean_")]
    data = {}
    for k in keys:
        values = merged[k].reshape(shape)
        if values.dtype == bool:
            values = values.astype(np.int8)
        data[k] = (names, values, {"units": RESULTS[k]})
    coords = {n: (n, grid[n], {"units": UNITS[n]}) for n in names}
    attrs = {"schema": "dragfit.sweep/1", "gait": gait, "tethered": int(tethered), "L_m": params.L,
             "steps_per_cycle": int(steps), "rtol": rtol, "atol_m_s": atol,
             "coefficients": str(getattr(table, "name", "table"))}
    if gait == "undulation":
        attrs["direction"] = direction
    return xr.Dataset(data, coords=coords, attrs=attrs)


def runs_list(ds) -> list[dict]:
    """Return the sweep as a list of per-run dicts (parameters in SI and in degrees, results)."""
    names = [d for d in ds.dims]
    out = []
    for idx in itertools.product(*(range(ds.sizes[n]) for n in names)):
        sel = dict(zip(names, idx))
        row = {}
        for n in names:
            value = float(ds[n].values[sel[n]])
            row[n] = value
            if ds[n].attrs.get("units") == "rad":
                row[f"{n}_deg"] = math.degrees(value)
            elif ds[n].attrs.get("units") == "rad/s":
                row[f"{n}_deg_s"] = math.degrees(value)
        for k in ds.data_vars:
            v = ds[k].values[tuple(sel[n] for n in ds[k].dims)]
            row[k] = bool(v) if k == "converged" else (int(v) if k == "cycles" else float(v))
        out.append(row)
    return out


def write_sweep(ds, path) -> None:
    """Write the sweep Dataset to NetCDF (h5netcdf), atomically."""
    from dragfit.atomic import write_netcdf

    write_netcdf(ds, path)
