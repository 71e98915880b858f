"""``dragfit demo``: the whole pipeline on the bundled CFD data, into one report folder (issue 7).

meshes -> the forces of every bundled case (:mod:`dragfit.cfd_data`, or the raw case folders of
a ``--cfd-data`` folder, ingested) -> identify -> validate -> simulate (Fig. 9, the Fig. 10 and
11 sweeps, the tethered offsets of Fig. 14) -> ``report.md`` with every figure, the coefficient
table in all formats, and a summary of the paper's findings (docs/model.md section 7), each
marked reproduced or not with the numbers. No network, no OpenFOAM and no source checkout needed.
"""

from __future__ import annotations

import dataclasses
import json
import math
import time
import warnings
from pathlib import Path

import numpy as np

from dragfit import cfd_data
from dragfit.atomic import atomic_folder, atomic_write
from dragfit.cfd import UnmappedZoneWarning, ingest, write_forces
from dragfit.cfd.case_manifest import MANIFEST, read_case_manifest
from dragfit.coefficients import best_model, strip_theory_table, table_models
from dragfit.errors import ParameterError
from dragfit.markdown import pipe_table
from dragfit.outputs import check_folder_target, check_replace_folder
from dragfit.identify.bundle import (CONVERGENCE, SCULLING_LEVELS, bundled_arm, carry_and_choose, motion_kind,
                                     table_cases, wake_cases)
from dragfit.identify.figures import figure_facts
from dragfit.identify.uncertainty import discretisation_errors
from dragfit.identify.wake import band_tables
from dragfit.validate import like_for_like
from dragfit.validate.cfd_band import describe, level_bands, read_sculling_band
from dragfit.validate.findings import score
from dragfit.validate.held_out import PROTOCOL_RUNS, held_out_study, other_arm_table
from dragfit.validate.held_out import markdown as held_out_markdown
from dragfit.validate.metrics import peak_cell
from dragfit.validate.report import MODEL_NAMES, TANGENTIAL_NAMES, caption, pair_markdown, plot_water_velocity
from dragfit.validate.sculling import OFFSETS_DEG
from dragfit.validate.speed import speed_interval

#: The command named in a report folder's marker: only an earlier report is replaced.
DEMO = "dragfit demo"
#: Impulsive cases at further rates, beside the bundled ones: used by the speed-exponent fit only.
RATES = "rates"
#: Oscillations at large Keulegan-Carpenter numbers: their Morison fit is reported, not in the table.
HIGH_KC = "high-kc"
#: The two-arm rig (cfd setup --arms 2): validated beside the isolated sculling cases, not in the table.
TWO_ARM = "two-arm"
#: Runs no fit has seen (docs/force-model-protocol.md section 5): predicted by the models trained on the top
#: level's sculling runs, beside law (1) and law (1) + added mass; in no table and no validation.
HELD_OUT = "held-out"
#: Other variants of the arm (no suckers, a mesh without prism layers), each with its own impulsive
#: run: law (1) against the sculling CFD like for like (:mod:`dragfit.validate.like_for_like`).
PLAIN_ARM = "plain-arm"
#: The sculling arm towed through the water (cfd setup --tow, docs/cfd.md "Towed cases"): T(U) and
#: the self-propulsion speed against every model (:mod:`dragfit.validate.towed`); in no table and no
#: fit, held out for every model (docs/force-model-protocol.md section 5).
TOWED = "towed"
#: The folders of cases the demo reads: the top level (the table's cases and the sculling runs), then
#: :data:`RATES`, :data:`HIGH_KC`, :data:`TWO_ARM`, :data:`HELD_OUT`, :data:`PLAIN_ARM` and :data:`TOWED`
#: (optional: a folder without cases is none).
GROUPS = ("", RATES, HIGH_KC, TWO_ARM, HELD_OUT, PLAIN_ARM, TOWED)


def find_cases(cfd_dir) -> list[Path]:
    """Return the case folders of ``cfd_dir`` (those holding a case manifest), sorted by name."""
    cfd_dir = Path(cfd_dir)
    cases = sorted(p.parent for p in cfd_dir.glob(f"*/{MANIFEST}"))
    if not cases:
        raise ParameterError("cfd_dir", f" {cfd_dir}: no CFD case folders (with {MANIFEST}) found; expected a "
                             "folder of case folders as 'dragfit cfd collect' writes them (a source checkout's "
                             "cfd_data/)")
    return cases


def load_manifests(cfd_dir, group: str) -> list[dict]:
    """Return the case manifests of one folder of :data:`GROUPS`, in the order :func:`load_cases` gives its cases."""
    if cfd_dir is None:
        return [cfd_data.manifest(name) for name in cfd_data.names(group)]
    return [read_case_manifest(f / MANIFEST) for f in _group_folders(Path(cfd_dir), group)]


def group_names(cfd_dir, group: str) -> list[str]:
    """Return the folder names of one folder of :data:`GROUPS`, in the order :func:`load_cases` gives its cases."""
    if cfd_dir is None:
        return [name.rsplit("/", 1)[-1] for name in cfd_data.names(group)]
    return [f.name for f in _group_folders(Path(cfd_dir), group)]


def load_levels(cfd_dir=None, note=print) -> list:
    """Return the forces datasets of the sculling series' other levels (:data:`SCULLING_LEVELS`; those present)."""
    if cfd_dir is None:
        return [cfd_data.load(name) for name in SCULLING_LEVELS if name in cfd_data.names()]
    return [_ingest(Path(cfd_dir) / name, note) for name in SCULLING_LEVELS if (Path(cfd_dir) / name / MANIFEST).is_file()]


def _group_folders(root: Path, group: str) -> list[Path]:
    """Return the case folders of one folder of :data:`GROUPS` under ``root`` (the top level must have some)."""
    return find_cases(root / group) if not group or list((root / group).glob(f"*/{MANIFEST}")) else []


def load_cases(cfd_dir=None, note=print) -> tuple[dict[str, list], dict | None]:
    """Return the forces datasets of each folder of :data:`GROUPS`, and the mesh errors of their level.

    cfd_dir : a folder of raw case folders (``dragfit cfd collect``'s layout, such as a checkout's
        ``cfd_data/``), each ingested here; None: the bundled data, :mod:`dragfit.cfd_data`.
    note : called with each warning of an ingest (a zone mapped to no segment).
    The mesh errors are the ``shipped`` block of ``convergence/convergence.json`` beside the cases
    (:func:`~dragfit.identify.uncertainty.discretisation_errors`), None without one.
    """
    if cfd_dir is None:
        groups = {group: [cfd_data.load(name) for name in cfd_data.names(group)] for group in GROUPS}
        disc = discretisation_errors(cfd_data.analysis(CONVERGENCE.as_posix()))
        return groups, {**disc, "source": f"cfd_data/{CONVERGENCE.as_posix()}"}  # the file it is a copy of
    root = Path(cfd_dir)
    groups = {}
    for group in GROUPS:
        groups[group] = [_ingest(folder, note) for folder in _group_folders(root, group)]
    series = root / CONVERGENCE
    return groups, discretisation_errors(series) if series.is_file() else None


#: The sculling series' analysis beside the cases: the sculling CFD's own band (docs/held-out.md section 6).
SCULLING_SERIES = "convergence/sculling.json"


