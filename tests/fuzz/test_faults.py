"""Faults in the middle of a command: signals during a write, a full disk, a result that is NaN,
library warnings around the error line (issue 13, "Leftovers")."""

from __future__ import annotations

import errno
import os
import signal
import subprocess
import sys
import warnings

import pytest

from dragfit.atomic import atomic_write
from dragfit.errors import DragfitWarning, InputError, OutputError
from tests.fuzz.harness import ROOT, assert_refused, run_inprocess, snapshot
from tests.signals import default_signals

#: Runs the real CLI, but holds every atomic write for a minute after its temporary file is
#: complete and before the rename: the moment a signal used to leave ``.NAME.XXXX.tmp.nc`` behind.
_SLOW_WRITER = r"""
import contextlib, sys, time
import dragfit.atomic as atomic
real = atomic.atomic_path
@contextlib.contextmanager
def held(path, *args, **kwargs):
    with real(path, *args, **kwargs) as tmp:
        yield tmp
        print("written", flush=True)
        time.sleep(60)
atomic.atomic_path = held
from dragfit.cli import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP, signal.SIGINT], ids=["TERM", "HUP", "INT"])
def test_a_signal_during_a_write_leaves_no_temporary_file(workspace, tmp_path, signum):
    """SIGTERM and SIGHUP clean up as SIGINT does: exit 128 + N, one line, the folder as before."""
    out = tmp_path / "out"
    out.mkdir()
    argv = ["ingest", str(workspace / "report.out"), "--config", "straight", "--omega", "1", "--geometry",
            str(workspace / "geometry.json"), "--out", str(out / "forces.nc")]
    proc = subprocess.Popen([sys.executable, "-c", _SLOW_WRITER, *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env={**os.environ, "PYTHONPATH": str(ROOT)}, preexec_fn=default_signals)
    try:
        assert proc.stdout.readline().strip() == "written"
        assert len(os.listdir(out)) == 1 and os.listdir(out)[0].startswith(".forces.")  # the temporary file
        proc.send_signal(signum)
        _, err = proc.communicate(timeout=30)
    finally:
        proc.kill()
    assert proc.returncode == (130 if signum == signal.SIGINT else 128 + signum), err
    assert len(err.strip().splitlines()) == 1 and err.startswith(("dragfit: terminated", "dragfit: interrupted")), err
    assert os.listdir(out) == []


def test_full_disk_is_one_line_and_no_temporary_file(tmp_path):
    """ENOSPC while writing: an OutputError naming the file, and the temporary file removed."""
    with pytest.raises(OutputError, match=r"out.json: cannot write: no space left on the device \(disk full\)"):
        with atomic_write(tmp_path / "out.json") as handle:
            handle.write("{")
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    assert os.listdir(tmp_path) == []


def test_non_finite_sweep_writes_nothing(workspace, monkeypatch):
    """A sweep whose results hold a NaN is refused before its NetCDF is written (it once was left behind)."""
    import dragfit.sim.sweep as sweep

    real = sweep.runs_list
    monkeypatch.setattr(sweep, "runs_list", lambda ds: [{**row, "V": float("nan")} for row in real(ds)])
    before = snapshot(workspace)
    outcome = run_inprocess(["sweep", "--amplitude", "20", "--offset", "30", "--omega", "40deg/s", "--out",
                             workspace / "s.nc", "--json"], cwd=workspace)
    assert_refused(outcome, before, snapshot(workspace), expect="not finite", progress=True)


def _warn_then(result):
    def load_table(name):
        warnings.warn("overflow encountered in multiply", RuntimeWarning)
        warnings.warn("a note for the user", DragfitWarning)
        if isinstance(result, Exception):
            raise result
        return result

    return load_table


def test_library_warnings_never_surround_the_error_line(monkeypatch):
    """numpy-style warnings before an error: one line without --debug; with --debug they are shown."""
    import dragfit.coefficients as coefficients

    monkeypatch.setattr(coefficients, "load_table", _warn_then(InputError("table.json: field 'x': bad")))
    argv = ["simulate", "--amplitude", "20", "--offset", "30", "--omega", "40deg/s"]
    outcome = run_inprocess(argv)
    assert outcome.code == 2 and outcome.lines == ["dragfit: error: table.json: field 'x': bad"]
    debug = run_inprocess(["--debug", *argv])
    assert debug.code == 2 and "RuntimeWarning" in debug.err and "overflow" in debug.err


def test_dragfit_warnings_are_shown_after_success(monkeypatch):
    """A command that succeeds prints dragfit's own warnings as one line each, and not numpy's."""
    import dragfit.coefficients as coefficients

    table = coefficients.load_table("bundled")
    monkeypatch.setattr(coefficients, "load_table", _warn_then(table))
    outcome = run_inprocess(["simulate", "--amplitude", "20", "--offset", "30", "--omega", "40deg/s"])
    assert outcome.code == 0, outcome.err
    assert "dragfit: warning: a note for the user" in outcome.lines
    assert "overflow" not in outcome.err
