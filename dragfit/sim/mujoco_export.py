"""The two-arm swimmer as a MuJoCo model (MJCF) with the coefficient table's drag, ``dragfit export mujoco``.

``swimmer.xml`` holds the swimmer of docs/model.md section 5 (:mod:`dragfit.sim.model`): the main body
(a box with its mass and planar inertia m (a^2 + b^2) / 12) on three planar joints (slides x, y
and a hinge about z: world coordinates of its centre and its heading), and each arm a chain of n
hinges about z with one body per segment: a capsule of the segment's length and centre diameter
for display, and an explicit inertial, mass rho pi d^2 l / 4, planar inertia m (3 (d/2)^2 + l^2) / 12
(a solid cylinder's, as dragfit's). The hinge axes are -z for the left arm and +z for the right,
so every joint angle is dragfit's outward-positive phi. Gravity, contacts and MuJoCo's fluid model
are off; every body's ``user`` data is (lambda_T, lambda_N) [kg/m] of the table (0.19 on the main
body, Section V), which ``simulate.py`` (:mod:`dragfit.sim.mujoco_simulate`, copied beside it)
applies through ``mjcb_passive``.
"""

from __future__ import annotations

from pathlib import Path

from dragfit.atomic import atomic_write
from dragfit.coefficients.table import BODY_LAMBDA
from dragfit.geometry import ArmParameters
from dragfit.sim.model import SwimmerParameters, body_masses, segment_diameters

MODEL = "swimmer.xml"
SCRIPT = "simulate.py"


def _f(x: float) -> str:
    return f"{float(x):.12g}"


def arm_xml(params: SwimmerParameters, arm: int, lambda_T, lambda_N, indent: str) -> str:
    """Return the nested ``<body>`` chain of one arm (segments base to tip)."""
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
            f'{pad}<body name="{name}" pos="{pos}"{euler} user="{_f(lambda_T[i])} {_f(lambda_N[i])}">\n'
            f'{pad}  <joint name="arm{arm}_phi{i + 1:02d}" type="hinge" axis="{axis}"/>\n'
            f'{pad}  <geom type="capsule" fromto="0 0 0 {_f(l)} 0 0" size="{_f(d[i] / 2)}" rgba="0.85 0.45 0.35 1"/>\n'
            f'{pad}  <inertial pos="{_f(l / 2)} 0 0" mass="{_f(mass[i])}" '
            f'diaginertia="{_f(I_axis)} {_f(I_perp)} {_f(I_perp)}"/>\n')
        closing.append(f"{pad}</body>\n")
    return "".join(opening) + "".join(reversed(closing))


def swimmer_mjcf(table, params: SwimmerParameters | None = None) -> str:
    """Return the MJCF text of the swimmer with the drag coefficients of ``table`` (a CoefficientTable)."""
    # the swimmer of `dragfit simulate` (docs/model.md section 5), with the table's number of segments
    params = params or SwimmerParameters(arm=ArmParameters(n_segments=len(table.lambda_N)))
    mass, inertia = body_masses(params)
    a, b, c = params.body_length, params.body_width, params.body_height
    # the box's own inertia about z is the planar one of dragfit.sim.model; x and y complete the box
    I_body = (mass[0] * (b**2 + c**2) / 12.0, mass[0] * (a**2 + c**2) / 12.0, inertia[0])
    arms = "".join(arm_xml(params, k, table.lambda_T, table.lambda_N, "      ") for k in range(params.n_arms))
    return f"""<!-- dragfit two-arm swimmer (docs/model.md section 5); drag table: {getattr(table, "name", "table")} -->
<mujoco model="dragfit-swimmer">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option timestep="0.001" gravity="0 0 0" density="0" viscosity="0">
    <flag contact="disable"/>
  </option>
  <size nuser_body="2"/>
  <custom>
    <numeric name="arm_length_m" data="{_f(params.L)}"/>
  </custom>
  <worldbody>
    <body name="body" user="{_f(getattr(table, "body_lambda_T", BODY_LAMBDA))} {_f(getattr(table, "body_lambda_N", BODY_LAMBDA))}">
      <joint name="x" type="slide" axis="1 0 0"/>
      <joint name="y" type="slide" axis="0 1 0"/>
      <joint name="yaw" type="hinge" axis="0 0 1"/>
      <geom type="box" size="{_f(a / 2)} {_f(b / 2)} {_f(c / 2)}" rgba="0.3 0.4 0.6 1"/>
      <inertial pos="0 0 0" mass="{_f(mass[0])}" diaginertia="{' '.join(_f(v) for v in I_body)}"/>
{arms}    </body>
  </worldbody>
</mujoco>
"""


def export_mujoco(table, out_dir, params: SwimmerParameters | None = None) -> dict[str, Path]:
    """Write ``swimmer.xml`` and ``simulate.py`` into ``out_dir``; return ``{kind: path}``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    with atomic_write(out_dir / MODEL) as handle:
        handle.write(swimmer_mjcf(table, params))
    with atomic_write(out_dir / SCRIPT) as handle:
        # the script's source, not an import of it: exporting needs no mujoco
        handle.write(Path(__file__).with_name("mujoco_simulate.py").read_text(encoding="utf-8"))
    (out_dir / SCRIPT).chmod(0o755)
    return {"mjcf": out_dir / MODEL, "script": out_dir / SCRIPT}