def load_sculling_band(cfd_dir=None) -> dict | None:
    """Return the sculling CFD's band (:func:`~dragfit.validate.cfd_band.sculling_band`) of the bundled data
    or of ``cfd_dir``'s :data:`SCULLING_SERIES`, None where the series has not been run."""
    path = cfd_data.ROOT / SCULLING_SERIES if cfd_dir is None else Path(cfd_dir) / SCULLING_SERIES
    if not path.is_file():
        return None
    return read_sculling_band(path, f"cfd_data/{SCULLING_SERIES}")


def load_level_bands(cfd_dir=None) -> dict:
    """Return the sculling CFD's band at every level of its series (:func:`~dragfit.validate.cfd_band.level_bands`),
    keyed by the resolution a run records; empty where the series has not been run."""
    path = cfd_data.ROOT / SCULLING_SERIES if cfd_dir is None else Path(cfd_dir) / SCULLING_SERIES
    if not path.is_file():
        return {}
    return level_bands(json.loads(path.read_text(encoding="utf-8")), f"cfd_data/{SCULLING_SERIES}")


def _ingest(folder: Path, note):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", UnmappedZoneWarning)
        ds = ingest([folder])
    for warning in caught:  # a zone of no segment: expected of some layouts, said once per case
        note(f"note: {warning.message}")
    return ds


def run_demo(out_dir, cfd_dir=None, progress=print) -> dict:
    """Run the pipeline and write the report folder ``out_dir``; return the summary (JSON-ready).

    cfd_dir : a folder of raw CFD case folders (see :func:`load_cases`); None: the bundled data.
    """
    start = time.perf_counter()
    final = Path(out_dir)
    inputs = [] if cfd_dir is None else [Path(cfd_dir)]
    check_demo_target(final, inputs)
    step = _stepper(progress, start)
    groups, discretisation = load_cases(cfd_dir, step)
    band = load_sculling_band(cfd_dir)
    held = {"runs": {f"{group}/{name}": ds for group in PROTOCOL_RUNS
                     for name, ds in zip(group_names(cfd_dir, group), groups[group])},
            "levels": load_levels(cfd_dir, step), "bands": load_level_bands(cfd_dir)}
    counts = ", ".join(f"{len(groups[g])} in {g or 'the top level'}" for g in GROUPS)
    step(f"CFD cases: {counts} ({'bundled' if cfd_dir is None else f'ingested from {cfd_dir}'})")
    # the report is built in a sibling folder and moved into place at the end: a failed run
    # leaves no half-written report behind, and an earlier report stands until the new one does
    with atomic_folder(final, "out_dir", DEMO, inputs) as out:
        variants = [(ds, m) for group in ("", PLAIN_ARM)
                    for ds, m in zip(groups[group], load_manifests(cfd_dir, group))]
        summary = _run(out, groups, discretisation, start, step, band, variants, held)
    step(f"done -> {final / 'report.md'}")
    return summary


def _stepper(progress, start: float):
    """Return ``step(text)``: ``progress`` of a line with the time since ``start``."""
    def step(text: str) -> None:
        progress(f"dragfit demo [{time.perf_counter() - start:5.1f} s] {text}")
    return step


def check_demo_target(out_dir: Path, inputs) -> None:
    """Raise InputError unless the report folder ``out_dir`` may be (re)written: new, empty, or an
    earlier report dragfit wrote and no one changed, not holding any of the folders ``inputs``."""
    check_folder_target("out_dir", out_dir)
    check_replace_folder("out_dir", out_dir, inputs, DEMO)


def _run(out: Path, groups: dict, discretisation, start: float, step, band=None, variants=(), held=None) -> dict:
    from dragfit.coefficients import write_csv, write_netcdf, write_table
    from dragfit.geometry import CONFIGURATIONS, build_arm
    from dragfit.geometry.export import export_arm
    from dragfit.identify import identify
    from dragfit.identify.figures import write_figures
    from dragfit.validate import validate
    from dragfit.validate.findings import (identification_findings, sculling_findings, swimming_findings,
                                           two_arm_findings)
    from dragfit.validate.html import write_html
    from dragfit.validate.report import plot_pair, plot_towed, write_report

    figures = out / "figures"

    step("meshes")
    for configuration in CONFIGURATIONS:
        export_arm(build_arm(configuration), out / "meshes", formats=("stl", "vtu"))

    datasets = groups[""]
    for ds in datasets:
        write_forces(ds, out / "forces" / f"{ds.attrs['case']}.nc")

    # impulsive cases give law (1), an oscillation the added mass; sculling cases only validate
    identified = table_cases(datasets)
    kinds = [motion_kind(ds) for ds in identified]
    step(f"identify ({len(identified)} of the {len(datasets)} cases: {kinds.count('impulsive')} impulsive for law (1)"
         + (f", {kinds.count('oscillation')} oscillation for the added mass" if "oscillation" in kinds else "")
         + "; the sculling cases validate)")
    ident = identify(identified, inputs=[{"path": str(p), "sha256": s, "case": c} for p, s, c in _inputs(identified)],
                     discretisation=discretisation)
    # the two bundled sculling runs fit the memories of the models the table carries; every other one is held out
    held = held or {"runs": {}, "levels": [], "bands": {}}
    training = wake_cases(datasets)
    step(f"the models' memories ({', '.join(ds.attrs['case'] for ds in training) or 'no sculling case'}; the band's "
         f"refits: each alone and {len(held['levels'])} other levels) and the protocol's choice")
    ident = dataclasses.replace(ident, table=carry_and_choose(
        ident.table, identified, training, [{"path": str(p), "sha256": s, "case": c} for p, s, c in _inputs(training)],
        held["levels"]))
    table = ident.table
    coefficients = {"json": write_table(table, out / "coefficients" / "coefficients.json"),
                    "csv": write_csv(table, out / "coefficients" / "coefficients.csv"),
                    "netcdf": write_netcdf(table, out / "coefficients" / "coefficients.nc")}
    identification_figures = write_figures(ident, figures)
    if training:
        identification_figures.append(plot_water_velocity(training, table, figures / "wake_water_velocity.png"))

    step("speed exponents")
    exponents, fitted = _exponents(datasets + groups[RATES], table)

    step("validate")
    # the towed runs of one level only (a second level is their mesh check, cfd_data/towed/README.md)
    towed_runs = [ds for ds in groups[TOWED] if ds.attrs.get("resolution") == TOWED_LEVEL]
    checked = [ds for ds in datasets if motion_kind(ds) != "oscillation" and bundled_arm(ds)] + groups[TWO_ARM] \
        + towed_runs
    validation = validate(checked, table, table_name=str(coefficients["json"].relative_to(out)), exponents=fitted,
                          cfd_band=band)
    pairs = validation.get("two_arm", {}).get("series", [])
    # the two-arm CFD beside the isolated arm and law (1), in the layout of Fig. 14
    pair_figures = [plot_pair(pairs, figures / "fig14_two_arm_cfd.png")] if pairs else []
    write_report(validation, checked, table, out / "validation")
    towed_figures = [plot_towed(study, figures / f"towed_thrust_{k + 1}.png")
                     for k, study in enumerate(validation.get("towed", []))]

    step("out of sample: the protocol of docs/force-model-protocol.md")
    # another geometry no fit has seen: the plain arm on the layered mesh, its law (1) from its own impulsive run
    plain = [ds for ds, m in variants if not bundled_arm(ds) and like_for_like.variant(m)["layers"]
             and motion_kind(ds) == "impulsive"]
    other = (other_arm_table(identify(plain, transient_window=float(table.method.get("transient_window_s", 0.2))),
                             table) if plain else None)
    held_out = held_out_study(held["runs"], table, other_arm=other, cfd_bands=held["bands"])

    step("like for like: each arm variant's sculling CFD against law (1) with its own lambda_N")
    variant_study = like_for_like.study(variants)

    step("simulate: Fig. 9, 12, the Fig. 10 and 11 sweeps, tethered offsets")
    swimming, simulation_figures = _simulate(table, figures)
    if fitted is not None:
        from dragfit.sim.gaits import FIG9
        from dragfit.sim.swim import swim

        exponents["fig9_V_over_L"] = swim(FIG9, coefficients=table, exponents=fitted).V_over_L

    findings = (identification_findings(ident)
                + swimming_findings(**{k: v for k, v in swimming.items()
                                     if k not in ("speed", "strip_speed", "law1", "band")})
                + sculling_findings(validation["sculling"]) + two_arm_findings(pairs))
    summary = _summary(datasets, ident, validation, swimming, findings, time.perf_counter() - start)
    if "two_arm" in validation:
        summary["two_arm"] = validation["two_arm"]
    summary["beyond_quasi_steady"] = _beyond(ident, validation["sculling"], exponents,
                                             [ds for ds in identified if motion_kind(ds) == "oscillation"],
                                             groups[HIGH_KC])
    summary["models"] = _models_summary(table, held_out, validation, swimming)
    summary["like_for_like"] = variant_study
    if validation.get("towed"):
        summary["towed"] = _towed_summary(validation["towed"], table, groups[TOWED], band)
    figure_list = [*identification_figures, *simulation_figures.values(), *pair_figures, *towed_figures]
    with atomic_write(out / "summary.json") as handle:
        json.dump(summary, handle, indent=2)
    with atomic_write(out / "report.md") as handle:
        handle.write(_report(summary, ident, out, figure_list))
    write_html(out / "validation" / "validation.md")
    write_html(out / "report.md")
    return summary


