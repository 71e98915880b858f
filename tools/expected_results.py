"""The demo's expected numbers on the bundled data: ``tests/demo/expected_results.json``, the page
``docs/results.md`` that quotes every one of them, and README.md's short summary.

    python3 -m tools.expected_results                 # rerun the demo, rewrite all three (after new data or a method change)
    python3 tools/expected_results.py --check REPORT  # compare a demo report's summary.json with the committed numbers

Developer tooling of the source tree (not installed with the package). ``tests/demo/test_demo.py``
checks that the demo gives the committed numbers and that the page and the README quote them; ``.ci/run``
checks the demo of the installed wheel with ``--check`` (run as a script from outside the source
tree, so the wheel's dragfit is the one imported).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import tempfile
from pathlib import Path

from dragfit.atomic import atomic_write
from dragfit.demo import run_demo
from dragfit.markdown import pipe_table
from dragfit.validate.report import MODEL_NAMES
from dragfit.validate.sculling import OFFSETS_DEG

REPO = Path(__file__).resolve().parents[1]
#: The command that rewrites the expected results, the results page and the README summary.
COMMAND = "python3 -m tools.expected_results"
#: The committed expected results of `dragfit demo` on cfd_data/, the page that quotes them all, and the
#: README that summarises them.
EXPECTED = REPO / "tests" / "demo" / "expected_results.json"
RESULTS = REPO / "docs" / "results.md"
README = REPO / "README.md"
#: |skill| at or below this is a tie (both tables predict the same force, e.g. F_T = 0 on a straight arm). [-]
TIE = 1e-9
BEGIN = f"<!-- expected-results: begin (written by {COMMAND}) -->"
END = "<!-- expected-results: end -->"
SUMMARY_BEGIN = f"<!-- results-summary: begin (written by {COMMAND}) -->"
SUMMARY_END = "<!-- results-summary: end -->"


def expected_results(summary: dict) -> dict:
    """Return every number docs/results.md quotes for the bundled data, from a demo summary (JSON-ready)."""
    c = summary["coefficients"]
    shipped = c["uncertainty"].get("shipped_level")
    segments = [{"index": i + 1, "lambda_N": c["lambda_N"][i], "lambda_N_ci": c["lambda_N_ci"][i],
                 "lambda_T": c["lambda_T"][i], "lambda_T_ci": c["lambda_T_ci"][i],
                 "lambda_N_norm": c["lambda_N_norm"][i], "lambda_T_norm": c["lambda_T_norm"][i],
                 "lambda_T_source": c["lambda_T_source"][i],
                 "lambda_N_mesh_error": None if shipped is None else shipped["lambda_N_rel_error"][i]}
                for i in range(len(c["lambda_N"]))]
    return {
        "regenerate": COMMAND,
        "cases": [x["case"] for x in summary["cases"]],
        "segments": segments,
        "tangential_segments": c["tangential_segments"],
        "tangential_ratio": {"default": c["tangential_ratio"], **c["tangential_ratio_estimates"],
                             "ci": c["tangential_ratio_ci"]},
        "in_sample": [{"case": v["case"], "r2_pooled": v["r2_pooled"], "nrmse_pooled": v["nrmse_pooled"],
                       "skill_vs_strip": v["skill_vs_strip"]} for v in summary["validation"]],
        "held_out": [{"case": e["case"], "r2": e["r2_held_out"], "nrmse": e["nrmse_held_out"],
                      "skill_vs_strip": e["skill_vs_strip"], "fallback": bool(e["fallback"])}
                     for e in summary["leave_one_out"]],
        "fig9": {"law": summary["fig9"]["law"], "V_over_L": summary["fig9"]["V_over_L"],
                 "V_over_L_ci": summary["fig9"]["V_over_L_ci"], "cycles": summary["fig9"]["cycles"],
                 "strip_V_over_L": summary["fig9"]["strip_V_over_L"]},
        "findings": {"all": summary["reproduced"], "data": summary["data_findings_reproduced"],
                     "structural": summary["structural_checks_passed"],
                     "not_reproduced": [f["id"] for f in summary["findings"] if not f["reproduced"]]},
        "beyond_quasi_steady": _beyond_expected(summary.get("beyond_quasi_steady") or {}),
        "models": _models_expected(summary.get("models") or {}),
        "like_for_like": _like_for_like_expected(summary.get("like_for_like") or {}),
        "towed": [_towed_expected(t) for t in summary.get("towed") or []],
        "shipped_level": None if shipped is None else {
            "level": shipped["level"], "reference": sorted(set(shipped["reference"])),
            "lambda_N_rel_error_min": min(shipped["lambda_N_rel_error"]),
            "lambda_N_rel_error_max": max(shipped["lambda_N_rel_error"]),
            "lambda_T_rel_error": [v for v in (shipped["lambda_T_rel_error"] or []) if v is not None],
            "arm_F_N_rel_error": shipped["arm_F_N_rel_error"], "arm_F_T_rel_error": shipped["arm_F_T_rel_error"],
            "r_rel_error": shipped["r_rel_error"]},
    }


def _column(fit: dict | None, key: str) -> list:
    """Return ``key`` of every segment row of a fit summary, [] without the fit."""
    return [r[key] for r in fit["segments"]] if fit else []


def _beyond_expected(beyond: dict) -> dict:
    """Return the added mass, sculling and exponent numbers docs/results.md quotes."""
    added = beyond.get("added_mass")
    fits = (beyond.get("exponents") or {}).get("fits", {})
    return {
        "added_mass_cases": added["cases"] if added else [],
        "C_a_N": _column(added, "C_a_N"), "C_a_N_ci": _column(added, "C_a_N_ci"), "KC": _column(added, "KC"),
        "C_a_stokes_wang": _column(added, "C_a_stokes_wang"),
        "high_kc": [{"cases": h["cases"], "C_a_N": _column(h, "C_a_N"), "KC": _column(h, "KC")}
                    for h in beyond.get("added_mass_high_kc", [])],
        "sculling": [{k: case[k] for k in ("case", "amplitude_deg", "thrust_peak_offset_deg", "thrust_max_offset_deg",
                                           "thrust_at_30deg_N", "thrust_at_30deg_over_cfd", "mesh_band",
                                           "median_nrmse_F_N")} for case in beyond.get("sculling", [])],
        "exponents": {f"{configuration} F_{c}": {"cases": doc["cases"],
                                                 "segments": [r["segment"] for r in doc[f"F_{c}"]["segments"]],
                                                 "n": [r["n"] for r in doc[f"F_{c}"]["segments"]],
                                                 "n_ci": [r["n_ci"] for r in doc[f"F_{c}"]["segments"]],
                                                 "quadratic": [r["quadratic"] for r in doc[f"F_{c}"]["segments"]]}
                      for configuration, doc in fits.items() for c in ("N", "T") if "error" not in doc[f"F_{c}"]},
        "fig9_V_over_L_fitted": (beyond.get("exponents") or {}).get("fig9_V_over_L"),
    }


#: The models the README quotes on every held-out run: law (1), law (1) + coupling (the issue's point:
#: never left out), the quasi-steady sum, the present wake model and the inflow model.
QUOTED = ("law1", "law1+coupling", "law1+coupling+added_mass", "wake", "inflow")
#: The whole-force errors quoted (docs/force-model-protocol.md section 6).
MEASURES = ("force_relative", "impulse_power_relative", "impulse_recovery_relative", "thrust_worst_relative",
            "thrust_peak_relative", "thrust_30deg_relative")


def _models_expected(models: dict) -> dict:
    """Return the force models' numbers the README quotes: the fits, the choice, the held-out errors, the speeds."""
    fits = models.get("fits") or {}
    if not fits:
        return {}
    inflow, wake = fits["inflow"]["segments"], fits["wake"]["segments"]
    choice = models.get("choice") or {}
    criteria = choice.get("criteria") or {}
    held = models.get("held_out") or {"runs": [], "towed": []}
    runs = []
    for entry in held["runs"]:
        row = {"folder": entry["folder"], "status": entry["status"]}
        if entry["status"] == "predicted":
            row.update(case=entry["case"], level=entry["level"],
                       models={name: {**{k: entry["models"][name]["errors"][k] for k in MEASURES},
                                      "goals_met": entry["models"][name]["goals_met"],
                                      "band": entry["model_form_band"][name]}
                               for name in QUOTED if name in entry["models"]})
        runs.append(row)
    return {"best": models["best"], "cases": fits["inflow"]["cases"], "n_boot": fits["inflow"]["n_boot"],
            "alpha": [r["alpha"] for r in inflow], "alpha_ci": [r["alpha_ci"] for r in inflow],
            "kappa": [r["kappa"] for r in inflow], "kappa_ci": [r["kappa_ci"] for r in inflow],
            "wake_alpha": [r["alpha"] for r in wake], "wake_kappa": [r["kappa"] for r in wake],
            "band_refits": models.get("band_refits"),
            "choice": {"best": choice.get("best"), "passive": criteria.get("passive"),
                       "impulsive": criteria.get("impulsive"),
                       "mean_whole_force_error": criteria.get("mean_whole_force_error")},
            "held_out": runs,
            "towed": [{"speeds_m_s": s["speeds_m_s"], "resolution": s["resolution"], "cfd": s["cfd"]["crossing"],
                       "speed": {m: {k: v[k] for k in ("error", "band", "met")} | {"V": (v["on_cfd_kinematics"] or {}).get(
                           "speed_m_s")} for m, v in s["speed"].items() if m in QUOTED}} for s in held["towed"]],
            "tangential_skill": {e["case"]: e["skill_F_T"] for e in models.get("tangential_held_out", [])},
            "fig9": models["fig9"], "fig10": {k: v for k, v in models["fig10"].items() if k != "omega_axis"}}


