"""Timing-stage throughput: toppra with the human constraint and ruckig with the package's wrapping.

Run: ``OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_timing.py [--repeats 15] [--n-ruckig 2000]
[--only toppra,ruckig,verify,compare]``

Prints medians over the repeats and ratios to a named baseline measured in the same run (the
machine is shared and noisy: compare ratios, not absolute numbers).

* toppra, at 100, 200 and 500 gridpoints, on the default scenario's plan (17 robot joints + the
  patient's 6 coordinates):
  - baseline: the bare toppra call — ``SplineInterpolator`` through the robot knots (17 DoF),
    toppra's own ``JointVelocityConstraint`` + ``JointAccelerationConstraint`` (interpolation),
    seidel, ``ParametrizeConstAccel``, ``compute_trajectory(0, 0)``;
  - ``human``: the package's constraints (robot velocity and acceleration + the human-side
    second-order constraint, coefficients vectorized), one toppra parameterization (``solve_toppra``);
  - ``all``: the same plus the robot torque constraint (pinocchio RNEA link dynamics + pad wrenches)
    and the head-acceleration constraint — what ``retime`` gives toppra by default;
  - ``retime``: the whole default call (constraints, toppra, the dense re-check of every limit).
* verification of ~3000 samples (``verify_samples``, every check group incl. RNEA torques) with the
  surrogate closure (baseline) and with the reference closure (``limits.verification_limits``).
* the posture-adjustment duration on ``scenarios/forces_default.yaml`` (the README comparison):
  toppra with every limit vs (a) uniform time scaling meeting the same limits
  (``baselines.uniform_time_scaling``) and (b) toppra with quasi-static limits only (dynamic terms
  ignored: ``RetimeSettings(dynamic=False)``), with the dynamic limits (b) violates, by name and margin.
* ruckig, rest-to-rest moves between random configurations of the 12 arm joints and of all 17:
  - baseline: the bare library call — set ``current_position``/``target_position`` of a prepared
    ``InputParameter`` and ``Ruckig.calculate`` into a new ``Trajectory``;
  - ``SegmentPlanner.move`` (numpy states in, a ``SegmentResult`` out) and ``safe_stop``.
"""

from __future__ import annotations

import argparse

import numpy as np
import ruckig
import toppra

from transfer_planner.case import prepare_case
from transfer_planner.planning import PlanSettings, problem_from_case, solve
from transfer_planner.scenario import Scenario
from transfer_planner.timing import HumanLimits, JerkLimits, RetimeSettings, SegmentPlanner, plan_path, retime, sample, verify_samples
from transfer_planner.timing.baselines import uniform_time_scaling
from transfer_planner.timing.limits import verification_limits
from transfer_planner.timing.retime import build_constraints, solve_toppra
from _timing import median_time  # noqa: E402

SCENARIO = "scenarios/forces_default.yaml"


def _plan():
    """The default scenario's plan: problem, optimum, path, HumanLimits (surrogate closure, scenario head bound)."""
    scenario = Scenario.from_yaml(SCENARIO)
    problem = problem_from_case(prepare_case(scenario))
    plan = solve(problem, PlanSettings(n_starts=1))
    opt = plan.optimum
    human = HumanLimits.from_problem(problem, opt.d_back_m, opt.d_thigh_m,
                                     head_acceleration_m_s2=scenario.limits.head_acceleration_m_s2)
    return scenario, problem, plan, plan_path(opt), human


def bench_toppra(repeats: int) -> None:
    _, problem, plan, path, human = _plan()
    opt = plan.optimum
    robot = problem.placement.robot
    robot_path = toppra.SplineInterpolator(path.ss, path.waypoints[:, path.layout.robot])
    interp = toppra.constraint.DiscretizationType.Interpolation
    print(f"toppra: {SCENARIO} plan ({plan.status.name}, {opt.q_robot.shape[0]} knots), "
          f"{path.layout.n_robot} robot + 6 patient coordinates; median of {repeats}")
    print(f"{'gridpoints':>10} {'bare ms':>9} {'human ms':>9} {'ratio':>6} {'all ms':>8} {'ratio':>6} {'retime ms':>10} {'ratio':>6} "
          f"{'T bare s':>9} {'T human s':>10} {'T all s':>8}")
    for n in (100, 200, 500):
        grid = np.linspace(0.0, 1.0, n)
        duration = {}

        def bare():
            cons = [toppra.constraint.JointVelocityConstraint(robot.max_velocity),
                    toppra.constraint.JointAccelerationConstraint(robot.max_acceleration, discretization_scheme=interp)]
            inst = toppra.algorithm.TOPPRA(cons, robot_path, gridpoints=grid, solver_wrapper="seidel", parametrizer="ParametrizeConstAccel")
            traj = inst.compute_trajectory(0, 0)
            duration["bare"] = traj.duration

        def toppra_with(key, settings):
            def run():
                cons = build_constraints(path, robot, human, settings)
                status, sd = solve_toppra(path, cons, grid)
                duration[key] = float(np.sum(2 * np.diff(grid) / (sd[:-1] + sd[1:])))
            return run

        with_human = toppra_with("human", RetimeSettings(n_gridpoints=n, torque=False, head_acceleration=False))
        with_all = toppra_with("all", RetimeSettings(n_gridpoints=n))
        settings = RetimeSettings(n_gridpoints=n, max_gridpoints=n)

        def full():
            res = retime(path, robot, human, settings)
            assert res.status.value == "ok", res.message

        t_bare, t_human, t_all, t_full = (median_time(f, repeats) for f in (bare, with_human, with_all, full))
        print(f"{n:>10} {t_bare * 1e3:>9.2f} {t_human * 1e3:>9.2f} {t_human / t_bare:>6.2f} {t_all * 1e3:>8.2f} {t_all / t_bare:>6.2f} "
              f"{t_full * 1e3:>10.2f} {t_full / t_bare:>6.2f} {duration['bare']:>9.4f} {duration['human']:>10.4f} {duration['all']:>8.4f}")


