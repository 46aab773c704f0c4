"""Where the time of ``transfer-planner batch`` goes: the CLI against the in-process pass, part by part.

Run: ``OMP_NUM_THREADS=1 python benchmarks/bench_batch_cli.py [--repeats 3]``

The README's single-patient example (``--grid d_b=0.1:0.5:81 d_t=0.05:0.35:81 hip=60:120:31``:
203 391 placements, one chunk, one thread). Measured in one run:

* **CLI**: the command in a fresh process (``--no-progress``): its wall time and the pass rate it
  prints (``... at N placements/s``: evaluation, Parquet encoding and the chunk's write, the
  clock started after the patient's context is built);
* **in process**, the same steps timed one by one (medians; wall and CPU seconds): the package
  import (fresh interpreter), ``describe``, the patient context (case, network, pressure tables),
  ``evaluate_rows`` split into the network's ``np.tanh`` (3 × 64 per row), the network's GEMMs,
  and the rest (mechanics, pressure, flags); the Parquet encoding with the chunk metadata; the
  store's write of the chunk (temporary file, fsync, rename, log line); the summary; the figures.

From the per-row parts the script prints the rate the pass could reach on this machine and what
bounds it. The CPU (model, AVX2 / AVX-512) is printed with the float32 ``np.tanh`` cost.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import logging  # noqa: E402
import re  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

from _timing import median_wall_cpu, write_json  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from bench_batch import cpu_description, tanh_ns  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / "scenarios" / "forces_default.yaml"
GRID = ["d_b=0.1:0.5:81", "d_t=0.05:0.35:81", "hip=60:120:31"]




def cli_run(out: str) -> tuple[float, float]:
    """Wall time of the CLI command and the pass rate it prints."""
    cmd = [sys.executable, "-m", "transfer_planner", "batch", str(SCENARIO), "--grid", *GRID, "--out", out, "--no-progress"]
    t = time.perf_counter()
    proc = subprocess.run(cmd, capture_output=True, text=True, check=True, env=os.environ | {"OMP_NUM_THREADS": "1"})
    wall = time.perf_counter() - t
    rate = float(re.search(r"at ([0-9.e+]+) placements/s", proc.stdout).group(1))
    return wall, rate


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json", help="also write the numbers to this JSON file")
    args = parser.parse_args(argv)
    logging.disable(logging.WARNING)
    res: dict = {"load_average_before": os.getloadavg(), **{f"cpu_{k}": v for k, v in cpu_description().items()},
                 "tanh_ns_per_elem_float32": tanh_ns(np.float32)}

    with tempfile.TemporaryDirectory() as tmp:
        runs = [cli_run(f"{tmp}/cli{i}") for i in range(args.repeats)]
        res["cli_wall_s"] = statistics.median(w for w, _ in runs)
        res["cli_printed_pass_rate_per_s"] = statistics.median(r for _, r in runs)
        imp = [float(subprocess.run([sys.executable, "-c", "import time; t = time.perf_counter(); import transfer_planner.cli, "
                                     "transfer_planner.batch.runner; print(time.perf_counter() - t)"],
                                    capture_output=True, text=True, check=True).stdout) for _ in range(args.repeats)]
        res["import_cli_s"] = statistics.median(imp)

        from transfer_planner.batch import describe, evaluate_rows, parse_grid
        from transfer_planner.batch import evaluate as ev
        from transfer_planner.batch.figures import heatmap_figure
        from transfer_planner.batch.runner import chunk_table_bytes, single_blas_thread
        from transfer_planner.batch.store import BatchStore
        from transfer_planner.batch.summary import reduce_run, summary_csv
        from transfer_planner.scenario import Scenario

        scenario = Scenario.from_yaml(SCENARIO)
        res["describe_s"], _ = median_wall_cpu(lambda: describe(scenario, parse_grid(GRID)), args.repeats)
        d = describe(scenario, parse_grid(GRID))

        def fresh_context():
            ev._context.cache_clear()
            ev._base_case.cache_clear()
            ev.patient_context(d, 0)

        res["patient_context_s"], _ = median_wall_cpu(fresh_context, args.repeats)
        n = d.n_rows
        with single_blas_thread():
            ev_wall, ev_cpu = median_wall_cpu(lambda: evaluate_rows(d, 0, n), args.repeats)
            net = ev.patient_context(d, 0).net
            B = d.block_size
            X = np.ones((8, B), np.float32)
            blocks = -(-n // B)
            net_wall, net_cpu = median_wall_cpu(lambda: [net(X) for _ in range(blocks)], args.repeats)
            H = np.ones((net.W0.shape[0], B), np.float32)
            layers = 1 + len(net.hidden)
            tanh_wall, tanh_cpu = median_wall_cpu(lambda: [np.tanh(H, out=H) for _ in range(blocks * layers)], args.repeats)
        cols = evaluate_rows(d, 0, n)
        enc_wall, enc_cpu = median_wall_cpu(lambda: chunk_table_bytes(d, "human", 0, cols), args.repeats)
        data = chunk_table_bytes(d, "human", 0, cols)
        k = [0]

        def write():
            k[0] += 1
            store = BatchStore.check(f"{tmp}/w{k[0]}", d).open()
            store.write_chunk("human", 0, data, n)

        write_wall, write_cpu = median_wall_cpu(write, args.repeats)
        store = BatchStore.check(f"{tmp}/w1", d)
        sum_wall, _ = median_wall_cpu(lambda: summary_csv(store, reduce_run(store)), args.repeats)
        summary = reduce_run(store)
        fig_wall, _ = median_wall_cpu(lambda: heatmap_figure(Path(tmp) / "h.png", d, summary, 0), args.repeats)

    us = 1e6 / n
    parts = {
        "network tanh (192 per row)": tanh_cpu * us,
        "network GEMMs": (net_cpu - tanh_cpu) * us,
        "mechanics, pressure, flags": (ev_cpu - net_cpu) * us,
        "Parquet encoding + metadata": enc_cpu * us,
        "chunk write (fsync, rename, log)": write_wall * us,
    }
    res["evaluate_rows_per_s"] = n / ev_wall
    res["evaluate_rows_per_cpu_s"] = n / ev_cpu
    res["per_row_us"] = parts
    res["pass_rate_bound_per_s (1 / sum of the parts)"] = 1e6 / sum(parts.values())
    res["summary_s"] = sum_wall
    res["heatmap_figure_s"] = fig_wall
    res["load_average_after"] = os.getloadavg()

    width = max(len(k) for k in res)
    for key, value in res.items():
        if isinstance(value, dict):
            print(f"{key}:")
            for part, v in value.items():
                print(f"    {part:<40} {v:.3f} µs ({100 * v / sum(value.values()):.0f} %)")
        else:
            print(f"{key:<{width}}  {value:.4g}" if isinstance(value, float) else f"{key:<{width}}  {value}")
    write_json(args.json, res)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
