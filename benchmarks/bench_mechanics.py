"""Throughput of the human mechanics: vectorized numpy and CasADi vs a per-sample Python loop.

The numpy path is ``loads_batch`` (``loads`` in cache-sized chunks). Baseline (named, same run): ``loads`` called once per sample on Python floats. Each method is
timed as the median of ``--repeats`` runs; the loop is timed on ``--loop-samples`` samples and
reported per sample (running it on 1e6 samples would take minutes and measure the same rate).

    python benchmarks/bench_mechanics.py            # batch sizes 1e3, 1e4, 1e5, 1e6
    python benchmarks/bench_mechanics.py --sizes 1000 100000 --repeats 3
"""

from __future__ import annotations

import argparse

import numpy as np

from transfer_planner.human.anthropometry import from_subject
from transfer_planner.human.mechanics import build_loads_function, loads, loads_batch
from transfer_planner.human.posture import posture_to_q
from _timing import median_time  # noqa: E402


def random_states(model, n: int, seed: int = 0):
    """Random cradle-hold postures, rates, accelerations, contacts and hip moments (n samples)."""
    rng = np.random.default_rng(seed)
    q = posture_to_q(*np.radians([rng.uniform(0, 45, n), rng.uniform(60, 120, n), rng.uniform(30, 120, n), rng.uniform(0, 40, n)]))
    qd = rng.normal(0.0, 0.3, (n, 6))
    qdd = rng.normal(0.0, 1.0, (n, 6))
    d_b = rng.uniform(0.3, 0.8, n) * model.upper_body.length_m
    d_t = rng.uniform(0.3, 0.8, n) * model.thigh.length_m
    M_h = rng.uniform(-60.0, 60.0, n)
    return q, qd, qdd, d_b, d_t, M_h


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[1_000, 10_000, 100_000, 1_000_000])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--loop-samples", type=int, default=2_000)
    args = parser.parse_args()

    model = from_subject("male", 1.75, 70.0)
    q, qd, qdd, d_b, d_t, M_h = random_states(model, max(args.sizes))

    n_loop = args.loop_samples
    rows = [(q[i].tolist(), qd[i].tolist(), qdd[i].tolist(), float(d_b[i]), float(d_t[i]), float(M_h[i])) for i in range(n_loop)]

    def loop():
        for row in rows:
            loads(model, *row).as_array()

    loop_rate = n_loop / median_time(loop, max(1, args.repeats // 2))
    print(f"baseline: per-sample Python loop over loads(): {loop_rate:,.0f} samples/s ({n_loop} samples)")

    f = build_loads_function(model)
    print(f"{'batch':>9} | {'numpy samples/s':>16} {'x loop':>8} | {'casadi samples/s':>17} {'x loop':>8}")
    for n in args.sizes:
        sl = slice(0, n)
        numpy_t = median_time(lambda: loads_batch(model, q[sl], qd[sl], qdd[sl], d_b[sl], d_t[sl], M_h[sl]), args.repeats)
        fmap = f.map(n)
        inputs = (q[sl].T, qd[sl].T, qdd[sl].T, d_b[sl][None], d_t[sl][None], M_h[sl][None])
        casadi_t = median_time(lambda: fmap(*inputs), max(1, args.repeats // 2))
        numpy_rate, casadi_rate = n / numpy_t, n / casadi_t
        print(
            f"{n:>9,} | {numpy_rate:>16,.0f} {numpy_rate / loop_rate:>8.0f} | {casadi_rate:>17,.0f} {casadi_rate / loop_rate:>8.1f}"
        )
    # Agreement check so the benchmark cannot silently time a wrong path.
    n = min(args.sizes)
    ref = loads(model, q[:n], qd[:n], qdd[:n], d_b[:n], d_t[:n], M_h[:n]).as_array()
    got = np.asarray(f.map(n)(q[:n].T, qd[:n].T, qdd[:n].T, d_b[None, :n], d_t[None, :n], M_h[None, :n])).T
    print(f"max |casadi - numpy| over {n} samples: {np.max(np.abs(got - ref)):.2e}")


if __name__ == "__main__":
    main()
