"""Kinematics of the rotation cases and the forces in each segment's frame (docs/model.md section 3).

An arm rotates rigidly about +z through its base centre at the origin (the CFD frame of docs/model.md
section 2) by theta(t): theta = omega t for the impulsive cases, or a prescribed motion
(:mod:`dragfit.cfd.motion`: sculling, oscillation) that the forces dataset records in its
attribute ``motion``. Each segment's centre r_i, tangent t_i and normal n_i come from the geometry
the forces dataset records (:func:`dragfit.geometry.geometry_from_attrs` and
:func:`dragfit.geometry.segment_frames`), rotated by theta(t). Its velocity is
v_i = omega(t) e_z x r_i, its acceleration a_i = omega_dot(t) e_z x r_i - omega(t)^2 r_i
(tangential + centripetal), and, in the segment's rotating frame,

    v_N,i = v_i . n_i,  v_T,i = v_i . t_i,  F_N,i = F_i . n_i,  F_T,i = F_i . t_i,
    a_N,i = omega_dot (e_z x r_i) . n_i - omega^2 r_i . n_i   (the same with t_i for a_T,i).

Velocities and frames rotate together, so v_N / omega and v_T / omega are constant in time: at a
constant rate v_N, v_T are constants, and F_N, F_T are the same whether one projects the inertial
components onto the rotated frames or rotates the forces into the arm frame first
(:func:`case_kinematics` does the latter with :func:`dragfit.cfd.to_arm_frame`;
:func:`rotated_frames` gives the time-resolved frames for the former).
"""

from __future__ import annotations

import json
import math

import numpy as np
import xarray as xr

from dragfit.cfd import to_arm_frame
from dragfit.cfd.towing import stream_from_attrs
from dragfit.cfd.motion import Impulsive, Motion, from_record
from dragfit.errors import InputError
from dragfit.inputs import loads_json

E_Z = np.array([0.0, 0.0, 1.0])


def rotation_about_z(theta):
    """Return R(theta) : (n_time, 3, 3) float, rotations by ``theta`` [rad] about +z."""
    theta = np.asanyarray(theta, dtype=float).reshape(-1)
    c, s = np.cos(theta), np.sin(theta)
    R = np.zeros((theta.size, 3, 3))
    R[:, 0, 0], R[:, 0, 1], R[:, 1, 0], R[:, 1, 1], R[:, 2, 2] = c, -s, s, c, 1.0
    return R


def rotated_frames(theta, centres, tangents, normals):
    """Return the segment centres and frames carried by the rotation theta(t) about +z.

    theta : (n_time,) float
        Rotation angle. [rad]
    centres, tangents, normals : (n, 3) float
        Segment centres [m] and unit vectors [-] at theta = 0 (:func:`segment_frames`).

    Returns
    -------
    r, t, n : (n_time, n, 3) float
        Centres [m], unit tangents and unit normals [-] at each time, CFD frame.
    """
    R = rotation_about_z(theta)
    return tuple(np.einsum("kab,ib->kia", R, np.asanyarray(a, dtype=float)) for a in (centres, tangents, normals))


def rotation_velocity(omega: float, r):
    """Return v = omega e_z x r : (..., 3) float, the velocity of points ``r`` [m] in the rotation. [m/s]"""
    r = np.asanyarray(r, dtype=float)
    return omega * np.cross(E_Z, r)


def segment_velocities(omega: float, centres, tangents, normals):
    """Return ``(v_N, v_T)`` : (n,) float, normal and tangential centre velocities. [m/s]

    omega : float
        Angular speed about +z. [rad/s]
    centres, tangents, normals : (n, 3) float
        Centres [m] and unit frame vectors [-] at any one angle (v_N, v_T do not depend on it).
    """
    v = rotation_velocity(omega, centres)
    return np.einsum("ia,ia->i", v, normals), np.einsum("ia,ia->i", v, tangents)


