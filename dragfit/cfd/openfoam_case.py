"""OpenFOAM v1912 case of the paper's rotating-arm experiment (docs/model.md section 2).

:func:`write_case` turns a configuration and an angular speed into a complete, self-contained
case folder: the arm's multi-solid STL (``constant/triSurface/arm.stl``, solids ``seg01``..
``segNN`` and ``base``), a blockMesh background box of the paper's proportions, feature edges,
snappyHexMesh with one wall patch per segment and the base, rigid rotation of the whole mesh
about the base axis (+z through the origin) or, with ``motion="mrf"``, a static mesh with a
multiple-reference-frame zone, or a prescribed rotation theta(t) (sculling, oscillation;
:mod:`dragfit.cfd.motion`) as OpenFOAM's ``tabulated6DoFMotion`` table, still water, laminar
pimpleFoam, one ``forces`` function object per patch, ``decomposeParDict``, an ``Allrun``
script and the manifest ``dragfit-case.json`` (docs/data-model.md section 2).

The frame is the CFD frame of docs/model.md section 2: base centre at the origin, arm along +x at
theta = 0, rotation about +z, oral side toward +y. Domain (default, the paper's 46 D x 31 D x
20 D): x in [-15 D, 31 D] (the base 15 D from the upstream end of the axial extent),
y in [-15 D, 16 D] (15 D from the lateral edge behind the arm), z in [-10 D, 10 D]; the swept
quarter disc (x, y in [0, 10 D]) and the wake behind the arm (the quadrant x > 0, y < 0 of the
rotating mesh) lie inside.

Resolution levels form one ladder of constant ratio: level ``k`` has background cells of
``D * 2**(-k/3)`` (a ratio of 2**(1/3) = 1.26 in cell size between neighbours) and the same
refinement levels on top, so every cell size of the mesh scales together. Named levels:

=======  ===  ==========  ==========  =============================================================
name      k   background  tip cells   measured (suckered straight arm, 3 prism layers, 90 deg at 1 rad/s, CPU time)
=======  ===  ==========  ==========  =============================================================
k-4      -4   2.52 D      1.58 mm     33,631 cells, 1,099 steps, 3.3 min
smoke    -3   2 D         1.25 mm     45,296 cells, 1,343 steps, 5.7 min
k-2      -2   1.59 D      0.99 mm     67,782 cells, 967 steps, 7.6 min
k-1      -1   1.26 D      0.79 mm     104,819 cells, 1,039 steps, 11.1 min (the bundled cases)
coarse    0   1 D         0.625 mm    estimate: ~150k cells, ~20 min
medium    1   0.79 D      0.50 mm     estimate: ~200k cells, ~1,700 steps, ~40 min (204,278 cells without layers)
fine      2   0.63 D      0.39 mm     estimate: ~330k cells, ~2,600 steps, 1.5-2 h
=======  ===  ==========  ==========  =============================================================

Any integer ``k`` is accepted too (``--resolution -1``). Measured cell counts and run costs are
in :data:`RESOLUTIONS` and in the table of ``cfd_data/README.md``.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from dragfit import __version__
from dragfit.atomic import atomic_folder, atomic_write
from dragfit.cfd.case_manifest import MANIFEST, SCHEMA, read_case_manifest
from dragfit.cfd.foam_dict import OPENFOAM_VERSION, foam_file, vec
from dragfit.cfd.motion import (LEGACY, Impulsive, Motion, Oscillation, Sculling, from_record, motion_table,
                                to_record)
from dragfit.cfd.surface_output import surface_function_objects, surface_manifest
from dragfit.cfd.tethered_rig import (PREMOVE_STEPS, SYMMETRY, TANK, TwoArmRig, block_corners, block_counts,
                                      check_rig, location_in_water, premove_table, rig_from_record, settle_times)
from dragfit.cfd.towing import Tow, check_tow, stroke_directions, tow_from_record, towed_bounds, wake_shifts
from dragfit.errors import InputError, ParameterError
from dragfit.outputs import check_case_target
from dragfit.geometry import CONFIGURATIONS, DEFAULT_BENDS, ArmParameters, Bend, build_arm, parse_geometry_record
from dragfit.geometry.imported import read_arm_folder
from dragfit.geometry.manifest import IMPORTED
from dragfit.geometry.export import write_stl
from dragfit.water import DENSITY, KINEMATIC_VISCOSITY

#: The command whose folders ``write_case`` may replace (``force``): its own, named in their marker.
SETUP = "dragfit cfd setup"

MOTIONS = tuple(LEGACY)  # the impulsive motions by their manifest names: mesh rotation, MRF
MOTION_TABLE = "constant/motion.dat"  # tabulated6DoFMotion's table of a prescribed motion
PREMOVE_TABLE = "constant/premove.dat"  # the two-arm rig: the mesh from mid-stroke to theta = 2A and 0
PREMOVE_CONTROL = "system/controlDict.premove"  # the rig's pre-move (moveDynamicMesh) in pseudo-time
FARFIELD = "farfield"
KEPT_CHECKPOINTS = 2  # controlDict purgeWrite of a checkpointed case: the latest two written times
CHECKPOINTS_PER_CYCLE = 4  # the default checkpoint interval: a quarter cycle (the impulsive run: a quarter of it)
MAX_CO = 0.9  # [-] controlDict maxCo
RIG_MAX_SKEWNESS = 3.0  # [-] snappyHexMesh's skewness limit on the two-arm rig's morphing mesh

#: Named resolution levels -> ladder index k (background cell D * 2**(-k/3)), with the
#: measured size and cost (suckered straight arm, omega 1 rad/s, 90 deg, 2 ranks, shared machine).
RESOLUTIONS = {
    "smoke": -3,   # 37,768 cells suckered, 31,000 plain (the CI smoke test)
    "coarse": 0,   # 125,169 cells (suckered straight arm), 1,129 steps
    "medium": 1,   # 204,278 cells, 1,712 steps
    "fine": 2,     # ~330k cells, ~2,600 steps (estimate)
}


@dataclass(frozen=True)
class Domain:
    """The background box in units of the base diameter D, CFD frame. [D]

    The defaults are the paper's 46 D x 31 D x 20 D with the base 15 D from the upstream
    (x) and lateral (y) edges.
    """

    x_min: float = -15.0
    x_max: float = 31.0
    y_min: float = -15.0
    y_max: float = 16.0
    z_min: float = -10.0
    z_max: float = 10.0

    def bounds(self, D: float) -> tuple[np.ndarray, np.ndarray]:
        """Return the box corners ``(lo, hi)``, each (3,) float. [m]"""
        return (D * np.array([self.x_min, self.y_min, self.z_min]),
                D * np.array([self.x_max, self.y_max, self.z_max]))


@dataclass(frozen=True)
class Layers:
    """Prism layers that snappyHexMesh grows on the arm's walls (``addLayers``).

    Sizes are relative to the local surface cell (``relativeSizes true``), so the layers shrink
    with every other cell from one ladder level to the next and a convergence series keeps one
    refinement ratio. The defaults come from the laminar boundary layer of the paper's case
    (:func:`boundary_layer_thickness`: delta ~ d / sqrt(Re_d), 0.1-0.4 mm at 1 rad/s): three
    layers whose outermost is 0.4 of the surface cell put the first cell at 0.26 of the surface
    cell (0.26 mm on the tip segments at k = -2), the whole stack at about one surface cell.

    n : int
        Layers requested on every arm patch and the base cap. [-]
    expansion_ratio : float
        Thickness ratio of neighbouring layers, wall outward. [-]
    final_thickness : float
        Thickness of the outermost layer over the local surface cell size. [-]
    """

    n: int = 3
    expansion_ratio: float = 1.25
    final_thickness: float = 0.4

    @property
    def first_thickness(self) -> float:
        """Thickness of the wall-adjacent layer over the local surface cell size. [-]"""
        return self.final_thickness / self.expansion_ratio ** (self.n - 1)

    @property
    def total_thickness(self) -> float:
        """Thickness of the whole stack over the local surface cell size. [-]"""
        return sum(self.first_thickness * self.expansion_ratio ** i for i in range(self.n))

    def record(self) -> dict:
        """Return the manifest's ``layers`` object."""
        return {"n": self.n, "expansion_ratio": self.expansion_ratio,
                "final_thickness_rel": self.final_thickness}


