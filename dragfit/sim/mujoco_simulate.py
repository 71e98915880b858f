#!/usr/bin/env python3
"""Free swimming of the dragfit two-arm swimmer in MuJoCo, with the coefficient table's drag law.

``python3 simulate.py --amplitude DEG --offset DEG --omega RAD_S [--json]`` next to ``swimmer.xml``
(written by ``dragfit export mujoco``) prints one JSON object with ``V_over_L`` [1/s]. Needs only
numpy and mujoco; ``dragfit export mujoco`` copies this file into the export folder unchanged.

The gait is prescribed exactly. The arm joints follow sculling (docs/model.md section 6: phi_1 from
psi + A down to psi - A in T/7, back in 6T/7, T = 7A / (3 omega); phi_i = 0 for i >= 2), set in
``qpos``/``qvel`` at every evaluation; only the body's planar coordinates q_b = (x, y, yaw) are
integrated. With the joint accelerations a_j prescribed, MuJoCo's equations of motion give

    M_bb a_b = qfrc_passive_b - qfrc_bias_b - M_bj a_j

(``mj_fwdPosition``, ``mj_fwdVelocity``, ``mj_fullM``); the sculling joints move at constant rates
between the stroke reversals, so a_j = 0 there, and at a reversal the joint rates jump, which
the body's momentum p_b = M_bb v_b + M_bj v_j carries through unchanged (the drag is finite, its
impulse over the jump zero): v_b jumps by -M_bb^-1 M_bj (jump of v_j). So the joints never lag
(no soft equality constraint, no servo), and the body moves as the momentum formulation of
``dragfit simulate`` says. RK4 steps fall on the reversals (140 per period, as dragfit's default).

The drag law (eq. 1) acts through MuJoCo's passive-force callback (``mjcb_passive``): on every
body with ``user`` data (lambda_T, lambda_N) [kg/m], at its centre of mass, with v the centre's
velocity and t the body's x axis (the segment's base-to-tip axis, the main body's forward axis),
F = -lambda_T v_T |v_T| t - lambda_N v_N |v_N| n, n = e_z x t, added to ``qfrc_passive`` by
``mj_applyFT``. ``--builtin-fluid inertia|ellipsoid`` instead switches on MuJoCo's own fluid
model for comparison (:func:`load_model`).

Steady state: V_k = (x(kT) - x((k-1)T)) / T, from rest (zero momentum) until
|V_k - V_k-1| <= rtol |V_k| + 1e-9 m/s, as ``dragfit simulate``.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np

STEPS_PER_CYCLE = 140  # a multiple of 7: the reversals fall on step boundaries
MAX_CYCLES = 200
ATOL = 1e-9  # [m/s]


class Sculling:
    """phi_1(t) of docs/model.md section 6, piecewise linear; angles [rad], rates [rad/s], times [s]."""

    def __init__(self, amplitude: float, offset: float, omega: float):
        self.A, self.psi, self.omega = amplitude, offset, omega
        self.period = 7.0 * amplitude / (3.0 * omega)
        # (duration, start angle, rate) of the power and the recovery stroke
        self.pieces = ((self.period / 7.0, offset + amplitude, -6.0 * omega),
                       (6.0 * self.period / 7.0, offset - amplitude, omega))


def drag_callback(model, data):
    """Add eq. 1 drag of every body with user data (lambda_T, lambda_N) to ``qfrc_passive``. [N]"""
    vel = np.zeros(6)
    for body in np.flatnonzero(model.body_user[:, 1] > 0):
        lam_T, lam_N = model.body_user[body, :2]
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, body, vel, 0)
        v = vel[3:]  # linear velocity of the centre of mass, world axes [m/s]
        t = data.xmat[body].reshape(3, 3)[:, 0]
        n = np.array([-t[1], t[0], 0.0])
        v_t, v_n = v @ t, v @ n
        force = -lam_T * v_t * abs(v_t) * t - lam_N * v_n * abs(v_n) * n
        mujoco.mj_applyFT(model, data, force, np.zeros(3), data.xipos[body], body, data.qfrc_passive)


class Swimmer:
    """The model with the arm joints prescribed: joints 0-2 the body's x, y, yaw, the rest the arms'."""

    def __init__(self, model):
        self.m = model
        self.d = mujoco.MjData(model)
        self.nv = model.nv
        self.first = np.array([model.jnt_dofadr[model.joint(f"arm{a}_phi01").id]
                               for a in range(self.n_arms)])
        self.M = np.zeros((self.nv, self.nv))

    @property
    def n_arms(self) -> int:
        return sum(1 for j in range(self.m.njnt) if self.m.joint(j).name.endswith("_phi01"))

    def joints(self, phi1: float, rate1: float):
        """Return (qpos, qvel) of the arm joints: phi_1 on every arm's first joint, the rest 0."""
        q, v = np.zeros(self.nv - 3), np.zeros(self.nv - 3)
        q[self.first - 3], v[self.first - 3] = phi1, rate1
        return q, v

    def load(self, qb, vb, qj, vj):
        self.d.qpos[:3], self.d.qvel[:3] = qb, vb
        self.d.qpos[3:], self.d.qvel[3:] = qj, vj
        mujoco.mj_fwdPosition(self.m, self.d)
        mujoco.mj_fwdVelocity(self.m, self.d)
        if hasattr(self.d, "qM"):  # MuJoCo 3.x: mj_fullM(m, dst, qM); 4.x: mj_fullM(m, d, dst)
            mujoco.mj_fullM(self.m, self.M, self.d.qM)
        else:
            mujoco.mj_fullM(self.m, self.d, self.M)

    def body_accel(self, qb, vb, qj, vj):
        """Return a_b (3,) with the joints at constant rate (a_j = 0). [m/s^2, rad/s^2]"""
        self.load(qb, vb, qj, vj)
        rhs = self.d.qfrc_passive[:3] - self.d.qfrc_bias[:3]
        return np.linalg.solve(self.M[:3, :3], rhs)

    def body_velocity(self, qb, pb, qj, vj):
        """Return v_b (3,) with momentum p_b = M_bb v_b + M_bj v_j at the configuration (qb, qj)."""
        self.load(qb, np.zeros(3), qj, vj)
        return np.linalg.solve(self.M[:3, :3], pb - self.M[:3, 3:] @ vj)

    def momentum(self, qb, vb, qj, vj):
        self.load(qb, vb, qj, vj)
        return self.M[:3, :3] @ vb + self.M[:3, 3:] @ vj


