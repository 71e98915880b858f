"""The ``dragfit`` command line: a thin layer over the Python API (docs/cli.md).

Each subcommand lives in its own module of this package, exposing
``register(subparsers)`` that adds its parser and sets ``func(args) -> int``.
Exit codes: 0 success; 2 bad input or usage (one line on stderr, no traceback);
1 an internal error (traceback with ``--debug``).
"""

from __future__ import annotations

import argparse
import difflib
import importlib
import os
import re
import sys
import traceback
from pathlib import Path

from dragfit import __version__
from dragfit.cli._common import WRITE_ERRNOS, flush_stdout, stdout_error
from dragfit.cli.units import RULE
from dragfit.errors import DragfitError, InputError, Terminated
from dragfit.outputs import (input_error, package_data, protect, protecting_inputs, quiet_warnings, signals_raise,
                              symlink_loop)

#: Subcommand modules, in the order of the data flow, with the one-line summary of each.
COMMANDS = {
    "mesh": "write a segmented arm (STL regions seg01..segNN, base) and its segment table, or import one",
    "ingest": "read Fluent/OpenFOAM per-zone forces (or surface fields) into a forces dataset (NetCDF)",
    "cfd": "write, run, collect and analyse OpenFOAM cases of a moving arm (docs/model.md section 2)",
    "identify": "identify lambda_N, lambda_T per segment from forces datasets",
    "simulate": "run the planar two-arm swimmer to steady state",
    "sweep": "run a grid of gait parameters to steady state (NetCDF)",
    "validate": "compare the drag model's per-segment forces with the CFD forces",
    "export": "export a coefficient table for another simulator (MuJoCo swimmer, PyElastica arm)",
    "demo": "run meshes, ingest, identify, validate and simulate on the bundled CFD data",
}


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line, as docs/cli.md asks."""

    def error(self, message):  # noqa: D401 - argparse API
        where = self.prog.removeprefix("dragfit").strip()
        raise InputError(f"{where}: {message}" if where else message)


class _Commands:
    """The subparsers handed to a command module's ``register``: adds the summary of :data:`COMMANDS`."""

    def __init__(self, sub):
        self._sub = sub

    def add_parser(self, name: str, **kwargs) -> argparse.ArgumentParser:
        return self._sub.add_parser(name, help=COMMANDS[name], **kwargs)


def docs_path() -> Path | None:
    """Return the docs/ folder beside the installed package (a source or editable install), else None."""
    docs = Path(__file__).resolve().parents[2] / "docs"
    return docs if (docs / "index.md").is_file() else None


def _epilog() -> str:
    docs = docs_path()
    where = (f"here: {docs}" if docs else
             f"a wheel installs none: they are in the sdist of this version, docs/ of dragfit-{__version__}.tar.gz "
             f"('pip download --no-deps --no-binary :all: dragfit=={__version__}' fetches it), and "
             "'python3 -m dragfit.cli.reference' prints this command line's page")
    return (f"{RULE} Documentation: the Markdown pages in docs/ of the source tree ({where}): the model and its "
            "conventions, the file formats, the coefficient schema, this command line, the notebooks; 'mkdocs "
            "serve' in the source tree renders them as a site. 'dragfit COMMAND --help' for each command.")


def build_parser(commands=None) -> argparse.ArgumentParser:
    """Return the ``dragfit`` argument parser with ``commands`` (default: all) registered in full.

    The other commands get a stub: their name and summary, enough for the top-level help.
    """
    commands = tuple(COMMANDS) if commands is None else tuple(commands)
    parser = _Parser(prog="dragfit", description="Per-segment fluid drag coefficients of octopus-like arms from "
                     "CFD, and the swimming they predict (Sfakiotakis et al., ICRA 2012). The data flow: mesh -> "
                     "cfd -> ingest -> identify -> validate, simulate, sweep; demo runs it all on the bundled "
                     "data.", epilog=_epilog())
    parser.add_argument("--version", action="version", version=f"dragfit {__version__}")
    parser.add_argument("--debug", action="store_true", help="show tracebacks of internal errors")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    sub.required = True
    for name in COMMANDS:
        if name in commands:
            importlib.import_module(f"dragfit.cli.{name}").register(_Commands(sub))
        else:
            sub.add_parser(name, help=COMMANDS[name])
    return parser