def bench_verify(repeats: int, n_samples: int = 3000) -> None:
    """``verify_samples`` of ``n_samples`` samples of the retimed posture adjustment: surrogate vs reference closure."""
    scenario, problem, plan, path, human = _plan()
    robot = problem.placement.robot
    res = retime(path, robot, human)
    S = sample(res.trajectory, res.duration_s / (n_samples - 1))
    reference = verification_limits(problem, plan.optimum.d_back_m, plan.optimum.d_thigh_m,
                                    head_acceleration_m_s2=scenario.limits.head_acceleration_m_s2)
    hb = path.layout.human
    print(f"\nverify: {S.t.size} samples of the retimed posture adjustment ({res.duration_s:.3f} s), every check group but jerk; "
          f"median of {repeats}")
    out = {}

    def run(h, key, groups=None):
        def f():
            out[key] = verify_samples(S, robot, path.layout, h, **({"checks": groups} if groups else {}))
        return f

    groups = ("position", "velocity", "acceleration", "torque", "human", "head")  # no jerk: toppra's output is not jerk-limited
    run(human, "warm-up", groups)()  # builds the pinocchio model once
    t_robot = median_time(run(None, "robot only", ("position", "velocity", "acceleration")), repeats)
    t_sur = median_time(run(human, "surrogate", groups), repeats)
    t_ref = median_time(run(reference, "reference", groups), repeats)
    t_sq_sur = median_time(lambda: human.squeeze_N(S.position[:, hb]), repeats)
    t_sq_ref = median_time(lambda: reference.squeeze_N(S.position[:, hb]), repeats)
    print(f"{'':>28} {'ms':>8} {'us/sample':>10} {'ratio':>6}")
    for name, t in (("robot position/vel/acc only", t_robot), ("all, surrogate (baseline)", t_sur), ("all, reference closure", t_ref),
                    ("squeeze, surrogate", t_sq_sur), ("squeeze, reference", t_sq_ref)):
        print(f"{name:>28} {t * 1e3:>8.2f} {t / S.t.size * 1e6:>10.2f} {t / t_sur:>6.2f}")
    for key in ("surrogate", "reference"):
        print(f"  {key}: {out[key].message}")


