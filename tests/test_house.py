"""The house rules that a review checks by reading (issue 22, section 4), checked by the code itself.

- a library error names a parameter, never a command-line flag: only dragfit/cli/ says ``--omega``
  (the CLI shows a ParameterError's parameter as its option, :func:`dragfit.cli.as_options`);
- no lambda bound to a name (a ``def`` says what it is);
- the paper's constants once, beside their names: water's density and viscosity (dragfit.water) and
  the main body's drag (BODY_LAMBDA) are not repeated as bare numbers.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

from dragfit.cli import as_options
from dragfit.errors import InputError, ParameterError

PACKAGE = Path(__file__).resolve().parents[1] / "dragfit"
FLAG = re.compile(r"(?<![\w-])--[a-z][a-z0-9-]*")
#: Modules that are command lines of their own (argparse inside), write shell scripts, or read command
#: lines from a file (a campaign's ``setup`` strings are ``dragfit cfd setup`` arguments)
STANDALONE = {"cli", "sim/mujoco_simulate.py", "identify/bundle.py", "demo.py", "cfd/openfoam_case.py",
              "cfd/campaign.py"}


def _library():
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE).as_posix()
        if rel.split("/")[0] not in STANDALONE and rel not in STANDALONE:
            yield rel, ast.parse(path.read_text(encoding="utf-8"))


def _messages(tree):
    """Yield ``(line, text)`` of every string constant inside a raise or a warnings.warn call."""
    for node in ast.walk(tree):
        call = node.exc if isinstance(node, ast.Raise) and isinstance(node.exc, ast.Call) else \
            node if isinstance(node, ast.Call) and getattr(node.func, "attr", None) == "warn" else None
        if call is None:
            continue
        for arg in call.args:
            for sub in ast.walk(arg):
                if isinstance(sub, ast.Constant) and isinstance(sub.value, str):
                    yield node.lineno, sub.value


def test_library_errors_name_parameters_not_flags():
    found = [f"{rel}:{line}: {FLAG.findall(text)}" for rel, tree in _library() for line, text in _messages(tree)
             if FLAG.search(text)]
    assert found == [], "library messages naming command-line flags:\n" + "\n".join(found)


def test_the_command_line_shows_a_parameter_as_its_option():
    flags = {"omega": "--omega", "allow_incomplete": "--allow-incomplete", "mapping": "--map"}
    assert as_options(ParameterError("omega", "expected a positive rate [rad/s], got 0"), flags) == \
        "--omega: expected a positive rate [rad/s], got 0"
    assert as_options(InputError("a.nc: incomplete; pass allow_incomplete (mapping.py)", options=("allow_incomplete",
                                                                                              "mapping")), flags) == \
        "a.nc: incomplete; pass --allow-incomplete (mapping.py)"  # a word, not part of a file name


def test_no_lambda_is_bound_to_a_name():
    found = [f"{p.relative_to(PACKAGE)}:{node.lineno}" for p in sorted(PACKAGE.rglob("*.py"))
             for node in ast.walk(ast.parse(p.read_text(encoding="utf-8")))
             if isinstance(node, ast.Assign) and isinstance(node.value, ast.Lambda)]
    assert found == []


#: Names of a parameter or constant that is a property of water, which dragfit.water holds once.
WATER = re.compile(r"(^|_)(rho|density|nu|viscosity)($|_)", re.I)


def test_a_named_constant_is_not_repeated_as_a_number():
    """0.19 kg/m (the body's drag, Section V) is BODY_LAMBDA, and water's density and viscosity are
    dragfit.water's: no default or constant of such a name is a bare number elsewhere (the standalone
    MuJoCo script, which imports nothing of dragfit, keeps its own)."""
    found = []
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE).as_posix()
        if rel in ("water.py", "sim/mujoco_simulate.py"):
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Constant) and node.value == 0.19 and rel != "laws/base.py":
                found.append(f"{rel}:{node.lineno}: 0.19 (BODY_LAMBDA)")
            pairs = []
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                args = node.args.args[len(node.args.args) - len(node.args.defaults):] + node.args.kwonlyargs
                defaults = node.args.defaults + [d for d in node.args.kw_defaults]
                pairs = [(a.arg, d) for a, d in zip(args, defaults) if d is not None]
            elif isinstance(node, (ast.Assign, ast.AnnAssign)):
                targets = node.targets if isinstance(node, ast.Assign) else [node.target]
                pairs = [(t.id if isinstance(t, ast.Name) else getattr(t, "attr", ""), node.value) for t in targets]
            for name, value in pairs:
                if WATER.search(name) and isinstance(value, ast.Constant) and isinstance(value.value, float):
                    found.append(f"{rel}:{node.lineno}: {name} = {value.value} (dragfit.water)")
    assert found == [], "\n".join(found)


TESTS = PACKAGE.parent / "tests"
#: Keyword arguments that are a comparison's tolerance (pytest.approx, numpy.testing, math.isclose).
TOLERANCES = {"abs", "atol", "abs_tol", "rel", "rtol", "rel_tol"}
#: Calls whose rtol/atol are a solver's accuracy, not a comparison's.
SOLVERS = {"solve_ivp", "steady_state_batch", "swim", "tether"}


def few_ulps_tolerances(source: str) -> list[int]:
    """Return the lines of ``source`` where a comparison takes a literal tolerance below 1e-12.

    Below 1e-12 (some 4500 ulps of 1) a tolerance is a few ulps of a sum, which holds on one CPU
    and numpy build and fails on another (tests/roundoff.py): such a comparison counts its
    roundings with ``tests.roundoff.ulps`` or, where the arithmetic is exact, asserts equality.
    """
    lines = []
    for node in ast.walk(ast.parse(source)):
        if not isinstance(node, ast.Call):
            continue
        func = node.func.attr if isinstance(node.func, ast.Attribute) else getattr(node.func, "id", "")
        if func in SOLVERS:
            continue
        for keyword in node.keywords:
            value = keyword.value
            if (keyword.arg in TOLERANCES and isinstance(value, ast.Constant)
                    and isinstance(value.value, (int, float)) and 0 < value.value < 1e-12):
                lines.append(value.lineno)
    return sorted(lines)


def test_no_test_tolerance_is_a_few_ulps():
    found = [f"{path.relative_to(TESTS.parent)}:{line}" for path in sorted(TESTS.rglob("*.py"))
             for line in few_ulps_tolerances(path.read_text(encoding="utf-8"))]
    assert found == [], "tolerances of a few ulps (count them with tests/roundoff.py's ulps):\n" + "\n".join(found)


def test_the_tolerance_check_can_fail():
    assert few_ulps_tolerances("assert x == pytest.approx(2.0, abs=1e-15)\n"
                               "np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-13)\n") == [1, 2]
    assert few_ulps_tolerances("assert x == pytest.approx(2.0, abs=ulps(16, 2.0))\n"
                               "solve_ivp(f, (0, 1), y0, rtol=1e-13)\nnp.isclose(a, b, rtol=1e-12)\n") == []
