"""Forward kinematics, frame Jacobians and gravity torques of a :class:`RobotModel`.

The tree walk is written once (``_forward``, ``_jacobian``, ``_gravity``) against a tiny
array-operations backend. ``_NumpyOps`` runs it on float64 arrays with a leading batch axis
(``q`` of shape ``(n_samples, n_dof)``; a single ``(n_dof,)`` configuration is a batch of one),
``_CasadiOps`` runs the same code on ``casadi.SX`` symbols to build the named functions
``fk_<frame>``, ``jac_<frame>`` and ``gravity``. There is no second copy of the equations.

Conventions
-----------
* Poses are world (root-link) frame: ``p`` (m) is the frame origin, ``R`` the rotation whose
  columns are the frame axes in world coordinates (``R = R_world_frame``).
* Jacobians are ``(6, n_dof)``, world-aligned (pinocchio's ``LOCAL_WORLD_ALIGNED``): rows 0-2
  give the linear velocity of the frame origin (or of a given point rigidly attached to the
  frame) in world axes, rows 3-5 the angular velocity in world axes: ``[v; w] = J qd``.
* Gravity torques ``tau_g(q)`` (N·m or N, shape ``(n_dof,)``) are the joint efforts that hold the
  robot still against gravity ``(0, 0, -G)``: ``tau_g = sum_i J_com_i^T m_i (0, 0, G)``, the
  ``g(q)`` of ``M qdd + C qd + g = tau`` (pinocchio ``rnea(q, 0, 0)``).
"""

from __future__ import annotations

import math
import re
import weakref

import casadi as ca
import numpy as np

from transfer_planner.conventions import G
from transfer_planner.errors import InputError
from transfer_planner.robot.model import RobotModel

__all__ = [
    "frame_pose",
    "frame_poses",
    "frame_jacobian",
    "frame_kinematics",
    "gravity_torques",
    "build_fk_function",
    "build_jacobian_function",
    "build_gravity_function",
    "build_joint_torque_function",
    "build_kinematics_function",
    "joint_torques",
    "casadi_name",
]


# ---------------------------------------------------------------------------------------------
# backends
# ---------------------------------------------------------------------------------------------


class _NumpyOps:
    """Batched float64 backend: vectors ``(N, 3)``, rotations ``(N, 3, 3)``, scalars ``(N,)``."""

    def __init__(self, q: np.ndarray):
        self.q = q  # (N, n_dof)
        self.N = q.shape[0]
        self.eye = np.tile(np.eye(3), (self.N, 1, 1))
        self.zero = np.zeros((self.N, 3))

    def joint(self, j):
        return self.q[:, j]

    @staticmethod
    def revolute(R0, A, B, qj):
        s = np.sin(qj)[:, None, None]
        c = np.cos(qj)[:, None, None]
        return R0 + s * A + (1.0 - c) * B

    @staticmethod
    def scale(v, s):
        return v[None, :] * s[:, None]

    @staticmethod
    def mm(A, B):
        return A @ B

    @staticmethod
    def mv(A, v):
        return A @ v if v.ndim == 1 else (A @ v[..., None])[..., 0]

    def jacobian(self, revolute: dict, prismatic: dict, target, n_dof: int):
        target = np.broadcast_to(target, (self.N, 3))
        J = np.zeros((self.N, 6, n_dof))
        if revolute:
            cols = list(revolute)
            w = np.stack([revolute[j][0] for j in cols], axis=-1)  # (N, 3, m)
            r = target[..., None] - np.stack([revolute[j][1] for j in cols], axis=-1)
            J[:, 0, cols] = w[:, 1] * r[:, 2] - w[:, 2] * r[:, 1]
            J[:, 1, cols] = w[:, 2] * r[:, 0] - w[:, 0] * r[:, 2]
            J[:, 2, cols] = w[:, 0] * r[:, 1] - w[:, 1] * r[:, 0]
            J[:, 3:, cols] = w
        for j, a in prismatic.items():
            J[:, :3, j] = a
        return J

    @staticmethod
    def jtw(J, w):
        return np.einsum("nij,ni->nj", J, np.broadcast_to(w, (J.shape[0], 6)))

    def vector(self, entries: dict, n_dof: int):
        out = np.zeros((self.N, n_dof))
        for j, x in entries.items():
            out[:, j] = x
        return out

    @staticmethod
    def comp(v, k):
        return v[:, k]


