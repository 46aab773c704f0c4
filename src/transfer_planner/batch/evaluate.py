"""Vectorized human-side evaluation of placement × posture × patient combinations (numpy).

For every row of a chunk: posture → ``q``; ``human.mechanics.load_family`` (the one copy of the
mechanics, float64); the closure's squeeze (the surrogate network in ``description.dtype``, with
this patient's person-level features folded into the first layer's bias once per patient, or any
other closure's ``squeeze_N``); the loads along the family; peak pressure at back and thigh from
``case.pressure.evaluate`` (with its low/high band when the model offers one); friction
utilization ``|f|/(mu N)``; hip moment and strength utilization; one feasibility flag per named
constraint, with the names and limits of ``transfer_planner.forces``:

``contact/{back,thigh}/pressure`` (peak ≤ ``limits.pressure_kPa``), ``contact/{back,thigh}/friction``
(utilization ≤ 1 − ``friction.safety_margin``), ``contact/{back,thigh}/N_min`` (N ≥
``limits.N_min_N``) and ``human/hip/strength`` (|active hip moment| / strength ≤
``limits.strength_fraction``). A flag holds when its margin is finite and ≥ 0 (``LimitCheck``).

Rows are processed in blocks of ``description.block_size`` that start at multiples of it (and at
patient boundaries) in the flat order, so every row is computed in the same block whatever the
chunking — chunked and unchunked runs, local and Dask runs are bit-identical on one machine. Memory:
a chunk's columns (``chunk_size`` × about 30 values) plus a few block-sized temporaries.
"""

from __future__ import annotations

import functools
import threading
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np

from transfer_planner.batch.description import BatchDescription, scenario_for_patient
from transfer_planner.conventions import G
from transfer_planner.human.closures import LoadQuery
from transfer_planner.human.hip import hip_strength_Nm, passive_hip_moment_Nm
from transfer_planner.human.mechanics import friction_utilization, load_family
from transfer_planner.human.posture import posture_to_q, q_to_posture

__all__ = ["CONSTRAINTS", "PatientContext", "band_levels", "column_units", "evaluate_rows", "patient_context", "result_columns"]

CONSTRAINTS = (
    "contact/back/pressure",
    "contact/back/friction",
    "contact/back/N_min",
    "contact/thigh/pressure",
    "contact/thigh/friction",
    "contact/thigh/N_min",
    "human/hip/strength",
)
"""Named human-side constraints, in ``forces._checks`` order."""

AXIS_COLUMNS = ("trunk_deg", "hip_deg", "knee_deg", "neck_deg", "mu", "d_back_m", "d_thigh_m")
"""Per-row axis values (float64), in ``grid.SLOTS`` order; contacts in m also for ``*_frac`` axes."""

VALUE_COLUMNS = (
    "squeeze_N", "M_hip_Nm", "N_back_N", "f_back_N", "N_thigh_N", "f_thigh_N",
    "peak_back_kPa", "peak_thigh_kPa", "friction_util_back", "friction_util_thigh",
    "hip_activation", "hip_strength_util",
)
"""Per-row results in the description's dtype. ``hip_activation``: active hip moment over the
person's strength in its direction (signed, flexion +); ``hip_strength_util``: its magnitude, the
value ``human/hip/strength`` limits."""


_UNITS = {
    "row": "index (flat C order of flat_order)", "patient": "index into patients", "patient_id": "text",
    "trunk_deg": "deg", "hip_deg": "deg", "knee_deg": "deg", "neck_deg": "deg", "mu": "1", "d_back_m": "m", "d_thigh_m": "m",
    "squeeze_N": "N", "M_hip_Nm": "N*m", "N_back_N": "N", "f_back_N": "N", "N_thigh_N": "N", "f_thigh_N": "N",
    "peak_back_kPa": "kPa", "peak_thigh_kPa": "kPa", "friction_util_back": "1", "friction_util_thigh": "1",
    "hip_activation": "1 (active hip moment / strength, flexion +)", "hip_strength_util": "1",
    "ik_status": "text", "torque_util_max": "1", "worst_joint": "text",
}


