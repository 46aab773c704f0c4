"""Train the closure surrogate on a reference data set (``transfer-planner train``).

Data: a ``transfer-planner dataset`` directory (``dataset.parquet``), or any ``.parquet`` /
``.csv`` file with the documented columns (``features.INPUT_COLUMNS`` + ``squeeze_bw``; see
``surrogate/README.md``). Only rows with ``feasible == True`` are used when that column exists:
infeasible samples (the person would slip whatever they do) carry no meaningful label. The
training domain (each feature's range over the training rows) is stored in the weights metadata.
The split comes from ``split_random`` / ``split_subject`` when present, otherwise a seeded
8:1:1 split of rows (``random``) or of ``subject_id`` values (``subject``) is drawn.

Recipe: MLP with ``depth`` hidden layers of ``width`` units and a smooth activation, inputs and
output standardized with training-set statistics (stored inside the model), MSE loss on the
standardized target, Adam, linear warm-up then cosine decay of the learning rate, early stopping
on the validation loss once the schedule is past its midpoint (earlier, at a high learning rate,
the validation loss is noisy and still far from converged); the best epoch is kept. Training runs in float32 (seeded,
deterministic algorithms); the weights are exported in float64. With ``max_minutes`` the cosine
schedule follows whichever of epochs and wall time runs out first, so a time-limited run is
reproducible only up to the machine's speed.

torch is imported lazily through ``surrogate.torch_model``; nothing here is needed to plan.
"""

from __future__ import annotations

import copy
import dataclasses
import logging
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from transfer_planner.errors import InputError
from transfer_planner.provenance import file_sha256
from transfer_planner.surrogate.features import (
    FEATURE_NAMES,
    INPUT_COLUMNS,
    LABEL_COLUMN,
    column_names,
    features_from_columns,
    get_column,
    require_columns,
)
from transfer_planner.surrogate.metrics import regression_metrics
from transfer_planner.surrogate.weights import ACTIVATIONS, OUTPUTS, SurrogateWeights, save_weights, sidecar_path

log = logging.getLogger(__name__)

SPLITS = ("random", "subject")
SPLIT_FRACTIONS = (0.8, 0.1, 0.1)
DATASET_FILE = "dataset.parquet"


@dataclass(frozen=True, slots=True, kw_only=True)
class TrainConfig:
    """Training settings (see the module docstring for the recipe).

    Parameters
    ----------
    split : str
        ``"random"`` (rows) or ``"subject"`` (held-out people).
    epochs : int
        Maximum number of passes over the training rows.
    batch_size : int
        Rows per Adam step.
    lr : float
        Peak learning rate.
    width, depth : int
        Hidden units per layer and number of hidden layers.
    activation : str
        ``"tanh"``, ``"silu"`` or ``"softplus"``.
    seed : int
        Seed of the split draw, the initialization and the shuffling.
    device : str
        ``"cpu"`` or ``"cuda"``.
    max_minutes : float or None
        Wall-time budget of the optimization loop, minutes.
    patience : int
        Early stopping: epochs without a new best validation loss.
    warmup_frac : float
        Fraction of the schedule spent in linear warm-up.
    lr_final_frac : float
        Final learning rate as a fraction of ``lr``.
    threads : int or None
        torch CPU threads (None: torch's default).
    progress : bool
        Show a tqdm progress bar.
    command : str
        The command line, recorded in the metadata.
    """

    split: str = "random"
    epochs: int = 300
    batch_size: int = 1024
    lr: float = 3e-3
    width: int = 64
    depth: int = 3
    activation: str = "tanh"
    seed: int = 0
    device: str = "cpu"
    max_minutes: float | None = None
    patience: int = 30
    warmup_frac: float = 0.02
    lr_final_frac: float = 1e-3
    threads: int | None = None
    progress: bool = True
    command: str = ""

    def __post_init__(self) -> None:
        if self.split not in SPLITS:
            raise InputError("--split", self.split, f"allowed values are {', '.join(SPLITS)}")
        if self.activation not in ACTIVATIONS:
            raise InputError("--activation", self.activation, f"allowed values are {', '.join(ACTIVATIONS)}")
        if self.device not in ("cpu", "cuda"):
            raise InputError("--device", self.device, "allowed values are cpu, cuda")
        for name in ("epochs", "batch_size", "width", "depth", "patience"):
            if not (isinstance(getattr(self, name), int) and getattr(self, name) >= 1):
                raise InputError(f"--{name.replace('_', '-')}", getattr(self, name), "must be an integer >= 1")
        if not (math.isfinite(self.lr) and self.lr > 0):
            raise InputError("--lr", self.lr, "must be a number > 0")
        if self.max_minutes is not None and not (self.max_minutes > 0):
            raise InputError("--max-minutes", self.max_minutes, "must be a number > 0")
        if self.threads is not None and (isinstance(self.threads, bool) or not isinstance(self.threads, int) or self.threads < 1):
            raise InputError("--threads", self.threads, "must be an integer >= 1 (torch CPU threads), or left out for torch's default")