def _bound(x) -> str:
    return f"{100 * x:.1f} %"


def readme_summary(expected: dict) -> str:
    """Return README.md's short summary of the results on the bundled data, every number from ``expected``."""
    e, r = expected, expected["tangential_ratio"]
    f9, f = e["fig9"], e["findings"]
    law1 = (e.get("models") or {}).get("fig9", {}).get("law1_V_over_L")
    # the tethered runs no fit has seen (the towed ones have their own line: their force passes near 0)
    held = [h for h in (e.get("models") or {}).get("held_out", []) if h["status"] == "predicted"
            and not h["folder"].startswith("towed/")]
    shipped = e["shipped_level"]
    lines = [f"- identified from {len(e['held_out'])} impulsive OpenFOAM rotations of the suckered arm, the "
             f"table's r = λ̃_N / λ̃_T = {r['default']:.2f} (95 % {r['ci'][0]:.2f} – {r['ci'][1]:.2f}; the paper: 3.2);",
             f"- the Fig. 9 gait swims at V/L = {f9['V_over_L']:.3f} 1/s under the table's best model "
             f"({MODEL_NAMES.get(f9['law'], f9['law'])})" + (f", {law1:.3f} 1/s under law (1)" if law1 else "")
             + f", {f9['strip_V_over_L']:.3f} 1/s with the strip-theory table, which uses no CFD;",
             f"- {f['all']} checks of the paper's findings pass ({f['data']} of those that depend on the CFD); "
             f"not reproduced: {', '.join(f['not_reproduced']) or 'none'};"]
    if held:
        spans = []
        for name in QUOTED:
            errors = [h["models"][name]["force_relative"] for h in held if name in h["models"]]
            if errors:
                spans.append(f"{min(errors):.0%}–{max(errors):.0%} under {MODEL_NAMES.get(name, name)}")
        met = sorted({MODEL_NAMES.get(n, n) for h in held for n, m in h["models"].items() if m["goals_met"]["all"]})
        lines.append(f"- held out ({len(held)} tethered runs no fit has seen), the cycle-mean force vector errs by "
                     + ", ".join(spans) + f"; every goal of docs/force-model-protocol.md met by "
                     f"{', '.join(met) or 'none of them'};")
    for t in e.get("towed") or []:
        if t["V_cfd_m_s"] is None:
            continue
        errors = ", ".join(f"{MODEL_NAMES.get(k, k)} {m['V_error_at_self_propulsion']:+.0%}"
                           for k, m in t["models"].items() if m["V_error_at_self_propulsion"] is not None)
        lines.append(f"- towed through the CFD (the Fig. 9 stroke at {t['omega_rad_s']:g} rad/s, {len(t['speeds_m_s'])} "
                     f"speeds), the arms' thrust meets the body's drag at V_CFD = {t['V_cfd_m_s']:.3f} m/s; every model "
                     f"balances below it ({errors}): V/L {t['fig9_towed_cfd_V_over_L']:.2f} 1/s at Fig. 9's rate, "
                     "towed;")
    if shipped:
        lines.append(f"- the bundled mesh level's own error: the arm-total normal force "
                     f"{_bound(shipped['arm_F_N_rel_error'])}, λ_N {_bound(shipped['lambda_N_rel_error_min'])} to "
                     f"{_bound(shipped['lambda_N_rel_error_max'])} per segment.")
    lines[-1] = lines[-1].rstrip(";") + ("" if lines[-1].endswith(".") else ".")
    return "\n".join(lines)


