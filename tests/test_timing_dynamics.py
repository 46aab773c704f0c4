"""Timing dynamics: robot link dynamics with the patient's pad wrenches, the torque and head limits of
the retiming, and the base-travel limits from the mechanics.

The plan is the default scenario's (8 knots, solved once per module, ~2-3 s); the carry posture is
its last knot.

Tolerances (written down, with their reasons):

* torques against pinocchio called directly here (its own RNEA with external forces built here),
  against ``robot.loads.joint_loads`` at rest and against the tree walk's gravity torques: 1e-9 of
  the largest torque (float64, same URDF, different algorithms: round-off only; cf.
  tests/test_robot_kinematics.py); ``A s̈ + B ṡ² + C`` against direct RNEA at random path states:
  1e-9 of the largest torque (the form is exact: RNEA is affine in qdd, quadratic in qd, and the pad
  wrenches are linear in the affine contact loads);
* head acceleration by central differences of the head COM position (re-derived here, step 1e-5 s):
  1e-5 m/s² (truncation h² q⁗ ~ 1e-10 times the path's derivatives, round-off 1e-16/h² ~ 1e-6);
* time-optimality: retime derates every limit by 0.5 %, the head polygon costs at most
  1 - cos(pi/16) = 1.9 %; 3 % faster raises accelerations, inertial loads and torques by 6.1 %;

* base travel: at the returned acceleration the binding row is active to 1e-9 of its limit (the
  bound is a closed-form ratio of float64 evaluations of the same affine loads; the recomputation
  here goes through ``HumanLimits.loads`` at the translated state, a different route to the same
  numbers); 1 % more acceleration must violate that row by at least 0.5 % of its slope·a (affine).
"""

import dataclasses
import time

import numpy as np
import pinocchio as pin
import pytest

from transfer_planner.conventions import G
from transfer_planner.human.closures import LoadQuery, PassiveHip
from transfer_planner.human.mechanics import contact_force_vectors, contact_points, load_family
from transfer_planner.human.recruitment import ReferenceRecruitment
from transfer_planner.robot.kinematics import gravity_torques
from transfer_planner.robot.loads import PadLoad, joint_loads
from transfer_planner.timing import HumanLimits, RetimeSettings, RetimeStatus, TimeScaled, retime, verify_trajectory
from transfer_planner.timing.base_travel import BaseTravelStatus, base_travel_limits, travel_state
from transfer_planner.timing.dynamics import inverse_dynamics, pad_wrenches_from_loads, torque_coefficients
from transfer_planner.timing.limits import verification_limits
from transfer_planner.timing.trajectory import SampledTrajectory
from transfer_planner.timing.verify import verify_samples

ALL = ("position", "velocity", "acceleration", "torque", "human", "head")



def _row_slack(human, q, qd, qdd, name, robot=None, q_robot=None):
    """Slack of a named limit, recomputed: from the loads (N), the head acceleration (m/s²), or the robot's
    RNEA with the pad wrenches and its base joint acceleration (the base's y joint carries world y = head_side x)."""
    if name == "patient/head_acceleration":
        return human.head_acceleration_m_s2 - np.linalg.norm(human.head_acceleration(q, qd, qdd), axis=-1)
    L = human.loads(q, qd, qdd)
    if name.startswith("robot/"):
        n = len(q)
        qdd_r = np.zeros((n, robot.n_dof))
        qdd_r[:, robot.joint_index("base_y")] = human.placement.head_side * qdd[:, 0]
        if name == "robot/base/y/acceleration":
            return robot.max_acceleration[robot.joint_index("base_y")] - np.abs(qdd_r[:, robot.joint_index("base_y")])
        qr = np.repeat(np.asarray(q_robot, float)[None], n, 0)
        tau = inverse_dynamics(robot, qr, 0 * qr, qdd_r, pad_wrenches_from_loads(human, q, L))
        kind = name.rsplit("/", 1)[1]
        if kind == "torque":
            j = [f"robot/{robot.joint_label(x)}/torque" for x in robot.joint_names].index(name)
            return robot.max_effort[j] - np.abs(tau[:, j])
        pair = next(p for p in robot.coupled_pairs if name == f"robot/{robot.group_of(p.joints[0])}/"
                    f"{robot.short_name(p.name, robot.group_of(p.joints[0]))}/motor_torque")
        j1, j2 = (robot.joint_index(x) for x in pair.joints)
        return 2 * pair.motor_torque_Nm - np.abs(tau[:, j1]) - np.abs(tau[:, j2])
    _, region, kind = name.split("/")
    N, f = L.normal(region), L.friction(region)
    if kind == "normal_min":
        return N - human.N_min_N
    if kind == "pressure":
        return human.force_limit_N[region] - N
    return human.friction_bound * N - np.abs(f)


