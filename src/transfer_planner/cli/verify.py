"""``transfer-planner verify TRAJECTORY.csv --scenario S.yaml``: re-check a trajectory file.

Works on any file in the ``trajectory.csv`` format (``timing.csvio``), not only the planner's own:
the scenario gives the robot (its joints must match the file's columns) and the patient, the
limits and the contacts come from the file. Every robot limit (position, velocity, acceleration,
jerk, and the torque checks ``timing.verify`` runs) is checked on every sample; the human side
(contact normal force, pressure, friction with the reference closure — the reference recruitment
model, the passive hip for a passive patient — and the head acceleration) on the carried samples.

Exit codes: 0 every limit holds; 3 a limit is violated (the worst ones are named with the joint
or contact and the time); 2 bad input (one line: the file, the line, the column); 1 an
operating-system failure.
"""

from __future__ import annotations

import argparse
import json

EXIT_VIOLATED = 3


def register(subparsers) -> None:
    p = subparsers.add_parser("verify", help="re-check a trajectory.csv against every robot and human-side limit")
    p.add_argument("trajectory", help="trajectory file (trajectory.csv written by transfer-planner plan, or the same format)")
    p.add_argument("--scenario", required=True, help="YAML scenario the trajectory is for (robot, patient, limits)")
    p.add_argument("--json", action="store_true", help="print the verification report as JSON")
    p.set_defaults(func=run)


def report_dict(report) -> dict:
    """JSON-ready verification report (also used in plan.json)."""
    return {"success": report.success, "status": report.status.value, "message": report.message,
            "n_samples": report.n_samples, "dt_s": report.dt_s, "violated": list(report.violated),
            "checks": {name: {"value": c.value, "limit": c.limit, "margin": c.margin, "unit": c.unit, "time_s": c.time_s, "ok": c.ok}
                       for name, c in report.checks.items()}}


def describe_violations(report, limit: int = 10) -> list[str]:
    """One line per violated check, worst first: the limit, the joint or contact, the value and the time."""
    lines = [f"violated  {report.checks[name].describe()}" for name in report.violated[:limit]]
    if len(report.violated) > limit:
        lines.append(f"          ... and {len(report.violated) - limit} more")
    return lines


def run(args: argparse.Namespace) -> int:
    from transfer_planner.case import prepare_case
    from transfer_planner.errors import InputError
    from transfer_planner.planning import problem_from_case
    from transfer_planner.scenario import Scenario
    from transfer_planner.timing.csvio import read_trajectory
    from transfer_planner.timing.limits import verification_limits
    from transfer_planner.timing.transfer import Chair, verify_transfer

    scenario = Scenario.from_yaml(args.scenario)
    if scenario.robot is None:
        raise InputError("--scenario robot", None, "a scenario with a robot section (the trajectory moves its joints)")
    case = prepare_case(scenario)
    trajectory = read_trajectory(args.trajectory, case.robot)
    problem = problem_from_case(case)
    human = verification_limits(problem, trajectory.d_back_m, trajectory.d_thigh_m, scenario.limits.head_acceleration_m_s2)
    report = verify_transfer(trajectory, case.robot, human, chair=Chair.from_scenario(scenario), clearance_m=problem.bed_clearance_m)
    if args.json:
        print(json.dumps(report_dict(report), indent=2))
    else:
        verdict = "every limit holds" if report.success else "VIOLATED"
        print(f"status    {verdict}: {report.message}")
        print(f"file      {args.trajectory}: {trajectory.n} samples at {trajectory.rate_Hz:.6g} Hz, {trajectory.duration_s:.3f} s, "
              f"{len(trajectory.segments)} segments; contacts back {trajectory.d_back_m:.3f} m, thigh {trajectory.d_thigh_m:.3f} m")
        print(f"checked   {len(report.checks)} limits (robot on every sample, human side on the carried samples, "
              f"{'reference recruitment' if problem.patient_mode == 'cooperative' else 'passive hip'} closure)")
        for line in describe_violations(report):
            print(line)
    return 0 if report.success else EXIT_VIOLATED