def layers_from_record(record) -> Layers | None:
    """Return the :class:`Layers` of a manifest's ``layers`` object (``None``: a mesh without layers)."""
    if record is None:
        return None
    return Layers(int(record["n"]), float(record["expansion_ratio"]), float(record["final_thickness_rel"]))


def boundary_layer_thickness(d, speed, nu: float = KINEMATIC_VISCOSITY):
    """Return the laminar boundary-layer thickness scale d / sqrt(Re_d) of a cylinder in cross-flow. [m]

    d : (n,) float
        Cylinder diameters. [m]
    speed : (n,) float
        Speeds normal to the axis. [m/s]
    nu : float
        Kinematic viscosity. [m^2/s]

    The viscous length of the attached boundary layer on a circular cylinder scales as
    d Re_d^(-1/2) with Re_d = speed d / nu (Schlichting & Gersten, Boundary-Layer Theory, the
    cylinder's front stagnation flow); the 99 % thickness is a few times this scale.
    """
    d = np.asanyarray(d, dtype=float)
    return d / np.sqrt(np.asanyarray(speed, dtype=float) * d / nu)


@dataclass(frozen=True)
class Mesh:
    """Mesh settings of one resolution level (lengths in units of D where named ``_D``).

    k : int
        Ladder index; background cell size D * 2**(-k/3). [-]
    surface_level, tip_level : int
        snappyHexMesh surface refinement on the segments (and base) / on the thin tip
        segments (centre diameter below ``tip_diameter_D``). [-]
    near_level, near_distance_D : int, float
        Refinement level within a distance of the arm. [-], [D]
    box_level, wake_level : int
        Levels of the box around the arm and of the wake box behind it. [-]
    """

    k: int
    surface_level: int = 4
    tip_level: int = 5
    tip_diameter_D: float = 0.4
    near_level: int = 3
    near_distance_D: float = 0.2
    box_level: int = 2
    wake_level: int = 1
    cells_between_levels: int = 3
    layers: Layers | None = None

    @property
    def background_D(self) -> float:
        """Background cell size. [D]"""
        return 2.0 ** (-self.k / 3.0)


def resolution_mesh(resolution) -> Mesh:
    """Return the :class:`Mesh` of a level name (``smoke``, ``coarse``, ...) or ladder index."""
    if isinstance(resolution, str) and resolution in RESOLUTIONS:
        return Mesh(RESOLUTIONS[resolution])
    try:  # an integer, or the "k<index>" name the manifest records for unnamed levels
        k = int(str(resolution).removeprefix("k"))
    except ValueError:
        raise ParameterError("resolution", f"expected one of {', '.join(RESOLUTIONS)} or an integer "
                             f"ladder index, got {resolution!r}") from None
    if not -6 <= k <= 9:
        raise ParameterError("resolution", f"ladder index {k} out of range; expected -6..9")
    return Mesh(k)


def resolution_name(mesh: Mesh) -> str:
    """Return the level's name, or ``"k<index>"`` for an unnamed ladder index."""
    names = {k: name for name, k in RESOLUTIONS.items()}
    return names.get(mesh.k, f"k{mesh.k}")


# --- the dictionaries -----------------------------------------------------------------------

def block_mesh_dict(lo, hi, cell: float) -> dict:
    """Return blockMeshDict entries: one hex block of about ``cell``-sized cells. [m]"""
    n = np.maximum(1, np.ceil((hi - lo) / cell - 1e-9)).astype(int)
    x0, y0, z0 = lo
    x1, y1, z1 = hi
    corners = [(x0, y0, z0), (x1, y0, z0), (x1, y1, z0), (x0, y1, z0),
               (x0, y0, z1), (x1, y0, z1), (x1, y1, z1), (x0, y1, z1)]
    return hex_block_dict(corners, n, [(FARFIELD, "patch", "(0 3 2 1) (4 5 6 7) (0 4 7 3) (1 2 6 5) (0 1 5 4) (3 7 6 2)")])


def rig_block_mesh_dict(rig: TwoArmRig, amplitude: float, D: float, L: float, cell: float,
                        towed: bool = False) -> dict:
    """Return blockMeshDict entries of the two-arm rig: one hex block in the body's axes. [m]

    Face ``(0 1 5 4)`` is the symmetry plane (patch ``symmetry``); the other five are the far
    field (patch ``farfield``) or, in a tank, its no-slip walls (patch ``tank``, type wall).
    """
    outer, kind = (FARFIELD, "patch") if rig.tank_m is None else (TANK, "wall")
    return hex_block_dict(block_corners(rig, amplitude, D, L, towed), block_counts(rig, amplitude, D, L, cell, towed),
                          [(outer, kind, "(0 3 2 1) (4 5 6 7) (0 4 7 3) (1 2 6 5) (3 7 6 2)"),
                           (SYMMETRY, "symmetryPlane", "(0 1 5 4)")])


def hex_block_dict(corners, counts, patches) -> dict:
    """Return blockMeshDict entries of one hex block: 8 corners [m], cell counts, ``(name, type, faces)`` patches."""
    boundary = "".join(f"    {name}\n    {{\n        type {kind};\n        faces\n        (\n            {faces}\n"
                       f"        );\n    }}\n" for name, kind, faces in patches)
    return {
        "scale": 1,
        "vertices": "\n(\n" + "".join(f"    {vec(c)}\n" for c in corners) + ")",
        "blocks": f"\n(\n    hex (0 1 2 3 4 5 6 7) ({counts[0]} {counts[1]} {counts[2]}) simpleGrading (1 1 1)\n)",
        "edges": "()",
        "boundary": "\n(\n" + boundary + ")",
        "mergePatchPairs": "()",
    }


def surface_feature_dict() -> dict:
    """Return surfaceFeatureExtractDict entries (feature edges of the arm and its region edges)."""
    return {"arm.stl": {
        "extractionMethod": "extractFromSurface",
        # 150 deg keeps the ring edges between segments (region edges) and the sucker rims
        "extractFromSurfaceCoeffs": {"includedAngle": 150},
        "subsetFeatures": {"nonManifoldEdges": "no", "openEdges": "yes"},
        "writeObj": "no",
    }}


