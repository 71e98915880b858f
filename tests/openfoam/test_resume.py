"""`dragfit cfd run --resume` on the real solver (docs/cfd.md, "Checkpoints and resuming").

The smoke case (the plain arm, 5 deg at 1 rad/s: 49 steps, checkpoints every quarter of the run)
is run twice from the same set-up: once straight through, once stopped by SIGINT after its
second checkpoint and resumed. The resumed run must give the uninterrupted run's forces, with
the rows the stopped attempt computed after its last checkpoint computed again, its steps
adding up, a log per attempt and no meshing. About 2 CPU-minutes: two smoke meshes, 49 + ~30 +
~25 solver steps.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import pytest

from dragfit.cfd.ingest import ingest
from dragfit.cli import main
from tests.signals import default_signals

pytestmark = pytest.mark.openfoam

SMOKE = ["straight", "--omega", "1", "--resolution", "smoke", "--set", "n_sucker_pairs=0", "--no-layers",
         "--sweep", "5"]
ENV = {**os.environ, "PYTHONPATH": str(Path(__file__).resolve().parents[2])}


def stop_after(case: Path, t_stop: float) -> subprocess.CompletedProcess:
    """Run ``dragfit cfd run CASE``, send SIGINT once the solver passes ``t_stop`` [s]; return its stderr and code."""
    proc = subprocess.Popen([sys.executable, "-m", "dragfit", "cfd", "run", str(case)], stderr=subprocess.PIPE,
                            text=True, env=ENV, preexec_fn=default_signals)
    lines, deadline = [], time.monotonic() + 300
    for line in proc.stderr:
        lines.append(line)
        if line.startswith("pimpleFoam: t = ") and float(line.split()[3]) > t_stop or time.monotonic() > deadline:
            break
    proc.send_signal(signal.SIGINT)
    lines.append(proc.stderr.read())
    proc.stderr.close()
    return subprocess.CompletedProcess(proc.args, proc.wait(timeout=60), stderr="".join(lines))


def test_a_stopped_run_resumes_to_the_forces_of_an_uninterrupted_one(tmp_path):
    straight, stopped = tmp_path / "straight", tmp_path / "stopped"
    for case in (straight, stopped):
        assert main(["cfd", "setup", *SMOKE, "--out", str(case)]) == 0
    assert main(["cfd", "run", str(straight)]) == 0
    manifest = json.loads((stopped / "dragfit-case.json").read_text())
    interval = manifest["checkpoint_interval_s"]
    run = stop_after(stopped, 2.2 * interval)  # past the second checkpoint, before the third
    assert run.returncode == 130, run.stderr
    assert f"resumable from its latest checkpoint: dragfit cfd run {stopped} --resume" in run.stderr
    first = json.loads((stopped / "dragfit-run.json").read_text())
    assert first["complete"] is False and first["attempts"][0]["outcome"] == "interrupted"
    meshed = (stopped / "constant" / "polyMesh" / "points").stat().st_mtime_ns

    resumed = subprocess.run([sys.executable, "-m", "dragfit", "cfd", "run", str(stopped), "--resume"],
                             capture_output=True, text=True, env=ENV, timeout=300)
    assert resumed.returncode == 0, resumed.stderr
    assert "snappyHexMesh" not in resumed.stderr  # never meshed again
    assert (stopped / "constant" / "polyMesh" / "points").stat().st_mtime_ns == meshed
    assert "startFrom       startTime;" in (stopped / "system" / "controlDict").read_text()  # as set up
    summary = json.loads((stopped / "dragfit-run.json").read_text())
    reference = json.loads((straight / "dragfit-run.json").read_text())
    a1, a2 = summary["attempts"]
    assert (a1["log"], a2["log"]) == ("log.pimpleFoam", "log.pimpleFoam.1")
    # from the latest checkpoint before the stop (the progress lines come every 2 s, so the stop may fall
    # after the third), not from t = 0
    latest = interval * (first["interrupted_at_s"] // interval)
    assert latest >= 2 * interval * (1 - 1e-9)
    assert a2["start_time_s"] == pytest.approx(latest, rel=1e-6)
    # the steps add up: the second attempt continues the first's time index from its checkpoint
    assert summary["complete"] is True
    assert a2["start_step"] + a2["steps"] == summary["steps"] == reference["steps"]
    assert summary["solver_steps_run"] == a1["steps"] + a2["steps"] > reference["steps"]
    assert summary["cpu_s"] > a1["cpu_s"] + a2["cpu_s"]  # both attempts' CPU and the meshing's counted

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        a, b = ingest([straight]), ingest([stopped])
    assert not [w for w in caught if "incomplete" in str(w.message)]
    ta, tb = a["time"].values, b["time"].values
    print(f"resumed vs uninterrupted: max |dt| = {np.abs(ta - tb).max():.3g} s")
    # the same steps, the restart's rows merged in; force.dat writes times to 8 significant digits, and the
    # restarted run's times, summed from the checkpoint's full-precision time, may round the other way
    assert ta.shape == tb.shape and np.allclose(ta, tb, rtol=2e-8, atol=0)
    fa, fb = a["force"].values, b["force"].values
    scale = np.abs(fa).max()
    difference = np.abs(fa - fb).max() / scale
    print(f"resumed vs uninterrupted: max |dF| / max |F| = {difference:.3g}")
    # Measured 3.3e-7 (and the times within 1e-9 s): the fields are written in binary at full precision, U_0 and
    # Uf_0 with them, but not every old-time state (phi's, the mesh fluxes' before the last step), so the steps
    # after the restart start from a state a rounding away and the linear solvers (p to 1e-6, relTol 0.01 before
    # the final corrector) take it from there. 1e-5 is 30 times the measured difference and a thousand times
    # below what a mesh level moves (a few %, docs/cfd.md): a resume from the wrong time, without the old-time
    # fields (an Euler first step) or with rows lost or doubled fails it.
    assert difference < 1e-5