def readme_section(expected: dict) -> str:
    """Return the body of docs/results.md, "What the bundled data give", every number from ``expected``."""
    e = expected
    rows = pipe_table(["segment", "λ_N [kg/m]", "95 % interval", "λ_T [kg/m]", "95 % interval", "λ̃_N [kg/m]",
                       "λ̃_T [kg/m]", "λ_T from", "λ_N mesh error"],
                      [[s["index"], f"{s['lambda_N']:.4f}", f"{s['lambda_N_ci'][0]:.4f} – {s['lambda_N_ci'][1]:.4f}",
                        f"{s['lambda_T']:.4f}", f"{s['lambda_T_ci'][0]:.4f} – {s['lambda_T_ci'][1]:.4f}",
                        f"{s['lambda_N_norm']:.3f}", f"{s['lambda_T_norm']:.3f}", s["lambda_T_source"],
                        "not assessed" if s["lambda_N_mesh_error"] is None else _bound(s["lambda_N_mesh_error"])]
                       for s in e["segments"]])
    r = e["tangential_ratio"]
    lists = "; ".join(f"{case} {', '.join(map(str, segs)) or 'none'}" for case, segs in e["tangential_segments"].items())
    held = "; ".join(f"{h['case']} R² {h['r2']:.3f}, skill {h['skill_vs_strip']['pooled']:+.2f} "
                     f"(F_N {h['skill_vs_strip']['F_N']:+.2f}, F_T {h['skill_vs_strip']['F_T']:+.2f})"
                     for h in e["held_out"])
    skills = [(f"{h['case']} {k}", h["skill_vs_strip"][k]) for h in e["held_out"] for k in ("F_N", "F_T")
              if h["skill_vs_strip"][k] is not None]
    worse = [name for name, value in skills if value < -TIE]
    ties = [name for name, value in skills if abs(value) <= TIE]
    ins = "; ".join(f"{v['case']} {v['r2_pooled']:.3f}" for v in e["in_sample"])
    f9 = e["fig9"]
    f = e["findings"]
    beyond = e.get("beyond_quasi_steady") or {}
    runs = (f"{len(e['cases'])} OpenFOAM v1912 runs of the suckered arm: {len(e['held_out'])} impulsive rotations, "
            f"which the table is identified from, {len(beyond.get('added_mass_cases', []))} oscillation, which gives "
            f"its added mass, and {len(beyond.get('sculling', []))} sculling strokes, which validate it")
    text = [f"`dragfit demo` on the committed `cfd_data/` ({runs}; "
            "`cfd_data/README.md`) gives the table below. Intervals are 95 %, from the uncertainty budget of "
            "each coefficient (sampling within the runs, spread between the cases, the mesh error of the shipped "
            "level, and for the extrapolated λ_T the uncertainty of r), whose coverage is checked on synthetic "
            "cases with correlated noise (`tests/identify/test_coverage.py`, `python3 benchmarks/run.py coverage`).",
            "", *rows, "",
            f"λ_T is measured on the paper's segments ({lists}) and extrapolated elsewhere as λ̃_N / r. "
            f"r = {r['default']:.2f} (95 % {r['ci'][0]:.2f} – {r['ci'][1]:.2f}) is the ratio of the means over the "
            f"concave arm's segments; the mean of the per-segment ratios gives {r['mean_of_ratios']:.2f} (the paper: "
            "3.2, its sentence reads either way; the ratio of means is the default because the mean of ratios "
            "weights each segment by 1/λ̃_T, so the tip segments with the smallest, least certain λ_T dominate it).",
            "",
            f"Out of sample (each case predicted by the table identified from the other three; the straight arm "
            f"held out leaves no coupling κ, so its training uses λ_T = λ̃_N/3.2): {held}. Skill = 1 − MSE/MSE of "
            "the strip-theory table, which uses no CFD: "
            + (f"the CFD table is worse than strip theory for {', '.join(worse)}" if worse
               else "the CFD table beats strip theory for every case and component")
            + (f", and no better for {', '.join(ties)} (both tables predict F_T = 0 where v_T = 0)." if ties else ".")
            + f" In sample, the pooled R² is {ins}.", "",
            f"The Fig. 9 gait (A = 20°, ψ = 30°, ω = 40°/s) swims under the table's best model "
            f"({MODEL_NAMES.get(f9['law'], f9['law'])}) at V/L = {f9['V_over_L']:.3f} 1/s (95 % "
            f"{f9['V_over_L_ci'][0]:.3f} – {f9['V_over_L_ci'][1]:.3f}, from the coefficient intervals), steady after "
            f"{f9['cycles']} cycles; the strip-theory table gives {f9['strip_V_over_L']:.3f} 1/s. Of the paper's "
            f"findings, {f['all']} checks pass: {f['data']} of those that depend on the CFD, and {f['structural']} "
            "structural checks that hold or fail for any positive table (mirror symmetry, time scaling, the "
            f"tethered closed form); not reproduced: {', '.join(f['not_reproduced']) or 'none'}."]
    shipped = e["shipped_level"]
    if shipped:
        lam_T = shipped["lambda_T_rel_error"]
        text += ["", f"The discretisation error of the bundled cases' mesh level ({shipped['level']}), from the "
                 "convergence series of `cfd_data/convergence/` (against the Richardson value where the series "
                 "converges monotonically, else the difference from the finest level plus its band): λ_N "
                 f"{_bound(shipped['lambda_N_rel_error_min'])} to {_bound(shipped['lambda_N_rel_error_max'])} per segment"
                 + (f", λ_T {_bound(min(lam_T))} to {_bound(max(lam_T))} on the segments with tangential data" if lam_T
                    else "")
                 + f"; the arm-total normal force {_bound(shipped['arm_F_N_rel_error'])}"
                 + (f", tangential force {_bound(shipped['arm_F_T_rel_error'])}" if shipped["arm_F_T_rel_error"]
                    is not None else "")
                 + (f", r {_bound(shipped['r_rel_error'])}" if shipped["r_rel_error"] is not None else "")
                 + " (the goal is 5 %; `cfd_data/README.md`)."]
    # the fitted exponents change law (1)'s quadratic speed law: compared with law (1)'s own speed
    text += _beyond_section(e.get("beyond_quasi_steady") or {}, (e.get("models") or {}).get("fig9", f9)
                            .get("law1_V_over_L", f9["V_over_L"]))
    text += _models_section(e.get("models") or {})
    text += _like_for_like_section(e.get("like_for_like") or {})
    text += _towed_section(e.get("towed") or [])
    text += ["", "`tests/demo/test_demo.py` checks every number here against `tests/demo/expected_results.json`; "
             f"after a method change `{COMMAND}` rewrites that file, this page and the README's summary (after new "
             "CFD data, `python3 -m tools.bundle_cfd_data` does it too)."]
    return "\n".join(text)


