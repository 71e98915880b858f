"""OpenFOAM forces files of every fork and version, restarts, bins and case manifests.

Reference values: the fixture rule of conftest.py. Tolerance 1e-12 relative: decimal inputs
of at most 4 significant digits, one parse, plus the sum of two parts for the Foundation
layout (a few ulp).
"""

import json
import warnings

import numpy as np
import pytest

from dragfit.cfd import ingest, openfoam_forces
from dragfit.cfd.ingest import UnmappedZoneWarning
from dragfit.errors import FormatError, InputError


def _ingest(path, geometry=None, **kw):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnmappedZoneWarning)
        kw.setdefault("omega", 1.0)
        return ingest([path], geometry=geometry, **kw)


@pytest.mark.parametrize("case, steps, layout", [
    ("openfoam_v1912", [1, 2, 3], "ESI v1612-v2112"),
    ("openfoam_v2206_flat", [1, 2, 3], "ESI v2206+"),
    ("openfoam_foundation8_porous", [1, 2, 3], "Foundation"),
    ("openfoam_foundation9_restart", [1, 2, 3], "Foundation"),  # duplicated row at the restart time
    ("openfoam_v1912_restarts", [1, 2, 3], "ESI v1612-v2112"),  # later <startTime> folder / force_<t>.dat wins
])
def test_layouts_read_total_and_parts_by_header_name(fixtures, geometry, rule, case, steps, layout):
    ds = _ingest(fixtures / case, geometry)
    np.testing.assert_allclose(ds["time"].values, 0.01 * np.array(steps), rtol=1e-12)
    np.testing.assert_allclose(ds["force"].values, rule(steps), rtol=1e-12)
    # the parts are named from the header: pressure + viscous = total on every fork
    np.testing.assert_allclose(ds["force_pressure"].values, rule(steps, "pressure"), rtol=1e-12)
    np.testing.assert_allclose(ds["force_viscous"].values, rule(steps, "viscous"), rtol=1e-12)
    assert ds.attrs["solver"] == f"OpenFOAM ({layout})"


def test_v1912_moments_and_base_zone(fixtures, geometry):
    with pytest.warns(UnmappedZoneWarning, match="forces_base"):
        ds = ingest([fixtures / "openfoam_v1912"], omega=1.0, geometry=geometry)
    np.testing.assert_array_equal(ds["moment"].sel(component="z").values, [[0.1, 0.2]] * 3)
    np.testing.assert_array_equal(ds["unmapped_force"].sel(zone="forces_base").values, [[7, 8, 9]] * 3)
    assert "residuals" not in json.dumps(ds.attrs["inputs"])  # other function objects are not force files


def test_postprocessing_folder_and_single_object_folder(fixtures, geometry, rule):
    ds = _ingest(fixtures / "openfoam_v1912" / "postProcessing", geometry)
    np.testing.assert_allclose(ds["force"].values, rule([1, 2, 3]), rtol=1e-12)
    raws = openfoam_forces.read(fixtures / "openfoam_v1912" / "postProcessing" / "forces_seg01")
    assert [r.table.columns[0][0] for r in raws] == ["forces_seg01"]


def test_time_names_trailing_spaces_porous_and_no_final_newline(fixtures, geometry, rule):
    ds = _ingest(fixtures / "openfoam_v1912_quirks", geometry)
    # 9e-05, 0.0001, 0.00011: mixed notation; the last row has no newline and must be kept
    np.testing.assert_array_equal(ds["time"].values, [9e-05, 0.0001, 0.00011])
    np.testing.assert_allclose(ds["force"].values, rule([1, 2, 3]), rtol=1e-12)
    assert "force_porous" in ds


def test_binned_whole_arm_object_maps_bins_to_segments(fixtures, geometry, rule):
    with pytest.warns(UnmappedZoneWarning, match="forces_arm"):
        ds = ingest([fixtures / "openfoam_v1912_binned_cumulative"], omega=1.0, geometry=geometry,
                    cumulative_bins=True)
    # bin 1 is a running sum of bins 0 and 1: differencing gives back segment 2 of the rule
    np.testing.assert_allclose(ds["force"].values, rule([1, 2]), rtol=1e-12)
    # the whole-arm total of force.dat equals the sum of the segments (conservation)
    np.testing.assert_allclose(ds["unmapped_force"].sel(zone="forces_arm").values,
                               ds["force"].sum("segment").values, rtol=1e-12)