def run(model, gait: Sculling, rtol: float = 1e-6, steps: int = STEPS_PER_CYCLE):
    """Return ``(V [m/s], cycles, converged)`` of the free swimmer from rest."""
    sw = Swimmer(model)
    qb = np.zeros(3)
    qj, vj = sw.joints(gait.pieces[0][1], gait.pieces[0][2])
    vb = sw.body_velocity(qb, np.zeros(3), qj, vj)  # from rest: zero momentum
    x_ends, V = [0.0], []
    for _ in range(MAX_CYCLES):
        for i, (duration, start, rate) in enumerate(gait.pieces):
            n = round(steps * duration / gait.period)
            h = duration / n
            for k in range(n):
                qb, vb = _rk4(sw, qb, vb, (start, rate), k * h, h)
            # reversal: the body's momentum carries through the jump of the joint rates
            p = sw.momentum(qb, vb, *sw.joints(start + rate * duration, rate))
            nxt = gait.pieces[(i + 1) % len(gait.pieces)]
            vb = sw.body_velocity(qb, p, *sw.joints(nxt[1], nxt[2]))
        x_ends.append(qb[0])
        V.append((x_ends[-1] - x_ends[-2]) / gait.period)
        if len(V) >= 2 and abs(V[-1] - V[-2]) <= rtol * abs(V[-1]) + ATOL:
            return V[-1], len(V), True
    return V[-1], len(V), False


def _rk4(sw, qb, vb, piece, tau, h):
    """Return (q_b, v_b) one RK4 step of ``h`` [s] on, the joints on the stroke ``piece`` = (start
    angle [rad], rate [rad/s]) at ``tau`` [s] into it."""
    start, rate = piece

    def f(q, v, t):
        return v, sw.body_accel(q, v, *sw.joints(start + rate * t, rate))

    k1 = f(qb, vb, tau)
    k2 = f(qb + 0.5 * h * k1[0], vb + 0.5 * h * k1[1], tau + 0.5 * h)
    k3 = f(qb + 0.5 * h * k2[0], vb + 0.5 * h * k2[1], tau + 0.5 * h)
    k4 = f(qb + h * k3[0], vb + h * k3[1], tau + h)
    return (qb + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0]),
            vb + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1]))


WATER = (1000.0, 1.0e-3)  # density [kg/m^3], dynamic viscosity [Pa s]


def load_model(path, builtin_fluid: str | None = None):
    """Return the MjModel with the table's drag through ``mjcb_passive``, or MuJoCo's own fluid model.

    builtin_fluid : None (the table, the reference), ``"inertia"`` (MuJoCo's inertia-box model in
        water) or ``"ellipsoid"`` (its ellipsoid model, blunt and slender drag coefficients of every
        geom fitted to the table's lambda_N and lambda_T, no lift, angular drag or viscosity).
    """
    if builtin_fluid == "ellipsoid":
        model = mujoco.MjModel.from_xml_string(ellipsoid_mjcf(path))
    else:
        model = mujoco.MjModel.from_xml_path(str(path))
    if builtin_fluid == "inertia":
        model.opt.density, model.opt.viscosity = WATER
    mujoco.set_mjcb_passive(None if builtin_fluid else drag_callback)
    return model