def _inputs(datasets):
    for ds in datasets:
        for item in json.loads(ds.attrs.get("inputs", "[]")):
            yield item.get("path"), item.get("sha256"), ds.attrs.get("case")


def _exponents(datasets, table):
    """Fit the speed exponents (issue 15, item 6) per arm shape and kind of motion.

    Groups: the impulsive cases of one configuration at two or more rates (the quasi-steady
    speed law), and the sculling cases of one configuration (the plateaus of the power and
    recovery strokes, about 6 omega and omega, in the arm's own wake). Returns ``(summary,
    fitted)``: per group the ``dragfit.exponent/1`` document, and the straight arm's impulsive
    exponents anchored to the table (the swimmer's arms; None without them) for the Fig. 9 gait
    and the sculling validation.
    """
    from dragfit.identify import case_kinematics
    from dragfit.laws.power import exponent_document, fit_exponents

    groups = {}
    for ds in datasets:
        kind = motion_kind(ds)
        if kind != "oscillation":
            groups.setdefault(f"{ds.attrs['configuration']} {kind}", []).append(ds)
    fits, fitted = {}, None
    for name, cases in sorted(groups.items()):
        if name.endswith("impulsive") and len({float(ds.attrs["omega_rad_s"]) for ds in cases}) < 2:
            continue  # one rate: no exponent
        window = float(table.method["transient_window_s"])
        # a component no case informs (F_T of a straight arm) is said in the document, not fitted
        doc = exponent_document(fit_exponents([case_kinematics(ds) for ds in cases], window=window), window,
                                cases=[ds.attrs["case"] for ds in cases])
        fits[name] = doc
        if name == "straight impulsive":
            fitted = anchored(doc, table)
    return {"fits": fits, "fitted_law": ANCHORED}, fitted


#: How the demo's fitted-exponent variant is anchored to the table.
ANCHORED = ("the straight arm's impulsive exponents n per segment, with lambda_n set so that the law equals the "
            "table's quadratic law at the geometric mean of the fitted speeds: the change is the exponent's alone")


def anchored(doc: dict, table) -> dict:
    """Return ``doc`` (``dragfit.exponent/1``) with each lambda_n = lambda_table v_ref^(2 - n). [N (s/m)^n]

    v_ref : the geometric mean of the segment's fitted speed range [m/s], where the fitted law and
    the table's quadratic law then give the same force; the exponent alone changes the rest.
    """
    out = {**doc}
    for c in ("N", "T"):
        fit = doc.get(f"F_{c}") or {}
        if "segments" not in fit:
            continue
        lam = np.asarray(getattr(table, f"lambda_{c}"), dtype=float)
        rows = []
        for row in fit["segments"]:
            v_ref = math.sqrt(row["speed_range_m_s"][0] * row["speed_range_m_s"][1])
            rows.append({**row, "lambda_n": float(lam[row["segment"] - 1] * v_ref ** (2.0 - row["n"]))})
        out[f"F_{c}"] = {**fit, "segments": rows}
    return out


def _oscillation_added_mass(fit, oscillations) -> dict:
    """Return a Morison fit's summary with, per segment, the oscillation's KC and Stokes-Wang's C_a.

    KC = U_max / (f d) with U_max the segment's largest |v_N|; Stokes-Wang's small-KC C_a at the
    oscillation's frequency (:func:`~dragfit.laws.added_mass.stokes_wang_added_mass`).
    """
    from dragfit.identify import case_kinematics, dataset_motion
    from dragfit.laws.added_mass import stokes_wang_added_mass

    out = fit.summary()
    ds = oscillations[0]
    f = dataset_motion(ds.attrs, str(ds.attrs.get("case"))).frequency_hz
    kin = case_kinematics(ds)
    d = kin["d"].values
    kc = np.abs(kin["velocity_N"].values).max(axis=0) / (f * d)
    for row, k, theory in zip(out["segments"], kc, stokes_wang_added_mass(d, f)):
        row["KC"], row["C_a_stokes_wang"] = float(k), float(theory)
    out["frequency_hz"] = f
    return out


def _beyond(ident, sculling, exponents, oscillations=(), high_kc=()) -> dict:
    """Return the demo's summary of the added mass, the sculling validation and the speed exponents."""
    from dragfit.identify.pipeline import identify_added_mass

    added = _oscillation_added_mass(ident.added_mass, oscillations) if ident.added_mass is not None else None
    high = [_oscillation_added_mass(identify_added_mass([ds]), [ds]) for ds in high_kc]
    at = list(sculling[0]["thrust_offsets_deg"]).index(30.0) if sculling else None
    cases = []
    for r in sculling:
        models = list(r["cycle_mean_force_model_N"])
        cases.append({
            "case": r["case"], "amplitude_deg": r["motion"]["amplitude_deg"], "cycles": r["motion"]["cycles"],
            "thrust_peak_offset_deg": r["thrust_peak_offset_deg"], "thrust_max_offset_deg": r["thrust_max_offset_deg"],
            "thrust_at_30deg_N": {k: r["thrust_N"][k][at] for k in ("cfd", *models)},
            "thrust_at_cfd_peak_N": r["thrust_at_cfd_peak_N"],
            "cycle_mean_force_cfd_N": r["cycle_mean_force_cfd_N"], "cycle_mean_force_model_N": r["cycle_mean_force_model_N"],
            "impulse_per_stroke_N_s": r["impulse_per_stroke_N_s"],
            "median_nrmse_F_N": {k: float(np.median([s["F_N"][f"nrmse_{k}"] for s in r["segments"]])) for k in models},
            "thrust_at_30deg_over_cfd": r["thrust_at_30deg_over_cfd"], "mesh_band": r["mesh_band"],
            "added_mass_source": r["added_mass_source"]})
    return {"added_mass": added, "added_mass_high_kc": high, "sculling": cases, "exponents": exponents}