@pytest.mark.parametrize("head_limit, with_robot", [(None, False), (20.0, False), (None, True), (20.0, True)])
def test_base_travel_bound_is_exactly_active_and_one_percent_more_violates(planned, head_limit, with_robot):
    """Default head bound (1 m/s²) binds a pure translation; with a loose one a contact row binds; with the robot
    its base acceleration limit (0.5 m/s²) binds, and with a 10x faster base the friction forward and the base
    drive's force (800 N for robot + patient) backward."""
    problem, _, path, human = planned
    if head_limit is not None:
        human = dataclasses.replace(human, head_acceleration_m_s2=head_limit)
    robot = problem.placement.robot
    if head_limit is not None:
        robot = dataclasses.replace(robot, max_acceleration=10 * robot.max_acceleration)
    q_robot = path.waypoints[-1, path.layout.robot]
    extra = {"robot": robot, "q_robot": q_robot} if with_robot else {}
    q_carry = path.waypoints[-1, path.layout.human]
    res = base_travel_limits(human, q_carry, (1.0, 0.0), **extra)
    assert res.success and res.status is BaseTravelStatus.OK, res.message
    assert res.max_acceleration_m_s2 == min(res.forward_m_s2, res.backward_m_s2) > 0
    expected = {(None, False): "patient/head_acceleration", (20.0, False): "contact/back/friction",
                (None, True): "robot/base/y/acceleration", (20.0, True): "contact/back/friction"}[head_limit, with_robot]
    assert res.binding == expected, res.message
    if head_limit is not None and with_robot:
        assert res.binding_backward == "robot/base/y/torque"
    for a, name in ((res.forward_m_s2, res.binding_forward), (-res.backward_m_s2, res.binding_backward)):
        q, qd, qdd = travel_state(q_carry, res.direction, [0.0, a, 1.01 * a])
        rest, at, beyond = _row_slack(human, q, qd, qdd, name, robot, q_robot)
        scale = max(abs(rest), 1.0)
        assert abs(at) <= 1e-9 * scale, (name, at)
        assert beyond < -0.005 * rest, (name, beyond)
        # every other row holds at the bound
        for other in res.per_constraint:
            assert _row_slack(human, q[1:2], qd[1:2], qdd[1:2], other, robot, q_robot)[0] >= -1e-9 * scale, other
    # pure translation: the head accelerates exactly as the base
    q, qd, qdd = travel_state(q_carry, (0.6, 0.8), [1.7])
    np.testing.assert_allclose(human.head_acceleration(q, qd, qdd)[0], [1.7 * 0.6, 1.7 * 0.8], rtol=0, atol=1e-12)


def test_base_travel_infeasible_at_rest_is_a_status(planned):
    problem, opt, path, _ = planned
    heavy = HumanLimits.from_problem(dataclasses.replace(problem, N_min_N=5000.0), opt.d_back_m, opt.d_thigh_m)
    res = base_travel_limits(heavy, path.waypoints[-1, path.layout.human])
    assert not res.success and res.status is BaseTravelStatus.INFEASIBLE_AT_REST
    assert res.binding.endswith("normal_min") and res.max_acceleration_m_s2 == 0.0