@dataclass(frozen=True, slots=True)
class TrainingData:
    """Features, labels and split of the usable (feasible) rows."""

    X: np.ndarray  # (n, N_FEATURES) float64
    y: np.ndarray  # (n,) label (squeeze_bw, body weights)
    mass_kg: np.ndarray  # (n,)
    split: np.ndarray  # (n,) "train" / "val" / "test"
    source: str
    sha256: str
    n_rows_total: int
    split_origin: str

    def part(self, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        m = self.split == name
        return self.X[m], self.y[m], self.mass_kg[m]


@dataclass(frozen=True, slots=True)
class TrainResult:
    weights: SurrogateWeights
    history: list[dict[str, float]] = field(default_factory=list)
    metrics: dict[str, Any] = field(default_factory=dict)
    wall_s: float = 0.0
    best_epoch: int = 0


def resolve_data_path(path: str | Path) -> Path:
    """The data file behind ``--data``: a dataset directory, a ``.parquet`` or a ``.csv`` file."""
    path = Path(path)
    if path.is_dir():
        path = path / DATASET_FILE
        if not path.is_file():
            raise InputError("--data", str(path.parent), f"directory has no {DATASET_FILE} (run transfer-planner dataset --out DIR)")
        return path
    if not path.is_file():
        raise InputError("--data", str(path), "no such file or directory")
    if path.suffix.lower() not in (".parquet", ".csv"):
        raise InputError("--data", str(path), "expected a dataset directory, a .parquet or a .csv file")
    return path


def read_columns(path: str | Path, *, needed: tuple[str, ...] = (*INPUT_COLUMNS, LABEL_COLUMN)) -> dict[str, np.ndarray]:
    """Read the needed (and present optional) columns of a data file into numpy arrays.

    Missing or mis-named required columns raise one ``InputError`` before the data is read.
    """
    import pyarrow as pa
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    from transfer_planner.surrogate.features import OPTIONAL_COLUMNS

    path = resolve_data_path(path)
    try:
        if path.suffix.lower() == ".parquet":
            names = pq.read_schema(path).names
            require_columns(dict.fromkeys(names), needed, source=str(path))
            wanted = [c for c in names if c in needed or c in OPTIONAL_COLUMNS]
            table = pq.read_table(path, columns=wanted)
        else:
            table = pacsv.read_csv(path)
            require_columns(table, needed, source=str(path))
    except (pa.ArrowInvalid, OSError) as exc:
        raise InputError("--data", str(path), f"unreadable: {str(exc).splitlines()[0]}") from None
    return {name: get_column(table, name) for name in column_names(table) if name in needed or name in OPTIONAL_COLUMNS}


def _as_bool(field_name: str, values: np.ndarray) -> np.ndarray:
    if values.dtype == bool:
        return values
    if values.dtype.kind in "iuf":
        return values != 0
    s = np.char.lower(values.astype(str))
    ok = np.isin(s, ("true", "false", "1", "0"))
    if not np.all(ok):
        raise InputError(field_name, str(values[~ok][0]), "expected true/false")
    return np.isin(s, ("true", "1"))


def assign_split(columns: dict[str, np.ndarray], split: str, seed: int, source: str) -> tuple[np.ndarray, str]:
    """Per-row ``"train"/"val"/"test"`` labels: the data's ``split_<split>`` column or a seeded draw."""
    name = f"split_{split}"
    n = len(next(iter(columns.values())))
    if name in columns:
        labels = np.asarray(columns[name]).astype(str)
        bad = ~np.isin(labels, ("train", "val", "test"))
        if np.any(bad):
            raise InputError(f"{source}: {name}", str(labels[bad][0]), "allowed values are train, val, test")
        return labels, f"column {name}"
    rng = np.random.default_rng(seed)
    cuts = np.cumsum(SPLIT_FRACTIONS)[:2]
    if split == "random":
        u = rng.permutation(n) / max(n, 1)
    else:
        if "subject_id" not in columns:
            raise InputError(f"{source} columns", "subject_id", "--split subject needs a subject_id column (or a split_subject column)")
        ids = np.asarray(columns["subject_id"])
        uniq, inverse = np.unique(ids, return_inverse=True)
        u = (rng.permutation(len(uniq)) / max(len(uniq), 1))[inverse]
    labels = np.where(u < cuts[0], "train", np.where(u < cuts[1], "val", "test"))
    return labels, f"seeded {'/'.join(str(int(f * 10)) for f in SPLIT_FRACTIONS)} draw (seed {seed})"


def load_training_data(path: str | Path, split: str = "random", seed: int = 0) -> TrainingData:
    """Read a data file, check its columns, keep feasible rows, build features and the split."""
    file = resolve_data_path(path)
    cols = read_columns(file)
    source = str(file)
    n_total = len(cols[LABEL_COLUMN])
    labels, origin = assign_split(cols, split, seed, source)
    keep = _as_bool(f"{source}: feasible", np.asarray(cols["feasible"])) if "feasible" in cols else np.ones(n_total, bool)
    y = np.asarray(cols[LABEL_COLUMN], dtype=np.float64)
    keep &= np.isfinite(y)
    sub = {k: np.asarray(v)[keep] for k, v in cols.items()}
    X = features_from_columns(sub, source=source)
    data = TrainingData(
        X=X,
        y=y[keep],
        mass_kg=X[:, 2].copy(),
        split=labels[keep],
        source=source,
        sha256=file_sha256(file),
        n_rows_total=n_total,
        split_origin=origin,
    )
    for part in ("train", "val"):
        if not np.any(data.split == part):
            raise InputError(f"{source}: split_{split}", part, f"no feasible rows in the {part} set; need train and val rows")
    return data


def _cosine_lr(progress: float, config: TrainConfig) -> float:
    progress = min(max(progress, 0.0), 1.0)
    if progress < config.warmup_frac:
        return config.lr * max(progress / config.warmup_frac, 0.05)
    t = (progress - config.warmup_frac) / max(1.0 - config.warmup_frac, 1e-12)
    lo = config.lr * config.lr_final_frac
    return lo + 0.5 * (config.lr - lo) * (1.0 + math.cos(math.pi * t))


def train(data: TrainingData, config: TrainConfig) -> TrainResult:
    """Fit the MLP; returns float64 weights (metadata filled in) and the loss history."""
    try:
        from transfer_planner.surrogate import torch_model  # the only torch import
    except ImportError:
        raise InputError("torch", "not installed", "training needs torch: pip install transfer_planner[train]") from None

    torch = torch_model.torch
    if config.device == "cuda" and not torch.cuda.is_available():
        raise InputError("--device", "cuda", "CUDA is not available to this torch build on this machine; use --device cpu")
    if config.threads is not None:
        torch.set_num_threads(config.threads)
    torch.manual_seed(config.seed)
    torch.use_deterministic_algorithms(True, warn_only=config.device == "cuda")
    device = torch.device(config.device)
    t_start = time.perf_counter()

    Xtr, ytr, _ = data.part("train")
    Xva, yva, _ = data.part("val")
    x_mean = Xtr.mean(axis=0)
    x_scale = Xtr.std(axis=0)
    x_scale = np.where(x_scale > 1e-12, x_scale, 1.0)  # constant columns (e.g. one sex only)
    y_mean, y_scale = float(ytr.mean()), float(ytr.std()) or 1.0

    model = torch_model.ClosureMLP((config.width,) * config.depth, config.activation).to(device)
    model.set_scalers(x_mean, x_scale, y_mean, y_scale)
    f32 = dict(dtype=torch.float32, device=device)
    Xt, yt = torch.as_tensor(Xtr, **f32), torch.as_tensor((ytr - y_mean) / y_scale, **f32)
    Xv, yv = torch.as_tensor(Xva, **f32), torch.as_tensor((yva - y_mean) / y_scale, **f32)
    n = Xt.shape[0]
    batch = min(config.batch_size, n)
    steps_per_epoch = max(n // batch, 1)
    total_steps = steps_per_epoch * config.epochs
    budget_s = None if config.max_minutes is None else 60.0 * config.max_minutes
    gen = torch.Generator(device="cpu").manual_seed(config.seed)
    opt = torch.optim.Adam(model.parameters(), lr=config.lr)

    def val_loss() -> float:
        model.eval()
        with torch.no_grad():
            tot = sum(
                float(torch.sum((model.forward_normalized(Xv[i : i + 65536]) - yv[i : i + 65536]) ** 2))
                for i in range(0, Xv.shape[0], 65536)
            )
        model.train()
        return tot / Xv.shape[0]

    best = (math.inf, 0, copy.deepcopy(model.state_dict()))
    history: list[dict[str, float]] = []
    step = 0
    stop_reason = "epochs"
    bar = _progress(config.epochs, config.progress)
    for epoch in range(1, config.epochs + 1):
        perm = torch.randperm(n, generator=gen).to(device)
        running, out_of_time = 0.0, False
        for k in range(steps_per_epoch):
            progress = step / total_steps
            if budget_s is not None:
                progress = max(progress, (time.perf_counter() - t_start) / budget_s)
                out_of_time = progress >= 1.0
                if out_of_time:
                    break
            for g in opt.param_groups:
                g["lr"] = _cosine_lr(progress, config)
            idx = perm[k * batch : (k + 1) * batch]
            loss = torch.mean((model.forward_normalized(Xt[idx]) - yt[idx]) ** 2)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            running += float(loss.detach())
            step += 1
        done = max(k, 1) if out_of_time else steps_per_epoch
        v = val_loss()
        history.append({"epoch": epoch, "train_loss": running / done, "val_loss": v, "lr": opt.param_groups[0]["lr"]})
        if v < best[0]:
            best = (v, epoch, copy.deepcopy(model.state_dict()))
        bar.update(1)
        bar.set_postfix(train=f"{running / done:.3e}", val=f"{v:.3e}", best=best[1], lr=f"{opt.param_groups[0]['lr']:.1e}")
        log.info("epoch %d train %.4e val %.4e", epoch, running / done, v)
        if out_of_time:
            stop_reason = f"max_minutes={config.max_minutes:g}"
            break
        if epoch - best[1] >= config.patience and progress >= 0.5:
            stop_reason = f"early stopping (patience {config.patience})"
            break
    bar.close()
    model.load_state_dict(best[2])
    wall_s = time.perf_counter() - t_start
    weights = model.to_weights()

    from transfer_planner.surrogate.evaluate import evaluate_numpy

    metrics: dict[str, Any] = {}
    y_lo, y_hi = float(ytr.min()), float(ytr.max())
    for part in ("train", "val", "test"):
        Xp, yp, mp = data.part(part)
        if len(yp) == 0:
            continue
        if part == "train" and len(yp) > 200_000:  # a fixed subsample is enough for the record
            sel = np.random.default_rng(0).choice(len(yp), 200_000, replace=False)
            Xp, yp, mp = Xp[sel], yp[sel], mp[sel]
        metrics[part] = regression_metrics(yp, evaluate_numpy(weights, Xp), unit=OUTPUTS[LABEL_COLUMN], y_min=y_lo, y_max=y_hi)
    meta = {
        "training": {
            "config": {k: v for k, v in asdict(config).items() if k not in ("progress", "command")},
            "command": config.command,
            "data_path": data.source,
            "data_sha256": data.sha256,
            "n_rows_total": data.n_rows_total,
            "n_rows_feasible": int(len(data.y)),
            "rows_used": "feasible == True only",
            "split": config.split,
            "split_origin": data.split_origin,
            "n_train": int(np.sum(data.split == "train")),
            "n_val": int(np.sum(data.split == "val")),
            "n_test": int(np.sum(data.split == "test")),
            "epochs_run": len(history),
            "best_epoch": best[1],
            "best_val_loss_normalized_mse": best[0],
            "stop_reason": stop_reason,
            "wall_s": round(wall_s, 2),
            "device": config.device,
            "torch_version": torch.__version__,
        },
        "target_normalization_range": [y_lo, y_hi],
        "domain": {name: [float(lo), float(hi)] for name, lo, hi in zip(FEATURE_NAMES, Xtr.min(axis=0), Xtr.max(axis=0))},
        "metrics": metrics,
    }
    weights = dataclasses.replace(weights, metadata=meta)
    return TrainResult(weights=weights, history=history, metrics=metrics, wall_s=wall_s, best_epoch=best[1])


class _NoBar:
    def update(self, n: int = 1) -> None: ...
    def set_postfix(self, **kw: Any) -> None: ...
    def close(self) -> None: ...


def _progress(total: int, enabled: bool):
    if not enabled:
        return _NoBar()
    from tqdm.auto import tqdm

    return tqdm(total=total, unit="epoch", desc="train surrogate", mininterval=2.0)


def train_from_file(data_path: str | Path, out_path: str | Path, config: TrainConfig) -> TrainResult:
    """Load ``data_path``, train, and write ``out_path`` (``.npz`` + ``.json``).

    Everything that can be checked before training is: the output path (suffix, folder
    creatable and writable, neither file a folder; nothing is created), the data's columns (no
    torch needed for that), then torch. The two files are swapped in together (``io.OutputDir``):
    a failed run leaves no new folder and the old weights untouched.
    """
    from transfer_planner.io import OutputDir

    target = Path(out_path)
    if target.suffix != ".npz":
        raise InputError("--out", str(target), "the weights file must end in .npz")
    out = OutputDir.check(target.parent, field="--out", files=(target.name, sidecar_path(target).name))
    data = load_training_data(data_path, config.split, config.seed)
    result = train(data, config)
    with out.staged() as stage:
        save_weights(stage / target.name, result.weights)
    return result