def _beyond_section(b: dict, v9: float) -> list[str]:
    """Return the results page's paragraphs on the added mass, the sculling CFD and the speed exponents."""
    text = []
    if b.get("C_a_N"):
        worst = max(abs(m / t - 1) for m, t in zip(b["C_a_N"][1:], b["C_a_stokes_wang"][1:]))
        text += ["", f"Added mass, from {', '.join(b['added_mass_cases'])} (the table's; KC "
                 f"{min(b['KC']):.2g}–{max(b['KC']):.2g}; Morison fit per segment, 95 %): C_a,N = "
                 + ", ".join(f"{v:.2f} [{lo:.2f}, {hi:.2f}]" for v, (lo, hi) in zip(b["C_a_N"], b["C_a_N_ci"]))
                 + " for segments 1 to 10; Stokes–Wang's small-KC theory gives "
                 + ", ".join(f"{v:.2f}" for v in b["C_a_stokes_wang"])
                 + f" (within {worst:.0%} on segments 2–10; potential flow alone: 1)."]
    for h in b.get("high_kc", []):
        text += ["", f"At large amplitude ({', '.join(h['cases'])}, KC {min(h['KC']):.2g}–{max(h['KC']):.3g}, not in "
                 "the table) the Morison inertia coefficient is " + ", ".join(f"{v:.2f}" for v in h["C_a_N"])
                 + ": where KC is large it carries the wake's force and is no added mass."]
    for case in b.get("sculling", []):
        peak, at = case["thrust_peak_offset_deg"], case["thrust_at_30deg_N"]
        over = case["thrust_at_30deg_over_cfd"]
        models = ", ".join(f"{name} {at[k] * 1e3:.3g} mN ({_over(over[k])}), {_peak_words(peak[k])}"
                           for k, name in (("law1", "law (1)"), ("law1+coupling", "law (1) + coupling"),
                                           ("law1+coupling+added_mass", "law (1) + coupling + added mass"),
                                           ("law_n", "the fitted |v|^n law"),
                                           ("wake", "the present wake model (fitted on these runs)"),
                                           ("inflow", "the inflow model (fitted on these runs)")) if k in at)
        band = case["mesh_band"]
        text += ["", f"Sculling CFD {case['case']} (A = {case['amplitude_deg']:g}°, ω = 1 rad/s; validation only, "
                 f"not in the table): one arm's tethered thrust at ψ = 30° is {at['cfd'] * 1e3:.3g} mN in the CFD, "
                 f"whose thrust curve over ψ = 0–60° {_peak_words(peak['cfd'], 'peaks')}; its maximum over all ψ is at "
                 f"{case['thrust_max_offset_deg']['cfd']:.1f}° (law (1)'s at {case['thrust_max_offset_deg']['law1']:.1f}°); "
                 f"{models}"
                 + ("" if band is None else
                    f". The CFD's own band at this level (`cfd_data/convergence/sculling.json`): thrust at 30° "
                    f"±{100 * band['thrust_30deg_N']:.1f} %, power impulse ±{100 * band['power_impulse_N_s']:.1f} %, "
                    f"recovery impulse ±{100 * band['recovery_impulse_N_s']:.1f} %, direction "
                    f"±{band['force_direction_deg']:.1f}°; the percentages in brackets are the interval it allows")
                 + "."]
    for name, fit in b.get("exponents", {}).items():
        inside = sum(fit["quadratic"])
        text += ["", f"Speed exponent, {name} ({', '.join(fit['cases'])}): n = "
                 + ", ".join(f"{n:.2f}" for n in fit["n"]) + f" on segments {fit['segments'][0]}–{fit['segments'][-1]}"
                 f"; n = 2 lies inside the 95 % interval on {inside} of {len(fit['n'])}."]
    if b.get("fig9_V_over_L_fitted") is not None:
        text += ["", f"With the exponents of the straight arm's impulsive cases the Fig. 9 gait swims at "
                 f"V/L = {b['fig9_V_over_L_fitted']:.3f} 1/s (the quadratic law (1): {v9:.3f} 1/s)."]
    return text


