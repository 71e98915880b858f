"""Leave-one-case-out: do the coefficients transfer between arm configurations? (Fig. 7's claim)

Each case is held out in turn: the table is identified from the other cases and predicts the
held-out one. The ratio of the held-out NRMSE to the in-sample NRMSE says how much worse the
prediction gets for a configuration the coefficients have not seen.
"""

from __future__ import annotations

from dragfit.errors import FitError, InputError
from dragfit.validate.compare import compare_case


def leave_one_out(datasets, in_sample: list[dict], window: float, n_boot: int = 50) -> list[dict]:
    """Return per held-out case the pooled NRMSE in sample and held out, and their ratio.

    datasets : list of xarray.Dataset
        Forces datasets of one arm (two or more).
    in_sample : list of dict
        :func:`compare_case` results of the same cases with the table identified from all.
    window : float
        Transient window. [s]
    n_boot : int
        Bootstrap replicas of the identification's cross-check (the result here does not use them).
    """
    from dragfit.identify import identify

    datasets = list(datasets)
    if len(datasets) < 2:
        return []
    results = []
    for k, (held, full) in enumerate(zip(datasets, in_sample)):
        others = datasets[:k] + datasets[k + 1:]
        entry = {"case": full["case"], "trained_on": [str(d.attrs.get("case")) for d in others],
                 "nrmse_in_sample": full["nrmse_pooled"]}
        try:
            table = identify(others, transient_window=window, n_boot=n_boot).table
        except (FitError, InputError) as exc:
            entry.update({"nrmse_held_out": None, "ratio": None, "error": str(exc)})
            results.append(entry)
            continue
        held_out = compare_case(held, table.lambda_N, table.lambda_T, window)
        entry.update({"nrmse_held_out": held_out["nrmse_pooled"], "r2_held_out": held_out["r2_pooled"],
                      # a ratio of two round-off errors (an exact model) means nothing
                      "ratio": held_out["nrmse_pooled"] / full["nrmse_pooled"] if full["nrmse_pooled"] > 1e-9 else None})
        results.append(entry)
    return results
