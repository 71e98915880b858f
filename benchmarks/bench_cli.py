"""Issue 14 target: the command line answers at once, measured as whole processes (start-up,
imports, work, exit), the way a user meets it: `dragfit --help` under 0.3 s and one Fig. 9
`dragfit simulate` (A = 20 deg, psi = 30 deg, omega = 40 deg/s, the bundled table) under 1 s.

Both run through the installed console script's entry point, `python3 -c "from dragfit.cli
import main"` without a shell wrapper in between (pyenv's shim alone adds about 0.1 s). The
first simulate may compile the numba kernels into their cache (`cache=True`); the best of the
following runs is the figure. The same simulate is timed under every model the bundled table
carries (``--law NAME`` for each of ``dragfit.coefficients.table_models(load_table("bundled"))``,
the best of 3 runs each; the target holds under every one). Also reported: `--version`, a
command's `--help`, and the modules of the numeric stack that `dragfit --help` imports (none is
the point).
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ENTRY = "import sys; from dragfit.cli import main; sys.exit(main())"
FIG9 = ["simulate", "--amplitude", "20", "--offset", "30", "--omega", "40deg/s", "--json"]
HEAVY = ("numpy", "pandas", "xarray", "scipy", "trimesh", "numba", "matplotlib")


def _run(args: list[str]) -> tuple[float, float]:
    """Return the wall time and the CPU time (user + system) [s] of one whole process."""
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", ENTRY, *args], env=env, check=True, capture_output=True)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def _best(args: list[str], repeat: int = 7) -> tuple[float, float]:
    """Return the least wall and the least CPU time [s] of ``repeat`` runs (CPU: the figure on a
    machine shared with other jobs, where wall time measures the others' load too)."""
    runs = [_run(args) for _ in range(repeat)]
    return min(w for w, _ in runs), min(c for _, c in runs)


def bundled_models() -> list[str]:
    """Return the names of the models the bundled table carries, in the table's order."""
    code = ("import json; from dragfit.coefficients import load_table, table_models; "
            "print(json.dumps(list(table_models(load_table('bundled')))))")
    out = subprocess.run([sys.executable, "-c", code], env={**os.environ, "PYTHONPATH": str(ROOT)},
                         capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def by_law(repeat: int = 3) -> dict:
    """Return ``{model: {"s", "cpu_s", "met"}}``: the Fig. 9 simulate's best wall and CPU time [s] of
    ``repeat`` whole processes under ``--law`` each model of the bundled table, and whether it is under 1 s."""
    out = {}
    for name in bundled_models():  # one kernel for every model: the first FIG9 run of main() filled its cache
        wall, cpu = _best([*FIG9, "--law", name], repeat)
        out[name] = {"s": round(wall, 3), "cpu_s": round(cpu, 3), "met": wall < 1.0}
    return out


def main() -> dict:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    probe = ("import sys, contextlib, io; from dragfit.cli import main\n"
             "with contextlib.redirect_stdout(io.StringIO()):\n    try: main(['--help'])\n    except SystemExit: pass\n"
             f"print(','.join(m for m in {HEAVY!r} if m in sys.modules))")
    imported = subprocess.run([sys.executable, "-c", probe], env=env, capture_output=True, text=True, check=True)
    first, _ = _run(FIG9)                                # may fill numba's cache
    (help_s, help_cpu), (simulate_s, simulate_cpu) = _best(["--help"]), _best(FIG9)
    laws = by_law()
    return {"help_s": round(help_s, 3), "help_cpu_s": round(help_cpu, 3), "help_target_s": 0.3,
            "help_met": help_s < 0.3, "version_s": round(_best(["--version"])[0], 3),
            "simulate_help_s": round(_best(["simulate", "--help"])[0], 3),
            "fig9_simulate_s": round(simulate_s, 3), "fig9_simulate_cpu_s": round(simulate_cpu, 3),
            "fig9_simulate_first_s": round(first, 3), "fig9_simulate_target_s": 1.0,
            "fig9_simulate_met": simulate_s < 1.0,
            "fig9_simulate_by_law": laws, "fig9_simulate_every_law_met": all(r["met"] for r in laws.values()),
            "help_imports": [m for m in imported.stdout.strip().split(",") if m],
            "python_startup_s": round(min(_time_python() for _ in range(5)), 3),
            "load_average": os.getloadavg()[0]}


def _time_python() -> float:
    start = time.perf_counter()
    subprocess.run([sys.executable, "-c", "pass"], check=True)
    return time.perf_counter() - start


if __name__ == "__main__":
    print(json.dumps(main()))
