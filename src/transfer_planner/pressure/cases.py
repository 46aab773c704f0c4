"""Offline generator of FE load curves over the dimensionless parameter box.

With a neo-Hookean tissue (one modulus) and a linear Winkler cover the contact problem has only
three dimensionless inputs (exact scaling, see :mod:`.model`):

* ``H = h / R`` (tissue thickness over pad radius),
* ``Lambda = E_t t_c / (E_c R)`` (cover compliance relative to the tissue's),
* ``Q = q / (E_t R)`` (load per unit length),

and the outputs scale as ``p / E_t``, ``b / R``, ``indentation / R``. One displacement-controlled
run gives a whole curve in ``Q`` for one ``(H, Lambda)``, so the design is a grid in
``(H, Lambda)`` (training) plus random held-out points, each run at ``R = 60 mm``,
``E_t = 30 kPa``, ``t_c = 0.1 R`` (only ``E_c / t_c`` enters the Winkler cover).

``generate_cases(out_dir, ...)`` writes ``cases.parquet`` (one row per converged load step),
``cases.csv`` (same rows) and ``manifest.json`` (design, mesh, loading, per-case end state and
onset forces, timing, package version, SHA-256 of the Parquet file) into a temporary folder
beside ``out_dir`` and moves them into place, manifest last, so nothing is half-written.
"""

from __future__ import annotations

import json
import math
import os
import shutil
import tempfile
import time
from dataclasses import asdict, dataclass
from datetime import datetime, timezone
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.csv as pacsv
import pyarrow.parquet as pq

from transfer_planner import __version__
from transfer_planner.errors import InputError, check_range
from transfer_planner.pressure.fe import FEContactProblem, FELoading, FEMesh, _onset, solve_contact
from transfer_planner.provenance import file_sha256

CASES_FILE = "cases.parquet"
CSV_FILE = "cases.csv"
MANIFEST_FILE = "manifest.json"

REF_RADIUS_M = 0.06
REF_MODULUS_PA = 30e3
REF_COVER_FRACTION = 0.1  # t_c / R of the FE runs (only E_c / t_c enters the Winkler cover)
TISSUE_POISSON = 0.49

# Training grid. H = h/R: 0.125-4 covers the back (h 13-48 mm over BMI 18.5-45) and the thigh
# (h 39-125 mm) of data/tissue/ on 35-80 mm pads; Lambda covers no cover up to a 15 mm, 50 kPa
# cover on 150 kPa tissue under a 30 mm pad (1.5).
GRID_H = (0.125, 0.2, 0.32, 0.5, 0.8, 1.3, 2.2, 4.0)
GRID_LAMBDA = (0.0, 0.015, 0.05, 0.15, 0.5, 1.5)
H_RANGE = (0.125, 4.0)
LAMBDA_RANGE = (0.0, 1.5)
Q_MAX = 25.0  # largest load group q/(E R) computed (3000 N/m on 5 kPa tissue under a 30 mm pad is 20)
# Extra training runs where the grid is too coarse for the fit: thin tissue under a soft cover
# (h/R < 0.25, Lambda > 0.1), where the load curves end at a surface instability or wrap-around
# within a short range of (H, Lambda). Added to the default (full) grid only.
CORNER_TRAIN = tuple((H, L) for H in (0.16, 0.25) for L in (0.1, 0.27, 0.5, 0.9)) + tuple((H, L) for H in (0.125, 0.2) for L in (0.27, 0.9))
BOTTOM_FRACTION_RUNS = 0.4  # the FE runs go on to 0.4 h; the fit and the model stop at 0.35 h (fit.BOTTOM_FRACTION)
# A rigid pad's contact edge is resolved to about a surface node (the half-width of a small
# contact is off by up to ~4 % at 24 elements across R, benchmarks/bench_pressure.py): rigid-pad
# runs are computed twice, on a fine mesh of the centre (elements R/80, up to b = SWITCH_WIDTH R)
# and on the standard mesh (beyond), and their steps are joined at b = SWITCH_WIDTH R.
SWITCH_WIDTH = 0.4


