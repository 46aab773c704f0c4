"""Baseline timing of a path: one fixed time law stretched uniformly until every limit holds.

``uniform_time_scaling(path, robot, human)`` plays the path with the minimum-jerk law
``s = σ(t / T)``, ``σ(τ) = 10τ³ - 15τ⁴ + 6τ⁵`` (rest to rest, zero acceleration at both ends), and
finds the shortest ``T``. With ``λ = 1 / T²`` every constraint of ``retime`` is linear in ``λ``
along the law: joint velocities ``p' σ' sqrt(λ)``, joint accelerations ``(p' σ'' + p'' σ'²) λ``
the contact loads ``(a σ'' + b σ'²) λ + c`` (``retime.human_load_coefficients``; quasi-static
closure, exact inertia), the robot torques ``(A σ'' + B σ'²) λ + C`` (``dynamics.torque_coefficients``:
link dynamics and pad wrenches) and the head acceleration ``(A_h σ'' + B_h σ'²) λ`` (its exact norm:
no polygon is needed here). So the largest admissible ``λ`` is a minimum over dense samples of ``τ`` —
exact, no search — taken with the same derating as ``retime`` and re-checked densely with
``verify.verify_trajectory``. It is the "(a) uniform time scaling" comparison for toppra's
time-optimal timing (which can never be slower).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from transfer_planner.errors import InputError
from transfer_planner.timing.limits import HumanLimits
from transfer_planner.timing.retime import GeometricPath, human_load_coefficients, human_load_rows


def _law(tau):
    """Minimum-jerk ``σ, σ', σ''`` (per unit ``τ``) at ``τ ∈ [0, 1]``."""
    return (10 * tau**3 - 15 * tau**4 + 6 * tau**5, 30 * tau**2 - 60 * tau**3 + 30 * tau**4, 60 * tau - 180 * tau**2 + 120 * tau**3)


@dataclass(frozen=True, slots=True, eq=False)
class UniformTrajectory:
    """``path`` played as ``s = σ(t / T)`` (``TimeParameterized``)."""

    path: GeometricPath
    duration_s: float

    @property
    def duration(self) -> float:
        return self.duration_s

    def __call__(self, t, order: int = 0) -> np.ndarray:
        T = self.duration_s
        tau = np.clip(np.atleast_1d(np.asarray(t, dtype=float)) / T, 0.0, 1.0)
        s, ds, dds = _law(tau)
        sd, sdd = ds / T, dds / T**2
        if order == 0:
            return self.path(s, 0)
        if order == 1:
            return self.path(s, 1) * sd[:, None]
        if order == 2:
            return self.path(s, 2) * sd[:, None] ** 2 + self.path(s, 1) * sdd[:, None]
        raise InputError("order", order, "allowed values are 0, 1, 2")


@dataclass(frozen=True, slots=True, eq=False)
class UniformResult:
    """Result of ``uniform_time_scaling``.

    Attributes
    ----------
    success : bool
        A finite duration exists and the dense re-check holds.
    message : str
    duration_s : float
        ``inf`` when the path cannot be held at rest (a static human-side limit fails).
    binding : str
        Which limit fixes ``T`` (``robot/<joint>/velocity|acceleration`` or a ``contact/...`` row).
    trajectory : UniformTrajectory or None
    check : VerificationReport or None
    """

    success: bool
    message: str
    duration_s: float
    binding: str
    trajectory: UniformTrajectory | None
    check: object | None