def _over(over: dict) -> str:
    """Return a model's thrust over the CFD's: ``151 %``, with ``, 146–157 %`` where the CFD's band gives an interval."""
    interval = over["interval"]
    return f"{over['ratio']:.0%}" + ("" if interval is None else f", {interval[0]:.0%}–{interval[1]:.0%}")


def _peak_words(where: float, verb: str = "peak") -> str:
    """Return ``peak at 30°`` for a maximum inside the offset grid, or that it is the grid's edge (no peak)."""
    if where in (min(OFFSETS_DEG), max(OFFSETS_DEG)):
        return (f"still rises at the grid's edge, {where:g}°: no peak inside the grid" if verb == "peaks" else
                f"largest at the grid's edge, {where:g}°")
    return f"{verb} at {where:g}°"


def _towed_expected(t: dict) -> dict:
    """Return the towed study's numbers docs/results.md and the README quote (dragfit.demo's towed summary)."""
    keys = ("V_on_cfd_kinematics_m_s", "V_error_at_self_propulsion", "V_towed_simulator_m_s", "V_free_m_s",
            "fig9_V_over_L", "thrust_errors_over_scale")
    return {"omega_rad_s": t["omega_rad_s"], "amplitude_deg": t["amplitude_deg"], "offset_deg": t["offset_deg"],
            "resolution": t["resolution"], "speeds_m_s": t["speeds_m_s"], "thrust_cfd_N": t["thrust_cfd_N"],
            "n_arms": t["n_arms"], "body_lambda_kg_m": t["body_lambda_kg_m"],
            "V_cfd_m_s": t["V_cfd_m_s"], "V_cfd_band_m_s": t["V_cfd_band_m_s"],
            "fig9_towed_cfd_V_over_L": t["fig9_towed_cfd_V_over_L"],
            "fig9_free_cfd_V_over_L_range": t["fig9_free_cfd_V_over_L_range"],
            "models": {k: {key: m[key] for key in keys} for k, m in t["models"].items()}}