def snappy_dict(arm, mesh: Mesh, lo, hi, location, swept=None, wake_shift=None) -> dict:
    """Return snappyHexMeshDict entries: one wall patch per STL region, prism layers if ``mesh.layers``.

    wake_shift : (m, 3) float or None
        A towed case (:mod:`dragfit.cfd.towing`): how far the stream carries the water in one
        cycle [m]; the wake box also covers the arm box moved by each, within the domain less D.

    swept : (2, 3) float or None
        The two-arm rig: the bounds of the arm over its whole stroke [m]; the arm box is these
        plus D/2, the wake box plus 1.5 D (the morphing mesh keeps its cells near the arm, so the
        refinement must cover every position the arm takes). ``None``: the rotating mesh's boxes.
    """
    D = arm.params.D
    names = arm.patch_names
    seg = arm.segments
    tip = {patch: mesh.tip_level for patch, d in zip(names, seg["d_m"]) if d < mesh.tip_diameter_D * D}
    reach = np.abs(seg[["centre_x_m", "centre_y_m"]].to_numpy()).max() + D
    xy = arm.mesh.bounds
    pad = 0.5 * D
    if swept is None:
        box_lo = np.minimum(xy[0] - pad, [-pad, -2.5 * D, -1.0 * D])
        box_hi = np.maximum(xy[1] + pad, [pad, pad, 1.0 * D])
        # wake of the rotating arm: the quarter disc it has left behind (clockwise, y < 0)
        wake_lo = np.maximum(np.array([-1.5 * D, -reach - 1.5 * D, -2.0 * D]), lo + D)
        wake_hi = np.minimum(np.array([reach + 1.5 * D, max(box_hi[1], 0) + D, 2.0 * D]), hi - D)
    else:
        box_lo, box_hi = np.minimum(swept[0] - pad, [-pad, -pad, -D]), np.maximum(swept[1] + pad, [pad, pad, D])
        wake_lo, wake_hi = box_lo - 1.5 * D + pad, box_hi + 1.5 * D - pad
    if wake_shift is not None:
        shift = np.asarray(wake_shift, dtype=float)
        wake_lo = np.minimum(wake_lo, (box_lo + shift).min(axis=0))
        wake_hi = np.maximum(wake_hi, (box_hi + shift).max(axis=0))
        if swept is None:  # the isolated arm's box is lo, hi (the rig's block is turned: refinement outside it is void)
            wake_lo, wake_hi = np.maximum(wake_lo, lo + D), np.minimum(wake_hi, hi - D)
    geometry = {
        "arm.stl": {"type": "triSurfaceMesh", "name": "arm",
                    "regions": {n: {"name": n} for n in names}},
        "armBox": {"type": "searchableBox", "min": vec(box_lo), "max": vec(box_hi)},
        "wakeBox": {"type": "searchableBox", "min": vec(wake_lo), "max": vec(wake_hi)},
    }
    surface_regions = {n: {"level": f"({lv} {lv})", "patchInfo": {"type": "wall"}}
                       for n, lv in ((n, tip.get(n, mesh.surface_level)) for n in names)}
    castellated = {
        "maxLocalCells": 5000000, "maxGlobalCells": 50000000, "minRefinementCells": 0,
        "maxLoadUnbalance": 0.10, "nCellsBetweenLevels": mesh.cells_between_levels,
        "features": [{"file": '"arm.eMesh"', "level": max(tip.values(), default=mesh.surface_level)}],
        "refinementSurfaces": {"arm": {"level": f"({mesh.surface_level} {mesh.surface_level})",
                                       "patchInfo": {"type": "wall"}, "regions": surface_regions}},
        "resolveFeatureAngle": 30,
        "refinementRegions": {
            "arm": {"mode": "distance", "levels": f"(({mesh.near_distance_D * D:.9g} {mesh.near_level}))"},
            "armBox": {"mode": "inside", "levels": f"((1e15 {mesh.box_level}))"},
            "wakeBox": {"mode": "inside", "levels": f"((1e15 {mesh.wake_level}))"},
        },
        "locationInMesh": vec(location),
        "allowFreeStandingZoneFaces": "true",
    }
    snap = {"nSmoothPatch": 3, "tolerance": 2.0, "nSolveIter": 50, "nRelaxIter": 5,
            "nFeatureSnapIter": 10, "implicitFeatureSnap": "false", "explicitFeatureSnap": "true",
            "multiRegionFeatureSnap": "true"}
    layers = layer_controls(names, mesh.layers)
    if swept is not None and mesh.layers:
        # the rig's morphing mesh: no layers on the base cap (its force goes to no segment). Measured
        # at psi = 30, A = 20 deg, k = -3: with them the cells at the cap's rim, thin layers on two
        # faces of a right-angled edge, inverted 20 deg from the generated mesh (skewness 5.2)
        layers["layers"]["base"] = {"nSurfaceLayers": 0}
    # skewness limits below checkMesh's 4 (for all faces), so a snapped mesh passes checkMesh
    quality = {"maxNonOrtho": 65, "maxBoundarySkewness": 3.8, "maxInternalSkewness": 3.8, "maxConcave": 80,
               "minVol": 1e-13, "minTetQuality": 1e-15, "minArea": -1, "minTwist": 0.02,
               "minDeterminant": 0.001, "minFaceWeight": 0.05, "minVolRatio": 0.01,
               "minTriangleTwist": -1, "nSmoothScale": 4, "errorReduction": 0.75,
               "relaxed": {"maxNonOrtho": 75}}
    if swept is not None:
        # the rig's mesh deforms: snap to skewness 3 so that the morphing has room below checkMesh's 4
        # (measured, psi = 30, A = 10 deg, k = -2: a face snapped to 3.77 reached 4.09 at theta = 2A)
        quality |= {"maxBoundarySkewness": RIG_MAX_SKEWNESS, "maxInternalSkewness": RIG_MAX_SKEWNESS}
    return {"castellatedMesh": "true", "snap": "true", "addLayers": "true" if mesh.layers else "false",
            "geometry": geometry,
            "castellatedMeshControls": castellated, "snapControls": snap, "addLayersControls": layers,
            "meshQualityControls": quality, "mergeTolerance": 1e-6}


def layer_controls(names, layers: Layers | None) -> dict:
    """Return addLayersControls entries: ``layers.n`` layers on every arm patch, or none."""
    if layers is None:  # the controls of the layer-less meshes of cfd_data/, kept byte for byte
        return {"relativeSizes": "true", "layers": {}, "expansionRatio": 1.2, "finalLayerThickness": 0.5,
                "minThickness": 0.1, "nGrow": 0, "featureAngle": 60, "nRelaxIter": 3,
                "nSmoothSurfaceNormals": 1, "nSmoothNormals": 3, "nSmoothThickness": 10,
                "maxFaceThicknessRatio": 0.5, "maxThicknessToMedialRatio": 0.3, "minMedialAxisAngle": 90,
                "nBufferCellsNoExtrude": 0, "nLayerIter": 50}
    # featureAngle 180 and a medial ratio of 0.6 let the layers run over the sucker rims and the
    # segment boundaries (measured on the suckered arm at k = -3: 1.5-2.0 of 3 layers per patch;
    # with 60 and 0.3 the sucker rims stop them); nRelaxedIter applies the relaxed quality limits
    return {"relativeSizes": "true", "layers": {n: {"nSurfaceLayers": layers.n} for n in names},
            "expansionRatio": layers.expansion_ratio, "finalLayerThickness": layers.final_thickness,
            "minThickness": 0.1, "nGrow": 0, "featureAngle": 180, "slipFeatureAngle": 30, "nRelaxIter": 3,
            "nSmoothSurfaceNormals": 1, "nSmoothNormals": 3, "nSmoothThickness": 10,
            "maxFaceThicknessRatio": 0.5, "maxThicknessToMedialRatio": 0.6, "minMedialAxisAngle": 90,
            "nBufferCellsNoExtrude": 0, "nLayerIter": 50, "nRelaxedIter": 20}