def _like_for_like_lines(study: dict) -> list[str]:
    """Return the report's section on law (1) against each arm variant's own sculling CFD."""
    if not study.get("comparisons"):
        return []
    return ["", "## Law (1) like for like: the suckers' and the layers' share", "",
            "Each arm variant's sculling CFD against law (1) with the λ_N of the same variant's own impulsive run "
            "(ω = 1 rad/s, the same level), so the ratio measures the law, not a difference of geometry or mesh "
            "(`dragfit.validate.like_for_like`; the runs in `cfd_data/plain-arm/`). Over the cycles after the first:",
            "", *like_for_like.markdown(study["comparisons"], study["shares"])]


def _over_cfd(over: dict) -> str:
    """Return a model's thrust over the CFD's for a table cell: ``151 % (146–157 %)``, the interval the CFD's band allows."""
    ratio, interval = over["ratio"], over["interval"]
    return f"{ratio:.0%}" + ("" if interval is None else f" ({interval[0]:.0%}–{interval[1]:.0%})")


def _simulate(table, figures: Path):
    from dragfit.sim import figures as simfig
    from dragfit.sim.gaits import FIG9, FIG10_GRID, FIG11_GRID, FIG12, Sculling
    from dragfit.sim.sweep import run_sweep
    from dragfit.sim.swim import steady_state_batch, swim

    best = best_model(table)   # the figures under the table's best model; law (1)'s beside them
    run9 = swim(FIG9, coefficients=table)
    fig10 = run_sweep(FIG10_GRID, "sculling", coefficients=table)
    # the structural V/omega check needs runs of their own, with a scale-free steady-state test
    fig10_full = run_sweep(FIG10_GRID, "sculling", coefficients=table, scale_omega=False, atol=0.0)
    speed = speed_interval(table, FIG9, law=best)
    law1 = {"run9": swim(FIG9, coefficients=table, law="law1"),
            "fig10": run_sweep(FIG10_GRID, "sculling", coefficients=table, law="law1"),
            "speed": speed_interval(table, FIG9, law="law1")}
    # the model-form band: the best model with each refit of its memory (docs/force-model-protocol.md section 4)
    refits = band_tables(table) if table_models(table)[best].memory else {}
    band = {label: {"fig9": swim(FIG9, coefficients=t, law=best).V_over_L,
                    "fig10": run_sweep(FIG10_GRID, "sculling", coefficients=t, law=best)["V_over_L"].values}
            for label, t in refits.items()}
    strip_speed = speed_interval(strip_theory_table(), FIG9)["V_over_L"]
    fig10_offsets = run_sweep({**FIG10_GRID, "offset": np.radians(np.arange(10, 61, 5.0)),
                               "omega": FIG10_GRID["omega"][:1]}, "sculling", coefficients=table)
    fig11 = run_sweep(FIG11_GRID, "undulation", coefficients=table)
    g = FIG11_GRID
    sculling = float(steady_state_batch([Sculling(g["amplitude"][0], g["offset"][0], g["omega"][0])],
                                        coefficients=table)["V_over_L"][0])
    tethered = run_sweep({"amplitude": np.radians([10.0, 20.0]), "offset": np.radians(np.arange(20, 36, 5.0)),
                          "omega": [1.0]}, "sculling", coefficients=table, tethered=True)
    paths = {"fig09a": simfig.plot_snapshots(run9, figures / "fig09a_snapshots.png", number="Fig. 9a"),
             "fig09b": simfig.plot_velocity(run9, figures / "fig09b_velocity.png", number="Fig. 9b"),
             "fig10": simfig.plot_fig10(fig10, figures / "fig10_sculling_sweep.png"),
             "fig11": simfig.plot_fig11(fig11, figures / "fig11_undulation_sweep.png", sculling),
             "fig12": simfig.plot_snapshots(swim(FIG12, coefficients=table), figures / "fig12_snapshots.png",
                                            number="Fig. 12"),
             "fig14": simfig.plot_tethered_offset(tethered, figures / "fig14_tethered_force.png")}
    return {"run9": run9, "fig10": fig10, "fig11": fig11, "sculling_fig11": sculling, "tethered": tethered,
            "fig10_full": fig10_full, "fig10_offsets": fig10_offsets, "speed": speed, "strip_speed": strip_speed,
            "law1": law1, "band": band}, paths


#: The level of the towed series the demo reports (the sculling series' choice, docs/cfd.md "Sculling runs").
TOWED_LEVEL = "k-2"


