"""Batch evaluation throughput against a per-sample loop, the machine's float32 GEMM limit, and memory.

Run: ``python benchmarks/bench_batch.py [--repeats 3] [--memory]`` (sets one BLAS thread per
Python thread before numpy loads; blocks run on ``--threads`` Python threads).

Measured in one run, medians of the repeats (the machine is shared and noisy: read the ratios):

* **batch human side** (``batch.evaluate_rows``: mechanics ``load_family``, surrogate closure in
  float32 with the patient's features folded into the first bias, Hertz pressure at both
  contacts, friction utilization, hip strength, seven named flags) on an 81 × 81 × 31 grid
  (d_b × d_t × hip, 203 391 placements), with 1 and with ``--threads`` threads, and per CPU
  second of one thread (independent of how busy the shared machine is); and the same through
  ``run_batch`` (Parquet files, manifest, summary; figures off);
* **like-for-like per-sample loop** (the named baseline): per placement exactly what a batch row
  computes — posture → ``q``, ``load_family`` of one sample, the surrogate's squeeze
  (``SurrogateClosure.squeeze_N``, float64, one row), the loads, the nominal peak pressure of both
  contacts (the model evaluated exactly: no per-patient table for one sample), friction
  utilization, hip activation and the seven flags — on ``--per-sample`` placements of the same
  grid (``like_for_like_row``; checked against the batch's columns before it is timed);
* **``evaluate_forces`` loop** (the older, not like-for-like baseline, kept labelled as such): the
  package's one-placement report, which also computes the 32-corner pressure band, the Hertz
  comparison, the domain check and the result objects;
* **CPU**: model name, AVX2 / AVX-512 from ``/proc/cpuinfo``, and the float32 ``np.tanh`` cost;
* **network vs the FLOP limit**: FLOPs per row of the folded network, its rows/s alone, and the
  float32 GEMM FLOP/s of this machine measured with numpy on the network's shape (64 × 65 by
  65 × 4096) and on 1024³, on 1 and on 2 threads (the 2-core limit);
* ``np.tanh`` ns per element in float32 and float64 (why float32);
* **robot pass** rate (IK + joint loads per placement) on a few placements;
* ``--memory``: peak RSS of ``run_batch`` in a fresh process for 1 M and 4 M combinations at the
  default chunk size (262 144 rows): memory is per chunk, so the peak does not grow with the
  number of chunks; ``--memory-1e8`` runs the full 1.0e8-combination case (``GRID_1E8``).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from concurrent.futures import ThreadPoolExecutor  # noqa: E402

import numpy as np  # noqa: E402
from _timing import median_time, print_results, write_json  # noqa: E402

GRID = ["d_b=0.15:0.45:81", "d_t=0.1:0.35:81", "hip=60:120:31"]


def gemm_flops(threads: int, repeats: int, shape: tuple[int, int, int]) -> float:
    """float32 ``A (m×k) @ B (k×n)`` FLOP/s with ``threads`` Python threads, one GEMM stream each."""
    m, k, n = shape
    rng = np.random.default_rng(0)
    A = rng.standard_normal((m, k)).astype(np.float32)
    Bs = [rng.standard_normal((k, n)).astype(np.float32) for _ in range(threads)]
    Cs = [np.empty((m, n), np.float32) for _ in range(threads)]
    reps = max(1, int(2e9 / (2 * m * k * n)))

    def work(i):
        for _ in range(reps):
            np.matmul(A, Bs[i], out=Cs[i])

    with ThreadPoolExecutor(threads) as pool:
        list(pool.map(work, range(threads)))  # warm up
        t = median_time(lambda: list(pool.map(work, range(threads))), repeats)
    return threads * reps * 2 * m * k * n / t


def tanh_ns(dtype) -> float:
    x = np.linspace(-3, 3, 1 << 20).astype(dtype)
    t = median_time(lambda: np.tanh(x, out=x), 5)
    return 1e9 * t / x.size


def cpu_description() -> dict:
    """Model name, SIMD flags (AVX2, FMA, AVX-512F) of this machine's CPU (``/proc/cpuinfo``)."""
    info = {"model_name": "unknown", "avx2": False, "fma": False, "avx512f": False}
    try:
        text = open("/proc/cpuinfo").read()
    except OSError:
        return info
    for line in text.splitlines():
        key, _, value = line.partition(":")
        if key.strip() == "model name":
            info["model_name"] = value.strip()
        elif key.strip() == "flags":
            flags = set(value.split())
            info.update(avx2="avx2" in flags, fma="fma" in flags, avx512f="avx512f" in flags)
            break
    return info


