"""The figure writers produce real PNGs (non-blank, sensible size) atomically."""

import math

import matplotlib.image as mpimg
import numpy as np
import pytest

from dragfit.sim import swim, tether
from dragfit.sim import figures
from dragfit.sim.gaits import FIG9, FIG12
from dragfit.sim.sweep import run_sweep

deg = math.radians


def _check_png(path):
    img = mpimg.imread(path)
    assert img.shape[0] > 300 and img.shape[1] > 500
    assert img[..., :3].std() > 0.05          # not a blank canvas
    assert list(path.parent.glob(".*tmp*")) == []


@pytest.fixture(scope="module")
def run9(strip):
    return swim(FIG9, coefficients=strip)


def test_run_figures(tmp_path, run9, strip):
    _check_png(figures.plot_velocity(run9, tmp_path / "v.png"))
    _check_png(figures.plot_snapshots(run9, tmp_path / "s.png"))
    _check_png(figures.plot_snapshots(swim(FIG12, coefficients=strip), tmp_path / "s12.png"))
    _check_png(figures.plot_tethered_force(tether(FIG9, coefficients=strip), tmp_path / "f.png"))


def test_snapshots_fall_in_the_last_period_and_carry_the_recorded_velocity(run9):
    # The six instants lie three in the power stroke (first T/7) and three in the recovery of the last
    # period; the body's arrow is the recorded body velocity at that sample.
    from dragfit.sim.swim import snapshot

    T = FIG9.period
    times = figures.snapshot_times(run9)
    start = run9.time[-1] + run9.time[1] - T
    phase = (times - start) / T
    assert np.all(phase[:3] < 1 / 7) and np.all((phase[3:] > 1 / 7) & (phase[3:] < 1))
    snap = snapshot(run9, times)
    i = np.searchsorted(run9.time, snap["time"])
    np.testing.assert_allclose(snap["velocity"][:, 0], run9.velocity[i, :2], rtol=1e-12)


def test_sweep_figures(tmp_path, strip):
    small = {"amplitude": np.radians([10.0, 20.0]), "offset": np.radians([20.0, 30.0]), "omega": np.radians([40.0, 60.0])}
    _check_png(figures.plot_sweep(run_sweep(small, coefficients=strip), tmp_path)[0])
    und = run_sweep({"amplitude": [deg(5)], "offset": [deg(20)], "omega": [deg(40)], "B": [deg(5), deg(10)],
                     "k": [0.4, 0.8]}, "undulation", coefficients=strip)
    _check_png(figures.plot_fig11(und, tmp_path / "f11.png", 0.48))
    teth = run_sweep({"amplitude": np.radians([10.0, 20.0]), "offset": np.radians([20.0, 30.0]), "omega": [1.0]},
                     coefficients=strip, tethered=True)
    paths = figures.plot_sweep(teth, tmp_path)
    assert paths[0].name == "tethered_force_vs_offset.png"
    _check_png(paths[0])
