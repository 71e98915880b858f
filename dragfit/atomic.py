"""Atomic output: a file, a set of files or a folder appears complete under its final name, or not at all.

Write to a temporary file (or folder) in the destination folder, then rename (atomic on
POSIX). Every rename first asks the output policy (:func:`dragfit.outputs.guard_replace`,
:func:`dragfit.outputs.check_replace_folder`), so no writer can put a file onto an input, a
symbolic link, a device or a pipe, or replace a folder dragfit did not write.
"""

from __future__ import annotations

import contextlib
import contextvars
import hashlib
import json
import os
import shutil
import signal
import tempfile
import threading
from pathlib import Path
from typing import Iterable, Iterator

from dragfit.errors import InputError
from dragfit.outputs import MARKER, check_replace_folder, guard_replace, marker_record, write_error

#: The files of the running :func:`all_or_nothing` block, ``[(temporary, final)]``; None outside one.
_GROUP: contextvars.ContextVar[list | None] = contextvars.ContextVar("dragfit_atomic_group", default=None)


#: The longest file name most file systems take (NAME_MAX). [bytes]
NAME_MAX = 255
#: What :func:`tempfile.mkstemp` adds to a prefix and suffix: its random part. [characters]
_RANDOM = 8
#: Signals held back while a clean-up runs, so that a second Ctrl-C or SIGTERM cannot cut it short.
_HELD = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


@contextlib.contextmanager
def _held() -> Iterator[None]:
    """Within the block, the signals of :data:`_HELD` wait, and the first is raised again at its end.

    A clean-up (removing a temporary file or folder) interrupted by a signal would leave half of
    it behind; held, the signal arrives after it and unwinds as usual. Python runs every handler
    in the main thread whichever thread the signal reached (a mask would hold it in one thread
    only), so the handlers are swapped for a recorder; main thread only, and only for signals
    whose handler Python knows (None: one set outside Python, left alone).
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    caught = []

    def record(number, frame):
        caught.append(number)

    previous = {number: signal.getsignal(number) for number in _HELD}
    previous = {number: handler for number, handler in previous.items() if handler is not None}
    for number in previous:
        signal.signal(number, record)
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)
        if caught:
            signal.raise_signal(caught[0])


def _prefix(name: str, around: str = "..") -> str:
    """Return the prefix ``.<name>.`` (``around`` split at its middle dot) of a temporary name, ``name`` cut
    so that the temporary's whole name, ``around``, mkstemp's random part and the ``name`` left, stays
    within :data:`NAME_MAX` bytes: an output name of 250 characters is legal, so its temporary must be."""
    room = NAME_MAX - len(os.fsencode(around)) - _RANDOM
    while len(os.fsencode(name)) > room:
        name = name[:-1]
    return f".{name}."


@contextlib.contextmanager
def _named_write_errors(path: Path) -> Iterator[None]:
    """Within the block, a write that fails for a reason a user can act on is one OutputError naming ``path``."""
    try:
        yield
    except OSError as exc:
        error = write_error(exc, path)
        if error is None:
            raise
        raise error from exc


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, executable: bool = False) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` if the block succeeds.

    For libraries that write to a path themselves (NetCDF, meshio). The temporary file keeps
    the destination's suffix, since some writers pick the format from it. On any exception
    (also Ctrl-C, SIGTERM, SIGHUP: dragfit.outputs.signals_raise) the temporary file is removed
    and ``path`` is left untouched; a full disk, a read-only folder or a folder in the way
    becomes one :class:`~dragfit.errors.OutputError` line naming ``path``. Within
    :func:`all_or_nothing` the rename waits for the end of that block. ``executable``: the file gets
    the umask's mode of a program (0755 under umask 022), set on the temporary, so that it is in
    place with it.
    """
    path = Path(path)
    tmp = None
    group = _GROUP.get()
    try:
        with _named_write_errors(path):
            guard_replace(path)
            path.parent.mkdir(parents=True, exist_ok=True)
            suffix = f".tmp{path.suffix}"
            with _held():  # the name is recorded before any signal can leave the file unnamed
                fd, name = tempfile.mkstemp(prefix=_prefix(path.stem, f"..{suffix}"), suffix=suffix, dir=path.parent)
                os.close(fd)
                tmp = Path(name)
            yield tmp
            os.chmod(tmp, (0o777 if executable else 0o666) & ~_umask())  # mkstemp makes 0600: the usual mode
            if group is None:
                guard_replace(path)
                os.replace(tmp, path)
            else:
                group.append((tmp, path))
                tmp = None  # the block's to rename or remove
    finally:
        with _held():
            if tmp is not None and tmp.exists():
                tmp.unlink()