def like_for_like_row(case, trunk_deg, hip_deg, knee_deg, neck_deg, mu, d_back_m, d_thigh_m) -> dict:
    """One placement computed the way a batch row is, one sample at a time (float64 surrogate)."""
    from transfer_planner.human.closures import LoadQuery
    from transfer_planner.human.hip import hip_strength_Nm, passive_hip_moment_Nm
    from transfer_planner.human.mechanics import friction_utilization
    from transfer_planner.human.posture import posture_to_q, q_to_posture

    h, s = case.human, case.scenario
    q = posture_to_q(*np.radians([trunk_deg, hip_deg, knee_deg, neck_deg]))
    zeros = np.zeros(6)
    query = LoadQuery(q=q, qd=zeros, qdd=zeros, d_b=d_back_m, d_t=d_thigh_m, mu=mu)
    family = query.family(h)
    loads = family.at(case.closure.squeeze_N(h, query, family))
    peak_b = float(case.pressure.evaluate("back", loads.N_back, h.surfaces.back_width_m).peak_kPa)
    peak_t = float(case.pressure.evaluate("thigh", loads.N_thigh, h.surfaces.thigh_width_m).peak_kPa)
    util_b, util_t = float(friction_utilization(loads.N_back, loads.f_back, mu)), float(friction_utilization(loads.N_thigh, loads.f_thigh, mu))
    _, th, tk, _ = q_to_posture(q)
    active = float(loads.M_hip) - float(passive_hip_moment_Nm(th, tk))
    flex, ext = hip_strength_Nm(h.sex, h.age_group, h.mass_kg, h.height_m)
    activation = active / (flex if active > 0 else ext)
    lim, fr = s.limits, s.friction
    ok = (peak_b <= lim.pressure_kPa.back, util_b <= 1 - fr.safety_margin, float(loads.N_back) >= lim.N_min_N,
          peak_t <= lim.pressure_kPa.thigh, util_t <= 1 - fr.safety_margin, float(loads.N_thigh) >= lim.N_min_N,
          abs(activation) <= lim.strength_fraction)
    return {"peak_back_kPa": peak_b, "peak_thigh_kPa": peak_t, "friction_util_back": util_b, "friction_util_thigh": util_t,
            "hip_activation": activation, "ok": ok, "feasible": all(ok)}


def memory_probe(grid: list[str], n_patients: int, threads: int, figures: bool = False) -> dict:
    """Peak memory of ``run_batch`` on ``grid`` × ``n_patients`` virtual patients in a fresh process.

    Libraries are loaded and the patient contexts built first; then the kernel's resident-set
    high-water mark is reset (``/proc/self/clear_refs``) and tracemalloc started (numpy reports
    its buffers to it). Reported: the RSS high-water mark during the run, the RSS before it, and
    tracemalloc's peak of Python + numpy allocations during the run. The output (43 bytes per row)
    goes to a temporary folder that is removed afterwards.
    """
    code = f"""
import re, tempfile, time, tracemalloc
from transfer_planner.batch import describe, evaluate_rows, parse_grid, run_batch, virtual_population
from transfer_planner.batch.evaluate import patient_context
from transfer_planner.scenario import Scenario
d = describe(Scenario.from_mapping({{"robot": None}}), parse_grid({grid!r}), virtual_population({n_patients}))
for p in range({n_patients}):
    patient_context(d, p)
import pyarrow.parquet, transfer_planner.batch.summary, transfer_planner.batch.figures  # noqa
def status(key):
    return float(re.search(key + r":\\s+(\\d+) kB", open("/proc/self/status").read()).group(1)) / 1024
open("/proc/self/clear_refs", "w").write("5")
before = status("VmRSS")
tracemalloc.start()
t = time.perf_counter()
with tempfile.TemporaryDirectory() as out:
    run_batch(d, out + "/run", progress=False, figures={figures}, threads={threads})
wall = time.perf_counter() - t
print(d.n_rows, d.n_chunks, d.chunk_size, before, status("VmHWM"), tracemalloc.get_traced_memory()[1] / 2**20, wall)
"""
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    rows, chunks, chunk, base, peak, traced, wall = res.stdout.split()
    return {"rows": int(rows), "chunks": int(chunks), "chunk_size": int(chunk), "rss_before_MiB": float(base),
            "rss_peak_MiB": float(peak), "traced_peak_MiB": float(traced), "wall_s": float(wall)}