def _towed_section(towed: list[dict]) -> list[str]:
    """Return docs/results.md's paragraph on the towed arm."""
    out = []
    for t in towed:
        thrust = ", ".join(f"{u:g} m/s {v * 1e3:.2f} mN" for u, v in zip(t["speeds_m_s"], t["thrust_cfd_N"]))
        band = t["V_cfd_band_m_s"]
        models = "; ".join(
            f"{MODEL_NAMES.get(k, k)} {m['V_on_cfd_kinematics_m_s']:.4f} m/s ({m['V_error_at_self_propulsion']:+.1%}), "
            f"T(U) off by up to {max(abs(x) for x in m['thrust_errors_over_scale']):.0%} of the curve's scale"
            for k, m in t["models"].items() if m["V_on_cfd_kinematics_m_s"] is not None)
        out += ["", f"Towed through the CFD (`cfd_data/towed/`: the Fig. 9 stroke, A = {t['amplitude_deg']:g}°, "
                f"ψ = {t['offset_deg']:g}°, at ω = {t['omega_rad_s']:g} rad/s, {t['resolution']}), one arm's thrust is "
                f"{thrust}. The swimmer's {t['n_arms']} arms' thrust meets the body's drag "
                f"{t['body_lambda_kg_m']:.3g} U² [N] at V_CFD = {t['V_cfd_m_s']:.4f} m/s"
                + ("" if band is None else f" ({band[0]:.4f} – {band[1]:.4f} with the CFD's band)")
                + f". Each model on the same runs' kinematics balances at: {models}. At Fig. 9's rate the towed CFD "
                f"balances at V/L = {t['fig9_towed_cfd_V_over_L']:.3f} 1/s"
                + ("" if t["fig9_free_cfd_V_over_L_range"] is None else
                   f", a free swimmer ({t['fig9_free_cfd_V_over_L_range'][0]:.3f} – "
                   f"{t['fig9_free_cfd_V_over_L_range'][1]:.3f} 1/s) a little below it by the models' own surge")
                + "; the models' Fig. 9 V/L: " + ", ".join(f"{MODEL_NAMES.get(k, k)} {m['fig9_V_over_L']:.3f}"
                                                         for k, m in t["models"].items()) + " 1/s."]
    return out


def _like_for_like_expected(study: dict) -> dict:
    """Return each arm variant's CFD / law (1) ratios and what the suckers and the layers move."""
    return {"comparisons": [{"variant": c["variant"], "impulsive_cases": c["impulsive_cases"], "case": row["case"],
                             "amplitude_deg": row["amplitude_deg"], "cfd_thrust_30deg_N": row["cfd"]["thrust_30deg_N"],
                             "law1_thrust_30deg_N": row["law1"]["thrust_30deg_N"],
                             "cfd_over_law1": row["cfd_over_law1"]}
                            for c in study.get("comparisons", []) for row in c["sculling"]],
            "shares": [{k: m[k] for k in ("share", "amplitude_deg", "of", "to", "ratio_change", "cfd_change",
                                          "law1_change")} for m in study.get("shares", [])]}