class _SingleOps:
    """Unbatched float64 backend for one configuration (lower overhead): vectors ``(3,)``."""

    def __init__(self, q: np.ndarray):
        self.q = [float(x) for x in q]
        self.eye = np.eye(3)
        self.zero = np.zeros(3)

    def joint(self, j):
        return self.q[j]

    @staticmethod
    def revolute(R0, A, B, qj):
        return R0 + math.sin(qj) * A + (1.0 - math.cos(qj)) * B

    @staticmethod
    def scale(v, s):
        return v * s

    @staticmethod
    def mm(A, B):
        return A @ B

    @staticmethod
    def mv(A, v):
        return A @ v

    @staticmethod
    def jacobian(revolute: dict, prismatic: dict, target, n_dof: int):
        J = np.zeros((6, n_dof))
        if revolute:
            cols = list(revolute)
            w = np.array([revolute[j][0] for j in cols]).T  # (3, m)
            r = target[:, None] - np.array([revolute[j][1] for j in cols]).T
            J[0, cols] = w[1] * r[2] - w[2] * r[1]
            J[1, cols] = w[2] * r[0] - w[0] * r[2]
            J[2, cols] = w[0] * r[1] - w[1] * r[0]
            J[3:, cols] = w
        for j, a in prismatic.items():
            J[:3, j] = a
        return J

    @staticmethod
    def jtw(J, w):
        return J.T @ w

    @staticmethod
    def vector(entries: dict, n_dof: int):
        out = np.zeros(n_dof)
        for j, x in entries.items():
            out[j] = x
        return out

    @staticmethod
    def comp(v, k):
        return v[k]


class _CasadiOps:
    """Symbolic backend: ``casadi.SX`` column vectors ``(3, 1)`` and matrices ``(3, 3)``."""

    def __init__(self, q):
        self.q = q  # SX (n_dof, 1)
        self.eye = ca.SX.eye(3)
        self.zero = ca.SX.zeros(3, 1)

    def joint(self, j):
        return self.q[j]

    @staticmethod
    def revolute(R0, A, B, qj):
        return ca.DM(R0) + ca.sin(qj) * ca.DM(A) + (1.0 - ca.cos(qj)) * ca.DM(B)

    @staticmethod
    def scale(v, s):
        return ca.DM(v) * s

    @staticmethod
    def mm(A, B):
        return ca.mtimes(A if isinstance(A, (ca.SX, ca.MX)) else ca.DM(A), B if isinstance(B, (ca.SX, ca.MX)) else ca.DM(B))

    @staticmethod
    def mv(A, v):
        return ca.mtimes(A, v if isinstance(v, (ca.SX, ca.MX)) else ca.DM(v))

    @staticmethod
    def jacobian(revolute: dict, prismatic: dict, target, n_dof: int):
        columns = []
        for j in range(n_dof):
            if j in revolute:
                w, p = revolute[j]
                columns.append(ca.vertcat(ca.cross(w, target - p), w))
            elif j in prismatic:
                columns.append(ca.vertcat(prismatic[j], ca.SX.zeros(3, 1)))
            else:
                columns.append(ca.SX.zeros(6, 1))
        return ca.horzcat(*columns)

    @staticmethod
    def jtw(J, w):
        return ca.mtimes(J.T, w)

    @staticmethod
    def vector(entries: dict, n_dof: int):
        return ca.vertcat(*[entries.get(j, ca.SX(0)) for j in range(n_dof)])

    @staticmethod
    def comp(v, k):
        return v[k]


# ---------------------------------------------------------------------------------------------
# constants derived from the model (cached per model object; the model itself is frozen)
# ---------------------------------------------------------------------------------------------

_CONSTANTS: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()
"""model -> constants; an entry goes with its model (models compare and hash by identity)."""


