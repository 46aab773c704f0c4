"""Is the control rate dense enough for the verification? The default scenario's transfer built and
verified at 100 Hz and at 1 kHz: every check's margin at both rates, the largest loss of margin in
units of the check's limit, and the build + verification wall time of each (same run).

    OMP_NUM_THREADS=1 python benchmarks/bench_transfer_rate.py [--scenario FILE] [--dense-hz 1000]
"""

from __future__ import annotations

import argparse
import time

from transfer_planner.case import prepare_case
from transfer_planner.planning import PlanSettings, problem_from_case, solve
from transfer_planner.scenario import Scenario
from transfer_planner.timing.limits import verification_limits
from transfer_planner.timing.transfer import Chair, TransferSettings, build_transfer, verify_transfer


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="scenarios/forces_default.yaml")
    ap.add_argument("--rate-hz", type=float, default=100.0)
    ap.add_argument("--dense-hz", type=float, default=1000.0)
    args = ap.parse_args()
    sc = Scenario.from_yaml(args.scenario)
    problem = problem_from_case(prepare_case(sc))
    o = solve(problem, PlanSettings.from_scenario(sc)).optimum
    human = verification_limits(problem, o.d_back_m, o.d_thigh_m, sc.limits.head_acceleration_m_s2)
    chair = Chair.from_scenario(sc)
    reports = {}
    for rate in (args.rate_hz, args.dense_hz):
        t0 = time.perf_counter()
        built = build_transfer(problem, o, human, chair, TransferSettings(rate_Hz=rate))
        if built.trajectory is None:
            raise SystemExit(f"{rate:g} Hz: {built.status.value}: {built.message}")
        rep = verify_transfer(built.trajectory, problem.placement.robot, human, chair=chair, clearance_m=problem.bed_clearance_m)
        print(f"{rate:7g} Hz  build + verify {time.perf_counter() - t0:6.2f} s  duration {built.trajectory.duration_s:.3f} s  "
              f"{rep.message}")
        reports[rate] = rep
    coarse, dense = reports[args.rate_hz], reports[args.dense_hz]
    losses = sorted((((c.margin - dense.checks[n].margin) / max(abs(c.limit), 1e-12)), n, c.margin, dense.checks[n].margin, c.unit)
                    for n, c in coarse.checks.items() if n in dense.checks)[::-1]
    print(f"largest loss of margin at {args.dense_hz:g} Hz, in units of each check's limit:")
    for loss, name, m0, m1, unit in losses[:6]:
        print(f"  {100 * loss:+.3f} %  {name}: margin {m0:.6g} -> {m1:.6g} {unit}")


if __name__ == "__main__":
    main()
