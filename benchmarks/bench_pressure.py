"""Contact-pressure model: FE convergence, limit checks, fast-model accuracy and evaluation cost.

Run: ``OMP_NUM_THREADS=1 python benchmarks/bench_pressure.py [--quick] [--cases DIR]``
(``--cases``: a folder written by ``transfer-planner pressure-fe --out DIR``; default: the
held-out table shipped in ``data/pressure``). Prints every number the README quotes:

1. mesh convergence of the FE reference (peak pressure, half-width) for the back's nominal case;
   the half-width of a rigid pad's small contacts on the standard mesh, the fine centre mesh the
   case runs use (b < 0.4 R) and a 2x finer reference; the surface-instability onset (UNSTABLE)
   and the solution before it on several meshes;
2. the limit checks: hyperelastic -> linear at small load (<= 2 %), Hertz for a thick layer at
   small load (<= 3 %), thin-layer asymptotics (compressible -> Winkler, incompressible bonded ->
   thin-layer solution, <= 5 %), force balance (<= 1e-6), and the Winkler cover model against an
   FE of an elastic foam-like (nu = 0) cover layer;
3. the fast model's error table against held-out FE runs, per region of the box;
4. evaluation cost: numpy samples/s, CasADi Hessian time per call against Hertz in the same run;
5. the default case (male 1.75 m, 70 kg; forces' default loads) with its band, against Hertz;
6. sensitivity of the FE peak pressure to the tissue Poisson ratio (0.45-0.499; the model fixes 0.49);
7. the cover's Winkler conversion (``effective_cover_modulus``) against an FE with the cover as its
   own elastic body on the tissue (``cover_model="layer"``; two approximations, see :mod:`.fe`).
"""

from __future__ import annotations

import argparse
import csv
import math
import time
from importlib import resources

import casadi as ca
import numpy as np

from transfer_planner.pressure.band import fixed_pad_band, pressure_band, region_band
from transfer_planner.pressure.cases import case_loading, case_problem
from transfer_planner.pressure.fe import FEContactProblem, FELoading, FEMesh, solve_contact
from transfer_planner.pressure.fit import H_BANDS, L_BANDS
from transfer_planner.pressure.hertz import DEFAULT_BACK, DEFAULT_THIGH, line_contact_pressure
from transfer_planner.pressure.model import ContactParams, PressureStatus, casadi_function, contact_pressure, effective_cover_modulus, load_model