def control_dict(names, end_time: float, delta_t: float, max_delta_t: float, surface_output: bool = False,
                 max_co: float = MAX_CO, checkpoint_s: float | None = None) -> dict:
    """Return controlDict entries with one ``forces`` function object per patch. [s]

    max_co : the adaptive time step's largest Courant number. [-]
    checkpoint_s : simulated time between checkpoints [s]: the fields are written every
        ``checkpoint_s`` (``adjustableRunTime``: the step lands on each write time) and only the
        last two are kept (``purgeWrite 2``), so ``dragfit cfd run --resume`` can continue from the
        latest (docs/cfd.md, "Checkpoints and resuming"). ``None``: written once, at the end (the
        cases of cfd_data/ set up before checkpoints, kept byte for byte).

    surface_output : also sample p and the wall shear stress on every wall face, every step
        (:mod:`dragfit.cfd.surface_output`).
    """
    functions = {f"forces_{n}": {
        "type": "forces", "libs": '("libforces.so")', "writeControl": "timeStep", "writeInterval": 1,
        "log": "false", "patches": f"({n})", "rho": "rhoInf", "rhoInf": DENSITY, "CofR": "(0 0 0)",
    } for n in names}
    if surface_output:
        functions.update(surface_function_objects(names))
    return {
        "application": "pimpleFoam", "startFrom": "startTime", "startTime": 0, "stopAt": "endTime",
        "endTime": f"{end_time:.9g}", "deltaT": f"{delta_t:.6g}", "writeControl": "adjustableRunTime",
        "writeInterval": f"{end_time if checkpoint_s is None else checkpoint_s:.9g}",
        "purgeWrite": 0 if checkpoint_s is None else KEPT_CHECKPOINTS, "writeFormat": "binary", "writePrecision": 8,
        "writeCompression": "off", "timeFormat": "general", "timePrecision": 8, "runTimeModifiable": "false",
        "adjustTimeStep": "yes", "maxCo": max_co, "maxDeltaT": f"{max_delta_t:.6g}", "functions": functions,
    }


def fv_schemes() -> dict:
    """Return fvSchemes entries: second order in time (backward) and space (linearUpwind)."""
    return {
        "ddtSchemes": {"default": "backward"},
        "gradSchemes": {"default": "Gauss linear"},
        "divSchemes": {"default": "none", "div(phi,U)": "Gauss linearUpwind grad(U)",
                       "div((nuEff*dev2(T(grad(U)))))": "Gauss linear"},
        # snappy meshes reach non-orthogonality ~50-65: limit the explicit correction
        "laplacianSchemes": {"default": "Gauss linear limited corrected 0.5"},
        "interpolationSchemes": {"default": "linear"},
        "snGradSchemes": {"default": "limited corrected 0.5"},
        "wallDist": {"method": "meshWave"},
    }


def fv_solution(pref_point, morphing: bool = False) -> dict:
    """Return fvSolution entries: GAMG pressure, smooth-solver velocity, PIMPLE (docs/cfd.md).

    morphing : also the mesh-motion solver's ``cellDisplacement`` (the two-arm rig), to 1e-8 m:
        a hundredth of a micrometre, far below the 0.2 mm of the thinnest prism layer.
    """
    p = {"solver": "GAMG", "smoother": "GaussSeidel", "tolerance": 1e-6, "relTol": 0.01}
    motion = {'"cellDisplacement.*"': {"solver": "GAMG", "smoother": "GaussSeidel", "tolerance": 1e-8,
                                      "relTol": 0}} if morphing else {}
    return {
        "solvers": {
            "p": p, "pFinal": {**p, "relTol": 0},
            '"pcorr.*"': {**p, "tolerance": 1e-5, "relTol": 0},
            '"(U|UFinal)"': {"solver": "smoothSolver", "smoother": "symGaussSeidel",
                             "tolerance": 1e-7, "relTol": 0},
            **motion,
        },
        "PIMPLE": {"correctPhi": "no", "nOuterCorrectors": 1, "nCorrectors": 2,
                   "nNonOrthogonalCorrectors": 1, "pRefPoint": vec(pref_point), "pRefValue": 0},
        "relaxationFactors": {"equations": {'".*"': 1}},
    }


def decompose_dict(n_ranks: int) -> dict:
    """Return decomposeParDict entries: ``hierarchical`` (scotch is a dummy in the Debian build)."""
    return {"numberOfSubdomains": n_ranks, "method": "hierarchical",
            "hierarchicalCoeffs": {"n": f"({n_ranks} 1 1)", "order": "xyz"},
            "coeffs": {"n": f"({n_ranks} 1 1)", "order": "xyz"}}


def dynamic_mesh_dict(motion: Motion) -> dict:
    """Return dynamicMeshDict entries: solid-body rotation about +z through the origin.

    Impulsive: ``rotatingMotion`` at omega [rad/s] (or a static mesh for MRF). Sculling and
    oscillation: ``tabulated6DoFMotion`` reading theta(t) [deg] from :data:`MOTION_TABLE`,
    rotations about CofG, the origin (v1912: septernion(-CofG) R septernion(CofG), as
    ``rotatingMotion`` turns about its origin).
    """
    solid = {"dynamicFvMesh": "dynamicMotionSolverFvMesh", "motionSolverLibs": '("libfvMotionSolvers.so")',
             "motionSolver": "solidBody"}
    if not isinstance(motion, Impulsive):
        return {**solid, "solidBodyMotionFunction": "tabulated6DoFMotion", "CofG": "(0 0 0)",
                "timeDataFileName": f'"$FOAM_CASE/{MOTION_TABLE}"'}
    if motion.mesh == "mrf":
        return {"dynamicFvMesh": "staticFvMesh"}
    return {**solid, "solidBodyMotionFunction": "rotatingMotion",
            "origin": "(0 0 0)", "axis": "(0 0 1)", "omega": f"{motion.omega_rad_s:.12g}"}


def morphing_mesh_dict(names) -> dict:
    """Return dynamicMeshDict entries of the two-arm rig: the mesh morphs around the moving arm.

    ``displacementLaplacian`` with the diffusivity ``quadratic inverseDistance`` of the arm's
    patches: a rigid rotation is a linear displacement field, which the Laplacian carries exactly,
    and the diffusivity, falling as the inverse square of the distance to the arm, keeps the cells
    near the arm moving almost rigidly with it and puts the deformation far from it. (v1912's
    ``displacementSBRStress`` sheared less on the way out but did not come back: measured on the
    rig at psi = 30, A = 20 deg, k = -3, its mesh inverted on the return to mid-stroke.)
    """
    return {"dynamicFvMesh": "dynamicMotionSolverFvMesh", "motionSolverLibs": '("libfvMotionSolvers.so")',
            "motionSolver": "displacementLaplacian",
            "displacementLaplacianCoeffs": {"diffusivity": f"quadratic inverseDistance ({' '.join(names)})"}}


def field_point_displacement(names, outer: str) -> dict:
    """Return the pointDisplacement field of the rig: the arm's patches move as a solid body. [m]

    The arm's patches follow :data:`MOTION_TABLE` (the rotation from the generated mesh,
    theta(t) - A) about the pivot; the far field or the tank walls stay; the symmetry plane's
    points slide along it.
    """
    arm = {"type": "solidBodyMotionDisplacement", "solidBodyMotionFunction": "tabulated6DoFMotion",
           "CofG": "(0 0 0)", "timeDataFileName": f'"$FOAM_CASE/{MOTION_TABLE}"', "value": "uniform (0 0 0)"}
    boundary = {outer: {"type": "fixedValue", "value": "uniform (0 0 0)"}, SYMMETRY: {"type": "symmetryPlane"}}
    boundary.update({n: dict(arm) for n in names})
    return {"dimensions": "[0 1 0 0 0 0 0]", "internalField": "uniform (0 0 0)", "boundaryField": boundary}