def _constants(model: RobotModel):
    hit = _CONSTANTS.get(model)
    if hit is not None:
        return hit
    n = len(model.node_names)
    R0 = model.node_origin[:, :3, :3]
    p0 = model.node_origin[:, :3, 3]
    A = np.zeros((n, 3, 3))
    B = np.zeros((n, 3, 3))
    prism = np.zeros((n, 3))
    for i in range(n):
        a = model.node_axis[i]
        K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
        A[i] = R0[i] @ K
        B[i] = R0[i] @ K @ K
        prism[i] = R0[i] @ a
    # subtree membership: sub[j, i] = node i is in the subtree rooted at node j
    sub = np.eye(n, dtype=bool)
    for i in range(n - 1, -1, -1):
        parent = model.node_parent[i]
        if parent >= 0:
            sub[parent] |= sub[i]
    subtree_mass = sub.astype(float) @ model.link_mass
    consts = dict(
        R0=R0, p0=p0, A=A, B=B, prism=prism, sub=sub, subtree_mass=subtree_mass,
        parent=[int(x) for x in model.node_parent], q_index=[int(x) for x in model.node_q_index],
        axis=[model.node_axis[i] for i in range(n)], ancestors={}, needed={},
    )
    _CONSTANTS[model] = consts
    return consts


def _ancestors(model: RobotModel, frame: str) -> list[int]:
    """Nodes from the root to ``frame`` (cached per model)."""
    cache = _constants(model)["ancestors"]
    hit = cache.get(frame)
    if hit is None:
        hit = cache[frame] = [int(i) for i in model.ancestors(frame)]
    return hit


def _needed_nodes(model: RobotModel, frames) -> list[int]:
    """Nodes on the paths from the root to ``frames`` (all nodes when ``frames`` is None)."""
    if frames is None:
        return list(range(len(model.node_names)))
    key = tuple(frames)
    cache = _constants(model)["needed"]
    hit = cache.get(key)
    if hit is None:
        needed = set()
        for f in key:
            needed.update(_ancestors(model, f))
        hit = cache[key] = sorted(needed)
    return hit


# ---------------------------------------------------------------------------------------------
# the tree walk, written once
# ---------------------------------------------------------------------------------------------


def _forward(model: RobotModel, ops, nodes):
    """World poses of the child links of ``nodes`` (topologically sorted): dict node -> (R, p)."""
    c = _constants(model)
    poses = {}
    parents, q_index, kinds = c["parent"], c["q_index"], model.node_types
    R0, p0 = c["R0"], c["p0"]
    for i in nodes:
        parent = parents[i]
        Rp, pp = (ops.eye, ops.zero) if parent < 0 else poses[parent]
        kind = kinds[i]
        if kind == "revolute":
            R_local = ops.revolute(R0[i], c["A"][i], c["B"][i], ops.joint(q_index[i]))
            p_local = p0[i]
        elif kind == "prismatic":
            R_local = R0[i]
            p_local = ops.scale(c["prism"][i], ops.joint(q_index[i])) + p0[i]
        else:
            R_local = R0[i]
            p_local = p0[i]
        poses[i] = (ops.mm(Rp, R_local), pp + ops.mv(Rp, p_local))
    return poses


def _pose_of(model: RobotModel, ops, poses, frame: str):
    i = model.frame_node(frame)
    return (ops.eye, ops.zero) if i < 0 else poses[i]


def _jacobian(model: RobotModel, ops, poses, frame: str, point=None):
    """World-aligned 6×n Jacobian of ``frame`` at its origin or at ``point`` (world coordinates)."""
    c = _constants(model)
    R_f, p_f = _pose_of(model, ops, poses, frame)
    target = p_f if point is None else point
    revolute, prismatic = {}, {}
    for i in _ancestors(model, frame):
        j = c["q_index"][i]
        if j < 0:
            continue
        R_i, p_i = poses[i]
        axis_world = ops.mv(R_i, c["axis"][i])
        if model.node_types[i] == "revolute":
            revolute[j] = (axis_world, p_i)
        else:
            prismatic[j] = axis_world
    return ops.jacobian(revolute, prismatic, target, model.n_dof)


