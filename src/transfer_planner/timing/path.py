"""The geometric path the timing stage retimes: a C2 cubic spline through the plan's knots.

The plan's robot joint knots together with the patient's coordinates (``limits.PathLayout``),
interpolated by a C2 cubic spline (not-a-knot, ``scipy.interpolate.CubicSpline``) in a path
parameter ``s ∈ [0, 1]`` proportional to the cumulative chord length of the knots. Its own module
(re-exported by ``retime``) so that the planner's between-knot check (``planning.between``) uses
the same spline without importing toppra.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from transfer_planner.errors import InputError
from transfer_planner.human.posture import posture_to_q
from transfer_planner.timing.limits import PathLayout

__all__ = ["CubicPathSpline", "GeometricPath", "geometric_path", "plan_path"]


class CubicPathSpline:
    """``spline(s, order)`` → ``(n, dof)``: the not-a-knot cubic spline through ``(ss, waypoints)``
    and its first two derivatives in ``s`` (what ``toppra.SplineInterpolator`` evaluates: the same
    ``CubicSpline`` and its ``derivative()``s, so toppra can use it as its path)."""

    def __init__(self, ss: np.ndarray, waypoints: np.ndarray) -> None:
        from scipy.interpolate import CubicSpline

        self.ss_waypoints, self.waypoints = np.asarray(ss, dtype=float), np.asarray(waypoints, dtype=float)
        self.cspl = CubicSpline(self.ss_waypoints, self.waypoints, bc_type="not-a-knot")
        self.cspld = self.cspl.derivative()
        self.cspldd = self.cspld.derivative()

    def __call__(self, s, order: int = 0) -> np.ndarray:
        if order == 0:
            return self.cspl(s)
        if order == 1:
            return self.cspld(s)
        if order == 2:
            return self.cspldd(s)
        raise ValueError(f"invalid order {order}: 0, 1 or 2")




@dataclass(frozen=True, slots=True, eq=False)
class GeometricPath:
    """A C2 path through knots: ``spline(s, order)`` → ``(n, dof)`` for ``s ∈ [0, 1]``.

    Attributes
    ----------
    layout : PathLayout
    ss : ndarray, shape (K,)
        Path parameter of the knots (normalized cumulative chord length, rad and m mixed).
    waypoints : ndarray, shape (K, dof)
    spline : CubicPathSpline
    """

    layout: PathLayout
    ss: np.ndarray
    waypoints: np.ndarray
    spline: "CubicPathSpline"

    def __call__(self, s, order: int = 0) -> np.ndarray:
        return np.atleast_2d(self.spline(np.atleast_1d(np.asarray(s, dtype=float)), order))


def geometric_path(q_robot, q_human=None) -> GeometricPath:
    """Path through robot knots ``q_robot`` (K, n_robot) and patient knots ``q_human`` (K, 6) or ``None``.

    Consecutive duplicate knots are dropped; fewer than two distinct knots is an ``InputError``.
    """
    qr = np.atleast_2d(np.asarray(q_robot, dtype=float))
    parts = [qr]
    if q_human is not None:
        qh = np.atleast_2d(np.asarray(q_human, dtype=float))
        if qh.shape != (qr.shape[0], 6):
            raise InputError("path.q_human", qh.shape, f"expected ({qr.shape[0]}, 6): one patient state per robot knot")
        parts.append(qh)
    W = np.hstack(parts)
    if not np.all(np.isfinite(W)):
        raise InputError("path.knots", "non-finite values", "every knot coordinate must be finite")
    steps = np.linalg.norm(np.diff(W, axis=0), axis=1)
    keep = np.concatenate([[True], steps > 1e-12])
    W, steps = W[keep], steps[steps > 1e-12]
    if W.shape[0] < 2:
        raise InputError("path.knots", W.shape[0], "need at least two distinct knots")
    ss = np.concatenate([[0.0], np.cumsum(steps)])
    ss /= ss[-1]
    layout = PathLayout(n_robot=qr.shape[1], with_human=q_human is not None)
    return GeometricPath(layout=layout, ss=ss, waypoints=W, spline=CubicPathSpline(ss, W))


def plan_path(optimum) -> GeometricPath:
    """The path of a robot plan (``PlanOptimum`` with ``q_robot``): robot knots and the patient's ``q``."""
    if optimum.q_robot is None:
        raise InputError("plan.q_robot", None, "the plan has no robot joints (a human-only plan)")
    P, hip = optimum.posture_rad, optimum.hip_m
    return geometric_path(optimum.q_robot, posture_to_q(P[:, 0], P[:, 1], P[:, 2], P[:, 3], hip[:, 0], hip[:, 1]))
