"""The hostile workspace: real inputs (a bundled OpenFOAM case, its forces dataset, the bundled
table, the hand-written fixtures) and the hostile ones of issue 13 built from them.

Built once per session; every command of the suite that is refused must leave it exactly as
it was (tests compare :func:`harness.snapshot` before and after), so sharing it is part of
what is tested.
"""

from __future__ import annotations

import json
import os
import shutil
import warnings
from pathlib import Path

import pytest

from dragfit.cfd import ingest, write_forces
from dragfit.coefficients import strip_theory_table, write_table
from dragfit.geometry import ArmParameters

ROOT = Path(__file__).resolve().parents[2]
FIXTURES = ROOT / "tests" / "fixtures" / "cfd"
BUNDLED = ROOT / "dragfit" / "coefficients" / "data" / "bundled.json"


def _truncate_case(case: Path, fraction: float) -> None:
    """Keep the header and the first ``fraction`` of the data lines of every force file: a stopped run."""
    for path in (case / "postProcessing").rglob("*.dat"):
        lines = path.read_text().splitlines(keepends=True)
        header = [ln for ln in lines if ln.startswith("#")]
        data = [ln for ln in lines if not ln.startswith("#")]
        path.write_text("".join(header + data[: max(2, int(len(data) * fraction))]))


def _table(doc: dict, path: Path) -> Path:
    path.write_text(json.dumps(doc, indent=1))
    return path


@pytest.fixture(scope="session")
def workspace(tmp_path_factory) -> Path:
    ws = tmp_path_factory.mktemp("hostile")
    shutil.copytree(ROOT / "cfd_data" / "straight-1rad", ws / "straight")
    shutil.copytree(ROOT / "cfd_data" / "straight-1rad", ws / "stopped")
    _truncate_case(ws / "stopped", 0.07)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the base cap maps to no segment, by design
        write_forces(ingest([ws / "straight"]), ws / "straight.nc")
        write_forces(ingest([ws / "straight"], case="renamed"), ws / "renamed.nc")  # the same run, another name
        write_forces(ingest([ws / "stopped"]), ws / "stopped.nc")
    shutil.copy(FIXTURES / "fluent_transient_step0.out", ws / "report.out")
    shutil.copy(FIXTURES / "fluent_transient_step0.out", ws / "report-copy.out")  # the same export, renamed
    shutil.copy(FIXTURES / "geometry_two_segments.json", ws / "geometry.json")
    shutil.copy(BUNDLED, ws / "table.json")
    doc = json.loads(BUNDLED.read_text())
    huge = json.loads(BUNDLED.read_text())
    huge["segments"][0]["lambda_N"] = 1e300
    _table(huge, ws / "huge-lambda.json")
    # a sound table of a 9-segment arm (the bundled one cut to 9 rows no longer covers its arm)
    write_table(strip_theory_table(ArmParameters(n_segments=9)), ws / "nine-segments.json")
    (ws / "deep.json").write_text("[" * 100_000 + "]" * 100_000)
    os.symlink("loop-b.out", ws / "loop-a.out")
    os.symlink("loop-a.out", ws / "loop-b.out")
    (ws / "notes.txt").write_text("the user's own notes\n")
    (ws / "folder").mkdir()
    (ws / "folder" / "keep.txt").write_text("keep\n")
    os.symlink("straight", ws / "link-to-case")
    assert doc["arm"]["n_segments"] == 10
    return ws