def compare_posture_adjustment(kinematic_scale: float = 1.0, head_m_s2: float | None = None) -> None:
    """The README comparison: toppra vs (a) uniform time scaling vs (b) quasi-static limits only.

    ``kinematic_scale`` multiplies the robot's velocity/acceleration/jerk limits and ``head_m_s2``
    replaces the head bound (a what-if in which the contact-load and torque dynamics bind).
    """
    import dataclasses

    _, problem, plan, path, human = _plan()
    robot = problem.placement.robot
    if kinematic_scale != 1.0:
        robot = dataclasses.replace(robot, max_velocity=kinematic_scale * robot.max_velocity,
                                    max_acceleration=kinematic_scale * robot.max_acceleration, max_jerk=kinematic_scale * robot.max_jerk)
        print(f"\nwhat-if: robot velocity/acceleration/jerk limits x{kinematic_scale:g}", end="")
    if head_m_s2 is not None:
        human = dataclasses.replace(human, head_acceleration_m_s2=head_m_s2)
        print(f", head bound {head_m_s2:g} m/s^2", end="")
    full = retime(path, robot, human)
    uni = uniform_time_scaling(path, robot, human)
    qs = retime(path, robot, human, RetimeSettings(dynamic=False))
    print(f"\nposture adjustment, {SCENARIO} ({plan.optimum.q_robot.shape[0]} knots), head bound "
          f"{human.head_acceleration_m_s2:g} m/s^2; every timing re-checked densely with the dynamic loads, RNEA torques, head")
    print(f"{'timing':>44} {'duration s':>11} {'vs toppra':>10} {'dense check':>12}  binding / worst")
    rows = (("toppra, every limit (retime)", full, full.check),
            ("(a) uniform time scaling, same limits", uni, uni.check),
            ("(b) toppra, quasi-static limits only", qs, qs.check))
    for name, r, check in rows:
        T = r.duration_s
        tight = check.checks[check.violated[0]] if check.violated else min(check.checks.values(), key=lambda c: c.margin / max(abs(c.limit), 1))
        extra = f"binding {r.binding}" if hasattr(r, "binding") else f"tightest {tight.name}"
        print(f"{name:>44} {T:>11.4f} {(T / full.duration_s - 1) * 100:>+9.1f}% {'holds' if check.success else 'VIOLATED':>12}  {extra}")
    # toppra with the head bound off shows what the other limits alone would allow
    nohead = retime(path, robot, human, RetimeSettings(head_acceleration=False))
    print(f"{'toppra without the head bound':>44} {nohead.duration_s:>11.4f} {(nohead.duration_s / full.duration_s - 1) * 100:>+9.1f}% "
          f"{'holds' if nohead.success else 'VIOLATED':>12}")
    if qs.check.violated:
        print(f"(b) violates {len(qs.check.violated)} dynamic limit(s):")
        for name in qs.check.violated:
            c = qs.check.checks[name]
            print(f"    {name}: {c.value:.4g} vs limit {c.limit:.4g} {c.unit} at t = {c.time_s:.3f} s "
                  f"(margin {c.margin:.4g} {c.unit}, {c.margin / abs(c.limit) * 100:+.1f} %)")
    else:
        print("(b) violates no dynamic limit")
    for label, r in (("toppra", full), ("(b)", qs)):
        for prefix in ("contact/", "robot/"):
            group = [c for c in r.check.checks.values() if c.name.startswith(prefix) and (prefix == "contact/" or c.name.endswith("torque"))]
            c = min(group, key=lambda c: c.margin / max(abs(c.limit), 1.0))
            print(f"{label}: tightest {'contact load' if prefix == 'contact/' else 'torque'} {c.name} {c.value:.4g} vs {c.limit:.4g} {c.unit} "
                  f"(margin {c.margin / abs(c.limit) * 100:+.1f} %) at t = {c.time_s:.3f} s")


def bench_ruckig(robot, n_calls: int, repeats: int) -> None:
    print(f"\nruckig: rest-to-rest moves between random configurations, {n_calls} calls per repeat, median of {repeats}")
    print(f"{'joints':>7} {'bare us':>8} {'move us':>8} {'ratio':>6} {'stop us':>8} {'bare calc/s':>12} {'move calc/s':>12}")
    rng = np.random.default_rng(0)
    for name, idx in (("arms 12", np.concatenate([robot.group_indices("left"), robot.group_indices("right")])),
                      ("all 17", np.arange(robot.n_dof))):
        lo, hi = robot.lower[idx], robot.upper[idx]
        lo, hi = np.maximum(lo, -1.0), np.minimum(hi, 1.0)
        Q0 = lo + rng.uniform(0.1, 0.9, (n_calls, idx.size)) * (hi - lo)
        Q1 = lo + rng.uniform(0.1, 0.9, (n_calls, idx.size)) * (hi - lo)
        V = rng.uniform(-0.5, 0.5, (n_calls, idx.size)) * robot.max_velocity[idx]
        limits = JerkLimits.from_robot(robot, idx)
        planner = SegmentPlanner(limits)
        otg, inp = ruckig.Ruckig(idx.size), ruckig.InputParameter(idx.size)
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = (x.tolist() for x in (limits.max_velocity, limits.max_acceleration, limits.max_jerk))
        L0, L1 = Q0.tolist(), Q1.tolist()

        def bare():
            for a, b in zip(L0, L1):
                inp.current_position, inp.target_position = a, b
                otg.calculate(inp, ruckig.Trajectory(idx.size))

        def move():
            for a, b in zip(Q0, Q1):
                planner.move(a, b)

        def stop():
            for a, v in zip(Q0, V):
                planner.safe_stop(a, v)

        t_bare, t_move, t_stop = (median_time(f, repeats) / n_calls for f in (bare, move, stop))
        print(f"{name:>7} {t_bare * 1e6:>8.2f} {t_move * 1e6:>8.2f} {t_move / t_bare:>6.2f} {t_stop * 1e6:>8.2f} "
              f"{1 / t_bare:>12.0f} {1 / t_move:>12.0f}")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--n-ruckig", type=int, default=2000)
    parser.add_argument("--only", default="toppra,ruckig,verify,compare", help="comma-separated parts to run")
    args = parser.parse_args(argv)
    parts = set(args.only.split(","))
    if "toppra" in parts:
        bench_toppra(args.repeats)
    if "ruckig" in parts:
        from transfer_planner.robot.model import load_robot

        bench_ruckig(load_robot(), args.n_ruckig, max(3, args.repeats // 3))
    if "verify" in parts:
        bench_verify(max(3, args.repeats // 3))
    if "compare" in parts:
        compare_posture_adjustment()
        compare_posture_adjustment(10.0, 50.0)


if __name__ == "__main__":
    main()
