"""`dragfit cfd collect` on folders that are not finished runs: one-line errors, nothing written.

The successful path runs on a real OpenFOAM case in tests/openfoam/test_smoke_case.py.
"""

from __future__ import annotations

import json

import pytest

from dragfit.cli import main


@pytest.mark.parametrize("summary, message", [(None, "dragfit-run.json: no such file"),
                                              ({"cells": 10}, "the run did not finish"),
                                              ({"cells": 10, "steps": 5}, "run/system: missing")])
def test_collect_of_an_unfinished_run_is_a_clear_error(tmp_path, capsys, summary, message):
    case = tmp_path / "run"
    case.mkdir()
    if summary is not None:
        (case / "dragfit-run.json").write_text(json.dumps(summary))
    dest = tmp_path / "cfd_data" / "run"
    assert main(["cfd", "collect", str(case), "--out", str(dest)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("dragfit: error: ") and message in err and err.count("\n") == 1
    parent = tmp_path / "cfd_data"
    assert not dest.exists() and (not parent.exists() or list(parent.iterdir()) == [])  # no half-written copy
