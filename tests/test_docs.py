"""The user documentation travels with the repository and builds (issue 14).

Checks: `mkdocs build --strict` succeeds (and fails on a broken link, so the check can fail);
the generated pages (command line, notebooks) equal what their generators write now; no page
and no README link points outside the repository; every relative link of the README resolves.
"""

from __future__ import annotations

import importlib.util
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PAGES = sorted(DOCS.rglob("*.md"))


def mkdocs_build(config_dir: Path, site: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-d", str(site)],
                          cwd=config_dir, capture_output=True, text=True, timeout=120)


def test_site_builds_strictly(tmp_path):
    run = mkdocs_build(ROOT, tmp_path / "site")
    assert run.returncode == 0, run.stderr
    for page in ("index.html", "model/index.html", "cli/index.html", "notebooks/03_swimming/index.html"):
        assert (tmp_path / "site" / page).is_file(), page


def test_a_broken_link_fails_the_build(tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(DOCS, copy / "docs")
    shutil.copy(ROOT / "mkdocs.yml", copy / "mkdocs.yml")
    page = copy / "docs" / "model.md"
    page.write_text(page.read_text(encoding="utf-8") + "\nSee [the formats](formatz.md).\n", encoding="utf-8")
    run = mkdocs_build(copy, tmp_path / "site")
    assert run.returncode != 0 and "formatz.md" in run.stderr


def test_generated_pages_are_up_to_date():
    spec = importlib.util.spec_from_file_location("docs_generate", DOCS / "generate.py")
    generate = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(generate)
    for path, text in generate.pages().items():
        assert path.read_text(encoding="utf-8") == text, f"{path.relative_to(ROOT)} is stale: python3 docs/generate.py"


@pytest.mark.parametrize("path", [ROOT / "README.md", ROOT / "mkdocs.yml", *PAGES], ids=lambda p: p.name)
def test_nothing_points_outside_the_repository(path):
    text = path.read_text(encoding="utf-8")
    for bad in ("shared/", "../", "MODEL.md", "COEFFICIENTS.md", "FORMATS.md", "OPENFOAM.md", "CLI.md"):
        assert bad not in text, f"{path.name}: {bad!r}"


def test_readme_links_resolve():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    links = [t for t in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", text) if not re.match(r"[a-z]+:", t)]
    assert "docs/index.md" in links and "docs/cli.md" in links
    for target in links:
        assert (ROOT / target).exists(), target


def test_the_package_cites_only_pages_that_exist():
    """Docstrings, messages and the JSON schema cite docs/ pages (issue 22.4), never the files of the
    project's brief (MODEL.md, CLI.md, shared/spec/...) that a user of the package does not have."""
    package = ROOT / "dragfit"
    files = [*package.rglob("*.py"), *package.rglob("*.json")]
    for path in files:
        text = path.read_text(encoding="utf-8")
        for bad in ("MODEL.md", "CLI.md", "COEFFICIENTS.md", "FORMATS.md", "OPENFOAM.md", "shared/spec"):
            assert bad not in text, f"{path.relative_to(ROOT)}: cites {bad}"
        for page in re.findall(r"docs/([\w-]+\.md)", text):
            assert (DOCS / page).is_file(), f"{path.relative_to(ROOT)}: cites docs/{page}, which does not exist"


def test_the_reference_command_takes_help_and_refuses_what_it_cannot_write(tmp_path, monkeypatch, capsys):
    # `python3 -m dragfit.cli.reference --help` once wrote a file named --help; a folder or a symbolic link
    # as the page is one error line and exit 2, as for dragfit itself (docs/limits.md section 4)
    from dragfit.cli import reference

    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as done:
        reference.main(["--help"])
    assert done.value.code == 0 and "PAGE.md" in capsys.readouterr().out and list(tmp_path.iterdir()) == []
    (tmp_path / "target.md").write_text("kept\n")
    (tmp_path / "link.md").symlink_to(tmp_path / "target.md")
    for page in (tmp_path, tmp_path / "link.md"):
        assert reference.main([str(page)]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and err.startswith("python3 -m dragfit.cli.reference: error: PAGE.md ")
    assert (tmp_path / "target.md").read_text() == "kept\n"
    # argparse's %% is shown as --help shows it: a percent sign
    text = reference.markdown()
    assert "%%" not in text and "default 5% of the power stroke" in text