def column_units(names) -> dict[str, str]:
    """Unit of each column name (``kPa`` for band columns, ``bool`` for flags)."""
    out = {}
    for name in names:
        if name in _UNITS:
            out[name] = _UNITS[name]
        elif name.startswith("ok:") or name in ("feasible", "robot_feasible"):
            out[name] = "bool"
        elif "_kPa_" in name:
            out[name] = "kPa"
        else:
            raise KeyError(f"no unit recorded for column {name!r}")
    return out


def flag_column(name: str) -> str:
    """Column of the flag of constraint ``name`` (``ok:contact/back/pressure``)."""
    return f"ok:{name}"


def band_levels(pressure: Any) -> tuple[str, ...]:
    """The band ends a pressure model offers besides its nominal value: ``("low", "high")`` or ``()``.

    Two forms are recognised: a ``band(region, N, contact_length_m)`` method returning an object
    with ``peak_low_Pa`` and ``peak_high_Pa`` (``pressure.band.PressureBand``), or ``levels``
    (e.g. ``("low", "nominal", "high")``) with ``evaluate(region, N, contact_length_m, level=...)``.
    The Hertz comparison model has neither: no band columns then.
    """
    if callable(getattr(pressure, "band", None)):
        return ("low", "high")
    levels = tuple(getattr(pressure, "levels", ()) or ())
    return tuple(lv for lv in levels if lv != "nominal")


def band_peaks_kPa(pressure: Any, region: str, N, width: float, levels: tuple[str, ...]) -> dict:
    """``{level: peak kPa}`` of the band ends (see ``band_levels``)."""
    if callable(getattr(pressure, "band", None)):
        b = pressure.band(region, N, width)
        return {"low": np.asarray(b.peak_low_Pa, dtype=float) * 1e-3, "high": np.asarray(b.peak_high_Pa, dtype=float) * 1e-3}
    return {lv: np.asarray(pressure.evaluate(region, N, width, level=lv).peak_kPa, dtype=float) for lv in levels}


def result_columns(levels: tuple[str, ...] = ()) -> tuple[str, ...]:
    """Every column of a chunk file, in order."""
    band = tuple(f"peak_{r}_kPa_{lv}" for r in ("back", "thigh") for lv in levels)
    return ("row", "patient", *AXIS_COLUMNS, *VALUE_COLUMNS, *band, *(flag_column(c) for c in CONSTRAINTS), "feasible")


@dataclass(frozen=True, slots=True)
class _Net:
    """The surrogate with scalers folded in, this patient's features in the first bias, and every
    bias as an extra weight column (the activations carry a constant row of ones)."""

    W0: np.ndarray  # (h, 8): posture, contacts, mu columns, then the bias
    hidden: tuple  # (h, h + 1) each
    WL: np.ndarray  # (1, h + 1)
    activation: str
    squeeze_output: bool

    @property
    def dtype(self):
        return self.W0.dtype

    def __call__(self, X: np.ndarray) -> np.ndarray:
        """Output (float64, shape (n,)) for the 8 × n block ``X`` (7 feature rows, then ones)."""
        n, h = X.shape[1], self.W0.shape[0]
        A, B = _scratch((2, h + 1, n), self.dtype)  # reused per thread: no page faults per block
        A[h] = 1.0
        B[h] = 1.0
        np.matmul(self.W0, X, out=A[:h])
        _activate(self.activation, A[:h])
        for W in self.hidden:
            np.matmul(W, A, out=B[:h])
            _activate(self.activation, B[:h])
            A, B = B, A
        return (self.WL @ A)[0].astype(np.float64)


_SCRATCH = threading.local()


def _scratch(shape: tuple, dtype) -> np.ndarray:
    """A per-thread work array of ``shape`` (contents undefined), allocated once per shape."""
    cache = getattr(_SCRATCH, "arrays", None)
    if cache is None:
        cache = _SCRATCH.arrays = {}
    key = (shape, np.dtype(dtype).str)
    if key not in cache:
        if len(cache) > 8:
            cache.clear()
        cache[key] = np.empty(shape, dtype=dtype)
    return cache[key]


