"""The two-arm swimmer as a MuJoCo model (MJCF) with a force-law model, ``dragfit export mujoco``.

``swimmer.xml`` holds the swimmer of docs/model.md section 5 (:mod:`dragfit.sim.model`): the main body
(a box with its mass and planar inertia m (a^2 + b^2) / 12) on three planar joints (slides x, y
and a hinge about z: world coordinates of its centre and its heading), and each arm a chain of n
hinges about z with one body per segment: a capsule of the segment's length and centre diameter
for display, and an explicit inertial, mass rho pi d^2 l / 4, planar inertia m (3 (d/2)^2 + l^2) / 12
(a solid cylinder's, as dragfit's). The hinge axes are -z for the left arm and +z for the right,
so every joint angle is dragfit's outward-positive phi. Gravity, contacts and MuJoCo's fluid model
are off; every body's ``user`` data is its row of the model's laws (``USER`` of
:mod:`dragfit.sim.mujoco_simulate`: the drag columns of :data:`dragfit.laws.formulas.ROW`, the
memory's state columns times its relaxation length L = a r + b l and the (a, b) that form L from
the centre's distance r from its arm's base and its stroke l, r itself, the added mass), which
``simulate.py`` (copied beside it, with the formulas as ``dragfit_formulas.py`` and the stroke as
``dragfit_stroke.py``) applies through ``mjcb_passive`` and its mass matrix. Every model dragfit
simulates can be exported (each is such a row per body).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from dragfit.atomic import atomic_write
from dragfit.errors import InputError
from dragfit.geometry import ArmParameters
from dragfit.laws import formulas
from dragfit.laws.formulas import ROW, STATE
from dragfit.sim.forces import arm_radii
from dragfit.sim.gaits import FIG9
from dragfit.sim.integrate import cycle_shape
from dragfit.sim.model import SwimmerParameters, body_masses, segment_diameters

MODEL = "swimmer.xml"
SCRIPT = "simulate.py"
#: The modules copied beside the script, by the name it imports them under.
MODULES = {"dragfit_formulas.py": formulas.__file__, "dragfit_stroke.py": Path(__file__).parents[1] / "stroke.py"}
#: A body's user data, as the script reads it (its ``USER``).
USER = (*ROW[:5], *(f"{c}_L" for c in STATE), "length_radius", "length_stroke", "radius_m", "m_T", "m_N", "J")


def body_user(model, params: SwimmerParameters):
    """Return the user data (n_body, len(USER)) of the swimmer's model (a FluidModel on its bodies)."""
    n = model.n
    rows = model.rows(np.zeros(n), np.zeros(n))
    memory = model.memory_law
    state, fractions = np.zeros((n, len(STATE))), np.zeros((n, 2))
    if memory is not None:
        a, b = (np.asarray(x, dtype=float) for x in memory.relaxation())
        use = np.isfinite(a) & np.isfinite(b) & ((a > 0) | (b > 0))     # the bodies with memory
        fractions = np.where(use[:, None], np.column_stack([a, b]), 0.0)
        for column, values in memory.state_coefficients().items():
            state[:, STATE.index(column)] = np.where(use, values, 0.0)
    radius = arm_radii(params)
    mass = model.added_mass
    added = np.zeros((n, 3)) if mass is None else np.column_stack([mass.m_T, mass.m_N, mass.J])
    user = np.column_stack([rows[:, :5], state, fractions, radius, added])
    if not np.all(np.isfinite(user)):
        raise InputError(f"model {model.name!r}: a law parameter is not finite; MuJoCo's user data must be")
    return user


def _f(x: float) -> str:
    return f"{float(x):.12g}"


def _user(values) -> str:
    # 17 significant digits: the MJCF parser reads back the very doubles (the laws' parameters exactly)
    return " ".join(f"{float(v):.17g}" for v in values)