def _chosen(argv: list[str]) -> tuple[str, ...]:
    """Return the command ``argv`` names (its first word that is no option), or () for none.

    Only that command's module is imported: the heavy stack (numpy, pandas, xarray, trimesh,
    numba) is imported by the command that needs it, so that ``dragfit --help`` answers at once.
    """
    word = next((a for a in argv if not a.startswith("-")), None)
    return (word,) if word in COMMANDS else ()


def negative_values(argv: list[str]) -> list[str]:
    """Return ``argv`` with ``--opt -5:5:5`` joined as ``--opt=-5:5:5`` (argparse reads -5... as an option)."""
    out: list[str] = []
    for arg in argv:
        if out and out[-1].startswith("--") and "=" not in out[-1] and _NEGATIVE.match(arg):
            out[-1] = f"{out[-1]}={arg}"
        else:
            out.append(arg)
    return out


_NEGATIVE = re.compile(r"^-[0-9.]")


def unknown_option(parser: argparse.ArgumentParser, argv: list[str]) -> str | None:
    """Return the one-line error for the first ``--option`` of ``argv`` that its command does not know,
    with the closest option it does know (``--ofset``: did you mean --offset?), or None.

    Checked before argparse parses, which would first report a required option as missing
    (``required: --offset``) and never say that ``--ofset`` was meant for it.
    """
    known, command = set(), []
    while parser is not None:
        chosen = None
        for action in parser._actions:  # argparse keeps no public list of a parser's options
            known.update(action.option_strings)
            if isinstance(action, argparse._SubParsersAction):
                chosen = next((action.choices[w] for w in argv if not w.startswith("-") and w in action.choices), None)
        if chosen is not None:
            command.append(chosen.prog.rsplit(" ", 1)[-1])
        parser = chosen
    for word in argv:
        if word == "--":
            return None
        name = word.split("=", 1)[0]
        if name.startswith("--") and name not in known and not any(k.startswith(name) for k in known):
            close = difflib.get_close_matches(name, sorted(o for o in known if o.startswith("--")), n=1, cutoff=0.6)
            where = " ".join(command)
            return (f"{where}: " if where else "") + f"unknown option {name}" + (
                f"; did you mean {close[0]}?" if close else f"; see 'dragfit {where + ' ' if where else ''}--help'")
    return None


def options_of(parser: argparse.ArgumentParser, args: argparse.Namespace) -> dict[str, str]:
    """Return ``{parameter: option}`` of the command ``args`` ran: each option's destination, and the
    library parameters the command's module names in ``set_defaults(parameters={...})``."""
    flags: dict[str, str] = {}
    while parser is not None:
        chosen = None
        for action in parser._actions:  # argparse keeps no public list of a parser's options
            if isinstance(action, argparse._SubParsersAction):
                chosen = action.choices.get(getattr(args, action.dest, None))
            elif action.option_strings:
                flags[action.dest] = next((o for o in action.option_strings if o.startswith("--")),
                                          action.option_strings[0])
        parser = chosen
    return {**flags, **getattr(args, "parameters", {})}


def as_options(exc: InputError, flags: dict[str, str]) -> str:
    """Return the message of a library's InputError with the parameters it names shown as options.

    A ParameterError's leading parameter, and every parameter of ``exc.options`` where it stands
    as a word (``allow_incomplete`` -> ``--allow-incomplete``); the library never names a flag.
    """
    text = str(exc)
    parameter = getattr(exc, "parameter", None)
    if parameter in flags:
        text = flags[parameter] + text[len(parameter):]
    for name in getattr(exc, "options", ()):
        if name in flags:
            text = re.sub(rf"(?<![\w./-]){re.escape(name)}(?![\w/-]|\.\w)", flags[name], text)  # no file name
    return text