def _activate(name: str, H: np.ndarray) -> None:
    if name == "tanh":
        np.tanh(H, out=H)
    else:
        from transfer_planner.surrogate.evaluate import _act_numpy

        H[...] = _act_numpy(name, H)


class _TorchNet:
    """``_Net`` evaluated with torch on ``device`` (same folded, augmented float32/float64 weights).

    Used for ``description.device == "cuda"``; torch is imported only here. The feature block goes
    to the device, the output comes back as float64 numpy.
    """

    def __init__(self, net: _Net, device: str):
        import torch

        self._torch = torch
        self.device = torch.device(device)
        self.dtype = net.dtype
        self.squeeze_output = net.squeeze_output
        self.activation = net.activation
        to = lambda a: torch.from_numpy(np.ascontiguousarray(a)).to(self.device)  # noqa: E731
        self.W0, self.hidden, self.WL = to(net.W0), tuple(to(W) for W in net.hidden), to(net.WL)
        if net.activation != "tanh":
            raise NotImplementedError(f"torch batch path implements tanh, not {net.activation}")

    def __call__(self, X: np.ndarray) -> np.ndarray:
        torch = self._torch
        with torch.no_grad():
            x = torch.from_numpy(X).to(self.device)
            ones = x[-1:]
            h = torch.tanh(self.W0 @ x)
            for W in self.hidden:
                h = torch.tanh(W @ torch.cat([h, ones]))
            y = (self.WL @ torch.cat([h, ones]))[0]
            return y.to("cpu").numpy().astype(np.float64)


def _fold_network(weights, human, dtype) -> _Net:
    from transfer_planner.surrogate.evaluate import folded_layers
    from transfer_planner.surrogate.features import subject_features

    layers = folded_layers(weights)  # float64, scalers folded (mathematically the same network)
    W0, b0 = layers[0]
    person = subject_features(human.sex, human.height_m, human.mass_kg, human.age_group)
    b_person = b0 + W0[:, :6] @ person  # the six person-level features are constant per patient

    def aug(W, b):
        return np.ascontiguousarray(np.column_stack([W, b]), dtype=dtype)

    return _Net(
        W0=aug(W0[:, 6:], b_person), hidden=tuple(aug(W, b) for W, b in layers[1:-1]), WL=aug(*layers[-1]),
        activation=weights.activation, squeeze_output=weights.output == "squeeze_bw",
    )


@dataclass(frozen=True, slots=True)
class PatientContext:
    """One patient's case and the per-patient constants of the evaluation."""

    case: Any
    net: Any
    """Folded surrogate, ``_Net`` (numpy) or ``_TorchNet`` (``--device cuda``); ``None`` when the
    closure is not the surrogate (its ``squeeze_N`` is used)."""
    strength_Nm: tuple[float, float]
    widths_m: tuple[float, float]
    links_m: tuple[float, float]
    levels: tuple[str, ...]
    """Band ends written (``description.band`` and a model with a band), else ``()``."""
    peak_kPa: dict
    """Region → ``N -> nominal peak kPa``: the model itself (Hertz) or its checked per-patient table
    (``pressure_table``; other models)."""


def _peak_functions(case) -> dict:
    """Nominal peak pressure per region as a function of N: direct for Hertz, else a checked table."""
    from transfer_planner.batch.pressure_table import build_table
    from transfer_planner.conventions import G as g

    h = case.human
    out = {}
    for region, width in (("back", h.surfaces.back_width_m), ("thigh", h.surfaces.thigh_width_m)):
        def exact(N, region=region, width=width):
            return np.asarray(case.pressure.evaluate(region, N, width).peak_kPa, dtype=float)

        if getattr(case.pressure, "kind", "") == "hertz":
            out[region] = exact
        else:
            hint = getattr(case.pressure.evaluate(region, np.array([1.0]), width), "limit_force_N", None)
            out[region] = build_table(exact, 4.0 * h.total_mass_kg * g, limit_hint_N=hint)
    return out