def stream_velocities(stream, theta, omega, tangents, normals) -> dict:
    """Return what a towed case's stream adds to each segment's velocity relative to the water.

    stream : (3,) float, the water's velocity u_inf in the CFD frame [m/s];  theta, omega :
    (n_time,) float [rad, rad/s];  tangents, normals : (n, 3) float at theta = 0 [-].

    In the arm's frame the stream is u(t) = R(-theta) u_inf, so the segment's velocity through the
    water gains -u . n and -u . t, and their rates in the segment frame gain
    omega (e_z x u) . n and omega (e_z x u) . t (du/dt = -omega e_z x u: a fixed vector seen from
    a frame turning at omega). The acceleration of the centre is unchanged: the water moves at a
    constant velocity, an inertial frame. Returns ``velocity_N, velocity_T`` (time, n) [m/s] and
    ``dvdt_N, dvdt_T`` (time, n) [m/s^2].
    """
    u = np.einsum("kab,b->ka", rotation_about_z(-np.asanyarray(theta, dtype=float)), np.asarray(stream, float))
    swirl = np.cross(E_Z, u) * np.asanyarray(omega, dtype=float).reshape(-1, 1)  # (n_time, 3) [m/s^2]
    return {"velocity_N": -u @ np.asarray(normals, float).T, "velocity_T": -u @ np.asarray(tangents, float).T,
            "dvdt_N": swirl @ np.asarray(normals, float).T, "dvdt_T": swirl @ np.asarray(tangents, float).T}


def segment_accelerations(omega, omega_dot, centres, tangents, normals):
    """Return ``(a_N, a_T)`` : (n_time, n) float, centre accelerations in the segment frames. [m/s^2]

    omega, omega_dot : (n_time,) float
        Rate [rad/s] and angular acceleration [rad/s^2] about +z.
    centres, tangents, normals : (n, 3) float
        Centres [m] and unit frame vectors [-] at any one angle.

    a = omega_dot e_z x r - omega^2 r: the tangential and centripetal parts.
    """
    omega, omega_dot = (np.asanyarray(a, dtype=float).reshape(-1, 1) for a in (omega, omega_dot))
    swirl = np.cross(E_Z, np.asanyarray(centres, dtype=float))  # (n, 3) [m]
    r = np.asanyarray(centres, dtype=float)
    out = []
    for axis in (normals, tangents):
        out.append(omega_dot * np.einsum("ia,ia->i", swirl, axis) - omega ** 2 * np.einsum("ia,ia->i", r, axis))
    return tuple(out)


def dataset_motion(attrs: dict, source: str) -> Motion:
    """Return the rotation of a forces dataset: its ``motion`` attribute, else theta = omega_rad_s t."""
    if "motion" in attrs:
        if not isinstance(attrs["motion"], str):
            raise InputError(f"{source}: attribute 'motion' is not JSON; expected a motion record")
        # the one loader's limits: a 50,000-deep object once ran the parser out of stack
        record = loads_json(attrs["motion"], f"{source}: attribute 'motion'")
        return from_record({"motion": record}, f"{source}: attribute")
    try:
        omega = float(attrs["omega_rad_s"])
    except (KeyError, TypeError, ValueError):
        raise InputError(f"{source}: attribute 'omega_rad_s' missing or not a number") from None
    if not np.isfinite(omega) or omega == 0.0:
        raise InputError(f"{source}: attribute 'omega_rad_s' is {omega}; expected a finite non-zero angular speed")
    try:
        return Impulsive(omega)
    except InputError as exc:  # beyond the rates a run may have (1e-300)
        raise InputError(f"{source}: attribute {exc}") from None



def motion_kind(ds) -> str:
    """Return the motion of a forces dataset: ``impulsive``, ``sculling`` or ``oscillation``."""
    return dataset_motion(ds.attrs, str(ds.attrs.get("case"))).kind

