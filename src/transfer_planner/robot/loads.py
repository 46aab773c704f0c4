"""Joint loads of the robot holding a patient: static torques and their utilization of the limits.

``tau = tau_g(q) - sum_k J_k(q)^T w_k`` (N·m or N), with ``w_k = [F; M]`` the wrench the patient
exerts **on** forearm pad ``k`` (world axes; a patient lying on the pads pushes down, ``F_z < 0``)
and ``J_k`` the world-aligned Jacobian at the contact point. ``tau`` is the effort each joint must
supply to hold the configuration still (pinocchio ``rnea(q, 0, 0, fext)``). If the mechanics
model gives the force the robot applies on the human, pass its negative.

Utilization ratios, named as constraints:

* ``robot/<group>/<joint>/torque = |tau_j| / effort_j`` (URDF effort; for a 2R coupled joint the
  sum of its two motors), for torso and arm joints;
* ``robot/<side>/<pair>/motor_torque = (|tau_1| + |tau_2|) / (2 * motor_torque_Nm)`` for each 2R
  coupled pair: the load of the more loaded of its two motors (``tau_m = (tau_1 ± tau_2) / 2``).

A ratio above 1 is an overload.
"""

from __future__ import annotations

import dataclasses
import types
from collections.abc import Mapping, Sequence

import numpy as np

from transfer_planner.errors import InputError
from transfer_planner.robot.kinematics import frame_pose, gravity_torques, joint_torques
from transfer_planner.robot.model import SIDES, RobotModel

__all__ = ["PadLoad", "JointLoadReport", "joint_loads"]


@dataclasses.dataclass(frozen=True, slots=True, kw_only=True)
class PadLoad:
    """Load the patient puts on one forearm pad.

    Attributes
    ----------
    side : str
        ``"left"`` or ``"right"``.
    force_N : tuple of float, shape (3,)
        Force exerted on the robot, world axes, N (e.g. ``(0, 0, -400)``).
    point_world_m : tuple of float, shape (3,), optional
        Application point, world frame, m; default the pad centre (frame origin). The support
        point on top of the pad is the physical one.
    moment_Nm : tuple of float, shape (3,)
        Moment about the application point, world axes, N·m (default zero).
    """

    side: str
    force_N: tuple[float, float, float]
    point_world_m: tuple[float, float, float] | None = None
    moment_Nm: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self):
        if self.side not in SIDES:
            raise InputError("PadLoad.side", self.side, f"expected one of {SIDES}")
        for name in ("force_N", "moment_Nm") + (("point_world_m",) if self.point_world_m is not None else ()):
            a = np.asarray(getattr(self, name), dtype=float)
            if a.shape != (3,) or not np.all(np.isfinite(a)):
                raise InputError(f"PadLoad.{name}", getattr(self, name), "expected 3 finite numbers")
            object.__setattr__(self, name, tuple(float(x) for x in a))


@dataclasses.dataclass(frozen=True, slots=True, kw_only=True)
class JointLoadReport:
    """Static joint loads and their utilization.

    Attributes
    ----------
    q : ndarray, shape (n_dof,)
        Configuration, rad or m.
    tau : ndarray, shape (n_dof,)
        Total joint efforts, N·m or N.
    tau_gravity : ndarray, shape (n_dof,)
        Part from the robot's own weight.
    tau_patient : ndarray, shape (n_dof,)
        Part from the pad loads (``tau - tau_gravity``).
    utilization : Mapping[str, float]
        Named ratios (see module docstring), ``>= 0``; above 1 is an overload.
    worst : str
        Name of the largest ratio.
    max_utilization : float
    within_limits : bool
        Every ratio ``<= 1``.
    """

    q: np.ndarray
    tau: np.ndarray
    tau_gravity: np.ndarray
    tau_patient: np.ndarray
    utilization: Mapping[str, float]
    worst: str
    max_utilization: float
    within_limits: bool


def joint_loads(model: RobotModel, q, loads: Sequence[PadLoad]) -> JointLoadReport:
    """Joint efforts holding ``q`` with the patient's load on the pads, and their utilization.

    Parameters
    ----------
    model : RobotModel
    q : array_like, shape (n_dof,)
        Joint positions, rad or m.
    loads : sequence of PadLoad
        At most one per side.

    Returns
    -------
    JointLoadReport
    """
    q = model.check_q(q)
    if q.ndim != 1:
        raise InputError("q", q.shape, f"expected shape ({model.n_dof},)")
    sides = [ld.side for ld in loads]
    if len(set(sides)) != len(sides):
        raise InputError("loads", sides, "at most one PadLoad per side")
    wrenches = []
    for ld in loads:
        frame = model.pads[ld.side].frame
        point = ld.point_world_m if ld.point_world_m is not None else frame_pose(model, q, frame)[0]
        wrenches.append((frame, np.r_[ld.force_N, ld.moment_Nm], point))
    tau = joint_torques(model, q, wrenches)
    tau_g = gravity_torques(model, q)
    util = {}
    for group in ("torso", "left", "right"):
        for name in model.groups[group]:
            j = model.joint_index(name)
            util[f"robot/{model.joint_label(name)}/torque"] = float(abs(tau[j]) / model.max_effort[j])
    for pair in model.coupled_pairs:
        j1, j2 = (model.joint_index(n) for n in pair.joints)
        group = model.group_of(pair.joints[0])
        util[f"robot/{group}/{model.short_name(pair.name, group)}/motor_torque"] = float(
            (abs(tau[j1]) + abs(tau[j2])) / (2.0 * pair.motor_torque_Nm))
    worst = max(util, key=util.get)
    return JointLoadReport(
        q=q.copy(), tau=tau, tau_gravity=tau_g, tau_patient=tau - tau_g,
        utilization=types.MappingProxyType(util), worst=worst, max_utilization=util[worst],
        within_limits=util[worst] <= 1.0,
    )