def convergence(quick: bool) -> None:
    print("\n## 1. Mesh convergence (back nominal: R 60 mm, h 26.9 mm, E 38.2 kPa; q = 1500 N/m)")
    band = region_band("back", 70 / 1.75**2, "male", 1.75)
    nom = band.nominal
    for label, tc in (("rigid pad", 0.0), (f"cover {nom.cover_thickness_m * 1e3:.0f} mm, E_c {nom.cover_modulus_Pa * 1e-3:.0f} kPa", nom.cover_thickness_m)):
        pr = FEContactProblem(pad_radius_m=nom.pad_radius_m, tissue_modulus_Pa=nom.tissue_modulus_Pa, tissue_thickness_m=nom.tissue_thickness_m,
                              cover_thickness_m=tc, cover_modulus_Pa=nom.cover_modulus_Pa)
        rows = []
        for n in ((8, 16, 24) if quick else (8, 12, 16, 24, 32, 48)):
            t = time.perf_counter()
            r = solve_contact(pr, FEMesh(n_contact=n, n_thickness_min=max(6, n // 3)), FELoading(max_force_N_per_m=1600.0))
            rows.append((n, r.n_dofs, r.at_force(1500.0, "peak_Pa"), r.at_force(1500.0, "half_width_m"), r.at_force(1500.0, "indentation_m"), time.perf_counter() - t))
        ref = rows[-1]
        print(f"  {label}:  n_contact  dofs   peak kPa  (vs finest)   b mm  (vs finest)   indent mm   wall s")
        for n, nd, p, b, d, w in rows:
            print(f"    {n:8d} {nd:7d} {p * 1e-3:9.3f} {100 * (p / ref[2] - 1):+8.3f} % {b * 1e3:8.2f} {100 * (b / ref[3] - 1):+7.2f} % {d * 1e3:9.3f} {w:8.1f}")


def half_width_study() -> None:
    print("\n## 1b. Rigid-pad half-width of small contacts vs mesh (R 60 mm, E 30 kPa; relative to elements of R/160 over 0.4 R)")
    Qs = (0.005, 0.01, 0.02, 0.04, 0.07)
    for H in (4.0, 0.2):
        pr = case_problem(H, 0.0)
        E, R = pr.tissue_modulus_Pa, pr.pad_radius_m
        load = FELoading(max_force_N_per_m=0.08 * E * R)
        meshes = (("standard: 24 over 1.02 R (R/24)", FEMesh(n_contact=24)),
                  ("case centre mesh: 40 over 0.5 R (R/80)", FEMesh(n_contact=40, x_fine_m=0.5 * R)),
                  ("reference: 64 over 0.4 R (R/160)", FEMesh(n_contact=64, x_fine_m=0.4 * R)))
        runs = [(name, solve_contact(pr, m, load)) for name, m in meshes]
        ref = runs[-1][1]
        ref_b = ", ".join(f"{ref.at_force(q * E * R, 'half_width_m') / R:.4f}" for q in Qs)
        print(f"  h/R {H}:  Q = {', '.join(str(q) for q in Qs)};  reference b/R = {ref_b}")
        for name, r in runs[:-1]:
            db = [r.at_force(q * E * R, "half_width_m") / ref.at_force(q * E * R, "half_width_m") - 1 for q in Qs]
            dp = [r.at_force(q * E * R, "peak_Pa") / ref.at_force(q * E * R, "peak_Pa") - 1 for q in Qs]
            print(f"    {name:40s} b {' '.join(f'{100 * x:+6.2f}%' for x in db)} | peak {' '.join(f'{100 * x:+6.2f}%' for x in dp)}  ({r.wall_time_s:.0f} s)")


def instability_study() -> None:
    print("\n## 1c. Surface instability (UNSTABLE) vs mesh: h/R 0.16 under a soft cover (Lambda 0.5)")
    pr = case_problem(0.16, 0.5)
    E, R = pr.tissue_modulus_Pa, pr.pad_radius_m
    runs = [(n, nt, solve_contact(pr, FEMesh(n_contact=n, n_thickness_min=nt), case_loading(pr))) for n, nt in ((12, 6), (24, 6), (36, 6), (48, 6), (48, 12))]
    ref = runs[-1][2]
    for n, nt, r in runs:
        q0 = r.unstable_force_N_per_m / (E * R)
        d = [r.at_force(q * E * R, "peak_Pa") / ref.at_force(q * E * R, "peak_Pa") - 1 for q in (0.1, 0.25, 0.38)]
        print(f"    n_contact {n:2d}, n_thickness {nt:2d}: {r.status.value}, onset Q = {q0:.3f}; peak vs (48, 12) at Q 0.1/0.25/0.38: {' '.join(f'{100 * x:+.2f}%' for x in d)}")


def poisson_study() -> None:
    print("\n## 6. Tissue Poisson ratio: FE peak pressure relative to nu = 0.49 (the model's value), same E")
    for H, L in ((0.125, 0.0), (0.2, 0.0), (0.2, 0.3), (0.45, 0.011), (1.15, 0.015)):
        res = {}
        for nu in (0.45, 0.49, 0.499):
            base = case_problem(H, L)
            pr = FEContactProblem(pad_radius_m=base.pad_radius_m, tissue_modulus_Pa=base.tissue_modulus_Pa, tissue_thickness_m=base.tissue_thickness_m,
                                  cover_thickness_m=base.cover_thickness_m, cover_modulus_Pa=base.cover_modulus_Pa, tissue_poisson=nu)
            res[nu] = solve_contact(pr, FEMesh(n_contact=24), case_loading(pr))
        E, R = base.tissue_modulus_Pa, base.pad_radius_m
        cells = []
        for Q in (0.1, 0.3, 0.6):
            qmax = min(r.steps[-2].force_per_length_N_per_m for r in res.values())
            if Q * E * R > qmax:
                continue
            p = {nu: r.at_force(Q * E * R, "peak_Pa") for nu, r in res.items()}
            cells.append(f"Q {Q}: nu 0.45 {100 * (p[0.45] / p[0.49] - 1):+.1f} %, nu 0.499 {100 * (p[0.499] / p[0.49] - 1):+.1f} %")
        print(f"  h/R {H:5.3f}, Lambda {L:5.3f}:  " + ";  ".join(cells))


def cover_study() -> None:
    print("\n## 7. Winkler cover conversion vs the cover as its own FE body (cover_model='layer'), back nominal tissue (h 26.9 mm, E 38.2 kPa), R 60 mm")
    print("   (layer: neo-Hookean cover laid flat on the tissue, bonded to it, pressed by the rigid core R - t_c; Winkler: E_c from effective_cover_modulus at b = R/2 as shipped)")
    R, h, E = 0.06, 0.0269, 38.2e3
    for t, Ec, nuc, check in ((0.010, 153e3, 0.49, True), (0.005, 594e3, 0.49, False), (0.015, 153e3, 0.49, False), (0.015, 54e3, 0.0, False)):
        ecw = effective_cover_modulus(Ec, nuc, t, 0.5 * R)
        kw = dict(pad_radius_m=R, tissue_modulus_Pa=E, tissue_thickness_m=h, cover_thickness_m=t)
        load = FELoading(max_force_N_per_m=1700.0)
        lay = solve_contact(FEContactProblem(**kw, cover_modulus_Pa=Ec, cover_poisson=nuc, cover_model="layer"), FEMesh(n_contact=24), load)
        fine = solve_contact(FEContactProblem(**kw, cover_modulus_Pa=Ec, cover_poisson=nuc, cover_model="layer"), FEMesh(n_contact=36, n_thickness_min=9), load) if check else None
        win = solve_contact(FEContactProblem(**kw, cover_modulus_Pa=ecw), FEMesh(n_contact=24), load)
        cells = []
        for q in (500.0, 1000.0, 1500.0):
            pl, il = lay.at_force(q, "tissue_peak_Pa"), lay.at_force(q, "indentation_m")
            pw, iw = win.at_force(q, "peak_Pa"), win.at_force(q, "indentation_m")
            m = f" (finer mesh {100 * (fine.at_force(q, 'tissue_peak_Pa') / pl - 1):+.1f} %)" if fine else ""
            cells.append(f"q {q:.0f}: tissue peak {pl * 1e-3:.1f} kPa{m}, Winkler {100 * (pw / pl - 1):+.1f} % (indentation {100 * (iw / il - 1):+.0f} %)")
        print(f"  cover {t * 1e3:.0f} mm, E {Ec * 1e-3:.0f} kPa, nu {nuc} (Winkler E_c {ecw * 1e-3:.0f} kPa):  " + ";  ".join(cells))


def limit_checks() -> None:
    print("\n## 2. Limit checks")
    # hyperelastic -> linear at small load
    kw = dict(pad_radius_m=0.06, tissue_modulus_Pa=30e3, tissue_thickness_m=0.02)
    sched = FELoading(approaches_m=(0.1e-3, 0.2e-3, 0.4e-3, 2e-3, 4e-3, 8e-3))
    mesh = FEMesh(n_contact=24)
    nh = solve_contact(FEContactProblem(**kw), mesh, sched)
    lin = solve_contact(FEContactProblem(**kw, material="linear"), mesh, sched)
    print("  hyperelastic vs linear (same approach; R 60 mm, h 20 mm, E 30 kPa, rigid pad):")
    lin_at = {round(s.approach_m, 9): s for s in lin.steps}
    for a in nh.steps:  # pair by approach (a run may insert intermediate steps after a step cut)
        b = lin_at.get(round(a.approach_m, 9))
        if b is None:
            continue
        print(f"    indentation/h {a.indentation_m / 0.02:6.3f}: q NH/lin {a.force_per_length_N_per_m / b.force_per_length_N_per_m - 1:+.4f}, peak NH/lin {a.peak_Pa / b.peak_Pa - 1:+.4f}")
    # Hertz
    E, nu, R = 30e3, 0.49, 0.05
    pr = FEContactProblem(pad_radius_m=R, tissue_modulus_Pa=E, tissue_thickness_m=0.2, tissue_poisson=nu, material="linear")
    r = solve_contact(pr, FEMesh(n_contact=30, x_fine_m=0.015), FELoading(max_force_N_per_m=20.0, first_step=0.002, max_step=0.01))
    print("  Hertz (linear, R 50 mm, h 200 mm, nu 0.49):")
    for s in r.steps[-3:]:
        q = s.force_per_length_N_per_m
        b = math.sqrt(4 * q * R * (1 - nu**2) / (math.pi * E))
        print(f"    b/R {s.half_width_m / R:.3f}, h/b {0.2 / s.half_width_m:5.1f}: peak FE/Hertz {s.peak_Pa / (2 * q / (math.pi * b)) - 1:+.4f}, b FE/Hertz {s.half_width_m / b - 1:+.4f}")
    # thin layers
    R, h = 0.06, 0.001
    for nu_t, name in ((0.5, "incompressible bonded (thin-layer solution)"), (0.3, "compressible nu 0.3 (Winkler)")):
        pr = FEContactProblem(pad_radius_m=R, tissue_modulus_Pa=E, tissue_thickness_m=h, tissue_poisson=nu_t, material="linear")
        print(f"  thin layer, {name}:")
        for delta in ((0.1e-3, 0.2e-3, 0.4e-3, 0.6e-3) if nu_t == 0.5 else (0.3e-3, 0.6e-3, 1.2e-3, 2.4e-3)):
            s = solve_contact(pr, FEMesh(n_contact=24, x_fine_m=0.03, n_thickness_min=4), FELoading(approaches_m=(delta,), bottom_fraction=1e9)).steps[-1]
            q = s.force_per_length_N_per_m
            if nu_t == 0.5:
                b = (45 * R * h**3 * q / (2 * E)) ** 0.2
                p0 = E * b**4 / (24 * R * h**3)
            else:
                M = E * (1 - nu_t) / ((1 + nu_t) * (1 - 2 * nu_t))
                b = (3 * R * h * q / (2 * M)) ** (1 / 3)
                p0 = M * b * b / (2 * R * h)
            print(f"    h/b {h / b:.3f}: peak FE/theory {s.peak_Pa / p0 - 1:+.4f}")
    # force balance over a whole finite-strain load curve, with and without cover
    worst = 0.0
    for tc in (0.0, 0.01):
        r = solve_contact(FEContactProblem(pad_radius_m=0.06, tissue_modulus_Pa=30e3, tissue_thickness_m=0.027, cover_thickness_m=tc, cover_modulus_Pa=300e3), FEMesh(), FELoading(max_force_N_per_m=3000.0))
        worst = max(worst, max(s.force_balance for s in r.steps))
    print(f"  force balance |contact - bone reaction| / contact, worst step of two load curves: {worst:.1e}")
    # Winkler cover model against an FE of the cover as an elastic layer (nu = 0, bonded to the core)
    print("  Winkler cover vs FE of a bonded elastic cover layer (nu = 0, linear), rigid cylinder, R 60 mm:")
    for tc in (0.005, 0.01, 0.015):
        Ec = 150e3
        pr = FEContactProblem(pad_radius_m=0.06, tissue_modulus_Pa=Ec, tissue_thickness_m=tc, tissue_poisson=0.0, material="linear")
        for b_target in (0.02, 0.035):
            delta = b_target**2 / (2 * 0.06)
            s = solve_contact(pr, FEMesh(n_contact=24, x_fine_m=0.05, n_thickness_min=4), FELoading(approaches_m=(delta,), bottom_fraction=1e9)).steps[-1]
            q = s.force_per_length_N_per_m
            bw = (3 * 0.06 * tc * q / (2 * Ec)) ** (1 / 3)
            p0 = Ec * bw**2 / (2 * 0.06 * tc)
            print(f"    t_c {tc * 1e3:4.1f} mm, b/t_c {s.half_width_m / tc:4.1f}: peak FE/Winkler {s.peak_Pa / p0 - 1:+.4f}, b FE/Winkler {s.half_width_m / bw - 1:+.4f}")


def error_table(cases_dir: str | None) -> None:
    print("\n## 3. Fast model vs held-out FE runs (never used in the fit), max |relative error|")
    if cases_dir:
        import pyarrow.parquet as pq

        tab = pq.read_table(f"{cases_dir}/cases.parquet").to_pylist()
        rows = [r for r in tab if r["split"] == "heldout"]
    else:
        with resources.files("transfer_planner").joinpath("data/pressure/fe_heldout_cases.csv").open() as fh:
            rows = [{k: (float(v) if k not in ("split",) else v) for k, v in r.items()} for r in csv.DictReader(fh)]
    L = 0.3
    table: dict[str, list] = {}
    outside = 0
    for r in rows:
        p = ContactParams(pad_radius_m=r["pad_radius_m"], cover_thickness_m=r["cover_thickness_m"], cover_modulus_Pa=r["cover_modulus_Pa"],
                          tissue_modulus_Pa=r["tissue_modulus_Pa"], tissue_thickness_m=r["tissue_thickness_m"])
        cp = contact_pressure(r["force_per_length_N_per_m"] * L, L, p)
        if cp.status not in (PressureStatus.OK, PressureStatus.COVER_OVERSTRAINED) or r["b_over_R"] < 0.06:
            outside += 1
            continue
        hb = next(n for n, lo, hi in H_BANDS if lo <= r["H"] < hi)
        lb = next(n for n, lo, hi in L_BANDS if (r["Lambda"] == 0.0 and hi == 0.0) or (lo <= r["Lambda"] < hi and hi > 0.0))
        E, R = r["tissue_modulus_Pa"], r["pad_radius_m"]
        mean_fe = r["force_per_length_N_per_m"] / (2 * r["half_width_m"])
        table.setdefault(f"{hb}, {lb}", []).append((cp.peak_Pa / r["peak_Pa"] - 1, cp.mean_Pa / mean_fe - 1, cp.half_width_m / r["half_width_m"] - 1,
                                                    cp.indentation_m / (r["indent_over_R"] * R) - 1))
    allv = np.array([v for vs in table.values() for v in vs])
    print(f"  {'region (H = h/R; cover)':32s} {'n':>4s} {'peak':>7s} {'mean':>7s} {'b':>7s} {'indent':>7s}")
    for k in sorted(table):
        a = np.abs(np.array(table[k]))
        print(f"  {k:32s} {len(a):4d} " + " ".join(f"{100 * x:6.2f}%" for x in a.max(0)))
    a = np.abs(allv)
    print(f"  {'all':32s} {len(a):4d} " + " ".join(f"{100 * x:6.2f}%" for x in a.max(0)))
    print(f"  ({outside} held-out steps outside the model's valid range: beyond a limit state or below the fitted loads)")
    spec = load_model().spec
    print(f"  fit: {len(spec['nets'])} x MLP 3-{spec['width']}-{spec['width']}-3; training-run errors (stored in the model JSON):")
    for k, e in sorted(spec["errors"]["train"].items()):
        print(f"  {k:32s} {e['n']:4d} " + " ".join(f"{100 * e[x]:6.2f}%" for x in ("peak", "mean", "half_width", "indentation")))
    for label, o in spec.get("onset_errors", {}).items():
        print(f"  UNSTABLE onset fit, {label} runs: {o['n_unstable']} unstable; model onset at most {100 * o['unstable_max_over']:+.1f} % above the FE's last stable load "
              f"(at most {100 * o['unstable_max_under']:.0f} % below); it cuts at most {100 * o['stable_cut']:.0f} % off a stable run's last load")


def cost() -> None:
    print("\n## 4. Evaluation cost (same run)")
    p = region_band("back", 22.9, "male", 1.75).nominal
    N = np.random.default_rng(0).uniform(100, 900, 100_000)
    contact_pressure(N[:10], 0.33, p)
    t = time.perf_counter()
    reps = 5
    for _ in range(reps):
        contact_pressure(N, 0.33, p)
    dt = (time.perf_counter() - t) / reps
    t = time.perf_counter()
    for _ in range(reps):
        line_contact_pressure(N, 0.33, DEFAULT_BACK)
    dth = (time.perf_counter() - t) / reps
    print(f"  numpy, batch of {len(N)}: fast model {len(N) / dt:.3g} samples/s, Hertz {len(N) / dth:.3g} samples/s")
    n = ca.SX.sym("N")
    fast = casadi_function(0.33, p)(n)[0]
    hz = line_contact_pressure(n, 0.33, DEFAULT_BACK).peak_Pa
    res = {}
    for name, expr in (("fast model", fast), ("Hertz", hz)):
        H = ca.Function(f"hess_{name.replace(' ', '_')}", [n], [ca.hessian(expr, n)[0]])
        H(400.0)
        k = 20000
        t = time.perf_counter()
        for i in range(k):
            H(300.0 + i * 1e-3)
        res[name] = (time.perf_counter() - t) / k
    print(f"  CasADi Hessian (SX Function call): fast model {res['fast model'] * 1e6:.1f} us/call, Hertz {res['Hertz'] * 1e6:.1f} us/call, ratio {res['fast model'] / res['Hertz']:.2f}")


def default_case() -> None:
    print("\n## 5. Default case (male 1.75 m, 70 kg; forces' default N_back 500.8 N, N_thigh 303.0 N over 0.334 m)")
    bmi = 70 / 1.75**2
    for region, N, old in (("back", 500.84, DEFAULT_BACK), ("thigh", 302.98, DEFAULT_THIGH)):
        band = region_band(region, bmi, "male", 1.75)
        r = pressure_band(N, 0.334, band)
        s = r.summary()
        hz = line_contact_pressure(N, 0.334, old)
        nom = band.nominal
        print(f"  {region}: R {nom.pad_radius_m * 1e3:.0f} mm, h {nom.tissue_thickness_m * 1e3:.1f} mm, E {nom.tissue_modulus_Pa * 1e-3:.1f} kPa, cover {nom.cover_thickness_m * 1e3:.0f} mm / {nom.cover_modulus_Pa * 1e-3:.0f} kPa (Winkler)")
        print(f"    peak {s['peak_kPa']['nominal']:.1f} kPa [{s['peak_kPa']['low']:.1f}, {s['peak_kPa']['high']:.1f}] = {s['peak_mmHg']['nominal']:.0f} mmHg [{s['peak_mmHg']['low']:.0f}, {s['peak_mmHg']['high']:.0f}]"
              f"; mean {s['mean_kPa']['nominal']:.1f} kPa; b {s['half_width_mm']['nominal']:.1f} mm; indentation {s['indentation_mm']:.1f} mm; status {s['status']}, band complete {s['band_complete']}")
        print(f"    limit: {s['limit_state']} from {s['limit_force_N']:.0f} N;  old Hertz (E* {old.effective_modulus_Pa * 1e-3:.0f} kPa): peak {float(hz.peak_kPa):.1f} kPa ({float(hz.peak_mmHg):.0f} mmHg), b {float(hz.half_width_m) * 1e3:.1f} mm (b/R {float(hz.half_width_m) / old.cover_radius_m:.2f})")
        t = pressure_band(N, 0.334, fixed_pad_band(band)).summary()
        print(f"    patient-only band (pad fixed at nominal): peak [{t['peak_kPa']['low']:.1f}, {t['peak_kPa']['high']:.1f}] kPa = [{t['peak_mmHg']['low']:.0f}, {t['peak_mmHg']['high']:.0f}] mmHg, complete {t['band_complete']}")
        print(f"    capillary closing ~32 mmHg (context): nominal peak is {s['peak_mmHg']['nominal'] / 32:.1f}x")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="fewer meshes in the convergence study")
    ap.add_argument("--cases", default=None, help="folder of a pressure-fe run (default: shipped held-out table)")
    ap.add_argument("--skip-fe", action="store_true", help="only sections 3-5")
    args = ap.parse_args()
    t = time.perf_counter()
    if not args.skip_fe:
        convergence(args.quick)
        half_width_study()
        instability_study()
        limit_checks()
    error_table(args.cases)
    cost()
    default_case()
    if not args.skip_fe:
        poisson_study()
        cover_study()
    sha = load_model().spec.get("training_data_sha256") or [""]
    print(f"\n(total {time.perf_counter() - t:.0f} s; sha256 of the training table {', '.join(str(x)[:12] for x in sha)})")


if __name__ == "__main__":
    main()
