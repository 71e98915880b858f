#!/usr/bin/env python3
"""Free swimming of the dragfit two-arm swimmer in MuJoCo, with the model's force laws.

``python3 simulate.py --amplitude DEG --offset DEG --omega RAD_S [--power-ratio R] [--json]`` next to
``swimmer.xml`` (written by ``dragfit export mujoco``) prints one JSON object with ``V_over_L``
[1/s]. Needs only numpy and mujoco; ``dragfit export mujoco`` copies this file into the export
folder unchanged, with dragfit's force-law formulas (``dragfit_formulas.py``, the file every
dragfit path evaluates its laws with) and its sculling stroke (``dragfit_stroke.py``).

The gait is prescribed exactly. The arm joints follow sculling (docs/model.md section 6: phi_1
from psi + A down to psi - A in T/(r + 1), back in r T/(r + 1), T = 2A (r + 1) / (r omega);
phi_i = 0 for i >= 2), set in ``qpos``/``qvel`` at every evaluation; only the body's planar
coordinates q_b = (x, y, yaw) are integrated, in the momentum formulation of ``dragfit simulate``:
the kinetic energy does not depend on q_b (the system's translations and rotations), so the
generalized momentum p_b = M_bb v_b + M_bj v_j obeys dp_b/dt = Q_b, the generalized fluid force
(``qfrc_passive`` of the bodies' forces, ``mj_applyFT``). M is MuJoCo's mass matrix
(``mj_fullM``) plus the model's added mass, m_N J_n^T J_n + m_T J_t^T J_t + J_a J_z^T J_z per body
(``mj_jacBodyCom``: the centre's Jacobian along the body's normal and tangent, its rotation's).
p_b is continuous through the joint rates' jumps at the stroke reversals, where v_b jumps.

The fluid (``mjcb_passive``): on every body with ``user`` data (the model's drag row, see
``USER``), at its centre of mass, with v the centre's velocity and t the body's x axis (a
segment's base-to-tip axis, the main body's forward axis), n = e_z x t, the force
F_T t + F_N n of ``dragfit_formulas.drag_force`` with the body's memory state u, whose rate is
``dragfit_formulas.state_rate`` (its state columns over the memory's relaxation length
L = a r + b 2A r, r the centre's distance from its arm's base, 2A r its stroke). RK4
(``dragfit_formulas.rk4``) with dragfit's automatic steps per period for the model on the gait
(:func:`model_steps`), the reversals on step boundaries, as dragfit's default. ``--builtin-fluid
inertia|ellipsoid`` instead switches on MuJoCo's own fluid model for comparison (:func:`load_model`).

Steady state: V_k = (x(kT) - x((k-1)T)) / T, from rest (zero momentum, still water) until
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

sys.path.insert(0, str(Path(__file__).resolve().parent))  # the formulas beside this script
import dragfit_formulas as formulas  # noqa: E402
import dragfit_stroke as stroke  # noqa: E402

STEPS_PER_CYCLE = 140  # law (1)'s default
MAX_CYCLES = 200
ATOL = 1e-9  # [m/s]
#: A body's user data: its drag columns (dragfit_formulas.ROW's first five), its memory's state
#: columns times the relaxation length L [-], the (a, b) of L = a r + b 2A r (0, 0: no memory),
#: the centre's distance r from its arm's base [m], then the added mass.
USER = (*formulas.ROW[:5], *(f"{c}_L" for c in formulas.STATE), "length_radius", "length_stroke", "radius_m",
        "m_T", "m_N", "J")


class Sculling:
    """phi_1(t) of docs/model.md section 6, piecewise linear; angles [rad], rates [rad/s], times [s]."""

    def __init__(self, amplitude: float, offset: float, omega: float, power_ratio: float = stroke.PAPER_POWER_RATIO):
        self.A, self.psi, self.omega, self.ratio = amplitude, offset, omega, power_ratio
        self.period = stroke.sculling_period(amplitude, omega, power_ratio)
        power_s, recovery_s = stroke.stroke_durations(self.period, power_ratio)
        # (duration, start angle, rate) of the power and the recovery stroke
        self.pieces = ((power_s, offset + amplitude, -power_ratio * omega), (recovery_s, offset - amplitude, omega))


class Fluid:
    """The model's per-body laws: drag rows, memory states and their rates, added mass."""

    def __init__(self, model, gait: Sculling, active: bool = True):
        self.model = model
        user = model.body_user[:, :len(USER)] * (1.0 if active else 0.0)
        self.bodies = np.flatnonzero(np.any(user[:, :2] > 0, axis=1))
        col = {name: user[self.bodies, k] for k, name in enumerate(USER)}
        length = col["length_radius"] * col["radius_m"] + col["length_stroke"] * 2.0 * gait.A * col["radius_m"]
        inv_length = np.where(length > 0, 1.0 / np.where(length > 0, length, 1.0), 0.0)
        state = user[self.bodies, 5:5 + len(formulas.STATE)] * inv_length[:, None]
        self.rows = np.column_stack([user[self.bodies, :5], state])
        self.added = np.column_stack([col["m_T"], col["m_N"], col["J"]])
        if not active:  # MuJoCo's own fluid instead: none of the model's bodies, no added mass
            self.bodies, self.rows, self.added = self.bodies[:0], self.rows[:0], self.added[:0]
        self.u = np.zeros(self.bodies.size)      # memory states [m/s], set by the integrator
        self.du = np.zeros(self.bodies.size)     # their rates [m/s^2], set by the callback
        self.power = 0.0                         # the fluid's power on the bodies, sum F . v [W], set by the callback


