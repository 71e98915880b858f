"""Checkpoints of an OpenFOAM case and the point a stopped run resumes from (docs/cfd.md, "Checkpoints and resuming").

A case set up with checkpoints (the manifest's ``checkpoint_interval_s``) has the solver write its
fields every interval into a time folder ``CASE/<t>/`` (``CASE/processor<i>/<t>/`` on N ranks), the
last two kept. A run stopped at any point (Ctrl-C, SIGTERM, a wall time, SIGKILL, a lost node) can
continue from the latest time whose every file is whole: :func:`resume_point` checks each time,
newest first, and falls back to the one before if the newest was cut off mid-write.

A file is whole when it is a regular, non-empty file whose OpenFOAM header (``FoamFile { ... object
NAME; }``) names it and which ends with OpenFOAM's closing rule line: the solver writes that line
last, so a file cut off mid-write lacks it, in ASCII and in binary alike.

A resumed solver finds its pressure reference cell anew, at ``pRefPoint`` in the mesh as it stands at
the resume time; the whole mesh of a rotating or sculling case has turned about the axis by then
(a far-field corner point may lie outside it). :func:`turned_reference` turns the point with the
mesh, so the resumed run keeps the reference cell of the first attempt.

Also here: the solver's per-attempt logs (``log.pimpleFoam``, then ``log.pimpleFoam.1``, ... for the
first, second, ... resume) and the controlDict switch between ``startFrom startTime`` (a fresh run)
and ``latestTime`` (a resume).
"""

from __future__ import annotations

import math
import os
import re
import shutil
from dataclasses import dataclass
from pathlib import Path
from stat import S_ISREG

import numpy as np

from dragfit.atomic import atomic_write
from dragfit.errors import InputError
from dragfit.inputs import read_text
from dragfit.outputs import is_time_name

SOLVER_LOG = "log.pimpleFoam"
#: OpenFOAM's last line of every file it writes (ASCII and binary): its absence marks a file cut off
TRAILER = b"// ************************************************************************* //"
_HEAD_BYTES = 4096  # the FoamFile header sits in the first ~1 KB of every file
_OBJECT = re.compile(rb"FoamFile\s*\{[^}]*?\bobject\s+\"?([^\s;\"]+)\"?\s*;", re.S)
_START_FROM = re.compile(r"^startFrom\s+\S+;", re.M)
_LOG = re.compile(r"^log\.pimpleFoam(?:\.(\d+))?$")
_REF_POINT = re.compile(r"^(\s*pRefPoint\s+)\(([^)]*)\)\s*;", re.M)


class NoCheckpointError(InputError):
    """A case that cannot resume: set up without checkpoints, never meshed, or no whole time written."""


@dataclass(frozen=True)
class ResumePoint:
    """Where a stopped run continues.

    time_s : float             The simulated time of the checkpoint. [s]
    name : str                 Its folder name (``0.043633231``).
    step : int                 The solver's time index there (``uniform/time`` ``index``; 0 at the start). [-]
    skipped : tuple            ``(name, reason)`` of every later time found incomplete (set aside on resume).
    """

    time_s: float
    name: str
    step: int
    skipped: tuple[tuple[str, str], ...] = ()