def patient_context(description: BatchDescription, index: int) -> PatientContext:
    """Build (and cache per process) the context of patient ``index``."""
    return _context(description, index)


@functools.lru_cache(maxsize=256)
def _context(description: BatchDescription, index: int) -> PatientContext:
    from transfer_planner.surrogate import SurrogateClosure

    case = patient_case(description, index)
    h = case.human
    net = _fold_network(case.closure.weights, h, np.dtype(description.dtype)) if isinstance(case.closure, SurrogateClosure) else None
    if net is not None and description.device != "cpu":
        net = _TorchNet(net, description.device)
    return PatientContext(
        case=case,
        net=net,
        strength_Nm=hip_strength_Nm(h.sex, h.age_group, h.mass_kg, h.height_m),
        widths_m=(h.surfaces.back_width_m, h.surfaces.thigh_width_m),
        links_m=(h.upper_body.length_m, h.thigh.length_m),
        levels=band_levels(case.pressure) if description.band else (),
        peak_kPa=_peak_functions(case),
    )


@functools.lru_cache(maxsize=4)
def _scenario(description: BatchDescription):
    return description.scenario_object()


@functools.lru_cache(maxsize=4)
def _base_case(description: BatchDescription):
    """The run's case; without the robot pass, without the robot model (1.1 s to load here, and
    the human side does not use it): ``robot`` and ``placement`` are ``None`` then."""
    import dataclasses

    from transfer_planner.case import prepare_case

    scenario = _scenario(description)
    if description.robot:
        return prepare_case(scenario)
    return dataclasses.replace(prepare_case(scenario.model_copy(update={"robot": None})), scenario=scenario)


def patient_case(description: BatchDescription, index: int):
    """``prepare_case`` of the scenario with patient ``index``, sharing the patient-independent parts.

    The closure (surrogate weights: 3 ms to load), robot and placement of the run's base case are
    reused (no robot model without the robot pass, ``_base_case``); the human model, the pressure model and the contact bounds are built for this patient
    exactly as ``prepare_case`` builds them (``tests/test_batch.py`` checks the two agree).
    """
    import dataclasses
    import inspect

    from transfer_planner.case import contact_bounds, prepare_human, prepare_pressure

    scenario = scenario_for_patient(_scenario(description), description.patients[index]).check()
    human = prepare_human(scenario)
    # a pressure model that follows the person (tissue scaled with BMI) takes the human model too
    takes_human = len(inspect.signature(prepare_pressure).parameters) > 1
    pressure = prepare_pressure(scenario.pressure, human) if takes_human else prepare_pressure(scenario.pressure)
    return dataclasses.replace(
        _base_case(description), scenario=scenario, human=human, pressure=pressure, contact_bounds_m=contact_bounds(scenario, human),
    )


