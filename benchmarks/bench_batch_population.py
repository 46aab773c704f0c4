"""Population batch rows/s against a single patient's, like for like (same grid per patient, same rows).

Run: ``OMP_NUM_THREADS=1 python benchmarks/bench_batch_population.py [--repeats 3] [--patients 48]``

Measured in one run, one thread, medians of the repeats (wall and CPU seconds of this process):

* **population**: ``evaluate_rows`` over ``--patients`` virtual patients on the README's population
  grid (``d_b_frac`` 21 × ``d_t_frac`` 21 × ``hip`` 6: 2 646 rows per patient), the patient
  contexts built inside the timing (each run's cost: case, folded network, pressure tables);
* **single patient** (the named baseline): the same number of rows for the scenario's patient
  (``hip`` with ``6 × patients`` points), its context built inside the timing too;
* the per-patient context cost and its parts: the two pressure tables (``pressure_table.build_table``)
  and the layered model's own limit-force search (``pressure.model._limit``, run on the first
  evaluation for each tissue; 50 sequential one-point bisection steps per region);
* the same population rows/s with the contexts built before the clock (evaluation alone).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import logging  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402

from _timing import median_wall_cpu, print_results, write_json  # noqa: E402

GRID = ["d_b_frac=0.25:0.75:21", "d_t_frac=0.25:0.85:21", "hip=60:110:6"]


def _fresh_caches() -> None:
    """Forget every per-patient context and case, and the pressure model's limit cache."""
    from transfer_planner.batch import evaluate
    from transfer_planner.pressure import model

    evaluate._context.cache_clear()
    evaluate._scenario.cache_clear()
    evaluate._base_case.cache_clear()
    model._LIMITS.clear()


def _timed(fn, repeats: int) -> tuple[float, float]:
    """Median wall and CPU seconds of ``fn()`` with fresh caches each time."""
    return median_wall_cpu(fn, repeats, setup=_fresh_caches)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--patients", type=int, default=48)
    parser.add_argument("--json", help="also write the numbers to this JSON file")
    args = parser.parse_args(argv)
    logging.disable(logging.WARNING)  # the training-domain warnings of the population grid

    from transfer_planner.batch import describe, evaluate_rows, parse_grid, virtual_population
    from transfer_planner.batch.evaluate import patient_context
    from transfer_planner.scenario import Scenario

    res: dict = {"load_average_before": os.getloadavg()}
    scenario = Scenario.from_mapping({"robot": None})
    pop = describe(scenario, parse_grid(GRID), virtual_population(args.patients))
    single = describe(scenario, parse_grid(GRID[:2] + [f"hip=60:110:{6 * args.patients}"]))
    assert pop.n_rows == single.n_rows
    evaluate_rows(single, 0, single.block_size)  # imports, weights: warm
    res["rows"] = pop.n_rows
    res["rows_per_patient"] = pop.rows_per_patient
    for name, d in (("population", pop), ("single_patient", single)):
        wall, cpu = _timed(lambda d=d: evaluate_rows(d, 0, d.n_rows), args.repeats)
        res[f"{name}_rows_per_s"] = d.n_rows / wall
        res[f"{name}_rows_per_cpu_s"] = d.n_rows / cpu
    res["single_over_population_per_cpu_s"] = res["single_patient_rows_per_cpu_s"] / res["population_rows_per_cpu_s"]

    # the per-patient context and its parts
    from transfer_planner.batch import pressure_table
    from transfer_planner.pressure import model

    spent = {"tables": 0.0, "model_limit": 0.0}

    def timing(fn, key):
        def wrapped(*a, **kw):
            t = time.process_time()
            try:
                return fn(*a, **kw)
            finally:
                spent[key] += time.process_time() - t
        return wrapped

    real_build, real_limit = pressure_table.build_table, model._limit
    pressure_table.build_table, model._limit = timing(real_build, "tables"), timing(real_limit, "model_limit")
    try:
        _, cpu = _timed(lambda: [patient_context(pop, p) for p in range(len(pop.patients))], 1)
    finally:
        pressure_table.build_table, model._limit = real_build, real_limit
    P = len(pop.patients)
    res["context_cpu_s_per_patient"] = cpu / P
    res["pressure_tables_cpu_s_per_patient (2 regions; build_table)"] = spent["tables"] / P
    res["model_limit_search_cpu_s_per_patient (pressure.model._limit)"] = spent["model_limit"] / P
    # evaluation alone, contexts built before the clock
    times = []
    for _ in range(args.repeats):
        t = time.process_time()
        evaluate_rows(pop, 0, pop.n_rows)
        times.append(time.process_time() - t)
    res["population_rows_per_cpu_s_contexts_built"] = pop.n_rows / statistics.median(times)
    res["load_average_after"] = os.getloadavg()

    print_results(res)
    write_json(args.json, res)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
