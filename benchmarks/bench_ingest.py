"""Issue 3 target: ingest of a 200 MB Fluent report file and of an OpenFOAM case with 10 force.dat
files totalling 200 MB, in MB/s, against ``pandas.read_csv`` on the same numbers written as a plain
CSV table (target: at least 0.5 of pandas) and, for OpenFOAM, against fluidfoam's ``readforce``
(target: at least 5 times fluidfoam). fluidfoam is a benchmark-only dependency
(``pip install fluidfoam``); without it that figure is reported as missing.

Figures: ``*_reader_MB_s`` is the parse alone (``hash_files=False``), ``*_with_sha256`` adds the
input hash the dataset records (computed in a thread while the parse runs), ``*_ingest_MB_s`` the whole ``ingest`` (mapping, dataset). The
machine is shared: best of three interleaved rounds. The big files are generated in a temporary folder and
deleted afterwards.
"""

from __future__ import annotations

import re
import tempfile
import time
import warnings
from pathlib import Path

import numpy as np
import pandas as pd

from dragfit.cfd import fluent_report, ingest, openfoam_forces
from dragfit.cfd.ingest import UnmappedZoneWarning

TARGET_MB = 200.0
N_SEGMENTS = 10
MB = 1e6


def _best_interleaved(fns: dict, rounds: int = 3) -> dict:
    """Return the best time [s] of each function over ``rounds`` rounds that run them in turn.

    Interleaving matters on a shared machine: the load of the other users then falls on every
    contender alike instead of on whichever ran during a busy moment.
    """
    best = {name: float("inf") for name in fns}
    for _ in range(rounds):
        for name, fn in fns.items():
            start = time.perf_counter()
            fn()
            best[name] = min(best[name], time.perf_counter() - start)
    return best


def _numbers(rows: int, cols: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return rng.standard_normal((rows, cols)) * 10.0 ** rng.integers(-3, 3, (1, cols))


def _write_fluent(folder: Path) -> tuple[Path, Path]:
    """Write a transient report of 30 force columns (shortest round-trip numbers) and the same as CSV."""
    names = [f"f{c}-seg{s:02d}" for s in range(1, N_SEGMENTS + 1) for c in "xyz"]
    row_bytes = 32 * 19  # step, 30 values and flow-time at about 19 characters each
    rows = int(TARGET_MB * MB / row_bytes)
    values = _numbers(rows, len(names), 1)
    frame = pd.DataFrame(values, columns=names)
    frame.insert(0, "Time Step", np.arange(1, rows + 1))
    frame["flow-time"] = np.arange(1, rows + 1) * 1e-4
    report = folder / "forces-rfile.out"
    with open(report, "w") as out:
        out.write('"forces-rfile"\n"Time Step" "fx-seg01 etc.."\n(' + " ".join(f'"{n}"' for n in frame.columns) + ")\n")
        out.write("0 " + " ".join("0" for _ in names) + " 0\n")
        frame.to_csv(out, sep=" ", header=False, index=False)
    plain = folder / "fluent-plain.csv"
    frame.to_csv(plain, index=False)
    return report, plain


def _write_openfoam(folder: Path) -> tuple[Path, list[Path]]:
    """Write 10 v1912 force.dat files (parenthesised vectors) of 20 MB each, and the same numbers as CSV."""
    rows = int(TARGET_MB / N_SEGMENTS * MB / 185)
    time_s = np.arange(1, rows + 1) * 1e-4
    plains = []
    vector = re.compile(rb"^(\S+) (\S+ \S+ \S+) (\S+ \S+ \S+) (\S+ \S+ \S+)$", re.M)
    for s in range(1, N_SEGMENTS + 1):
        values = _numbers(rows, 9, s)
        values[:, 0:3] = values[:, 3:6] + values[:, 6:9]  # total = pressure + viscous
        frame = pd.DataFrame(values, columns=[f"{p}_{c}" for p in ("total", "pressure", "viscous") for c in "xyz"])
        frame.insert(0, "time", time_s)
        flat = frame.to_csv(sep=" ", header=False, index=False).encode()
        target = folder / "case" / "postProcessing" / f"forces_seg{s:02d}" / "0" / "force.dat"
        target.parent.mkdir(parents=True)
        header = (b"# Force\n# CofR                : (0 0 0)\n#\n# Time          \t(total_x total_y total_z)"
                  b"\t(pressure_x pressure_y pressure_z)\t(viscous_x viscous_y viscous_z)\n")
        target.write_bytes(header + vector.sub(rb"\1\t(\2)\t(\3)\t(\4)", flat))
        plain = folder / f"openfoam-plain-{s:02d}.csv"
        frame.to_csv(plain, index=False)
        plains.append(plain)
    return folder / "case", plains


def _fluidfoam_seconds(case: Path) -> float | None:
    try:
        from fluidfoam import readforce
    except ImportError:
        return None

    def run():
        for s in range(1, N_SEGMENTS + 1):
            readforce(str(case), namepatch=f"forces_seg{s:02d}", time_name="0", name="force")
    return _best_interleaved({"fluidfoam": run}, rounds=1)["fluidfoam"]


def _hashed(raws) -> list[str]:
    """Return the sha256 of every file the readers hashed (waiting for the hashing threads)."""
    return [d.result() for raw in raws for d in raw.digests.values()]


def _quiet_ingest(paths):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnmappedZoneWarning)
        return ingest(paths, config="straight", omega=1.0)


