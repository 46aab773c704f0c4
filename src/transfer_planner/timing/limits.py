"""What the timing stage must respect on the patient's side, and how path coordinates are laid out.

``PathLayout``: a path's coordinates are the robot's joints (``robot.joint_names`` order, rad or m)
followed, when the patient moves with it, by the patient's generalized coordinates
``q = [x_hip, z_hip, phi3, phi1, phi2, phi4]`` (m, rad; ``human.posture``).

``HumanLimits``: the person, the contacts, the closure, the contact limits and the head-acceleration
bound of a plan, and where the patient lies in the robot's world (``from_problem``;
``verification_limits``: the same with the reference closure). ``loads(q, qd, qdd)`` gives the
contact loads of a moving patient: the squeeze ``s`` is the closure's at the instantaneous posture
(quasi-static: evaluated at ``qd = qdd = 0``), the inertia enters exactly through the family offset
``L0(q, qd, qdd)`` (``mechanics.load_family``). ``head_acceleration(q, qd, qdd)`` is the kinematic
acceleration of the head-neck segment's centre of mass (gravity excluded), from the same mechanics.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from transfer_planner.errors import InputError
from transfer_planner.human.closures import LoadQuery
from transfer_planner.human.mechanics import load_family
from transfer_planner.human.model import HumanModel
from transfer_planner.scenario import HEAD_ACCELERATION_DEFAULT

REGIONS = ("back", "thigh")
HUMAN_DOF = 6


@dataclass(frozen=True, slots=True)
class PathLayout:
    """Coordinates of a path: ``n_robot`` robot joints, then (``with_human``) the patient's 6."""

    n_robot: int
    with_human: bool = True

    def __post_init__(self) -> None:
        if isinstance(self.n_robot, bool) or not isinstance(self.n_robot, int) or self.n_robot < 0:
            raise InputError("layout.n_robot", self.n_robot, "must be an integer >= 0")

    @property
    def dof(self) -> int:
        return self.n_robot + (HUMAN_DOF if self.with_human else 0)

    @property
    def robot(self) -> slice:
        return slice(0, self.n_robot)

    @property
    def human(self) -> slice:
        return slice(self.n_robot, self.n_robot + HUMAN_DOF)


@dataclass(frozen=True, slots=True)
class ContactLoads:
    """Normal and friction force at both contacts, each shape (n,), N (``F = N(-n) + f u``)."""

    N_back: np.ndarray
    f_back: np.ndarray
    N_thigh: np.ndarray
    f_thigh: np.ndarray
    squeeze: np.ndarray

    def normal(self, region: str) -> np.ndarray:
        return getattr(self, f"N_{region}")

    def friction(self, region: str) -> np.ndarray:
        return getattr(self, f"f_{region}")