FLUID = None


def drag_callback(model, data):
    """Add the model's drag of every body with user data to ``qfrc_passive``; store the memory rates. [N]"""
    if FLUID is None or FLUID.model is not model:  # a model run() has not set up (e.g. mj_forward by hand)
        return
    vel = np.zeros(6)
    FLUID.power = 0.0
    for k, body in enumerate(FLUID.bodies):
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, body, vel, 0)
        v = vel[3:]  # linear velocity of the centre of mass, world axes [m/s]
        t = data.xmat[body].reshape(3, 3)[:, 0]
        n = np.array([-t[1], t[0], 0.0])
        p = FLUID.rows[k]
        v_t, v_n = v @ t, v @ n
        f_t, f_n = formulas.drag_force(v_t, v_n, FLUID.u[k], *p[:5])
        FLUID.du[k] = formulas.state_rate(v_t, v_n, FLUID.u[k], *p[5:])
        FLUID.power += f_t * v_t + f_n * v_n
        mujoco.mj_applyFT(model, data, f_t * t + f_n * n, np.zeros(3), data.xipos[body], body, data.qfrc_passive)


class Swimmer:
    """The model with the arm joints prescribed: joints 0-2 the body's x, y, yaw, the rest the arms'."""

    def __init__(self, model):
        self.m = model
        self.d = mujoco.MjData(model)
        self.nv = model.nv
        self.first = np.array([model.jnt_dofadr[model.joint(f"arm{a}_phi01").id]
                               for a in range(self.n_arms)])
        self.M = np.zeros((self.nv, self.nv))
        self.jacp, self.jacr = np.zeros((3, self.nv)), np.zeros((3, self.nv))

    @property
    def n_arms(self) -> int:
        return sum(1 for j in range(self.m.njnt) if self.m.joint(j).name.endswith("_phi01"))

    def joints(self, phi1: float, rate1: float):
        """Return (qpos, qvel) of the arm joints: phi_1 on every arm's first joint, the rest 0."""
        q, v = np.zeros(self.nv - 3), np.zeros(self.nv - 3)
        q[self.first - 3], v[self.first - 3] = phi1, rate1
        return q, v

    def mass_matrix(self, qb, qj):
        """Return M (nv, nv) at the configuration: MuJoCo's, plus the bodies' added mass. [kg, kg m, kg m^2]"""
        self.d.qpos[:3], self.d.qpos[3:] = qb, qj
        mujoco.mj_fwdPosition(self.m, self.d)
        if hasattr(self.d, "qM"):  # MuJoCo 3.x: mj_fullM(m, dst, qM); 4.x: mj_fullM(m, d, dst)
            mujoco.mj_fullM(self.m, self.M, self.d.qM)
        else:
            mujoco.mj_fullM(self.m, self.d, self.M)
        M = self.M.copy()
        for body, (m_T, m_N, J) in zip(FLUID.bodies, FLUID.added):
            if m_T == m_N == J == 0:
                continue
            mujoco.mj_jacBodyCom(self.m, self.d, self.jacp, self.jacr, body)
            t = self.d.xmat[body].reshape(3, 3)[:, 0]
            J_t, J_n = t @ self.jacp, np.array([-t[1], t[0], 0.0]) @ self.jacp
            M += m_T * np.outer(J_t, J_t) + m_N * np.outer(J_n, J_n) + J * np.outer(self.jacr[2], self.jacr[2])
        return M

    def rates(self, x, c, args, dxdt=None):
        """Return d(q_b, p_b, u)/dt at the fraction c of a step, written into ``dxdt`` if given; args =
        (stroke piece, its time at the step, h)."""
        (start, rate), tau, h = args
        qj, vj = self.joints(start + rate * (tau + c * h), rate)
        qb, pb, FLUID.u[:] = x[:3], x[3:6], x[6:]
        M = self.mass_matrix(qb, qj)
        vb = np.linalg.solve(M[:3, :3], pb - M[:3, 3:] @ vj)
        self.d.qvel[:3], self.d.qvel[3:] = vb, vj
        mujoco.mj_fwdVelocity(self.m, self.d)
        rate = np.concatenate([vb, self.d.qfrc_passive[:3], FLUID.du])
        if dxdt is None:
            return rate
        dxdt[:] = rate
        return dxdt