def uniform_time_scaling(path: GeometricPath, robot, human: HumanLimits | None = None, *, n_samples: int = 4001,
                         limit_margin: float = 0.005, dynamic: bool = True, torque: bool = True,
                         head_acceleration: bool = True) -> UniformResult:
    """Shortest minimum-jerk uniform timing of ``path`` within the limits of ``retime`` (module docstring).

    ``torque`` / ``head_acceleration`` switch those limits as ``RetimeSettings`` does (the head bound
    only with ``dynamic``); the dense re-check is ``retime``'s (every limit, dynamic loads).
    """
    from transfer_planner.timing.verify import verify_trajectory

    if isinstance(n_samples, bool) or not isinstance(n_samples, int) or n_samples < 3:
        raise InputError("n_samples", n_samples, "must be an integer >= 3")
    tau = np.linspace(0.0, 1.0, n_samples)
    s, ds, dds = _law(tau)
    rb = path.layout.robot
    dp, ddp = path(s, 1)[:, rb], path(s, 2)[:, rb]
    bounds, names = [], []
    v, a_lim = robot.max_velocity * (1 - limit_margin), robot.max_acceleration * (1 - limit_margin)
    labels = [robot.joint_label(j) for j in robot.joint_names]
    with np.errstate(divide="ignore", invalid="ignore"):
        vel = np.abs(dp * ds[:, None])
        bounds.append(np.where(vel > 0, (v / vel) ** 2, np.inf).min(axis=0))
        names += [f"robot/{x}/velocity" for x in labels]
        acc = np.abs(dp * dds[:, None] + ddp * ds[:, None] ** 2)
        bounds.append(np.where(acc > 0, a_lim / acc, np.inf).min(axis=0))
        names += [f"robot/{x}/acceleration" for x in labels]
        if human is not None:
            from transfer_planner.timing.retime import HUMAN_ROWS

            a, b, c = human_load_coefficients(path, human, s, dynamic=dynamic)
            F, g = human_load_rows(human, limit_margin)
            slope = (a * dds[:, None] + b * ds[:, None] ** 2) @ F.T  # row value = slope λ + rest
            rest = c @ F.T - g
            if np.any(rest > 0):
                k = int(np.argmax(rest.max(axis=0)))
                return UniformResult(False, f"{HUMAN_ROWS[k].rstrip('+-')} fails at rest on the path", np.inf,
                                     HUMAN_ROWS[k].rstrip("+-"), None, None)
            bounds.append(np.where(slope > 0, -rest / slope, np.inf).min(axis=0))
            names += [n.rstrip("+-") for n in HUMAN_ROWS]
            if head_acceleration and dynamic:
                from transfer_planner.timing.retime import head_acceleration_coefficients

                A_h, B_h = head_acceleration_coefficients(path, human, s)
                norm = np.linalg.norm(A_h * dds[:, None] + B_h * ds[:, None] ** 2, axis=1)
                bounds.append(np.array([np.where(norm > 0, (1 - limit_margin) * human.head_acceleration_m_s2 / norm, np.inf).min()]))
                names.append("patient/head_acceleration")
        if torque:
            from transfer_planner.timing.dynamics import torque_coefficients, torque_rows

            rows, F, g = torque_rows(robot)
            A, B, C = torque_coefficients(path, robot, human, s, dynamic=dynamic)
            slope = (A * dds[:, None] + B * ds[:, None] ** 2) @ F.T
            rest = C @ F.T - (1 - limit_margin) * g
            if np.any(rest > 0):
                k = int(np.argmax(rest.max(axis=0)))
                return UniformResult(False, f"{rows[k]} fails at rest on the path", np.inf, rows[k], None, None)
            bounds.append(np.where(slope > 0, -rest / slope, np.inf).min(axis=0))
            names += list(rows)
    lam = np.concatenate(bounds)
    k = int(np.argmin(lam))
    if not np.isfinite(lam[k]) or lam[k] <= 0:
        return UniformResult(False, "no limit bounds the speed (a path that does not move the robot?)" if not np.isfinite(lam[k])
                             else f"{names[k]} admits no motion", np.inf, names[k], None, None)
    T = float(1.0 / np.sqrt(lam[k]))
    traj = UniformTrajectory(path, T)
    from transfer_planner.timing.retime import dense_checks

    check = verify_trajectory(traj, robot, path.layout, human, dt=min(2e-3, T / (4 * n_samples) * 8), checks=dense_checks(human))
    return UniformResult(check.success, f"uniform minimum-jerk timing {T:.4f} s, limited by {names[k]}; {check.message}",
                         T, names[k], traj, check)