@dataclass(frozen=True, slots=True, kw_only=True)
class HumanLimits:
    """The patient's side of the timing problem.

    Attributes
    ----------
    human : HumanModel
    closure : LoadClosure
        Fixes the squeeze ``s`` (N) at a posture (``squeeze_N``), evaluated quasi-statically.
    d_back_m, d_thigh_m : float
        Contacts along the upper body / thigh from the hip, m.
    mu : float
        Friction coefficient at both contacts.
    friction_safety_margin : float
        ``|f| <= (1 - margin) mu N``.
    N_min_N : float
        Smallest normal force at each contact, N.
    pressure : object
        ``evaluate(region, N, contact_length_m).peak_Pa``, monotone in ``N`` (``case.PressureModel``).
    pressure_limit_Pa : dict
        ``{"back": p, "thigh": p}``, Pa.
    head_acceleration_m_s2 : float
        Bound of the head's kinematic acceleration ``|a_head|`` in the patient plane, m/s²
        (scenario ``limits.head_acceleration_m_s2``; default ``scenario.HEAD_ACCELERATION_DEFAULT``).
    placement : RobotPlacement or None
        Where the patient plane lies in the robot's world (``planning.problem.RobotPlacement``:
        ``to_world``, ``head_side``, ``back_side``); needed for the pad wrenches on the robot.
    force_limit_N : dict
        Normal force at which each region's peak pressure reaches its limit, N (``inf``: never);
        computed on construction with ``planning.pressure_force_limit``.
    """

    human: HumanModel
    closure: Any
    d_back_m: float
    d_thigh_m: float
    mu: float
    friction_safety_margin: float
    N_min_N: float
    pressure: Any
    pressure_limit_Pa: dict
    head_acceleration_m_s2: float = HEAD_ACCELERATION_DEFAULT
    placement: Any = None
    force_limit_N: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        for name, lo, hi in (("d_back_m", 0.0, math.inf), ("d_thigh_m", 0.0, math.inf), ("mu", 1e-9, 10.0),
                             ("friction_safety_margin", 0.0, 0.99), ("N_min_N", 0.0, 1e5),
                             ("head_acceleration_m_s2", 1e-9, 1e3)):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and lo <= v <= hi and math.isfinite(v)):
                raise InputError(f"human_limits.{name}", v, f"must be finite in [{lo:g}, {hi:g}]")
        if set(self.pressure_limit_Pa) != set(REGIONS):
            raise InputError("human_limits.pressure_limit_Pa", sorted(self.pressure_limit_Pa), "needs back and thigh")
        from transfer_planner.planning.nlp import pressure_force_limit

        limits = {r: float(pressure_force_limit(self.pressure, r, self.contact_length_m(r), self.pressure_limit_Pa[r]))
                  for r in REGIONS}
        object.__setattr__(self, "force_limit_N", limits)

    @classmethod
    def from_problem(cls, problem: Any, d_back_m: float, d_thigh_m: float, closure: Any = None,
                     head_acceleration_m_s2: float | None = None) -> "HumanLimits":
        """The limits of a ``PlanProblem`` with its plan's contacts; closure default the problem's own.

        ``head_acceleration_m_s2``: the scenario's ``limits.head_acceleration_m_s2`` (the
        ``PlanProblem`` does not carry it); default ``HEAD_ACCELERATION_DEFAULT``. The placement is
        the problem's (``None`` for a human-only problem).
        """
        from transfer_planner.planning.paths import default_closure

        head = HEAD_ACCELERATION_DEFAULT if head_acceleration_m_s2 is None else head_acceleration_m_s2
        return cls(human=problem.human, closure=default_closure(problem) if closure is None else closure,
                   d_back_m=float(d_back_m), d_thigh_m=float(d_thigh_m), mu=problem.mu,
                   friction_safety_margin=problem.friction_safety_margin, N_min_N=problem.N_min_N,
                   pressure=problem.pressure, pressure_limit_Pa=dict(problem.pressure_limit_Pa),
                   head_acceleration_m_s2=head, placement=problem.placement)

    @property
    def friction_bound(self) -> float:
        """``eta = (1 - margin) mu``: the friction cone is ``|f| <= eta N``."""
        return (1.0 - self.friction_safety_margin) * self.mu

    def contact_length_m(self, region: str) -> float:
        """Effective contact length of ``region`` (body width at the contact), m."""
        s = self.human.surfaces
        return s.back_width_m if region == "back" else s.thigh_width_m

    def squeeze_N(self, q) -> np.ndarray:
        """The closure's squeeze at postures ``q`` (n, 6), quasi-static (``qd = qdd = 0``), N."""
        q = np.asarray(q, dtype=float)
        zeros = np.zeros_like(q)
        family = load_family(self.human, q, zeros, zeros, self.d_back_m, self.d_thigh_m)
        n = q.shape[:-1]
        query = LoadQuery(q=q, qd=zeros, qdd=zeros, d_b=np.full(n, self.d_back_m), d_t=np.full(n, self.d_thigh_m), mu=self.mu)
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            return np.broadcast_to(np.asarray(self.closure.squeeze_N(self.human, query, family), float), n)

    def loads(self, q, qd, qdd) -> ContactLoads:
        """Contact loads of the moving patient, each shape (n,), N.

        ``q, qd, qdd`` (n, 6) in SI. ``L0(q, qd, qdd) + s(q) v(q)`` with the quasi-static squeeze.
        """
        q, qd, qdd = (np.asarray(a, dtype=float) for a in (q, qd, qdd))
        fam = load_family(self.human, q, qd, qdd, self.d_back_m, self.d_thigh_m)
        s = self.squeeze_N(q)
        L = fam.at(s)
        return ContactLoads(*(np.asarray(getattr(L, n), float) for n in ("N_back", "f_back", "N_thigh", "f_thigh")), squeeze=s)

    def head_acceleration(self, q, qd, qdd) -> np.ndarray:
        """Kinematic acceleration of the head-neck segment's centre of mass, (n, 2), m/s², patient plane.

        Gravity excluded. Taken from the mechanics itself: the neck reaction of the head link is
        ``R_neck = m_head (a_head - g)`` (``mechanics.load_family`` with ``g = 0`` gives ``m_head a_head``);
        it does not depend on the squeeze. Exactly linear in ``qdd`` and quadratic in ``qd``.
        """
        q, qd, qdd = (np.asarray(a, dtype=float) for a in (q, qd, qdd))
        off = load_family(self.human, q, qd, qdd, self.d_back_m, self.d_thigh_m, g=0.0).offset
        m = self.human.head.mass_kg
        return np.stack(np.broadcast_arrays(np.asarray(off.R_neck_x, float) / m, np.asarray(off.R_neck_z, float) / m), -1)


def verification_limits(problem: Any, d_back_m: float, d_thigh_m: float,
                        head_acceleration_m_s2: float | None = None) -> HumanLimits:
    """``HumanLimits`` for verification: the problem's limits with the reference closure, not the surrogate.

    The closure is ``planning.baselines.reference_closure(problem)``: the reference recruitment
    model (the surrogate's teacher) for a cooperative patient, the passive hip moment for a
    passive one — what ``plan`` re-checks the plan with. Vectorized over samples (one batched
    1-D convex minimization per call).
    """
    from transfer_planner.planning.baselines import reference_closure

    closure, _ = reference_closure(problem)
    return HumanLimits.from_problem(problem, d_back_m, d_thigh_m, closure=closure, head_acceleration_m_s2=head_acceleration_m_s2)