def require_constant_rate(kin: xr.Dataset, purpose: str) -> None:
    """Raise :class:`InputError` unless ``kin`` (:func:`case_kinematics`) turns at a constant rate.

    The quasi-steady estimators (lambda = F / v^2 per sample, the least-squares cross-check, the
    validation's metrics) read the constant ``v_N, v_T`` of an impulsive case; on a sculling or
    oscillating case they would silently use the reference rate's velocities.
    """
    if kin.attrs["motion_kind"] != "impulsive":
        raise InputError(f"case {kin.attrs['case']}: a {kin.attrs['motion_kind']} motion; {purpose} needs "
                         "impulsive (constant-rate) cases")


def _check_rotation_axis(attrs: dict, source: str) -> None:
    record = loads_json(attrs["arm_geometry"], f"{source}: attribute 'arm_geometry'")
    axis = record.get("rotation_axis", {"origin_m": [0, 0, 0], "direction": [0, 0, 1]}) if isinstance(record, dict) \
        else None
    try:
        origin = np.asarray(axis.get("origin_m", [0, 0, 0]), dtype=float)
        direction = np.asarray(axis.get("direction", [0, 0, 1]), dtype=float)
    except (AttributeError, TypeError, ValueError):  # not an object of two vectors
        origin = direction = np.zeros(0)
    if origin.shape != (3,) or direction.shape != (3,) or np.linalg.norm(origin) > 1e-12 or \
            not np.linalg.norm(direction) > 0 or np.linalg.norm(direction / np.linalg.norm(direction) - E_Z) > 1e-9:
        raise InputError(f"{source}: attribute 'arm_geometry': rotation_axis {axis}; expected the +z axis through "
                         "the origin (the CFD frame of docs/model.md section 2)")


def _motion_state(motion, time, theta, source: str):
    """Return ``(omega, omega_dot) : (n_time,)`` [rad/s, rad/s^2] of the motion, once ``theta`` is shown to follow it.

    theta advances as the motion says (the dataset contract); a constant offset is a CFD frame
    rotated about the axis, which to_arm_frame undoes, but any other difference means the
    metadata are wrong.
    """
    if time.size == 0:
        raise InputError(f"{source}: no time samples")
    expected, rate, accel = motion.state(time)
    offset = theta[0] - expected[0]
    mismatch = np.max(np.abs(theta - offset - expected))
    if mismatch > 1e-6 * max(1.0, np.max(np.abs(theta))):
        law = "omega_rad_s * time" if isinstance(motion, Impulsive) else f"the {motion.kind} motion of attribute 'motion'"
        raise InputError(f"{source}: variable 'theta' differs from {law} by up to {mismatch:.3g} rad; "
                         "expected theta(t) of the motion")
    return rate, accel


def _check_rates(ds: xr.Dataset, motion, omega: float, rate, source: str) -> None:
    """Raise InputError where the dataset's rates contradict its motion: the ``omega_rad_s`` of an
    impulsive case (its velocities' rate) against the motion's, and the ``omega(time)`` it recorded
    against the motion's rate (an attribute of 5 rad/s on a 1 rad/s run once validated, R^2 -767)."""
    if isinstance(motion, Impulsive) and not math.isclose(omega, motion.omega_rad_s, rel_tol=1e-9):
        raise InputError(f"{source}: attribute 'omega_rad_s' is {omega:g} rad/s, but attribute 'motion' turns at "
                         f"{motion.omega_rad_s:g} rad/s; expected the same rate")
    if "omega" in ds:
        recorded = ds["omega"].values.astype(float)
        worst = float(np.max(np.abs(recorded - rate))) if recorded.size else 0.0
        if worst > 1e-6 * max(1.0, float(np.max(np.abs(rate)))):
            raise InputError(f"{source}: variable 'omega' differs from the rate of its motion by up to {worst:.3g} "
                             "rad/s; expected omega(t) of the motion")