def _towed_summary(studies, table, runs, band=None) -> list[dict]:
    """Return per towed series the CFD's self-propulsion speed, each model's error there, and Fig. 9's V/L.

    Each model's error at the self-propulsion point is its speed on the CFD's own kinematics over
    V_CFD - 1 (the same construction, the same stroke); Fig. 9's V/L (the free swimmer at 40 deg/s)
    is given under the same model beside it. ``mesh_check``: a towed run of the same stroke at another
    level and speed, against the series' run at that speed (the arm's axial force). The band on
    V_CFD (:func:`~dragfit.validate.towed.self_propulsion_band`) puts on one arm's T(U) at every speed
    the larger of the sculling series' thrust band at the level times the curve's scale, its largest |T|
    (the tethered thrust where U = 0 is run; ``band``:
    docs/cfd.md "Sculling runs") and the mesh check's difference (the coarser level's distance from
    this one bounds this one's error where the series converges monotonically at a ratio r^p > 2).
    """
    from dragfit.sim.gaits import FIG9
    from dragfit.sim.swim import swim
    from dragfit.validate.cfd_band import level_band
    from dragfit.validate.towed import self_propulsion_band, towed_case

    out = []
    for study in studies:
        V = (study["cfd"]["crossing"] or {}).get("speed_m_s")
        models = {}
        for name, curve in study["models"].items():
            own = curve["on_cfd_kinematics"]["crossing"]
            towed = curve["towed_crossing"]
            models[name] = {"V_on_cfd_kinematics_m_s": None if own is None else own["speed_m_s"],
                            "V_error_at_self_propulsion": None if own is None or V is None else own["speed_m_s"] / V - 1,
                            "V_towed_simulator_m_s": None if towed is None else towed["speed_m_s"],
                            "V_free_m_s": curve["free"]["V_m_s"],
                            "thrust_errors": study["errors"][name],
                            "thrust_errors_over_scale": study["errors_over_scale"][name],
                            "force_error_relative": [c["force_error_relative"][name] for c in study["cases"]],
                            "fig9_V_over_L": swim(FIG9, coefficients=table, law=name).V_over_L}
        checks = []
        by_speed = dict(zip(study["speeds_m_s"], study["thrust_N"]["cfd"]))
        for ds in runs:
            if ds.attrs.get("resolution") != study["resolution"]:
                other = towed_case(ds, table)
                if other["speed_m_s"] in by_speed and other["offset_deg"] == study["offset_deg"]:
                    checks.append({"case": other["case"], "resolution": other["resolution"],
                                   "speed_m_s": other["speed_m_s"], "axial_N": other["axial_N"]["cfd"],
                                   "series_axial_N": by_speed[other["speed_m_s"]],
                                   "difference_over_scale": (other["axial_N"]["cfd"] - by_speed[other["speed_m_s"]])
                                   / max(abs(v) for v in study["thrust_N"]["cfd"])})
        thrust0 = max(abs(v) for v in study["thrust_N"]["cfd"])  # the curve's scale: the tethered thrust, U = 0
        relative = level_band(band, study["resolution"])
        parts = [abs(c["axial_N"] - c["series_axial_N"]) for c in checks]
        if relative is not None and thrust0 is not None:
            parts.append(relative * thrust0)
        band_N = max(parts) if parts else None
        scale = FIG9.omega / study["omega_rad_s"] / study["L_m"]  # V/L at Fig. 9's rate per m/s at the study's
        gaps = [1 - m["V_free_m_s"] / m["V_towed_simulator_m_s"] for m in models.values()
                if m["V_towed_simulator_m_s"]]
        out.append({"fig9_towed_cfd_V_over_L": None if V is None else V * scale,
                    "free_below_towed_range": [min(gaps), max(gaps)] if gaps else None,
                    "fig9_free_cfd_V_over_L_range": None if V is None or not gaps else
                    [V * scale * (1 - max(gaps)), V * scale * (1 - min(gaps))],
                    "band_N": band_N, "band_sources": {"series_thrust_band": relative, "scale_N": thrust0,
                                                       "mesh_check_N": [abs(c["axial_N"] - c["series_axial_N"])
                                                                        for c in checks]},
                    "V_cfd_band_m_s": None if band_N is None else self_propulsion_band(
                        study["speeds_m_s"], study["thrust_N"]["cfd"], study["n_arms"], study["body_lambda_kg_m"],
                        band_N),
                    "amplitude_deg": study["amplitude_deg"], "offset_deg": study["offset_deg"],
                    "omega_rad_s": study["omega_rad_s"], "resolution": study["resolution"], "L_m": study["L_m"],
                    "n_arms": study["n_arms"], "body_lambda_kg_m": study["body_lambda_kg_m"],
                    "speeds_m_s": study["speeds_m_s"], "cases": [c["case"] for c in study["cases"]],
                    "thrust_cfd_N": study["thrust_N"]["cfd"], "V_cfd_m_s": V, "cfd_crossing": study["cfd"]["crossing"],
                    "cycle_change_relative": [c["cycle_change_relative"] for c in study["cases"]],
                    "models": models, "mesh_check": checks})
    return out


def _towed_lines(towed: list[dict]) -> list[str]:
    """Return the report's section on the towed arm: V_CFD, each model's error there, Fig. 9 under each model."""
    lines = []
    for t in towed:
        V = t["V_cfd_m_s"]
        lines += ["", "## Swimming you can check: the sculling arm towed through the CFD", "",
                  f"The Fig. 9 stroke (A = {t['amplitude_deg']:g}°, ψ = {t['offset_deg']:g}°) at ω = "
                  f"{t['omega_rad_s']:g} rad/s, towed at U = {', '.join(f'{u:g}' for u in t['speeds_m_s'])} m/s "
                  f"({t['resolution']}; cases {', '.join(t['cases'])}): one arm's thrust "
                  + ", ".join(f"{v * 1e3:.2f}" for v in t["thrust_cfd_N"]) + " mN. "
                  + (f"The CFD's self-propulsion speed (2 T(U) equal to the body's drag 0.19 U²): V_CFD = "
                     f"{V:.4f} m/s (V/L = {V / t['L_m']:.3f} 1/s at this rate)"
                     + ("" if t["V_cfd_band_m_s"] is None else
                        f", {t['V_cfd_band_m_s'][0]:.4f}-{t['V_cfd_band_m_s'][1]:.4f} m/s with the CFD's band "
                        f"(±{t['band_N'] * 1e3:.2f} mN on each arm's thrust at every speed)") + "."
                     if V is not None else
                     "The whole force does not change sign over the towed speeds: V_CFD is outside them."), ""]
        rows = []
        for name, m in t["models"].items():
            err = m["V_error_at_self_propulsion"]
            worst = max(abs(e) for e in m["thrust_errors_over_scale"])
            rows.append([MODEL_NAMES.get(name, name), _opt(m["V_on_cfd_kinematics_m_s"], ".4f"),
                         "n/a" if err is None else f"{100 * err:+.1f} %",
                         f"{100 * worst:.0f} %",
                         f"{100 * max(m['force_error_relative']):.0f} %",
                         _opt(m["V_towed_simulator_m_s"], ".4f"), f"{m['V_free_m_s']:.4f}", f"{m['fig9_V_over_L']:.4f}"])
        lines += pipe_table(["model", "V on the CFD's kinematics [m/s]", "over V_CFD", "worst T(U) error (of max |T_CFD|)",
                             "worst |ΔF|/|F|", "V towed, simulator [m/s]", "V free [m/s]", "Fig. 9 V/L [1/s]"], rows)
        lines += ["", "Fig. 9's speed under each model (last column, 40°/s) carries that model's error at the "
                  "self-propulsion point (third column; the same stroke at 1 rad/s, where every law here scales as "
                  "ω). The towed construction holds the swimmer at a constant speed, without its body's flow: "
                  "docs/model.md, 'The towed swimmer'."]
        if t["fig9_towed_cfd_V_over_L"] is not None:
            lo, hi = t["fig9_free_cfd_V_over_L_range"]
            lines += ["", f"Scaled to Fig. 9's rate (V ∝ ω), the towed CFD balances at V/L = "
                      f"{t['fig9_towed_cfd_V_over_L']:.3f} 1/s; a free swimmer surges within each cycle and so swims "
                      f"below its towed balance, by {100 * t['free_below_towed_range'][0]:.0f}-"
                      f"{100 * t['free_below_towed_range'][1]:.0f} % under the models here (the simulator's free V "
                      f"against its own towed V): V/L ≈ {lo:.3f}-{hi:.3f} 1/s, the CFD's speed for Fig. 9 as far as "
                      "the towed construction and the models' surge carry it."]
        for check in t["mesh_check"]:
            lines += ["", f"Mesh check: {check['case']} ({check['resolution']}) at U = {check['speed_m_s']:g} m/s gives "
                      f"{check['axial_N'] * 1e3:.3f} mN against {check['series_axial_N'] * 1e3:.3f} mN"
                      + f" ({100 * check['difference_over_scale']:+.1f} % of the curve's scale)."]
    return lines


def _opt(value, fmt: str) -> str:
    return "n/a" if value is None else format(value, fmt)