# ---------------------------------------------------------------------------------------------
# robot dynamics
# ---------------------------------------------------------------------------------------------


def _pin_direct(robot, q, qd, qdd, pads):
    """pinocchio RNEA with external forces, set up here: pads = [(frame, F (3,), point (3,))] on the robot, world."""
    model = pin.buildModelFromUrdf(robot.urdf_path)
    model.gravity = pin.Motion(np.array([0.0, 0.0, -G]), np.zeros(3))
    data = model.createData()
    idx = np.array([model.joints[model.getJointId(n)].idx_q for n in robot.joint_names])

    def to_pin(x):
        out = np.zeros(model.nv)
        out[idx] = x
        return out

    qp = to_pin(q)
    pin.forwardKinematics(model, data, qp)
    fext = pin.StdVec_Force()
    for _ in range(model.njoints):
        fext.append(pin.Force.Zero())
    for frame, F, p in pads:
        jid = model.frames[model.getFrameId(frame)].parentJoint
        # world wrench about the joint origin, rotated into the joint frame
        oMi = data.oMi[jid]
        r = p - oMi.translation
        fext[jid] = fext[jid] + pin.Force(oMi.rotation.T @ F, oMi.rotation.T @ np.cross(r, F))
    return pin.rnea(model, data, qp, to_pin(qd), to_pin(qdd), fext)[idx]


def _pad_loads(problem, human, q_h, L, k):
    """The planner's PadLoads of knot/sample ``k`` (planning.verify's construction, re-written here)."""
    placement = problem.placement
    p_b, p_t = contact_points(human.human, q_h, human.d_back_m, human.d_thigh_m)
    F_b, F_t = contact_force_vectors(q_h, L)
    hs = placement.head_side
    return [PadLoad(side=side, force_N=(0.0, -hs * F[k, 0], -F[k, 1]), point_world_m=tuple(placement.to_world(p[k, 0], p[k, 1])))
            for side, p, F in ((placement.back_side, p_b, F_b), (placement.thigh_side, p_t, F_t))]


def test_rnea_at_rest_is_the_static_load_and_the_tree_walks_gravity(planned):
    problem, _, path, human = planned
    robot = problem.placement.robot
    s = np.linspace(0.0, 1.0, 9)
    P = path(s)
    q, q_h, zero = P[:, path.layout.robot], P[:, path.layout.human], np.zeros((s.size, robot.n_dof))
    L = human.loads(q_h, np.zeros_like(q_h), np.zeros_like(q_h))
    tau = inverse_dynamics(robot, q, zero, zero, pad_wrenches_from_loads(human, q_h, L))
    S = SampledTrajectory(t=np.arange(s.size, dtype=float), position=P, velocity=np.zeros_like(P), acceleration=np.zeros_like(P))
    report = verify_samples(S, robot, path.layout, human, checks=("torque",))
    worst = {name: 0.0 for name in report.checks}
    for k in range(s.size):
        rep = joint_loads(robot, q[k], _pad_loads(problem, human, q_h, L, k))
        np.testing.assert_allclose(tau[k], rep.tau, rtol=0, atol=1e-9 * np.abs(rep.tau).max())
        for name, u in rep.utilization.items():
            worst[name] = max(worst[name], u)
    # the verification's torque and motor checks are the static utilization at rest (their worst over the samples)
    for name, u in worst.items():
        if name in report.checks:
            c = report.checks[name]
            assert c.value / c.limit == pytest.approx(u, rel=1e-9, abs=1e-12), name
    assert any(n.endswith("/motor_torque") for n in report.checks) and "robot/base/x/torque" in report.checks
    # robot alone: RNEA at rest is the tree walk's gravity torque, also for random configurations of the base
    rng = np.random.default_rng(3)
    qr = rng.uniform(np.maximum(robot.lower, -2.0), np.minimum(robot.upper, 2.0), (6, robot.n_dof))
    g = gravity_torques(robot, qr)
    np.testing.assert_allclose(inverse_dynamics(robot, qr, 0 * qr, 0 * qr), g, rtol=0, atol=1e-9 * np.abs(g).max())


