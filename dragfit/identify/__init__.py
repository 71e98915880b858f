"""Identification of per-segment drag coefficients from CFD rotation cases (docs/model.md 3, Section IV).

``kinematics`` (segment velocities and frame forces of a rotating arm) -> ``normal`` (lambda_N
per angle, Fig. 6) and ``tangential`` (lambda_T on the paper's segments, Fig. 8; r under both
estimators) -> ``pipeline`` (normalisation, averaging over cases, the coefficient table) with
``uncertainty`` and ``budget`` (each coefficient's interval and its components) and ``lsq`` (the
joint least-squares cross-check); ``figures`` draws Figs. 5-8; ``synthetic`` makes forces datasets
that follow a known table, and ``coverage`` checks the intervals on them; ``bundle`` makes the
bundled table from ``cfd_data/`` (``python3 -m dragfit.identify.bundle``).

>>> from dragfit.identify import identify
>>> result = identify([ds_straight, ds_concave])  # doctest: +SKIP
>>> result.table.lambda_N  # doctest: +SKIP
"""

from dragfit.identify.kinematics import (case_kinematics, dataset_motion, motion_kind, require_constant_rate,
                                         rotated_frames, rotation_about_z, rotation_velocity, segment_accelerations,
                                         segment_velocities)
from dragfit.identify.lsq import LeastSquaresResult, joint_least_squares
from dragfit.stats import block_bootstrap_weights
from dragfit.identify.normal import after_window, lambda_N_per_angle
from dragfit.identify.pipeline import DEFAULT_WINDOW, CaseResult, Identification, identify
from dragfit.identify.synthetic import drag_law_forces, synthetic_case
from dragfit.identify.tangential import (DEFAULT_RATIO_ESTIMATOR, DEFAULT_THRESHOLD, PAPER_SEGMENTS, RATIO_ESTIMATORS,
                                         case_tangential_segments, coupling_per_angle, lambda_T_per_angle,
                                         tangential_ratio, tangential_segments)
from dragfit.identify.uncertainty import discretisation_errors, politis_white_block_length

__all__ = [
    "case_kinematics", "dataset_motion", "motion_kind", "require_constant_rate", "rotated_frames", "rotation_about_z",
    "rotation_velocity", "segment_accelerations", "segment_velocities",
    "LeastSquaresResult", "block_bootstrap_weights", "joint_least_squares", "after_window",
    "lambda_N_per_angle", "DEFAULT_WINDOW", "CaseResult", "Identification", "identify", "drag_law_forces",
    "synthetic_case", "DEFAULT_THRESHOLD", "coupling_per_angle", "lambda_T_per_angle", "tangential_ratio",
    "tangential_segments", "DEFAULT_RATIO_ESTIMATOR", "PAPER_SEGMENTS", "RATIO_ESTIMATORS", "case_tangential_segments",
    "discretisation_errors", "politis_white_block_length",
]