def _models_summary(table, held_out, validation, swimming) -> dict:
    """Return the models' fits, the protocol's choice, the held-out study, the tangential law held out and the
    swimming under the best model beside law (1), with the model-form band (JSON-ready)."""
    laws = table.laws or {}
    law1 = swimming["law1"]
    V, V1 = swimming["fig10"]["V_over_L"].values, law1["fig10"]["V_over_L"].values
    change = V / V1 - 1.0
    band = swimming["band"]
    fig9_band = [min([swimming["run9"].V_over_L, *(b["fig9"] for b in band.values())]),
                 max([swimming["run9"].V_over_L, *(b["fig9"] for b in band.values())])] if band else None
    grid = np.stack([V, *(b["fig10"] for b in band.values())]).reshape(len(band) + 1, -1) if band else None
    return {
        "best": laws.get("best"), "fits": laws.get("fits"), "choice": laws.get("choice"),
        "band_refits": {label: refit["cases"] for label, refit in (laws.get("band") or {}).items()},
        "held_out": held_out,
        "tangential_held_out": validation.get("tangential_held_out", []),
        "fig9": {"law": swimming["run9"].law, "V_over_L": swimming["run9"].V_over_L, "V_over_L_ci": swimming["speed"]["ci"],
                 "V_over_L_band": fig9_band,
                 "law1_V_over_L": law1["run9"].V_over_L, "law1_V_over_L_ci": law1["speed"]["ci"],
                 "change": swimming["run9"].V_over_L / law1["run9"].V_over_L - 1.0},
        "fig10": {"change_min": float(change.min()), "change_median": float(np.median(change)),
                  "change_max": float(change.max()), "V_over_L_max": float(V.max()),
                  "law1_V_over_L_max": float(V1.max()), "omega_axis": swimming["fig10"].attrs["omega_axis"],
                  # the model-form band over the grid: its widest relative spread and the band of the fastest gait
                  "band_relative_max": None if grid is None else float(np.max((grid.max(0) - grid.min(0)) / grid[0])),
                  "V_over_L_max_band": None if grid is None else [float(grid.max(1).min()), float(grid.max(1).max())]},
    }


def _summary(datasets, ident, validation, swimming, findings, seconds) -> dict:
    table = ident.table
    method = table.method
    fig9 = {**swimming["run9"].summary(), "V_over_L_ci": swimming["speed"]["ci"],
            "V_over_L_ci_method": swimming["speed"]["method"], "strip_V_over_L": swimming["strip_speed"]}
    return {
        "cases": [{"case": ds.attrs["case"], "configuration": ds.attrs["configuration"], "motion": motion_kind(ds),
                   "motion_parameters": motion_words(ds), "omega_rad_s": float(ds.attrs["omega_rad_s"]),
                   "samples": int(ds.sizes["time"])} for ds in datasets],
        "coefficients": {"lambda_N": table.lambda_N.tolist(), "lambda_T": table.lambda_T.tolist(),
                         "lambda_N_norm": table.segments["lambda_N_norm"].tolist(),
                         "lambda_T_norm": table.segments["lambda_T_norm"].tolist(),
                         "lambda_N_ci": table.ci("N").tolist(), "lambda_T_ci": table.ci("T").tolist(),
                         "lambda_T_source": table.segments["lambda_T_source"].tolist(),
                         "tangential_ratio": ident.ratio, "tangential_ratio_source": ident.ratio_source,
                         "tangential_ratio_estimates": ident.ratio_estimates,
                         "tangential_ratio_ci": method["tangential_ratio_ci"],
                         "tangential_segments": {c["case"]: c["tangential_segments"] for c in method["cases"]},
                         "uncertainty": ident.uncertainty, "disagreements": len(ident.disagreements)},
        "validation": [{"case": c["case"], "in_sample": True, "r2_pooled": c["r2_pooled"],
                        "nrmse_pooled": c["nrmse_pooled"], "skill_vs_strip": c["skill_vs_strip"]}
                       for c in validation["cases"]],
        "leave_one_out": [{"case": e["case"], "nrmse_held_out": e.get("nrmse_held_out"),
                           "r2_held_out": e.get("r2_held_out"), "ratio": e.get("ratio"),
                           "skill_vs_strip": e.get("skill_vs_strip"), "fallback": e.get("fallback"),
                           "error": e.get("error")} for e in validation["leave_one_out"]],
        "fig9": fig9,
        "findings": findings,
        "reproduced": score(findings),
        "data_findings_reproduced": score(findings, "data"),
        "structural_checks_passed": score(findings, "structural"),
        "wall_time_s": seconds,
    }


def motion_words(ds) -> str:
    """Return a forces dataset's motion in words: ``omega 1 rad/s``, ``A 20 deg, omega 1 rad/s, 3 cycles``,
    ``amplitude 2 deg, f 0.5 Hz, 2 cycles`` (the parameters of its kind; an oscillation has no single omega)."""
    from dragfit.identify import dataset_motion

    motion = dataset_motion(ds.attrs, str(ds.attrs.get("case")))
    if motion.kind == "sculling":
        return f"A {motion.amplitude_deg:g} deg, omega {motion.omega_rad_s:g} rad/s, {motion.cycles} cycles"
    if motion.kind == "oscillation":
        return f"amplitude {motion.amplitude_deg:g} deg, f {motion.frequency_hz:g} Hz, {motion.cycles} cycles"
    return f"omega {motion.omega_rad_s:g} rad/s"


def count_words(cases) -> str:
    """Return the cases by motion in words: ``7 CFD cases (4 impulsive, 2 sculling, 1 oscillation)``."""
    kinds = [c["motion"] for c in cases]
    return f"{len(cases)} CFD cases (" + ", ".join(f"{kinds.count(k)} {k}" for k in dict.fromkeys(kinds)) + ")"


def summary_lines(summary: dict) -> list[str]:
    """Return the one-screen text summary of a demo run."""
    lines = [f"dragfit demo: {count_words(summary['cases'])} -> coefficients -> swimming "
             f"({summary['wall_time_s']:.0f} s)", ""]
    c = summary["coefficients"]
    lines.append("segment  lambda_N [kg/m]  95 % interval        lambda_T [kg/m]  95 % interval        lambda_T from")
    for i, (n, t, s, cn, ct) in enumerate(zip(c["lambda_N"], c["lambda_T"], c["lambda_T_source"], c["lambda_N_ci"],
                                             c["lambda_T_ci"]), 1):
        lines.append(f"{i:7d}  {n:15.4g}  [{cn[0]:.4g}, {cn[1]:.4g}]".ljust(46)
                     + f"{t:15.4g}  [{ct[0]:.4g}, {ct[1]:.4g}]".ljust(38) + s)
    both = ", ".join(f"{k} {v:.3g}" for k, v in c["tangential_ratio_estimates"].items())
    lines.append(f"r = lambda~_N / lambda~_T = {c['tangential_ratio']:.3g} ({c['tangential_ratio_source']}; {both})")
    lines.append("held out (leave one case out): " + "; ".join(
        f"{e['case']} R^2 {_num(e['r2_held_out'])}, skill vs strip {_num((e['skill_vs_strip'] or {}).get('pooled'))}"
        for e in summary["leave_one_out"]))
    lines.append("in sample (pooled R^2, NRMSE): " + "; ".join(
        f"{v['case']} {v['r2_pooled']:.3f}, {v['nrmse_pooled']:.3f}" for v in summary["validation"]))
    f9 = summary["fig9"]
    ci = f9["V_over_L_ci"]
    lines.append(f"Fig. 9: V/L = {f9['V_over_L']:.4f} 1/s" + (f" (95 % [{ci[0]:.4f}, {ci[1]:.4f}])" if ci else "")
                 + f" after {f9['cycles']} cycles; strip theory {f9['strip_V_over_L']:.4f} 1/s")
    lines.append("")
    lines.append(f"paper's findings that test the CFD, reproduced: {summary['data_findings_reproduced']}; "
                 f"structural checks (hold for any table): {summary['structural_checks_passed']}")
    for f in summary["findings"]:
        lines.append(f"  [{'yes' if f['reproduced'] else ' no'}] {f['kind'][:6]:6s} {f['figure']}: {f['paper']}: "
                     f"{f['measured']}")
    return lines


