"""The output policy of every command that writes or removes a path (docs/limits.md, "Outputs").

One rule, checked here and nowhere else, before any work (so that a bad destination costs
nothing and loses nothing) and again at the moment a file or folder is put in place
(:func:`guard_replace`, called by :mod:`dragfit.atomic`):

- never an input: an output that is one of the command's inputs, or another of its outputs, is
  refused naming both (same file after resolving links, or the same inode), and so is an
  existing file inside an input folder;
- never a symbolic link (the link, not its target, would be replaced), a folder, a device
  (``/dev/full``), a pipe or a socket in the place of an output file;
- never a folder dragfit cannot prove it made: a folder that a command replaces as a whole
  (``cfd setup --force``, ``cfd collect --out``, ``demo --out``) must hold the marker
  :data:`MARKER`, which records every file dragfit wrote there with its SHA-256, and nothing
  else: not a file added or changed since (a run's results, a user's notes), not one of the
  command's inputs; and never ``.`` or a folder above it;
- nothing removed before the new output is complete: files and folders are built under a
  temporary name and moved into place at the end (:mod:`dragfit.atomic`); a folder that is
  replaced is moved aside first and removed only once the new one stands;
- a write that fails (full disk, read-only file system, permission) is one line naming the
  file (:func:`write_error`), raised by :mod:`dragfit.atomic`, which removes its temporary file;
- warnings of numpy and friends never surround the one error line (:func:`quiet_warnings`);
- SIGTERM and SIGHUP raise :class:`~dragfit.errors.Terminated` like Ctrl-C raises
  KeyboardInterrupt (:func:`signals_raise`), so the temporary files go as they do on Ctrl-C.

``option`` in the checks names the destination in messages: a command-line option (``--out``)
or a library parameter (``out``, raised as a :class:`~dragfit.errors.ParameterError` that the
command line shows as its option).
"""

from __future__ import annotations

import contextlib
import contextvars
import errno
import fnmatch
import hashlib
import json
import math
import os
import signal
import stat
import sys
import threading
import warnings
from pathlib import Path
from typing import Iterable, Iterator

from dragfit.errors import DragfitWarning, InputError, OutputError, ParameterError, Terminated

#: The marker of a folder dragfit wrote as a whole: ``{"schema", "command", "files": {path: sha256}}``,
#: every file below the folder but the marker itself, paths relative and with ``/``.
MARKER = "dragfit-written.json"
MARKER_SCHEMA = "dragfit.written/1"
#: Top-level names that ``cfd run`` and the OpenFOAM tools add to a case: results of a run, which
#: a replacement never deletes (a run may have taken hours); named as such in the messages.
RUN_ENTRIES = ("dragfit-run.json", "run-summary.json", "postProcessing", "log.*", "processor*", "*.foam",
               "dynamicCode")


def is_time_name(name: str) -> bool:
    """Return True for a name OpenFOAM reads as a time folder (a finite number: ``0``, ``0.05``, ``2024``)."""
    try:
        return math.isfinite(float(name))
    except ValueError:
        return False


def is_run_result(name: str) -> bool:
    """Return True if a case's top-level entry ``name`` is a run's result: :data:`RUN_ENTRIES` or a time folder."""
    return is_time_name(name) or any(fnmatch.fnmatchcase(name, p) for p in RUN_ENTRIES)

_WRITE_ERRORS = {errno.ENOSPC: "no space left on the device (disk full)",
                 errno.EDQUOT: "disk quota exceeded",
                 errno.EROFS: "read-only file system",
                 errno.EACCES: "permission denied",
                 errno.EPERM: "operation not permitted",
                 errno.EFBIG: "file too large for the file system",
                 errno.EISDIR: "is a folder; expected a file name",
                 errno.ENOTDIR: "a parent is a file, not a folder",
                 errno.ENOENT: "the folder does not accept new files (a virtual file system such as /proc?)"}

