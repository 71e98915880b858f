"""One arm of a coefficient table for PyElastica, ``dragfit export elastica`` (issue 23).

Writes into a folder:

``table.json``
    the coefficient table (``dragfit.coefficients/1``, docs/coefficients.md);
``arm_forcing.py``
    a thin module a PyElastica script imports: ``TABLE`` (table.json) and dragfit's forcing
    :class:`~dragfit.sim.rod_forcing.TableForcing`, the base drive
    :class:`~dragfit.sim.rod_forcing.PrescribedBaseRotation` and
    :func:`~dragfit.sim.rod_forcing.lump_added_mass`. The law itself stays in dragfit (one
    definition, the one ``dragfit validate`` uses), so the folder needs dragfit and pyelastica
    installed (``pip install 'dragfit[elastica]'``), not the source tree;
``sculling_arm.py``
    the example (:mod:`dragfit.sim.sculling_arm`, copied): one arm, its base driven through
    eq. (3), tethered, printing one JSON object;
``README.md``
    what is there, how to run it and what the forcing does not include.

Exporting needs no pyelastica.
"""

from __future__ import annotations

from pathlib import Path

from dragfit.atomic import atomic_write
from dragfit.coefficients import write_table

TABLE = "table.json"
MODULE = "arm_forcing.py"
SCRIPT = "sculling_arm.py"
README = "README.md"


def module_text(table) -> str:
    """Return the source of ``arm_forcing.py`` for ``table``."""
    return f'''"""PyElastica forcing with dragfit's table {table.name!r} (written by dragfit export elastica).

    import elastica as ea
    from arm_forcing import TABLE, TableForcing, PrescribedBaseRotation, lump_added_mass

    rod = ea.CosseratRod.straight_rod(...)   # length sum(l_i) = {float(table.segments["l"].sum()):.6g} m, base at node 0
    simulator.add_forcing_to(rod).using(TableForcing, table=TABLE)          # law (1) per segment
    simulator.constrain(rod).using(PrescribedBaseRotation, constrained_position_idx=(0,),
                                   constrained_director_idx=(0,), motion=motion)  # a dragfit motion
    lump_added_mass(rod, TABLE)   # optional, before finalize(): the table's added mass as node mass

TABLE is table.json beside this file: {table.n_segments} segments, lambda_N, lambda_T [kg/m] per segment
(docs/coefficients.md). TableForcing gives element e of segment i the fraction l_e / l_i of the
segment's law (1) force, evaluated at the segment's centre (velocity="segment", the default: the
rigid chain the table was identified on) or at each element (velocity="element"); the rod's
segment ends must fall on nodes (e.g. a multiple of {table.n_segments} equal elements). The formulas
live in dragfit (dragfit.sim.rod_forcing, docs/elsewhere.md); this file only names them.
"""

from pathlib import Path

from dragfit.coefficients import read_table
from dragfit.sim.rod_forcing import PrescribedBaseRotation, TableForcing, lump_added_mass

TABLE = read_table(Path(__file__).with_name("{TABLE}"))

__all__ = ["TABLE", "PrescribedBaseRotation", "TableForcing", "lump_added_mass"]
'''


def readme_text(table) -> str:
    """Return the folder's README.md for ``table``."""
    return f"""# PyElastica with the dragfit table `{table.name}`

Written by `dragfit export elastica`. Needs `pip install 'dragfit[elastica]'` (dragfit and
pyelastica 1.0).

- `table.json`: the coefficient table, {table.n_segments} segments, λ_N and λ_T in kg/m per segment.
- `arm_forcing.py`: import `TABLE`, `TableForcing`, `PrescribedBaseRotation`, `lump_added_mass`
  into your own PyElastica script (its docstring shows the four lines).
- `sculling_arm.py`: the example. One arm, straight along +x, its base turned about +z through the
  sculling stroke of eq. (3) (the motion of `dragfit cfd setup --motion sculling`), tethered:

  ```bash
  python3 sculling_arm.py                         # the rigid arm (E = 30 GPa): law (1) of the table
  python3 sculling_arm.py --youngs-modulus 3e6    # a soft arm
  ```

  It prints one JSON object: `cycle_mean_base_force_N` [F_x, F_y] and per segment, `thrust_N` at
  `--offset` (either arm's forward thrust, -cos(ψ + A) F_x - sin(ψ + A) F_y), `base_power_W`,
  `max_tip_deflection_over_L`, `max_bend_deg`, over the cycles after the first.

The force on element e of segment i is l_e / l_i times law (1) of segment i, -λ_T v_T |v_T| along
the tangent and -λ_N |v_⊥| v_⊥ against the velocity's part across the arm, v_⊥, at the
segment's centre velocity (the rigid chain the coefficients were identified on; `--velocity
element` evaluates it at every element instead). `--law NAME` runs another model the table carries
instead (e.g. its best, with a memory of the water each segment set moving; docs/elsewhere.md).
What it does not include: the coefficients come from CFD of a rigid arm turning about its base, so
the flow around a bending arm is not in them beyond what a model's memory carries; added mass enters as
mass of the rod (`--added-mass`), exact across the arm, not as a force (explicit added-mass forces
are unstable once they exceed the rod's mass); no internal damping of the rod. See the dragfit
documentation, docs/elsewhere.md.
"""


def export_elastica(table, out_dir) -> dict[str, Path]:
    """Write table.json, arm_forcing.py, sculling_arm.py and README.md into ``out_dir``; return ``{kind: path}``."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    write_table(table, out_dir / TABLE)
    with atomic_write(out_dir / MODULE) as handle:
        handle.write(module_text(table))
    with atomic_write(out_dir / SCRIPT, executable=True) as handle:
        # the example's source, not an import of it: the folder is self-describing
        handle.write(Path(__file__).with_name("sculling_arm.py").read_text(encoding="utf-8"))
    with atomic_write(out_dir / README) as handle:
        handle.write(readme_text(table))
    return {"table": out_dir / TABLE, "module": out_dir / MODULE, "script": out_dir / SCRIPT,
            "readme": out_dir / README}