@dataclass(frozen=True, slots=True, kw_only=True)
class CaseDesign:
    """Which FE runs to make.

    Parameters
    ----------
    grid_H, grid_Lambda : training grid values
    n_heldout : random held-out runs (log-uniform H; Lambda 0 with probability 1/4, else
        log-uniform in [0.01, 1.5])
    seed : random seed of the held-out points
    n_contact : mesh elements across the pad's width (see FEMesh)
    heldout_points : extra held-out runs at given (H, Lambda) (to cover every region of the box)
    extra_train_points : extra training runs at given (H, Lambda); None: CORNER_TRAIN if the
        grid is the default full grid, else none
    """

    grid_H: tuple[float, ...] = GRID_H
    grid_Lambda: tuple[float, ...] = GRID_LAMBDA
    n_heldout: int = 10
    seed: int = 0
    n_contact: int = 24
    heldout_points: tuple[tuple[float, float], ...] = ()
    extra_train_points: tuple[tuple[float, float], ...] | None = None

    def __post_init__(self) -> None:
        for H in self.grid_H:
            check_range("grid_H", H, H_RANGE[0] * 0.999, H_RANGE[1] * 1.001)
        for L in self.grid_Lambda:
            check_range("grid_Lambda", L, LAMBDA_RANGE[0], LAMBDA_RANGE[1])
        check_range("n_heldout", self.n_heldout, 0, 1000)
        check_range("n_contact", self.n_contact, 4, 400)
        for H, L in self.heldout_points:
            check_range("heldout_points.H", H, H_RANGE[0], H_RANGE[1])
            check_range("heldout_points.Lambda", L, LAMBDA_RANGE[0], LAMBDA_RANGE[1])
        for H, L in self.extra_train_points or ():
            check_range("extra_train_points.H", H, H_RANGE[0], H_RANGE[1])
            check_range("extra_train_points.Lambda", L, LAMBDA_RANGE[0], LAMBDA_RANGE[1])

    def train_extra(self) -> tuple[tuple[float, float], ...]:
        if self.extra_train_points is not None:
            return self.extra_train_points
        full = tuple(self.grid_H) == GRID_H and tuple(self.grid_Lambda) == GRID_LAMBDA
        return CORNER_TRAIN if full else ()

    def points(self) -> list[tuple[str, float, float]]:
        """(split, H, Lambda) of every run."""
        pts = [("train", float(H), float(L)) for H in self.grid_H for L in self.grid_Lambda]
        pts.extend(("train", float(H), float(L)) for H, L in self.train_extra())
        rng = np.random.default_rng(self.seed)
        for _ in range(self.n_heldout):
            H = float(np.exp(rng.uniform(math.log(H_RANGE[0]), math.log(H_RANGE[1]))))
            L = 0.0 if rng.uniform() < 0.25 else float(np.exp(rng.uniform(math.log(0.01), math.log(LAMBDA_RANGE[1]))))
            pts.append(("heldout", H, L))
        pts.extend(("heldout", float(H), float(L)) for H, L in self.heldout_points)
        return pts


def case_problem(H: float, Lambda: float) -> FEContactProblem:
    """The FE problem of one design point at the reference scale."""
    R, E = REF_RADIUS_M, REF_MODULUS_PA
    if Lambda == 0.0:
        return FEContactProblem(pad_radius_m=R, tissue_modulus_Pa=E, tissue_thickness_m=H * R, tissue_poisson=TISSUE_POISSON)
    tc = REF_COVER_FRACTION * R
    return FEContactProblem(
        pad_radius_m=R,
        tissue_modulus_Pa=E,
        tissue_thickness_m=H * R,
        cover_thickness_m=tc,
        cover_modulus_Pa=E * tc / (Lambda * R),
        tissue_poisson=TISSUE_POISSON,
    )


