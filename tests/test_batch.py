"""Batch evaluation: equal to the per-sample evaluation, chunking-invariant, resumable, robot pass.

Per-sample reference: ``forces.evaluate_forces`` on a scenario holding that row's patient,
posture, contacts and friction — the package's one-placement evaluation, with the float64
network evaluated unfolded by ``SurrogateClosure``. Tolerances:

* batch in float64: the network differs from the reference only by re-association (scalers and
  the patient's features folded into the first layer): 1e-9 relative on every value (~1e-13 seen);
* batch in float32 (the default): the network output is within the first-order float32 rounding
  bound of ``test_batch_network.first_order_bound`` (derived, per row); every load is affine in the
  squeeze, so the bound carries to each load exactly through the family's direction, and from the
  loads to pressure (monotone in N: evaluated at N ± ΔN), friction utilization and hip activation;
  float32 storage adds one rounding of each stored value;
* flags: identical to the reference's named checks, except where a margin lies within its own
  tolerance of the limit (counted; none in this grid).
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

sys.path.insert(0, str(Path(__file__).parent))
from test_batch_network import U32, first_order_bound  # noqa: E402

from transfer_planner.batch import describe, evaluate_rows, parse_grid, run_batch, virtual_population  # noqa: E402
from transfer_planner.batch.description import scenario_for_patient  # noqa: E402
from transfer_planner.batch.evaluate import CONSTRAINTS, flag_column  # noqa: E402
from transfer_planner.batch.population import Patient  # noqa: E402
from transfer_planner.batch.pressure_table import REL_TOL  # noqa: E402
from transfer_planner.batch.store import BatchStore  # noqa: E402
from transfer_planner.case import prepare_case  # noqa: E402
from transfer_planner.conventions import G  # noqa: E402
from transfer_planner.errors import InputError  # noqa: E402
from transfer_planner.forces import CheckStatus, evaluate_forces  # noqa: E402
from transfer_planner.human.hip import hip_strength_Nm  # noqa: E402
from transfer_planner.human.mechanics import load_family  # noqa: E402
from transfer_planner.human.posture import posture_to_q  # noqa: E402
from transfer_planner.scenario import Scenario  # noqa: E402
from transfer_planner.surrogate.evaluate import folded_layers  # noqa: E402
from transfer_planner.surrogate.features import subject_features  # noqa: E402

GRID = ["trunk=20:40:2", "hip=60:105:3", "mu=0.3:0.8:2", "d_b=0.2:0.4:3", "d_t=0.12:0.3:3"]
PATIENTS = (Patient("a", "male", 1.78, 82.0, "young"), Patient("b", "female", 1.60, 71.0, "senior"))


def _scenario() -> Scenario:
    return Scenario.from_mapping({"robot": None})


def _reference(desc, row: dict):
    """``evaluate_forces`` for one row of a batch run."""
    s = scenario_for_patient(desc.scenario_object(), desc.patients[int(row["patient"])]).to_dict()
    s["forces"]["posture_deg"] = {"alpha": float(row["trunk_deg"]), "theta_h": float(row["hip_deg"]),
                                  "theta_k": float(row["knee_deg"]), "theta_n": float(row["neck_deg"])}
    s["forces"]["contacts_m"] = {"d_back": float(row["d_back_m"]), "d_thigh": float(row["d_thigh_m"])}
    s["friction"]["mu"] = float(row["mu"])
    case = prepare_case(Scenario.from_mapping(s))
    return case, evaluate_forces(case)


@pytest.fixture(scope="module")
def runs():
    out = {}
    for dtype in ("float64", "float32"):
        d = describe(_scenario(), parse_grid(GRID), PATIENTS, dtype=dtype, block_size=64, chunk_size=128)
        out[dtype] = (d, evaluate_rows(d, 0, d.n_rows))
    return out


def _rows(cols, i):
    return {k: v[i] for k, v in cols.items()}


def test_rows_decode_to_the_grid_in_flat_c_order(runs):
    from transfer_planner.batch.evaluate import AXIS_COLUMNS
    from transfer_planner.batch.grid import SLOTS

    d, cols = runs["float32"]
    idx = np.unravel_index(np.arange(d.n_rows), d.shape)
    assert np.array_equal(cols["row"], np.arange(d.n_rows)) and np.array_equal(cols["patient"], idx[0])
    for col, slot, i in zip(AXIS_COLUMNS, SLOTS, idx[1:]):
        assert np.array_equal(cols[col], d.axis(slot).values()[i]), col  # d_b, d_t in m here (not *_frac)
    assert cols["d_thigh_m"][1] != cols["d_thigh_m"][0] and cols["d_back_m"][1] == cols["d_back_m"][0]  # thigh fastest


def test_batch_float64_equals_per_sample_forces(runs):
    d, cols = runs["float64"]
    assert d.n_rows == 2 * 2 * 3 * 2 * 3 * 3
    for i in range(0, d.n_rows, 3):  # every third row: 72 reference evaluations
        row = _rows(cols, i)
        case, ref = _reference(d, row)
        L = ref.loads
        for name, want in (("N_back_N", L.N_back), ("f_back_N", L.f_back), ("N_thigh_N", L.N_thigh), ("f_thigh_N", L.f_thigh),
                           ("M_hip_Nm", L.M_hip), ("peak_back_kPa", ref.back.pressure.peak_kPa), ("peak_thigh_kPa", ref.thigh.pressure.peak_kPa),
                           ("friction_util_back", ref.back.friction_utilization), ("friction_util_thigh", ref.thigh.friction_utilization),
                           ("hip_activation", ref.hip_activation)):
            rel = REL_TOL if name.startswith("peak_") and getattr(case.pressure, "kind", "") != "hertz" else 1e-9
            assert row[name] == pytest.approx(float(want), rel=rel, abs=1e-9), name
        status = {c.name: c.status is CheckStatus.OK for c in ref.checks}
        assert tuple(status) == CONSTRAINTS  # same names, same order as forces
        for name in CONSTRAINTS:
            assert bool(row[flag_column(name)]) == status[name], name
        assert bool(row["feasible"]) == all(status.values())


def test_batch_run_path_equals_per_sample_forces():
    """Contact planes of >= RUN_MIN rows take the per-posture-run path of the evaluator: same answers."""
    from transfer_planner.batch.evaluate import RUN_MIN

    d = describe(_scenario(), parse_grid(["d_b=0.15:0.45:32", "d_t=0.1:0.35:32", "hip=65:95:2", "mu=0.4:0.6:2"]), PATIENTS[:1],
                 dtype="float64", block_size=512, chunk_size=4096)
    assert d.axis("back").n * d.axis("thigh").n >= RUN_MIN
    cols = evaluate_rows(d, 0, d.n_rows)
    for i in np.linspace(0, d.n_rows - 1, 25).astype(int):
        row = _rows(cols, i)
        case, ref = _reference(d, row)
        for name, want in (("N_back_N", ref.loads.N_back), ("f_thigh_N", ref.loads.f_thigh), ("M_hip_Nm", ref.loads.M_hip),
                           ("peak_back_kPa", ref.back.pressure.peak_kPa), ("hip_activation", ref.hip_activation),
                           ("friction_util_thigh", ref.thigh.friction_utilization)):
            rel = REL_TOL if name.startswith("peak_") and getattr(case.pressure, "kind", "") != "hertz" else 1e-9
            assert row[name] == pytest.approx(float(want), rel=rel, abs=1e-9), name
        assert bool(row["feasible"]) == ref.success


def test_patient_case_equals_prepare_case():
    from transfer_planner.batch.evaluate import patient_case

    d = describe(_scenario(), parse_grid(GRID), PATIENTS)
    for p, patient in enumerate(PATIENTS):
        mine, ref = patient_case(d, p), prepare_case(scenario_for_patient(_scenario(), patient))
        for field in ("scenario", "human", "pressure", "contact_bounds_m", "placement"):
            assert getattr(mine, field) == getattr(ref, field), field
        assert type(mine.closure) is type(ref.closure) and mine.closure.weights.arrays_sha256() == ref.closure.weights.arrays_sha256()


def test_band_columns_when_the_pressure_model_has_a_band(monkeypatch):
    """A pressure model with ``band(region, N, L)`` (the layered model's form) adds low/high columns
    that bracket the nominal peak; here a stand-in: Hertz with the modulus scaled by 0.7 and 1.3."""
    import dataclasses

    import transfer_planner.batch.evaluate as ev
    from transfer_planner.case import PressureModel
    from transfer_planner.pressure.hertz import PressureRegion, line_contact_pressure

    @dataclasses.dataclass(frozen=True)
    class Banded:
        base: PressureModel

        def evaluate(self, region, N, L):
            return self.base.evaluate(region, N, L)

        def band(self, region, N, L):
            r = self.base.region(region)
            lo, hi = (line_contact_pressure(N, L, PressureRegion(cover_radius_m=r.cover_radius_m, effective_modulus_Pa=f * r.effective_modulus_Pa))
                      for f in (0.7, 1.3))
            return type("Band", (), {"peak_low_Pa": lo.peak_Pa, "peak_high_Pa": hi.peak_Pa})()

    real = ev.patient_case
    monkeypatch.setattr(ev, "patient_case", lambda d, p: dataclasses.replace(real(d, p), pressure=Banded(real(d, p).pressure)))
    ev._context.cache_clear()
    try:
        hertz = Scenario.from_mapping({"robot": None, "pressure": {"model": "hertz"}})
        with pytest.raises(InputError, match="has no band"):
            describe(hertz, band=True)
        d = describe(hertz, parse_grid(["d_b=0.2:0.4:3", "d_t=0.12:0.3:3"]), PATIENTS[:1], block_size=16, chunk_size=16)
        d = dataclasses.replace(d, band=True)  # the stand-in has the band that describe() cannot see
        cols = evaluate_rows(d, 0, d.n_rows)
    finally:
        ev._context.cache_clear()
    for region in ("back", "thigh"):
        lo, nom, hi = (cols[f"peak_{region}_kPa{suffix}"] for suffix in ("_low", "", "_high"))
        assert np.all(lo < nom) and np.all(nom < hi)
        assert np.allclose(hi / lo, np.sqrt(1.3 / 0.7), rtol=1e-6)  # Hertz peak ~ sqrt(E*)


def test_band_columns_of_the_layered_default_bracket_the_nominal():
    if _scenario().pressure.model == "hertz":
        pytest.skip("the default pressure model is Hertz here (no band)")
    d = describe(_scenario(), parse_grid(["d_b=0.2:0.4:3", "d_t=0.12:0.3:3"]), PATIENTS[:1], block_size=16, chunk_size=16, band=True)
    assert "peak_back_kPa_low" not in evaluate_rows(describe(_scenario(), parse_grid(["d_b=0.2:0.4:3"]), PATIENTS[:1]), 0, 3)
    cols = evaluate_rows(d, 0, d.n_rows)
    for region in ("back", "thigh"):
        lo, nom, hi = (cols[f"peak_{region}_kPa{suffix}"] for suffix in ("_low", "", "_high"))
        ok = np.isfinite(hi)
        assert np.all(lo <= nom) and np.all(nom[ok] <= hi[ok]) and ok.any()


def _network_bound(desc, p: int, rows: dict, idx) -> np.ndarray:
    """First-order float32 bound of the folded network's output for the rows ``idx`` of patient ``p``."""
    case = prepare_case(scenario_for_patient(desc.scenario_object(), desc.patients[p]))
    w, h = case.closure.weights, case.human
    layers = folded_layers(w)
    W0, b0 = layers[0]
    person = subject_features(h.sex, h.height_m, h.mass_kg, h.age_group)
    layers[0] = (W0[:, 6:], b0 + W0[:, :6] @ person)
    X = np.stack([np.radians(rows["trunk_deg"][idx]), np.radians(rows["hip_deg"][idx]), np.radians(rows["knee_deg"][idx]),
                  np.radians(rows["neck_deg"][idx]), rows["d_back_m"][idx], rows["d_thigh_m"][idx], rows["mu"][idx]])
    X32 = X.astype(np.float32).astype(np.float64)
    return first_order_bound(layers, X32, U32 * np.abs(X)), w.output


def test_batch_float32_equals_per_sample_within_derived_bound(runs):
    d, cols = runs["float32"]
    d64, cols64 = runs["float64"]
    ambiguous = 0
    for p in range(len(PATIENTS)):
        idx = np.flatnonzero(cols["patient"] == p)[::2]
        dy, output = _network_bound(d, p, cols, idx)
        for j, i in enumerate(idx):
            row = _rows(cols, i)
            case, ref = _reference(d, row)
            h = case.human
            q = posture_to_q(*np.radians([row["trunk_deg"], row["hip_deg"], row["knee_deg"], row["neck_deg"]]))
            fam = load_family(h, q, np.zeros(6), np.zeros(6), row["d_back_m"], row["d_thigh_m"])
            ds = (h.total_mass_kg * G if output == "squeeze_bw" else 1.0 / abs(float(fam.direction.M_hip))) * (dy[j] + 1e-9 * (1 + abs(float(ref.loads.M_hip))))
            L, D = ref.loads, fam.direction
            tol = {}
            for name, want, dirn in (("N_back_N", L.N_back, D.N_back), ("f_back_N", L.f_back, D.f_back), ("N_thigh_N", L.N_thigh, D.N_thigh),
                                     ("f_thigh_N", L.f_thigh, D.f_thigh), ("M_hip_Nm", L.M_hip, D.M_hip)):
                tol[name] = abs(float(dirn)) * ds + 1e-9 * (1 + abs(want))
                assert abs(float(row[name]) - want) <= tol[name] + U32 * abs(want), (name, row[name], want, tol[name])
            for region, report in (("back", ref.back), ("thigh", ref.thigh)):
                N, dN = report.N_N, tol[f"N_{region}_N"]
                width = h.surfaces.back_width_m if region == "back" else h.surfaces.thigh_width_m
                p_lo, p_hi = (float(case.pressure.evaluate(region, N + s * dN, width).peak_kPa) for s in (-1, 1))
                want = float(report.pressure.peak_kPa)
                if np.isfinite(want) and np.isfinite(p_hi):
                    # monotone in N: the spread over N ± dN, plus the per-patient table's checked
                    # interpolation error (pressure_table.REL_TOL; not for Hertz, evaluated directly)
                    table = 0.0 if getattr(case.pressure, "kind", "") == "hertz" else REL_TOL * want
                    tol_p = max(abs(p_hi - want), abs(want - p_lo)) + 1e-9 * want + table
                    assert abs(float(row[f"peak_{region}_kPa"]) - want) <= tol_p + U32 * want
                elif np.isfinite(want):  # N + dN reaches the limit state: either answer is within tolerance
                    tol_p = np.inf
                else:  # past a limit state (bottomed out): both report it as unbounded
                    assert float(row[f"peak_{region}_kPa"]) == want
                    tol_p = 0.0
                tol[f"peak_{region}_kPa"] = tol_p
                mu = float(row["mu"])
                tol_u = (tol[f"f_{region}_N"] + report.friction_utilization * mu * dN) / (mu * (N - dN))
                assert abs(float(row[f"friction_util_{region}"]) - report.friction_utilization) <= tol_u + U32 * report.friction_utilization + 1e-9
                tol[f"friction_util_{region}"] = tol_u
            tol_a = tol["M_hip_Nm"] / min(hip_strength_Nm(h.sex, h.age_group, h.mass_kg, h.height_m)) + 1e-9
            assert abs(float(row["hip_activation"]) - ref.hip_activation) <= tol_a + U32 * abs(ref.hip_activation)
            tol["hip_strength_util"] = tol_a
            value_tol = {"contact/back/pressure": tol["peak_back_kPa"], "contact/thigh/pressure": tol["peak_thigh_kPa"],
                         "contact/back/friction": tol["friction_util_back"], "contact/thigh/friction": tol["friction_util_thigh"],
                         "contact/back/N_min": tol["N_back_N"], "contact/thigh/N_min": tol["N_thigh_N"], "human/hip/strength": tol_a}
            for c in ref.checks:
                if math.isfinite(c.margin) and abs(c.margin) <= value_tol[c.name] + 1e-6:
                    ambiguous += 1
                    continue
                assert bool(row[flag_column(c.name)]) == (c.status is CheckStatus.OK), c.name
    assert ambiguous == 0  # no margin of this grid lies within its tolerance: every flag was compared


def test_float32_and_float64_batches_agree_where_the_bound_says(runs):
    d32, c32 = runs["float32"]
    _, c64 = runs["float64"]
    # the two precisions are different computations of the same model: not bitwise equal, close
    assert not np.array_equal(c32["squeeze_N"].astype(np.float64), c64["squeeze_N"])
    assert np.allclose(c32["peak_back_kPa"], c64["peak_back_kPa"], rtol=1e-4)
    assert np.array_equal(c32["row"], c64["row"]) and np.array_equal(c32["d_back_m"], c64["d_back_m"])


def _table(store_path: Path, kind: str = "human") -> pa.Table:
    m = json.loads((store_path / "manifest.json").read_text())
    n = m["n_chunks"]
    assert sorted(m["chunks"][kind], key=int) == [str(k) for k in range(n)]
    files = [store_path / m["chunks"][kind][str(k)]["file"] for k in range(n)]
    assert len(list((store_path / kind).glob("*.parquet"))) == n  # no stray or duplicate chunk files
    return pa.concat_tables([pq.read_table(f) for f in files])


def _desc(chunk_size: int, **kw):
    pop = virtual_population(3, seed=2)
    grid = parse_grid(["d_b_frac=0.3:0.7:9", "d_t_frac=0.3:0.8:9", "hip=60:100:5"])
    return describe(_scenario(), grid, pop, block_size=64, chunk_size=chunk_size, **kw)


def test_chunked_and_unchunked_runs_give_identical_results(tmp_path):
    one = _desc(64 * 20)  # 1215 rows: a single chunk
    many = _desc(64 * 2)  # 10 chunks
    assert one.n_chunks == 1 and many.n_chunks == 10
    run_batch(one, tmp_path / "one", progress=False, figures=False)
    run_batch(many, tmp_path / "many", progress=False, figures=False, threads=2)
    a, b = _table(tmp_path / "one"), _table(tmp_path / "many")
    assert a.num_rows == b.num_rows == one.n_rows
    assert a.equals(b)  # bit-identical columns, every row once, in order
    assert (tmp_path / "one" / "summary.csv").read_bytes() == (tmp_path / "many" / "summary.csv").read_bytes()
    assert np.array_equal(a.column("row").to_numpy(), np.arange(one.n_rows))


def test_summary_best_placement_is_the_feasible_minimum(tmp_path):
    d = _desc(64 * 4)
    run_batch(d, tmp_path / "s", progress=False, figures=True)
    t = _table(tmp_path / "s")
    feas = t.column("feasible").to_numpy()
    peak = t.column("peak_back_kPa").to_numpy()
    pat = t.column("patient").to_numpy()
    lines = (tmp_path / "s" / "summary.csv").read_text().splitlines()
    header = lines[0].split(",")
    for p, line in enumerate(lines[1:]):
        row = dict(zip(header, line.split(",")))
        mine = (pat == p) & feas
        assert int(row["n_feasible"]) == mine.sum()
        assert float(row["feasible_fraction"]) == pytest.approx(mine.sum() / (pat == p).sum(), abs=1e-6)
        best = np.flatnonzero(mine)[np.argmin(peak[mine])]
        assert int(row["best_row"]) == best
        assert float(row["peak_back_kPa"]) == pytest.approx(peak[best], rel=1e-5)
        idx = np.unravel_index(best, d.shape)[1:]
        edges = {f"{a.name}_{'min' if i == 0 else 'max'}" for a, i in zip(d.axes, idx) if a.n > 1 and i in (0, a.n - 1)}
        assert set(filter(None, row["best_at_grid_edge"].split(";"))) == edges
    # heatmap data, re-derived from the table: lowest peak per (d_b, d_t) cell and failure counts
    from transfer_planner.batch.summary import reduce_run

    summary = reduce_run(BatchStore.check(tmp_path / "s", d))
    nb, nt = d.axis("back").n, d.axis("thigh").n
    rows = t.column("row").to_numpy()
    for p in range(len(d.patients)):
        mine = pat == p
        cell = (rows[mine] % (nb * nt))
        hm = summary.heatmaps[p]
        for k in range(nb * nt):
            at = cell == k
            assert hm["min_all"].flat[k] == peak[mine][at].min()
            f = feas[mine][at]
            assert hm["min_feasible"].flat[k] == (peak[mine][at][f].min() if f.any() else np.inf)
        for j, name in enumerate(CONSTRAINTS):
            fails = ~t.column(flag_column(name)).to_numpy()[mine]
            assert hm["fails"][j].sum() == fails.sum() == summary.fail_counts[p, j]
    figs = sorted(p.name for p in (tmp_path / "s" / "figures").iterdir())
    assert figs == ["heatmap_back_pressure_v0.png", "heatmap_back_pressure_v1.png", "heatmap_back_pressure_v2.png", "population.png"]


def test_robot_pass_matches_forces_robot_support(tmp_path):
    s = Scenario()  # with the shipped robot
    d = describe(s, parse_grid(["d_b=0.25:0.3:2", "d_t=0.2:0.25:2"]), None, block_size=2, chunk_size=2, dtype="float64", robot=True)
    from transfer_planner.batch.robot_pass import evaluate_robot_rows

    cols = evaluate_robot_rows(d, 0, d.n_rows)
    human = evaluate_rows(d, 0, d.n_rows)
    for i in (0, 2):  # first row of each block: cold IK start, as in forces
        _, ref = _reference(d, _rows(human, i) | {"patient": 0})
        assert cols["ik_status"][i] == "solved" == ref.robot.ik.status.value
        assert cols["torque_util_max"][i] == pytest.approx(ref.robot.joint_loads.max_utilization, rel=1e-9)
        assert cols["worst_joint"][i] == ref.robot.joint_loads.worst
        assert bool(cols["ok:robot/joint_load"][i]) == (ref.robot.joint_loads.max_utilization <= 1.0)
    assert np.all(cols["ik_status"] == "solved")


def test_pressure_table_matches_its_model_and_keeps_the_limit_state():
    """A stand-in with a layer-like law (peak ~ sqrt(N) growing faster near bottoming out at 500 N,
    inf beyond) and the scenario's own model: the table is within REL_TOL of the model at random
    forces, exact below N_MIN and above its top, inf exactly from the limit force on."""
    from transfer_planner.batch.pressure_table import N_MIN, build_table

    def model(N):
        N = np.asarray(N, dtype=float)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(N < 500.0, 2.0 * np.sqrt(np.maximum(N, 0.0)) / np.sqrt(1.0 - N / 520.0), np.inf)

    table = build_table(model, 1000.0)
    assert table.u is not None and table.limit_N == pytest.approx(500.0, rel=1e-8)
    N = np.random.default_rng(0).uniform(0.0, 1000.0, 50_000)
    got, want = table(N), model(N)
    fin = np.isfinite(want)
    assert np.array_equal(np.isfinite(got), fin)
    assert np.max(np.abs(got[fin] - want[fin]) / want[fin].clip(1e-12)) <= REL_TOL
    low = N < N_MIN
    assert np.array_equal(got[low], want[low])  # exact there
    case = prepare_case(_scenario())
    if getattr(case.pressure, "kind", "") != "hertz":
        w = case.human.surfaces.back_width_m
        real = build_table(lambda n: np.asarray(case.pressure.evaluate("back", n, w).peak_kPa, dtype=float), 3000.0)
        n = np.random.default_rng(1).uniform(0.0, 3000.0, 20_000)
        a, b = real(n), np.asarray(case.pressure.evaluate("back", n, w).peak_kPa, dtype=float)
        ok = np.isfinite(b)
        assert np.array_equal(np.isfinite(a), ok) and np.max(np.abs(a[ok] - b[ok]) / b[ok].clip(1e-12)) <= REL_TOL