def file_defect(path: Path) -> str | None:
    """Return why ``path`` is not a whole OpenFOAM file (missing, empty, no header, cut off), or None."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        return f"{path.name} missing"
    if not S_ISREG(st.st_mode):
        return f"{path.name} is not a regular file"
    if st.st_size == 0:
        return f"{path.name} is empty"
    with open(path, "rb") as handle:
        head = handle.read(_HEAD_BYTES)
        handle.seek(max(st.st_size - len(TRAILER) - 64, 0))
        tail = handle.read()
    found = _OBJECT.search(head)
    if found is None:
        return f"{path.name} has no FoamFile header"
    if found.group(1).decode(errors="replace") != path.name:
        return f"{path.name}: its header names object {found.group(1).decode(errors='replace')!r}"
    if TRAILER not in tail:
        return f"{path.name} is cut off (no closing line)"
    return None


def required_files(case: Path, manifest: dict) -> tuple[str, ...]:
    """Return the files a whole time folder (after ``0``) holds, relative to it.

    The fields set up in ``0.orig`` (U, p; the rig's pointDisplacement), the solver's
    ``uniform/time`` (time index and time steps) and, where the mesh moves (all but MRF), the
    moved points ``polyMesh/points``.
    """
    fields = sorted(p.name for p in (case / "0.orig").iterdir() if p.is_file()) if (case / "0.orig").is_dir() else []
    moving = manifest.get("motion") != "mrf"
    return (*fields, "uniform/time", *(("polyMesh/points",) if moving else ()))


def time_defect(folder: Path, required) -> str | None:
    """Return why the time folder ``folder`` cannot be resumed from, or None when it is whole.

    Every required file, and every other file OpenFOAM wrote there (old-time fields such as
    ``U_0``, ``phi``, ``meshPhi``), must be whole (:func:`file_defect`).
    """
    names = set(required) | {p.relative_to(folder).as_posix() for p in folder.rglob("*") if p.is_file()}
    for rel in sorted(names):
        defect = file_defect(folder / rel)
        if defect is not None:
            return defect if "/" not in rel else f"{rel.rsplit('/', 1)[0]}/{defect}"
    return None


def time_roots(case: Path, n_ranks: int) -> list[Path]:
    """Return the folders that hold the solver's time folders: the case, or ``processor0..N-1`` on N ranks."""
    return [case] if n_ranks == 1 else [case / f"processor{i}" for i in range(n_ranks)]


def written_times(root: Path) -> dict[float, str]:
    """Return ``{time [s]: folder name}`` of the time folders in ``root`` (``0`` included)."""
    if not root.is_dir():
        return {}
    return {float(p.name): p.name for p in root.iterdir() if p.is_dir() and is_time_name(p.name)
            and float(p.name) >= 0}


def time_index(folder: Path) -> int:
    """Return the solver's time index (steps taken) of a written time: ``uniform/time``'s ``index``, 0 for ``0``."""
    path = folder / "uniform" / "time"
    if not path.is_file():
        return 0
    found = re.search(r"^index\s+(\d+)\s*;", read_text(path, "OpenFOAM's uniform/time", error=InputError), re.M)
    return int(found.group(1)) if found else 0


def resume_point(case, manifest: dict, n_ranks: int = 1) -> ResumePoint:
    """Return the latest whole written time of ``case``, checked on every rank's folder.

    Raises :class:`NoCheckpointError` naming the case and what is missing: a case set up without
    checkpoints, a case never meshed or never started, or no whole time (each defect said).
    """
    case = Path(case)
    if manifest.get("checkpoint_interval_s") is None:
        raise NoCheckpointError(f"{case}: set up without checkpoints (no checkpoint_interval_s in its manifest: its "
                                "fields are written at the end only), so a stopped run cannot resume; run it again "
                                "from the start, or set it up again, which writes checkpoints by default")
    if not (case / "constant" / "polyMesh" / "faces").is_file() and not (case / "constant" / "polyMesh" / "faces.gz").is_file():
        raise NoCheckpointError(f"{case}: no mesh (constant/polyMesh); a run that never meshed cannot resume; run it "
                                "from the start")
    roots = time_roots(case, n_ranks)
    missing = [r.name for r in roots if not r.is_dir()]
    if missing:
        raise NoCheckpointError(f"{case}: no {', '.join(missing)}: the solver did not run on {n_ranks} ranks here; "
                                "resume with the ranks it ran on")
    required = required_files(case, manifest)
    times = sorted(set.intersection(*(set(written_times(r)) for r in roots)), reverse=True)
    skipped = []
    for t in times:
        name = written_times(roots[0])[t]
        need = [f for f in required if not f.startswith(("uniform/", "polyMesh/"))] if t == 0 else required
        defects = [d for r in roots if (d := time_defect(r / name, need)) is not None]
        if not defects:
            return ResumePoint(t, name, time_index(roots[0] / name), tuple(skipped))
        skipped.append((name, ("" if n_ranks == 1 else f"{len(defects)} of {n_ranks} ranks: ") + defects[0]))
    reasons = "; ".join(f"{name}: {why}" for name, why in skipped)
    raise NoCheckpointError(f"{case}: no whole written time to resume from" + (f" ({reasons})" if reasons else
                            " (the solver never started)") + "; run it from the start")


def set_start_from(case: Path, start_from: str) -> None:
    """Rewrite ``system/controlDict`` (atomically) with ``startFrom`` ``startTime`` or ``latestTime``."""
    path = Path(case) / "system" / "controlDict"
    text = read_text(path, "the case's controlDict", error=InputError)
    if not _START_FROM.search(text):
        raise InputError(f"{path}: no 'startFrom' entry; expected the controlDict of `dragfit cfd setup`")
    new = _START_FROM.sub(f"startFrom       {start_from};", text, count=1)
    if new != text:
        with atomic_write(path) as handle:
            handle.write(new)


def solver_logs(case: Path) -> list[Path]:
    """Return the solver's logs of a case, one per attempt, oldest first (``log.pimpleFoam``, ``.1``, ...)."""
    found = [(int(m.group(1) or 0), p) for p in Path(case).glob("log.pimpleFoam*") if (m := _LOG.match(p.name))]
    return [p for _, p in sorted(found)]


def next_solver_log(case: Path) -> str:
    """Return the log name of the solver's next attempt: ``log.pimpleFoam`` first, then ``log.pimpleFoam.<k>``."""
    logs = solver_logs(case)
    if not logs:
        return SOLVER_LOG
    last = _LOG.match(logs[-1].name).group(1)
    return f"{SOLVER_LOG}.{int(last or 0) + 1}"


def prune_for_resume(case: Path, manifest: dict, point: ResumePoint, n_ranks: int) -> list[str]:
    """Remove what a resume from ``point`` supersedes; return the removed paths (relative to ``case``).

    - time folders after ``point`` (incomplete, or of an attempt whose later times are replaced),
      and whole times before the one preceding ``point`` (only the last two stay, as ``purgeWrite``
      keeps them within one attempt);
    - each forces function object's restart folders ``postProcessing/<object>/<start>`` with start
      at or after ``point`` (an earlier attempt's rows from there on are computed again; at ``point``
      = 0, all of them), and the surface samples after ``point``.
    """
    removed = []
    for root in time_roots(case, n_ranks):
        times = sorted(written_times(root).items())
        earlier = [t for t, _ in times if 0 < t < point.time_s]
        keep_from = earlier[-1] if earlier else point.time_s
        for t, name in times:
            if t > point.time_s or 0 < t < keep_from:
                shutil.rmtree(root / name)
                removed.append((root / name).relative_to(case).as_posix())
    post = case / "postProcessing"
    surfaces = (manifest.get("surface_output") or {}).get("function_object")
    for name in manifest.get("function_objects") or {}:
        for start, folder in written_times(post / name).items():
            if start >= point.time_s or point.time_s == 0:
                shutil.rmtree(post / name / folder)
                removed.append(f"postProcessing/{name}/{folder}")
    if surfaces:
        for t, folder in written_times(post / surfaces).items():
            if t > point.time_s:
                shutil.rmtree(post / surfaces / folder)
                removed.append(f"postProcessing/{surfaces}/{folder}")
    return removed


def read_points(path: Path) -> np.ndarray:
    """Return the points of an OpenFOAM ``pointField`` file, ASCII or binary (64-bit scalars), (n, 3) float. [m]"""
    data = Path(path).read_bytes()
    header = data.index(b"}", data.index(b"FoamFile"))
    found = re.compile(rb"\s(\d+)\s*\(").search(data, header)
    if found is None:
        raise InputError(f"{path}: no point list after the header; expected an OpenFOAM pointField")
    n, start = int(found.group(1)), found.end()
    if b"format      binary" in data[:header] or re.search(rb"format\s+binary", data[:header]):
        return np.frombuffer(data, dtype="<f8", count=3 * n, offset=start).reshape(n, 3)
    body = data[start:data.rindex(b")")].replace(b"(", b" ").replace(b")", b" ")
    return np.array(body.split(), dtype=float).reshape(-1, 3)


def turn_about_z(before: np.ndarray, after: np.ndarray) -> float:
    """Return the angle [rad] of the rotation about +z that best maps ``before`` onto ``after``, both (n, 3) [m].

    The least-squares angle atan2(sum(x0 y1 - y0 x1), sum(x0 x1 + y0 y1)): exact for a rigid turn.
    """
    x0, y0, x1, y1 = before[:, 0], before[:, 1], after[:, 0], after[:, 1]
    return float(np.arctan2(np.sum(x0 * y1 - y0 * x1), np.sum(x0 * x1 + y0 * y1)))


def reference_point(case: Path) -> tuple[float, float, float]:
    """Return ``pRefPoint`` of a case's ``system/fvSolution``. [m]"""
    path = Path(case) / "system" / "fvSolution"
    found = _REF_POINT.search(read_text(path, "the case's fvSolution", error=InputError))
    if found is None:
        raise InputError(f"{path}: no 'pRefPoint (x y z);' entry; expected the fvSolution of `dragfit cfd setup`")
    return tuple(float(v) for v in found.group(2).split())


def set_reference_point(case: Path, point) -> None:
    """Rewrite ``pRefPoint`` in ``system/fvSolution`` (atomically); the other bytes as they are."""
    path = Path(case) / "system" / "fvSolution"
    text = read_text(path, "the case's fvSolution", error=InputError)
    new = _REF_POINT.sub(lambda m: f"{m.group(1)}({' '.join(f'{v:.17g}' for v in point)});", text, count=1)
    if new != text:
        with atomic_write(path) as handle:
            handle.write(new)


def turned_reference(case: Path, manifest: dict, point: ResumePoint, n_ranks: int = 1):
    """Return ``pRefPoint`` turned with a rotating or sculling case's mesh to the resume time, or None.

    None where the mesh does not turn as a whole (MRF, the rig's morphing mesh, whose far field
    stays) or at the start. The turn is measured from the points themselves (the generated mesh in
    ``constant/polyMesh`` against the resume time's ``polyMesh/points``), whatever the motion. [m]
    """
    if manifest.get("motion") == "mrf" or "rig" in manifest or point.time_s == 0:
        return None
    root = time_roots(case, n_ranks)[0]
    angle = turn_about_z(read_points(root / "constant" / "polyMesh" / "points"),
                         read_points(root / point.name / "polyMesh" / "points"))
    x, y, z = reference_point(case)
    c, s = math.cos(angle), math.sin(angle)
    return (c * x - s * y, s * x + c * y, z)