def _num(value) -> str:
    return "n/a" if value is None else f"{value:.3f}"


def _report(summary: dict, ident, out: Path, figures) -> str:
    lines = ["# dragfit demo report", "",
             "The pipeline of Sfakiotakis et al. (ICRA 2012) on the bundled OpenFOAM cases: meshes, "
             "per-segment forces, identified drag coefficients, validation, and swimming.", "",
             "This folder holds the report twice: `report.md`, and `report.html` with the figures embedded "
             "(one file for a browser).", "",
             "## Findings of the paper (docs/model.md section 7)", "",
             f"Findings that depend on the CFD reproduced: {summary['data_findings_reproduced']}. Structural checks, "
             f"which hold or fail for any positive table by the model's symmetry or scaling: "
             f"{summary['structural_checks_passed']}.", ""]
    lines += pipe_table(["figure", "the paper", "dragfit", "criterion", "kind", "reproduced"],
                        [[f["figure"], f["paper"], f["measured"], f["criterion"], f["kind"],
                          "yes" if f["reproduced"] else "no"] for f in summary["findings"]])
    lines += ["", "## Cases", "", f"{count_words(summary['cases'])}, named by their folders in cfd_data/.", ""]
    lines += pipe_table(["case", "configuration", "motion", "parameters", "samples"],
                        [[c["case"], c["configuration"], c["motion"], c["motion_parameters"], c["samples"]]
                         for c in summary["cases"]])
    lines += ["", "## Coefficients", "",
              "Files: `coefficients/coefficients.json` (dragfit.coefficients/1), `.csv`, `.nc`.", ""]
    lines += pipe_table(["segment", "l [m]", "d [m]", "c", "λ_N [kg/m]", "λ_N 95 %", "λ_T [kg/m]", "λ_T 95 %",
                         "λ̃_N [kg/m]", "λ̃_T [kg/m]", "λ_T from"],
                        [[row.index, f"{row.l:.4g}", f"{row.d:.4g}", f"{row.c:.4g}", f"{row.lambda_N:.4g}",
                          f"[{row.lambda_N_ci_low:.4g}, {row.lambda_N_ci_high:.4g}]", f"{row.lambda_T:.4g}",
                          f"[{row.lambda_T_ci_low:.4g}, {row.lambda_T_ci_high:.4g}]", f"{row.lambda_N_norm:.4g}",
                          f"{row.lambda_T_norm:.4g}", row.lambda_T_source]
                         for row in ident.table.segments.itertuples(index=False)])
    c = summary["coefficients"]
    both = ", ".join(f"{k.replace('_', ' ')} {v:.3g}" for k, v in c["tangential_ratio_estimates"].items())
    lines += ["", f"Tangential ratio r = {ident.ratio:.3g} ({ident.ratio_source}; both estimators: {both}).",
              "Intervals: every component of the uncertainty budget per segment is in "
              "`coefficients/coefficients.json`, `method.uncertainty`.", "",
              "## Validation", "", "See [validation/validation.md](validation/validation.md) for every metric. "
              "Held out: each case predicted by the table identified from the other three (the headline); "
              "skill = 1 − MSE_table / MSE_strip against the strip-theory table, which uses no CFD.", ""]
    held = {e["case"]: e for e in summary["leave_one_out"]}
    lines += pipe_table(["case", "R² held out", "NRMSE held out", "skill held out", "R² in sample", "skill in sample"],
                        [[v["case"], _num(held.get(v["case"], {}).get("r2_held_out")),
                          _num(held.get(v["case"], {}).get("nrmse_held_out")),
                          _num((held.get(v["case"], {}).get("skill_vs_strip") or {}).get("pooled")),
                          f"{v['r2_pooled']:.4f}", _num(v["skill_vs_strip"]["pooled"])] for v in summary["validation"]])
    f9 = summary["fig9"]
    lines += ["", f"Fig. 9 gait under the table's best model ({MODEL_NAMES.get(f9['law'], f9['law'])}): "
              f"V/L = {f9['V_over_L']:.4f} 1/s, 95 % interval "
              + (f"[{f9['V_over_L_ci'][0]:.4f}, {f9['V_over_L_ci'][1]:.4f}]" if f9["V_over_L_ci"] else "n/a")
              + f" from the coefficient intervals; the strip-theory table gives {f9['strip_V_over_L']:.4f} 1/s."]
    lines += _beyond_lines(summary.get("beyond_quasi_steady") or {})
    if "two_arm" in summary:
        lines += ["", *pair_markdown(summary["two_arm"], None)]
    lines += _models_lines(summary.get("models") or {})
    lines += _like_for_like_lines(summary.get("like_for_like") or {})
    lines += _towed_lines(summary.get("towed") or [])
    lines += ["", "## Figures", "", "Numbered as the paper's figures they regenerate; the one that is no "
              "paper's, behind the memory, is named Wake.", ""]
    facts = figure_facts(ident)
    for (_, figure, title, text), rel in sorted((caption(Path(p).stem, facts.get(Path(p).stem)), Path(p).relative_to(out))
                                                for p in figures):
        lines += [f"### {figure}: {title}", "", f"![{figure}: {title}]({rel.as_posix()})", "",
                  f"*{figure}.* {text}", ""]
    return "\n".join(lines)


