"""Reductions of a finished batch run, read back chunk by chunk (memory bounded by one chunk).

``reduce_run`` gives, per patient, the number of combinations and of feasible ones, the best
feasible placement (lowest peak back pressure; ties: lowest row) with its values, the constraint
that fails most often over the grid (``most_often_failing``), the constraint closest to its limit
at the best row (``binding_at_best``: smallest margin relative to its limit), whether the best row
lies on an end of a gridded axis (``grid_edges``: the optimum may lie beyond the grid) or outside
the surrogate's training domain (``outside_domain_at_best``: the network extrapolates there); and,
for the first ``heatmap_patients`` patients, per ``(back contact, thigh contact)`` cell: the lowest
peak back pressure over the other axes (all rows and feasible rows) and how often each named
constraint fails. With a robot pass, feasibility includes its constraints.
"""

from __future__ import annotations

import csv
import io
from dataclasses import dataclass

import numpy as np

from transfer_planner.batch.evaluate import AXIS_COLUMNS, CONSTRAINTS, flag_column
from transfer_planner.batch.robot_pass import ROBOT_CONSTRAINTS
from transfer_planner.batch.store import BatchStore

__all__ = ["RunSummary", "reduce_run", "summary_csv"]

BEST_COLUMNS = (*AXIS_COLUMNS, "peak_back_kPa", "peak_thigh_kPa", "friction_util_back", "friction_util_thigh", "N_back_N", "N_thigh_N",
                "M_hip_Nm", "hip_strength_util")


@dataclass(frozen=True, slots=True)
class RunSummary:
    """Per-patient results (arrays of length n_patients) and per-cell heatmap data."""

    constraints: tuple[str, ...]
    n_rows: np.ndarray
    n_feasible: np.ndarray
    best_row: np.ndarray
    """-1 where the patient has no feasible placement."""
    best: dict
    """Column name → values at ``best_row`` (NaN where none)."""
    fail_counts: np.ndarray
    """(n_patients, n_constraints) rows failing each constraint."""
    heatmaps: dict
    """patient index → {"min_all", "min_feasible": (n_back, n_thigh) kPa, "fails": (n_constraints, n_back, n_thigh)}."""

    @property
    def feasible_fraction(self) -> np.ndarray:
        return self.n_feasible / np.maximum(self.n_rows, 1)

    def most_often_failing(self, p: int) -> str:
        """The constraint failing on most rows of patient ``p`` over the grid ('' if none fails)."""
        counts = self.fail_counts[p]
        return self.constraints[int(np.argmax(counts))] if counts.max() > 0 else ""

    def binding_at_best(self, p: int, scenario: dict) -> tuple[str, float]:
        """The constraint with the smallest relative margin at patient ``p``'s best row and that
        margin (margin / limit; margin in the limit's unit where the limit is 0); ``("", nan)``
        without a feasible row. Robot constraints: ``robot/joint_load`` (1 − torque utilization)."""
        if self.best_row[p] < 0:
            return "", float("nan")
        from transfer_planner.batch.evaluate import constraint_limits, constraint_margins

        values = {c: self.best[c][p] for c in self.best}
        margins = list(constraint_margins(scenario, values))
        limits = list(constraint_limits(scenario))
        names = list(CONSTRAINTS)
        if "torque_util_max" in values:
            names.append("robot/joint_load")
            margins.append(1.0 - values["torque_util_max"])
            limits.append(1.0)
        relative = [float(m / lim) if lim > 0 else float(m) for m, lim in zip(margins, limits)]
        j = int(np.argmin(relative))
        return names[j], relative[j]


def reduce_run(store: BatchStore, *, heatmap_patients: int = 4) -> RunSummary:
    import pyarrow.parquet as pq

    d = store.description
    P = len(d.patients)
    with_robot = d.robot
    constraints = CONSTRAINTS + (ROBOT_CONSTRAINTS if with_robot else ())
    n_rows = np.zeros(P, dtype=np.int64)
    n_feas = np.zeros(P, dtype=np.int64)
    fails = np.zeros((P, len(constraints)), dtype=np.int64)
    best_key = np.full(P, np.inf)
    best_row = np.full(P, -1, dtype=np.int64)
    best = {c: np.full(P, np.nan) for c in BEST_COLUMNS + (("torque_util_max",) if with_robot else ())}
    nb, nt = d.axis("back").n, d.axis("thigh").n
    maps = {p: {"min_all": np.full(nb * nt, np.inf), "min_feasible": np.full(nb * nt, np.inf),
                "fails": np.zeros((len(constraints), nb * nt), dtype=np.int64)} for p in range(min(P, heatmap_patients))}
    human_files = store.chunk_files("human")
    robot_files = store.chunk_files("robot") if with_robot else [None] * len(human_files)
    cols = ["row", "patient", *BEST_COLUMNS, *(flag_column(c) for c in CONSTRAINTS), "feasible"]
    for hf, rf in zip(human_files, robot_files):
        t = pq.read_table(hf, columns=cols)
        c = {name: t.column(name).to_numpy() for name in cols}
        ok = [c[flag_column(n)] for n in CONSTRAINTS]
        feasible = c["feasible"].copy()
        if rf is not None:
            r = pq.read_table(rf, columns=["row", "torque_util_max", *(f"ok:{n}" for n in ROBOT_CONSTRAINTS), "robot_feasible"])
            if not np.array_equal(r.column("row").to_numpy(), c["row"]):
                raise RuntimeError(f"{rf}: rows differ from {hf}")
            ok += [r.column(f"ok:{n}").to_numpy() for n in ROBOT_CONSTRAINTS]
            feasible &= r.column("robot_feasible").to_numpy()
            c["torque_util_max"] = r.column("torque_util_max").to_numpy()
        patient = c["patient"].astype(np.int64)
        # rows are in flat order (patient slowest): one contiguous segment per patient
        starts = np.flatnonzero(np.r_[True, patient[1:] != patient[:-1]])
        ends = np.r_[starts[1:], patient.size]
        seg = patient[starts]
        n_rows[seg] += ends - starts
        n_feas[seg] += np.add.reduceat(feasible, starts, dtype=np.int64)
        for j, flag in enumerate(ok):
            fails[seg, j] += (ends - starts) - np.add.reduceat(flag, starts, dtype=np.int64)
        peak = c["peak_back_kPa"].astype(np.float64)
        key = np.where(feasible, peak, np.inf)
        for a, b, p in zip(starts, ends, seg):
            i = a + int(np.argmin(key[a:b]))  # the first minimum: the lowest row among equal peaks
            if np.isfinite(key[i]) and (key[i], c["row"][i]) < (best_key[p], best_row[p] if best_row[p] >= 0 else np.iinfo(np.int64).max):
                best_key[p], best_row[p] = key[i], c["row"][i]
                for name in best:
                    best[name][p] = c[name][i]
            if p in maps:
                m = maps[int(p)]
                cell = c["row"][a:b] % (nb * nt)  # the two contact axes are the innermost: (back, thigh) cell
                np.minimum.at(m["min_all"], cell, peak[a:b])
                np.minimum.at(m["min_feasible"], cell, key[a:b])
                for j, flag in enumerate(ok):
                    m["fails"][j] += np.bincount(cell[~flag[a:b]], minlength=nb * nt)
    heatmaps = {p: {"min_all": m["min_all"].reshape(nb, nt), "min_feasible": m["min_feasible"].reshape(nb, nt),
                    "fails": m["fails"].reshape(len(constraints), nb, nt)} for p, m in maps.items()}
    return RunSummary(constraints, n_rows, n_feas, best_row, best, fails, heatmaps)


