"""Robot link dynamics with the patient on the pads: inverse dynamics and its coefficients along a path.

Link dynamics come from pinocchio (``pin.rnea``: recursive Newton–Euler on the URDF, a maintained
rigid-body library), with our ``q`` order (``robot.joint_names``) mapped to pinocchio's by joint
name. The joint efforts of the robot carrying the patient are

    tau = M(q) qdd + h(q, qd) + tau_g(q) - sum_k J_k(q)^T w_k,

with ``w_k`` the wrench the patient exerts **on** pad ``k`` (world axes, at the contact point;
``robot.loads`` convention). The pad wrenches come from the patient's contact loads at the same
instant (``HumanLimits.loads``: D'Alembert inertia exact, closure quasi-static) through the
planner's own maps: ``mechanics.contact_points`` / ``contact_force_vectors`` (force on the person in
the patient plane) and ``RobotPlacement.to_world`` (patient plane → world; the force on the robot is
the negative, ``(0, -head_side F_x, -F_z)``) — as ``planning.verify`` does.

Along a fixed path ``p(s)`` (robot block ``p_r``, patient block ``p_h``), with ``qd = p' ṡ`` and
``qdd = p' s̈ + p'' ṡ²``: RNEA is affine in ``qdd`` and a quadratic form in ``qd``, and the pad
wrenches are linear in the contact loads, which are themselves ``a s̈ + b ṡ² + c``
(``retime.human_load_coefficients``). So, exactly,

    tau(s, ṡ, s̈) = A(s) s̈ + B(s) ṡ² + C(s),
    A = rnea(q, 0, p_r') - tau_g - J^T w[a],   B = rnea(q, p_r', p_r'') - tau_g - J^T w[b],
    C = tau_g - J^T w[c]                        (``torque_coefficients``),

the link part from pinocchio, the ``J^T w`` part from the package's tree walk (world-aligned point
Jacobians, ``robot.kinematics.frame_jacobian``, checked against pinocchio to 1e-9 in the tests)
batched over all gridpoints. ``C`` at rest is the static load of ``robot.loads.joint_loads``.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from types import SimpleNamespace

import numpy as np

from transfer_planner.conventions import G
from transfer_planner.errors import InputError
from transfer_planner.human.mechanics import contact_force_vectors, contact_points


@dataclass(frozen=True, slots=True, eq=False)
class PadWrench:
    """The wrench the patient exerts on one forearm pad, per sample.

    Attributes
    ----------
    side : str
        ``"left"`` or ``"right"``.
    force_N : ndarray, shape (n, 3)
        Force on the robot, world axes, N.
    point_m : ndarray, shape (n, 3)
        Application point (the contact on the body surface), world frame, m. No moment about it.
    """

    side: str
    force_N: np.ndarray
    point_m: np.ndarray


@dataclass(frozen=True, slots=True, eq=False)
class RobotDynamics:
    """pinocchio model of a ``RobotModel`` and the maps between the two.

    Attributes
    ----------
    robot : RobotModel
    model : pinocchio.Model
        Built from ``robot.urdf_path``, gravity ``(0, 0, -G)``.
    perm : ndarray of int, shape (n_dof,)
        pinocchio index of each of our joints (``q_pin[perm] = q``, ``tau = tau_pin[perm]``).
    pad_joint : dict
        pinocchio joint id carrying each side's pad frame.
    """

    robot: object
    model: object
    perm: np.ndarray
    pad_joint: dict


@lru_cache(maxsize=8)
def _pinocchio_model(urdf_path: str):
    import pinocchio as pin

    model = pin.buildModelFromUrdf(urdf_path)
    model.gravity = pin.Motion(np.array([0.0, 0.0, -G]), np.zeros(3))
    return model


def robot_dynamics(robot) -> RobotDynamics:
    """The pinocchio twin of ``robot`` (model cached per URDF file; the link masses must agree)."""
    model = _pinocchio_model(str(robot.urdf_path))
    if model.nq != robot.n_dof or model.nv != robot.n_dof:
        raise InputError("robot.urdf", robot.urdf_path, f"pinocchio sees {model.nv} joints, the robot model {robot.n_dof}")
    mass = sum(model.inertias[i].mass for i in range(model.njoints))
    if abs(mass - float(np.sum(robot.link_mass))) > 1e-9 * max(mass, 1.0):
        raise InputError("robot.link_mass", float(np.sum(robot.link_mass)), f"must equal the URDF's total mass {mass:.6g} kg")
    perm = np.array([model.joints[model.getJointId(n)].idx_v for n in robot.joint_names], dtype=int)
    pads = {side: int(model.frames[model.getFrameId(robot.pads[side].frame)].parentJoint) for side in robot.pads}
    return RobotDynamics(robot=robot, model=model, perm=perm, pad_joint=pads)


def _rows(x, n_dof: int, field: str) -> np.ndarray:
    a = np.asarray(x, dtype=float)
    a = a[None] if a.ndim == 1 else a
    if a.ndim != 2 or a.shape[1] != n_dof or not np.all(np.isfinite(a)):
        raise InputError(field, a.shape, f"expected finite values of shape (n, {n_dof})")
    return a


def inverse_dynamics(robot, q, qd, qdd, pad_wrenches=()) -> np.ndarray:
    """Joint efforts ``tau`` (n, n_dof), N·m or N: pinocchio RNEA with the pad wrenches as external forces.

    Parameters
    ----------
    robot : RobotModel
    q, qd, qdd : array_like, shape (n, n_dof) or (n_dof,)
        Our joint order, SI.
    pad_wrenches : sequence of PadWrench
        Forces the patient exerts on the pads (``pad_wrenches_from_loads``), ``n`` samples each.
    """
    import pinocchio as pin

    dyn = robot_dynamics(robot)
    n_dof = robot.n_dof
    q, qd, qdd = (_rows(x, n_dof, name) for x, name in ((q, "q"), (qd, "qd"), (qdd, "qdd")))
    n = q.shape[0]
    if qd.shape[0] != n or qdd.shape[0] != n:
        raise InputError("qd, qdd", (qd.shape, qdd.shape), f"expected {n} rows like q")
    model, perm = dyn.model, dyn.perm
    data = model.createData()
    loads = []
    for w in pad_wrenches:
        F, p = np.asarray(w.force_N, float).reshape(-1, 3), np.asarray(w.point_m, float).reshape(-1, 3)
        if F.shape[0] != n or p.shape[0] != n:
            raise InputError(f"pad_wrenches.{w.side}", F.shape, f"expected ({n}, 3) force and point")
        loads.append((dyn.pad_joint[w.side], F, np.cross(p, F)))  # moment about the world origin
    qp, vp, ap = (np.zeros((n, model.nv)) for _ in range(3))
    qp[:, perm], vp[:, perm], ap[:, perm] = q, qd, qdd
    fext = pin.StdVec_Force()
    for _ in range(model.njoints):
        fext.append(pin.Force.Zero())
    out = np.empty((n, n_dof))
    for i in range(n):
        if loads:
            pin.forwardKinematics(model, data, qp[i])
            for jid, _, _ in loads:
                fext[jid] = pin.Force.Zero()
            for jid, F, M in loads:
                fext[jid] = fext[jid] + data.oMi[jid].actInv(pin.Force(F[i], M[i]))
            tau = pin.rnea(model, data, qp[i], vp[i], ap[i], fext)
        else:
            tau = pin.rnea(model, data, qp[i], vp[i], ap[i])
        out[i] = tau[perm]
    return out


def link_coefficients(robot, q, dp, ddp) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Robot-only ``A = M p'``, ``B = M p'' + h(q, p')``, ``C = tau_g`` (n, n_dof) at path points (pinocchio RNEA)."""
    import pinocchio as pin

    dyn = robot_dynamics(robot)
    model, perm = dyn.model, dyn.perm
    data = model.createData()
    q, dp, ddp = (_rows(x, robot.n_dof, name) for x, name in ((q, "q"), (dp, "dp"), (ddp, "ddp")))
    n = q.shape[0]
    qp, dpp, ddpp = (np.zeros((n, model.nv)) for _ in range(3))
    qp[:, perm], dpp[:, perm], ddpp[:, perm] = q, dp, ddp
    zero = np.zeros(model.nv)
    A, B, C = (np.empty((n, robot.n_dof)) for _ in range(3))
    for i in range(n):
        g = pin.rnea(model, data, qp[i], zero, zero)
        A[i] = (pin.rnea(model, data, qp[i], zero, dpp[i]) - g)[perm]
        B[i] = (pin.rnea(model, data, qp[i], dpp[i], ddpp[i]) - g)[perm]
        C[i] = g[perm]
    return A, B, C