def test_torque_coefficients_are_exact_against_direct_rnea(planned):
    """``A s̈ + B ṡ² + C`` equals RNEA with the pad wrenches of the moving patient at random (s, ṡ, s̈)."""
    problem, _, path, human = planned
    robot = problem.placement.robot
    rng = np.random.default_rng(7)
    s = np.sort(rng.uniform(0.0, 1.0, 12))
    sd, sdd = rng.uniform(0.0, 2.0, s.size), rng.uniform(-4.0, 4.0, s.size)
    A, B, C = torque_coefficients(path, robot, human, s)
    P, dP, ddP = (path(s, k) for k in range(3))
    qd, qdd = dP * sd[:, None], dP * sdd[:, None] + ddP * sd[:, None] ** 2
    rb, hb = path.layout.robot, path.layout.human
    L = human.loads(P[:, hb], qd[:, hb], qdd[:, hb])
    direct = np.array([_pin_direct(robot, P[k, rb], qd[k, rb], qdd[k, rb],
                                   [(robot.pads[pl.side].frame, np.array(pl.force_N), np.array(pl.point_world_m))
                                    for pl in _pad_loads(problem, human, P[:, hb], L, k)]) for k in range(s.size)])
    scale = np.abs(direct).max()
    np.testing.assert_allclose(A * sdd[:, None] + B * sd[:, None] ** 2 + C, direct, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(inverse_dynamics(robot, P[:, rb], qd[:, rb], qdd[:, rb], pad_wrenches_from_loads(human, P[:, hb], L)),
                               direct, rtol=0, atol=1e-9 * scale)
    assert np.abs(A * sdd[:, None] + B * sd[:, None] ** 2).max() > 1.0  # the dynamic part is there (N·m)


@pytest.fixture(scope="module")
def torque_limited(planned):
    """Fast kinematic limits, a loose head bound, and a hip-pitch drive of 650 N·m (static need ~573 N·m)."""
    problem, _, path, human = planned
    robot = problem.placement.robot
    effort = robot.max_effort.copy()
    effort[robot.joint_index("hip_pitch")] = 650.0
    weak = dataclasses.replace(robot, max_velocity=10 * robot.max_velocity, max_acceleration=10 * robot.max_acceleration,
                               max_effort=effort)
    loose = dataclasses.replace(human, head_acceleration_m_s2=50.0)
    return weak, loose, retime(path, weak, loose), retime(path, weak, loose, RetimeSettings(torque=False))


def test_torque_limited_retiming_is_time_optimal_and_without_it_the_torque_fails(planned, torque_limited):
    _, _, path, _ = planned
    robot, human, res, free = torque_limited
    assert res.success and res.status is RetimeStatus.OK, res.message
    clean = verify_trajectory(res.trajectory, robot, path.layout, human, dt=5e-4, checks=ALL)
    assert clean.success, clean.message
    faster = verify_trajectory(TimeScaled(res.trajectory, 1.03), robot, path.layout, human, dt=5e-4, checks=ALL)
    assert "robot/torso/hip_pitch/torque" in faster.violated, faster.message
    # without the torque rows toppra is faster and the dense RNEA check names the joint and the time
    assert free.duration_s < res.duration_s and not free.success
    worst = free.check.checks["robot/torso/hip_pitch/torque"]
    assert not worst.ok and f"t = {worst.time_s:.4f} s" in worst.describe()
    rb, hb = path.layout.robot, path.layout.human
    x = [free.trajectory(worst.time_s, k) for k in range(3)]
    L = human.loads(x[0][:, hb], x[1][:, hb], x[2][:, hb])
    tau = inverse_dynamics(robot, x[0][:, rb], x[1][:, rb], x[2][:, rb], pad_wrenches_from_loads(human, x[0][:, hb], L))
    j = robot.joint_index("hip_pitch")
    assert abs(tau[0, j]) == pytest.approx(worst.value, rel=1e-9) and abs(tau[0, j]) > robot.max_effort[j]


def _head_com(model, q):
    """Head-neck centre of mass (n, 2), re-derived here: neck = hip + l3 u3, COM = neck + c4 u4."""
    def u(phi):
        return np.stack([np.cos(phi), np.sin(phi)], -1)

    return q[:, :2] + model.upper_body.length_m * u(q[:, 2]) + model.head.com_m * u(q[:, 5])


def test_head_bound_binds_and_holds_on_the_dense_check(planned):
    """Shipped robot, default 1 m/s² head bound: the head binds, the dense check holds, 3 % faster names it."""
    problem, _, path, human = planned
    robot = problem.placement.robot
    res = retime(path, robot, human)
    assert res.success, res.message
    rep = verify_trajectory(res.trajectory, robot, path.layout, human, dt=5e-4, checks=ALL)
    head = rep.checks["patient/head_acceleration"]
    assert rep.success and head.ok, rep.message
    assert head.value >= np.cos(np.pi / 16) * (1 - 0.005) * head.limit - 1e-9  # the polygon's worst direction still binds
    faster = verify_trajectory(TimeScaled(res.trajectory, 1.03), robot, path.layout, human, dt=5e-4, checks=ALL)
    assert "patient/head_acceleration" in faster.violated
    # the reported value: central differences of the re-derived head COM at the reported time
    h = 1e-5
    hb = path.layout.human
    pts = [_head_com(human.human, res.trajectory(head.time_s + k * h)[:, hb]) for k in (-1, 0, 1)]
    acc = (pts[2] - 2 * pts[1] + pts[0]) / h**2
    assert np.linalg.norm(acc) == pytest.approx(head.value, abs=1e-5)
    without = retime(path, robot, human, RetimeSettings(head_acceleration=False))
    assert without.status is RetimeStatus.OK and not without.success  # timed within what it was given; the check tells
    assert without.duration_s < res.duration_s and without.check.violated == ("patient/head_acceleration",)


def test_verification_limits_use_the_reference_closure(planned):
    problem, opt, path, _ = planned
    ref = verification_limits(problem, opt.d_back_m, opt.d_thigh_m, head_acceleration_m_s2=1.5)
    assert isinstance(ref.closure, ReferenceRecruitment) and ref.head_acceleration_m_s2 == 1.5
    passive = verification_limits(dataclasses.replace(problem, patient_mode="passive"), opt.d_back_m, opt.d_thigh_m)
    assert isinstance(passive.closure, PassiveHip)
    q = path(np.linspace(0.0, 1.0, 3000))[:, path.layout.human]
    zeros = np.zeros_like(q)
    t0 = time.perf_counter()
    s_ref = ref.squeeze_N(q)
    elapsed = time.perf_counter() - t0
    family = load_family(problem.human, q, zeros, zeros, opt.d_back_m, opt.d_thigh_m)
    query = LoadQuery(q=q, qd=zeros, qdd=zeros, d_b=np.full(len(q), opt.d_back_m), d_t=np.full(len(q), opt.d_thigh_m), mu=problem.mu)
    np.testing.assert_array_equal(s_ref, ReferenceRecruitment().squeeze_N(problem.human, query, family))
    assert np.all(np.isfinite(s_ref)) and elapsed < 30.0  # vectorized (a per-sample loop would take minutes); bench has the timing


def test_torque_failure_at_rest_is_a_status_naming_the_joint(planned):
    """A hip-pitch drive weaker than the static load (~573 N·m): toppra cannot even hold the path; the status says which joint."""
    problem, _, path, human = planned
    robot = problem.placement.robot
    effort = robot.max_effort.copy()
    effort[robot.joint_index("hip_pitch")] = 400.0
    res = retime(path, dataclasses.replace(robot, max_effort=effort), human)
    assert res.status is RetimeStatus.UNCONTROLLABLE and not res.success and res.trajectory is None
    assert "robot/torso/hip_pitch/torque at rest" in res.message and np.isnan(res.duration_s)
