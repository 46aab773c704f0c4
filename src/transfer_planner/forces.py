"""The forces evaluation: one case, one posture, two contacts → loads, pressures, limits, robot support.

``forces_query(case)`` turns the scenario's ``forces`` section into a ``LoadQuery`` (posture and
contacts checked against this person); ``evaluate_forces(case)`` returns a frozen
``ForcesResult``: the thirteen loads, per-contact reports (friction utilization, pressure, status),
the named limit checks of the scenario's ``limits`` and ``friction`` sections, and the robot's
support pose with its joint loads. Every outcome is a status enum, never ``None`` or a string.
"""

from __future__ import annotations

import enum
import logging
import math
import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from transfer_planner.case import Case, check_contacts_on_links, prepare_case
from transfer_planner.errors import InputError
from transfer_planner.human.closures import CappedHipMoment, GivenHipMoment, HipMomentInterval, LoadQuery, PassiveHip
from transfer_planner.human.mechanics import (
    LOAD_NAMES,
    LOAD_UNITS,
    Loads,
    contact_force_vectors,
    contact_points,
    friction_utilization,
    support_conditioning,
)
from transfer_planner.human.posture import check_posture_deg, posture_to_q
from transfer_planner.human.pressure import ContactPressure
from transfer_planner.scenario import Scenario

__all__ = [
    "SINGULAR_SUPPORT",
    "CheckStatus",
    "ContactReport",
    "ContactStatus",
    "ForcesResult",
    "ForcesStatus",
    "LimitCheck",
    "RobotSupport",
    "SupportStatus",
    "IntervalEnd",
    "domain_violations",
    "evaluate_forces",
    "evaluate_robot_support",
    "forces_query",
    "run_forces",
]

log = logging.getLogger(__name__)

SINGULAR_SUPPORT = 1e-3
"""Smallest sine of the angle between the two contact lever arms accepted (about 0.06 deg).
Between this and ``mechanics.WELL_CONDITIONED_SUPPORT`` the case is solved but flagged."""


class ContactStatus(enum.Enum):
    """State of one contact."""

    HOLDING = "holding"
    """``N > 0`` and ``|f| <= mu N``."""
    SLIPPING = "slipping"
    """``N > 0`` but ``|f| > mu N``: the friction needed exceeds what the contact can give."""
    LOST = "lost"
    """``N <= 0``: the forearm would have to pull."""


class CheckStatus(enum.Enum):
    OK = "ok"
    VIOLATED = "violated"


class SupportStatus(enum.Enum):
    """The robot's support of the person."""

    WITHIN_LIMITS = "within_limits"
    """Support pose found and every joint-load ratio ≤ 1."""
    OVERLOADED = "overloaded"
    """Support pose found, some joint-load ratio > 1 (named in ``joint_loads.worst``)."""
    NOT_CONVERGED = "not_converged"
    """The support IK did not converge; ``joint_loads`` are at its closest configuration, not a support pose."""


class ForcesStatus(enum.Enum):
    """Overall outcome of a forces evaluation."""

    WITHIN_LIMITS = "within_limits"
    LIMITS_VIOLATED = "limits_violated"
    """Evaluated; at least one named check is violated (see ``ForcesResult.violated``)."""
    ROBOT_NOT_SUPPORTED = "robot_not_supported"
    """The robot's support IK did not converge."""


@dataclass(frozen=True, slots=True)
class ContactReport:
    """One contact: forces (N), friction utilization ``|f|/(mu N)`` (``inf`` when lost), pressure, status."""

    region: str
    N_N: float
    f_N: float
    friction_utilization: float
    pressure: ContactPressure
    status: ContactStatus
    band: Any = None
    """``pressure.band.PressureBand`` of the layered model (nominal and low/high ends), or ``None`` (Hertz)."""
    hertz_peak_kPa: float | None = None
    """The Hertz comparison of the same contact (layered model only), kPa."""

    def to_dict(self) -> dict[str, Any]:
        p = self.pressure
        pressure = {
            "peak_kPa": _finite(p.peak_kPa),
            "mean_kPa": _finite(p.mean_kPa),
            "peak_mmHg": _finite(p.peak_mmHg),
            "mean_mmHg": _finite(p.mean_mmHg),
            "half_width_m": _finite(p.half_width_m),
        }
        if self.band is not None:
            summary = self.band.summary()
            pressure |= {
                "band": {k: summary[k] for k in ("peak_kPa", "peak_mmHg", "mean_kPa", "half_width_mm")},
                "band_complete": summary["band_complete"],
                "indentation_mm": summary["indentation_mm"],
                "model_status": summary["status"],
                "limit_state": summary["limit_state"],
                "limit_force_N": summary["limit_force_N"],
                "hertz_comparison_peak_kPa": self.hertz_peak_kPa,
                "context": CONTEXT_NOTE,
            }
        return {
            "status": self.status.value,
            "N_N": self.N_N,
            "f_N": self.f_N,
            "friction_utilization": self.friction_utilization if math.isfinite(self.friction_utilization) else None,
            "pressure": pressure,
        }


