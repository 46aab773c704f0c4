"""Robot kinematics against pinocchio (independent twin), CasADi vs numpy, Jacobians vs finite differences.

Tolerances (see transfer_planner.conventions): 1e-9 against pinocchio (float64, same URDF),
TOL_CASADI_NUMPY between the two evaluations of the same tree walk, central differences with
h = 1e-6 to rtol TOL_FD_RTOL (atol 1e-8).
"""

import numpy as np
import pinocchio as pin
import pytest

from transfer_planner.conventions import TOL_CASADI_NUMPY, TOL_FD_RTOL
from transfer_planner.robot import (
    build_fk_function,
    build_gravity_function,
    build_jacobian_function,
    frame_jacobian,
    frame_kinematics,
    frame_pose,
    frame_poses,
    gravity_torques,
    load_robot,
)

ROBOTS = ("nursing_robot", "nursing_robot_small")
TOL_PIN = 1e-9


@pytest.fixture(scope="module", params=ROBOTS)
def robot(request):
    model = load_robot(request.param)
    pmodel = pin.buildModelFromUrdf(model.urdf_path)
    # pinocchio orders joints its own way: map our q index -> pinocchio q index by name
    perm = np.array([pmodel.joints[pmodel.getJointId(n)].idx_q for n in model.joint_names])
    assert pmodel.nq == pmodel.nv == model.n_dof
    return model, pmodel, perm


def _random_q(model, rng, n):
    q = rng.uniform(model.lower, model.upper, size=(n, model.n_dof))
    base = model.group_indices("base")
    q[:, base[:2]] = rng.uniform(-2.0, 2.0, size=(n, 2))  # planar base within a few metres
    return q


def _to_pin(perm, q):
    qp = np.zeros(len(perm))
    qp[perm] = q
    return qp


def test_fk_and_jacobian_match_pinocchio(robot):
    model, pmodel, perm = robot
    data = pmodel.createData()
    rng = np.random.default_rng(0)
    frames = [*model.link_names]
    for q in _random_q(model, rng, 8):
        qp = _to_pin(perm, q)
        pin.forwardKinematics(pmodel, data, qp)
        pin.updateFramePlacements(pmodel, data)
        poses = frame_poses(model, q, frames)
        for f in frames:
            fid = pmodel.getFrameId(f)
            p, R = poses[f]
            np.testing.assert_allclose(p, data.oMf[fid].translation, atol=TOL_PIN, err_msg=f)
            np.testing.assert_allclose(R, data.oMf[fid].rotation, atol=TOL_PIN, err_msg=f)
            J_pin = pin.computeFrameJacobian(pmodel, data, qp, fid, pin.LOCAL_WORLD_ALIGNED)[:, perm]
            np.testing.assert_allclose(frame_jacobian(model, q, f), J_pin, atol=TOL_PIN, err_msg=f)


def test_gravity_matches_pinocchio_rnea(robot):
    model, pmodel, perm = robot
    data = pmodel.createData()
    zero = np.zeros(pmodel.nv)
    for q in _random_q(model, np.random.default_rng(1), 10):
        tau_pin = pin.rnea(pmodel, data, _to_pin(perm, q), zero, zero)[perm]
        np.testing.assert_allclose(gravity_torques(model, q), tau_pin, atol=TOL_PIN)


def test_total_mass_matches_pinocchio(robot):
    model, pmodel, _ = robot
    assert model.link_mass.sum() == pytest.approx(sum(i.mass for i in pmodel.inertias), abs=1e-12)


def test_casadi_equals_numpy(robot):
    model, _, _ = robot
    frames = [model.pads["left"].frame, model.pads["right"].frame, model.link_names[-1]]
    fk = {f: build_fk_function(model, f) for f in frames}
    jac = {f: build_jacobian_function(model, f) for f in frames}
    grav = build_gravity_function(model)
    assert grav.name() == "gravity" and fk[frames[0]].name() == f"fk_{frames[0]}"
    assert fk[frames[0]].name_out() == ["p", "R"] and jac[frames[0]].name_out() == ["J"]
    for q in _random_q(model, np.random.default_rng(2), 5):
        for f in frames:
            p, R = frame_pose(model, q, f)
            out = fk[f](q=q)
            np.testing.assert_allclose(np.array(out["p"]).ravel(), p, atol=TOL_CASADI_NUMPY)
            np.testing.assert_allclose(np.array(out["R"]), R, atol=TOL_CASADI_NUMPY)
            np.testing.assert_allclose(np.array(jac[f](q)), frame_jacobian(model, q, f), atol=TOL_CASADI_NUMPY)
        np.testing.assert_allclose(np.array(grav(q)).ravel(), gravity_torques(model, q), atol=TOL_CASADI_NUMPY)


def test_batch_equals_single(robot):
    model, _, _ = robot
    frames = [model.pads["left"].frame, model.pads["right"].frame]
    Q = _random_q(model, np.random.default_rng(3), 6)
    batch = frame_kinematics(model, Q, frames)
    tau = gravity_torques(model, Q)
    for k, q in enumerate(Q):
        single = frame_kinematics(model, q, frames)
        for f in frames:
            for a, b in zip(batch[f], single[f]):
                np.testing.assert_allclose(a[k], b, atol=1e-14)
        np.testing.assert_allclose(tau[k], gravity_torques(model, q), atol=1e-12)


def test_jacobian_matches_central_differences(robot):
    model, _, _ = robot
    frame = model.pads["left"].frame
    h = 1e-6
    for q in _random_q(model, np.random.default_rng(4), 3):
        J = frame_jacobian(model, q, frame)
        J_fd = np.zeros_like(J)
        _, R0 = frame_pose(model, q, frame)
        for j in range(model.n_dof):
            dq = np.zeros(model.n_dof)
            dq[j] = h
            (pp, Rp), (pm, Rm) = frame_pose(model, q + dq, frame), frame_pose(model, q - dq, frame)
            J_fd[:3, j] = (pp - pm) / (2 * h)
            W = (Rp - Rm) / (2 * h) @ R0.T  # skew(omega)
            J_fd[3:, j] = [W[2, 1], W[0, 2], W[1, 0]]
        np.testing.assert_allclose(J, J_fd, rtol=TOL_FD_RTOL, atol=1e-8)


def test_zero_configuration_geometry():
    """Known answer: at q = 0 the forearms are horizontal along +x at the documented height."""
    model = load_robot("nursing_robot")
    q = np.zeros(model.n_dof)
    for side, sign in (("left", 1), ("right", -1)):
        p, R = frame_pose(model, q, model.pads[side].frame)
        np.testing.assert_allclose(R, np.eye(3), atol=1e-12)
        # shoulder at (0.05, ±0.24, 1.24), upper arm 0.38 down, pad centre 0.30 along the forearm
        np.testing.assert_allclose(p, [0.05 + 0.30, sign * 0.24, 1.24 - 0.38], atol=1e-12)
