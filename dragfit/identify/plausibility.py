"""What an identification cannot vouch for: the bent arms without the straight arm, and r below 1.

The paper's lambda_T (Section IV-B, Fig. 8) is the bent arm's tangential force after the straight
arm's normal-to-tangential coupling kappa v_N^2 is subtracted (:mod:`dragfit.identify.tangential`).
Without a straight case that coupling is unknown and stays in F_T: on the bundled convex-2rad run
alone it makes lambda~_T of segments 8-10 exceed lambda~_N (r = 0.35), and the extrapolated
lambda_T = lambda~_N / r of segments 1-7 2.9 times lambda_N. So, by default, bent cases without a
straight one give no tangential data: every lambda_T is lambda~_N c / 3.2, the paper's r, as the
leave-one-out training does (:mod:`dragfit.validate.loo`). Tangential segments or a threshold named
explicitly are used as asked, uncorrected. Either way, and whenever r < 1 (a tangential drag larger
than the normal one, which no slender body's skin friction gives), the identification warns
(:class:`~dragfit.errors.SuspectResultWarning`) and the table's ``method.warnings`` keeps the words.
"""

from __future__ import annotations

import warnings

from dragfit.coefficients.strip import PAPER_RATIO
from dragfit.errors import SuspectResultWarning
from dragfit.identify.tangential import case_tangential_segments, is_straight

#: Why bent cases without a straight case give no tangential data by default.
NO_COUPLING = ("no straight-arm case given, so the normal-to-tangential coupling cannot be subtracted from "
               "the bent arms' F_T (Fig. 8): their tangential data are not used, and lambda_T = lambda~_N c / "
               f"{PAPER_RATIO:g} (the paper's r) on every segment; give the straight arm's case to measure "
               "lambda_T, or name the tangential segments to use the bent arms' F_T uncorrected")


def coupling_fallback(kins, tangential_segments, tangential_threshold) -> tuple[dict | None, str | None]:
    """Return ``(tangential_segments, note)``: the lists to identify with, and the fallback's note or None.

    kins : the cases' kinematics (:func:`~dragfit.identify.kinematics.case_kinematics`).
    Without a straight case and without explicit lists (None or {}) or threshold, every case gets an
    empty list (no tangential data) and the note says why; otherwise the arguments pass unchanged.
    """
    explicit = bool(tangential_segments) or tangential_threshold is not None
    if explicit or any(is_straight(k) for k in kins) or not any(case_tangential_segments(k).size for k in kins):
        return tangential_segments, None
    return {str(k.attrs["case"]): [] for k in kins}, NO_COUPLING


def tangential_notes(tangential, ratio: float, ratio_from_data: bool) -> list[str]:
    """Return the warnings about the tangential side of an identification (possibly empty).

    tangential : the pipeline's tangential record (``bent``, ``coupling_subtracted``, ``ratio_segments``);
    ratio : r used for the extrapolation [-]; ratio_from_data : r was measured (not the paper's).
    """
    notes = []
    if tangential.bent and not tangential.coupling_subtracted:
        used = "; ".join(f"{r.case} segments {r.tangential_segments.tolist()}" for r in tangential.bent)
        notes.append(f"lambda_T of {used} include the normal-to-tangential coupling: no straight-arm case was "
                     "given to subtract it (Fig. 8), so they and r are biased")
    if ratio_from_data and ratio < 1.0:
        notes.append(f"r = lambda~_N / lambda~_T = {ratio:.4g} < 1 (over segments "
                     f"{tangential.ratio_segments.tolist()}): a tangential drag larger than the normal one, which no "
                     f"slender arm's skin friction gives (the paper: {PAPER_RATIO:g}); the extrapolated lambda_T = "
                     "lambda~_N / r exceed lambda_N")
    return notes


def warn_all(notes) -> None:
    """Issue each note as a :class:`~dragfit.errors.SuspectResultWarning` (the CLI prints one line each)."""
    for note in notes:
        warnings.warn(note, SuspectResultWarning, stacklevel=3)