_COLUMNS = (
    ("case_id", pa.int32(), "1", "FE run index"),
    ("split", pa.string(), "1", "train (grid) or heldout (random)"),
    ("H", pa.float64(), "1", "tissue thickness / pad radius"),
    ("Lambda", pa.float64(), "1", "E_t t_c / (E_c R): cover compliance group"),
    ("step", pa.int32(), "1", "load step index"),
    ("Q", pa.float64(), "1", "q / (E_t R): load group"),
    ("peak_over_E", pa.float64(), "1", "peak pressure / E_t"),
    ("mean_over_E", pa.float64(), "1", "mean pressure q/(2b) / E_t"),
    ("b_over_R", pa.float64(), "1", "contact half-width / R"),
    ("indent_over_R", pa.float64(), "1", "tissue surface indentation at the centre / R"),
    ("indent_over_h", pa.float64(), "1", "tissue surface indentation at the centre / h"),
    ("cover_strain", pa.float64(), "1", "largest cover compression / t_c (0 without cover)"),
    ("pad_radius_m", pa.float64(), "m", "pad outer radius of the run"),
    ("tissue_modulus_Pa", pa.float64(), "Pa", "tissue small-strain Young's modulus of the run"),
    ("tissue_thickness_m", pa.float64(), "m", "tissue thickness of the run"),
    ("cover_thickness_m", pa.float64(), "m", "cover thickness of the run"),
    ("cover_modulus_Pa", pa.float64(), "Pa", "cover modulus of the run"),
    ("force_per_length_N_per_m", pa.float64(), "N/m", "contact force per unit length"),
    ("peak_Pa", pa.float64(), "Pa", "peak contact pressure"),
    ("half_width_m", pa.float64(), "m", "contact half-width"),
    ("force_balance", pa.float64(), "1", "|contact force - bone reaction| / contact force"),
    ("min_J", pa.float64(), "1", "smallest volume ratio J of the tissue (quadrature points)"),
    ("max_compressive_strain", pa.float64(), "1", "1 - smallest principal stretch of the tissue"),
    ("mesh", pa.string(), "1", "FE mesh of the step: standard, or centre (fine centre mesh of a rigid pad, b < SWITCH_WIDTH R)"),
)


def case_loading(problem: FEContactProblem, **kw) -> FELoading:
    """Load stepping of the case runs (up to Q_MAX, 0.4 h, 0.9 R or a surface instability)."""
    return FELoading(max_force_N_per_m=Q_MAX * problem.tissue_modulus_Pa * problem.pad_radius_m, bottom_fraction=BOTTOM_FRACTION_RUNS, **kw)


def _run_case(case_id: int, split: str, H: float, L: float, n_contact: int):
    pr = case_problem(H, L)
    E, R, h = pr.tissue_modulus_Pa, pr.pad_radius_m, pr.tissue_thickness_m
    res = solve_contact(pr, FEMesh(n_contact=n_contact), case_loading(pr))
    steps = [(s, "standard") for s in res.steps]
    wall = res.wall_time_s
    if L == 0.0:  # rigid pad: small contacts from a fine centre mesh (see SWITCH_WIDTH)
        n_fine = max(4, round(40 * n_contact / 24))
        fine = solve_contact(pr, FEMesh(n_contact=n_fine, x_fine_m=(SWITCH_WIDTH + 0.1) * R), case_loading(pr, wrap_fraction=SWITCH_WIDTH + 0.05))
        wall += fine.wall_time_s
        steps = [(s, "centre") for s in fine.steps if s.half_width_m < SWITCH_WIDTH * R]
        q_end = steps[-1][0].force_per_length_N_per_m if steps else 0.0
        steps += [(s, "standard") for s in res.steps if s.half_width_m >= SWITCH_WIDTH * R and s.force_per_length_N_per_m > q_end]
    rows = []
    for k, (s, mesh_name) in enumerate(steps):
        if s.force_per_length_N_per_m <= 0.0:
            continue
        rows.append(
            dict(
                case_id=case_id, split=split, H=H, Lambda=L, step=k,
                Q=s.force_per_length_N_per_m / (E * R),
                peak_over_E=s.peak_Pa / E, mean_over_E=s.mean_Pa / E, b_over_R=s.half_width_m / R,
                indent_over_R=s.indentation_m / R, indent_over_h=s.indentation_m / h,
                cover_strain=(s.cover_compression_m / pr.cover_thickness_m) if pr.cover_thickness_m > 0 else 0.0,
                pad_radius_m=R, tissue_modulus_Pa=E, tissue_thickness_m=h,
                cover_thickness_m=pr.cover_thickness_m, cover_modulus_Pa=pr.cover_modulus_Pa,
                force_per_length_N_per_m=s.force_per_length_N_per_m, peak_Pa=s.peak_Pa,
                half_width_m=s.half_width_m, force_balance=s.force_balance,
                min_J=s.min_J, max_compressive_strain=1.0 - s.min_stretch, mesh=mesh_name,
            )
        )
    joined = [s for s, _ in steps]
    wrap_q = _onset(joined, lambda st: st.half_width_m, FELoading().wrap_fraction * R)
    bottom_q = _onset(joined, lambda st: st.indentation_m, FELoading().bottom_fraction * h)

    def group(q):
        return q / (E * R) if math.isfinite(q) else None

    meta = dict(
        case_id=case_id, split=split, H=H, Lambda=L, status=res.status.value, message=res.message,
        n_steps=len(steps), n_dofs=int(res.n_dofs), wall_time_s=round(wall, 3),
        Q_wrap=group(wrap_q), Q_bottom=group(bottom_q), Q_unstable=group(res.unstable_force_N_per_m),
        Q_last=(joined[-1].force_per_length_N_per_m / (E * R)) if joined else None,
    )
    return rows, meta