def standard_streams() -> None:
    """Give a closed stdin, stdout or stderr /dev/null, before anything opens a file.

    With file descriptor 2 closed, Python's ``sys.stderr`` is None and ``print(file=None)`` writes to
    stdout (progress and errors once broke ``--json``'s one object), and the next file opened would
    take descriptor 2, where any library's messages would land in an output file.
    """
    for fd in (0, 1, 2):
        try:
            os.fstat(fd)
        except OSError:
            null = os.open(os.devnull, os.O_RDWR)
            if null != fd:
                os.dup2(null, fd)
                os.close(null)
    if sys.stdout is None:
        sys.stdout = open(1, "w", closefd=False, encoding="utf-8")
    if sys.stderr is None:
        sys.stderr = open(2, "w", closefd=False, encoding="utf-8")


def non_utf8(argv) -> str | None:
    """Return the first argument that is not UTF-8 (a file name of other bytes), else None: dragfit records
    every input's name in its outputs' provenance (JSON, NetCDF attributes), which are UTF-8."""
    for arg in argv:
        try:
            str(arg).encode("utf-8")
        except UnicodeEncodeError:
            return str(arg)
    return None


def main(argv: list[str] | None = None) -> int:
    """Run the command line; return the exit code (also used as the console script)."""
    standard_streams()
    argv = sys.argv[1:] if argv is None else argv
    debug = "--debug" in argv
    flags: dict[str, str] = {}
    try:
        with signals_raise(), quiet_warnings(debug), protecting_inputs():
            protect(package_data())  # the bundled data are every command's inputs
            bad = non_utf8(argv)
            if bad is not None:
                raise InputError(f"{ascii(bad)}: not UTF-8; expected a name dragfit can record in its outputs' "
                                 "provenance (rename it, or link to it under a UTF-8 name)")
            argv = negative_values(argv)
            parser = build_parser(_chosen(argv))
            unknown = unknown_option(parser, argv)
            if unknown:
                raise InputError(unknown)
            args = parser.parse_args(argv)
            flags = options_of(parser, args)
            code = int(args.func(args) or 0)
            flush_stdout()  # a full stdout is this command's failure, not one at exit
            return code
    except InputError as exc:
        print(f"dragfit: error: {_one_line(as_options(exc, flags))}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:  # e.g. cfd run's RunInterrupted, which says where it stopped
        print(f"dragfit: {_one_line(exc) or 'interrupted'}", file=sys.stderr)
        return 130
    except Terminated as exc:  # SIGTERM, SIGHUP: clean-ups ran as for Ctrl-C
        print(f"dragfit: terminated by signal {exc.signum}", file=sys.stderr)
        return 128 + exc.signum
    except DragfitError as exc:  # a known failure that is not the user's input (e.g. solver missing)
        print(f"dragfit: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except OSError as exc:
        if exc.filename is None and exc.errno in WRITE_ERRNOS:  # every file dragfit writes names its path
            print(f"dragfit: error: {_one_line(stdout_error(exc))}", file=sys.stderr)
            return 2
        if exc.filename is None:  # not about a path the user gave: a bug
            return _internal(exc, debug)
        print(f"dragfit: error: {_one_line(input_error(exc))}", file=sys.stderr)  # a symlink loop, a permission
        return 2
    except RuntimeError as exc:
        loop = symlink_loop(exc)
        if loop is None:
            return _internal(exc, debug)
        print(f"dragfit: error: {_one_line(loop)}", file=sys.stderr)
        return 2
    except Exception as exc:  # a bug
        return _internal(exc, debug)


def _internal(exc: BaseException, debug: bool) -> int:
    if debug:
        traceback.print_exc()
    print(f"dragfit: internal error: {type(exc).__name__}: {_one_line(exc)}"
          + ("" if debug else " (rerun with --debug for the traceback)"), file=sys.stderr)
    return 1


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
