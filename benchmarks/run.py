"""Run the performance benchmarks: ``python3 benchmarks/run.py [NAME ...]``.

Each ``benchmarks/bench_<name>.py`` has ``main() -> dict`` that measures one target of an
issue and returns its figures; this runner prints them as one JSON object per benchmark.
Benchmarks are not tests: they report numbers, they do not fail a build.
"""

from __future__ import annotations

import importlib.util
import json
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent


def main(names: list[str]) -> int:
    files = sorted(HERE.glob("bench_*.py"))
    if names:
        files = [f for f in files if f.stem.removeprefix("bench_") in names]
    for path in files:
        spec = importlib.util.spec_from_file_location(path.stem, path)
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        print(json.dumps({"benchmark": path.stem.removeprefix("bench_"), **module.main()}), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
