"""Shared by the benchmark scripts (run as ``python benchmarks/bench_x.py``, so this folder is on
``sys.path``): the median wall time of repeated calls."""

from __future__ import annotations

import statistics
import time


def median_time(fn, repeats: int, inner: int = 1) -> float:
    """Median over ``repeats`` of the wall time of one call of ``fn`` (averaged over ``inner`` calls), s."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(inner):
            fn()
        times.append((time.perf_counter() - t0) / inner)
    return statistics.median(times)


def median_wall_cpu(fn, repeats: int, setup=None) -> tuple[float, float]:
    """Median wall and CPU (process) seconds of one call of ``fn`` over ``repeats``; ``setup()`` runs
    before each call, untimed."""
    wall, cpu = [], []
    for _ in range(repeats):
        if setup is not None:
            setup()
        w0, c0 = time.perf_counter(), time.process_time()
        fn()
        wall.append(time.perf_counter() - w0)
        cpu.append(time.process_time() - c0)
    return statistics.median(wall), statistics.median(cpu)


def print_results(res: dict) -> None:
    """One aligned ``key  value`` line per result (floats to 4 significant digits)."""
    width = max(len(k) for k in res)
    for key, value in res.items():
        print(f"{key:<{width}}  {value:.4g}" if isinstance(value, float) else f"{key:<{width}}  {value}")


def write_json(path: str | None, res: dict) -> None:
    """The results as a JSON file, when ``--json PATH`` was given."""
    if path:
        import json

        with open(path, "w") as fh:
            json.dump(res, fh, indent=2)