def _gravity(model: RobotModel, ops, poses):
    """Gravity torques ``tau_g`` (see module docstring) by subtree mass moments."""
    c = _constants(model)
    n = len(model.node_names)
    # mass-weighted centre of mass of every link, then subtree sums (children after parents)
    mc = {}
    for i in range(n):
        R_i, p_i = poses[i]
        m = model.link_mass[i]
        mc[i] = (p_i + ops.mv(R_i, model.link_com[i])) * float(m) if m > 0 else None
    sub_mc = dict(mc)
    for i in range(n - 1, -1, -1):
        parent = int(model.node_parent[i])
        if parent >= 0 and sub_mc[i] is not None:
            sub_mc[parent] = sub_mc[i] if sub_mc[parent] is None else sub_mc[parent] + sub_mc[i]
    tau = {}
    for i in range(n):
        j = int(model.node_q_index[i])
        if j < 0 or sub_mc[i] is None:
            continue
        R_i, p_i = poses[i]
        axis_world = ops.mv(R_i, model.node_axis[i])
        if model.node_types[i] == "revolute":
            r = sub_mc[i] - p_i * float(c["subtree_mass"][i])  # sum_k m_k (c_k - p_joint)
            # axis . (r x (0, 0, G)) = G (a_x r_y - a_y r_x)
            tau[j] = G * (ops.comp(axis_world, 0) * ops.comp(r, 1) - ops.comp(axis_world, 1) * ops.comp(r, 0))
        else:
            tau[j] = ops.comp(axis_world, 2) * float(G * c["subtree_mass"][i])
    return ops.vector(tau, model.n_dof)


def _loaded_torques(model: RobotModel, ops, poses, wrenches):
    """``tau = tau_g(q) - sum_k J_k(q)^T w_k``: efforts holding the robot still under external wrenches.

    ``wrenches`` is a sequence of ``(frame, w, point)``: ``w = [F; M]`` (6,) is the wrench the
    environment exerts on the robot (force N and moment N·m, world axes) applied at ``point``
    (world, m; ``None`` = the frame origin).
    """
    tau = _gravity(model, ops, poses)
    for frame, w, point in wrenches:
        tau = tau - ops.jtw(_jacobian(model, ops, poses, frame, point), w)
    return tau


# ---------------------------------------------------------------------------------------------
# numpy API
# ---------------------------------------------------------------------------------------------


def _backend(model: RobotModel, q):
    """Numpy backend for ``q`` and whether ``q`` was a single configuration."""
    q = model.check_q(q)
    if q.ndim == 1:
        return _SingleOps(q), True
    return _NumpyOps(q), False


def frame_poses(model: RobotModel, q, frames=None) -> dict:
    """World poses of several frames.

    Parameters
    ----------
    model : RobotModel
    q : array_like, shape (n_dof,) or (n_samples, n_dof)
        Joint positions, rad or m.
    frames : sequence of str, optional
        Link names; default all links.

    Returns
    -------
    dict
        ``frame -> (p, R)`` with ``p`` of shape (3,) [or (n_samples, 3)], m, and ``R`` of shape
        (3, 3) [or (n_samples, 3, 3)].
    """
    ops, _ = _backend(model, q)
    frames = list(model.link_names if frames is None else frames)
    poses = _forward(model, ops, _needed_nodes(model, frames))
    out = {}
    for f in frames:
        R, p = _pose_of(model, ops, poses, f)
        out[f] = (p, R)
    return out


def frame_pose(model: RobotModel, q, frame: str):
    """World pose ``(p, R)`` of one frame (shapes as in :func:`frame_poses`)."""
    return frame_poses(model, q, [frame])[frame]