#: The inputs of the running command (keys of :func:`_key`, and their folders), which no write may
#: replace; None outside :func:`protecting_inputs` (a library call: the caller's business).
_PROTECTED: contextvars.ContextVar[dict | None] = contextvars.ContextVar("dragfit_protected_inputs", default=None)


def _error(option: str, detail: str, also: tuple[str, ...] = ()) -> InputError:
    """Return the refusal of destination ``option`` (``detail`` follows it after a space): a
    ParameterError for a library parameter, which the command line shows as its option."""
    if option.startswith("-") or " " in option:
        return InputError(f"{option} {detail}")
    return ParameterError(option, f" {detail}", also)


def _key(path: Path) -> tuple:
    """Return what identifies a file: its device and inode if it exists, else its resolved path."""
    try:
        st = os.stat(path)
        return ("inode", st.st_dev, st.st_ino)
    except OSError:
        return ("path", os.path.realpath(path))  # realpath: no error on a symlink loop


def is_inside(path, folder) -> bool:
    """Return True if ``path`` is ``folder`` or lies below it (links resolved)."""
    real, top = Path(os.path.realpath(path)), Path(os.path.realpath(folder))
    return real == top or top in real.parents


@contextlib.contextmanager
def protecting_inputs() -> Iterator[None]:
    """Within the block (one command), every input named to :func:`check_outputs` is protected:
    :func:`guard_replace` refuses a write onto it, whichever writer attempts it."""
    token = _PROTECTED.set({"files": {}, "folders": []})
    try:
        yield
    finally:
        _PROTECTED.reset(token)


def package_data() -> list[Path]:
    """Return the data dragfit ships inside its package: the bundled CFD cases, the bundled table, the schema.

    Every command reads them (``--bundled``, ``--coefficients bundled``) and none may write onto
    them (an output there once replaced a bundled case's forces, exit 0); the developer tools that
    regenerate them (``python3 -m tools.bundle_cfd_data``, ``python3 -m dragfit.identify.bundle``)
    run outside the command line.
    """
    package = Path(__file__).resolve().parent
    return [package / "cfd_data", package / "coefficients" / "data", package / "coefficients" / "schema.json"]


def protect(inputs: Iterable) -> None:
    """Add ``inputs`` (files or folders) to the running command's protected inputs (if any)."""
    protected = _PROTECTED.get()
    if protected is None:
        return
    for path in map(Path, inputs):
        protected["files"][_key(path)] = path
        if path.is_dir():
            protected["folders"].append(path)


def check_outputs(inputs: Iterable, outputs: Iterable[tuple[str, object]]) -> None:
    """Raise InputError if an output is an input or another output, or cannot be a file.

    inputs : paths read by the command, files or folders: an output that is an input, or an
        existing file inside an input folder, is refused; a new file inside a folder is allowed.
        They stay protected for the rest of the command (:func:`protecting_inputs`).
    outputs : ``(option, path)`` of each output file, ``path`` None for an option not given
    """
    given = [(option, Path(path)) for option, path in outputs if path is not None]
    inputs = [Path(p) for p in inputs]
    protect(inputs)
    seen_inputs = {_key(p): p for p in inputs}
    folders = [p for p in inputs if p.is_dir()]
    seen: dict[tuple, tuple[str, Path]] = {}
    for option, path in given:
        key = _key(path)
        if key in seen_inputs:
            raise _error(option, f"{path}: is the input {seen_inputs[key]}; expected a new file name "
                                 "(the input would be replaced)")
        for folder in folders:
            if path.exists() and is_inside(path, folder):
                raise _error(option, f"{path}: an existing file inside the input folder {folder}; expected "
                                     "a new file name (a file of the input would be replaced)")
        if key in seen:
            other_option, other = seen[key]
            raise _error(option, f"{path}: is also {other_option} {other}; expected a different file for each output")
        seen[key] = (option, path)
        check_file_target(option, path)


def check_file_target(option: str, path) -> None:
    """Raise InputError unless ``path`` is a new name or a regular file in a folder that can be written."""
    path = Path(path)
    try:
        st = os.lstat(path)
    except (FileNotFoundError, NotADirectoryError):  # a missing parent is made; one that is a file is named below
        st = None
    except OSError as exc:
        raise _error(option, f"{path}: {exc.strerror}; expected a file name") from None
    if st is not None:
        _check_file_kind(option, path, st)
    _check_parent(option, path)


