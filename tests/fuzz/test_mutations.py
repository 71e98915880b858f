"""Generated hostile inputs: a fixed-seed mutator over the real fixtures, through the readers.

Every mutant of a real file (a Fluent report, XY plot and force table, a CSV, an OpenFOAM
force.dat, a case manifest, a coefficient table, a forces dataset) goes through the
subcommand that reads it. Whatever the mutation did, the command either succeeds with a
valid, finite output, or is refused with exit 2 and one line; never a traceback (exit 1), and
never with the input changed or a file left behind. The seed is fixed so a failure reproduces;
each mutant's id names its file, seed and mutation.
"""

from __future__ import annotations

import random
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from dragfit.cfd import read_forces
from dragfit.coefficients import load_table
from tests.fuzz.harness import assert_refused, run_inprocess, snapshot

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures" / "cfd"
NUMBER = re.compile(rb"-?\d+(\.\d+)?([eE][-+]?\d+)?")
TOKENS = [b"nan", b"inf", b"-inf", b"1e400", b"1e-400", b"-", b"", b"1,5", b"0x10", b"1e300", b"-0", b"\xff\xfe"]


def _lines(data: bytes) -> list[bytes]:
    return data.split(b"\n")


def mutate(data: bytes, rng: random.Random) -> tuple[str, bytes]:
    """Return ``(name, mutant)``: one random edit of ``data`` of the kinds hostile files show."""
    kind = rng.choice(["truncate", "flip", "nul", "duplicate-line", "delete-line", "swap-lines", "token",
                       "garbage-line", "crlf", "empty"])
    lines = _lines(data)
    i, j = rng.randrange(len(lines)), rng.randrange(len(lines))
    if kind == "truncate":
        return kind, data[: rng.randrange(len(data))]
    if kind == "flip":
        out = bytearray(data)
        for _ in range(rng.randint(1, 5)):
            out[rng.randrange(len(out))] = rng.randrange(256)
        return kind, bytes(out)
    if kind == "nul":
        k = rng.randrange(len(data))
        return kind, data[:k] + b"\x00" + data[k:]
    if kind == "duplicate-line":
        return kind, b"\n".join(lines[: i + 1] + [lines[i]] + lines[i + 1:])
    if kind == "delete-line":
        return kind, b"\n".join(lines[:i] + lines[i + 1:])
    if kind == "swap-lines":
        lines[i], lines[j] = lines[j], lines[i]
        return kind, b"\n".join(lines)
    if kind == "token":
        numbers = list(NUMBER.finditer(data))
        if not numbers:
            return kind, data
        m = rng.choice(numbers)
        return kind, data[: m.start()] + rng.choice(TOKENS) + data[m.end():]
    if kind == "garbage-line":
        return kind, b"\n".join(lines[:i] + [bytes(rng.randrange(32, 127) for _ in range(rng.randint(1, 80)))] + lines[i:])
    if kind == "crlf":
        return kind, data.replace(b"\n", b"\r\n")
    return kind, b""


#: (fixture, how many mutants, the seed); 10 per file keeps the whole module near 10 s
TEXT_FILES = [("fluent_transient_step0.out", 12, 1), ("fluent_xy_unsorted_unequal.xy", 10, 2),
              ("fluent_force_report_vectors.txt", 10, 3), ("csv_segment_columns.csv", 10, 4),
              ("openfoam_v1912/postProcessing/forces_seg01/0/force.dat", 12, 5)]


def _mutants(files):
    for name, count, seed in files:
        rng = random.Random(seed)
        for k in range(count):
            yield pytest.param(name, seed, k, id=f"{Path(name).name}-{seed}-{k}")


def _apply(path: Path, seed: int, k: int) -> str:
    """Overwrite ``path`` with mutant ``k`` of the seed's sequence; return the mutation's name."""
    rng = random.Random(seed)
    original = path.read_bytes()
    for _ in range(k + 1):
        kind, data = mutate(original, rng)
    path.write_bytes(data)
    return kind


@pytest.mark.parametrize("name, seed, k", list(_mutants(TEXT_FILES)))
def test_mutated_force_file_is_read_or_refused(tmp_path, name, seed, k):
    source = FIXTURES / name
    inputs = tmp_path / "inputs"
    if "openfoam" in name:
        shutil.copytree(FIXTURES / "openfoam_v1912", inputs / "openfoam_v1912")
        target, arg = inputs / name, inputs / "openfoam_v1912"
    else:
        inputs.mkdir()
        target = arg = inputs / source.name
        shutil.copy(source, target)
    shutil.copy(FIXTURES / "geometry_two_segments.json", tmp_path / "geometry.json")
    kind = _apply(target, seed, k)
    before = snapshot(tmp_path)
    out = tmp_path / "forces.nc"
    outcome = run_inprocess(["ingest", arg, "--config", "straight", "--omega", "1", "--geometry",
                             tmp_path / "geometry.json", "--out", out])
    assert outcome.code in (0, 2), f"{kind}: exit {outcome.code}: {outcome.err}"
    if outcome.code == 0:  # a harmless mutation (a repeated header, CRLF): a valid dataset
        assert np.isfinite(read_forces(out)["force"].values).all()
        return
    assert_refused(outcome, before, snapshot(tmp_path))


@pytest.mark.parametrize("seed", range(12))
def test_mutated_case_manifest_is_read_or_refused(workspace, tmp_path, seed):
    case = tmp_path / "case"
    shutil.copytree(workspace / "straight", case)
    _apply(case / "dragfit-case.json", 100 + seed, 0)
    before = snapshot(tmp_path)
    out = tmp_path / "forces.nc"
    outcome = run_inprocess(["ingest", case, "--out", out])
    assert outcome.code in (0, 2), outcome.err
    if outcome.code == 0:
        assert np.isfinite(read_forces(out)["force"].values).all()
        return
    assert_refused(outcome, before, snapshot(tmp_path))


@pytest.mark.parametrize("seed", range(15))
def test_mutated_coefficient_table_is_read_or_refused(workspace, tmp_path, seed):
    table = tmp_path / "table.json"
    shutil.copy(workspace / "table.json", table)
    _apply(table, 200 + seed, 0)
    before = snapshot(tmp_path)
    outcome = run_inprocess(["simulate", "--amplitude", "20", "--offset", "30", "--omega", "40deg/s", "--tethered",
                             "--coefficients", table, "--json"])
    assert outcome.code in (0, 2), outcome.err
    if outcome.code == 0:
        load_table(table)
        assert snapshot(tmp_path) == before
        return
    assert_refused(outcome, before, snapshot(tmp_path))


@pytest.mark.parametrize("seed", range(8))
def test_mutated_forces_dataset_is_read_or_refused(workspace, tmp_path, seed):
    """Byte edits of a NetCDF-4 (HDF5) file: h5py errors, truncated chunks, or a changed value."""
    forces = tmp_path / "forces.nc"
    shutil.copy(workspace / "straight.nc", forces)
    rng = random.Random(300 + seed)
    data = bytearray(forces.read_bytes())
    if seed % 2:
        data = data[: rng.randrange(len(data))]
    else:
        for _ in range(8):
            data[rng.randrange(len(data))] = rng.randrange(256)
    forces.write_bytes(bytes(data))
    before = snapshot(tmp_path)
    out = tmp_path / "c.json"
    outcome = run_inprocess(["identify", forces, "--out", out])
    assert outcome.code in (0, 2), outcome.err
    if outcome.code == 0:
        load_table(out)
        return
    assert_refused(outcome, before, snapshot(tmp_path))