def arm_xml(params: SwimmerParameters, arm: int, user, indent: str) -> str:
    """Return the nested ``<body>`` chain of one arm (segments base to tip); user : (n, len(USER)) its rows."""
    mount = params.mounts[arm]
    l = params.arm.segment_length
    d = segment_diameters(params.arm)
    mass = body_masses(params)[0][1:1 + params.n_segments]
    axis = "0 0 -1" if mount.sense == 1 else "0 0 1"
    opening, closing = [], []
    for i in range(params.n_segments):
        pad = indent + "  " * i
        pos = f"{_f(mount.anchor[0])} {_f(mount.anchor[1])} 0" if i == 0 else f"{_f(l)} 0 0"
        euler = f' euler="0 0 {_f(mount.rest_angle)}"' if i == 0 else ""
        I_axis = mass[i] * d[i] ** 2 / 8.0
        I_perp = mass[i] * (3.0 * (d[i] / 2.0) ** 2 + l**2) / 12.0
        name = f"arm{arm}_seg{i + 1:02d}"
        opening.append(
            f'{pad}<body name="{name}" pos="{pos}"{euler} user="{_user(user[i])}">\n'
            f'{pad}  <joint name="arm{arm}_phi{i + 1:02d}" type="hinge" axis="{axis}"/>\n'
            f'{pad}  <geom type="capsule" fromto="0 0 0 {_f(l)} 0 0" size="{_f(d[i] / 2)}" rgba="0.85 0.45 0.35 1"/>\n'
            f'{pad}  <inertial pos="{_f(l / 2)} 0 0" mass="{_f(mass[i])}" '
            f'diaginertia="{_f(I_axis)} {_f(I_perp)} {_f(I_perp)}"/>\n')
        closing.append(f"{pad}</body>\n")
    return "".join(opening) + "".join(reversed(closing))


def swimmer_mjcf(table, params: SwimmerParameters | None = None, *, law: str | None = None,
                 added_mass: str = "none", exponents=None, fluid=None) -> str:
    """Return the MJCF text of the swimmer with the model ``law`` of ``table`` (a CoefficientTable).

    law, added_mass, exponents, fluid : the model, as :func:`dragfit.sim.swim.resolve_fluid` (default
    the table's best; ``fluid`` a FluidModel on the swimmer's bodies, used as given). Every body's
    user data is its row of the model (:func:`body_user`).
    """
    from dragfit.sim.swim import resolve_fluid

    # the swimmer of `dragfit simulate` (docs/model.md section 5), with the table's number of segments
    params = params or SwimmerParameters(arm=ArmParameters(n_segments=len(table.lambda_N)))
    model, _ = resolve_fluid(params, table, fluid, added_mass=added_mass, law=law, exponents=exponents)
    # dragfit's automatic steps for this model on the paper's sculling stroke (a wake asks for more
    # than law (1)'s 140; for sculling they do not depend on A, psi or omega)
    steps = cycle_shape(params, [FIG9], model, None).steps_per_cycle
    user = body_user(model, params)
    n = params.n_segments
    mass, inertia = body_masses(params)
    a, b, c = params.body_length, params.body_width, params.body_height
    # the box's own inertia about z is the planar one of dragfit.sim.model; x and y complete the box
    I_body = (mass[0] * (b**2 + c**2) / 12.0, mass[0] * (a**2 + c**2) / 12.0, inertia[0])
    arms = "".join(arm_xml(params, k, user[1 + k * n:1 + (k + 1) * n], "      ") for k in range(params.n_arms))
    return f"""<!-- dragfit two-arm swimmer (docs/model.md section 5); table: {getattr(table, "name", "table")}, model: {model.name} -->
<mujoco model="dragfit-swimmer">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="0.001" gravity="0 0 0" density="0" viscosity="0">
    <flag contact="disable"/>
  </option>
  <size nuser_body="{len(USER)}"/>
  <custom>
    <numeric name="arm_length_m" data="{_f(params.L)}"/>
    <numeric name="steps_per_cycle" data="{steps}"/>
    <text name="law" data="{model.name}"/>
  </custom>
  <worldbody>
    <body name="body" user="{_user(user[0])}">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="y" type="slide" axis="0 1 0"/>
      <joint name="yaw" type="hinge" axis="0 0 1"/>
      <geom type="box" size="{_f(a / 2)} {_f(b / 2)} {_f(c / 2)}" rgba="0.3 0.4 0.6 1"/>
      <inertial pos="0 0 0" mass="{_f(mass[0])}" diaginertia="{' '.join(_f(v) for v in I_body)}"/>
{arms}    </body>
  </worldbody>
</mujoco>
"""


def export_mujoco(table, out_dir, params: SwimmerParameters | None = None, **model) -> dict[str, Path]:
    """Write ``swimmer.xml``, ``simulate.py`` and its two modules into ``out_dir``; return ``{kind: path}``.

    model : ``law``, ``added_mass``, ``exponents``, ``fluid`` of :func:`swimmer_mjcf`.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    text = swimmer_mjcf(table, params, **model)
    with atomic_write(out_dir / MODEL) as handle:
        handle.write(text)
    # the sources, not imports of them: exporting needs no mujoco, running needs no dragfit
    for name, source in {SCRIPT: Path(__file__).with_name("mujoco_simulate.py"), **MODULES}.items():
        with atomic_write(out_dir / name, executable=name == SCRIPT) as handle:
            handle.write(Path(source).read_text(encoding="utf-8"))
    return {"mjcf": out_dir / MODEL, "script": out_dir / SCRIPT,
            **{Path(name).stem: out_dir / name for name in MODULES}}