def grid_edges(description, row: int) -> list[str]:
    """Gridded axes at whose end the row lies (``d_b_max``, ``hip_min``...): the optimum may lie
    beyond the grid there. Empty for ``row < 0``."""
    if row < 0:
        return []
    import numpy as np

    idx = np.unravel_index(row, description.shape)[1:]
    out = []
    for axis, i in zip(description.axes, idx):
        if axis.n > 1 and i in (0, axis.n - 1):
            out.append(f"{axis.name}_{'min' if i == 0 else 'max'}")
    return out


DOMAIN_SLACK = 1e-5
"""Relative slack of the training-domain test at the best row: the recorded domain is the
extreme of the training samples (a bound of the sampled range to 3e-7 rad), as in
``description.domain_violations``."""


def outside_domain_at_best(description, p: int, best_values: dict) -> list[str]:
    """Features of patient ``p``'s best row outside the surrogate's training domain (names, e.g.
    ``theta_h_rad``); empty when inside, without a best row, or when the closure is not the surrogate."""
    if not np.isfinite(best_values.get("peak_back_kPa", np.nan)):
        return []
    from transfer_planner.batch.description import scenario_for_patient
    from transfer_planner.batch.evaluate import _base_case, _scenario
    from transfer_planner.case import prepare_human
    from transfer_planner.human.closures import LoadQuery
    from transfer_planner.human.posture import posture_to_q
    from transfer_planner.surrogate import SurrogateClosure

    closure = _base_case(description).closure  # not the patient's whole context: populations may exceed its cache
    if not isinstance(closure, SurrogateClosure) or not closure.weights.domain:
        return []
    human = prepare_human(scenario_for_patient(_scenario(description), description.patients[p]))
    q = posture_to_q(*np.radians([best_values[c] for c in ("trunk_deg", "hip_deg", "knee_deg", "neck_deg")]))
    zeros = np.zeros(6)
    query = LoadQuery(q=q, qd=zeros, qdd=zeros, d_b=float(best_values["d_back_m"]), d_t=float(best_values["d_thigh_m"]),
                      mu=float(best_values["mu"]))
    out = []
    for v in closure.domain_violations(human, query):
        slack = DOMAIN_SLACK * max(1.0, abs(v.low), abs(v.high))
        if v.value < v.low - slack or v.value > v.high + slack:
            out.append(v.feature)
    return out


def summary_csv(store: BatchStore, summary: RunSummary) -> str:
    """The summary table (one row per patient) as CSV text."""
    d = store.description
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    value_cols = list(summary.best)
    w.writerow(["patient_id", "sex", "height_m", "mass_kg", "bmi", "age_group", "n_combinations", "n_feasible",
                "feasible_fraction", "best_row", *value_cols, "most_often_failing_constraint", "binding_constraint_at_best",
                "binding_relative_margin_at_best", "best_at_grid_edge", "best_outside_training_domain"])
    for p, patient in enumerate(d.patients):
        binding, margin = summary.binding_at_best(p, d.scenario)
        w.writerow([
            patient.patient_id, patient.sex, f"{patient.height_m:.4f}", f"{patient.mass_kg:.3f}", f"{patient.bmi:.3f}", patient.age_group,
            int(summary.n_rows[p]), int(summary.n_feasible[p]), f"{summary.feasible_fraction[p]:.6f}", int(summary.best_row[p]),
            *("" if not np.isfinite(summary.best[c][p]) else f"{summary.best[c][p]:.6g}" for c in value_cols),
            summary.most_often_failing(p), binding, "" if not np.isfinite(margin) else f"{margin:.6g}",
            ";".join(grid_edges(d, int(summary.best_row[p]))),
            ";".join(outside_domain_at_best(d, p, {c: summary.best[c][p] for c in summary.best})),
        ])
    return buf.getvalue()