@contextlib.contextmanager
def all_or_nothing() -> Iterator[None]:
    """Within the block, the files that :func:`atomic_path` writes appear together at its end, or none.

    Each is written complete under its temporary name; when the block succeeds they are all
    checked (:func:`dragfit.outputs.guard_replace`) and then renamed into place, so a failure in
    the third file of a command leaves the first two as they were, not new beside old. A file
    written twice keeps its last version. Nested blocks join the outer one. Nothing in the block
    may read back a file it wrote (it is not in place yet).
    """
    if _GROUP.get() is not None:
        yield
        return
    pending: list[tuple[Path, Path]] = []
    token = _GROUP.set(pending)
    try:
        yield
        final = {}
        for tmp, path in pending:
            if path in final:
                final[path].unlink()
            final[path] = tmp
        for path in final:
            guard_replace(path)
        with _held():  # a signal between two renames would leave the first file new beside an old second
            for path, tmp in final.items():
                with _named_write_errors(path):
                    os.replace(tmp, path)
    finally:
        _GROUP.reset(token)
        for tmp, _ in pending:
            if tmp.exists():
                tmp.unlink()


@contextlib.contextmanager
def atomic_write(path: str | os.PathLike, mode: str = "w", executable: bool = False, **open_kwargs) -> Iterator:
    """Open a temporary file for writing that replaces ``path`` when the block succeeds (``executable``:
    as :func:`atomic_path`)."""
    if "b" not in mode:
        open_kwargs.setdefault("encoding", "utf-8")
        open_kwargs.setdefault("newline", "\n")
    with atomic_path(path, executable) as tmp:
        with open(tmp, mode, **open_kwargs) as handle:
            yield handle


@contextlib.contextmanager
def atomic_folder(path: str | os.PathLike, option: str, command: str, inputs: Iterable = ()) -> Iterator[Path]:
    """Yield a new empty folder beside ``path``; when the block succeeds, it becomes ``path``.

    The new folder gets the marker :data:`~dragfit.outputs.MARKER` (what ``command`` wrote in
    it), which lets a later command replace it. An existing ``path`` is replaced only if the
    output policy allows it (:func:`~dragfit.outputs.check_replace_folder`, checked again at
    the end: the work may have taken minutes), and only after the new folder is complete: it
    is moved aside, the new folder renamed into place, and then the old one removed. On any
    failure the temporary folder goes and ``path`` is as it was. ``option`` names ``path`` in
    messages; ``inputs`` are the command's inputs, which ``path`` must not hold.
    """
    path = Path(path)
    tmp = None
    token = _GROUP.set(None)  # the folder is the unit: its files go straight into the temporary folder
    try:
        with _named_write_errors(path):
            with _held():  # recorded before a signal can leave it behind unnamed
                tmp = temporary_dir(path)
            yield tmp
            record = marker_record(tmp, command)
            (tmp / MARKER).write_text(json.dumps(record, indent=1) + "\n", encoding="utf-8")
            _replace_folder(tmp, path, option, inputs, command)
            path.chmod(0o777 & ~_umask())  # the umask's mode only now: the folder was the owner's to fill
    finally:
        _GROUP.reset(token)
        with _held():
            if tmp is not None and tmp.exists():
                shutil.rmtree(tmp)