def frame_kinematics(model: RobotModel, q, frames) -> dict:
    """Poses and world-aligned Jacobians of ``frames`` from one tree walk.

    Parameters
    ----------
    model : RobotModel
    q : array_like, shape (n_dof,) or (n_samples, n_dof)
        Joint positions, rad or m.
    frames : sequence of str
        Link names.

    Returns
    -------
    dict
        ``frame -> (p, R, J)``: ``p`` (3,) m, ``R`` (3, 3), ``J`` (6, n_dof) (with a leading
        ``n_samples`` axis for batched ``q``); ``J`` rows are ``[v; w]`` in world axes.
    """
    ops, _ = _backend(model, q)
    poses = _forward(model, ops, _needed_nodes(model, frames))
    out = {}
    for f in frames:
        R, p = _pose_of(model, ops, poses, f)
        out[f] = (p, R, _jacobian(model, ops, poses, f))
    return out


def frame_jacobian(model: RobotModel, q, frame: str, point_world=None) -> np.ndarray:
    """World-aligned frame Jacobian.

    Parameters
    ----------
    model : RobotModel
    q : array_like, shape (n_dof,) or (n_samples, n_dof)
        Joint positions, rad or m.
    frame : str
        Link name.
    point_world : array_like, shape (3,) or (n_samples, 3), optional
        Point rigidly attached to ``frame``, world coordinates (m), whose linear velocity rows
        0-2 give; default the frame origin.

    Returns
    -------
    ndarray, shape (6, n_dof) or (n_samples, 6, n_dof)
        ``[v; w] = J qd`` with ``v`` (m/s) and ``w`` (rad/s) in world axes.
    """
    ops, single = _backend(model, q)
    poses = _forward(model, ops, _needed_nodes(model, [frame]))
    point = None
    if point_world is not None:
        point = np.asarray(point_world, dtype=float)
        point = point.reshape(3) if single else np.broadcast_to(point, (ops.N, 3))
    return _jacobian(model, ops, poses, frame, point)


def gravity_torques(model: RobotModel, q) -> np.ndarray:
    """Joint efforts that hold the robot still against gravity.

    Parameters
    ----------
    model : RobotModel
    q : array_like, shape (n_dof,) or (n_samples, n_dof)
        Joint positions, rad or m.

    Returns
    -------
    ndarray, shape (n_dof,) or (n_samples, n_dof)
        ``tau_g``, N·m (revolute) or N (prismatic); equals pinocchio ``rnea(q, 0, 0)``.
    """
    ops, _ = _backend(model, q)
    return _gravity(model, ops, _forward(model, ops, _needed_nodes(model, None)))


def joint_torques(model: RobotModel, q, wrenches) -> np.ndarray:
    """Static joint efforts under gravity and external wrenches: ``tau = tau_g(q) - sum_k J_k^T w_k``.

    Parameters
    ----------
    model : RobotModel
    q : array_like, shape (n_dof,) or (n_samples, n_dof)
        Joint positions, rad or m.
    wrenches : sequence of (str, array_like, array_like or None)
        ``(frame, w, point_world)``: ``w = [F; M]`` shape (6,) [or (n_samples, 6)] is the wrench
        the environment exerts **on the robot** (N, N·m, world axes), applied at ``point_world``
        (shape (3,) [or (n_samples, 3)], m, world; ``None`` = frame origin). A patient lying on a
        pad pushes down: ``F_z < 0``.

    Returns
    -------
    ndarray, shape (n_dof,) or (n_samples, n_dof)
        Efforts the joints must supply, N·m or N (pinocchio ``rnea(q, 0, 0, fext)``).
    """
    ops, single = _backend(model, q)
    poses = _forward(model, ops, _needed_nodes(model, None))
    prepared = []
    for frame, w, point in wrenches:
        w = np.asarray(w, dtype=float)
        if w.shape[-1] != 6:
            raise InputError("wrench", w.shape, "expected [Fx, Fy, Fz, Mx, My, Mz] (N, N.m)")
        if point is not None:
            point = np.asarray(point, dtype=float)
            point = point.reshape(3) if single else np.broadcast_to(point, (ops.N, 3))
        prepared.append((frame, w, point))
    return _loaded_torques(model, ops, poses, prepared)


# ---------------------------------------------------------------------------------------------
# CasADi API (same tree walk on SX)
# ---------------------------------------------------------------------------------------------