CONTEXT_NOTE = (
    "context, not limits: capillary closing pressure ~32 mmHg (4.3 kPa; Landis 1930); ISO/TS 15066 lists "
    "permissible quasi-static contact pressures for collaborative robots by body region (see data/tissue/README.md)"
)


def _finite(x) -> float | None:
    x = float(np.asarray(x))
    return x if math.isfinite(x) else None


@dataclass(frozen=True, slots=True)
class LimitCheck:
    """One named limit: ``value`` must be ``<= limit`` (``sense = "max"``) or ``>= limit`` (``"min"``).

    ``margin`` is positive when the limit holds (``limit - value`` or ``value - limit``).
    """

    name: str
    value: float
    limit: float
    unit: str
    sense: str
    margin: float
    status: CheckStatus

    @classmethod
    def make(cls, name: str, value: float, limit: float, unit: str = "", sense: str = "max") -> "LimitCheck":
        margin = (limit - value) if sense == "max" else (value - limit)
        ok = math.isfinite(margin) and margin >= 0.0  # an infinite value (contact lost) never holds
        return cls(name, float(value), float(limit), unit, sense, float(margin), CheckStatus.OK if ok else CheckStatus.VIOLATED)

    def to_dict(self) -> dict[str, Any]:
        finite = math.isfinite(self.value)
        return {
            "value": self.value if finite else None,
            "limit": self.limit,
            "unit": self.unit,
            "sense": self.sense,
            "margin": self.margin if finite else None,
            "status": self.status.value,
        }


