"""Joint loads under the patient's weight: pinocchio RNEA with external forces, virtual work, utilization."""

import numpy as np
import pinocchio as pin
import pytest

from transfer_planner.errors import InputError
from transfer_planner.robot import (
    PadLoad,
    build_joint_torque_function,
    frame_pose,
    joint_loads,
    joint_torques,
    load_robot,
)

ROBOTS = ("nursing_robot", "nursing_robot_small")


def _random_q(model, rng):
    return rng.uniform(model.lower, model.upper) * np.r_[0.1, 0.1, np.ones(model.n_dof - 2)]


@pytest.mark.parametrize("name", ROBOTS)
def test_loads_match_pinocchio_with_external_forces(name):
    model = load_robot(name)
    pmodel = pin.buildModelFromUrdf(model.urdf_path)
    data = pmodel.createData()
    perm = np.array([pmodel.joints[pmodel.getJointId(n)].idx_q for n in model.joint_names])
    rng = np.random.default_rng(11)
    for _ in range(5):
        q = _random_q(model, rng)
        qp = np.zeros(pmodel.nq)
        qp[perm] = q
        pin.forwardKinematics(pmodel, data, qp)
        pin.updateFramePlacements(pmodel, data)
        fext = pin.StdVec_Force()
        for _ in range(pmodel.njoints):
            fext.append(pin.Force.Zero())
        loads = []
        for side in ("left", "right"):
            frame = model.pads[side].frame
            p, R = frame_pose(model, q, frame)
            point = p + R @ rng.uniform(-0.1, 0.1, 3)
            F, M = rng.normal(0, 300, 3), rng.normal(0, 20, 3)
            loads.append(PadLoad(side=side, force_N=tuple(F), moment_Nm=tuple(M), point_world_m=tuple(point)))
            jid = pmodel.frames[pmodel.getFrameId(frame)].parentJoint
            f_world = pin.Force(F, np.cross(point, F) + M)  # wrench about the world origin
            fext[jid] = fext[jid] + data.oMi[jid].actInv(f_world)
        tau_pin = pin.rnea(pmodel, data, qp, np.zeros(pmodel.nv), np.zeros(pmodel.nv), fext)[perm]
        report = joint_loads(model, q, loads)
        np.testing.assert_allclose(report.tau, tau_pin, atol=1e-9)
        np.testing.assert_allclose(report.tau_gravity + report.tau_patient, report.tau, atol=1e-12)


def test_contact_torque_is_virtual_work():
    """tau_patient_j = -F . d p_contact / d q_j (contact point fixed on the pad), central differences."""
    model = load_robot("nursing_robot")
    side, frame = "left", model.pads["left"].frame
    q = model.configuration("carry")
    p, R = frame_pose(model, q, frame)
    r_local = np.array([0.1, 0.0, model.pads[side].radius_m])  # on top of the pad, 0.1 m from its centre
    F = np.array([30.0, -20.0, -450.0])
    report = joint_loads(model, q, [PadLoad(side=side, force_N=tuple(F), point_world_m=tuple(p + R @ r_local))])
    h = 1e-6
    for j in range(model.n_dof):
        dq = np.zeros(model.n_dof)
        dq[j] = h
        (pp, Rp), (pm, Rm) = frame_pose(model, q + dq, frame), frame_pose(model, q - dq, frame)
        dp = ((pp + Rp @ r_local) - (pm + Rm @ r_local)) / (2 * h)
        assert report.tau_patient[j] == pytest.approx(-F @ dp, rel=1e-6, abs=1e-6)


def test_casadi_joint_torques_equal_numpy():
    model = load_robot("nursing_robot_small")
    fn = build_joint_torque_function(model)
    assert fn.name() == "joint_torques" and fn.name_in()[0] == "q"
    rng = np.random.default_rng(5)
    q = _random_q(model, rng)
    wl, wr = rng.normal(0, 100, 6), rng.normal(0, 100, 6)
    expected = joint_torques(model, q, [(model.pads["left"].frame, wl, None), (model.pads["right"].frame, wr, None)])
    np.testing.assert_allclose(np.array(fn(q, wl, wr)).ravel(), expected, atol=1e-10)


def test_utilization_names_and_ratios():
    model = load_robot("nursing_robot")
    q = model.configuration("carry")
    report = joint_loads(model, q, [PadLoad(side="left", force_N=(0, 0, -450)), PadLoad(side="right", force_N=(0, 0, -300))])
    u = report.utilization
    j = model.joint_index("left_shoulder_pitch")
    assert u["robot/left/shoulder_pitch/torque"] == pytest.approx(abs(report.tau[j]) / 500.0)
    j2 = model.joint_index("left_shoulder_roll")
    assert u["robot/left/shoulder/motor_torque"] == pytest.approx((abs(report.tau[j]) + abs(report.tau[j2])) / 500.0)
    assert "robot/torso/hip_pitch/torque" in u and not any(k.startswith("robot/base") for k in u)
    assert report.max_utilization == max(u.values()) and report.within_limits
    # pushing down on the pads loads the shoulders more than gravity alone
    assert abs(report.tau[j]) > abs(report.tau_gravity[j])
    with pytest.raises(InputError, match="side"):
        PadLoad(side="middle", force_N=(0, 0, -1))