def run(model, gait: Sculling, rtol: float = 1e-6, steps: int = STEPS_PER_CYCLE, builtin: bool = False,
        trace=None, cycles: int | None = None):
    """Return ``(V [m/s], cycles, converged)`` of the free swimmer from rest (zero momentum, still water).

    builtin : MuJoCo's own fluid model is on (:func:`load_model`), the model's laws off.
    trace : a list, or None: given, each step appends (its start time [s], the fluid's power on the
        bodies there [W]); cycles : run exactly this many periods (no steady-state test).
    """
    global FLUID
    FLUID = Fluid(model, gait, active=not builtin)
    sw = Swimmer(model)
    step = formulas.rk4(sw.rates)
    x = np.zeros(6 + FLUID.bodies.size)
    k, y = np.zeros(x.size), np.zeros(x.size)
    x_ends, V, t = [0.0], [], 0.0
    for _ in range(cycles or MAX_CYCLES):
        for duration, start, rate in gait.pieces:
            n = round(steps * duration / gait.period)
            h = duration / n
            for j in range(n):
                if trace is not None:
                    sw.rates(x, 0.0, ((start, rate), j * h, h))
                    trace.append((t + j * h, FLUID.power))
                x = step(x, h, ((start, rate), j * h, h), k, y, np.zeros(x.size))
            t += duration
        x_ends.append(x[0])
        V.append((x_ends[-1] - x_ends[-2]) / gait.period)
        if cycles is None and len(V) >= 2 and abs(V[-1] - V[-2]) <= rtol * abs(V[-1]) + ATOL:
            return V[-1], len(V), True
    return V[-1], len(V), cycles is not None


WATER = (1000.0, 1.0e-3)  # density [kg/m^3], dynamic viscosity [Pa s]


def load_model(path, builtin_fluid: str | None = None):
    """Return the MjModel with the table's drag through ``mjcb_passive``, or MuJoCo's own fluid model.

    builtin_fluid : None (the table, the reference), ``"inertia"`` (MuJoCo's inertia-box model in
        water) or ``"ellipsoid"`` (its ellipsoid model, blunt and slender drag coefficients of every
        geom fitted to the table's lambda_N and lambda_T, no lift, angular drag or viscosity).
    """
    mujoco.set_mjcb_passive(None)  # compiling runs the forward dynamics: no callback of an earlier model then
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
        user = dict(zip(USER, map(float, body.get("user").split())))
        lam_T, lam_N = user["lambda_T"], user["lambda_N"]
        geom = body.find("geom")
        size = [float(v) for v in geom.get("size").split()]
        if geom.get("type") == "capsule":  # along x from its fromto: semi-axes (l/2 + r, r, r)
            a = [float(v) for v in geom.get("fromto").split()]
            semi = (math.dist(a[:3], a[3:]) / 2 + size[0], size[0], size[0])
        else:  # the main body's box
            semi = tuple(size)
        blunt, slender = ellipsoid_coefficients(semi, lam_T, lam_N)
        geom.set("fluidshape", "ellipsoid")
        geom.set("fluidcoef", f"{blunt:.17g} {slender:.17g} 0 0 0")  # every digit: the fit is exact
    return ET.tostring(root, encoding="unicode")


def _rate(text: str) -> tuple[float, bool]:
    """Return ``(rate [rad/s], bare)`` of an angular speed: a bare number in rad/s (``bare`` True), or
    with a unit, 40deg/s or 0.7rad/s. ValueError for anything else."""
    for unit, factor in (("deg/s", math.pi / 180.0), ("rad/s", 1.0)):
        if text.strip().endswith(unit):
            return float(text.strip()[:-len(unit)]) * factor, False
    return float(text), True


#: dragfit's automatic steps: AUTO_STEPS per period, or more where a memory's stiffness times the step
#: would exceed AUTO_RELAXATION_STEP (dragfit.sim.integrate), rounded up to a multiple of r + 1.
AUTO_STEPS, AUTO_RELAXATION_STEP = 140, 0.2


