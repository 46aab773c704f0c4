"""Accuracy metrics of the hip-moment surrogate (numpy only; shared by training and benchmarks)."""

from __future__ import annotations

import numpy as np

RELATIVE_ERROR_MIN_NM = 5.0
"""Average relative error is taken over samples with ``|M| > 5 N·m`` (small moments would dominate)."""


def regression_metrics(
    y_true, y_pred, mass_kg=None, *, y_min: float | None = None, y_max: float | None = None
) -> dict[str, float]:
    """Errors of predicted hip moments.

    Parameters
    ----------
    y_true, y_pred : array_like, shape (n,)
        Reference and predicted hip moment, N·m.
    mass_kg : array_like, shape (n,), optional
        Body mass per sample, kg (for the N·m/kg errors).
    y_min, y_max : float, optional
        Min–max normalization range of the target, N·m (the training set's range, as in the
        published reference); defaults to the range of ``y_true``.

    Returns
    -------
    dict
        ``n``, ``mae_Nm``, ``rmse_Nm``, ``max_abs_Nm``, ``r2``, ``mae_norm``, ``mse_norm``,
        ``rel_err_mean`` (fraction, over ``|M| > 5 N·m``), and ``mae_Nm_per_kg``,
        ``rmse_Nm_per_kg`` if ``mass_kg`` is given.
    """
    y_true = np.asarray(y_true, dtype=np.float64)
    y_pred = np.asarray(y_pred, dtype=np.float64)
    e = y_pred - y_true
    lo = float(np.min(y_true)) if y_min is None else float(y_min)
    hi = float(np.max(y_true)) if y_max is None else float(y_max)
    span = hi - lo if hi > lo else 1.0
    big = np.abs(y_true) > RELATIVE_ERROR_MIN_NM
    ss_tot = float(np.sum((y_true - y_true.mean()) ** 2))
    out = {
        "n": int(y_true.size),
        "mae_Nm": float(np.mean(np.abs(e))),
        "rmse_Nm": float(np.sqrt(np.mean(e**2))),
        "max_abs_Nm": float(np.max(np.abs(e))),
        "r2": float(1.0 - np.sum(e**2) / ss_tot) if ss_tot > 0 else float("nan"),
        "mae_norm": float(np.mean(np.abs(e)) / span),
        "mse_norm": float(np.mean((e / span) ** 2)),
        "rel_err_mean": float(np.mean(np.abs(e[big]) / np.abs(y_true[big]))) if np.any(big) else float("nan"),
        "norm_range_Nm": [lo, hi],
    }
    if mass_kg is not None:
        ek = e / np.asarray(mass_kg, dtype=np.float64)
        out["mae_Nm_per_kg"] = float(np.mean(np.abs(ek)))
        out["rmse_Nm_per_kg"] = float(np.sqrt(np.mean(ek**2)))
    return out
