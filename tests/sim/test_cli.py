"""``dragfit simulate`` and ``dragfit sweep`` (docs/cli.md): options, --json, outputs, errors."""

import json

import numpy as np
import pytest
import xarray as xr

from dragfit.cli import main
from dragfit.sim import swim, tether
from dragfit.sim.gaits import FIG9, FIG12
from tests.roundoff import ulps

BASE = ["--coefficients", "strip", "--amplitude", "20", "--offset", "30", "--omega", "40deg/s"]


def _json(capsys, argv):
    assert main(argv) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1
    return json.loads(out[0])


def test_simulate_json_matches_the_api(capsys, strip, tmp_path):
    got = _json(capsys, ["simulate", *BASE, "--json", "--out", str(tmp_path / "run.nc"), "--plots", str(tmp_path / "p")])
    ref = swim(FIG9, coefficients=strip)
    assert got["V_over_L"] == ref.V_over_L and got["V"] == ref.V
    assert got["cycles"] == ref.cycles and got["converged"] is True
    ds = xr.open_dataset(tmp_path / "run.nc", engine="h5netcdf")
    assert ds.attrs["schema"] == "dragfit.run/1" and ds["v_x"].attrs["units"] == "m/s"
    assert ds.attrs["V_over_L"] == ref.V_over_L  # exact: the same run's float64, in the file
    frame = ref.to_pandas()
    # a short single run is integrated on numpy (dragfit.cli.simulate.QUICK_STEPS), swim() on the
    # compiled kernel: the two engines agree to 1e-12 (tests/sim/test_dynamics.py), of the largest speed
    # where v_x crosses zero
    ref_v = frame["v_x_m_s"].to_numpy()
    np.testing.assert_allclose(ds["v_x"].values, ref_v, rtol=1e-12, atol=1e-12 * np.abs(ref_v).max())
    for name in ("velocity.png", "snapshots.png"):
        assert (tmp_path / "p" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_simulate_undulation_and_tethered(capsys, strip):
    und = _json(capsys, ["simulate", "--coefficients", "strip", "--gait", "undulation", "--amplitude", "5",
                         "--offset", "20", "--omega", "40deg/s", "--B", "10", "--k", "0.8", "--chi", "20", "--json"])
    # the same integration of the same gait, whose angles come from the options (a degree may convert in
    # another order, a last bit the integration carries): 1e-12, the engines' own agreement (test_dynamics.py)
    assert und["V_over_L"] == pytest.approx(swim(FIG12, coefficients=strip).V_over_L, rel=1e-12)
    assert und["direction"] == "tip"
    teth = _json(capsys, ["simulate", *BASE, "--tethered", "--json"])
    assert teth["mean_axial_force"] == pytest.approx(tether(FIG9, coefficients=strip).mean_axial_force, rel=1e-12)


def test_simulate_towed_reports_every_model_and_matches_the_api(capsys, strip):
    got = _json(capsys, ["simulate", *BASE, "--towed", "6cm/s", "--json"])
    assert got["towed_speed"] == pytest.approx(0.06, rel=ulps(2)) and list(got["models"]) == ["law1"]
    ref = tether(FIG9, coefficients=strip, towed=0.06)
    row = got["models"]["law1"]
    assert row["whole_N"] == ref.mean_force[0] and row["arms_N"] + row["body_N"] == pytest.approx(row["whole_N"])
    assert row["body_N"] == pytest.approx(-0.19 * 0.06 ** 2, rel=1e-12)  # the block's drag, -lambda U^2
    zero = _json(capsys, ["simulate", *BASE, "--towed", "0", "--json"])["models"]["law1"]
    assert zero["whole_N"] == pytest.approx(tether(FIG9, coefficients=strip).mean_axial_force, rel=1e-12)
    # the bundled table carries more models: every one is reported, the table's best first
    bundled = _json(capsys, ["simulate", "--amplitude", "20", "--offset", "30", "--omega", "40deg/s",
                             "--towed", "0.05", "--json"])
    assert list(bundled["models"])[0] == "inflow" and {"law1", "law1+coupling"} <= set(bundled["models"])


@pytest.mark.parametrize("argv, message", [
    (["simulate", *BASE, "--towed", "-0.1"], "--towed: expected a towing speed >= 0"),
    (["simulate", *BASE, "--towed", "nan"], "--towed: expected a finite number"),
    (["simulate", *BASE, "--towed", "1km/s"], "--towed: unknown unit"),
    (["simulate", *BASE, "--towed", "0.1", "--tethered"], "--towed: not with --tethered"),
    (["simulate", *BASE, "--amplitude", "abc"], "--amplitude"),
    (["simulate", *BASE, "--omega", "-5"], "--omega"),
    (["simulate", *BASE, "--B", "10"], "--B"),
    (["simulate", *BASE, "--gait", "undulation", "--B", "10"], "--k"),
    (["simulate", *BASE, "--steps", "100"], "--steps"),
    (["simulate", *BASE, "--coefficients", "missing.json"], "missing.json"),
    (["sweep", *BASE, "--offset", "10:x"], "--offset"),
    (["sweep", *BASE, "--workers", "2", "--scheduler", "tcp://x:1"], "not allowed"),
    (["sweep", *BASE, "--workers", "0"], "--workers"),
])
def test_bad_input_is_one_line_exit_2_and_no_output(capsys, tmp_path, argv, message):
    out = tmp_path / "o.nc"
    assert main([*argv, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("dragfit: error: ") and message in err[0]
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_sweep_json_lists_runs_and_writes_netcdf(capsys, strip, tmp_path):
    got = _json(capsys, ["sweep", "--coefficients", "strip", "--amplitude", "10,20", "--offset", "20:30:10",
                         "--omega", "40deg/s", "--out", str(tmp_path / "s.nc"), "--json", "--plots", str(tmp_path / "p")])
    assert got["n_runs"] == 4 and len(got["runs"]) == 4
    run = next(r for r in got["runs"] if r["amplitude_deg"] == pytest.approx(20) and r["offset_deg"] == pytest.approx(30))
    assert run["V_over_L"] == swim(FIG9, coefficients=strip).V_over_L
    ds = xr.open_dataset(tmp_path / "s.nc", engine="h5netcdf")
    assert ds["V_over_L"].shape == (2, 2, 1)
    assert np.all(ds["converged"].values == 1)
    assert all(p.endswith(".png") for p in got["plots"])


def test_help_documents_units_and_the_strip_table(capsys):
    for cmd in ("simulate", "sweep"):
        with pytest.raises(SystemExit):
            main([cmd, "--help"])
        text = capsys.readouterr().out
        assert "strip" in text and "deg" in text and "bundled" in text


def test_sweep_on_a_dask_scheduler(capsys, strip, tmp_path):
    # --scheduler ADDRESS: the same grid on a one-worker in-process cluster gives the same numbers.
    from dask.distributed import LocalCluster

    argv = ["sweep", "--coefficients", "strip", "--amplitude", "10,20", "--offset", "30", "--omega", "40deg/s", "--json"]
    local = _json(capsys, [*argv, "--out", str(tmp_path / "a.nc")])
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False, dashboard_address=None) as cluster:
        remote = _json(capsys, [*argv, "--out", str(tmp_path / "b.nc"), "--scheduler", cluster.scheduler_address])
    assert [r["V"] for r in remote["runs"]] == [r["V"] for r in local["runs"]]


def test_unreachable_scheduler_is_an_input_error(capsys, tmp_path):
    argv = ["sweep", *BASE, "--scheduler", "tcp://127.0.0.1:9", "--out", str(tmp_path / "x.nc")]
    from dragfit.sim import sweep

    old = sweep._CONNECT_TIMEOUT_S
    sweep._CONNECT_TIMEOUT_S = 2
    try:
        assert main(argv) == 2
    finally:
        sweep._CONNECT_TIMEOUT_S = old
    err = capsys.readouterr().err
    assert "--scheduler tcp://127.0.0.1:9" in err and not (tmp_path / "x.nc").exists()


def test_simulate_says_which_model_ran_its_added_mass_and_why(capsys):
    from dragfit.coefficients import load_table

    # docs/cli.md: the bundled table runs its best model (a sum of terms with the table's added mass); a table without laws runs law (1). The tour's two tables of the same lambda gave 0.298 and
    # 0.376 with no hint why, and --added-mass none and table the same speed in silence.
    fig9 = ["simulate", "--amplitude", "20", "--offset", "30", "--omega", "40deg/s", "--json"]
    runs = {}
    for label, extra in (("default", []), ("none", ["--added-mass", "none"]), ("table", ["--added-mass", "table"]),
                         ("strip", ["--coefficients", "strip"])):
        assert main([*fig9, *extra]) == 0
        out, err = capsys.readouterr()
        runs[label] = json.loads(out), err.splitlines()
    summary, err = runs["default"]
    best = summary["law"]
    assert best == load_table("bundled").laws["best"] and summary["added_mass"] == "model"
    assert "the table's best (its laws.best" in summary["law_choice"]
    assert f"dragfit simulate: model {best}: the table's best" in err[0] and "the table's added_mass_N" in err[0]
    assert not [line for line in err if "warning" in line]
    for label, words in (("none", f"--added-mass none: nothing is added, and the {best} model keeps its own"),
                         ("table", f"--added-mass table: the {best} model's own added mass is the table's already")):
        assert runs[label][0]["V_over_L"] == summary["V_over_L"]  # the same run, and now it says so
        assert [line for line in runs[label][1] if line.startswith("dragfit: warning: ")] == \
            [next(line for line in runs[label][1] if words in line)]
    strip, err = runs["strip"]
    assert strip["law"] == "law1" and strip["law_choice"] == "law (1), the paper's: the table carries no other model"
    assert strip["added_mass_note"] == "none"
