"""The README's tour runs exactly as written, in order, from a fresh copy of the repository, and
leaves every tracked file as it was (issue 14).

The copy holds exactly the tracked files (what a clone holds, at this checkout's state) in a
new git repository; the README's ``bash`` blocks of the tour are run as one script with
``set -euo pipefail`` in its root, by the `dragfit` on PATH with this copy first on PYTHONPATH.
The tour runs the OpenFOAM solver at the smoke level, 2-4 minutes on 2 cores.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
pytestmark = pytest.mark.openfoam


def tour_blocks(readme: str, title: str = "A five-minute tour") -> list[str]:
    """Return the ``bash`` code blocks of the README section ``title``, in order."""
    section = readme.split(f"\n## {title}\n", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"^```bash\n(.*?)^```$", section, re.M | re.S)


#: The README's other runnable section: a user's own arm, run after the tour in the same copy.
OWN_ARM = "Bring your own arm: CAD surface, one wall patch, MuJoCo"


def fresh_copy(dest: Path) -> Path:
    """Copy the tracked files of this checkout into ``dest`` and commit them in a new repository."""
    files = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True).stdout
    for name in filter(None, files.decode().split("\0")):
        if (ROOT / name).is_file():
            (dest / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / name, dest / name)
    git = ["git", "-c", "user.name=tour", "-c", "user.email=tour@localhost"]
    for argv in (["init", "-q"], ["add", "-A"], ["commit", "-q", "-m", "copy"]):
        subprocess.run(git + argv, cwd=dest, check=True)
    return dest


def test_tour_blocks_are_found():
    blocks = tour_blocks((ROOT / "README.md").read_text(encoding="utf-8"))
    text = "\n".join(blocks)
    assert len(blocks) == 6 and "cfd run" in text and "identify" in text and "validate" in text
    assert "simulate" in text.split("validate", 1)[1]  # ends with a validation and a swim


def test_readme_tour_runs_as_written_and_touches_no_tracked_file(tmp_path):
    repo = fresh_copy(tmp_path / "clone")
    readme = (repo / "README.md").read_text(encoding="utf-8")
    script = "set -euo pipefail\n" + "\n".join(tour_blocks(readme) + tour_blocks(readme, OWN_ARM))
    env = {**os.environ, "PYTHONPATH": str(repo)}
    run = subprocess.run(["bash", "-c", script], cwd=repo, env=env, capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stderr[-4000:]
    status = subprocess.run(["git", "status", "--porcelain"], cwd=repo, capture_output=True, text=True, check=True)
    assert status.stdout == ""  # no tracked file changed, nothing outside the ignored dragfit-tour/
    tour = repo / "dragfit-tour"
    for name in ("meshes/concave.stl", "straight-smoke/dragfit-run.json", "straight-smoke.nc", "coefficients.json",
                 "coefficients.csv", "figures/fig7_lambda_N_norm.png", "validation/validation.md",
                 "run/velocity.png", "sweep.nc", "added-mass.json", "sculling-report/validation.md"):
        assert (tour / name).stat().st_size > 0, name
    for name in ("byo/myarm/straight.json", "byo/myarm.nc", "byo/myarm5.nc", "byo/myarm-table.json",
                 "byo/myarm-mujoco/swimmer.xml"):
        assert (tour / name).stat().st_size > 0, name
    # the printed table: one row per segment, its source column cfd or extrapolated
    rows = [line.split(",") for line in run.stdout.splitlines() if re.match(r"^\d+,", line)]
    assert [int(r[0]) for r in rows] == list(range(1, 11)) and {r[3] for r in rows} == {"cfd", "extrapolated"}
    assert '"V_over_L"' in run.stdout and '"mean_axial_force"' in run.stdout
