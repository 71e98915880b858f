#!/usr/bin/env bash
# The release check of .ci/run (issue 19): build the sdist and the wheel, `twine check` them, install
# the wheel alone into a new virtual environment outside the source tree, and there run `dragfit
# demo` (its numbers must be the committed expected results), the notebooks' code and a smoke test
# of the commands that need the bundled data. Nothing of the source tree is importable there.
#
#   bash tools/check_wheel.sh [WORKDIR]    # default: a new temporary folder, removed at the end
#
# Needs build and twine: python3 -m pip install -e '.[release]'. Dependencies come from PyPI (or the
# pip cache). Developer tooling, not installed with the package.
set -euo pipefail
repo="$(cd "$(dirname "$0")/.." && pwd)"
if [ $# -ge 1 ]; then
    work="$(mkdir -p "$1" && cd "$1" && pwd)"
else
    work="$(mktemp -d)"
    trap 'rm -rf "$work"' EXIT
fi
case "$work/" in "$repo"/*) echo "check_wheel: $work is inside the source tree $repo; expected a folder outside it" >&2; exit 2 ;; esac
unset PYTHONPATH  # a developer's PYTHONPATH would put a source tree before the wheel
step() { echo "check_wheel [$SECONDS s] $*" >&2; }
fail() { echo "check_wheel: error: $*" >&2; exit 1; }

step "build the sdist and the wheel"
python3 -m build --outdir "$work/dist" "$repo" > "$work/build.log" 2>&1 || { cat "$work/build.log" >&2; fail "python3 -m build"; }
python3 -m twine check --strict "$work"/dist/*
wheel=("$work"/dist/dragfit-*-py3-none-any.whl)
version="$(basename "${wheel[0]}" | cut -d- -f2)"
declared="$(python3 -c 'import sys, tomllib; print(tomllib.load(open(sys.argv[1], "rb"))["project"]["version"])' \
    "$repo/pyproject.toml")"
[ "$version" = "$declared" ] || fail "wheel version $version, pyproject.toml says $declared"
echo "check_wheel: $(du -k "${wheel[0]}" | cut -f1) kB wheel, $(du -k "$work"/dist/dragfit-*.tar.gz | cut -f1) kB sdist" >&2

step "install the wheel into a new venv"
# without pip inside (Debian's python3 lacks ensurepip unless python3-venv is installed): this pip
# installs into it
python3 -m venv --without-pip "$work/venv"
py="$work/venv/bin/python"
python3 -m pip --python "$py" install -q "${wheel[0]}"
cd "$work"
export MPLBACKEND=Agg

step "smoke test"
dragfit="$work/venv/bin/dragfit"
[ "$("$dragfit" --version)" = "dragfit $version" ] || fail "dragfit --version: $("$dragfit" --version), expected $version"
"$py" - "$repo" <<'EOF'
import importlib.util
import sys
from pathlib import Path

import dragfit
from dragfit import cfd_data

where = Path(dragfit.__file__).resolve()
assert Path(sys.argv[1]).resolve() not in where.parents, f"dragfit imported from the source tree: {where}"
assert "site-packages" in where.parts, where
assert importlib.util.find_spec("tools") is None, "the developer tools were installed with the wheel"
raw = Path(sys.argv[1]) / "cfd_data"
assert cfd_data.names() == sorted(p.parent.relative_to(raw).as_posix() for p in raw.rglob("dragfit-case.json")), \
    "the wheel lacks cases of the source tree's cfd_data/"
assert cfd_data.load("sculling-A20").sizes["time"] > 0
print(f"check_wheel: dragfit {dragfit.__version__} from {where.parent}, {len(cfd_data.names())} bundled cases",
      file=sys.stderr)
EOF
"$dragfit" ingest --list-bundled > list.txt
grep -q '^straight-1rad ' list.txt || fail "dragfit ingest --list-bundled does not list straight-1rad"
"$dragfit" ingest --bundled sculling-A10 --out sculling-A10.nc
"$dragfit" validate sculling-A10.nc --coefficients bundled --out sculling-report > /dev/null
"$dragfit" simulate --amplitude 20 --offset 30 --omega 40 --json > fig9.json
"$dragfit" mesh straight --out meshes > /dev/null

step "the notebooks' code"
for notebook in "$repo"/notebooks/*.ipynb; do
    "$py" - "$notebook" <<'EOF'
import json
import sys

cells = json.load(open(sys.argv[1], encoding="utf-8"))["cells"]
code = "\n".join("".join(c["source"]) for c in cells if c["cell_type"] == "code")
exec(compile(code, sys.argv[1], "exec"), {"__name__": "__main__"})
EOF
done > notebooks.txt

step "dragfit demo"
"$dragfit" demo --out demo > demo.txt
"$py" "$repo/tools/expected_results.py" --check demo
step "done: the wheel alone runs the demo to the committed numbers"
