"""Chunk-size scaling of a batch run: rows/s of ``run_batch`` (files, log, summary) over chunk sizes.

Run: ``OMP_NUM_THREADS=1 python benchmarks/bench_batch_chunks.py [--repeats 3] [--sizes 1024,4096,16384,65536]``

One patient, the scenario's default (layered pressure, surrogate), a 64 × 64 × 64 grid
(``d_b`` × ``d_t`` × ``hip``: 262 144 rows), one thread, figures off. For each chunk size, in one
run: ``evaluate_rows`` alone at the same evaluation block (the named baseline: no files), and
``run_batch`` into a new folder (Parquet per chunk, the completion log, the final manifest and
summary). The difference per chunk is the store's cost per chunk: constant when it does not grow
with the chunk count (before issue 17 the manifest was re-read and rewritten per chunk). Medians,
wall and CPU seconds of this process.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import logging  # noqa: E402
import statistics  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

from _timing import median_wall_cpu, write_json  # noqa: E402

GRID = ["d_b=0.15:0.45:64", "d_t=0.1:0.35:64", "hip=60:120:64"]




def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--sizes", default="1024,4096,16384,65536")
    parser.add_argument("--json", help="also write the numbers to this JSON file")
    args = parser.parse_args(argv)
    logging.disable(logging.WARNING)

    from transfer_planner.batch import describe, evaluate_rows, parse_grid, run_batch
    from transfer_planner.batch.evaluate import patient_context
    from transfer_planner.scenario import Scenario

    scenario = Scenario.from_mapping({"robot": None})
    res: dict = {"load_average_before": os.getloadavg(), "rows": None}
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for size in (int(x) for x in args.sizes.split(",")):
            d = describe(scenario, parse_grid(GRID), chunk_size=size, block_size=min(size, 4096))
            res["rows"] = d.n_rows
            patient_context(d, 0)
            evaluate_rows(d, 0, d.block_size)
            ew, ec = median_wall_cpu(lambda d=d: evaluate_rows(d, 0, d.n_rows), args.repeats)
            k = [0]

            def full(d=d, size=size):
                k[0] += 1
                run_batch(d, f"{tmp}/c{size}-{k[0]}", progress=False, figures=False)

            rw, rc = median_wall_cpu(full, args.repeats)
            per_chunk_ms = 1e3 * (rc - ec) / d.n_chunks
            rows.append((size, d.n_chunks, d.n_rows / ew, d.n_rows / rw, d.n_rows / ec, d.n_rows / rc, per_chunk_ms))
            res[f"chunk_{size}"] = {"chunks": d.n_chunks, "evaluate_rows_per_s": d.n_rows / ew, "run_batch_rows_per_s": d.n_rows / rw,
                                    "evaluate_rows_per_cpu_s": d.n_rows / ec, "run_batch_rows_per_cpu_s": d.n_rows / rc,
                                    "store_cpu_ms_per_chunk": per_chunk_ms}
        # per-chunk CPU time early and late in the smallest-chunk run
        size = min(int(x) for x in args.sizes.split(","))
        d = describe(scenario, parse_grid(GRID), chunk_size=size, block_size=min(size, 4096))
        stamps = []
        run_batch(d, f"{tmp}/stamps", progress=False, figures=False, on_chunk=lambda kind, k: stamps.append(time.process_time()))
        steps = [1e3 * (b - a) for a, b in zip(stamps[:-1], stamps[1:])]
        res[f"chunk_{size}_cpu_ms_per_chunk_first_32"] = statistics.median(steps[:32])
        res[f"chunk_{size}_cpu_ms_per_chunk_last_32"] = statistics.median(steps[-32:])
    import numpy as np

    chunks = np.array([r[1] for r in rows], dtype=float)
    store_s = np.array([r[1] * r[6] * 1e-3 for r in rows])
    slope, intercept = np.polyfit(chunks, store_s, 1)
    res["store_cpu_ms_per_chunk_fit"] = 1e3 * slope
    res["store_cpu_s_per_run_fit (rows-proportional part, summary)"] = intercept
    res["load_average_after"] = os.getloadavg()
    print(f"rows {res['rows']}, one thread; load average before {res['load_average_before']}, after {res['load_average_after']}")
    print(f"{'chunk':>7} {'chunks':>6} {'eval/s':>10} {'run/s':>10} {'eval/cpu-s':>11} {'run/cpu-s':>10} {'store ms/chunk (cpu)':>21}")
    for size, n, e, r, ec, rc, ms in rows:
        print(f"{size:>7} {n:>6} {e:>10.3g} {r:>10.3g} {ec:>11.3g} {rc:>10.3g} {ms:>21.2f}")
    for key in [k for k in res if k.startswith(("chunk_", "store_")) and not isinstance(res[k], dict)]:
        print(f"{key}: {res[key]:.3g}")
    write_json(args.json, res)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