def model_steps(model, gait: Sculling) -> int:
    """Return the RK4 steps per period dragfit takes for ``model`` on ``gait`` (its automatic rule).

    The memory's stiffness is bounded as dragfit bounds it for its automatic steps, (2 drive + decay_N
    + decay_V) |v| with |v| the largest shape speed of the body, power_ratio omega r on a sculling arm
    (r its distance from the arm's base).
    """
    fluid = Fluid(model, gait)
    col = {name: fluid.rows[:, k] for k, name in enumerate(formulas.ROW)}
    radius = model.body_user[fluid.bodies, USER.index("radius_m")]
    speed = gait.ratio * gait.omega * radius
    stiffness = (2.0 * col["drive"] + col["decay_N"] + col["decay_V"]) * speed
    need = math.ceil(float(np.max(stiffness, initial=0.0)) * gait.period / AUTO_RELAXATION_STEP)
    multiple = int(round(gait.ratio + 1.0)) if abs(gait.ratio + 1.0 - round(gait.ratio + 1.0)) < 1e-9 else 1
    return max(AUTO_STEPS, -(-need // multiple) * multiple)


def model_law(path) -> str | None:
    """Return the name of the force-law model the MJCF carries (its ``<custom><text name="law">``)."""
    text = ET.parse(path).getroot().find("custom/text[@name='law']")
    return None if text is None else text.get("data")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--amplitude", type=float, required=True, metavar="DEG", help="sculling amplitude A [deg]")
    p.add_argument("--offset", type=float, required=True, metavar="DEG", help="sculling offset psi [deg]")
    p.add_argument("--omega", required=True, metavar="RAD_S",
                   help="recovery-stroke speed [rad/s], as dragfit reads it, or with a unit: 40deg/s, 0.7rad/s")
    p.add_argument("--power-ratio", type=float, default=stroke.PAPER_POWER_RATIO, metavar="R",
                   help="the power stroke's rate over the recovery's [-] (default 6, eq. 3)")
    p.add_argument("--model", default=str(Path(__file__).with_name("swimmer.xml")), help="the MJCF file")
    p.add_argument("--rtol", type=float, default=1e-6, help="steady-state tolerance on V_k (default 1e-6)")
    p.add_argument("--steps", type=int, metavar="N",
                   help="RK4 steps per period (default: dragfit's automatic steps for the exported model on this gait)")
    p.add_argument("--builtin-fluid", choices=("inertia", "ellipsoid"),
                   help="MuJoCo's own fluid model instead of the table: inertia (boxes from the bodies' "
                        "inertia, water) or ellipsoid (fitted to the table's lambdas)")
    p.add_argument("--json", action="store_true", help="print one JSON object (the default output too)")
    args = p.parse_args(argv)
    try:
        args.omega, bare = _rate(args.omega)
    except ValueError:
        print(f"simulate.py: error: --omega {args.omega!r}: expected a rate such as 0.7, 0.7rad/s or 40deg/s",
              file=sys.stderr)
        return 2
    if not (args.amplitude > 0 and args.omega > 0 and math.isfinite(args.offset) and math.isfinite(args.omega)
            and args.power_ratio >= 1):
        print("simulate.py: error: --amplitude and --omega: expected a positive angle [deg] and rate [rad/s]; "
              "--power-ratio: expected at least 1", file=sys.stderr)
        return 2
    if args.steps is not None and args.steps < 7:
        print("simulate.py: error: --steps: expected at least 7", file=sys.stderr)
        return 2
    note = stroke.likely_degrees_note("--omega", f"{args.omega:g}", args.omega) if bare else None
    if note:  # as dragfit simulate warns
        print(f"simulate.py: warning: {note}", file=sys.stderr)
    model = load_model(args.model, args.builtin_fluid)
    gait = Sculling(math.radians(args.amplitude), math.radians(args.offset), args.omega, args.power_ratio)
    steps = args.steps or model_steps(model, gait)
    V, cycles, converged = run(model, gait, args.rtol, steps, builtin=bool(args.builtin_fluid))
    L = float(model.numeric("arm_length_m").data[0])
    print(json.dumps({"V_over_L": V / L, "V": V, "cycles": cycles, "converged": converged, "period_s": gait.period,
                      "steps_per_cycle": steps,
                      "fluid": f"mujoco-{args.builtin_fluid}" if args.builtin_fluid else "table",
                      "law": None if args.builtin_fluid else model_law(args.model),
                      "amplitude_deg": args.amplitude, "offset_deg": args.offset, "omega_rad_s": args.omega}))
    return 0


if __name__ == "__main__":
    sys.exit(main())
