"""The surrogate's weights file: one ``.npz`` of plain arrays plus a JSON metadata sidecar.

``squeeze_mlp.npz`` holds, for an MLP with ``L`` affine layers (``L - 1`` hidden layers):

* ``W0 … W{L-1}``: layer weights, shape ``(n_out, n_in)`` (torch ``nn.Linear`` layout), float64;
* ``b0 … b{L-1}``: biases, shape ``(n_out,)``;
* ``x_mean``, ``x_scale``: input scaler, shape ``(n_in,)`` — the network sees ``(x - x_mean) / x_scale``;
* ``y_mean``, ``y_scale``: output scaler (scalars) — ``output = y_mean + y_scale * net(...)``, where the
  output is the squeeze force in body weights ``squeeze_bw = s / (m g)`` (format 2; see
  ``human.mechanics.load_family``) or, in weights of format 1, the hip moment ``M_hip_Nm``;
* ``activation``: the activation's name (0-d string array);
* ``metadata_json``: a copy of the metadata (0-d string array), so the ``.npz`` stands alone.

``squeeze_mlp.json`` (same stem) holds the metadata: feature order and units, activation,
scalers, the SHA-256 of the arrays, the training data's path and SHA-256, metrics, package version
and the exact training command. Loading needs no torch: the result is a frozen
``SurrogateWeights`` of read-only numpy arrays, which every evaluator (numpy, CasADi, torch) takes.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import tempfile
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np

from transfer_planner.errors import InputError
from transfer_planner.io import write_bytes_atomic, write_text_atomic
from transfer_planner.surrogate.features import FEATURE_NAMES, FEATURE_UNITS

ACTIVATIONS = ("tanh", "silu", "softplus")
"""Smooth activations (IPOPT needs second derivatives); the same formulas in numpy, CasADi, torch."""

OUTPUTS = {"squeeze_bw": "1 (body weights)", "M_hip_Nm": "N*m"}
"""What a network can predict: the squeeze force over body weight (format 2, the default) or the
hip moment (format 1, ill-conditioned where hip and contacts are collinear; still loadable)."""

FORMAT_VERSION = 2

DEFAULT_WEIGHTS_RESOURCE = "data/surrogate/squeeze_mlp.npz"
"""Shipped pretrained weights, relative to the package root."""


def _frozen(a: Any) -> np.ndarray:
    a = np.array(a, dtype=np.float64, copy=True)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, slots=True, kw_only=True)
class SurrogateWeights:
    """Frozen MLP weights with the normalization, as plain float64 numpy arrays.

    Parameters
    ----------
    weights : tuple of ndarray
        ``W_i`` of shape ``(n_out_i, n_in_i)``; the last has ``n_out = 1``.
    biases : tuple of ndarray
        ``b_i`` of shape ``(n_out_i,)``.
    activation : str
        One of ``ACTIVATIONS``, applied after every layer but the last.
    x_mean, x_scale : ndarray, shape (n_in,)
        Input scaler (feature units, see ``features``); ``x_scale > 0``.
    y_mean, y_scale : float
        Output scaler, in the output's unit; ``y_scale > 0``.
    output : str
        What the network predicts, a key of ``OUTPUTS``.
    feature_names : tuple of str
        Input order; must equal ``features.FEATURE_NAMES``.
    metadata : mapping
        Provenance, training domain and metrics (read-only view of the JSON sidecar).
    """

    weights: tuple[np.ndarray, ...]
    biases: tuple[np.ndarray, ...]
    activation: str
    x_mean: np.ndarray
    x_scale: np.ndarray
    y_mean: float
    y_scale: float
    output: str = "squeeze_bw"
    feature_names: tuple[str, ...] = FEATURE_NAMES
    metadata: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        set_(self, "weights", tuple(_frozen(w) for w in self.weights))
        set_(self, "biases", tuple(_frozen(b).reshape(-1) for b in self.biases))
        set_(self, "x_mean", _frozen(self.x_mean).reshape(-1))
        set_(self, "x_scale", _frozen(self.x_scale).reshape(-1))
        set_(self, "y_mean", float(self.y_mean))
        set_(self, "y_scale", float(self.y_scale))
        set_(self, "feature_names", tuple(self.feature_names))
        set_(self, "metadata", MappingProxyType(dict(self.metadata)))
        if self.output not in OUTPUTS:
            raise InputError("surrogate.output", self.output, f"allowed values are {', '.join(OUTPUTS)}")
        if self.activation not in ACTIVATIONS:
            raise InputError("surrogate.activation", self.activation, f"allowed values are {', '.join(ACTIVATIONS)}")
        if tuple(self.feature_names) != FEATURE_NAMES:
            raise InputError(
                "surrogate.feature_names", ",".join(self.feature_names), f"this package expects {','.join(FEATURE_NAMES)}"
            )
        if not self.weights or len(self.weights) != len(self.biases):
            raise InputError("surrogate.layers", len(self.weights), "need >= 1 layer and one bias per weight matrix")
        n_in = self.weights[0].shape[1]
        if n_in != len(self.feature_names) or self.x_mean.shape != (n_in,) or self.x_scale.shape != (n_in,):
            raise InputError("surrogate.n_in", n_in, f"expected {len(self.feature_names)} inputs and matching scalers")
        prev = n_in
        for i, (W, b) in enumerate(zip(self.weights, self.biases)):
            if W.ndim != 2 or W.shape[1] != prev or b.shape != (W.shape[0],):
                raise InputError(f"surrogate.W{i}", W.shape, f"expected (n_out, {prev}) with bias (n_out,)")
            prev = W.shape[0]
        if prev != 1:
            raise InputError("surrogate.n_out", prev, "the hip-moment surrogate has one output")
        if not (np.all(self.x_scale > 0) and self.y_scale > 0):
            raise InputError("surrogate.scale", "<= 0", "scalers must be positive")
        arrays = [*self.weights, *self.biases, self.x_mean, self.x_scale]
        if not all(np.all(np.isfinite(a)) for a in arrays) or not np.isfinite(self.y_mean):
            raise InputError("surrogate.weights", "non-finite", "all weights and scalers must be finite")

    @property
    def n_in(self) -> int:
        return self.weights[0].shape[1]

    @property
    def domain(self) -> dict[str, tuple[float, float]]:
        """Training domain: feature name → (min, max) over the training rows (empty if not recorded)."""
        return {k: (float(v[0]), float(v[1])) for k, v in self.metadata.get("domain", {}).items()}

    @property
    def hidden_widths(self) -> tuple[int, ...]:
        return tuple(W.shape[0] for W in self.weights[:-1])

    @property
    def n_parameters(self) -> int:
        return int(sum(W.size + b.size for W, b in zip(self.weights, self.biases)))

    def arrays(self) -> dict[str, np.ndarray]:
        """The arrays as stored in the ``.npz`` (without the metadata copy)."""
        out: dict[str, np.ndarray] = {}
        for i, (W, b) in enumerate(zip(self.weights, self.biases)):
            out[f"W{i}"], out[f"b{i}"] = W, b
        out["x_mean"], out["x_scale"] = self.x_mean, self.x_scale
        out["y_mean"], out["y_scale"] = np.array(self.y_mean), np.array(self.y_scale)
        return out

    def arrays_sha256(self) -> str:
        """SHA-256 over the stored arrays (name, shape, float64 bytes), independent of the file."""
        h = hashlib.sha256()
        for name, a in self.arrays().items():
            h.update(name.encode())
            h.update(str(a.shape).encode())
            h.update(np.ascontiguousarray(a, dtype="<f8").tobytes())
        return h.hexdigest()


def sidecar_path(path: str | os.PathLike) -> Path:
    """The JSON metadata path next to a weights ``.npz``."""
    return Path(path).with_suffix(".json")


def base_metadata(weights: SurrogateWeights) -> dict[str, Any]:
    """Metadata fields derived from the weights themselves."""
    from transfer_planner import __version__

    return {
        "format_version": FORMAT_VERSION,
        "model": "closure_mlp",
        "output": {"name": weights.output, "unit": OUTPUTS[weights.output]},
        "feature_names": list(weights.feature_names),
        "feature_units": [FEATURE_UNITS[n] for n in weights.feature_names],
        "architecture": {
            "n_in": weights.n_in,
            "hidden_widths": list(weights.hidden_widths),
            "n_out": 1,
            "activation": weights.activation,
            "n_parameters": weights.n_parameters,
            "normalization": "inside: (x - x_mean) / x_scale, output = y_mean + y_scale * net",
        },
        "scalers": {
            "x_mean": weights.x_mean.tolist(),
            "x_scale": weights.x_scale.tolist(),
            "y_mean": weights.y_mean,
            "y_scale": weights.y_scale,
        },
        "arrays_sha256": weights.arrays_sha256(),
        "package_version": __version__,
    }


def check_weights_path(path: str | os.PathLike) -> Path:
    """Check a weights target before any work: ``.npz`` suffix, folder creatable and writable.

    Creates the folder if needed and writes (and removes) a probe file in it.

    Raises
    ------
    InputError
        Wrong suffix, or the folder cannot be created or written.
    """
    path = Path(path)
    if path.suffix != ".npz":
        raise InputError("--out", str(path), "the weights file must end in .npz")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=path.parent):
            pass
    except OSError as exc:
        raise InputError("--out", str(path), f"cannot write to the folder {str(path.parent)!r} ({exc.strerror or exc})") from None
    return path


def save_weights(path: str | os.PathLike, weights: SurrogateWeights, metadata: Mapping[str, Any] | None = None) -> Path:
    """Write ``path`` (``.npz``) and its JSON sidecar atomically (nothing half-written).

    Parameters
    ----------
    path : path-like
        Target ``.npz`` file; the sidecar is ``path`` with suffix ``.json``.
    weights : SurrogateWeights
    metadata : mapping, optional
        Extra metadata (training data hash, metrics, command); merged over ``base_metadata``.

    Returns
    -------
    Path of the ``.npz``.

    Raises
    ------
    InputError
        Not a ``.npz`` path, or the files cannot be written (``OSError``).
    """
    path = check_weights_path(path)
    meta = dict(weights.metadata) | dict(metadata or {}) | base_metadata(weights)
    text = json.dumps(meta, indent=2, sort_keys=False, default=_json_default) + "\n"
    arrays = weights.arrays() | {"activation": np.array(weights.activation), "metadata_json": np.array(text)}
    buffer = io.BytesIO()
    np.savez_compressed(buffer, **arrays)
    try:
        write_bytes_atomic(path, buffer.getvalue())
        write_text_atomic(sidecar_path(path), text)
    except OSError as exc:
        raise InputError("--out", str(path), f"cannot write the weights ({exc.strerror or exc})") from None
    return path


def _json_default(obj: Any) -> Any:
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, np.ndarray):
        return obj.tolist()
    if isinstance(obj, Path):
        return str(obj)
    raise TypeError(f"not JSON serializable: {type(obj).__name__}")


def load_weights(path: str | os.PathLike) -> SurrogateWeights:
    """Load a weights ``.npz`` (and its JSON sidecar when present) — no torch needed.

    The sidecar's ``arrays_sha256`` must match the arrays; without a sidecar the metadata copy
    inside the ``.npz`` is used.

    Raises
    ------
    InputError
        Missing file, missing arrays, a sidecar that is not valid JSON or does not belong to the
        arrays, or weights for another feature order.
    """
    path = Path(path)
    if not path.is_file():
        raise InputError("weights", str(path), "file not found (expected a .npz written by transfer-planner train)")
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except (OSError, ValueError) as exc:
        raise InputError("weights", str(path), f"not a readable .npz ({exc})") from None
    n_layers = sum(1 for k in data if k.startswith("W") and k[1:].isdigit())
    required = [f"W{i}" for i in range(n_layers)] + [f"b{i}" for i in range(n_layers)] + ["x_mean", "x_scale", "y_mean", "y_scale"]
    missing = [k for k in required if k not in data]
    if n_layers == 0 or missing:
        raise InputError("weights", str(path), f"missing arrays {', '.join(missing) or 'W0'}")
    side = sidecar_path(path)
    if side.is_file():
        try:
            meta = json.loads(side.read_text())
        except (OSError, ValueError) as exc:  # JSONDecodeError and UnicodeDecodeError are ValueErrors
            raise InputError("weights", str(side), f"sidecar is not valid JSON ({exc}); delete it to use the copy inside the .npz") from None
        except RecursionError:  # json's decoder stops at the interpreter's depth limit
            raise InputError("weights", str(side), "sidecar JSON is nested too deeply; delete it to use the copy inside the .npz") from None
    elif "metadata_json" in data:
        try:
            meta = json.loads(str(data["metadata_json"]))
        except (ValueError, RecursionError) as exc:
            raise InputError("weights", str(path), f"metadata_json inside the .npz is not valid JSON ({exc})") from None
    else:
        meta = {}
    if not isinstance(meta, dict):
        raise InputError("weights", str(side if side.is_file() else path), "the metadata must be a JSON object")
    weights = SurrogateWeights(
        weights=tuple(data[f"W{i}"] for i in range(n_layers)),
        biases=tuple(data[f"b{i}"] for i in range(n_layers)),
        activation=str(data["activation"]) if "activation" in data else meta.get("architecture", {}).get("activation", "tanh"),
        x_mean=data["x_mean"],
        x_scale=data["x_scale"],
        y_mean=float(data["y_mean"]),
        y_scale=float(data["y_scale"]),
        output=str(meta.get("output", {}).get("name", "M_hip_Nm")),
        feature_names=tuple(meta.get("feature_names", FEATURE_NAMES)),
        metadata=meta,
    )
    expected = meta.get("arrays_sha256")
    if expected is not None and expected != weights.arrays_sha256():
        raise InputError("weights", str(side), "metadata arrays_sha256 does not match the .npz arrays (mixed-up files?)")
    return weights


def default_weights_path() -> Path:
    """Path of the shipped pretrained weights (may not exist in a development checkout)."""
    return Path(str(resources.files("transfer_planner").joinpath(DEFAULT_WEIGHTS_RESOURCE)))


def load_default_weights() -> SurrogateWeights:
    """The shipped pretrained closure surrogate (trained on the full reference data set)."""
    path = default_weights_path()
    if not path.is_file():
        raise InputError("weights", str(path), "the pretrained surrogate is not shipped in this build; train one with transfer-planner train")
    return load_weights(path)