def _blocks(description: BatchDescription, start: int, stop: int):
    """Aligned blocks ``(patient, a, b)`` covering ``[start, stop)``."""
    B, per = description.block_size, description.rows_per_patient
    a = start
    while a < stop:
        p = a // per
        b = min(stop, (a // B + 1) * B, (p + 1) * per)
        yield p, a, b
        a = b


def evaluate_rows(description: BatchDescription, start: int, stop: int, *, threads: int = 1) -> dict[str, np.ndarray]:
    """Columns (``result_columns``) of flat rows ``[start, stop)``; ``start`` at a block boundary.

    ``threads``: blocks evaluated concurrently (numpy and BLAS release the GIL); the result does
    not depend on it.
    """
    if start % description.block_size:
        raise ValueError(f"start {start} is not a multiple of the block size {description.block_size}")
    if not 0 <= start <= stop <= description.n_rows:
        raise ValueError(f"rows [{start}, {stop}) outside [0, {description.n_rows})")
    levels = patient_context(description, 0).levels  # every patient has the same model kind
    dtype = np.dtype(description.dtype)
    n = stop - start
    out: dict[str, np.ndarray] = {"row": np.arange(start, stop, dtype=np.int64)}
    rows = out["row"]
    stride = description.n_rows
    for k, size in enumerate(description.shape):  # digits of the flat index (np.unravel_index), only where they vary
        stride //= size
        digit = (rows // stride) % size if size > 1 else None
        if k == 0:
            out["patient"] = digit.astype(np.int32) if digit is not None else np.zeros(n, dtype=np.int32)
        else:
            axis = description.axes[k - 1]
            out[AXIS_COLUMNS[k - 1]] = axis.values()[digit] if digit is not None else np.full(n, axis.low)
    for col in result_columns(levels)[2 + len(AXIS_COLUMNS):]:
        out[col] = np.empty(n, dtype=bool if col.startswith("ok:") or col == "feasible" else dtype)
    blocks = list(_blocks(description, start, stop))
    for p in sorted({b[0] for b in blocks}):
        patient_context(description, p)  # build contexts before threading (lru_cache is not re-entrant-safe for builds)

    def run(block):
        p, a, b = block
        _evaluate_block(description, patient_context(description, p), out, a - start, b - start)

    from transfer_planner.batch.runner import single_blas_thread

    with single_blas_thread():  # small GEMMs: BLAS threads only compete with the block threads
        if threads > 1 and len(blocks) > 1:
            with ThreadPoolExecutor(threads) as pool:
                list(pool.map(run, blocks))
        else:
            for block in blocks:
                run(block)
    return out


RUN_MIN = 1024
"""Contact planes of at least this many rows (``n_back × n_thigh``) are evaluated run by run: the
posture and ``mu`` are constant along a run, so ``load_family`` gets one posture (shape (1, 6)) and
the contacts as arrays, and the posture part of the mechanics is computed once per run (numpy
broadcasting; the same function and formulas). Smaller planes are evaluated row by row."""


def _segments(description: BatchDescription, out: dict, a: int, b: int):
    """``(ra, rb, q)`` pieces of the block ``[a, b)``: per posture run (``q`` (1, 6)) or the whole block (``q`` (n, 6))."""
    per_run = description.axis("back").n * description.axis("thigh").n
    if per_run < RUN_MIN:
        angles = (np.radians(out[c][a:b]) for c in AXIS_COLUMNS[:4])
        return [(a, b, posture_to_q(*angles))]
    g0 = int(out["row"][a])
    cuts = [a, *range(a + (-g0) % per_run, b, per_run), b]
    pieces = []
    for ra, rb in zip(cuts[:-1], cuts[1:]):
        if rb > ra:
            pieces.append((ra, rb, posture_to_q(*(np.radians(out[c][ra]) for c in AXIS_COLUMNS[:4]))[None, :]))
    return pieces


def constraint_limits(scenario: dict) -> tuple[float, ...]:
    """The limit of each of ``CONSTRAINTS`` (kPa, 1, N, 1 ...) from the scenario mapping."""
    lim, fr = scenario["limits"], scenario["friction"]
    friction = 1.0 - fr["safety_margin"]
    return (lim["pressure_kPa"]["back"], friction, lim["N_min_N"], lim["pressure_kPa"]["thigh"], friction, lim["N_min_N"],
            lim["strength_fraction"])


def constraint_margins(scenario: dict, values: dict) -> tuple:
    """Margin of each of ``CONSTRAINTS`` (≥ 0 holds; the constraint's unit) from result columns ``values``."""
    limit = constraint_limits(scenario)
    return (
        limit[0] - values["peak_back_kPa"],
        limit[1] - values["friction_util_back"],
        values["N_back_N"] - limit[2],
        limit[3] - values["peak_thigh_kPa"],
        limit[4] - values["friction_util_thigh"],
        values["N_thigh_N"] - limit[5],
        limit[6] - values["hip_strength_util"],
    )


def _evaluate_block(description: BatchDescription, ctx: PatientContext, out: dict, a: int, b: int) -> None:
    s = description.scenario
    case, h = ctx.case, ctx.case.human
    sl = slice(a, b)
    n = b - a
    mu = out["mu"][sl]
    d_b, d_t = out["d_back_m"][sl], out["d_thigh_m"][sl]
    if description.axis("back").name.endswith("_frac"):
        d_b = d_b * ctx.links_m[0]
        out["d_back_m"][sl] = d_b
    if description.axis("thigh").name.endswith("_frac"):
        d_t = d_t * ctx.links_m[1]
        out["d_thigh_m"][sl] = d_t
    pieces = [(ra - a, rb - a, q) for ra, rb, q in _segments(description, out, a, b)]
    zeros = np.zeros(6)
    net = ctx.net
    y = None
    if net is not None:
        X = _scratch((8, n), net.dtype)
        for ra, rb, q in pieces:
            for j, v in enumerate(q_to_posture(q)):  # as forces and SurrogateClosure read the posture back from q
                X[j, ra:rb] = v
        X[4], X[5], X[6], X[7] = d_b, d_t, mu, 1.0
        y = net(X)
    squeeze, N_b, f_b, N_t, f_t, M_h, M_passive = (np.empty(n) for _ in range(7))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for ra, rb, q in pieces:
            r = slice(ra, rb)
            family = load_family(h, q, zeros, zeros, d_b[r], d_t[r])
            if net is not None:
                sq = h.total_mass_kg * G * y[r] if net.squeeze_output else family.squeeze_for_hip_moment(y[r])
            else:
                query = LoadQuery(q=q, qd=zeros, qdd=zeros, d_b=d_b[r], d_t=d_t[r], mu=mu[r])
                sq = case.closure.squeeze_N(h, query, family)
            o, v = family.offset, family.direction  # family.at(sq), for the five loads used here
            squeeze[r] = sq
            N_b[r], f_b[r] = o.N_back + v.N_back * sq, o.f_back + v.f_back * sq
            N_t[r], f_t[r] = o.N_thigh + v.N_thigh * sq, o.f_thigh + v.f_thigh * sq
            M_h[r] = o.M_hip + v.M_hip * sq
            _, th_q, tk_q, _ = q_to_posture(q)
            M_passive[r] = passive_hip_moment_Nm(th_q, tk_q)
        peak = {}
        for region, N, width in (("back", N_b, ctx.widths_m[0]), ("thigh", N_t, ctx.widths_m[1])):
            peak[region] = ctx.peak_kPa[region](N)
            if ctx.levels:
                for lv, v in band_peaks_kPa(case.pressure, region, N, width, ctx.levels).items():
                    out[f"peak_{region}_kPa_{lv}"][sl] = v
        util_b, util_t = friction_utilization(N_b, f_b, mu), friction_utilization(N_t, f_t, mu)
        M_active = M_h - M_passive
        activation = M_active / np.where(M_active > 0, ctx.strength_Nm[0], ctx.strength_Nm[1])
    values = {
        "squeeze_N": squeeze, "M_hip_Nm": M_h, "N_back_N": N_b, "f_back_N": f_b, "N_thigh_N": N_t, "f_thigh_N": f_t,
        "peak_back_kPa": peak["back"], "peak_thigh_kPa": peak["thigh"], "friction_util_back": util_b,
        "friction_util_thigh": util_t, "hip_activation": activation, "hip_strength_util": np.abs(activation),
    }
    for name, v in values.items():
        out[name][sl] = v
    margins = constraint_margins(s, values)
    feasible = np.ones(n, dtype=bool)
    with np.errstate(invalid="ignore"):
        for name, m in zip(CONSTRAINTS, margins):
            ok = np.isfinite(m) & (m >= 0.0)  # LimitCheck.make: an infinite value never holds
            out[flag_column(name)][sl] = ok
            feasible &= ok
    out["feasible"][sl] = feasible


def network_flops_per_row(description: BatchDescription) -> int:
    """Multiply-adds × 2 of the folded network per row (the first layer sees 7 inputs)."""
    net = patient_context(description, 0).net
    if net is None:
        return 0
    sizes = [net.W0.shape] + [W.shape for W in net.hidden] + [net.WL.shape]
    return int(sum(2 * r * c for r, c in sizes))


def activations_per_row(description: BatchDescription) -> int:
    net = patient_context(description, 0).net
    return 0 if net is None else int(net.W0.shape[0] * (1 + len(net.hidden)))

