"""Bounded memory and time: the cases of issue 13 that took gigabytes or hung, under RLIMIT_AS.

All run in ONE subprocess limited to 1.5 GiB of address space (harness.ADDRESS_SPACE) with
an alarm per command: before the limits each of these asked for 4-16 GB (or 6 TiB), so a
regression shows up as a MemoryError (exit 1), a timeout, or a dead batch, never as a
machine out of memory. A file-system that fills up is played by RLIMIT_FSIZE (writes fail
with EFBIG, as with ENOSPC on a full disk).
"""

from __future__ import annotations

import os

import pytest

from tests.fuzz.harness import assert_refused, run_limited, snapshot

SIM = ["--amplitude", "20", "--offset", "30", "--omega", "40deg/s"]
HEADER = b'"transient"\n"Time Step" "fx-seg01 etc.."\n("Time Step" "fx-seg01" "fy-seg01" "fz-seg01")\n'
INGEST = ["--config", "straight", "--omega", "1", "--geometry", "{ws}/geometry.json", "--out", "{ws}/out.nc"]


@pytest.fixture(scope="module")
def huge_inputs(workspace, tmp_path_factory):
    """Big hostile files next to the workspace (not in it: they are made here, after its snapshot)."""
    folder = tmp_path_factory.mktemp("huge")
    with open(folder / "long-line.out", "wb") as handle:  # one line of 8 million numbers, 32 MB
        handle.write(HEADER + b"1 " * 16_000_000 + b"\n")
    rows = HEADER + b"".join(b"%d 1 2 3\n" % k for k in range(1, 2001))  # past the sniffed 8 KiB head
    with open(folder / "nul-tail.out", "wb") as handle:  # valid rows, then NUL bytes to 64 MB
        handle.write(rows)
        handle.truncate(64 * 2 ** 20)
    with open(folder / "sparse-huge.out", "wb") as handle:  # 1.5 GB, sparse: refused by its size alone
        handle.write(rows)
        handle.truncate(3 * 2 ** 29)
    return folder


CASES = [
    ("steps", ["simulate", *SIM, "--steps", "7000000"], {}, "DRAGFIT_MAX_STEPS"),
    ("cycles", ["simulate", *SIM, "--max-cycles", "1000000000", "--rtol", "0"], {}, "--max-cycles"),
    ("samples", ["simulate", *SIM, "--steps", "7000", "--max-cycles", "100000", "--rtol", "0"], {},
     "--steps x --max-cycles"),
    ("grid", ["sweep", "--amplitude", "1:100:1", "--offset", "1:100:1", "--omega", "1:1000:1deg/s", "--out", "{ws}/s.nc"],
     {}, "--max-runs"),
    ("segments", ["mesh", "straight", "--set", "n_segments=10000", "--out", "{ws}/mesh"], {}, "n_segments"),
    ("faces", ["mesh", "straight", "--set", "n_circumferential=100000", "--out", "{ws}/mesh"], {}, "DRAGFIT_MAX_MESH_FACES"),
    ("long-line", ["ingest", "{huge}/long-line.out", *INGEST], {}, "DRAGFIT_MAX_LINE_BYTES"),
    ("nul-tail", ["ingest", "{huge}/nul-tail.out", *INGEST], {}, "NUL byte"),
    ("huge-file", ["ingest", "{huge}/sparse-huge.out", *INGEST], {}, "DRAGFIT_MAX_FILE_BYTES"),
    ("lowered-limit", ["ingest", "{ws}/straight", "--out", "{ws}/out.nc"], {"DRAGFIT_MAX_FILE_BYTES": "1000"},
     "exceeds the limit of 1,000"),
    ("disk-full", ["ingest", "{ws}/straight", "--out", "{ws}/out.nc"], {"fsize": 4096}, "cannot write"),
]


def test_hostile_resources_are_refused_in_bounded_memory_and_time(workspace, huge_inputs):
    """Each case: exit 2, one line naming the limit and how to raise it, within a few seconds, nothing left."""
    before = snapshot(workspace)
    cases = []
    for name, argv, extra, _ in CASES:
        env = {k: v for k, v in extra.items() if k != "fsize"}
        cases.append({"argv": [a.format(ws=workspace, huge=huge_inputs) for a in argv], "cwd": workspace,
                      "env": env, "fsize": extra.get("fsize")})
    outcomes = run_limited(cases)
    after = snapshot(workspace)
    for (name, _, _, expect), outcome in zip(CASES, outcomes):
        assert_refused(outcome, before, after, expect=expect)
        assert outcome.seconds < 10, f"{name}: {outcome.seconds:.1f} s to refuse"
    assert sorted(os.listdir(huge_inputs)) == ["long-line.out", "nul-tail.out", "sparse-huge.out"]