def pad_wrenches_from_loads(human, q_human, loads) -> tuple[PadWrench, PadWrench]:
    """The patient's pad wrenches for contact loads ``loads`` at patient postures ``q_human`` (n, 6).

    ``human`` is a ``HumanLimits`` with a ``placement`` (``planning.problem.RobotPlacement``);
    ``loads`` has ``N_back, f_back, N_thigh, f_thigh`` (each (n,), N; e.g. ``HumanLimits.loads``).
    Linear in the loads: coefficient loads give coefficient wrenches.
    """
    placement = human.placement
    if placement is None:
        raise InputError("human_limits.placement", None, "the robot's pad wrenches need where the patient lies (RobotPlacement)")
    q_human = np.atleast_2d(np.asarray(q_human, dtype=float))
    points = contact_points(human.human, q_human, human.d_back_m, human.d_thigh_m)
    forces = contact_force_vectors(q_human, loads)
    hs = placement.head_side
    out = []
    for side, region, k in ((placement.back_side, "back", 0), (placement.thigh_side, "thigh", 1)):
        p, F = points[k], forces[k]
        F_robot = np.stack([np.zeros_like(F[:, 0]), -hs * F[:, 0], -F[:, 1]], -1)
        out.append(PadWrench(side=side, force_N=F_robot, point_m=placement.to_world(p[:, 0], p[:, 1])))
    return tuple(out)