def main() -> dict:
    result: dict = {"target_fraction_of_pandas": 0.5, "target_times_fluidfoam": 5.0}
    with tempfile.TemporaryDirectory(prefix="dragfit-bench-ingest-") as tmp:
        folder = Path(tmp)
        report, plain = _write_fluent(folder)
        size, plain_size = report.stat().st_size / MB, plain.stat().st_size / MB
        t = _best_interleaved({"pandas": lambda: pd.read_csv(plain),
                               "reader": lambda: fluent_report.read(report, hash_files=False),
                               "hashed": lambda: _hashed([fluent_report.read(report)]),
                               "ingest": lambda: _quiet_ingest([report])})
        t_pandas, t_reader, t_hashed, t_ingest = t["pandas"], t["reader"], t["hashed"], t["ingest"]
        result.update({
            "fluent_MB": round(size, 1), "fluent_plain_csv_MB": round(plain_size, 1),
            "fluent_pandas_read_csv_MB_s": round(plain_size / t_pandas, 1),
            "fluent_reader_MB_s": round(size / t_reader, 1), "fluent_reader_with_sha256_MB_s": round(size / t_hashed, 1),
            "fluent_ingest_MB_s": round(size / t_ingest, 1),
            "fluent_reader_fraction_of_pandas": round((size / t_reader) / (plain_size / t_pandas), 2),
            "fluent_ingest_fraction_of_pandas": round((size / t_ingest) / (plain_size / t_pandas), 2),
        })
        report.unlink(), plain.unlink()

        case, plains = _write_openfoam(folder)
        files = sorted(case.rglob("force.dat"))
        size = sum(f.stat().st_size for f in files) / MB
        plain_size = sum(p.stat().st_size for p in plains) / MB
        t = _best_interleaved({"pandas": lambda: [pd.read_csv(p) for p in plains],
                               "reader": lambda: openfoam_forces.read(case, hash_files=False),
                               "hashed": lambda: _hashed(openfoam_forces.read(case)),
                               "ingest": lambda: _quiet_ingest([case])})
        t_pandas, t_reader, t_hashed, t_ingest = t["pandas"], t["reader"], t["hashed"], t["ingest"]
        t_fluidfoam = _fluidfoam_seconds(case)
        result.update({
            "openfoam_files": len(files), "openfoam_MB": round(size, 1), "openfoam_plain_csv_MB": round(plain_size, 1),
            "openfoam_pandas_read_csv_MB_s": round(plain_size / t_pandas, 1),
            "openfoam_reader_MB_s": round(size / t_reader, 1),
            "openfoam_reader_with_sha256_MB_s": round(size / t_hashed, 1),
            "openfoam_ingest_MB_s": round(size / t_ingest, 1),
            "openfoam_reader_fraction_of_pandas": round((size / t_reader) / (plain_size / t_pandas), 2),
            "openfoam_ingest_fraction_of_pandas": round((size / t_ingest) / (plain_size / t_pandas), 2),
        })
        if t_fluidfoam is None:
            result["fluidfoam_readforce_MB_s"] = "fluidfoam not installed (pip install fluidfoam)"
        else:
            result["fluidfoam_readforce_MB_s"] = round(size / t_fluidfoam, 1)
            result["openfoam_reader_times_fluidfoam"] = round(t_fluidfoam / t_reader, 1)
            result["openfoam_ingest_times_fluidfoam"] = round(t_fluidfoam / t_ingest, 1)
    return result


if __name__ == "__main__":  # pragma: no cover
    import json
    print(json.dumps(main()))