def premove_control_dict() -> dict:
    """Return the controlDict of the rig's pre-move (``moveDynamicMesh``): pseudo-time 0..3, written at 1, 2, 3.

    ASCII points (12 digits, 1e-13 m here), so the runner can read how far the settling runs moved them.
    """
    return {"application": "moveDynamicMesh", "startFrom": "startTime", "startTime": 0, "stopAt": "endTime",
            "endTime": 3, "deltaT": repr(1.0 / PREMOVE_STEPS), "writeControl": "adjustableRunTime", "writeInterval": 1,
            "purgeWrite": 0, "writeFormat": "ascii", "writePrecision": 12, "writeCompression": "off",
            "timeFormat": "general", "timePrecision": 8, "runTimeModifiable": "false", "adjustTimeStep": "no"}


def mrf_properties(omega: float) -> dict:
    """Return MRFProperties: all cells rotate, the far field does not. [rad/s]"""
    return {"MRF1": {"cellZone": "all", "active": "yes", "nonRotatingPatches": f"({FARFIELD})",
                     "origin": "(0 0 0)", "axis": "(0 0 1)", "omega": f"{omega:.12g}"}}


def topo_set_dict(lo, hi) -> dict:
    """Return topoSetDict entries making the cellZone ``all`` of every cell (for MRF). [m]"""
    box = f"{vec(lo - 1.0)} {vec(hi + 1.0)}"
    return {"actions": [
        {"name": "all", "type": "cellSet", "action": "new", "source": "boxToCell", "box": box},
        {"name": "all", "type": "cellZoneSet", "action": "new", "source": "setToCellZone", "set": "all"},
    ]}


def field_u(names, motion: str, outer: str = FARFIELD, symmetry: bool = False, stream=None) -> dict:
    """Return the U field: still water, walls moving with the arm (mesh rotation) or MRF-corrected. [m/s]

    outer : the far field's patch (or the rig's tank walls): U = 0, no slip.
    symmetry : the two-arm rig's symmetry plane (patch ``symmetry``).
    stream : (3,) float or None, a towed case's free stream u_inf [m/s]: the far field is
        ``freestreamVelocity`` (fixed where the stream enters, zero gradient where it leaves) and the
        initial field is the stream.
    """
    wall = ({"type": "movingWallVelocity", "value": "uniform (0 0 0)"} if motion == "mesh-rotation"
            else {"type": "fixedValue", "value": "uniform (0 0 0)"})  # MRF sets omega x r on the walls
    water = "uniform (0 0 0)" if stream is None else f"uniform {vec(stream)}"
    boundary = {outer: ({"type": "fixedValue", "value": water} if stream is None
                        else {"type": "freestreamVelocity", "freestreamValue": water, "value": water})}
    boundary.update({SYMMETRY: {"type": "symmetryPlane"}} if symmetry else {})
    boundary.update({n: dict(wall) for n in names})
    return {"dimensions": "[0 1 -1 0 0 0 0]", "internalField": water, "boundaryField": boundary}


def field_p(names, outer: str = FARFIELD, symmetry: bool = False, towed: bool = False) -> dict:
    """Return the kinematic pressure field p: zero gradient everywhere, reference in the far field. [m^2/s^2]

    towed : the far field is ``freestreamPressure`` at 0 (zero gradient where the stream enters,
        fixed where it leaves), which also fixes the pressure's level.
    """
    boundary = {outer: ({"type": "freestreamPressure", "freestreamValue": "uniform 0", "value": "uniform 0"}
                        if towed else {"type": "zeroGradient"})}
    boundary.update({SYMMETRY: {"type": "symmetryPlane"}} if symmetry else {})
    boundary.update({n: {"type": "zeroGradient"} for n in names})
    return {"dimensions": "[0 2 -2 0 0 0 0]", "internalField": "uniform 0", "boundaryField": boundary}


ALLRUN = """#!/bin/sh
# Runs this case with plain OpenFOAM v1912 tools (what `dragfit cfd run` does).
# Usage: ./Allrun [N]   N MPI ranks (default 1). On a cluster, run the meshing steps once, then
# e.g. `mpirun -np 64 pimpleFoam -parallel` after setting numberOfSubdomains/n in
# system/decomposeParDict to 64 (or `foamDictionary -entry numberOfSubdomains -set 64 ...`).
set -e
cd "$(dirname "$0")"
export WM_PROJECT_DIR="${WM_PROJECT_DIR:-/usr/share/openfoam}"
N="${1:-1}"
blockMesh > log.blockMesh 2>&1
surfaceFeatureExtract > log.surfaceFeatureExtract 2>&1
snappyHexMesh -overwrite > log.snappyHexMesh 2>&1
%(topo)s
checkMesh > log.checkMesh 2>&1
rm -rf 0 && cp -r 0.orig 0
%(premove)sif [ "$N" -gt 1 ]; then
    foamDictionary -entry numberOfSubdomains -set "$N" system/decomposeParDict > /dev/null
    foamDictionary -entry hierarchicalCoeffs/n -set "($N 1 1)" system/decomposeParDict > /dev/null
    foamDictionary -entry coeffs/n -set "($N 1 1)" system/decomposeParDict > /dev/null
    decomposePar -force > log.decomposePar 2>&1
    # Open MPI refuses root without this flag (containers); MPIRUN_OPTIONS adds site flags
    ROOT=""; [ "$(id -u)" = 0 ] && ROOT="--allow-run-as-root"
    mpirun $ROOT ${MPIRUN_OPTIONS:-} -np "$N" pimpleFoam -parallel > log.pimpleFoam 2>&1
else
    pimpleFoam > log.pimpleFoam 2>&1
fi
"""


#: the two-arm rig's steps between checkMesh and the solver (docs/cfd.md, "The two-arm rig")
PREMOVE = """# the two-arm rig: the mesh was generated at mid-stroke (theta = A); move it to theta = 2A and on
# to theta = 0 (moveDynamicMesh checks it at every step), settle it at theta = 0 with fresh one-step
# runs (the motion solver's diffusivity is computed on the mesh it starts from), check it at both
# extremes, and start the solver from it (0/polyMesh/points; constant/polyMesh stays the generated mesh,
# the motion's reference)
rm -rf premove && mkdir -p premove/system premove/constant premove/0
cp system/controlDict.premove premove/system/controlDict
cp system/fvSchemes system/fvSolution premove/system/
cp -r constant/dynamicMeshDict constant/polyMesh premove/constant/
cp constant/premove.dat premove/constant/motion.dat
cp 0.orig/pointDisplacement premove/0/
moveDynamicMesh -case premove > log.moveDynamicMesh 2>&1
foamDictionary -entry startFrom -set latestTime premove/system/controlDict > /dev/null
foamDictionary -entry writeControl -set timeStep premove/system/controlDict > /dev/null
for T in %(settle)s; do
    foamDictionary -entry endTime -set "$T" premove/system/controlDict > /dev/null
    moveDynamicMesh -case premove > "log.moveDynamicMesh.settle-$T" 2>&1
done
checkMesh -case premove -time 1 > log.checkMesh.theta-2A 2>&1
checkMesh -case premove -time "$T" > log.checkMesh.theta-0 2>&1
grep -q "^Mesh OK" log.checkMesh.theta-2A && grep -q "^Mesh OK" log.checkMesh.theta-0
mkdir -p 0/polyMesh && cp "premove/$T/polyMesh/points" 0/polyMesh/points
rm -rf premove
"""


# --- the case -------------------------------------------------------------------------------