@dataclass(frozen=True, slots=True)
class RobotSupport:
    """The robot's support pose under the two contacts and its joint loads."""

    robot: Any
    ik: Any
    pad_loads: tuple
    joint_loads: Any
    """``JointLoadReport`` at ``ik.q`` (a support pose unless ``status`` is ``NOT_CONVERGED``)."""
    status: SupportStatus

    @property
    def supported(self) -> bool:
        return self.status is not SupportStatus.NOT_CONVERGED

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (joint values keyed by joint name, SI units)."""
        out = {
            "robot": self.robot.name,
            "status": self.status.value,
            "ik_status": self.ik.status.name,
            "ik_message": self.ik.message,
        }
        if not self.supported:
            return out
        names = self.robot.joint_names
        return out | {
            "arm_support": dict(self.ik.arm_support),
            "pad_force_on_robot_N": {pad.side: list(pad.force_N) for pad in self.pad_loads},
            "q": {name: float(v) for name, v in zip(names, self.ik.q)},
            "tau": {name: float(v) for name, v in zip(names, self.joint_loads.tau)},
            "utilization": dict(self.joint_loads.utilization),
            "worst": self.joint_loads.worst,
            "max_utilization": self.joint_loads.max_utilization,
        }


@dataclass(frozen=True, slots=True)
class ForcesResult:
    """Loads, contacts, named limit checks and the robot's share of one forces case (SI)."""

    case: Case
    query: LoadQuery
    loads: Loads
    support_conditioning: float
    back: ContactReport
    thigh: ContactReport
    hip_activation: float
    """Active hip moment (total minus passive, Riener & Edrich 1999) over the person's strength in
    that direction (Anderson et al. 2007): positive flexion, negative extension."""
    checks: tuple[LimitCheck, ...]
    robot: RobotSupport | None
    """``None`` only when the scenario has ``robot: null``."""
    status: ForcesStatus
    message: str
    interval: tuple[IntervalEnd, ...] = ()
    """For ``patient.mode: interval``: the two ends of the range (``checks`` are their worst case)."""
    domain_warnings: tuple[str, ...] = ()
    """Features of the case outside the surrogate's training domain (extrapolation)."""

    @property
    def success(self) -> bool:
        return self.status is ForcesStatus.WITHIN_LIMITS

    @property
    def violated(self) -> tuple[LimitCheck, ...]:
        return tuple(c for c in self.checks if c.status is CheckStatus.VIOLATED)

    # Short names kept for callers of the earlier API.
    @property
    def friction_utilization_back(self) -> float:
        return self.back.friction_utilization

    @property
    def friction_utilization_thigh(self) -> float:
        return self.thigh.friction_utilization

    @property
    def pressure_back(self) -> ContactPressure:
        return self.back.pressure

    @property
    def pressure_thigh(self) -> ContactPressure:
        return self.thigh.pressure

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary with units in the keys."""
        loads = {f"{name}_{LOAD_UNITS[name].replace('*', '')}": float(getattr(self.loads, name)) for name in LOAD_NAMES}
        return {
            "status": self.status.value,
            "success": self.success,
            "message": self.message,
            "scenario": self.case.scenario.to_dict(),
            "loads": loads,
            "support_conditioning": self.support_conditioning,
            "friction_utilization": {
                r.region: r.friction_utilization if math.isfinite(r.friction_utilization) else None for r in (self.back, self.thigh)
            },
            "pressure": {r.region: r.to_dict()["pressure"] for r in (self.back, self.thigh)},
            "contacts": {r.region: r.to_dict() for r in (self.back, self.thigh)},
            "hip_activation": self.hip_activation,
            "checks": {c.name: c.to_dict() for c in self.checks},
            "robot": self.robot.to_dict() if self.robot is not None else None,
            "interval": [end.to_dict() for end in self.interval] or None,
            "domain_warnings": list(self.domain_warnings),
        }


def forces_query(case: Case) -> LoadQuery:
    """The static load query of ``case.scenario.forces`` (posture and contacts checked for this person).

    Raises ``InputError`` for contacts beyond the person's links and for a hip collinear with
    both contacts (the forces are then undetermined).
    """
    f = case.scenario.forces
    p, c = f.posture_deg, f.contacts_m
    check_posture_deg(p.alpha, p.theta_h, p.theta_k, p.theta_n)
    check_contacts_on_links(case.human, c.d_back, c.d_thigh)
    q = posture_to_q(*np.radians([p.alpha, p.theta_h, p.theta_k, p.theta_n]))
    conditioning = float(support_conditioning(case.human, q, c.d_back, c.d_thigh))
    if conditioning < SINGULAR_SUPPORT and _fixes_hip_moment(case.closure):
        raise InputError(
            "forces.contacts_m",
            {"d_back": c.d_back, "d_thigh": c.d_thigh},
            f"hip and both contacts are (nearly) collinear (sin angle {conditioning:.1e} < {SINGULAR_SUPPORT:g}); "
            "a given hip moment does not determine the forces there (the surrogate, reference and friction-ratio closures do)",
        )
    zeros = np.zeros(6)
    return LoadQuery(q=q, qd=zeros, qdd=zeros, d_b=c.d_back, d_t=c.d_thigh, mu=case.mu)


def _fixes_hip_moment(closure) -> bool:
    """True for closures that prescribe the hip moment (undetermined loads at collinearity)."""
    ends = (closure.end_a, closure.end_b) if isinstance(closure, HipMomentInterval) else (closure,)
    return any(isinstance(c, (GivenHipMoment, PassiveHip, CappedHipMoment)) for c in ends)


def domain_violations(case: Case, query: LoadQuery) -> tuple[str, ...]:
    """The query's features outside the training domain of every surrogate the case's closure uses.

    With ``strict_domain: true`` in the scenario any violation is an ``InputError``; otherwise each
    is logged as a warning and reported in the result.
    """
    from transfer_planner.surrogate import SurrogateClosure

    closure = case.closure
    ends = (closure.end_a, closure.end_b) if isinstance(closure, HipMomentInterval) else (closure,)
    found: list[str] = []
    for c in ends:
        if isinstance(c, SurrogateClosure):
            found += [str(v) for v in c.domain_violations(case.human, query) if str(v) not in found]
    if found and case.scenario.strict_domain:
        raise InputError("strict_domain", True, "the case lies outside the surrogate's training domain: " + "; ".join(found))
    for text in found:
        log.warning("outside the surrogate's training domain (its answer is an extrapolation): %s", text)
    return tuple(found)


def _contact(case: Case, region: str, N: float, f: float, mu: float) -> ContactReport:
    util = float(friction_utilization(N, f, mu))
    status = ContactStatus.LOST if N <= 0.0 else ContactStatus.SLIPPING if util > 1.0 else ContactStatus.HOLDING
    width = case.human.surfaces.back_width_m if region == "back" else case.human.surfaces.thigh_width_m
    pressure = case.pressure.evaluate(region, N, width)
    band = hertz = None
    if callable(getattr(case.pressure, "band", None)):
        from transfer_planner.human.pressure import line_contact_pressure
        from transfer_planner.pressure.band import hertz_region

        band = case.pressure.band(region, N, width)
        hertz = float(line_contact_pressure(N, width, hertz_region(case.pressure.region(region).nominal)).peak_kPa)
    return ContactReport(region, float(N), float(f), util, pressure, status, band, hertz)


def _hip_activation(case: Case, query: LoadQuery, M_hip: float) -> float:
    from transfer_planner.human.hip import hip_strength_Nm, passive_hip_moment_Nm
    from transfer_planner.human.posture import q_to_posture

    h = case.human
    _, theta_h, theta_k, _ = q_to_posture(query.q)
    M_active = M_hip - float(passive_hip_moment_Nm(theta_h, theta_k))
    S_flex, S_ext = hip_strength_Nm(h.sex, h.age_group, h.mass_kg, h.height_m)
    return M_active / (S_flex if M_active > 0 else S_ext)


def _checks(case: Case, back: ContactReport, thigh: ContactReport, hip_activation: float, robot: RobotSupport | None):
    s = case.scenario
    lim, fr = s.limits, s.friction
    checks = []
    for r in (back, thigh):
        checks.append(LimitCheck.make(f"contact/{r.region}/pressure", float(r.pressure.peak_kPa), getattr(lim.pressure_kPa, r.region), "kPa"))
        checks.append(LimitCheck.make(f"contact/{r.region}/friction", r.friction_utilization, 1.0 - fr.safety_margin))
        checks.append(LimitCheck.make(f"contact/{r.region}/N_min", r.N_N, lim.N_min_N, "N", sense="min"))
    checks.append(LimitCheck.make("human/hip/strength", abs(hip_activation), lim.strength_fraction))
    if robot is not None and robot.supported:
        checks.append(LimitCheck.make("robot/joint_load", robot.joint_loads.max_utilization, 1.0))
    return tuple(checks)


def _solve(case: Case, query: LoadQuery, closure) -> Loads:
    family = query.family(case.human)
    with np.errstate(divide="ignore", invalid="ignore"):
        result = family.at(closure.squeeze_N(case.human, query, family))
    loads = Loads(*(float(np.squeeze(getattr(result, n))) for n in LOAD_NAMES))
    if not all(math.isfinite(getattr(loads, n)) for n in LOAD_NAMES):
        raise InputError(
            "forces.contacts_m",
            {"d_back": float(np.squeeze(query.d_b)), "d_thigh": float(np.squeeze(query.d_t))},
            f"the {case.scenario.forces.closure.kind} closure ({case.scenario.patient.mode} patient) has no finite solution at this "
            "posture and these contacts (hip and contacts nearly collinear; a passive patient folds at the hip there)",
        )
    return loads


@dataclass(frozen=True, slots=True)
class IntervalEnd:
    """One end of a ``patient.mode: interval`` range: its loads, contacts and checks."""

    label: str
    loads: Loads
    back: ContactReport
    thigh: ContactReport
    hip_activation: float
    checks: tuple[LimitCheck, ...]

    def to_dict(self) -> dict[str, Any]:
        return {
            "label": self.label,
            "loads": {f"{n}_{LOAD_UNITS[n].replace('*', '')}": float(getattr(self.loads, n)) for n in LOAD_NAMES},
            "contacts": {r.region: r.to_dict() for r in (self.back, self.thigh)},
            "hip_activation": self.hip_activation,
            "checks": {c.name: c.to_dict() for c in self.checks},
        }


def _member(case: Case, query: LoadQuery, loads: Loads, label: str) -> tuple[IntervalEnd, RobotSupport | None]:
    back = _contact(case, "back", loads.N_back, loads.f_back, query.mu)
    thigh = _contact(case, "thigh", loads.N_thigh, loads.f_thigh, query.mu)
    robot = None if case.robot is None else evaluate_robot_support(case, query, loads)
    activation = _hip_activation(case, query, loads.M_hip)
    return IntervalEnd(label, loads, back, thigh, float(activation), _checks(case, back, thigh, activation, robot)), robot


def _worst(*check_sets: tuple[LimitCheck, ...]) -> tuple[LimitCheck, ...]:
    """Per check name, the member with the smallest margin (a violated one first)."""
    out = []
    for group in zip(*check_sets):
        out.append(min(group, key=lambda c: (c.status is CheckStatus.OK, c.margin if math.isfinite(c.margin) else -math.inf)))
    return tuple(out)


def evaluate_forces(case: Case, query: LoadQuery | None = None) -> ForcesResult:
    """Solve the mechanics of the case's ``forces`` section; contacts, limit checks and robot support.

    ``query`` defaults to ``forces_query(case)``. For an interval patient both ends of the range are
    evaluated; every check reports its worst case over the range (every load is affine along the
    load family, pressure is monotone in the normal force and the friction utilization is
    linear-fractional, so the ends bound each of them), and ``loads`` are those of the cooperative
    (upper) end.

    Every per-query parameter (posture ``q``, rates, contacts, ``mu``) is read from ``query`` alone,
    by the closure and by the checks alike; a query without ``mu`` takes the scenario's.
    """
    query = forces_query(case) if query is None else query
    if query.mu is None:
        query = dataclasses.replace(query, mu=case.mu)
    warnings = domain_violations(case, query)
    closure = case.closure
    if isinstance(closure, HipMomentInterval):
        labels = ("passive", "cooperative") if isinstance(closure.end_a, PassiveHip) else ("range low end", "range high end")
        (end_a, _), (nominal, robot) = (_member(case, query, _solve(case, query, c), lab) for c, lab in zip((closure.end_a, closure.end_b), labels))
        interval = (end_a, nominal)
        checks = _worst(end_a.checks, nominal.checks)
    else:
        nominal, robot = _member(case, query, _solve(case, query, closure), "nominal")
        interval, checks = (), nominal.checks
    bad = [c.name for c in checks if c.status is CheckStatus.VIOLATED]
    if robot is not None and not robot.supported:
        status, message = ForcesStatus.ROBOT_NOT_SUPPORTED, f"robot support pose not found: {robot.ik.message}"
    elif bad:
        status, message = ForcesStatus.LIMITS_VIOLATED, "violated: " + ", ".join(bad) + (" (worst case over the interval)" if interval else "")
    else:
        status, message = ForcesStatus.WITHIN_LIMITS, "every limit holds" + (" over the whole interval" if interval else "")
    return ForcesResult(
        case=case,
        query=query,
        loads=nominal.loads,
        support_conditioning=float(support_conditioning(case.human, query.q, query.d_b, query.d_t)),
        back=nominal.back,
        thigh=nominal.thigh,
        hip_activation=nominal.hip_activation,
        checks=checks,
        robot=robot,
        status=status,
        message=message,
        interval=interval,
        domain_warnings=warnings,
    )


def evaluate_robot_support(case: Case, query: LoadQuery, loads: Loads) -> RobotSupport:
    """Support-pose IK under the two contact points and the joint loads they put on the robot.

    The contact points come from the mechanics (posterior surface, patient plane); the person's
    forces on the pads are the negatives of the contact forces on the person, mapped to the robot
    frame (patient ``x`` → robot ``head_side · y``, ``z`` → ``z``). An unreachable support is bad
    input: ``InputError`` naming ``robot.hip_robot_m`` and the distance.
    """
    from transfer_planner.robot import IKStatus, PadLoad, PatientPlacement, contact_normals, joint_loads, solve_support_ik

    spec = case.scenario.robot
    q = query.q
    p_back, p_thigh = contact_points(case.human, q, query.d_b, query.d_t)
    placement = PatientPlacement(hip_robot_m=case.placement.hip_robot_m, head_side=case.placement.head_side, hip_patient_m=tuple(q[:2]))
    n_back, n_thigh = contact_normals(q)  # pad axis at contact + R n: tangent to the body (DESIGN "Pad geometry")
    ik = solve_support_ik(case.robot, p_back, p_thigh, placement, back_normal=n_back, thigh_normal=n_thigh)
    if ik.status is IKStatus.UNREACHABLE:
        raise InputError("robot.hip_robot_m", list(spec.hip_robot_m), ik.message)
    F_back, F_thigh = contact_force_vectors(q, loads)
    forces_on_person = {"back": F_back, "thigh": F_thigh}
    pad_loads = []
    for side, label in ik.arm_support.items():
        fx, fz = forces_on_person[label]
        # The IK keeps the base at the origin, so robot-frame support points are world points.
        pad_loads.append(
            PadLoad(side=side, force_N=(0.0, -spec.head_side * fx, -fz), point_world_m=tuple(ik.supports_robot_m[side]))
        )
    report = joint_loads(case.robot, ik.q, pad_loads)
    if not ik.success:
        status = SupportStatus.NOT_CONVERGED
    else:
        status = SupportStatus.WITHIN_LIMITS if report.within_limits else SupportStatus.OVERLOADED
    return RobotSupport(robot=case.robot, ik=ik, pad_loads=tuple(pad_loads), joint_loads=report, status=status)


def run_forces(scenario: Scenario) -> ForcesResult:
    """``prepare_case`` + ``evaluate_forces`` (convenience for scripts and tests)."""
    return evaluate_forces(prepare_case(scenario))