GRID_1E8 = ["d_b_frac=0.25:0.75:81", "d_t_frac=0.25:0.85:81", "hip=60:120:31", "knee=45:110:41", "mu=0.3:0.8:3"]
"""× 4 virtual patients: 100 068 372 combinations (382 chunks, 4.1 GiB of Parquet)."""


def pytest_approx(value: float, rel: float):
    """``value`` within ``rel`` relative (a comparison object, as ``pytest.approx`` without pytest)."""

    class _Approx:
        def __eq__(self, other):
            return abs(other - value) <= rel * max(abs(value), 1e-12) or (np.isinf(value) and other == value)

        def __repr__(self):
            return f"{value} ± {rel:g} rel"

    return _Approx()


def _margins_near_limits(d, cols, i) -> list[float]:
    """Relative margins of row ``i`` (a flag may differ from the float64 baseline only near 0)."""
    from transfer_planner.batch.evaluate import constraint_limits, constraint_margins

    values = {k: float(v[i]) for k, v in cols.items() if k in ("peak_back_kPa", "peak_thigh_kPa", "friction_util_back",
                                                              "friction_util_thigh", "N_back_N", "N_thigh_N", "hip_strength_util")}
    return [m / lim if lim else m for m, lim in zip(constraint_margins(d.scenario, values), constraint_limits(d.scenario))]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--per-sample", type=int, default=200, help="placements of the per-sample baseline")
    parser.add_argument("--robot-rows", type=int, default=12)
    parser.add_argument("--memory", action="store_true", help="also measure peak RSS of 1 M and 4 M combination runs")
    parser.add_argument("--memory-1e8", action="store_true",
                        help="also measure peak RSS of a 1.0e8-combination run (4 min here, 4.1 GiB of temporary disk)")
    parser.add_argument("--json", help="also write the numbers to this JSON file")
    args = parser.parse_args(argv)

    from transfer_planner.batch import describe, evaluate_rows, parse_grid, run_batch
    from transfer_planner.batch.evaluate import activations_per_row, network_flops_per_row, patient_context
    from transfer_planner.case import prepare_case
    from transfer_planner.forces import evaluate_forces
    from transfer_planner.scenario import Scenario

    res: dict = {"load_average_before": os.getloadavg(), "cpu_count": os.cpu_count(), **{f"cpu_{k}": v for k, v in cpu_description().items()}}
    scenario = Scenario.from_mapping({"robot": None})  # the default scenario: layered pressure model, surrogate
    d = describe(scenario, parse_grid(GRID))
    evaluate_rows(d, 0, d.block_size)  # build the patient context once
    n = d.n_rows
    for th in sorted({1, args.threads}):
        t = median_time(lambda: evaluate_rows(d, 0, n, threads=th), args.repeats)
        res[f"batch_rows_per_s_threads{th}"] = n / t
    # CPU seconds per placement (one thread): what a core delivers when it is not shared; the
    # machine's capacity is cpu_count times this (wall-clock rates above depend on the load)
    cpu = []
    for _ in range(args.repeats):
        c0 = time.process_time()
        evaluate_rows(d, 0, n)
        cpu.append(time.process_time() - c0)
    res["batch_rows_per_cpu_s"] = n / statistics.median(cpu)
    with tempfile.TemporaryDirectory() as tmp:
        k = [0]

        def full_run():
            k[0] += 1
            run_batch(d, f"{tmp}/run{k[0]}", progress=False, figures=False, threads=args.threads)

        res["run_batch_rows_per_s"] = n / median_time(full_run, args.repeats)

    # per-sample baselines on placements of the same grid: like for like, and evaluate_forces
    cols = evaluate_rows(d, 0, n)
    picks = np.linspace(0, n - 1, args.per_sample).astype(int)
    case = patient_context(d, 0).case
    axes = ("trunk_deg", "hip_deg", "knee_deg", "neck_deg", "mu", "d_back_m", "d_thigh_m")
    samples = [tuple(float(cols[c][i]) for c in axes) for i in picks]
    for i, sample in zip(picks, samples):  # the baseline computes what a batch row holds (float32 network there)
        row = like_for_like_row(case, *sample)
        assert row["peak_back_kPa"] == pytest_approx(cols["peak_back_kPa"][i], 1e-4), (i, row, cols["peak_back_kPa"][i])
        assert row["friction_util_thigh"] == pytest_approx(cols["friction_util_thigh"][i], 1e-4)
        assert row["feasible"] == bool(cols["feasible"][i]) or any(
            abs(m) < 1e-4 for m in _margins_near_limits(d, cols, i)), (i, row)
    t = median_time(lambda: [like_for_like_row(case, *x) for x in samples], args.repeats)
    res["like_for_like_loop_rows_per_s"] = len(samples) / t
    res["speedup_batch_1thread_vs_like_for_like_loop"] = res["batch_rows_per_s_threads1"] / res["like_for_like_loop_rows_per_s"]
    cases = []
    for sample in samples[: max(20, args.per_sample // 4)]:
        sc = scenario.to_dict()
        sc["forces"]["posture_deg"] = dict(zip(("alpha", "theta_h", "theta_k", "theta_n"), sample[:4]))
        sc["forces"]["contacts_m"] = {"d_back": sample[5], "d_thigh": sample[6]}
        cases.append(prepare_case(Scenario.from_mapping(sc)))  # case preparation is not timed
    t = median_time(lambda: [evaluate_forces(c) for c in cases], args.repeats)
    res["evaluate_forces_loop_rows_per_s (also band, Hertz, domain check, report objects)"] = len(cases) / t
    res["speedup_batch_1thread_vs_evaluate_forces_loop (not like for like)"] = (
        res["batch_rows_per_s_threads1"] / res["evaluate_forces_loop_rows_per_s (also band, Hertz, domain check, report objects)"])

    # network alone and the FLOP limit
    net = patient_context(d, 0).net
    B = d.block_size
    X = np.ones((8, B), np.float32)
    t = median_time(lambda: [net(X) for _ in range(50)], args.repeats) / 50
    flops = network_flops_per_row(d)
    res["network_flops_per_row"] = flops
    res["network_activations_per_row"] = activations_per_row(d)
    res["network_rows_per_s_1thread"] = B / t
    for th in sorted({1, args.threads}):
        res[f"sgemm_net_shape_flops_threads{th}"] = gemm_flops(th, args.repeats, (64, 65, 4096))
        res[f"sgemm_1024_flops_threads{th}"] = gemm_flops(th, args.repeats, (1024, 1024, 1024))
    limit1 = max(res["sgemm_net_shape_flops_threads1"], res["sgemm_1024_flops_threads1"])
    limitT = max(res[f"sgemm_net_shape_flops_threads{args.threads}"], res[f"sgemm_1024_flops_threads{args.threads}"])
    res["network_alone_fraction_of_1thread_limit"] = flops * res["network_rows_per_s_1thread"] / limit1
    res["batch_network_flops_fraction_of_machine_limit"] = flops * res[f"batch_rows_per_s_threads{args.threads}"] / limitT
    res["tanh_ns_per_elem_float32"] = tanh_ns(np.float32)
    res["tanh_ns_per_elem_float64"] = tanh_ns(np.float64)

    # robot pass
    rd = describe(Scenario(), parse_grid(["d_b=0.2:0.35:4", "d_t=0.15:0.3:3"]), None, block_size=args.robot_rows, chunk_size=args.robot_rows, robot=True)
    from transfer_planner.batch.robot_pass import evaluate_robot_rows

    evaluate_robot_rows(rd, 0, 1)
    t = median_time(lambda: evaluate_robot_rows(rd, 0, rd.n_rows), max(1, args.repeats // 2))
    res["robot_pass_rows_per_s"] = rd.n_rows / t

    if args.memory:
        res["memory_1M"] = memory_probe(GRID[:2] + ["hip=40:120:80"], 2, args.threads)  # 1.05 M rows, 5 chunks
        res["memory_4M"] = memory_probe(GRID[:2] + ["hip=40:120:320"], 2, args.threads)  # 4.2 M rows, 17 chunks
    if args.memory_1e8:
        res["memory_1e8"] = memory_probe(GRID_1E8, 4, args.threads, figures=True)

    res["load_average_after"] = os.getloadavg()
    print_results(res)
    write_json(args.json, res)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
