"""Contact-force case: one person, one posture, two contacts, one closure → loads and pressures.

``ForcesScenario`` is the strict, validated description (YAML or CLI flags); ``prepare_forces``
turns it into the model, query and closure that the CLI, the tests and the benchmarks share;
``evaluate_forces`` returns a frozen ``ForcesResult``.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from transfer_planner.errors import InputError
from transfer_planner.human import anthropometry
from transfer_planner.human.closures import FrictionRatio, GivenHipMoment, HipMomentClosure, LoadQuery, solve_loads
from transfer_planner.human.mechanics import (
    LOAD_NAMES,
    LOAD_UNITS,
    Loads,
    contact_force_vectors,
    contact_points,
    friction_utilization,
    support_conditioning,
)
from transfer_planner.human.model import HumanModel
from transfer_planner.human.posture import check_posture_deg, posture_to_q
from transfer_planner.human.pressure import DEFAULT_BACK, DEFAULT_THIGH, ContactPressure, line_contact_pressure

if TYPE_CHECKING:  # the robot package is imported only when a scenario has a robot section
    from transfer_planner.robot import JointLoadReport, PadLoad, RobotModel, SupportIKResult


SINGULAR_SUPPORT = 1e-3
"""Smallest sine of the angle between the two contact lever arms accepted (about 0.06 deg).
Between this and ``mechanics.WELL_CONDITIONED_SUPPORT`` the case is solved but flagged."""


class _Strict(BaseModel):
    # strict: no silent coercion (``height_m: true`` or ``mu: "0.5"`` are errors; ints are floats).
    model_config = ConfigDict(extra="forbid", frozen=True, strict=True)


class SubjectSpec(_Strict):
    sex: Literal["male", "female"] = "male"
    height_m: float = 1.75
    mass_kg: float = 70.0
    age_group: Literal["young", "middle", "senior"] = "young"
    table: str = "de_leva"


class PostureSpec(_Strict):
    """Posture angles in degrees (trunk inclination, hip, knee, neck flexion)."""

    alpha: float = 30.0
    theta_h: float = 90.0
    theta_k: float = 90.0
    theta_n: float = 10.0


class ContactSpec(_Strict):
    """Contact distances from the hip along the upper body and the thigh, m."""

    d_back: float = 0.30
    d_thigh: float = 0.25


class ClosureSpec(_Strict):
    """Which equation fixes the hip moment.

    ``surrogate``: the shipped MLP (or ``weights``, a path to a weights ``.npz``);
    ``reference``: the reference recruitment model (the surrogate's teacher);
    ``hip_moment``: a given ``hip_moment_Nm``; ``friction_ratio``: ``f/N = ratio`` at ``contact``.
    """

    kind: Literal["surrogate", "reference", "hip_moment", "friction_ratio"] = "surrogate"
    weights: str | None = None
    hip_moment_Nm: float = 0.0
    ratio: float = 0.3
    contact: Literal["back", "thigh"] = "back"


class RobotSpec(_Strict):
    """Which robot holds the person and where the person lies in its frame.

    ``urdf``: a URDF path (default: the shipped ``nursing_robot``); ``hip_robot_m``: the patient's
    hip joint in the robot base frame (x forward, y left, z up), m; ``head_side``: +1 if the head
    points to robot +y, -1 for -y.
    """

    urdf: str | None = None
    hip_robot_m: tuple[float, float, float] = Field(default=(0.55, 0.0, 0.95), strict=False)  # YAML gives a list
    head_side: Literal[1, -1] = 1


class ForcesScenario(_Strict):
    """Strict description of a contact-force case (unknown keys are errors).

    ``robot: null`` skips the robot's support pose and joint loads.
    """

    subject: SubjectSpec = Field(default_factory=SubjectSpec)
    posture_deg: PostureSpec = Field(default_factory=PostureSpec)
    contacts_m: ContactSpec = Field(default_factory=ContactSpec)
    closure: ClosureSpec = Field(default_factory=ClosureSpec)
    mu: float = 0.5
    robot: RobotSpec | None = Field(default_factory=RobotSpec)

    @classmethod
    def from_mapping(cls, data: dict[str, Any]) -> "ForcesScenario":
        """Validate a mapping; the first problem becomes a one-line ``InputError``."""
        try:
            return cls.model_validate(data)
        except ValidationError as exc:
            err = exc.errors()[0]
            field = ".".join(str(p) for p in err["loc"]) or "scenario"
            raise InputError(field, err.get("input"), err["msg"]) from None

    @classmethod
    def from_yaml(cls, path: str | Path) -> "ForcesScenario":
        path = Path(path)
        if not path.is_file():
            raise InputError("scenario", str(path), "must be an existing YAML file")
        try:
            data = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
        except yaml.YAMLError as exc:
            raise InputError("scenario", str(path), f"is not valid YAML ({str(exc).splitlines()[0]})") from None
        except (OSError, UnicodeDecodeError) as exc:
            raise InputError("scenario", str(path), f"cannot be read as UTF-8 text ({exc.__class__.__name__})") from None
        if not isinstance(data, dict):
            raise InputError("scenario", str(path), "must contain a mapping at the top level")
        return cls.from_mapping(data)


@dataclass(frozen=True, slots=True)
class ForcesCase:
    """What ``prepare_forces`` builds: the person, the load query and the closure."""

    scenario: ForcesScenario
    model: HumanModel
    query: LoadQuery
    closure: HipMomentClosure


@dataclass(frozen=True, slots=True)
class RobotSupport:
    """The robot's support pose under the two contacts and its joint loads."""

    robot: RobotModel
    ik: SupportIKResult
    pad_loads: tuple[PadLoad, ...]
    joint_loads: JointLoadReport | None
    """``None`` when the IK did not converge (see ``ik.status``)."""

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary (joint values keyed by joint name, SI units)."""
        out = {"robot": self.robot.name, "ik_status": self.ik.status.name, "ik_message": self.ik.message}
        if self.joint_loads is None:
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
    """Loads, friction utilization and contact pressures of one case (SI), and the robot's share."""

    case: ForcesCase
    loads: Loads
    support_conditioning: float
    friction_utilization_back: float
    friction_utilization_thigh: float
    pressure_back: ContactPressure
    pressure_thigh: ContactPressure
    robot: RobotSupport | None

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready dictionary with units in the keys."""
        loads = {f"{name}_{LOAD_UNITS[name].replace('*', '')}": float(getattr(self.loads, name)) for name in LOAD_NAMES}
        out: dict[str, Any] = {"scenario": self.case.scenario.model_dump(), "loads": loads}
        out["support_conditioning"] = self.support_conditioning
        out["friction_utilization"] = {
            "back": _finite_or_none(self.friction_utilization_back),
            "thigh": _finite_or_none(self.friction_utilization_thigh),
        }
        out["pressure"] = {
            region: {
                "peak_kPa": float(p.peak_kPa),
                "mean_kPa": float(p.mean_kPa),
                "peak_mmHg": float(p.peak_mmHg),
                "mean_mmHg": float(p.mean_mmHg),
                "half_width_m": float(p.half_width_m),
            }
            for region, p in (("back", self.pressure_back), ("thigh", self.pressure_thigh))
        }
        out["robot"] = self.robot.to_dict() if self.robot is not None else None
        return out


def _finite_or_none(x: float) -> float | None:
    return float(x) if math.isfinite(x) else None


def prepare_forces(scenario: ForcesScenario) -> ForcesCase:
    """Build and validate the model, query and closure of a scenario.

    Raises ``InputError`` for out-of-range subjects, postures outside the anatomical range,
    contacts beyond the link length and a non-positive friction coefficient.
    """
    s = scenario.subject
    try:
        model = anthropometry.from_subject(s.sex, s.height_m, s.mass_kg, table=s.table, age_group=s.age_group)
    except InputError as exc:
        raise InputError(f"subject.{exc.field}", exc.value, exc.allowed) from None
    p = scenario.posture_deg
    check_posture_deg(p.alpha, p.theta_h, p.theta_k, p.theta_n)
    c = scenario.contacts_m
    for field, value, link in (("contacts_m.d_back", c.d_back, model.upper_body), ("contacts_m.d_thigh", c.d_thigh, model.thigh)):
        if not (math.isfinite(value) and 0.0 < value <= link.length_m):
            raise InputError(field, value, f"must lie on the link: (0, {link.length_m:.3f}] m for this person")
    if not (math.isfinite(scenario.mu) and 0.0 < scenario.mu <= 3.0):
        raise InputError("mu", scenario.mu, "allowed range is (0, 3]")
    q = posture_to_q(*np.radians([p.alpha, p.theta_h, p.theta_k, p.theta_n]))
    conditioning = float(support_conditioning(model, q, c.d_back, c.d_thigh))
    if conditioning < SINGULAR_SUPPORT:
        raise InputError(
            "contacts_m",
            {"d_back": c.d_back, "d_thigh": c.d_thigh},
            f"hip and both contacts are (nearly) collinear (sin angle {conditioning:.1e} < {SINGULAR_SUPPORT:g}); the forces are undetermined",
        )
    zeros = np.zeros(6)
    query = LoadQuery(q=q, qd=zeros, qdd=zeros, d_b=c.d_back, d_t=c.d_thigh, mu=scenario.mu)
    return ForcesCase(scenario=scenario, model=model, query=query, closure=prepare_closure(scenario.closure))


def prepare_closure(spec: ClosureSpec) -> HipMomentClosure:
    """The closure a ``ClosureSpec`` names (surrogate weights are loaded here)."""
    if spec.kind == "surrogate":
        from transfer_planner.surrogate import SurrogateHipMoment, load_default_weights, load_weights

        return SurrogateHipMoment(load_weights(spec.weights) if spec.weights else load_default_weights())
    if spec.kind == "reference":
        from transfer_planner.datagen.recruitment import RecruitmentConfig, ReferenceRecruitment

        return ReferenceRecruitment(RecruitmentConfig())
    if spec.kind == "hip_moment":
        if not math.isfinite(spec.hip_moment_Nm):
            raise InputError("closure.hip_moment_Nm", spec.hip_moment_Nm, "must be finite")
        return GivenHipMoment(spec.hip_moment_Nm)
    if not math.isfinite(spec.ratio):
        raise InputError("closure.ratio", spec.ratio, "must be finite")
    return FrictionRatio(spec.ratio, spec.contact)


def evaluate_forces(case: ForcesCase) -> ForcesResult:
    """Solve the mechanics of a prepared case and derive friction utilization and pressures."""
    result = solve_loads(case.model, case.query, case.closure)
    loads = Loads(*(float(np.squeeze(getattr(result, n))) for n in LOAD_NAMES))
    mu = case.query.mu
    surfaces = case.model.surfaces
    spec = case.scenario.robot
    return ForcesResult(
        case=case,
        loads=loads,
        support_conditioning=float(support_conditioning(case.model, case.query.q, case.query.d_b, case.query.d_t)),
        friction_utilization_back=float(friction_utilization(loads.N_back, loads.f_back, mu)),
        friction_utilization_thigh=float(friction_utilization(loads.N_thigh, loads.f_thigh, mu)),
        pressure_back=line_contact_pressure(loads.N_back, surfaces.back_width_m, DEFAULT_BACK),
        pressure_thigh=line_contact_pressure(loads.N_thigh, surfaces.thigh_width_m, DEFAULT_THIGH),
        robot=None if spec is None else evaluate_robot_support(case, loads, spec),
    )


@functools.lru_cache(maxsize=8)
def _load_robot(urdf: str | None):
    """Parse a URDF once per process (``None``: the shipped nursing robot)."""
    from transfer_planner.robot import load_robot, packaged_urdf

    return load_robot(urdf if urdf else packaged_urdf())


def evaluate_robot_support(case: ForcesCase, loads: Loads, spec: RobotSpec) -> RobotSupport:
    """Support-pose IK under the two contact points and the joint loads they put on the robot.

    The contact points come from the mechanics (posterior surface, patient plane); the person's
    forces on the pads are the negatives of the contact forces on the person, mapped to the robot
    frame (patient ``x`` → robot ``head_side · y``, ``z`` → ``z``). An unreachable support is bad
    input: ``InputError`` naming the arm and the distance.
    """
    from transfer_planner.robot import PadLoad, PatientPlacement, joint_loads, load_robot, packaged_urdf, solve_support_ik

    robot = load_robot(spec.urdf if spec.urdf else packaged_urdf())
    q = case.query.q
    p_back, p_thigh = contact_points(case.model, q, case.query.d_b, case.query.d_t)
    placement = PatientPlacement(hip_robot_m=spec.hip_robot_m, head_side=spec.head_side, hip_patient_m=tuple(q[:2]))
    ik = solve_support_ik(robot, p_back, p_thigh, placement)
    if not ik.success:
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
    return RobotSupport(robot=robot, ik=ik, pad_loads=tuple(pad_loads), joint_loads=joint_loads(robot, ik.q, pad_loads))
