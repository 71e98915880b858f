"""Forces datasets of rotation cases that follow a known coefficient table (for tests and demos).

The forward model is the drag law (1) of docs/model.md section 4 at each segment centre, plus the
straight arm's normal-to-tangential coupling that Section IV-A reports:

    F_N,i = -lambda_N,i sgn(v_N,i) v_N,i^2
    F_T,i = -lambda_T,i sgn(v_T,i) v_T,i^2 + kappa_i v_N,i^2

optionally with an impulsive-start transient that vanishes after ``transient_s`` and with
Gaussian noise, white or AR(1)-correlated in time (as the wake makes CFD force histories), written
in the inertial (moving-mesh) or rotating (MRF) frame of a forces dataset (docs/data-model.md
section 3).
"""

from __future__ import annotations

import json

import numpy as np
import xarray as xr
from scipy.signal import lfilter

from dragfit.identify.kinematics import rotation_about_z, segment_velocities
from dragfit.water import DENSITY


def drag_law_forces(lambda_N, lambda_T, v_N, v_T, kappa=None):
    """Return ``(F_N, F_T)`` : (n,) float of law (1) plus the coupling kappa v_N^2. [N]

    lambda_N, lambda_T : (n,) float
        Drag coefficients. [kg/m]
    v_N, v_T : (n,) float
        Segment centre velocities. [m/s]
    kappa : (n,) float, optional
        Tangential force per normal velocity squared (Section IV-A). [kg/m] Default 0.
    """
    v_N, v_T = np.asanyarray(v_N, dtype=float), np.asanyarray(v_T, dtype=float)
    F_N = -np.asanyarray(lambda_N) * np.sign(v_N) * v_N ** 2
    F_T = -np.asanyarray(lambda_T) * np.sign(v_T) * v_T ** 2
    if kappa is not None:
        F_T = F_T + np.asanyarray(kappa) * v_N ** 2
    return F_N, F_T


def ar1_noise(rng, shape, time, correlation_s: float) -> np.ndarray:
    """Return unit-variance stationary AR(1) noise of ``shape`` (time first), correlation time ``correlation_s``. [-]

    time : (n_time,) float
        Sample times, about evenly spaced (their mean step sets the lag-one coefficient
        phi = exp(-dt / tau)). [s]
    correlation_s : float
        tau; 0 gives white noise. [s]
    """
    white = rng.standard_normal(shape)
    if correlation_s <= 0 or len(time) < 2:
        return white
    phi = float(np.exp(-np.mean(np.diff(time)) / correlation_s))
    # x_0 ~ N(0, 1), x_k = phi x_(k-1) + sqrt(1 - phi^2) e_k: unit variance at every sample
    white[1:] *= np.sqrt(1.0 - phi ** 2)
    return lfilter([1.0], [1.0, -phi], white, axis=0)


def synthetic_case(lambda_N, lambda_T, configuration: str, omega: float, *, params=None, bend=None, kappa=None,
                   time=None, frame: str = "inertial", theta0: float = 0.0, transient_s: float = 0.0,
                   transient_amplitude: float = 0.0, noise: float = 0.0, noise_correlation_s: float = 0.0,
                   seed=None, case: str | None = None, density: float = DENSITY) -> xr.Dataset:
    """Return a forces dataset of one rotation case that follows the drag law exactly (plus options).

    lambda_N, lambda_T : (n,) float
        The true coefficients of the arm's segments. [kg/m]
    configuration : str
        ``straight``, ``concave`` or ``convex``; ``bend`` defaults to its default bend.
    omega : float
        Angular speed about +z. [rad/s]
    kappa : (n,) float, optional
        Normal-to-tangential coupling of Section IV-A. [kg/m]
    time : (n_time,) float, optional
        Sample times. [s] Default: 400 samples through 90 deg of rotation.
    frame : str
        ``inertial`` (components in the fixed CFD frame) or ``rotating`` (arm frame).
    theta0 : float
        Rotation of the CFD frame about +z (the arm's angle at t = 0). [rad]
    transient_s, transient_amplitude : float
        An impulsive-start force along each segment's normal, amplitude times that segment's
        steady normal force, shaped (1 - t/transient_s)^2 and exactly zero after transient_s. [s], [-]
    noise : float
        Standard deviation of Gaussian noise on each component, relative to each segment's
        steady force magnitude. [-]
    noise_correlation_s : float
        Correlation time tau of the noise: a stationary AR(1) series per segment and component with
        lag-one coefficient exp(-dt / tau) (0: white noise). [s]
    """
    from dragfit.geometry import DEFAULT_BENDS, ArmParameters, geometry_to_attrs, segment_frames

    params = params or ArmParameters()
    bend = DEFAULT_BENDS[configuration] if bend is None else bend
    if time is None:
        time = np.linspace(0.0, (np.pi / 2) / abs(omega), 401)[1:]
    time = np.asarray(time, dtype=float)
    theta = theta0 + omega * time
    centres, tangents, normals = segment_frames(params, bend)
    v_N, v_T = segment_velocities(omega, centres, tangents, normals)
    F_N, F_T = drag_law_forces(lambda_N, lambda_T, v_N, v_T, kappa)
    steady = tangents * F_T[:, None] + normals * F_N[:, None]  # (n, 3), arm frame
    force = np.broadcast_to(steady, (time.size, *steady.shape)).copy()
    if transient_s > 0 and transient_amplitude:
        shape = np.clip(1.0 - time / transient_s, 0.0, None) ** 2
        force += transient_amplitude * shape[:, None, None] * (normals * F_N[:, None])[None]
    if noise:
        rng = np.random.default_rng(seed)
        scale = np.linalg.norm(steady, axis=1)[None, :, None]
        force += noise * scale * ar1_noise(rng, force.shape, time, noise_correlation_s)
    if frame == "inertial":
        force = np.einsum("kab,kib->kia", rotation_about_z(theta), force)
    elif frame != "rotating":
        raise ValueError(f"frame: expected 'inertial' or 'rotating', got {frame!r}")
    n = params.n_segments
    name = case or f"{configuration}-{omega:g}rad"
    ds = xr.Dataset(
        {"force": (("time", "segment", "component"), force, {"units": "N"}),
         "theta": ("time", theta, {"units": "rad"})},
        coords={"time": ("time", time, {"units": "s"}), "segment": np.arange(1, n + 1),
                "component": np.array(["x", "y", "z"], dtype=object)})
    ds.attrs.update({"schema": "dragfit.forces/1", "case": name, "omega_rad_s": float(omega), "frame": frame,
                     "solver": "synthetic (drag law 1)", "format": "synthetic", "inputs": json.dumps([]),
                     "density_kg_m3": float(density), **geometry_to_attrs(configuration, params, bend)})
    return ds