@dataclass(frozen=True)
class CaseSpec:
    """Everything that defines a case. Angles in rad, speeds in rad/s, lengths in m.

    omega is the motion's reference rate (:func:`reference_rate`); sweep applies to the
    impulsive motion only.
    """

    configuration: str
    omega: float
    params: ArmParameters
    bend: Bend
    mesh: Mesh
    motion: Motion
    sweep: float = math.pi / 2
    domain: Domain = Domain()
    n_ranks: int = 1
    name: str = "case"
    arm_dir: str | None = None  # the folder of an imported arm (configuration "imported")
    surface_output: bool = False
    max_co: float = MAX_CO  # [-] controlDict maxCo
    rig: TwoArmRig | None = None  # the two-arm rig (one arm beside a symmetry plane), sculling only
    tow: Tow | None = None  # the towed case's stream (docs/cfd.md, "Towed cases"), sculling only
    checkpoint_s: float | None = None  # [s] simulated time between checkpoints; None: the end only

    @property
    def end_time(self) -> float:
        """Simulated time: sweep / omega (impulsive), cycles * T (sculling), cycles / f (oscillation). [s]"""
        return self.sweep / self.omega if isinstance(self.motion, Impulsive) else self.motion.end_time

    @property
    def mesh_motion(self) -> str:
        """``mesh-rotation`` or ``mrf``: the manifest's legacy name of how the arm moves."""
        return "mrf" if isinstance(self.motion, Impulsive) and self.motion.mesh == "mrf" else "mesh-rotation"


def reference_rate(motion: Motion) -> float:
    """Return the manifest's ``omega_rad_s``: the impulsive or sculling omega, the oscillation's peak rate. [rad/s]"""
    return motion.peak_rate if isinstance(motion, Oscillation) else motion.omega_rad_s


def make_spec(configuration: str, omega: float, *, params: ArmParameters | None = None,
              bend: Bend | None = None, resolution="coarse", motion: str | Motion = "mesh-rotation",
              sweep: float = math.pi / 2, domain: Domain | None = None, n_ranks: int = 1,
              name: str = "case", layers: Layers | None = Layers(), surface_output: bool = False,
              max_co: float = MAX_CO, rig: TwoArmRig | None = None, tow: Tow | None = None,
              checkpoint_s="auto") -> CaseSpec:
    """Return a checked :class:`CaseSpec`; bad values raise :class:`InputError` naming the option.

    configuration : a configuration name, or the folder of an arm written by ``dragfit mesh import``
    motion : ``mesh-rotation`` or ``mrf`` (impulsive at ``omega`` [rad/s]), or a
        :class:`~dragfit.cfd.motion.Sculling` / :class:`~dragfit.cfd.motion.Oscillation`, which
        carry their own rates (``omega`` then None); also an :class:`~dragfit.cfd.motion.Impulsive`
        or a manifest's motion object (dict); a prescribed motion's ``omega`` may be its reference
        rate (the manifest's ``omega_rad_s``), and ``sweep`` does not apply to it.
    layers : the prism layers on the arm (``None``: none, the meshes of the layer-less series in
        cfd_data/); a ``resolution`` given as a :class:`Mesh` keeps its own.
    surface_output : sample p and the wall shear stress on the arm's faces (:mod:`dragfit.cfd.surface_output`).
    max_co : the largest Courant number of the adaptive time step, in (0, 2] [-]; the manifest
        records it as ``max_courant`` when it is not the default :data:`MAX_CO`.
    rig : the two-arm rig (:mod:`dragfit.cfd.tethered_rig`): the arm beside the symmetry plane of
        the pair, on a morphing mesh; the sculling motion only.
    tow : the towed case's stream (:mod:`dragfit.cfd.towing`); the sculling motion only, not in a
        tank; on the rig its offset must be the rig's.
    checkpoint_s : simulated time between checkpoints [s] (:func:`control_dict`); ``"auto"``: a
        quarter cycle (the impulsive run: a quarter of it); ``None``: the fields written at the end
        only (the cases of cfd_data/ set up before checkpoints).
    """
    arm_dir = None
    if configuration not in CONFIGURATIONS and Path(configuration).is_dir():
        arm_dir, configuration = str(Path(configuration).resolve()), IMPORTED
        params, bend = read_arm_folder(arm_dir).params, Bend()
    elif configuration not in CONFIGURATIONS:
        raise InputError(f"configuration: expected one of {', '.join(CONFIGURATIONS)}, got {configuration!r}")
    if isinstance(motion, dict):  # a manifest's motion object (docs/data-model.md section 2)
        motion = from_record({"motion": motion}, "motion")
    if isinstance(motion, Impulsive):
        omega = motion.omega_rad_s if omega is None else omega
        motion = {mesh: name for name, mesh in LEGACY.items()}[motion.mesh]
    if isinstance(motion, str):
        if motion not in MOTIONS:
            raise InputError(f"motion: expected one of {', '.join(MOTIONS)}, got {motion!r}")
        if not (isinstance(omega, (int, float)) and math.isfinite(omega) and omega > 0):
            raise ParameterError("omega", f"expected a positive angular speed in rad/s, got {omega!r}")
        motion = Impulsive(float(omega), LEGACY[motion])
    elif isinstance(motion, (Sculling, Oscillation)):
        if omega is not None and not math.isclose(omega, reference_rate(motion), rel_tol=1e-12):
            raise InputError(f"omega: the {motion.kind} motion carries its own rate {reference_rate(motion):.12g} "
                             f"rad/s; expected None or that, got {omega!r}")
        sweep = math.pi / 2  # not used by a prescribed motion
    else:
        raise InputError(f"motion: expected one of {', '.join(MOTIONS)} or a prescribed motion, got {motion!r}")
    if not (math.isfinite(sweep) and 0 < sweep <= 2 * math.pi):
        raise ParameterError("sweep", f"expected a rotation angle in (0, 360] deg, got {math.degrees(sweep):.6g} deg")
    if isinstance(max_co, bool) or not isinstance(max_co, (int, float)) or not 0 < max_co <= 2:
        raise InputError(f"max_co: expected a Courant number in (0, 2], got {max_co!r}")
    if int(n_ranks) != n_ranks or n_ranks < 1:
        raise ParameterError("n_ranks", f"expected a whole number >= 1, got {n_ranks!r}")
    params = params or ArmParameters()
    bend = DEFAULT_BENDS[configuration] if bend is None else bend
    domain = domain or Domain()
    if layers is not None:
        check_layers(layers)
    mesh = resolution if isinstance(resolution, Mesh) else replace(resolution_mesh(resolution), layers=layers)
    if rig is not None:
        if not isinstance(motion, Sculling):
            raise InputError(f"two arms: the rig's arms scull (eq. (3)); expected the sculling motion, got {motion.kind}")
        check_rig(rig, motion.amplitude, params.D, params.L)
    if tow is not None:
        check_tow(tow, motion, None if rig is None else rig.tank_m)
        if rig is not None and tow.offset_deg != rig.offset_deg:
            raise InputError(f"tow: the offset {tow.offset_deg:g} deg is not the rig's {rig.offset_deg:g} deg")
    end_time = float(sweep) / reference_rate(motion) if isinstance(motion, Impulsive) else motion.end_time
    if isinstance(checkpoint_s, str) and checkpoint_s == "auto":
        checkpoint_s = end_time / (CHECKPOINTS_PER_CYCLE * getattr(motion, "cycles", 1))
    elif checkpoint_s is not None:
        if isinstance(checkpoint_s, bool) or not isinstance(checkpoint_s, (int, float)) \
                or not (math.isfinite(checkpoint_s) and 0 < checkpoint_s <= end_time):
            raise ParameterError("checkpoint", f"expected a simulated time in (0, {end_time:.6g}] s "
                                 f"(the end time), got {checkpoint_s!r}")
        checkpoint_s = float(checkpoint_s)
    return CaseSpec(configuration, reference_rate(motion), params, bend, mesh, motion, float(sweep), domain,
                    int(n_ranks), name, arm_dir=arm_dir, surface_output=bool(surface_output), max_co=float(max_co),
                    rig=rig, tow=tow, checkpoint_s=checkpoint_s)


