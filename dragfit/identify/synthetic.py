"""Forces datasets of rotation cases that follow a known coefficient table (for tests and demos).

The forward model is the drag law (1) of docs/model.md section 4 at each segment centre, plus the
straight arm's normal-to-tangential coupling that Section IV-A reports (the laws' own formulas,
:mod:`dragfit.laws`; a prescribed motion takes any :class:`~dragfit.laws.FluidModel`):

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

from dragfit.identify.kinematics import rotation_about_z, segment_velocities, stream_velocities
from dragfit.water import DENSITY
from dragfit.laws import AddedMass, FluidModel, PowerLawDrag, QuadraticDrag, formulas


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
    F_T, F_N = formulas.drag_force(v_T, v_N, 0.0, np.asanyarray(lambda_N, dtype=float),
                                   np.asanyarray(lambda_T, dtype=float), 2.0, 2.0,
                                   0.0 if kappa is None else np.asanyarray(kappa, dtype=float))
    return F_N, F_T


def ar1_noise(rng, shape, time, correlation_s: float, in_time: bool = False) -> np.ndarray:
    """Return unit-variance stationary AR(1) noise of ``shape`` (time first), correlation time ``correlation_s``. [-]

    time : (n_time,) float
        Sample times [s]. By default about evenly spaced: their mean step sets one lag-one
        coefficient phi = exp(-dt / tau). ``in_time``: the correlation decays in time, exp(-|t - t'| /
        tau), however uneven the sampling (each step its own phi_k = exp(-(t_k - t_k-1) / tau); a
        CFD run's adaptive steps are finer in its power strokes).
    correlation_s : float
        tau; 0 gives white noise. [s]
    """
    white = rng.standard_normal(shape)
    if correlation_s <= 0 or len(time) < 2:
        return white
    if not in_time:
        phi = float(np.exp(-np.mean(np.diff(time)) / correlation_s))
        # x_0 ~ N(0, 1), x_k = phi x_(k-1) + sqrt(1 - phi^2) e_k: unit variance at every sample
        white[1:] *= np.sqrt(1.0 - phi ** 2)
        return lfilter([1.0], [1.0, -phi], white, axis=0)
    phi = np.exp(-np.diff(np.asarray(time, dtype=float)) / correlation_s)
    out = white.copy()
    for k in range(1, out.shape[0]):
        out[k] = phi[k - 1] * out[k - 1] + np.sqrt(1.0 - phi[k - 1] ** 2) * white[k]
    return out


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


def motion_kinematics(motion, time, *, configuration: str = "straight", params=None, bend=None,
                      stream=None) -> xr.Dataset:
    """Return the kinematics a force law needs of a prescribed rotation (as :func:`~dragfit.identify.case_kinematics`).

    ``velocity_N``, ``velocity_T``, ``dvdt_N`` (time, segment) [m/s, m/s^2], ``omega``, ``omega_dot``,
    ``theta`` (time) [rad/s, rad/s^2, rad], ``centre_x/y``, ``tangent_x/y``, ``normal_x/y`` (segment) and the
    attributes ``stroke_rad``, ``period_s`` of ``motion`` (:mod:`dragfit.cfd.motion`) at ``time`` [s].
    stream : (3,) float or None, a towed case's water velocity u_inf in the CFD frame [m/s]: the
    velocities are then relative to the water (:func:`~dragfit.identify.kinematics.stream_velocities`).
    """
    from dragfit.geometry import DEFAULT_BENDS, ArmParameters, segment_frames

    params = params or ArmParameters()
    bend = DEFAULT_BENDS[configuration] if bend is None else bend
    time = np.asarray(time, dtype=float)
    theta, rate, accel = motion.state(time)
    centres, tangents, normals = segment_frames(params, bend)
    g_N, g_T = segment_velocities(1.0, centres, tangents, normals)  # [m/rad]
    seg = ("time", "segment")
    rel = {"velocity_N": rate[:, None] * g_N, "velocity_T": rate[:, None] * g_T, "dvdt_N": accel[:, None] * g_N}
    if stream is not None:
        added = stream_velocities(stream, theta, rate, tangents, normals)
        rel = {name: value + added[name] for name, value in rel.items()}
    data = {**{name: (seg, value) for name, value in rel.items()}, "omega": ("time", rate), "omega_dot": ("time", accel),
            "theta": ("time", theta),
            **{f"{name}_{axis}": ("segment", values[:, k]) for name, values in
               (("centre", centres), ("tangent", tangents), ("normal", normals)) for k, axis in enumerate("xy")}}
    attrs = {"stroke_rad": float(getattr(motion, "stroke_rad", abs(theta[-1] - theta[0])))}
    if hasattr(motion, "period"):
        attrs["period_s"] = float(motion.period)
    return xr.Dataset(data, coords={"time": time, "segment": np.arange(1, params.n_segments + 1)}, attrs=attrs)


def model_motion_forces(motion, time, model: FluidModel, **geometry) -> np.ndarray:
    """Return force : (n_time, n, 3) float [N], the fluid model ``model`` under a prescribed motion, CFD frame.

    :meth:`~dragfit.laws.FluidModel.forces` on :func:`motion_kinematics` (``geometry``: its
    configuration, params, bend, and a towed case's ``stream``), rotated from the segment frames
    to the CFD frame by theta(t).
    """
    kin = motion_kinematics(motion, time, **geometry)
    F_N, F_T = model.forces(kin)
    normals = np.column_stack([kin["normal_x"].values, kin["normal_y"].values, np.zeros(kin.sizes["segment"])])
    tangents = np.column_stack([kin["tangent_x"].values, kin["tangent_y"].values, np.zeros(kin.sizes["segment"])])
    arm = F_N[:, :, None] * normals[None] + F_T[:, :, None] * tangents[None]  # (n_time, n, 3), arm frame
    return np.einsum("kab,kib->kia", rotation_about_z(kin["theta"].values), arm)


def motion_forces(motion, time, lambda_N, lambda_T, added_mass_N=None, *, configuration: str = "straight",
                  params=None, bend=None, exponents=None) -> np.ndarray:
    """Return force : (n_time, n, 3) float, the Morison law under a prescribed motion, CFD frame. [N]

    F_N,i = -lambda_N,i v_N,i |v_N,i| - m_a,N,i dv_N,i/dt and F_T,i = -lambda_T,i v_T,i |v_T,i|
    + m_a,N,i omega v_N,i at each segment centre (:func:`model_motion_forces` of law (1) plus the
    added mass, :mod:`dragfit.laws`).

    motion : a motion of :mod:`dragfit.cfd.motion`;  time : (n_time,) float [s]
    lambda_N, lambda_T : (n,) float [kg/m];  added_mass_N : (n,) float [kg], default 0
    exponents : ``(n_N, n_T)``, (n,) float each, optional: the drag is then -lambda sgn(v) |v|^n
        (the fitted variant of law (1); lambda in N (s/m)^n).
    """
    lam_N, lam_T = np.asarray(lambda_N, dtype=float), np.asarray(lambda_T, dtype=float)
    drag = QuadraticDrag(lam_N, lam_T) if exponents is None else PowerLawDrag(lam_N, lam_T, *exponents)
    mass = AddedMass(np.zeros(lam_N.size) if added_mass_N is None else added_mass_N)
    return model_motion_forces(motion, time, FluidModel("synthetic", (drag, mass)), configuration=configuration,
                               params=params, bend=bend)