def added_mass_forces(added_mass_N, v_N, dvdt_N, omega):
    """Return ``(F_N, F_T)`` : (time, n) float, the force of a normal added mass in a rotation about +z. [N]

    -d/dt (m_a v_N n) with dn/dt = -omega t: F_N = -m_a dv_N/dt (the Morison term), F_T = +m_a omega v_N.
    added_mass_N : (n,) [kg];  v_N, dvdt_N : (time, n) [m/s, m/s^2];  omega : (time,) [rad/s].
    """
    mass = np.asarray(added_mass_N, dtype=float)
    return -mass * np.asarray(dvdt_N), mass * np.asarray(omega)[:, None] * np.asarray(v_N)


def motion_forces(motion, time, lambda_N, lambda_T, added_mass_N=None, *, configuration: str = "straight",
                  params=None, bend=None, exponents=None) -> np.ndarray:
    """Return force : (n_time, n, 3) float, the Morison law under a prescribed motion, inertial frame. [N]

    F_N,i = -lambda_N,i v_N,i |v_N,i| - m_a,N,i dv_N,i/dt and F_T,i = -lambda_T,i v_T,i |v_T,i|
    + m_a,N,i omega v_N,i (:func:`added_mass_forces`) at each segment centre, v = omega(t) e_z x r,
    dv/dt = omega_dot(t) e_z x r in the segment frame (:mod:`dragfit.identify.added_mass`), rotated
    to the CFD frame by theta(t).

    motion : a motion of :mod:`dragfit.cfd.motion`;  time : (n_time,) float [s]
    lambda_N, lambda_T : (n,) float [kg/m];  added_mass_N : (n,) float [kg], default 0
    exponents : ``(n_N, n_T)``, (n,) float each, optional: the drag is then -lambda sgn(v) |v|^n
        (the fitted variant of law (1); lambda in N (s/m)^n).
    """
    from dragfit.geometry import DEFAULT_BENDS, ArmParameters, segment_frames

    params = params or ArmParameters()
    bend = DEFAULT_BENDS[configuration] if bend is None else bend
    theta, rate, accel = motion.state(np.asarray(time, dtype=float))
    centres, tangents, normals = segment_frames(params, bend)
    g_N, g_T = segment_velocities(1.0, centres, tangents, normals)  # [m/rad]
    v_N, v_T = rate[:, None] * g_N, rate[:, None] * g_T
    mass = np.zeros(params.n_segments) if added_mass_N is None else np.asarray(added_mass_N, dtype=float)
    if exponents is None:
        F_N, F_T = drag_law_forces(lambda_N, lambda_T, v_N, v_T)
    else:
        F_N, F_T = (-np.asarray(lam) * np.sign(v) * np.abs(v) ** np.asarray(n, dtype=float)
                    for lam, v, n in zip((lambda_N, lambda_T), (v_N, v_T), exponents))
    a_N, a_T = added_mass_forces(mass, v_N, accel[:, None] * g_N, rate)
    F_N, F_T = F_N + a_N, F_T + a_T
    arm = F_N[:, :, None] * normals[None] + F_T[:, :, None] * tangents[None]  # (n_time, n, 3), arm frame
    return np.einsum("kab,kib->kia", rotation_about_z(theta), arm)