def _segment_geometry(attrs: dict, params, bend):
    """Return ``(centres, tangents, normals, l, d)`` of the segments at theta = 0: an imported arm's own
    table, else the parametric arm's. (n, 3) [m], (n, 3), (n, 3) [-], (n,), (n,) [m]."""
    from dragfit.geometry import segment_frames
    from dragfit.geometry.manifest import recorded_segments

    recorded = recorded_segments(attrs)
    if recorded is None:
        n = params.n_segments
        centres, tangents, normals = segment_frames(params, bend)
        s_mid = (np.arange(n) + 0.5) * params.segment_length
        return centres, tangents, normals, np.full(n, params.segment_length), params.diameter(s_mid)
    centres, tangents, normals = (recorded[[f"{k}_{a}{u}" for a in "xyz"]].to_numpy()
                                  for k, u in (("centre", "_m"), ("tangent", ""), ("normal", "")))
    return centres, tangents, normals, recorded["l_m"].to_numpy(), recorded["d_m"].to_numpy()


def case_kinematics(ds: xr.Dataset, source: str | None = None) -> xr.Dataset:
    """Return the kinematics and segment-frame forces of one rotation case.

    ds : xarray.Dataset
        A forces dataset (docs/data-model.md section 3): ``force(time, segment, component)`` [N],
        ``theta(time)`` [rad], attributes ``case``, ``omega_rad_s``, ``frame``, ``arm_geometry``.

    Returns a dataset with coordinates ``time`` [s], ``segment`` and
    ``F_N, F_T : (time, segment)`` [N], ``v_N, v_T, speed : (segment)`` [m/s] at the reference rate
    ``omega_rad_s`` (the velocities of an impulsive case), ``c, l, d`` [-, m, m], ``centre_x/y`` [m],
    ``tangent_x/y``, ``normal_x/y`` [-] (the in-plane frame at theta = 0, the arm frame),
    ``theta, omega, omega_dot : (time)`` [rad, rad/s, rad/s^2], the time-resolved
    ``velocity_N, velocity_T : (time, segment)`` [m/s], their rates of change in the segment frame
    ``dvdt_N, dvdt_T = omega_dot (e_z x r) . n, t : (time, segment)`` [m/s^2] (the acceleration of
    the Morison form), and the centre's acceleration ``accel_N, accel_T : (time, segment)`` [m/s^2]
    (for an impulsive case velocity_N = v_N at every time, dvdt is 0 and the accelerations are
    the centripetal -omega^2 r . n, r . t); on a towed case (attribute ``tow``) the velocities
    and their rates are relative to the water (:func:`stream_velocities`, docs/model.md "The towed
    arm") and the attributes ``tow`` and ``tow_speed_m_s`` are kept; and attributes ``case``,
    ``configuration``, ``omega_rad_s``, ``motion_kind``, ``stroke_rad`` (the angle turned between
    reversals: 2A of a sculling or oscillation, the whole rotation of an impulsive case; the
    stroke of the present memory, :mod:`dragfit.laws.wake`), ``period_s`` (a periodic motion's period),
    ``D_m``, ``L_m``.
    """
    from dragfit.geometry import aspect_factor, geometry_from_attrs

    case = str(ds.attrs.get("case", source or "dataset"))
    source = source or case
    configuration, params, bend = geometry_from_attrs(ds.attrs, source)
    _check_rotation_axis(ds.attrs, source)
    n = params.n_segments
    if ds.sizes.get("segment") != n:
        raise InputError(f"{source}: dimension 'segment' has {ds.sizes.get('segment')} entries; the arm geometry "
                         f"it records has {n} segments")
    motion = dataset_motion(ds.attrs, source)
    try:
        omega = float(ds.attrs["omega_rad_s"])
    except (KeyError, TypeError, ValueError):
        raise InputError(f"{source}: attribute 'omega_rad_s' missing or not a number") from None
    time = ds["time"].values.astype(float)
    theta = ds["theta"].values.astype(float)
    rate, accel = _motion_state(motion, time, theta, source)
    _check_rates(ds, motion, omega, rate, source)
    centres, tangents, normals, l, d = _segment_geometry(ds.attrs, params, bend)
    v_N, v_T = segment_velocities(omega, centres, tangents, normals)
    g_N, g_T = segment_velocities(1.0, centres, tangents, normals)  # [m/rad]: v = omega(t) g
    a_N, a_T = segment_accelerations(rate, accel, centres, tangents, normals)
    rel = {"velocity_N": rate[:, None] * g_N, "velocity_T": rate[:, None] * g_T,
           "dvdt_N": accel[:, None] * g_N, "dvdt_T": accel[:, None] * g_T}
    stream = stream_from_attrs(ds.attrs, source)
    if stream is not None:
        for name, value in stream_velocities(stream, theta, rate, tangents, normals).items():
            rel[name] = rel[name] + value
    # the ingest stage's rotation into the arm frame (= the CFD frame at theta = 0)
    force = to_arm_frame(ds).transpose("time", "segment", "component").values  # (n_time, n, 3) [N]
    F_N = np.einsum("kia,ia->ki", force, normals)
    F_T = np.einsum("kia,ia->ki", force, tangents)
    seg = np.arange(1, n + 1)
    out = xr.Dataset(
        {"F_N": (("time", "segment"), F_N, {"units": "N", "long_name": "normal fluid force F . n"}),
         "F_T": (("time", "segment"), F_T, {"units": "N", "long_name": "tangential fluid force F . t"}),
         "v_N": ("segment", v_N, {"units": "m/s", "long_name": "normal centre velocity"}),
         "v_T": ("segment", v_T, {"units": "m/s", "long_name": "tangential centre velocity"}),
         "speed": ("segment", np.hypot(v_N, v_T), {"units": "m/s"}),
         "c": ("segment", aspect_factor(l, d, params.D, params.L), {"units": "1"}),
         "l": ("segment", l, {"units": "m"}), "d": ("segment", d, {"units": "m"}),
         "theta": ("time", theta, {"units": "rad"}),
         "omega": ("time", rate, {"units": "rad/s", "long_name": "rotation rate"}),
         "omega_dot": ("time", accel, {"units": "rad/s^2", "long_name": "angular acceleration"}),
         "velocity_N": (("time", "segment"), rel["velocity_N"],
                        {"units": "m/s", "long_name": "normal centre velocity relative to the water"}),
         "velocity_T": (("time", "segment"), rel["velocity_T"],
                        {"units": "m/s", "long_name": "tangential centre velocity relative to the water"}),
         "dvdt_N": (("time", "segment"), rel["dvdt_N"],
                    {"units": "m/s^2", "long_name": "rate of change of the normal velocity"}),
         "dvdt_T": (("time", "segment"), rel["dvdt_T"],
                    {"units": "m/s^2", "long_name": "rate of change of the tangential velocity"}),
         "accel_N": (("time", "segment"), a_N, {"units": "m/s^2", "long_name": "normal centre acceleration"}),
         "accel_T": (("time", "segment"), a_T, {"units": "m/s^2", "long_name": "tangential centre acceleration"}),
         **{f"{name}_{axis}": ("segment", values[:, k], {"units": unit, "long_name": f"segment {name} at theta = 0"})
            for name, values, unit in (("centre", centres, "m"), ("tangent", tangents, "1"), ("normal", normals, "1"))
            for k, axis in enumerate("xy")}},
        coords={"time": ("time", time, {"units": "s"}), "segment": ("segment", seg)},
        attrs={"case": case, "configuration": configuration, "omega_rad_s": omega, "motion_kind": motion.kind,
               "stroke_rad": float(getattr(motion, "stroke_rad", abs(theta[-1] - theta[0]))),  # theta follows the motion
               "D_m": params.D, "L_m": params.L, "bend_angle_rad": bend.angle, "source": source})
    if hasattr(motion, "period"):
        out.attrs["period_s"] = float(motion.period)
    if stream is not None:
        out.attrs["tow"] = ds.attrs["tow"]
        out.attrs["tow_speed_m_s"] = float(json.loads(ds.attrs["tow"])["speed_m_s"])  # checked by stream_from_attrs
    out.attrs["params"] = json.dumps(params.to_dict())
    if "density_kg_m3" in ds.attrs:
        out.attrs["density_kg_m3"] = float(ds.attrs["density_kg_m3"])
    return out
