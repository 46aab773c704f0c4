"""A transfer trajectory for the report tests, built by hand from the default scenario's plan.

A ``timing.transfer.TransferTrajectory`` put together here (not by ``build_transfer``, so the report
tests do not depend on every motion of the timing stage): the robot approaches while the patient
lies still (not carried), holds, carries the patient through the toppra-retimed posture
adjustment, then drives the base ``chair_dy_m`` along world ``y`` with the patient riding along.
The approach and the base travel are quintic (minimum-jerk) blends with exact derivatives; every
piece is sampled at the control rate and they are joined at rest.
"""

from __future__ import annotations

import numpy as np

from transfer_planner.case import prepare_case
from transfer_planner.planning import PlanSettings, problem_from_case, solve
from transfer_planner.scenario import Scenario
from transfer_planner.timing import HumanLimits, PathLayout, plan_path, retime, verify_samples
from transfer_planner.timing.transfer import Segment, TransferTrajectory


def _blend(q0, q1, T, rate_Hz):
    """Quintic rest-to-rest blend q0 → q1 over T s: samples (t from 0, q, qd, qdd), exact derivatives."""
    t = np.arange(int(round(T * rate_Hz)) + 1) / rate_Hz
    tau = t / T
    s = 10 * tau**3 - 15 * tau**4 + 6 * tau**5
    sd = (30 * tau**2 - 60 * tau**3 + 30 * tau**4) / T
    sdd = (60 * tau - 180 * tau**2 + 120 * tau**3) / T**2
    d = np.asarray(q1, float) - np.asarray(q0, float)
    return t, q0 + s[:, None] * d, sd[:, None] * d, sdd[:, None] * d


def build(rate_Hz: float = 100.0, chair_dy_m: float = -0.9, approach_s: float = 3.0, hold_s: float = 1.0, travel_s: float = 4.0):
    """``(scenario, problem, robot, human_limits, trajectory)`` of the default scenario (8 knots, one start)."""
    scenario = Scenario.from_mapping({})
    problem = problem_from_case(prepare_case(scenario), n_knots=8)
    result = solve(problem, PlanSettings(n_starts=1))
    assert result.success, result.message
    opt = result.optimum
    robot = problem.placement.robot
    human = HumanLimits.from_problem(problem, opt.d_back_m, opt.d_thigh_m)
    path = plan_path(opt)
    timed = retime(path, robot, human)
    assert timed.success, timed.message
    T = timed.duration_s
    t_pa = np.arange(int(np.ceil(T * rate_Hz)) + 1) / rate_Hz  # at rest after T: the last sample holds the end
    tc = np.minimum(t_pa, T)
    pa = [timed.trajectory(tc, k) for k in range(3)]
    pa[1][t_pa >= T], pa[2][t_pa >= T] = 0.0, 0.0
    start, nr = pa[0][0], robot.n_dof
    # approach: the arms start 0.35 rad lower at the shoulders and come up under the patient
    q_far = start.copy()
    for side in ("left", "right"):
        q_far[robot.joint_names.index(f"{side}_shoulder_pitch")] += 0.35
    pieces, segments, t0 = [], [], 0.0

    def add(name, phase, carried, t, q, qd, qdd):
        nonlocal t0
        skip = 1 if pieces else 0  # joined at rest: drop the duplicate first sample
        pieces.append((t[skip:] + t0, q[skip:], qd[skip:], qdd[skip:], np.full(t.size - skip, carried)))
        segments.append(Segment(name, phase, t0, t0 + float(t[-1]), carried))
        t0 += float(t[-1])

    add("approach", "initial_preparation", False, *_blend(q_far, start, approach_s, rate_Hz))
    z = np.zeros((int(round(hold_s * rate_Hz)) + 1, start.size))
    add("hold", "stabilizing_hold", True, np.arange(z.shape[0]) / rate_Hz, start + z, z, z)
    add("posture_adjustment", "posture_adjustment", True, t_pa, *pa)
    end = pa[0][-1]
    goal = end.copy()
    goal[robot.joint_names.index("base_y")] += chair_dy_m
    goal[nr] += problem.placement.head_side * chair_dy_m  # the patient's x_hip rides with the base
    add("base_travel", "steady_movement", True, *_blend(end, goal, travel_s, rate_Hz))
    t, q, qd, qdd, carried = (np.concatenate(a) for a in zip(*pieces))
    traj = TransferTrajectory(t_s=np.arange(t.size) / rate_Hz, q=q, qd=qd, qdd=qdd, layout=PathLayout(n_robot=nr, with_human=True),
                              segments=tuple(segments), carried=carried.astype(bool), rate_Hz=rate_Hz,
                              d_back_m=float(opt.d_back_m), d_thigh_m=float(opt.d_thigh_m))
    return scenario, problem, robot, human, traj


def verification(robot, human, traj):
    """The timing stage's verdict on the carried samples of ``traj`` (``verify_samples``)."""
    return verify_samples(traj.samples(traj.carried), robot, traj.layout, human,
                          checks=("position", "velocity", "acceleration", "human"))
