"""The description of a batch run: scenario, grid, population, chunking, precision.

``BatchDescription`` is a frozen, picklable value (plain data only: the resolved scenario as a
mapping, the axes, the patients). Its ``sha256`` identifies a run in the manifest: a resumed run
must have the same description. ``describe`` validates everything that can be checked before
work (axes against each person's links, the patient mode, ``--robot`` without a robot, the chunk
size), so a bad run fails with one line and writes nothing.
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field

import numpy as np

from transfer_planner.batch.grid import DEFAULT_CONTACT_POINTS, MAX_COMBINATIONS, SLOTS, Axis
from transfer_planner.batch.population import Patient
from transfer_planner.errors import InputError
from transfer_planner.scenario import CONTACT_BOUNDS_DEFAULT_FRACTIONS, Scenario

__all__ = ["DTYPES", "BatchDescription", "describe", "scenario_for_patient"]

DTYPES = ("float32", "float64")
DEFAULT_BLOCK = 4096
"""Rows evaluated together (cache-sized). Chunks are whole blocks, and blocks start at multiples of
it in the flat row order (and at patient boundaries), so a row is always evaluated in the same
block, whatever the chunk size: chunked and unchunked runs give bit-identical results."""
DEFAULT_CHUNK = 64 * DEFAULT_BLOCK
MAX_CHUNK = 4_194_304
"""Largest chunk (rows): about 0.6 GiB of float64 columns at most (``evaluate`` docstring)."""


@dataclass(frozen=True, slots=True)
class BatchDescription:
    """Everything a chunk needs to be evaluated anywhere (plain, picklable data).

    Attributes
    ----------
    scenario : dict
        The resolved scenario (``Scenario.to_dict``); each patient replaces its ``patient`` fields.
    axes : tuple of Axis
        One per ``grid.SLOTS`` entry, in that order (single-valued where not gridded).
    patients : tuple of Patient
    chunk_size, block_size : int
        Rows per output file and per evaluation block (``chunk_size % block_size == 0``).
    dtype : str
        Network precision, ``float32`` (default of the CLI) or ``float64``; float result columns
        are stored in it.
    robot : bool
        Also run the robot pass (IK and joint loads per placement).
    """

    scenario: dict
    axes: tuple[Axis, ...]
    patients: tuple[Patient, ...]
    chunk_size: int = DEFAULT_CHUNK
    block_size: int = DEFAULT_BLOCK
    dtype: str = "float32"
    robot: bool = False
    device: str = "cpu"
    """Where the network runs: ``cpu`` (numpy) or ``cuda`` (torch on the GPU; the rest stays numpy)."""
    plan: bool = False
    """Per-patient planning instead of the grid: ``plan`` for every patient (``batch.plans``)."""
    band: bool = False
    """Write the pressure band's ends (``peak_*_kPa_low/high``): the layered model evaluates 32
    parameter corners per row and region for them (about 0.3 ms per row here), so it is asked for."""
    key: str = field(init=False, repr=False, compare=False)
    """``sha256()``, computed once (also the hash: cached per-process state is keyed by it)."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "key", self._digest())

    def __hash__(self) -> int:
        return hash(self.key)

    def __eq__(self, other) -> bool:
        return isinstance(other, BatchDescription) and other.key == self.key

    @property
    def shape(self) -> tuple[int, ...]:
        """``(n_patients, n_trunk, n_hip, n_knee, n_neck, n_mu, n_back, n_thigh)``."""
        return (len(self.patients), *(a.n for a in self.axes))

    @property
    def n_rows(self) -> int:
        return math.prod(self.shape)

    @property
    def rows_per_patient(self) -> int:
        return math.prod(a.n for a in self.axes)

    @property
    def n_chunks(self) -> int:
        return -(-self.n_rows // self.chunk_size)

    def chunk_rows(self, k: int) -> tuple[int, int]:
        """Flat row range ``[start, stop)`` of chunk ``k``."""
        start = k * self.chunk_size
        return start, min(start + self.chunk_size, self.n_rows)

    def axis(self, slot: str) -> Axis:
        return self.axes[SLOTS.index(slot)]

    def to_dict(self) -> dict:
        return {
            "scenario": self.scenario,
            "axes": [a.to_dict() for a in self.axes],
            "patients": [p.to_dict() for p in self.patients],
            "chunk_size": self.chunk_size,
            "block_size": self.block_size,
            "dtype": self.dtype,
            "robot": self.robot,
            "device": self.device,
            "plan": self.plan,
            "band": self.band,
        }

    @classmethod
    def from_dict(cls, d: dict) -> "BatchDescription":
        return cls(
            scenario=d["scenario"],
            axes=tuple(Axis(a["name"], float(a["low"]), float(a["high"]), int(a["n"])) for a in d["axes"]),
            patients=tuple(Patient(**p) for p in d["patients"]),
            chunk_size=int(d["chunk_size"]),
            block_size=int(d["block_size"]),
            dtype=d["dtype"],
            robot=bool(d["robot"]),
            device=d.get("device", "cpu"),
            plan=bool(d.get("plan", False)),
            band=bool(d.get("band", False)),
        )

    def sha256(self) -> str:
        """Hash of the description (canonical JSON) with the package version: identifies the run."""
        return self.key

    def _digest(self) -> str:
        from transfer_planner import __version__

        text = json.dumps(self.to_dict() | {"package_version": __version__}, sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    def scenario_object(self) -> Scenario:
        return Scenario.from_mapping(self.scenario)


def scenario_for_patient(scenario: Scenario, patient: Patient) -> Scenario:
    """``scenario`` with the patient's sex, height, mass and age group (mode, table kept)."""
    p = scenario.patient.model_copy(
        update={"sex": patient.sex, "height_m": patient.height_m, "mass_kg": patient.mass_kg, "age_group": patient.age_group}
    )
    return scenario.model_copy(update={"patient": p})


def _default_axes(scenario: Scenario) -> dict[str, Axis]:
    post, con, b = scenario.forces.posture_deg, scenario.forces.contacts_m, scenario.contact_bounds_m
    out = {
        "trunk": Axis("trunk", post.alpha, post.alpha, 1),
        "hip": Axis("hip", post.theta_h, post.theta_h, 1),
        "knee": Axis("knee", post.theta_k, post.theta_k, 1),
        "neck": Axis("neck", post.theta_n, post.theta_n, 1),
        "mu": Axis("mu", scenario.friction.mu, scenario.friction.mu, 1),
    }
    for slot, name, bounds, key in (("back", "d_b", b.d_back, "d_back"), ("thigh", "d_t", b.d_thigh, "d_thigh")):
        if bounds is not None:
            out[slot] = Axis(name, bounds[0], bounds[1], DEFAULT_CONTACT_POINTS)
        else:
            lo, hi = CONTACT_BOUNDS_DEFAULT_FRACTIONS[key]
            out[slot] = Axis(f"{name}_frac", lo, hi, DEFAULT_CONTACT_POINTS)
    _ = con  # the single forces contacts are not the default: a batch varies the contacts
    return out


def describe(
    scenario: Scenario,
    axes: tuple[Axis, ...] = (),
    patients: tuple[Patient, ...] | None = None,
    *,
    chunk_size: int | None = None,
    block_size: int = DEFAULT_BLOCK,
    dtype: str = "float32",
    robot: bool = False,
    device: str = "cpu",
    plan: bool = False,
    band: bool = False,
) -> BatchDescription:
    """Validate and build a ``BatchDescription`` (every check that needs no evaluation).

    ``axes``: the gridded axes (``grid.parse_grid``); the others default as in ``grid``.
    ``patients``: ``None`` for the scenario's own patient. ``chunk_size``: rows per file (a
    multiple of ``block_size``; default ``DEFAULT_CHUNK``, cut to the run's size in whole blocks).
    """
    from transfer_planner.case import prepare_human

    scenario = scenario.check()
    if scenario.patient.mode == "interval":
        raise InputError("patient.mode", "interval", "batch evaluates cooperative or passive patients (interval: run both ends as separate scenarios)")
    if plan and (axes or robot):
        raise InputError("--plan", True, "plans each patient over the scenario's own bounds: it takes no --grid and no --robot")
    if band and not plan:
        import inspect

        from transfer_planner.batch.evaluate import band_levels
        from transfer_planner.case import prepare_pressure

        takes_human = len(inspect.signature(prepare_pressure).parameters) > 1
        model = prepare_pressure(scenario.pressure, prepare_human(scenario)) if takes_human else prepare_pressure(scenario.pressure)
        if not band_levels(model):
            raise InputError("--band", True, f"the scenario's pressure model ({scenario.pressure.model}) has no band; use the layered model")
    if robot and scenario.robot is None:
        raise InputError("--robot", True, "needs a robot section in the scenario (it has robot: null)")
    if dtype not in DTYPES:
        raise InputError("--precision", dtype, f"allowed values are {', '.join(DTYPES)}")
    check_device(device)
    if isinstance(block_size, bool) or not isinstance(block_size, int) or not 1 <= block_size <= MAX_CHUNK:
        raise InputError("block_size", block_size, f"must be an integer in [1, {MAX_CHUNK}]")
    given = {a.slot: a for a in axes}
    full = _default_axes(scenario) | given
    ordered = tuple(full[s] for s in SLOTS)
    if patients is None:
        p = scenario.patient
        patients = (Patient("0", p.sex, p.height_m, p.mass_kg, p.age_group),)
    if not patients:
        raise InputError("population", 0, "needs at least one patient")
    ids = [p.patient_id for p in patients]
    if len(set(ids)) != len(ids):
        raise InputError("population", next(i for i in ids if ids.count(i) > 1), "repeated patient_id")
    if not plan:
        check_combinations(len(patients), ordered)
    links = []
    for patient in patients:
        try:
            human = prepare_human(scenario_for_patient(scenario, patient))
        except InputError as exc:
            raise InputError(f"patient {patient.patient_id}: {exc.field}", exc.value, exc.allowed) from None
        links.append((human.upper_body.length_m, human.thigh.length_m))
        for slot, link, what in (("back", human.upper_body, "upper body"), ("thigh", human.thigh, "thigh")):
            axis = full[slot]
            if not axis.name.endswith("_frac") and axis.high > link.length_m:
                raise InputError(
                    f"--grid {axis.name}", axis.high,
                    f"beyond patient {patient.patient_id}'s {what} ({link.length_m:.3f} m); use at most that, or {axis.name}_frac",
                )
    if not plan:  # the planner checks its own variables against the domain (problem_from_case)
        _check_domain(scenario, ordered, patients, links)
    rows = len(patients) * math.prod(a.n for a in ordered)
    if chunk_size is None:
        chunk_size = min(DEFAULT_CHUNK, -(-rows // block_size) * block_size)
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or not 1 <= chunk_size <= MAX_CHUNK:
        raise InputError("--chunk-size", chunk_size, f"must be an integer in [1, {MAX_CHUNK}]")
    if chunk_size % block_size:
        raise InputError("--chunk-size", chunk_size, f"must be a multiple of the evaluation block, {block_size} rows")
    return BatchDescription(
        scenario=scenario.to_dict(), axes=ordered, patients=tuple(patients), chunk_size=chunk_size,
        block_size=block_size, dtype=dtype, robot=bool(robot), device=device, plan=bool(plan), band=bool(band),
    )


def check_combinations(n_patients: int, axes: tuple[Axis, ...]) -> int:
    """Rows of the run (patients × every axis, the default contact axes included); ``InputError``
    naming the factors and their product when it exceeds ``grid.MAX_COMBINATIONS``."""
    grid_rows = math.prod(a.n for a in axes)
    rows = n_patients * grid_rows
    if rows > MAX_COMBINATIONS:
        factors = " x ".join([f"{n_patients} patients", *(f"{a.name} {a.n}" for a in axes if a.n > 1)])
        raise InputError("population x --grid", factors, f"{rows:.3g} combinations; at most {MAX_COMBINATIONS:.0e} in all (fewer patients or grid points)")
    return rows


def domain_violations(scenario: Scenario, axes: tuple[Axis, ...], patients, links_m=None) -> list[str]:
    """The run's feature ranges outside the surrogate's recorded training domain (one text each).

    Ranges: heights and masses over the patients, each posture axis and ``mu``, and the contacts
    in m (``*_frac`` axes times each patient's link length; ``links_m`` (n_patients, 2): upper body
    and thigh lengths, built here when not given). Empty when the closure is not the surrogate or
    the weights record no domain.
    """
    import numpy as np

    from transfer_planner.case import prepare_closure, prepare_human
    from transfer_planner.surrogate import SurrogateClosure

    closure = prepare_closure(scenario)
    if not isinstance(closure, SurrogateClosure) or not closure.weights.domain:
        return []
    full = {a.slot: a for a in axes}
    if links_m is None:
        links_m = [(h.upper_body.length_m, h.thigh.length_m) for h in (prepare_human(scenario_for_patient(scenario, p)) for p in patients)]
    lengths = np.asarray(links_m, dtype=float).reshape(-1, 2)
    ranges = {
        "height_m": (min(p.height_m for p in patients), max(p.height_m for p in patients)),
        "mass_kg": (min(p.mass_kg for p in patients), max(p.mass_kg for p in patients)),
        "mu": (full["mu"].low, full["mu"].high),
    }
    for slot, feature in (("trunk", "alpha_rad"), ("hip", "theta_h_rad"), ("knee", "theta_k_rad"), ("neck", "theta_n_rad")):
        ranges[feature] = (math.radians(full[slot].low), math.radians(full[slot].high))
    for j, (slot, feature) in enumerate((("back", "d_back_m"), ("thigh", "d_thigh_m"))):
        a = full[slot]
        ranges[feature] = (a.low * lengths[:, j].min(), a.high * lengths[:, j].max()) if a.name.endswith("_frac") else (a.low, a.high)
    out = []
    for feature, (lo, hi) in ranges.items():
        if feature not in closure.weights.domain:
            continue
        d_lo, d_hi = closure.weights.domain[feature]
        slack = 1e-5 * max(1.0, abs(d_lo), abs(d_hi))  # recorded domains are sample extremes (3e-7 rad from a bound)
        if lo < d_lo - slack or hi > d_hi + slack:
            out.append(f"{feature} range [{lo:.4g}, {hi:.4g}] outside the training domain [{d_lo:.4g}, {d_hi:.4g}]")
    return out


def _check_domain(scenario: Scenario, axes, patients, links_m) -> None:
    import logging

    found = domain_violations(scenario, axes, patients, links_m)
    if found and scenario.strict_domain:
        raise InputError("strict_domain", True, "the batch reaches outside the surrogate's training domain: " + "; ".join(found))
    for text in found:
        logging.getLogger(__name__).warning("outside the surrogate's training domain (extrapolation there): %s", text)


def check_device(device: str) -> None:
    """``cpu`` always works; ``cuda`` needs torch with a visible CUDA GPU (torch is imported only then)."""
    if device == "cpu":
        return
    if device != "cuda":
        raise InputError("--device", device, "allowed values are cpu, cuda")
    try:
        import torch
    except ImportError:
        raise InputError("--device", device, "needs torch (pip install 'transfer_planner[train]' with a CUDA build)") from None
    if not torch.cuda.is_available():
        raise InputError("--device", device, "torch sees no CUDA GPU on this machine; use --device cpu")


def decode_rows(description: BatchDescription, rows: np.ndarray) -> tuple[np.ndarray, ...]:
    """Index arrays ``(patient, trunk, hip, knee, neck, mu, back, thigh)`` of flat rows."""
    return np.unravel_index(np.asarray(rows, dtype=np.int64), description.shape)