def _like_for_like_section(study: dict) -> list[str]:
    """Return the results page's paragraph on law (1) against each arm variant's own sculling CFD."""
    if not study.get("comparisons"):
        return []
    rows = "; ".join(f"{c['variant']} ({c['case']}, A = {c['amplitude_deg']:g}°) {c['cfd_over_law1']['thrust_30deg_N']:.2f}"
                     for c in study["comparisons"])
    moved = "; ".join(f"the {m['share']} ({m['of']} → {m['to']}, A = {m['amplitude_deg']:g}°) multiply it by "
                      f"{m['ratio_change']['thrust_30deg_N']:.2f} (the CFD's thrust by {m['cfd_change']['thrust_30deg_N']:.2f}, "
                      f"its cycle-mean force by {m['cfd_change']['force_magnitude_N']:.2f}; law (1)'s by "
                      f"{m['law1_change']['thrust_30deg_N']:.2f})" for m in study["shares"])
    return ["", "Law (1) like for like (each arm variant's sculling CFD against law (1) with the λ_N of its own "
            f"impulsive run; `cfd_data/plain-arm/`): the CFD's thrust at ψ = 30° over law (1)'s is {rows}"
            + (f". Between the variants, {moved}." if moved else ".")]


def _pct(x) -> str:
    return f"{100 * x:.0f} %"


def _models_section(m: dict) -> list[str]:
    """Return the README paragraphs on the force models, every held-out run and the swimming under the best."""
    if not m:
        return []
    names = {"law1": "law (1)", "law1+coupling": "law (1) + coupling",
             "law1+coupling+added_mass": "law (1) + coupling + added mass", "wake": "the present wake model",
             "inflow": "the inflow model"}
    c = m["choice"]
    text = ["", f"The force models are sums of terms (docs/model.md section 4) fixed with their runs and goals in "
            f"docs/force-model-protocol.md before any fit. The dynamic inflow, fitted on {', '.join(m['cases'])}: "
            "the entrained fraction α = " + ", ".join(f"{v:.2f}" for v in m["alpha"]) + " and the relaxation length "
            "κ = " + ", ".join(f"{v:.3g}" for v in m["kappa"]) + " of each segment's distance from the base, segments "
            "1 to 10 (their bootstrap intervals, which see the CFD's scatter and not the model's error, are in "
            "`dragfit demo`'s report)."]
    if c.get("passive"):
        text += ["", f"The protocol's rule picks {names.get(c['best'], c['best'])} as the table's best: passive by "
                 f"construction (α ≥ {c['passive']['alpha_min']:.2f}, the coupling's bound met "
                 f"{c['passive']['margin']:.1f} times over); on the impulsive starts the median NRMSE of F_N "
                 + ", ".join(f"{i['case']} {i['median_nrmse_model']:.3f} (law (1) {i['median_nrmse_law1']:.3f})"
                             for i in c["impulsive"])
                 + "; on the training directions the mean whole-force error "
                 + ", ".join(f"{names.get(k, k)} {v:.2f}" for k, v in c["mean_whole_force_error"].items()) + "."]
    missing = [r["folder"] for r in m["held_out"] if r["status"] != "predicted"]
    for r in (r for r in m["held_out"] if r["status"] == "predicted"):
        parts = []
        for name in QUOTED:
            if name in r["models"]:
                e = r["models"][name]
                band = e["band"]["force_relative"]
                spread = "" if band[1] - band[0] < 0.005 else f" [{_pct(band[0])}–{_pct(band[1])}]"
                parts.append(f"{names[name]} {_pct(e['force_relative'])}{spread} / {_pct(e['impulse_power_relative'])} / "
                             f"{_pct(e['impulse_recovery_relative'])}")
        met = [names[n] for n in QUOTED if n in r["models"] and r["models"][n]["goals_met"]["all"]]
        text += ["", f"Held out, {r['folder']} (level {r['level']}), mean force / power impulse / recovery impulse "
                 "errors (the model-form band in brackets): " + "; ".join(parts)
                 + f"; every goal met by {', '.join(met) or 'none of them'}."]
    for s in m["towed"]:
        parts = [f"{names[n]} {'none' if v['V'] is None else format(v['V'], '.4f')}"
                 + ("" if v["error"] is None else f" ({100 * v['error']:+.0f} %)") for n, v in s["speed"].items()]
        text += ["", f"Towed ({s['resolution']}, U = {', '.join(f'{u:g}' for u in s['speeds_m_s'])} m/s): the CFD's "
                 f"self-propulsion speed {'none in range' if s['cfd'] is None else format(s['cfd']['speed_m_s'], '.4f')} "
                 "m/s; each model's on the CFD's kinematics: " + "; ".join(parts) + "."]
    if missing:
        text += ["", "Not run yet: " + ", ".join(f"`{f}`" for f in missing) + " (predicted by the same code when they "
                 "appear in `cfd_data/`)."]
    if m.get("tangential_skill"):
        text += ["", "The tangential law held out (F_T skill against strip theory): " + "; ".join(
            f"{case} law (1) {_skill(s.get('law1'))}, with the coupling {_skill(s.get('law1_coupling'))}"
            for case, s in m["tangential_skill"].items()) + "."]
    f9, f10 = m["fig9"], m["fig10"]
    band = "" if f9["V_over_L_band"] is None else (
        f", model-form band {f9['V_over_L_band'][0]:.3f} – {f9['V_over_L_band'][1]:.3f}")
    text += ["", f"Under {names.get(f9['law'], f9['law'])} the Fig. 9 gait swims at V/L = {f9['V_over_L']:.3f} 1/s "
             f"(95 % {f9['V_over_L_ci'][0]:.3f} – {f9['V_over_L_ci'][1]:.3f}{band}), {f9['change']:+.0%} against law "
             f"(1)'s {f9['law1_V_over_L']:.3f} (95 % {f9['law1_V_over_L_ci'][0]:.3f} – {f9['law1_V_over_L_ci'][1]:.3f}); "
             f"over the Fig. 10 grid the predicted speeds change by {f10['change_min']:+.0%} to "
             f"{f10['change_max']:+.0%} (median {f10['change_median']:+.0%})"
             + ("" if f10.get("band_relative_max") is None else
                f", and the model-form band spans up to {f10['band_relative_max']:.0%} of V/L") + "."]
    return text