def time_steps(spec: CaseSpec, finest: float, tip_radius: float) -> tuple[float, float]:
    """Return ``(deltaT, maxDeltaT)`` [s]: the first step and the cap on adjustTimeStep's steps.

    finest : smallest cell [m]; tip_radius : largest distance of the arm from the axis [m].
    The first step moves the tip 0.2 of the finest cell at the motion's peak tip speed (plus a
    towed case's stream, the tip's largest speed through the water).
    Impulsive: maxDeltaT = end time / 50. A prescribed motion also caps it at the time the tip
    takes to move maxCo finest cells at the peak speed (the power stroke's plateau, above
    6 omega, for sculling), so no step taken at a slow phase can carry a Courant number far
    beyond maxCo into a fast one, and sculling at a quarter ramp, so each ramp spans at least
    4 steps; adjustTimeStep keeps maxCo within these caps (on the smoke sculling case it takes
    about half the cap in the power stroke, at Courant 0.9, and the cap in the recovery, at 0.25).
    """
    tip_speed = spec.motion.peak_rate * tip_radius + (0.0 if spec.tow is None else spec.tow.speed_m_s)
    delta_t = 0.2 * finest / tip_speed
    max_delta_t = spec.end_time / 50
    if not isinstance(spec.motion, Impulsive):
        max_delta_t = min(max_delta_t, spec.max_co * finest / tip_speed)
    if isinstance(spec.motion, Sculling):
        max_delta_t = min(max_delta_t, spec.motion.ramp_s / 4)
    return delta_t, max_delta_t


def check_layers(layers: Layers) -> None:
    """Raise :class:`InputError` naming the option if a layer setting is out of its range."""
    if not (int(layers.n) == layers.n and 1 <= layers.n <= 20):
        raise ParameterError("layers", f"expected a whole number of layers in 1..20, got {layers.n!r}")
    if not (math.isfinite(layers.expansion_ratio) and 1.0 <= layers.expansion_ratio <= 2.0):
        raise ParameterError("layer_expansion", f"expected a ratio in [1, 2], got {layers.expansion_ratio!r}")
    if not (math.isfinite(layers.final_thickness) and 0.05 <= layers.final_thickness <= 1.0):
        raise ParameterError("layer_final", f"expected a fraction of the surface cell in [0.05, 1], "
                             f"got {layers.final_thickness!r}")


def layer_estimates(spec: CaseSpec, arm) -> dict:
    """Return per segment the boundary-layer scale and the layer sizes the mesh asks for. [m]

    ``delta_m`` is :func:`boundary_layer_thickness` at the segment centre's peak speed
    |r_c| times the motion's peak rate (the thinnest boundary layer), ``surface_cell_m`` the snapped cell size,
    ``first_layer_m`` and ``stack_m`` the wall-adjacent layer and the whole stack requested.
    """
    seg = arm.segments
    centre = np.hypot(seg["centre_x_m"].to_numpy(), seg["centre_y_m"].to_numpy())
    d = seg["d_m"].to_numpy()
    cell = spec.mesh.background_D * spec.params.D
    level = np.where(d < spec.mesh.tip_diameter_D * spec.params.D, spec.mesh.tip_level, spec.mesh.surface_level)
    surface = cell / 2.0 ** level
    layers = spec.mesh.layers
    def rounded(values) -> list[float]:  # four digits: a record for people, not an input
        return [float(f"{v:.4g}") for v in values]

    return {"delta_m": rounded(boundary_layer_thickness(d, spec.motion.peak_rate * centre)),
            "surface_cell_m": rounded(surface), "first_layer_m": rounded(layers.first_thickness * surface),
            "stack_m": rounded(layers.total_thickness * surface)}


def location_in_mesh(lo, hi, D: float) -> np.ndarray:
    """Return a point in the water, away from the arm and from every background-cell face. [m]"""
    # irrational-looking fractions keep the point off the faces of every refinement level
    return lo + np.array([0.5 * 0.2137, 0.5 * 0.1791, 0.5 * 0.6313]) * (hi - lo) + 0.01234 * D


def mesh_arm(spec: CaseSpec, arm):
    """Return the arm as the mesh is generated: turned to mid-stroke (theta = A) about +z for the rig."""
    if spec.rig is None:
        return arm
    turned = arm.mesh.copy()
    turned.apply_transform(rotation_z(spec.motion.amplitude))
    return replace(arm, mesh=turned)


