"""Release hygiene (issue 19): one version, the licence, the citation, the extras, what the wheel carries.

The build itself (sdist and wheel, ``twine check``, the wheel alone in a new venv running the demo)
is ``tools/check_wheel.sh``, run by ``.ci/run``; these are the checks that need no build.
"""

from __future__ import annotations

import contextlib
import io
import re
import subprocess
import tomllib
from fnmatch import fnmatch
from pathlib import Path

import pytest
import yaml  # mkdocs' dependency, in the test extra

import dragfit
from dragfit.cli import main
from tools.expected_results import mismatches

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
README = (ROOT / "README.md").read_text(encoding="utf-8")


def test_the_version_lives_in_pyproject_and_dragfit_version_prints_it():
    version = PYPROJECT["project"]["version"]
    assert dragfit.__version__ == version, "reinstall (pip install -e .): the metadata are older than pyproject.toml"
    out = io.StringIO()
    with contextlib.redirect_stdout(out), pytest.raises(SystemExit) as done:
        main(["--version"])
    assert done.value.code == 0 and out.getvalue().strip() == f"dragfit {version}"
    # written nowhere else that a release would have to edit
    for path in ("dragfit/__init__.py", "CITATION.cff", "CHANGELOG.md", "tools/check_wheel.sh", ".ci/run"):
        text = (ROOT / path).read_text(encoding="utf-8")
        assert path == "CHANGELOG.md" or version not in text, path
    assert f"## [{version}]" in (ROOT / "CHANGELOG.md").read_text(encoding="utf-8")


def test_the_licence_file_is_the_declared_licence():
    assert PYPROJECT["project"]["license"] == "BSD-3-Clause"
    assert PYPROJECT["project"]["license-files"] == ["LICENSE"]
    text = (ROOT / "LICENSE").read_text(encoding="utf-8")
    assert text.startswith("BSD 3-Clause License") and "Neither the name of the copyright holder" in text


def test_citation_names_the_paper_the_readme_cites():
    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text(encoding="utf-8"))
    assert cff["cff-version"] == "1.2.0" and cff["type"] == "software" and cff["license"] == "BSD-3-Clause"
    paper = cff["preferred-citation"]
    assert paper["type"] == "conference-paper" and paper["year"] == 2012 and "ICRA" in paper["conference"]["name"]
    citing = README.split("\n## Citing\n", 1)[1]
    assert paper["title"].lower() in " ".join(citing.split()).lower()
    for author in paper["authors"]:
        assert author["family-names"] in citing, author


def test_extras_are_named_for_a_wheel_and_for_a_clone():
    extras = PYPROJECT["project"]["optional-dependencies"]
    assert {"test", "mujoco", "dask", "docs", "release"} <= set(extras)
    assert {"build", "twine"} <= {re.split(r"[<>=\[ ]", r)[0] for r in extras["release"]}
    assert "pip install 'dragfit[mujoco]'" in README and "pip install -e '.[mujoco]'" in README


def test_the_package_data_reach_the_wheel():
    # setuptools ships what package-data names (globs as glob(recursive=True) reads them): the
    # bundled table, the schema and every compact CFD file must match one, or a wheel would run
    # without them (tools/check_wheel.sh then runs the demo from one)
    data = PYPROJECT["tool"]["setuptools"]["package-data"]
    tracked = subprocess.run(["git", "ls-files", "-z", "dragfit"], cwd=ROOT, capture_output=True, check=True).stdout
    files = [ROOT / name for name in tracked.decode().split("\0") if name and not name.endswith(".py")]
    assert any(p.suffix == ".nc" for p in files) and any(p.name == "bundled.json" for p in files)
    for path in files:
        assert any(_shipped(path, package, glob) for package, globs in data.items() for glob in globs), path


def _shipped(path: Path, package: str, glob: str) -> bool:
    root = ROOT.joinpath(*package.split("."))
    if not path.is_relative_to(root):
        return False
    relative = path.relative_to(root).as_posix()
    return fnmatch(relative, glob) or fnmatch(relative, glob.removeprefix("**/"))


def test_the_expected_numbers_check_can_fail():
    # the comparison behind tests/demo and the wheel's demo check (tools/expected_results.py --check)
    expected = {"r": 2.519384781618705, "cases": ["straight-k-1"], "ci": [1.5, 3.5], "n": 10}
    assert mismatches(dict(expected), expected) == []
    assert mismatches({**expected, "r": 2.519384781618705 * (1 + 1e-9)}, expected) == []  # round-off
    assert mismatches({**expected, "r": 2.52}, expected) == ["expected.r: 2.52 != 2.519384781618705"]
    assert mismatches({**expected, "ci": [1.5]}, expected) and mismatches({**expected, "n": 11}, expected)
    assert mismatches({k: v for k, v in expected.items() if k != "n"}, expected) == ["expected: keys ['n']"]


def _bash_blocks(section: str) -> list[str]:
    text = README.split(f"\n## {section}\n", 1)[1].split("\n## ", 1)[0]
    return re.findall(r"^```bash\n(.*?)^```$", text, re.M | re.S)


def test_the_fresh_machine_commands_make_a_venv_and_ci_runs_them():
    # PEP 668: Debian's and Ubuntu's own python3 refuse `pip install` outside a virtual environment, so the
    # README's first commands make one, and say which Python they need; .ci/run runs the same commands
    first, tests = _bash_blocks("Two commands on a fresh machine")
    assert first.splitlines()[0] == "python3 -m venv .venv && . .venv/bin/activate"
    assert first.splitlines()[1].startswith("python3 -m pip install -e . && dragfit demo")
    assert tests.strip() == "python3 -m pip install -e '.[test]' && python3 -m pytest"
    minimum = PYPROJECT["project"]["requires-python"].removeprefix(">=")
    assert minimum == "3.11" and f"Python {minimum} or newer" in README
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert "python3 -m venv .venv" in ci and ". .venv/bin/activate" in ci and "sys.version_info < (3, 11)" in ci
    assert ci.index(". .venv/bin/activate") < ci.index("python3 -m pip install -q -e '.[test,release]'")
    # its two parts are the README's test command, each test once
    assert 'python3 -m pytest -m "not openfoam and not slow"' in ci and 'python3 -m pytest -m "openfoam or slow"' in ci
    assert "/.venv/" in (ROOT / ".gitignore").read_text(encoding="utf-8").splitlines()