def _skill(value) -> str:
    return "n/a" if value is None else f"{value:+.2f}"


def replace_section(text: str, body: str, begin: str = BEGIN, end: str = END) -> str:
    """Return ``text`` with the text between the markers ``begin`` and ``end`` replaced by ``body``."""
    start, stop = text.index(begin) + len(begin), text.index(end)
    return text[:start] + "\n" + body + "\n" + text[stop:]


def section(text: str, begin: str = BEGIN, end: str = END) -> str:
    """Return the text between the markers ``begin`` and ``end``, stripped."""
    return text[text.index(begin) + len(begin):text.index(end)].strip()


def write_expected(cfd_dir=None, expected_path=EXPECTED, readme=README, results=RESULTS) -> dict:
    """Run the demo on ``cfd_dir`` (default the bundled data); write the expected results, the results page's
    section and the README's summary."""
    with tempfile.TemporaryDirectory() as tmp:
        summary = run_demo(Path(tmp) / "report", cfd_dir, progress=lambda text: None)
    expected = expected_results(summary)
    with atomic_write(expected_path) as handle:
        json.dump(expected, handle, indent=1)
        handle.write("\n")
    for path, body, markers in ((results, readme_section(expected), (BEGIN, END)),
                                (readme, readme_summary(expected), (SUMMARY_BEGIN, SUMMARY_END))):
        text = Path(path).read_text(encoding="utf-8")
        with atomic_write(path) as handle:
            handle.write(replace_section(text, body, *markers))
    return expected


def mismatches(found, expected, path: str = "expected", rel: float = 1e-6, abs_tol: float = 1e-12) -> list[str]:
    """Return where the JSON-like tree ``found`` differs from ``expected``: numbers beyond ``rel`` (or
    ``abs_tol``), anything else unequal. The demo is deterministic (fixed seeds); 1e-6 is far below
    the 3-4 digits docs/results.md quotes."""
    if isinstance(expected, dict):
        if not isinstance(found, dict) or set(found) != set(expected):
            return [f"{path}: keys {sorted(set(found) ^ set(expected)) if isinstance(found, dict) else found!r}"]
        return [m for key in expected for m in mismatches(found[key], expected[key], f"{path}.{key}", rel, abs_tol)]
    if isinstance(expected, list):
        if not isinstance(found, list) or len(found) != len(expected):
            return [f"{path}: {found!r} is not a list of {len(expected)}"]
        return [m for k, (a, b) in enumerate(zip(found, expected)) for m in mismatches(a, b, f"{path}[{k}]", rel, abs_tol)]
    if isinstance(expected, float) and isinstance(found, (int, float)) and not isinstance(found, bool):
        return [] if math.isclose(found, expected, rel_tol=rel, abs_tol=abs_tol) else [f"{path}: {found!r} != {expected!r}"]
    return [] if found == expected else [f"{path}: {found!r} != {expected!r}"]


def main(argv=None) -> int:
    """Rewrite the expected numbers, the results page and the README summary, or ``--check`` a demo report."""
    parser = argparse.ArgumentParser(prog=COMMAND, description=__doc__.splitlines()[0])
    parser.add_argument("--check", metavar="REPORT", help="a dragfit demo report folder: compare its summary.json "
                                                          "with the committed expected results; write nothing")
    args = parser.parse_args(argv)
    if args.check:
        summary = json.loads((Path(args.check) / "summary.json").read_text(encoding="utf-8"))
        found = mismatches(expected_results(summary), json.loads(EXPECTED.read_text(encoding="utf-8")))
        for line in found:
            print(f"{args.check}: {line}", file=sys.stderr)
        print(f"{args.check}: {'differs from' if found else 'gives'} {EXPECTED.relative_to(REPO)}", file=sys.stderr)
        return 1 if found else 0
    expected = write_expected()
    print(f"{EXPECTED}: {len(expected['segments'])} segments, r = {expected['tangential_ratio']['default']:.3f}; "
          f"{RESULTS} and {README}'s summary rewritten", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
