"""Surrogate width trade-off: accuracy vs CasADi evaluation, Jacobian and Hessian time.

Train one weights file per width with the same recipe, e.g. on a reduced data set::

    for w in 32 64 128; do
        transfer-planner train --data DIR --out w$w.npz --width $w --epochs 80 --threads 1
    done
    python benchmarks/bench_surrogate_width.py --data DIR --weights w32.npz w64.npz w128.npz

For each file this prints the random-split test MAE / R² (recomputed from ``--data``) and the
median wall time of the batched MX function (``n_batch`` columns, default 50 = posture knots of
one NLP) for: the forward pass, its Jacobian w.r.t. the inputs, and the Hessian of
``λᵀ M`` w.r.t. the inputs (what IPOPT's exact Hessian needs), plus the ratio to the narrowest
net measured in the same run. The machine is shared and noisy: compare ratios.
"""

from __future__ import annotations

import argparse

import casadi as ca
import numpy as np

from transfer_planner.surrogate.evaluate import build_casadi_function, evaluate_numpy
from transfer_planner.surrogate.metrics import regression_metrics
from transfer_planner.surrogate.train import load_training_data
from transfer_planner.surrogate.weights import load_weights
from _timing import median_time  # noqa: E402


def casadi_timings(weights, X: np.ndarray, repeats: int = 7) -> dict[str, float]:
    n = X.shape[1]
    f = build_casadi_function(weights, n)
    Xs = ca.MX.sym("X", f.size1_in(0), n)
    lam = ca.MX.sym("lam", 1, n)
    M = f(Xs)
    jac = ca.Function("f_jac", [Xs], [ca.jacobian(M, Xs)])
    hess = ca.Function("f_hess", [Xs, lam], [ca.hessian(ca.dot(lam, M), Xs)[0]])
    lam0 = np.ones((1, n))
    inner = 20
    return {
        "eval_ms": 1e3 * median_time(lambda: f(X), repeats, inner),
        "jac_ms": 1e3 * median_time(lambda: jac(X), repeats, inner),
        "hess_ms": 1e3 * median_time(lambda: hess(X, lam0), repeats, max(inner // 4, 1)),
    }


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--data", required=True, help="dataset directory / .parquet / .csv (test split used)")
    p.add_argument("--weights", nargs="+", required=True)
    p.add_argument("--n-batch", type=int, default=50)
    args = p.parse_args(argv)
    data = load_training_data(args.data, "random", 0)
    Xte, yte, mte = data.part("test")
    Xc = Xte[: args.n_batch].T.copy()
    rows = []
    for path in args.weights:
        w = load_weights(path)
        m = regression_metrics(yte, evaluate_numpy(w, Xte), unit=w.output)
        t = casadi_timings(w, Xc)
        rows.append((path, w, m, t))
    base = rows[0][3]
    print(f"test rows {len(yte)}, n_batch {args.n_batch}; CasADi {ca.__version__} MX, medians")
    print(f"{'width':>5} {'params':>7} {'epochs':>6} {'MAE':>9} {'R2':>9} {'rel %':>6} "
          f"{'eval ms':>8} {'jac ms':>8} {'hess ms':>8} {'hess ratio':>10}")
    for path, w, m, t in rows:
        ep = w.metadata.get("training", {}).get("epochs_run", "?")
        print(f"{w.hidden_widths[0]:>5} {w.n_parameters:>7} {ep:>6} {m['mae']:>9.2e} {m['r2']:>9.6f} "
              f"{100 * m['rel_err_mean']:>6.3f} {t['eval_ms']:>8.3f} {t['jac_ms']:>8.3f} {t['hess_ms']:>8.3f} "
              f"{t['hess_ms'] / base['hess_ms']:>10.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