def _replace_folder(new: Path, path: Path, option: str, inputs, command: str) -> None:
    """Rename the complete folder ``new`` onto ``path``: an existing ``path`` (checked again) is moved aside
    first, put back if the rename fails, and removed once ``new`` stands."""
    aside = None
    if os.path.lexists(path):
        check_replace_folder(option, path, inputs, command)
        aside = Path(tempfile.mkdtemp(prefix=_prefix(path.name, "..old.") + "old.", dir=path.parent))
        os.replace(path, aside / "old")
    try:
        os.replace(new, path)
    except BaseException:
        if aside is not None:
            os.replace(aside / "old", path)
        raise
    if aside is not None:
        shutil.rmtree(aside)


#: The hidden folder inside a folder that holds its earlier entries while they are set aside.
SET_ASIDE = ".dragfit-earlier"


@contextlib.contextmanager
def set_aside(folder: str | os.PathLike, entries: Iterable[str]) -> Iterator:
    """Move ``entries`` (paths relative to ``folder``) into ``folder/.dragfit-earlier``; yield ``discard``.

    For a command that replaces earlier results in place (``cfd run``): they are kept until the
    new ones are far enough to stand (the block calls ``discard()``, which removes them). If the
    block fails before that, whatever it wrote under those names is removed and the earlier
    entries are moved back, exactly as they were. A holding folder left by a command that was
    killed is refused, not overwritten.
    """
    folder = Path(folder)
    holding = folder / SET_ASIDE
    entries = [e for e in entries if os.path.lexists(folder / e)]
    if os.path.lexists(holding):
        raise InputError(f"{holding}: earlier results set aside by a command that did not finish; move them back "
                         f"into {folder} (or delete them) first")
    done = not entries
    moved = []
    if entries:
        holding.mkdir()
    try:
        for rel in entries:
            (holding / rel).parent.mkdir(parents=True, exist_ok=True)
            os.replace(folder / rel, holding / rel)
            moved.append(rel)

        def discard() -> None:
            nonlocal done
            if not done:
                shutil.rmtree(holding)
                done = True

        yield discard
    finally:
        if not done:
            for rel in reversed(moved):
                target = folder / rel
                if target.is_dir() and not target.is_symlink():
                    shutil.rmtree(target)
                elif os.path.lexists(target):
                    target.unlink()
                os.replace(holding / rel, target)
            shutil.rmtree(holding)


def write_netcdf(ds, path: str | os.PathLike) -> Path:
    """Write an xarray Dataset as NetCDF-4 (h5netcdf) atomically; return the path.

    The file is built in memory and written by Python: HDF5 crashes the interpreter (a
    segmentation fault, measured with a file-size limit) when a write fails under it, so a
    full disk must meet a plain ``write`` instead, which fails with one OSError. Datasets here
    are megabytes (a forces dataset of 1,000 steps is 0.5 MB).
    """
    data = ds.to_netcdf(engine="h5netcdf")
    with atomic_write(path, "wb") as handle:
        handle.write(data)
    return Path(path)


def save_figure(fig, path: str | os.PathLike, dpi: int) -> Path:
    """Write a matplotlib figure as PNG atomically, close it if pyplot manages it; return the path."""
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi, format="png")
    if getattr(fig.canvas, "manager", None) is not None:  # a pyplot figure: free it
        import matplotlib.pyplot as plt

        plt.close(fig)
    return path


def temporary_dir(path: str | os.PathLike) -> Path:
    """Return a new empty folder beside ``path``, to be renamed onto it, with the usual mode and always
    the owner's (``tempfile.mkdtemp`` makes 0700, which would keep the finished folder private; under
    ``umask 777`` the usual mode is 000, in which nothing could be written, nor the folder removed).
    :func:`atomic_folder` gives the finished folder the umask's mode."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=_prefix(path.name), dir=path.parent))
    tmp.chmod(0o700 | (0o777 & ~_umask()))
    return tmp


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def sha256_file(path: str | os.PathLike) -> str:
    """Return the hex SHA-256 digest of a file's bytes."""
    with open(path, "rb") as handle:
        return hashlib.file_digest(handle, "sha256").hexdigest()