def rotation_z(angle: float) -> np.ndarray:
    """Return the 4 x 4 homogeneous rotation by ``angle`` [rad] about +z."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def swept_bounds(arm, amplitude: float, samples: int = 9) -> np.ndarray:
    """Return the bounds ``(2, 3)`` of the arm over theta in [0, 2A], CFD frame. [m]"""
    points = [arm.mesh.vertices @ rotation_z(a)[:3, :3].T for a in np.linspace(0.0, 2.0 * amplitude, samples)]
    stacked = np.concatenate(points)
    return np.array([stacked.min(axis=0), stacked.max(axis=0)])


def case_files(spec: CaseSpec, arm) -> dict[str, str]:
    """Return ``{relative path: text}`` of every dictionary and field of the case (no STL)."""
    D = spec.params.D
    lo, hi = spec.domain.bounds(D)
    cell = spec.mesh.background_D * D
    names = arm.patch_names
    finest = cell / 2 ** max(spec.mesh.tip_level, spec.mesh.surface_level)
    tip_radius = float(np.linalg.norm(arm.mesh.vertices[:, :2], axis=1).max())
    delta_t, max_delta_t = time_steps(spec, finest, tip_radius)
    rig, tow = spec.rig, spec.tow
    stream = shift = None
    # U = 0 is still water: the tethered far field (v1912's freestreamVelocity divides by the local
    # speed, a floating-point exception in still water at the first step)
    if tow is not None and tow.speed_m_s > 0:
        A = spec.motion.amplitude
        stream = tow.stream(A)
        directions = stroke_directions(tow, A, turns_with_arm=rig is None)
        shift = wake_shifts(tow, directions, spec.motion.period)
        if rig is None:
            (x0, y0, _), (x1, y1, _) = arm.mesh.bounds
            lo, hi = towed_bounds(lo, hi, [[x0, y0, 0], [x1, y0, 0], [x0, y1, 0], [x1, y1, 0]], directions, D)
    if rig is None:
        location, swept, block = location_in_mesh(lo, hi, D), None, block_mesh_dict(lo, hi, cell)
        pref = hi - 0.37 * cell  # a far-field corner cell
    else:
        A, L, towed = spec.motion.amplitude, spec.params.L, tow is not None
        location, swept = location_in_water(rig, A, D, L, towed), swept_bounds(arm, A)
        block = rig_block_mesh_dict(rig, A, D, L, cell, towed)
        far = block_corners(rig, A, D, L, towed)[6]
        pref = far + 0.37 * cell * (location - far) / np.linalg.norm(location - far)  # a cell near the far corner
    outer = TANK if rig is not None and rig.tank_m is not None else FARFIELD
    files = {
        "system/controlDict": foam_file("controlDict", control_dict(names, spec.end_time, delta_t, max_delta_t,
                                                                    spec.surface_output, spec.max_co,
                                                                    spec.checkpoint_s)),
        "system/fvSchemes": foam_file("fvSchemes", fv_schemes()),
        "system/fvSolution": foam_file("fvSolution", fv_solution(pref, morphing=rig is not None)),
        "system/blockMeshDict": foam_file("blockMeshDict", block),
        "system/surfaceFeatureExtractDict": foam_file("surfaceFeatureExtractDict", surface_feature_dict()),
        "system/snappyHexMeshDict": foam_file("snappyHexMeshDict", snappy_dict(mesh_arm(spec, arm), spec.mesh, lo, hi,
                                                                               location, swept, shift)),
        "system/decomposeParDict": foam_file("decomposeParDict", decompose_dict(spec.n_ranks)),
        "constant/dynamicMeshDict": foam_file("dynamicMeshDict", dynamic_mesh_dict(spec.motion) if rig is None
                                              else morphing_mesh_dict(names), location="constant"),
        "constant/transportProperties": foam_file("transportProperties", {
            "transportModel": "Newtonian", "nu": f"{KINEMATIC_VISCOSITY:g}"}, location="constant"),
        "constant/turbulenceProperties": foam_file("turbulenceProperties", {"simulationType": "laminar"},
                                                   location="constant"),
        "0.orig/U": foam_file("U", field_u(names, spec.mesh_motion, outer, rig is not None, stream),
                              cls="volVectorField", location="0"),
        "0.orig/p": foam_file("p", field_p(names, outer, rig is not None, stream is not None), cls="volScalarField",
                              location="0"),
        "Allrun": ALLRUN % {"topo": "topoSet > log.topoSet 2>&1" if spec.mesh_motion == "mrf" else "",
                            "premove": PREMOVE % {"settle": " ".join(settle_times())} if rig is not None else ""},
    }
    if not isinstance(spec.motion, Impulsive):
        # the rig's table turns the arm from the generated mesh, theta(t) - A
        files[MOTION_TABLE] = motion_table(spec.motion, 0.0 if rig is None else spec.motion.amplitude_deg)
    if rig is not None:
        files["0.orig/pointDisplacement"] = foam_file("pointDisplacement", field_point_displacement(names, outer),
                                                      cls="pointVectorField", location="0")
        files[PREMOVE_TABLE] = premove_table(spec.motion.amplitude_deg)
        files[PREMOVE_CONTROL] = foam_file("controlDict", premove_control_dict())
    if spec.mesh_motion == "mrf":
        files["constant/MRFProperties"] = foam_file("MRFProperties", mrf_properties(spec.omega), location="constant")
        files["system/topoSetDict"] = foam_file("topoSetDict", topo_set_dict(lo, hi))
    return files


def case_manifest(spec: CaseSpec, arm) -> dict:
    """Return the case manifest of docs/data-model.md section 2.

    ``motion`` is the legacy string (``mesh-rotation``, ``mrf``) for the impulsive motion, so the
    bundled cases keep reproducing byte for byte, and the motion object
    (:func:`dragfit.cfd.motion.to_record`) for a prescribed one.
    """
    patches = {name: (label if label != 0 else None) for name, label in arm.patch_labels().items()}
    return {
        "schema": SCHEMA, "case": spec.name, "configuration": spec.configuration,
        "omega_rad_s": spec.omega, "frame": "inertial" if spec.mesh_motion == "mesh-rotation" else "rotating",
        "motion": spec.mesh_motion if isinstance(spec.motion, Impulsive) else to_record(spec.motion),
        "rotation_axis": {"origin_m": [0.0, 0.0, 0.0], "direction": [0.0, 0.0, 1.0]},
        "density_kg_m3": DENSITY, "kinematic_viscosity_m2_s": KINEMATIC_VISCOSITY,
        "end_time_s": spec.end_time, "resolution": resolution_name(spec.mesh),
        "patches": patches,
        "function_objects": {f"forces_{name}": name for name in arm.patch_names},
        "geometry": arm.geometry(),
        "dragfit_version": __version__, "openfoam": OPENFOAM_VERSION,
        **({"surface_output": surface_manifest(arm.patch_names)} if spec.surface_output else {}),
        **({"max_courant": spec.max_co} if spec.max_co != MAX_CO else {}),
        **({"rig": spec.rig.record(spec.motion.amplitude)} if spec.rig is not None else {}),
        **({"tow": spec.tow.record(spec.motion.amplitude)} if spec.tow is not None else {}),
        **({"checkpoint_interval_s": spec.checkpoint_s} if spec.checkpoint_s is not None else {}),
    } | ({"layers": spec.mesh.layers.record() | {"per_segment": layer_estimates(spec, arm)}}
         if spec.mesh.layers else {})


def write_case(spec: CaseSpec, out, force: bool = False) -> Path:
    """Write the complete case folder ``out``; return its path.

    A folder that exists and is not empty is refused (:class:`InputError`) unless ``force``,
    which replaces it if it is a case dragfit set up and no one ran or changed (dragfit.outputs,
    the output policy: its marker lists every file, unchanged). The case is written into a
    temporary sibling and renamed into place, so a failure never leaves a half-written case.
    """
    out = Path(out)
    inputs = [spec.arm_dir] if spec.arm_dir else []
    check_case_target("out", out, force, inputs, SETUP)
    arm = build_arm(spec.configuration, spec.params, spec.bend) if spec.arm_dir is None else read_arm_folder(spec.arm_dir)
    with atomic_folder(out, "out", SETUP, inputs) as tmp:
        for rel, text in case_files(spec, arm).items():
            path = tmp / rel
            path.parent.mkdir(parents=True, exist_ok=True)
            with atomic_write(path) as handle:
                handle.write(text)
        (tmp / "Allrun").chmod(0o755)
        write_stl(mesh_arm(spec, arm), tmp / "constant" / "triSurface" / "arm.stl")
        with atomic_write(tmp / MANIFEST) as handle:
            json.dump(case_manifest(spec, arm), handle, indent=1)
            handle.write("\n")
    return out


def spec_from_manifest(manifest: dict, n_ranks: int = 1) -> CaseSpec:
    """Return the :class:`CaseSpec` that writes the case a manifest describes (the inverse of :func:`case_manifest`).

    A manifest without ``checkpoint_interval_s`` is a case written before checkpoints: its fields
    are written at the end only, as it was. An imported arm's folder is not in the manifest: refused.
    """
    configuration, params, bend = parse_geometry_record(manifest.get("geometry"), f"{MANIFEST}: geometry")
    if configuration == IMPORTED:
        raise InputError(f"{MANIFEST}: an imported arm's case; set it up again from the arm's folder")
    return make_spec(configuration, manifest["omega_rad_s"], params=params, bend=bend,
                     resolution=manifest["resolution"], motion=manifest["motion"],
                     sweep=manifest["end_time_s"] * manifest["omega_rad_s"], n_ranks=n_ranks,
                     name=manifest["case"], layers=layers_from_record(manifest.get("layers")),
                     surface_output="surface_output" in manifest, max_co=manifest.get("max_courant", MAX_CO),
                     rig=rig_from_record(manifest.get("rig")), tow=tow_from_record(manifest.get("tow")),
                     checkpoint_s=manifest.get("checkpoint_interval_s"))


def read_manifest(case) -> dict:
    """Return the manifest of a case folder, or raise :class:`InputError` naming the file."""
    return read_case_manifest(Path(case) / MANIFEST)