def test_case_manifest_supplies_metadata_and_map(fixtures, rule):
    with warnings.catch_warnings():  # the manifest maps the cap to no segment: expected, no note (issue 14)
        warnings.simplefilter("error", UnmappedZoneWarning)
        ds = ingest([fixtures / "openfoam_case_manifest"])
    assert "capForces" in ds["unmapped_force"].coords["zone"].values  # kept, not dropped
    # the case is named by its folder (as the user sees it), not by the manifest's set-up name 'fixture-mrf'
    assert (ds.attrs["case"], ds.attrs["configuration"], ds.attrs["omega_rad_s"], ds.attrs["frame"]) == \
        ("openfoam_case_manifest", "concave", 2.0, "rotating")
    assert ds.attrs["solver"] == "OpenFOAM v1912" and ds.attrs["density_kg_m3"] == 998.0
    assert json.loads(ds.attrs["arm_geometry"])["parameters"]["n_segments"] == 2
    np.testing.assert_allclose(ds["force"].values, rule([1, 2, 3]), rtol=1e-12)
    np.testing.assert_array_equal(ds["theta"].values, 2.0 * ds["time"].values)  # theta = omega t, the one product


def test_command_line_options_override_the_manifest_where_they_agree(fixtures):
    """The case name and the patch map may override the manifest; omega and frame must agree with it
    (issue 13: a contradicting --omega silently changed theta and every lambda)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UnmappedZoneWarning)
        ds = ingest([fixtures / "openfoam_case_manifest"], case="renamed", omega=2.0, frame="rotating",
                    mapping=["proximal=2", "distal=1"])
    assert (ds.attrs["case"], ds.attrs["omega_rad_s"], ds.attrs["frame"]) == ("renamed", 2.0, "rotating")
    assert ds["force"].sel(segment=1, component="x").values[0] == 2.1  # distal now segment 1
    with pytest.raises(InputError, match=r"omega 0.5 contradicts the case manifest .*: omega_rad_s is 2.0"):
        ingest([fixtures / "openfoam_case_manifest"], omega=0.5)
    with pytest.raises(InputError, match=r"frame 'inertial' contradicts .*: frame is 'rotating'"):
        ingest([fixtures / "openfoam_case_manifest"], frame="inertial")


def test_kinematic_forces_are_multiplied_once(fixtures, geometry, rule):
    ds = _ingest(fixtures / "openfoam_v1912", geometry, kinematic=True)
    np.testing.assert_allclose(ds["force"].values, 1000.0 * rule([1, 2, 3]), rtol=1e-12)  # docs/model.md rho
    assert ds.attrs["density_kg_m3"] == 1000.0
    ds = _ingest(fixtures / "openfoam_v1912", geometry, kinematic=True, rho=998.2)
    np.testing.assert_allclose(ds["force"].values, 998.2 * rule([1, 2, 3]), rtol=1e-12)
    np.testing.assert_allclose(ds["moment"].sel(component="z").values, [[99.82, 199.64]] * 3, rtol=1e-12)
    with pytest.raises(InputError, match="rho: given without kinematic"):
        _ingest(fixtures / "openfoam_v1912", geometry, rho=998.2)


def test_bad_openfoam_inputs(fixtures, geometry):
    with pytest.raises(FormatError, match=r"force.dat: line 6: truncated last row has 6 numbers"):
        _ingest(fixtures / "bad_openfoam_truncated", geometry)
    with pytest.raises(FormatError, match=r"no '# Time \.\.\.' header line"):
        _ingest(fixtures / "bad_openfoam_no_time_header" / "force.dat", geometry, fmt="openfoam")
    with pytest.raises(FormatError, match="folder without OpenFOAM force files"):
        _ingest(fixtures / "bad_empty_folder", geometry)
    with pytest.raises(InputError, match="omega: missing"):
        ingest([fixtures / "openfoam_v1912"], geometry=geometry)
    with pytest.raises(InputError, match="config: missing"):
        ingest([fixtures / "openfoam_v1912"], omega=1.0)


def test_time_going_back_inside_one_file(tmp_path):
    openfoam_forces.write(tmp_path, np.array([0.1, 0.2, 0.3]), {"seg01": np.ones((3, 3))})
    path = tmp_path / "postProcessing" / "forces_seg01" / "0" / "force.dat"
    path.write_text(path.read_text().replace("0.3 ", "0.15"))
    with pytest.raises(FormatError, match=r"line 7: time 0.15 does not exceed 0.2"):
        openfoam_forces.read_file(path)