def _check_file_kind(option: str, path: Path, st: os.stat_result) -> None:
    if stat.S_ISLNK(st.st_mode):
        raise _error(option, f"{path}: is a symbolic link; expected a regular file or a new name "
                             "(the link, not its target, would be replaced)")
    if stat.S_ISDIR(st.st_mode):
        raise _error(option, f"{path}: is a folder; expected a file name")
    if not stat.S_ISREG(st.st_mode):
        raise _error(option, f"{path}: is not a regular file (a device, pipe or socket); expected a file name")


def guard_replace(path) -> None:
    """Raise InputError if a complete new file may not be renamed onto ``path`` now.

    The last check of every write (:mod:`dragfit.atomic`), whatever the writer checked before:
    ``path`` must be new or a regular file, and not one of the running command's inputs.
    """
    path = Path(path)
    try:
        st = os.lstat(path)
    except (FileNotFoundError, NotADirectoryError):
        st = None
    if st is not None:
        _check_file_kind("the output", path, st)
    protected = _PROTECTED.get()
    if protected is None or st is None:
        return
    key = _key(path)
    if key in protected["files"] or any(is_inside(path, folder) for folder in protected["folders"]):
        raise InputError(f"the output {path}: is an input of this command (or inside one); expected a new file "
                         "name (the input would be replaced)")


def check_folder_target(option: str, path) -> None:
    """Raise InputError unless ``path`` is a folder that can be written into, or can be made."""
    path = Path(path)
    if path.is_symlink() and not path.exists():
        raise _error(option, f"{path}: a broken symbolic link or a loop; expected a folder to write into")
    if path.exists() and not path.is_dir():
        raise _error(option, f"{path}: exists and is not a folder; expected a folder to write into")
    if path.is_dir():
        if not os.access(path, os.W_OK | os.X_OK):
            raise _error(option, f"{path}: folder cannot be written (permission denied)")
        return
    _check_parent(option, path)