def ellipsoid_coefficients(semi_axes, lam_x: float, lam_y: float) -> tuple[float, float]:
    """Return MuJoCo's (blunt, slender) drag coefficients giving F = lam v^2 along the geom's x and y. [-]

    MuJoCo's ellipsoid model (semi-axes r) has the quadratic drag
    F = rho (C_blunt A_proj + C_slender (A_max - A_proj)) |v| v, A_proj the area of the ellipsoid
    projected along v and A_max the largest one; along x and y that is linear in the two
    coefficients, solved here. A slender coefficient below 0 means the ellipsoid cannot be made
    that much blunter along one axis: the model cannot represent the table there.
    """
    rx, ry, rz = semi_axes
    rho = WATER[0]
    areas = math.pi * np.array([ry * rz, rx * rz])   # projected along x, along y
    a_max = math.pi * max(rx * ry, ry * rz, rx * rz)
    basis = rho * np.column_stack([areas, a_max - areas])
    blunt, slender = np.linalg.solve(basis, [lam_x, lam_y])
    return float(blunt), float(slender)


def ellipsoid_mjcf(path) -> str:
    """Return the MJCF of ``path`` with MuJoCo's ellipsoid fluid model fitted to the bodies' user data."""
    root = ET.parse(path).getroot()
    option = root.find("option")
    option.set("density", str(WATER[0]))
    option.set("viscosity", "0")
    for body in root.iter("body"):
        lam_T, lam_N = map(float, body.get("user").split())
        geom = body.find("geom")
        size = [float(v) for v in geom.get("size").split()]
        if geom.get("type") == "capsule":  # along x from its fromto: semi-axes (l/2 + r, r, r)
            a = [float(v) for v in geom.get("fromto").split()]
            semi = (math.dist(a[:3], a[3:]) / 2 + size[0], size[0], size[0])
        else:  # the main body's box
            semi = tuple(size)
        blunt, slender = ellipsoid_coefficients(semi, lam_T, lam_N)
        geom.set("fluidshape", "ellipsoid")
        geom.set("fluidcoef", f"{blunt:.9g} {slender:.9g} 0 0 0")
    return ET.tostring(root, encoding="unicode")


def _rate(text: str) -> float:
    """Return an angular speed [rad/s]: a bare number in rad/s, or with a unit, 40deg/s or 0.7rad/s."""
    for unit, factor in (("deg/s", math.pi / 180.0), ("rad/s", 1.0)):
        if text.strip().endswith(unit):
            return float(text.strip()[:-len(unit)]) * factor
    return float(text)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--amplitude", type=float, required=True, metavar="DEG", help="sculling amplitude A [deg]")
    p.add_argument("--offset", type=float, required=True, metavar="DEG", help="sculling offset psi [deg]")
    p.add_argument("--omega", type=_rate, required=True, metavar="RAD_S",
                   help="recovery-stroke speed [rad/s], as dragfit reads it, or with a unit: 40deg/s, 0.7rad/s")
    p.add_argument("--model", default=str(Path(__file__).with_name("swimmer.xml")), help="the MJCF file")
    p.add_argument("--rtol", type=float, default=1e-6, help="steady-state tolerance on V_k (default 1e-6)")
    p.add_argument("--builtin-fluid", choices=("inertia", "ellipsoid"),
                   help="MuJoCo's own fluid model instead of the table: inertia (boxes from the bodies' "
                        "inertia, water) or ellipsoid (fitted to the table's lambdas)")
    p.add_argument("--json", action="store_true", help="print one JSON object (the default output too)")
    args = p.parse_args(argv)
    if not (args.amplitude > 0 and args.omega > 0 and math.isfinite(args.offset) and math.isfinite(args.omega)):
        print("simulate.py: error: --amplitude and --omega: expected a positive angle [deg] and rate [rad/s]",
              file=sys.stderr)
        return 2
    model = load_model(args.model, args.builtin_fluid)
    gait = Sculling(math.radians(args.amplitude), math.radians(args.offset), args.omega)
    V, cycles, converged = run(model, gait, args.rtol)
    L = float(model.numeric("arm_length_m").data[0])
    print(json.dumps({"V_over_L": V / L, "V": V, "cycles": cycles, "converged": converged, "period_s": gait.period,
                      "steps_per_cycle": STEPS_PER_CYCLE, "fluid": f"mujoco-{args.builtin_fluid}" if args.builtin_fluid else "table",
                      "amplitude_deg": args.amplitude, "offset_deg": args.offset, "omega_rad_s": args.omega}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