@dataclass(frozen=True, slots=True)
class CasesResult:
    success: bool
    message: str
    cases_path: Path
    csv_path: Path
    manifest_path: Path
    n_cases: int
    n_rows: int
    wall_time_s: float


def generate_cases(out_dir: str | os.PathLike, design: CaseDesign = CaseDesign(), progress=None) -> CasesResult:
    """Run every FE case of ``design`` and write the case table (see the module docstring)."""
    t0 = time.perf_counter()
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise InputError("out", str(out), "must be a folder (or not exist yet)")
    parent = out.resolve().parent
    if not parent.is_dir():
        raise InputError("out", str(out), "its parent folder must exist")
    rows: list[dict] = []
    metas: list[dict] = []
    pts = design.points()
    for i, (split, H, L) in enumerate(pts):
        r, m = _run_case(i, split, H, L, design.n_contact)
        rows.extend(r)
        metas.append(m)
        if progress is not None:
            progress(i + 1, len(pts), m)
    table = pa.table({name: pa.array([row[name] for row in rows], type=t) for name, t, _, _ in _COLUMNS})
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-", dir=parent))
    try:
        pq.write_table(table, tmp / CASES_FILE)
        pacsv.write_csv(table, tmp / CSV_FILE)
        manifest = dict(
            generator="transfer_planner.pressure.cases",
            package_version=__version__,
            created_utc=datetime.now(timezone.utc).isoformat(timespec="seconds"),
            design=asdict(design),
            reference=dict(pad_radius_m=REF_RADIUS_M, tissue_modulus_Pa=REF_MODULUS_PA, cover_fraction=REF_COVER_FRACTION,
                           tissue_poisson=TISSUE_POISSON, Q_max=Q_MAX),
            loading=asdict(case_loading(case_problem(1.0, 0.0))) | dict(rigid_pad_centre_mesh=dict(switch_width=SWITCH_WIDTH, n_contact=round(40 * design.n_contact / 24), x_fine_over_R=SWITCH_WIDTH + 0.1)),
            columns=[dict(name=n, unit=u, description=d) for n, _, u, d in _COLUMNS],
            cases=metas,
            n_rows=table.num_rows,
            wall_time_s=round(time.perf_counter() - t0, 2),
            sha256_cases_parquet=file_sha256(tmp / CASES_FILE),
        )
        (tmp / MANIFEST_FILE).write_text(json.dumps(manifest, indent=1, default=str))
        umask = os.umask(0)
        os.umask(umask)
        tmp.chmod(0o777 & ~umask)
        for name in (CASES_FILE, CSV_FILE, MANIFEST_FILE):
            (tmp / name).chmod(0o666 & ~umask)
        if not out.exists():
            os.replace(tmp, out)
        else:
            if (out / MANIFEST_FILE).exists():
                (out / MANIFEST_FILE).unlink()
            for name in (CASES_FILE, CSV_FILE, MANIFEST_FILE):
                os.replace(tmp / name, out / name)
            tmp.rmdir()
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    n_bad = sum(m["status"] == "not_converged" for m in metas)
    return CasesResult(
        success=n_bad == 0,
        message=f"{len(metas)} FE runs, {table.num_rows} load steps" + (f", {n_bad} not converged" if n_bad else ""),
        cases_path=out / CASES_FILE,
        csv_path=out / CSV_FILE,
        manifest_path=out / MANIFEST_FILE,
        n_cases=len(metas),
        n_rows=table.num_rows,
        wall_time_s=time.perf_counter() - t0,
    )