def _check_parent(option: str, path: Path) -> None:
    """The nearest existing ancestor of ``path`` must be a folder we may write in (missing ones are made)."""
    parent = Path(os.path.abspath(path)).parent
    while not parent.exists() and parent != parent.parent:
        if parent.is_symlink():
            raise _error(option, f"{path}: {parent} is a broken symbolic link; expected a folder")
        parent = parent.parent
    if not parent.is_dir():
        raise _error(option, f"{path}: {parent} is a file, not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise _error(option, f"{path}: folder {parent} cannot be written (permission denied)")


def check_not_current(option: str, path) -> None:
    """Raise InputError if the folder ``path`` is the current folder or holds it (it would be replaced)."""
    if is_inside(Path.cwd(), path):
        raise _error(option, f"{path}: is the current folder or holds it; dragfit never replaces it")


# --- folders dragfit wrote: the marker ----------------------------------------------------------

def folder_files(folder) -> dict[str, str]:
    """Return ``{relative path: sha256}`` of every file below ``folder`` but the marker.

    A symbolic link is recorded as ``link -> target``, anything else that is no regular file or
    folder (a pipe, a socket) as ``special``, an empty folder as ``folder``: none of them is
    something dragfit writes, so each makes a folder differ from its marker.
    """
    folder = Path(folder)
    found = {}
    for root, dirs, files in os.walk(folder):
        here = Path(root)
        for name in sorted(dirs):
            path = here / name
            if path.is_symlink():
                found[path.relative_to(folder).as_posix()] = f"link -> {os.readlink(path)}"
            elif not any(os.scandir(path)):
                found[path.relative_to(folder).as_posix()] = "folder"
        for name in sorted(files):
            path = here / name
            rel = path.relative_to(folder).as_posix()
            if rel == MARKER:
                continue
            st = os.lstat(path)
            if stat.S_ISLNK(st.st_mode):
                found[rel] = f"link -> {os.readlink(path)}"
            elif stat.S_ISREG(st.st_mode):
                with open(path, "rb") as handle:
                    found[rel] = hashlib.file_digest(handle, "sha256").hexdigest()
            else:
                found[rel] = "special"
    return dict(sorted(found.items()))


def marker_record(folder, command: str) -> dict:
    """Return the marker of ``folder`` as it stands: what ``command`` wrote there (:data:`MARKER`)."""
    return {"schema": MARKER_SCHEMA, "command": command, "files": folder_files(folder)}


def _marker(option: str, path: Path) -> tuple[str, dict[str, str]]:
    """Return ``(command, files)`` the marker of the folder ``path`` records; refuse a missing or unreadable one."""
    marker = path / MARKER
    if not marker.is_file() or marker.is_symlink():
        raise _error(option, f"{path}: has no {MARKER}, so dragfit did not write it (or cannot show it did); "
                             "dragfit replaces only a folder it wrote (remove it yourself or choose a new name)")
    try:
        with open(marker, "rb") as handle:
            doc = json.loads(handle.read(64 * 1024 ** 2))
    except (OSError, ValueError):
        doc = None
    files = doc.get("files") if isinstance(doc, dict) and doc.get("schema") == MARKER_SCHEMA else None
    if not isinstance(files, dict):
        raise _error(option, f"{path}: its {MARKER} is not dragfit's record of the folder; dragfit replaces only "
                             "a folder it wrote (remove it yourself or choose a new name)")
    return str(doc.get("command")), files


def check_replace_folder(option: str, path, inputs: Iterable = (), command: str | None = None) -> None:
    """Raise InputError unless the existing folder ``path`` may be replaced as a whole.

    Only a folder dragfit wrote and no one changed: it holds :data:`MARKER`, and every file below
    it is one the marker records, unchanged (SHA-256); with ``command``, one that this command
    wrote (``cfd setup --force`` never replaces a collected case and its results). Never the
    current folder or one above it, a symbolic link, a folder holding one of ``inputs``, a case
    that has been run (its results, :data:`RUN_ENTRIES`), or a folder with anything else in it.
    An empty folder may always be replaced.
    """
    path = Path(path)
    if path.is_symlink():
        raise _error(option, f"{path}: is a symbolic link; dragfit replaces only a folder it wrote, "
                             "give the folder itself")
    if not path.exists():
        return
    if not path.is_dir():
        raise _error(option, f"{path}: exists and is not a folder")
    for item in map(Path, inputs):
        if is_inside(item, path):
            raise _error(option, f"{path}: holds the input {item}; expected a folder that does not hold the "
                                 "command's inputs (they would be deleted with it)")
    check_not_current(option, path)
    if not any(path.iterdir()):
        return
    try:
        written_by, recorded = _marker(option, path)
    except InputError:
        written_by, recorded = None, None
    for entry in sorted(os.listdir(path)):
        if is_run_result(entry) and entry not in (recorded or {}) \
                and not any(rel.startswith(f"{entry}/") for rel in recorded or {}):
            raise _error(option, f"{path}: holds {entry!r}, results of a run; dragfit never replaces those "
                                 "(delete the folder yourself or choose a new name)")
    if recorded is None:
        _marker(option, path)  # raises the reason
    if command is not None and written_by != command:
        raise _error(option, f"{path}: written by {written_by!r}, not by {command!r}; dragfit replaces a folder only "
                             "with what the same command writes (choose a new name)")
    for rel, digest in folder_files(path).items():
        if rel in recorded and recorded[rel] == digest:
            continue
        what = "which was changed since dragfit wrote it" if rel in recorded else "which dragfit did not write"
        raise _error(option, f"{path}: holds {rel!r}, {what}; dragfit replaces only a folder it wrote, "
                             "unchanged (move it out or choose a new name)")


def check_case_target(option: str, path, force: bool, inputs: Iterable = (), command: str | None = None) -> None:
    """Raise InputError unless ``path`` may become a case folder: new, empty, or (``force``) one dragfit wrote."""
    path = Path(path)
    if path.is_symlink():
        raise _error(option, f"{path}: is a symbolic link; expected a folder name (the link, not its "
                             "target, would be replaced)")
    if path.exists() and not path.is_dir():
        raise _error(option, f"{path}: exists and is not a folder")
    if path.is_dir() and any(path.iterdir()):
        if not force:
            raise _error(option, f"{path}: folder exists and is not empty; use force to replace it", ("force",))
        check_replace_folder(option, path, inputs, command)
    _check_parent(option, path)


def first_non_finite(obj, path: str = "") -> str | None:
    """Return the field path of the first NaN or infinity in a JSON-like object (numpy values too), or None."""
    if hasattr(obj, "tolist"):  # numpy scalars and arrays, without importing numpy here
        obj = obj.tolist()
    if isinstance(obj, dict):
        items = obj.items()
    elif isinstance(obj, (list, tuple)):
        items = ((f"[{k}]", v) for k, v in enumerate(obj))
    elif isinstance(obj, float) and not math.isfinite(obj):
        return path or "(value)"
    else:
        return None
    for key, value in items:
        name = f"{path}{key}" if str(key).startswith("[") else (f"{path}.{key}" if path else str(key))
        found = first_non_finite(value, name)
        if found is not None:
            return found
    return None


def write_error(exc: OSError, path) -> OutputError | None:
    """Return the one-line OutputError of a failed write to ``path``, or None for an unexpected OSError."""
    what = _WRITE_ERRORS.get(exc.errno)
    if what is None:
        return None
    return OutputError(f"{path}: cannot write: {what}")


def input_error(exc: OSError) -> InputError:
    """Return the one-line InputError of an OSError about a path (a symlink loop, a permission, a folder)."""
    name = exc.filename if exc.filename is not None else "input"
    return InputError(f"{name}: {exc.strerror or exc}")


def symlink_loop(exc: RuntimeError) -> InputError | None:
    """Return the InputError of pathlib's symbolic-link loop, or None for any other RuntimeError.

    ``Path.resolve()`` raises ``RuntimeError("Symlink loop from '...'")`` before Python 3.13
    (an OSError from 3.13 on), wherever a command resolves a path the user gave.
    """
    text = str(exc)
    if not text.startswith("Symlink loop from "):
        return None
    return InputError(f"{text.removeprefix('Symlink loop from ').strip(chr(39))}: a symbolic link loop; "
                      "expected a file or a folder")


@contextlib.contextmanager
def signals_raise(signals: tuple[int, ...] = (signal.SIGTERM, signal.SIGHUP)) -> Iterator[None]:
    """Within the block, turn ``signals`` into :class:`Terminated` raised in the main thread.

    Python runs signal handlers between bytecodes of the main thread, so the exception
    unwinds through every ``finally`` (the atomic writers' clean-up) exactly as Ctrl-C's
    KeyboardInterrupt does. Handlers an embedding program installed are left alone.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {}
    for number in signals:
        if signal.getsignal(number) is signal.SIG_DFL:
            previous[number] = signal.signal(number, _raise_terminated)
    try:
        yield
    finally:
        for number, handler in previous.items():
            signal.signal(number, handler)


def _raise_terminated(number, frame):
    raise Terminated(number)


@contextlib.contextmanager
def quiet_warnings(debug: bool = False) -> Iterator[None]:
    """Within the block, hold back every warning; after success print dragfit's own as one line each.

    A run that fails prints only its error line; numpy's and other libraries' warnings
    (overflow in a step, a degenerate fit) are printed in full, success or not, only with
    ``debug`` (``--debug``).
    """
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            yield
        finally:
            if debug:
                for item in caught:
                    sys.stderr.write(warnings.formatwarning(item.message, item.category, item.filename, item.lineno))
    if not debug:
        for item in caught:
            if issubclass(item.category, DragfitWarning):
                print(f"dragfit: warning: {' '.join(str(item.message).split())}", file=sys.stderr)