def casadi_name(frame: str) -> str:
    """A frame name made safe for a casadi.Function name (non-identifier characters -> ``_``)."""
    return re.sub(r"\W", "_", frame)


def build_fk_function(model: RobotModel, frame: str) -> ca.Function:
    """``casadi.Function("fk_<frame>", [q], [p, R])``: world position (3×1, m) and rotation (3×3).

    Parameters
    ----------
    model : RobotModel
    frame : str
        Link name.
    """
    q = ca.SX.sym("q", model.n_dof)
    ops = _CasadiOps(q)
    poses = _forward(model, ops, _needed_nodes(model, [frame]))
    R, p = _pose_of(model, ops, poses, frame)
    return ca.Function(f"fk_{casadi_name(frame)}", [q], [p, R], ["q"], ["p", "R"])


def build_jacobian_function(model: RobotModel, frame: str) -> ca.Function:
    """``casadi.Function("jac_<frame>", [q], [J])``: world-aligned 6×n_dof Jacobian ``[v; w]``.

    Parameters
    ----------
    model : RobotModel
    frame : str
        Link name.
    """
    q = ca.SX.sym("q", model.n_dof)
    ops = _CasadiOps(q)
    poses = _forward(model, ops, _needed_nodes(model, [frame]))
    J = _jacobian(model, ops, poses, frame)
    return ca.Function(f"jac_{casadi_name(frame)}", [q], [J], ["q"], ["J"])


def build_gravity_function(model: RobotModel) -> ca.Function:
    """``casadi.Function("gravity", [q], [tau_g])``: gravity torques (n_dof×1, N·m or N).

    Parameters
    ----------
    model : RobotModel
    """
    q = ca.SX.sym("q", model.n_dof)
    ops = _CasadiOps(q)
    tau = _gravity(model, ops, _forward(model, ops, _needed_nodes(model, None)))
    return ca.Function("gravity", [q], [tau], ["q"], ["tau_g"])


def build_joint_torque_function(model: RobotModel, frames=None) -> ca.Function:
    """``casadi.Function("joint_torques", [q, w_<frame>...], [tau])``: static efforts under pad wrenches.

    ``tau = tau_g(q) - sum_k J_k(q)^T w_k`` with ``w_k = [F; M]`` (6×1, N and N·m, world axes)
    exerted on the robot at the origin of frame ``k``.

    Parameters
    ----------
    model : RobotModel
    frames : sequence of str, optional
        Frames carrying a wrench; default the two forearm pads (left, right).
    """
    frames = list(frames) if frames is not None else [model.pads[s].frame for s in ("left", "right")]
    q = ca.SX.sym("q", model.n_dof)
    ws = [ca.SX.sym(f"w_{casadi_name(f)}", 6) for f in frames]
    ops = _CasadiOps(q)
    tau = _loaded_torques(model, ops, _forward(model, ops, _needed_nodes(model, None)),
                          [(f, w, None) for f, w in zip(frames, ws)])
    return ca.Function("joint_torques", [q, *ws], [tau], ["q", *[f"w_{casadi_name(f)}" for f in frames]], ["tau"])


def build_kinematics_function(model: RobotModel, frames) -> ca.Function:
    """``casadi.Function("kinematics", [q], [p_<f>, R_<f>, J_<f>, ...])``: poses and Jacobians of ``frames``.

    One function for several frames (one tree walk, shared subexpressions): ``p`` 3×1 (m), ``R``
    3×3, ``J`` 6×n_dof world-aligned ``[v; w]``.

    Parameters
    ----------
    model : RobotModel
    frames : sequence of str
        Link names.
    """
    frames = list(frames)
    q = ca.SX.sym("q", model.n_dof)
    ops = _CasadiOps(q)
    poses = _forward(model, ops, _needed_nodes(model, frames))
    outs, names = [], []
    for f in frames:
        R, p = _pose_of(model, ops, poses, f)
        outs += [p, R, _jacobian(model, ops, poses, f)]
        names += [f"p_{casadi_name(f)}", f"R_{casadi_name(f)}", f"J_{casadi_name(f)}"]
    return ca.Function("kinematics", [q], outs, ["q"], names)
