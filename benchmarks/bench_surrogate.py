"""Accuracy report of the hip-moment surrogate against the reference recruitment labels.

    python benchmarks/bench_surrogate.py --data DIR --weights W_random.npz [W_subject.npz]

Each weights file is scored on the test split it was trained for (``training.split`` in its
metadata): ``random`` = unseen samples, ``subject`` = unseen people. A model is never scored on
the other split's test rows, because those were among its training rows. Only feasible rows are
scored (the training population).

Hip moment: MAE and RMSE in N·m and N·m/kg, MAE and MSE of min-max-normalized targets (range of
the training labels, as in the published reference: 6.75e-3 MAE, 6.42e-5 MSE), R², average
relative error over ``|M| > 5 N·m``, max error.

Back pressure: the surrogate closes the mechanics (``M_h`` → loads → back normal force → Hertz
peak pressure with ``DEFAULT_BACK`` and the person's back width) and is compared with the
reference (loads at the labelled ``M_h``). Baseline: the older fixed friction-ratio closure
``f_back = r · N_back`` with ``r`` = the mean ``f_back/N_back`` over the model's training rows (what
a fixed-ratio model calibrated on the same data would use). Reported: MSE of the peak pressure
(kPa²) for both and the MSE reduction in %.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time

import numpy as np

from transfer_planner.human.anthropometry import from_subject
from transfer_planner.human.closures import FrictionRatio, LoadQuery
from transfer_planner.human.mechanics import affine_in_hip_moment
from transfer_planner.human.posture import posture_to_q
from transfer_planner.human.pressure import DEFAULT_BACK, line_contact_pressure
from transfer_planner.surrogate.evaluate import evaluate_numpy
from transfer_planner.surrogate.features import AGE_GROUPS, features_from_columns
from transfer_planner.surrogate.metrics import regression_metrics
from transfer_planner.surrogate.train import _as_bool, read_columns, resolve_data_path
from transfer_planner.surrogate.weights import load_weights

WELL_CONDITIONED_SLOPE = 100.0
"""|dN_back/dM_h| (N per N·m) below which a sample counts as well conditioned: there a 0.1 N·m hip-moment
error moves N_back by at most 10 N. Near-singular contact geometries (both contact lever arms almost
parallel, e.g. lying nearly flat) amplify any closure error by up to ~1e4 N per N·m."""

NEEDED = (
    "subject_id", "sex", "height_m", "mass_kg", "age_group", "alpha_deg", "theta_h_deg", "theta_k_deg",
    "theta_n_deg", "d_back_m", "d_thigh_m", "mu", "M_hip_Nm", "feasible", "N_back_N", "f_back_N",
)


def back_pressure(cols: dict, rows: np.ndarray, M_sur: np.ndarray, ratio: float) -> dict[str, np.ndarray]:
    """Peak back pressure (kPa) for the reference, surrogate and friction-ratio closures on ``rows``."""
    out = {k: np.empty(rows.size) for k in ("ref", "sur", "fr", "N_check", "slope")}
    sid = cols["subject_id"][rows]
    closure = FrictionRatio(ratio, "back")
    for s in np.unique(sid):
        loc = np.flatnonzero(sid == s)
        r = rows[loc]
        i = r[0]
        model = from_subject(str(cols["sex"][i]), float(cols["height_m"][i]), float(cols["mass_kg"][i]))
        model = dataclasses.replace(model, age_group=str(cols["age_group"][i]))
        ang = [np.deg2rad(cols[k][r]) for k in ("alpha_deg", "theta_h_deg", "theta_k_deg", "theta_n_deg")]
        q = posture_to_q(*ang)
        z = np.zeros_like(q)
        aff = affine_in_hip_moment(model, q, z, z, cols["d_back_m"][r], cols["d_thigh_m"][r])
        query = LoadQuery(q, z, z, cols["d_back_m"][r], cols["d_thigh_m"][r], cols["mu"][r])
        M_fr = closure.hip_moment(model, query, aff)
        out["slope"][loc] = aff.slope.N_back
        for key, M in (("ref", cols["M_hip_Nm"][r]), ("sur", M_sur[loc]), ("fr", M_fr)):
            N = aff.at(M).N_back
            if key == "ref":
                out["N_check"][loc] = N - cols["N_back_N"][r]
            out[key][loc] = line_contact_pressure(N, model.surfaces.back_width_m, DEFAULT_BACK).peak_Pa / 1e3
    return out


def report(cols: dict, feasible: np.ndarray, weights_path: str) -> dict:
    w = load_weights(weights_path)
    split = w.metadata.get("training", {}).get("split", "random")
    labels = np.asarray(cols[f"split_{split}"]).astype(str)
    test = np.flatnonzero(feasible & (labels == "test"))
    train = np.flatnonzero(feasible & (labels == "train"))
    X = features_from_columns({k: v[test] for k, v in cols.items()})
    M = evaluate_numpy(w, X)
    lo, hi = w.metadata.get("target_normalization_range_Nm", [None, None])
    metrics = regression_metrics(cols["M_hip_Nm"][test], M, cols["mass_kg"][test], y_min=lo, y_max=hi)
    Ntr, ftr = cols["N_back_N"][train], cols["f_back_N"][train]
    ok = Ntr > 1e-6
    ratio = float(np.mean(ftr[ok] / Ntr[ok]))
    t = time.perf_counter()
    p = back_pressure(cols, test, M, ratio)
    mse_sur = float(np.mean((p["sur"] - p["ref"]) ** 2))
    mse_fr = float(np.mean((p["fr"] - p["ref"]) ** 2))
    se_sur = (p["sur"] - p["ref"]) ** 2
    worst = np.sort(se_sur)[::-1][: max(se_sur.size // 1000, 1)]
    well = np.abs(p["slope"]) <= WELL_CONDITIONED_SLOPE
    mse_sur_w = float(np.mean(se_sur[well]))
    mse_fr_w = float(np.mean((p["fr"][well] - p["ref"][well]) ** 2))
    return {
        "weights": weights_path,
        "split": split,
        "hidden_widths": list(w.hidden_widths),
        "n_test": int(test.size),
        "hip_moment": metrics,
        "back_pressure": {
            "friction_ratio": ratio,
            "mse_surrogate_kPa2": mse_sur,
            "mse_friction_ratio_kPa2": mse_fr,
            "mse_reduction_pct": 100.0 * (1.0 - mse_sur / mse_fr),
            "mae_surrogate_kPa": float(np.mean(np.abs(p["sur"] - p["ref"]))),
            "mae_friction_ratio_kPa": float(np.mean(np.abs(p["fr"] - p["ref"]))),
            "mean_ref_peak_kPa": float(np.mean(p["ref"])),
            "reference_N_back_consistency_N": float(np.max(np.abs(p["N_check"]))),
            "sse_share_worst_0p1pct_surrogate": float(worst.sum() / se_sur.sum()),
            "well_conditioned_fraction": float(np.mean(well)),
            "mse_reduction_pct_well_conditioned": 100.0 * (1.0 - mse_sur_w / mse_fr_w),
            "seconds": round(time.perf_counter() - t, 2),
        },
    }


def print_report(r: dict) -> None:
    m, b = r["hip_moment"], r["back_pressure"]
    held = "held-out subjects" if r["split"] == "subject" else "random rows"
    print(f"== {r['weights']}  (split {r['split']}: {held}; widths {r['hidden_widths']}; {r['n_test']} feasible test rows)")
    print(f"  hip moment: MAE {m['mae_Nm']:.4f} N*m ({m['mae_Nm_per_kg']:.2e} N*m/kg)  RMSE {m['rmse_Nm']:.4f} N*m "
          f"({m['rmse_Nm_per_kg']:.2e} N*m/kg)  max {m['max_abs_Nm']:.3f} N*m")
    print(f"              R2 {m['r2']:.6f}  normalized MAE {m['mae_norm']:.3e}  MSE {m['mse_norm']:.3e}  "
          f"avg rel err (|M|>5) {100 * m['rel_err_mean']:.3f} %")
    print(f"  back pressure: friction ratio r = {b['friction_ratio']:.4f}; MSE surrogate {b['mse_surrogate_kPa2']:.4e} kPa^2, "
          f"friction-ratio {b['mse_friction_ratio_kPa2']:.4e} kPa^2 -> reduction {b['mse_reduction_pct']:.2f} %")
    print(f"                 MAE surrogate {b['mae_surrogate_kPa']:.4f} kPa, friction-ratio {b['mae_friction_ratio_kPa']:.4f} kPa "
          f"(mean reference peak {b['mean_ref_peak_kPa']:.2f} kPa; reference N_back re-derived to {b['reference_N_back_consistency_N']:.1e} N)")
    print(f"                 worst 0.1 % of samples carry {100 * b['sse_share_worst_0p1pct_surrogate']:.1f} % of the surrogate's squared error; "
          f"on the {100 * b['well_conditioned_fraction']:.1f} % well-conditioned samples (|dN_back/dM_h| <= {WELL_CONDITIONED_SLOPE:g} N/(N*m)) "
          f"the MSE reduction is {b['mse_reduction_pct_well_conditioned']:.2f} %")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description="hip-moment surrogate accuracy report")
    p.add_argument("--data", required=True, help="dataset directory or .parquet with the full schema")
    p.add_argument("--weights", nargs="+", required=True, help="weights files (each scored on its own split)")
    p.add_argument("--json", help="also write the report as JSON here")
    args = p.parse_args(argv)
    path = resolve_data_path(args.data)
    cols = read_columns(path, needed=NEEDED)
    cols = {k: np.asarray(v) for k, v in cols.items()}
    feasible = _as_bool("feasible", cols["feasible"])
    assert set(np.unique(cols["age_group"]).astype(str)) <= set(AGE_GROUPS)
    reports = [report(cols, feasible, w) for w in args.weights]
    for r in reports:
        print_report(r)
    by = {r["split"]: r for r in reports}
    if {"random", "subject"} <= set(by):
        ratio = by["subject"]["hip_moment"]["mae_Nm"] / by["random"]["hip_moment"]["mae_Nm"]
        print(f"held-out-subject MAE / random-split MAE = {ratio:.2f}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(reports, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