def _beyond_lines(beyond: dict) -> list[str]:
    """Return the report's section on the added mass, the sculling CFD and the speed exponents."""
    lines = ["", "## Beyond quasi-steady: added mass, the sculling stroke, the speed exponent", ""]
    added = beyond.get("added_mass")
    if not added:
        lines += ["No case with a prescribed oscillation: the table carries no added mass."]
    for fit, role in ([(added, "the table's")] if added else []) + [(h, "not in the table")
                                                                  for h in beyond.get("added_mass_high_kc", [])]:
        lines += ["", f"Added mass from {', '.join(fit['cases'])} ({role}; Morison fit F_N = −λ_N v_N|v_N| − "
                  "m_a,N v̇_N per segment). Anchors: potential flow C_a = 1; Stokes–Wang's small-KC value "
                  f"1 + 4 (πβ)^(-1/2) + (πβ)^(-3/2), β = d² f / ν, at f = {fit['frequency_hz']:g} Hz:", ""]
        lines += pipe_table(["segment", "KC", "m_a,N [kg]", "95 %", "C_a,N", "95 %", "Stokes–Wang C_a"],
                            [[r["segment"], f"{r['KC']:.3g}", f"{r['added_mass_N']:.4g}",
                              f"[{r['added_mass_N_ci'][0]:.4g}, {r['added_mass_N_ci'][1]:.4g}]", f"{r['C_a_N']:.3f}",
                              f"[{r['C_a_N_ci'][0]:.3f}, {r['C_a_N_ci'][1]:.3f}]", f"{r['C_a_stokes_wang']:.3f}"]
                             for r in fit["segments"]])
    names = {"cfd": "CFD", **MODEL_NAMES}
    for case in beyond.get("sculling", []):
        keys = list(case["thrust_at_30deg_N"])
        lines += ["", f"Sculling CFD {case['case']} (A = {case['amplitude_deg']:g}°, ω = 1 rad/s, {case['cycles']} "
                  "cycles; the cycles after the first), an isolated arm, not used by the table:", ""]
        lines += pipe_table(["", *(names[k] for k in keys)], [
            ["thrust peak offset ψ in 0–60° [deg]", *(peak_cell(case["thrust_peak_offset_deg"][k], OFFSETS_DEG) for k in keys)],
            ["thrust maximum over all ψ [deg]", *(f"{case['thrust_max_offset_deg'][k]:.1f}" for k in keys)],
            ["thrust at ψ = 30° [mN]", *(f"{case['thrust_at_30deg_N'][k] * 1e3:.4g}" for k in keys)],
            ["thrust at ψ = 30° over the CFD's (in the CFD's band)", "–",
             *(_over_cfd(case["thrust_at_30deg_over_cfd"][k]) for k in keys[1:])],
            ["median NRMSE of F_N over segments", "–", *(f"{case['median_nrmse_F_N'][k]:.3f}" for k in keys[1:])]])
        lines += ["", f"The CFD's own band (the sculling mesh series, `cfd_data/convergence/sculling.json`, carried "
                  f"to the runs of its level): {describe(case['mesh_band'])}."]
    fits = (beyond.get("exponents") or {}).get("fits", {})
    for configuration, doc in fits.items():
        for c in ("N", "T"):
            fit = doc[f"F_{c}"]
            if "error" in fit:
                continue
            rows = fit["segments"]
            lines += ["", f"Speed exponent of F_{c}, {configuration} cases ({', '.join(doc['cases'])}): n = "
                      + ", ".join(f"{r['n']:.2f} [{r['n_ci'][0]:.2f}, {r['n_ci'][1]:.2f}]" for r in rows)
                      + f" (segments {rows[0]['segment']}-{rows[-1]['segment']}); n = 2 inside the interval on "
                      f"{sum(r['quadratic'] for r in rows)} of {len(rows)}."]
    v9 = (beyond.get("exponents") or {}).get("fig9_V_over_L")
    if v9 is not None:
        lines += ["", f"Fig. 9 gait with the straight arm's exponents of its impulsive cases: V/L = {v9:.4f} 1/s."]
    return lines


def _models_lines(models: dict) -> list[str]:
    """Return the report's section on the force models: the memories' fits, the choice, the runs no fit has seen."""
    fits = models.get("fits") or {}
    lines = ["", "## The force models: sums of terms, judged on the whole force", "",
             "Each model is a sum of terms of `dragfit.laws` (law (1), the coupling, the added mass, a memory), fixed "
             "with its training runs, the held-out runs and the goals in docs/force-model-protocol.md before any fit; "
             "the memories are fitted on " + ", ".join((fits.get("inflow") or {}).get("cases", ["no sculling run"]))
             + " (docs/model.md section 4)."]
    inflow = fits.get("inflow")
    if inflow:
        lines += ["", "The dynamic inflow per segment: the entrained fraction α and the relaxation length κ over the "
                  "segment's distance from the base, with 95 % intervals (residual block bootstrap, "
                  f"{inflow['n_boot']} replicas); the weighted NRMSE of F_N of law (1) + added mass and of the memory:",
                  ""]
        lines += pipe_table(["segment", "α", "95 %", "κ", "95 %", "law (1) + added mass", "inflow"],
                            [[r["segment"], f"{r['alpha']:.3f}", _pair(r["alpha_ci"], ".3f"), f"{r['kappa']:.3g}",
                              _pair(r["kappa_ci"], ".3g"), f"{r['nrmse_law1_added_mass']:.3f}", f"{r['nrmse_model']:.3f}"]
                             for r in inflow["segments"]])
        outside = [r["segment"] for r in inflow["segments"] for key in ("alpha", "kappa")
                   if r[f"{key}_ci"] is not None and not r[f"{key}_ci"][0] <= r[key] <= r[f"{key}_ci"][1]]
        if outside:
            lines += ["", "On segments " + ", ".join(str(k) for k in sorted(set(outside))) + " the estimate lies "
                      "outside its own bootstrap interval: the residuals there are the model's error, which repeats "
                      "every cycle, not the CFD's scatter the bootstrap resamples; the model-form band below is the "
                      "uncertainty to read."]
    choice = models.get("choice") or {}
    criteria = choice.get("criteria")
    if criteria:
        lines += ["", f"The protocol's rule (section 7) picks **{MODEL_NAMES.get(choice['best'], choice['best'])}**: "
                  f"passive by construction {'yes' if criteria['passive']['passes'] else 'no'} (α ≥ "
                  f"{criteria['passive']['alpha_min']:.3f}, the coupling's bound met {criteria['passive']['margin']:.3g} "
                  "times over); on the impulsive starts the median NRMSE of F_N after the transient window "
                  + ", ".join(f"{c['case']} {c['median_nrmse_model']:.3f} (law (1) {c['median_nrmse_law1']:.3f})"
                              for c in criteria["impulsive"])
                  + "; the training directions' mean whole-force error "
                  + ", ".join(f"{MODEL_NAMES.get(k, k)} {v:.3f}" for k, v in criteria["mean_whole_force_error"].items())
                  + "."]
    lines += ["", "### The runs no fit has seen"]
    lines += held_out_markdown(models["held_out"]) if models.get("held_out") else ["", "No held-out study."]
    if models.get("tangential_held_out"):
        lines += ["", "### The tangential law held out", "", "F_T skill against strip theory, each impulsive case "
                  "predicted from the others:", ""]
        lines += pipe_table(["held out", *TANGENTIAL_NAMES.values()],
                            [[e["case"], *(_num(e["skill_F_T"].get(k)) for k in TANGENTIAL_NAMES)]
                             for e in models["tangential_held_out"]])
    f9, f10 = models["fig9"], models["fig10"]
    band = "" if f9["V_over_L_band"] is None else (f"; model-form band {_interval(f9['V_over_L_band'])}")
    lines += ["", "### What the best model changes in the swimming", "",
              f"Fig. 9 gait: V/L = {f9['V_over_L']:.4f} 1/s under {MODEL_NAMES.get(f9['law'], f9['law'])} (95 % "
              f"{_interval(f9['V_over_L_ci'])}{band}) against {f9['law1_V_over_L']:.4f} 1/s under law (1) (95 % "
              f"{_interval(f9['law1_V_over_L_ci'])}): {f9['change']:+.1%}. Over the Fig. 10 grid the change is "
              f"{f10['change_min']:+.1%} to {f10['change_max']:+.1%} (median {f10['change_median']:+.1%})"
              + ("" if f10["band_relative_max"] is None else
                 f"; the model-form band spans up to {f10['band_relative_max']:.1%} of V/L, the fastest gait "
                 f"{_interval(f10['V_over_L_max_band'])}") + f"; the omega axis: {f10['omega_axis']}."]
    return lines


def _pair(ci, spec: str) -> str:
    return "n/a" if ci is None else f"[{format(ci[0], spec)}, {format(ci[1], spec)}]"


def _interval(ci) -> str:
    return "n/a" if not ci else f"[{ci[0]:.4f}, {ci[1]:.4f}]"

