"""Suite-wide hooks: the OpenFOAM tests skip without the solver, except in CI, where they fail; the
slow tests are marked for the fast subset (``python3 -m pytest -m "not openfoam and not slow"``)."""

from __future__ import annotations

import pytest

from tests.openfoam_gate import openfoam_gate


def pytest_runtest_setup(item):
    if item.get_closest_marker("openfoam") is None:
        return
    verdict, reason = openfoam_gate()
    if verdict == "skip":
        pytest.skip(reason)
    if verdict == "fail":
        pytest.fail(reason, pytrace=False)


#: The tests left out of the fast subset, by node-id prefix (a module, a test, or a test with its
#: parameters), with what makes each slow. Chosen from ``--durations`` on 2 cores (issue 19): a
#: few seconds or more each, together about two thirds of the time of the suite without OpenFOAM.
#: Kept here, in one place, rather than as decorators spread over the modules.
SLOW = {
    "tests/demo/test_demo.py": "dragfit demo end to end, on synthetic and on the bundled data",
    "tests/test_notebooks.py": "the three notebooks in a Jupyter kernel",
    "tests/test_docs.py::test_site_builds_strictly": "an mkdocs build",
    "tests/test_docs.py::test_a_broken_link_fails_the_build": "an mkdocs build",
    "tests/validate/test_sculling.py": "sculling validations on synthetic CFD with tethered sweeps",
    "tests/validate/test_validate.py::test_cli_writes_report": "dragfit validate with leave-one-out",
    "tests/validate/test_sculling_convergence.py": "synthetic sculling series through the convergence analysis",
    "tests/sim/test_sweep.py::test_local_pool_and_dask_cluster_give_the_same_numbers": "a Dask cluster",
    "tests/sim/test_dynamics.py::test_compiled_kernel_equals_the_numpy_integrator": "numba compilation",
    "tests/sim/test_mujoco_export.py::test_mujoco_agrees_with_dragfit_simulate": "MuJoCo runs to steady state",
    "tests/sim/test_figures.py": "simulations and sweeps for the figures",
    "tests/sim/test_elastica.py": "PyElastica rod runs",
    "tests/identify/test_cli.py::test_identify_writes_table_and_exports": "dragfit identify with figures",
    "tests/identify/test_cli.py::test_figures_are_print_resolution_pngs": "dragfit identify with figures",
    "tests/identify/test_coverage.py": "a coverage study over synthetic cases",
    "tests/identify/test_identify.py::test_any_table_is_recovered_at_any_rotation_rate": "hypothesis, many fits",
    "tests/identify/test_bundle.py::test_bundle_recovers_the_table_with_provenance": "identify with figures",
    "tests/fuzz/test_faults.py::test_a_signal_during_a_write_leaves_no_temporary_file": "subprocesses and signals",
    "tests/fuzz/test_resources.py::test_hostile_resources_are_refused_in_bounded_memory_and_time": "subprocesses",
    "tests/sim/test_cli.py::test_simulate_json_matches_the_api": "dragfit simulate runs as processes",
    "tests/sim/test_added_mass_option.py::test_cli_added_mass_choices": "dragfit simulate runs as processes",
    "tests/test_cli_units.py::test_single_run_starts_on_numpy_and_hands_long_runs_to_the_kernel": "numba compilation",
    "tests/identify/test_added_mass.py::test_intervals_cover_on_correlated_noise": "a coverage study",
    "tests/geometry/test_imported.py": "boolean mesh operations on imported surfaces",
    "tests/laws/test_passivity.py::test_the_free_swimmer_never_gives_work_out[numpy]": "the numpy free swimmer, 4 periods",
    "tests/laws/test_passivity.py::test_the_held_swimmer_never_gives_work_out": "periodic memory states, numpy RK4",
    "tests/laws/test_passivity.py::test_mujoco_never_gives_work_out": "MuJoCo runs",
    "tests/laws/test_passivity.py::test_pyelastica_never_gives_work_out": "a PyElastica rod run",
    "tests/laws/test_inflow.py::test_the_simulators_tethered_thrust_is_the_validations_under_the_inflow":
        "a sampled run against the tethered simulator",
    "tests/laws/test_inflow.py::test_identify_command_carries_the_models_and_simulate_swims_with_the_best":
        "dragfit identify with the memories' fits and the protocol's choice",
    "tests/validate/test_held_out.py": "synthetic held-out and towed runs through the protocol's study",
    "tests/laws/test_inflow.py::test_the_bootstrap_intervals_cover_on_correlated_noise": "a coverage study of refits",
    "tests/sim/test_cli.py::test_simulate_towed_reports_every_model_and_matches_the_api":
        "every model of the bundled table towed, as processes",
    "tests/fuzz/test_inputs.py::test_a_field_of_the_wrong_type_is_one_line_never_an_internal_error[coefficient table]":
        "twelve simulate runs of the bundled table's best model (a memory)",
    "tests/cfd/test_slurm.py": "a real SLURM's daemons and batch jobs, a wall-time kill and a resumed smoke case",
    "tests/fuzz/test_second_round.py::test_stdout_on_a_full_device_and_a_closed_stderr": "dragfit runs as processes",
}


@pytest.hookimpl(tryfirst=True)  # before -m deselects by marker
def pytest_collection_modifyitems(config, items):
    used, files = set(), set()
    for item in items:
        files.add(item.nodeid.split("::", 1)[0])
        for prefix in SLOW:
            if item.nodeid == prefix or item.nodeid.startswith((f"{prefix}::", f"{prefix}[")):
                item.add_marker(pytest.mark.slow)
                used.add(prefix)
    stale = [p for p in SLOW if p not in used and p.split("::", 1)[0] in files]
    if stale:  # a renamed test would otherwise fall into the fast subset unnoticed
        raise pytest.UsageError(f"tests/conftest.py: SLOW names no collected test: {', '.join(stale)}")
