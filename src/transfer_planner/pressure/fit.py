"""Fit the fast contact-pressure model to the FE case table (offline; writes the shipped JSON).

Targets, per load step of the training runs (dimensionless, see :mod:`.basis`):

* ``y_peak  = ln(p0/E)   - ln(HERTZ_PEAK sqrt(Q))``,
* ``y_width = ln(b/R)    - ln(HERTZ_WIDTH sqrt(Q))``,
* ``y_ind   = ln(delta/R) - ln(sqrt(Q))``,

fitted by a small ensemble of tanh MLPs (3-16-16-3, float64, full-batch L-BFGS with a small
weight decay; the mean of ``N_NETS`` seeds) on ``(t, v, w)``: smooth, with exact second
derivatives in CasADi. (Total-degree polynomials were tried first: the FE data cover an
irregular region of the box — each run ends at its own limit load — and polynomials of degree
>= 6 oscillate into the empty parts, 20-60 % held-out errors.) Steps with ``b/R < MIN_WIDTH`` (contact narrower than about
two mesh elements) or ``Q < Q_LO`` are not used, nor the steps past a run's first
non-physical one (:func:`clean_mask`, which includes the FE's surface instability). Where
training runs ended at that instability, its onset load is fitted one-sided as a function of
(H, Lambda) (:func:`_train_onset`) and becomes the model's UNSTABLE limit state. The held-out
runs are never used in the fit; their errors are reported per region of the box in the JSON
and by the benchmark.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from transfer_planner.errors import InputError
from transfer_planner.pressure import basis as B
from transfer_planner.pressure.cases import H_RANGE, LAMBDA_RANGE, Q_MAX, TISSUE_POISSON

Q_LO = 0.01
MIN_WIDTH = 0.06
WIDTH = 16
N_NETS = 4
WEIGHT_DECAY = 1e-6
BOTTOM_FRACTION = 0.35  # BOTTOMED_OUT: centre indentation >= this fraction of h
WRAP_FRACTION = 0.9  # WRAP_AROUND: half-width >= this fraction of R
MAX_EXPONENT = 1.2
J_DROP = 0.1  # = FELoading.instability_drop
ONSET_WIDTH = 6
ONSET_CONSERVATIVE = 10.0
OUTPUTS = ("peak", "width", "indentation")

H_BANDS = (("thin", 0.0, 0.25), ("medium", 0.25, 1.0), ("thick", 1.0, math.inf))
L_BANDS = (("no cover", 0.0, 0.0), ("stiff cover", 1e-12, 0.1), ("soft cover", 0.1, math.inf))


def read_cases(cases_paths) -> tuple[dict, list[dict]]:
    """Columns of one or several ``cases.parquet`` tables (case ids made unique) and their manifests."""
    paths = [cases_paths] if isinstance(cases_paths, (str, os.PathLike)) else list(cases_paths)
    cols: dict[str, list] = {}
    manifests = []
    for k, p in enumerate(paths):
        path = Path(p)
        if not path.is_file() or not (path.parent / "manifest.json").is_file():
            raise InputError("cases", str(path), "an existing cases.parquet (with its manifest.json) written by 'transfer-planner pressure-fe'")
        tab = pq.read_table(path).to_pydict()
        tab["case_id"] = [c + 10000 * k for c in tab["case_id"]]
        for name, v in tab.items():
            cols.setdefault(name, []).extend(v)
        man = json.loads((path.parent / "manifest.json").read_text())
        if manifests and man["reference"] != manifests[0]["reference"]:
            raise InputError("cases", str(path), "same reference scale and Poisson ratio as the first table")
        manifests.append(man)
    return {name: np.asarray(v) for name, v in cols.items()}, manifests


def clean_mask(col: dict) -> np.ndarray:
    """Steps of each run up to its first non-physical one (kept: True).

    A run is cut at the first step where the load stops increasing (the Newton solution left
    the equilibrium branch after step cuts), where the local load exponent d ln p0 / d ln Q
    exceeds ``MAX_EXPONENT`` (a jump of the peak: mesh distortion at the contact edge), where
    the smallest volume ratio J of the tissue falls by more than ``J_DROP`` in one step (the
    FE's UNSTABLE state: a surface instability, the step after it is off the smooth branch), or
    where the centre compression exceeds ``BOTTOM_FRACTION`` or the half-width ``WRAP_FRACTION``
    of R (the named limit states of the model).
    """
    keep = np.zeros(len(col["Q"]), dtype=bool)
    for cid in np.unique(col["case_id"]):
        idx = np.flatnonzero(col["case_id"] == cid)
        idx = idx[np.argsort(col["step"][idx])]
        prev = None
        for i in idx:
            if col["indent_over_h"][i] > BOTTOM_FRACTION or col["b_over_R"][i] > WRAP_FRACTION:
                break
            if prev is not None:
                if col["Q"][i] <= col["Q"][prev]:
                    break
                slope = math.log(col["peak_over_E"][i] / col["peak_over_E"][prev]) / math.log(col["Q"][i] / col["Q"][prev])
                if slope > MAX_EXPONENT:
                    break
                if "min_J" in col and col["min_J"][i] < col["min_J"][prev] - J_DROP:
                    break
            keep[i] = True
            prev = i
    return keep


def _train_mlp(X: np.ndarray, Y: np.ndarray, width: int, seed: int) -> dict:
    """Fit one tanh MLP 3-width-width-3 to standardised targets (torch, float64, full-batch L-BFGS)."""
    import torch

    torch.manual_seed(seed)
    ym, ysd = Y.mean(0), Y.std(0)
    net = torch.nn.Sequential(
        torch.nn.Linear(3, width), torch.nn.Tanh(), torch.nn.Linear(width, width), torch.nn.Tanh(), torch.nn.Linear(width, 3)
    ).double()
    Xt, Yt = torch.tensor(X), torch.tensor((Y - ym) / ysd)
    opt = torch.optim.LBFGS(net.parameters(), lr=1.0, max_iter=4000, tolerance_grad=1e-12, tolerance_change=1e-14,
                            history_size=50, line_search_fn="strong_wolfe")

    def closure():
        opt.zero_grad()
        loss = ((net(Xt) - Yt) ** 2).mean() + WEIGHT_DECAY * sum((p**2).sum() for n, p in net.named_parameters() if "weight" in n)
        loss.backward()
        return loss

    opt.step(closure)
    layers = [m for m in net if isinstance(m, torch.nn.Linear)]
    return {
        "W": [m.weight.detach().numpy().tolist() for m in layers],
        "b": [m.bias.detach().numpy().tolist() for m in layers],
        "y_mean": ym.tolist(),
        "y_std": ysd.tolist(),
    }


def run_ends(col: dict, keep: np.ndarray) -> list[dict]:
    """Per FE run: (H, Lambda), the last kept load and whether the run ended at a surface
    instability (``unstable``: its clean curve was cut by the J drop, before either named limit)."""
    out = []
    for cid in np.unique(col["case_id"]):
        idx = np.flatnonzero(col["case_id"] == cid)
        idx = idx[np.argsort(col["step"][idx])]
        k = idx[keep[idx]]
        if len(k) == 0:
            continue
        last = k[-1]
        nxt = idx[idx > last]
        unstable = bool(
            len(nxt) and "min_J" in col and col["min_J"][nxt[0]] < col["min_J"][last] - J_DROP
            and col["indent_over_h"][nxt[0]] <= BOTTOM_FRACTION and col["b_over_R"][nxt[0]] <= WRAP_FRACTION
        )
        out.append(dict(case_id=int(cid), split=str(col["split"][last]), H=float(col["H"][last]), Lambda=float(col["Lambda"][last]),
                        Q_end=float(col["Q"][last]), unstable=unstable))
    return out


def _train_onset(ends: list[dict], spec: dict, width: int = ONSET_WIDTH, seed: int = 0) -> dict:
    """Fit ``ln Q_unstable(v', w')``: the load group where the FE leaves the smooth branch.

    A tanh MLP 2-width-1 with a one-sided loss: at runs that ended unstable the fit is pulled
    to their last stable load, ``ONSET_CONSERVATIVE`` times harder from above than from below
    (the onset is imperfection-sensitive, ~10 % scatter between neighbouring runs, and the model
    must not claim loads the FE did not reach); at every other run it is only pushed above the
    run's last kept load (its data must stay inside the model's range).
    """
    import torch

    torch.manual_seed(seed)
    H = np.array([e["H"] for e in ends])
    L = np.array([e["Lambda"] for e in ends])
    v, w = B.group_features(H, L, spec)
    X = torch.tensor(np.stack([v, w], 1))
    t = torch.tensor(np.log([e["Q_end"] for e in ends]))
    uns = torch.tensor([e["unstable"] for e in ends])
    net = torch.nn.Sequential(torch.nn.Linear(2, width), torch.nn.Tanh(), torch.nn.Linear(width, 1)).double()
    with torch.no_grad():
        net[2].bias.fill_(float(t.max()) + 0.5)
    opt = torch.optim.LBFGS(net.parameters(), lr=1.0, max_iter=3000, tolerance_grad=1e-12, tolerance_change=1e-14,
                            history_size=50, line_search_fn="strong_wolfe")

    def closure():
        opt.zero_grad()
        f = net(X)[:, 0]
        above = torch.relu(f - t) ** 2
        below = torch.relu(t - f) ** 2
        loss = torch.where(uns, ONSET_CONSERVATIVE * above + below, below).mean()
        loss = loss + 1e-5 * sum((p**2).sum() for n, p in net.named_parameters() if "weight" in n)
        loss.backward()
        return loss

    opt.step(closure)
    layers = [m for m in net if isinstance(m, torch.nn.Linear)]
    return {"W": [m.weight.detach().numpy().tolist() for m in layers], "b": [m.bias.detach().numpy().tolist() for m in layers]}


def onset_eval(net: dict, v, w):
    """``ln Q_unstable`` of the onset net at scaled group features (numpy)."""
    z = np.tanh(np.stack(np.broadcast_arrays(np.asarray(v, float), np.asarray(w, float)), -1) @ np.asarray(net["W"][0]).T + np.asarray(net["b"][0]))
    return (z @ np.asarray(net["W"][1]).T + np.asarray(net["b"][1]))[..., 0]


def mlp_eval(nets: list[dict], t, v, w) -> np.ndarray:
    """Ensemble-mean output (n, 3) of the MLPs at features (numpy arrays of one shape)."""
    X = np.stack(np.broadcast_arrays(np.asarray(t, float), np.asarray(v, float), np.asarray(w, float)), -1)
    out = 0.0
    for net in nets:
        z = X
        for k, (W, b) in enumerate(zip(net["W"], net["b"])):
            z = z @ np.asarray(W).T + np.asarray(b)
            if k < len(net["W"]) - 1:
                z = np.tanh(z)
        out = out + z * np.asarray(net["y_std"]) + np.asarray(net["y_mean"])
    return out / len(nets)


def features(Q, H, Lam, spec: dict):
    """Scaled features (t', v', w') of numpy arrays or CasADi expressions (see :mod:`.basis`)."""
    v, w = B.group_features(H, Lam, spec)
    return B.load_feature(Q, spec), v, w


def targets(Q, peak, b, ind, nu):
    sq = np.sqrt(Q)
    return (
        np.log(peak / (B.HERTZ_PEAK(nu) * sq)),
        np.log(b / (B.HERTZ_WIDTH(nu) * sq)),
        np.log(ind / sq),
    )


@dataclass(frozen=True, slots=True)
class FitResult:
    success: bool
    message: str
    spec: dict


def _region(H: float, L: float) -> str:
    hn = next(n for n, lo, hi in H_BANDS if lo <= H < hi)
    ln = next(n for n, lo, hi in L_BANDS if (L == 0.0 and hi == 0.0) or (lo <= L < hi and hi > 0.0))
    return f"{hn}, {ln}"


def fit_cases(cases_path, width: int = WIDTH, n_nets: int = N_NETS) -> FitResult:
    """Fit the model to one or several ``cases.parquet`` (see the module docstring); held-out errors."""
    col, manifests = read_cases(cases_path)
    nu = manifests[0]["reference"]["tissue_poisson"]
    manifest = {"cases": [c for m in manifests for c in m["cases"]], "sha256_cases_parquet": [m.get("sha256_cases_parquet") for m in manifests]}
    spec = dict(
        v_lo=math.log(H_RANGE[0]), v_hi=math.log(H_RANGE[1]),
        w_lo=math.log(LAMBDA_RANGE[0] + B.LAMBDA0), w_hi=math.log(LAMBDA_RANGE[1] + B.LAMBDA0),
        u_lo=math.log(Q_LO), u_max=math.log(Q_MAX),
    )
    use = (col["Q"] >= Q_LO) & (col["b_over_R"] >= MIN_WIDTH) & (col["indent_over_R"] > 0) & clean_mask(col)
    tr = use & (col["split"] == "train")
    ho = use & (col["split"] == "heldout")
    t, v, w = features(col["Q"], col["H"], col["Lambda"], spec)
    ys = targets(col["Q"], col["peak_over_E"], col["b_over_R"], col["indent_over_R"], nu)
    Y = np.stack(ys, axis=1)
    nets = [_train_mlp(np.stack([t, v, w], 1)[tr], Y[tr], width=width, seed=k) for k in range(n_nets)]
    spec.update(
        nu=nu, nets=nets, width=width,
        q_lo=Q_LO, min_width=MIN_WIDTH, H_range=list(H_RANGE), Lambda_range=list(LAMBDA_RANGE),
        wrap_fraction=WRAP_FRACTION, bottom_fraction=BOTTOM_FRACTION,
    )
    keep = clean_mask(col)
    ends = run_ends(col, keep)
    train_ends = [e for e in ends if e["split"] == "train"]
    if any(e["unstable"] for e in train_ends):
        spec["onset_net"] = _train_onset(train_ends, spec)
        onset = {}
        for label in ("train", "heldout"):
            es = [e for e in ends if e["split"] == label]
            if not es:
                continue
            f = np.exp(onset_eval(spec["onset_net"], *B.group_features(np.array([e["H"] for e in es]), np.array([e["Lambda"] for e in es]), spec)))
            r = np.array([e["Q_end"] for e in es])
            u = np.array([e["unstable"] for e in es])
            onset[label] = dict(
                n_unstable=int(u.sum()),
                # unstable runs: model onset / FE onset - 1 (> 0: the model claims loads the FE did not reach)
                unstable_max_over=float(np.max(f[u] / r[u] - 1.0, initial=-1.0)), unstable_max_under=float(np.max(1.0 - f[u] / r[u], initial=0.0)),
                # stable runs whose kept data the onset limit cuts off (fraction of the run's last load)
                stable_cut=float(np.max(np.where(~u, 1.0 - f / r, 0.0), initial=0.0)),
                runs=[dict(H=e["H"], Lambda=e["Lambda"], Q_end=e["Q_end"], unstable=e["unstable"], Q_onset_model=float(x)) for e, x in zip(es, f)],
            )
        spec["onset_errors"] = onset
    P = mlp_eval(spec["nets"], t, v, w)
    pred_all = {name: P[:, k] for k, name in enumerate(OUTPUTS)}

    # errors: relative, of peak, mean (= q/2b), half-width, indentation
    def rel_errors(mask):
        out = {}
        pred = {name: pred_all[name][mask] for name in OUTPUTS}
        err_peak = np.exp(pred["peak"] - ys[0][mask]) - 1.0
        err_b = np.exp(pred["width"] - ys[1][mask]) - 1.0
        err_ind = np.exp(pred["indentation"] - ys[2][mask]) - 1.0
        err_mean = 1.0 / (1.0 + err_b) - 1.0
        return dict(peak=err_peak, mean=err_mean, half_width=err_b, indentation=err_ind)
    report = {}
    for label, mask in (("train", tr), ("heldout", ho)):
        e = rel_errors(mask)
        regions = np.array([_region(h, l) for h, l in zip(col["H"][mask], col["Lambda"][mask])])
        rep = {"all": {k: float(np.max(np.abs(x), initial=0.0)) for k, x in e.items()} | {"n": int(mask.sum())}}
        for r in sorted(set(regions)):
            m = regions == r
            rep[r] = {k: float(np.max(np.abs(x[m]), initial=0.0)) for k, x in e.items()} | {"n": int(m.sum())}
        report[label] = rep
    spec["errors"] = report
    spec["training_data_sha256"] = manifest.get("sha256_cases_parquet")
    spec["n_runs"] = {s: sum(m["split"] == s for m in manifest["cases"]) for s in ("train", "heldout")}
    ho_peak = report["heldout"]["all"]["peak"] if report["heldout"]["all"]["n"] else float("nan")
    return FitResult(
        success=bool(ho_peak <= 0.03),
        message=f"fitted {n_nets} x MLP(3-{width}-{width}-3, tanh): held-out max peak error {100 * ho_peak:.2f} % "
        f"({report['heldout']['all']['n']} steps), train {100 * report['train']['all']['peak']:.2f} %",
        spec=spec,
    )


HELDOUT_COLUMNS = ("case_id", "H", "Lambda", "Q", "b_over_R", "indent_over_R", "pad_radius_m", "tissue_modulus_Pa", "tissue_thickness_m",
                   "cover_thickness_m", "cover_modulus_Pa", "force_per_length_N_per_m", "peak_Pa", "half_width_m")


def _atomic_write(out: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", dir=out.resolve().parent)
    with os.fdopen(fd, "w") as fh:
        fh.write(text)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    os.replace(tmp, out)


def fit_and_write(cases_path, out_path, **kw) -> FitResult:
    """Fit and write the model JSON atomically, and beside it ``fe_heldout_cases.csv``: the
    held-out FE steps inside the model's valid range (``b/R >= MIN_WIDTH``, ``Q >= Q_LO``,
    below the fitted end load), which the tests and the benchmark compare the model with."""
    res = fit_cases(cases_path, **kw)
    out = Path(out_path)
    if not out.resolve().parent.is_dir():
        raise InputError("--fit", str(out), "its folder must exist")
    col, _ = read_cases(cases_path)
    keep = (col["split"] == "heldout") & (col["Q"] >= Q_LO) & (col["b_over_R"] >= MIN_WIDTH) & clean_mask(col)
    lines = [",".join(HELDOUT_COLUMNS)]
    for i in np.flatnonzero(keep):
        lines.append(",".join(repr(float(col[c][i])) if c != "case_id" else str(int(col[c][i])) for c in HELDOUT_COLUMNS))
    _atomic_write(out.parent / "fe_heldout_cases.csv", "\n".join(lines) + "\n")
    _atomic_write(out, json.dumps(res.spec, indent=1))
    return res