def _point_jacobians(robot, q, wrenches) -> list[np.ndarray]:
    """World-aligned linear Jacobian (n, 3, n_dof) at each wrench's point (the package's batched tree walk)."""
    from transfer_planner.robot.kinematics import frame_jacobian

    return [np.atleast_3d(frame_jacobian(robot, q, robot.pads[w.side].frame, w.point_m))[:, :3, :] for w in wrenches]


def torque_coefficients(path, robot, human, gridpoints, *, dynamic: bool = True,
                        human_coefficients=None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``tau = A s̈ + B ṡ² + C`` (each (n, n_dof), N·m or N) of the robot carrying the patient along ``path``.

    ``human`` (``HumanLimits`` with a placement) adds the pad wrenches; ``None``: the robot alone.
    ``dynamic=False`` drops every inertial term (``A = B = 0``; ``C`` is the static load).
    ``human_coefficients``: ``retime.human_load_coefficients`` at the same gridpoints, if already computed.
    """
    from transfer_planner.timing.retime import LOAD_ROWS, human_load_coefficients

    lay = path.layout
    grid = np.atleast_1d(np.asarray(gridpoints, dtype=float))
    P, dP, ddP = (np.atleast_2d(path(grid, k)) for k in (0, 1, 2))
    q = P[:, lay.robot]
    if dynamic:
        A, B, C = link_coefficients(robot, q, dP[:, lay.robot], ddP[:, lay.robot])
    else:
        from transfer_planner.robot.kinematics import gravity_torques

        C = np.atleast_2d(gravity_torques(robot, q))
        A, B = np.zeros_like(C), np.zeros_like(C)
    if human is None:
        return A, B, C
    if not lay.with_human:
        raise InputError("path.layout", "no patient coordinates", "the pad wrenches need a path with the patient's q")
    qh = P[:, lay.human]
    parts = human_load_coefficients(path, human, grid, dynamic=dynamic) if human_coefficients is None else human_coefficients
    # the contact points (and so the Jacobians) depend on q only; the forces of each part are linear in its loads
    wrenches = [pad_wrenches_from_loads(human, qh, SimpleNamespace(**{name: x[:, k] for k, name in enumerate(LOAD_ROWS)}))
                for x in parts]
    jacobians = _point_jacobians(robot, q, wrenches[0])
    out = [A, B, C]
    for i, part in enumerate(wrenches):
        out[i] = out[i] - sum(np.einsum("nk,nkj->nj", w.force_N, J) for w, J in zip(part, jacobians))
    return tuple(out)


def torque_rows(robot) -> tuple[tuple[str, ...], np.ndarray, np.ndarray]:
    """``F tau <= g`` of the robot's torque limits: names (one per row), ``F`` (k, n_dof), ``g`` (k,).

    ``|tau_j| <= effort_j`` (two rows, ``robot/<group>/<joint>/torque``) for every joint whose effort
    is not implied by its coupled pair's motor rows (as in the planner's NLP), and per coupled pair
    ``±tau_1 ± tau_2 <= 2 motor_torque`` (four rows, ``robot/<side>/<pair>/motor_torque``).
    """
    names, F, g = [], [], []
    implied = {n for pair in robot.coupled_pairs for n in pair.joints
               if robot.max_effort[robot.joint_index(n)] >= 2.0 * pair.motor_torque_Nm * (1 - 1e-12)}
    for j, name in enumerate(robot.joint_names):
        if name in implied:
            continue
        for sign in (1.0, -1.0):
            row = np.zeros(robot.n_dof)
            row[j] = sign
            names.append(f"robot/{robot.joint_label(name)}/torque")
            F.append(row)
            g.append(float(robot.max_effort[j]))
    for pair in robot.coupled_pairs:
        j1, j2 = (robot.joint_index(n) for n in pair.joints)
        group = robot.group_of(pair.joints[0])
        for s1, s2 in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
            row = np.zeros(robot.n_dof)
            row[j1], row[j2] = s1, s2
            names.append(f"robot/{group}/{robot.short_name(pair.name, group)}/motor_torque")
            F.append(row)
            g.append(2.0 * pair.motor_torque_Nm)
    return tuple(names), np.array(F), np.array(g)
