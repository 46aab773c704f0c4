"""MuJoCo replay of a planned transfer (used by test_replay_mujoco.py and benchmarks/bench_replay.py).

An independent physics check of ``timing.transfer``: the robot's two forearm pads are driven
kinematically along the planned ``TransferTrajectory`` (poses from the package's forward
kinematics, ``robot.kinematics.frame_poses``), the person is a free articulated body in 3D whose
links are exactly the package's ``HumanModel`` links, and the pads, a mattress and a seat touch it
through MuJoCo's soft contacts. MuJoCo is a dev dependency: this lives in tests/, not in the package.

World and sign mapping
----------------------
MuJoCo's world *is* the robot's world (``x`` forward, ``y`` left, ``z`` up). The patient plane is
``world x = plane_x_m (+ the trajectory's plane offset)``; patient ``x`` is world ``head_side · y``
(``RobotPlacement.to_world``). Its frame ``P`` has local ``x = (0, head_side, 0)``, local ``z`` =
world ``z`` and local ``y = z × x``; a rotation *about local −y* turns ``x`` towards ``z``, i.e. is
counter-clockwise in the patient plane. ``tests/mujoco_person.py`` (the planar static twin) uses the
same conventions, and this module reuses them:

* ``trunk`` (upper body link, root, free joint at the hip): local ``x = u3``, local ``z = −n3``
  (anterior); world orientation ``R_P · R_ccw(phi3)``.
* ``head``: child of the trunk at the neck ``(l_3, 0, 0)``, hinge ``neck`` about ``0 −1 0``: its
  angle is ``theta_n`` (``phi4 = phi3 + theta_n``).
* ``thigh``: child of the trunk at the hip, body quat = rotation of pi about ``y``, hinge ``hip``
  about ``0 1 0``: its angle is the hip flexion ``theta_h`` (``phi1 = phi3 + pi − theta_h``); local
  ``x = u1``, local ``z = +n1`` (posterior). As in ``mujoco_person``, the generalized force of this
  hinge is the flexion-sense hip moment ``M_h``.
* ``shank``: child of the thigh at the knee ``(l_1, 0, 0)``, hinge ``knee`` about ``0 −1 0``: its
  angle is ``theta_k`` (``phi2 = phi1 + theta_k``).

Inertials are the package's links one to one (mass, COM along the link, the planar moment of
inertia about the plane normal, local ``y``). The package has no out-of-plane inertia; about the
in-plane normal (local ``z``) the slender-link value equals the planar one, about the link's long
axis (local ``x``) it is that of a cylinder of the contact width, ``m (w/2)² / 2`` (a stated
choice; it only enters if the person rolls or yaws).

Contact surfaces
----------------
* back: a box on the trunk from the hip to the neck, its posterior face at the package's ``e_b``
  from the link line (body material between line and face), as wide as ``back_width_m``;
* thigh: the same on the thigh, posterior face at ``e_t``, ``thigh_width_m`` wide;
* shank and head: capsules around the link line, radii ``SHANK_RADIUS_M`` and ``e_b`` (the back of
  the head flush with the back's surface). The package has no surface there: stated choices, used
  only for the mattress and the seat.

Pads, mattress, seat
--------------------
* Pads: one body per forearm with a free joint, heavy (``PAD_MASS_KG``) and gravity-compensated,
  whose position and velocity are *overwritten* before every step from the planned trajectory
  (``qpos`` = the pose at this step, ``qvel`` = the finite difference to the next one). A mocap body
  would not do: MuJoCo gives mocap bodies zero velocity in the contact Jacobians, so friction would
  act against the person's motion *with* the pads. The pads turn about their axes as the forearms
  do (``pad_spin = "fk"``) or roll with the skin (``"rolling"``, see ``ReplaySettings``). The pad geom is a capsule of the pad's radius whose
  cylindrical part is the pad's length (along the pad frame's ``x``). Only the pads touch the person
  (the other robot links are not in the model: their collisions are ``world.clearance``'s job).
* Mattress: a 0.90 × 2.00 m box whose top is ``bed.surface_height_m``, centred on the person's
  place on the bed; seat:
  a box whose top is ``chair.seat_height_m``, from ``SEAT_BEHIND_HIP_M`` behind the planned hip
  place to ``SEAT_DEPTH_M`` towards the feet, and a backrest plate behind it (off by default: the
  planned carry passes through it). Both are soft (``solref = (timeconst, 1)``, constant impedance
  ``d = 0.5``); the sag and the effective stiffness are *measured* (``rest_on_mattress``), not
  assumed: 13.6 mm under the lying default person, 50.5 kN/m (weight / sag).
* Along their own axes the pads are held while the person is carried (``pad_axial = "held"``): the
  planner lets a contact lie anywhere along a pad, and its support IK slides the forearms along
  their axes under the loaded person (up to 16 cm in the posture adjustment, 23 cm in the
  set-down), which with friction drags and twists the person (``pad_axial = "planned"``).
* Contacts are explicit ``<pair>``s (every pad with every body geom, every body geom with the
  mattress, the seat and the backrest); condim 3, elliptic cones, friction ``mu`` of the problem
  at the pads.

Patients
--------
* ``cooperative``: while carried, each joint (hip, knee, neck) produces the planner's moment at
  the planned state (``mechanics.load_family(...).at(s)`` with the verification closure's squeeze;
  flexion sense) as feed-forward, plus a PD servo to the planned posture (``kp``, ``kv``; no hip
  stiffness by default, see ``ReplaySettings``); while not carried, a PD servo holds the planned
  posture (``free_kp``, ``free_kv``).
* ``servo``: the PD servo to the planned posture alone, stiff (what a "position servo" patient is):
  with two pads the person is a closed chain, so the squeeze between the pads is then set by the
  servo's error and the contact compliance, not by any closure.
* ``passive``: the package's passive hip moment (Riener & Edrich 1999, ``human.hip``) and joint
  damping; knee and neck have damping only (the package has no passive model for them) and the
  anatomical ranges (``human.posture.ANATOMICAL_RANGES``) as joint limits.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import mujoco
import numpy as np
from scipy.interpolate import CubicHermiteSpline

from transfer_planner.conventions import G
from transfer_planner.human.hip import passive_hip_moment_Nm
from transfer_planner.human.mechanics import load_family
from transfer_planner.human.posture import ANATOMICAL_RANGES
from transfer_planner.robot.kinematics import frame_poses
from transfer_planner.robot.model import SIDES

SHANK_RADIUS_M = 0.05
"""Posterior surface of the calf/heel from the knee–ankle line, m (stated choice, not the package's)."""
PAD_MASS_KG = 1.0e4
"""Mass of each driven pad body (its state is overwritten every step; heavy so the solver barely moves it)."""
SEAT_DEPTH_M = 0.45
SEAT_BEHIND_HIP_M = 0.12
SEAT_WIDTH_M = 0.45
BACKREST_HEIGHT_M = 0.45
MATTRESS_THICKNESS_M = 0.15
MATTRESS_WIDTH_M, MATTRESS_LENGTH_M = 0.90, 2.00
"""A standard hospital mattress, centred on the person's place on the bed (the scenario has no bed
footprint yet: issue 15 §1)."""
JOINTS = ("hip", "knee", "neck")
CARRY_SEGMENTS = ("hold", "posture_adjustment", "base_travel")
"""The carry: after the lift-off, through the base travel, before the set-down."""


# ---------------------------------------------------------------------------------------------
# the planned transfer
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class PlannedTransfer:
    """A planned default-style transfer: scenario, problem, the verification limits, trajectory."""

    scenario: object
    problem: object
    human: object  # HumanLimits (reference closure)
    trajectory: object  # TransferTrajectory
    geometry: dict

    @property
    def robot(self):
        return self.problem.placement.robot

    @property
    def placement(self):
        return self.problem.placement

    def segment(self, name: str):
        return next(s for s in self.trajectory.segments if s.name == name)


def plan_transfer(scenario=None, *, rate_Hz: float = 50.0) -> PlannedTransfer:
    """Plan ``scenario`` (default: the default scenario) with the package's own pipeline, as
    ``cli.plan`` does (one IPOPT start, the scenario's knots), and build the transfer at ``rate_Hz``."""
    from transfer_planner.case import prepare_case
    from transfer_planner.planning import PlanSettings, problem_from_case, solve
    from transfer_planner.scenario import Scenario
    from transfer_planner.timing.limits import verification_limits
    from transfer_planner.timing.transfer import Chair, TransferSettings, build_transfer

    sc = scenario if scenario is not None else Scenario.from_mapping({})
    problem = problem_from_case(prepare_case(sc))
    result = solve(problem, dataclasses.replace(PlanSettings.from_scenario(sc), n_starts=1))
    if not result.success:
        raise RuntimeError(f"the plan is infeasible: {result.message}")
    o = result.optimum
    human = verification_limits(problem, o.d_back_m, o.d_thigh_m, sc.limits.head_acceleration_m_s2)
    spec = getattr(sc, "trajectory", None)
    hold = spec.hold_s if spec is not None else 1.0
    tr = build_transfer(problem, o, human, Chair.from_scenario(sc), TransferSettings(rate_Hz=rate_Hz, hold_s=float(hold)))
    if not tr.success:
        raise RuntimeError(f"the transfer failed: {tr.message}")
    return PlannedTransfer(sc, problem, human, tr.trajectory, dict(tr.geometry))


def planner_loads(planned: PlannedTransfer) -> dict[str, np.ndarray]:
    """The planner's loads at every trajectory sample (``nan`` where not carried), each (n,):
    ``N_back, f_back, N_thigh, f_thigh`` (N) and ``M_hip, M_knee, M_neck`` (N·m, flexion sense),
    ``L0 + s v`` with the verification closure's squeeze (``HumanLimits.loads``)."""
    tr, human = planned.trajectory, planned.human
    hb, m = tr.layout.human, tr.carried
    q, qd, qdd = tr.q[m][:, hb], tr.qd[m][:, hb], tr.qdd[m][:, hb]
    fam = load_family(human.human, q, qd, qdd, human.d_back_m, human.d_thigh_m)
    s = human.squeeze_N(q)
    L = fam.at(s)
    out = {}
    for name in ("N_back", "f_back", "N_thigh", "f_thigh", "M_hip", "M_knee", "M_neck"):
        a = np.full(tr.n, np.nan)
        a[m] = np.asarray(getattr(L, name), float)
        out[name] = a
    return out


# ---------------------------------------------------------------------------------------------
# geometry helpers
# ---------------------------------------------------------------------------------------------


def plane_frame(head_side: int) -> np.ndarray:
    """World rotation of the patient-plane frame ``P`` (columns: local x, y, z)."""
    x = np.array([0.0, float(head_side), 0.0])
    z = np.array([0.0, 0.0, 1.0])
    return np.column_stack([x, np.cross(z, x), z])


def r_ccw(theta: float) -> np.ndarray:
    """Rotation about local −y by ``theta``: counter-clockwise in the patient plane."""
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]])


def _quat(R: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, float).ravel())
    return q


def _f(*v) -> str:
    return " ".join(f"{x:.12g}" for x in v)


def posture_angles(qh) -> np.ndarray:
    """``(theta_h, theta_k, theta_n)`` from the package's ``q = [x, z, phi3, phi1, phi2, phi4]`` (..., 6)."""
    qh = np.asarray(qh, float)
    return np.stack([qh[..., 2] + math.pi - qh[..., 3], qh[..., 4] - qh[..., 3], qh[..., 5] - qh[..., 2]], -1)


# ---------------------------------------------------------------------------------------------
# the model
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ReplaySettings:
    """How the replay is run.

    Attributes
    ----------
    patient : str
        ``cooperative`` | ``servo`` | ``passive`` (module docstring).
    timestep_s : float
        MuJoCo step, s.
    kp_Nm_rad, kv_Nms_rad : tuple
        PD gains of hip, knee, neck around the cooperative feed-forward. The hip has no stiffness
        by default: with both pads on the body the person is a closed chain whose posture the pads
        set, and near the dead point (hip and both contacts collinear, ``dM_h/ds → 0``) every
        N·m of hip stiffness times the posture error is ~100 N of squeeze (measured: 100 N·m/rad
        doubles the lift-off's tangential error, 2000 N·m/rad makes it 0.7 of the load).
    servo_kp_Nm_rad, servo_kv_Nms_rad : tuple
        Gains of the ``servo`` patient (no feed-forward).
    passive_damping_Nms_rad : tuple
        Joint damping of the passive patient (hip, knee, neck), N·m·s/rad.
    pad_solref, pad_solimp : tuple
        Pad–body contact (stiff: the pads' padding is the pressure model's business).
    mattress_timeconst_s, seat_timeconst_s, soft_impedance : float
        Soft contacts of the mattress and the seat: ``solref = (timeconst, 1)``, constant
        impedance ``d`` (``solimp = (d, d, ...)``); at rest MuJoCo's soft contact sinks by about
        ``g · timeconst² · (1 − d) / d``... of the order of ``g timeconst² (1 − d)``: with 0.08 s and
        0.5 about 3 cm (mattress), 0.06 s about 2 cm (seat). Measured, not assumed
        (``rest_on_mattress``: sag and weight / sag).
    free_kp_Nm_rad, free_kv_Nms_rad : tuple
        The cooperative patient's posture servo while not carried (no closed chain then: the
        patient holds their posture), N·m/rad, N·m·s/rad.
    settle_s : float
        Before the replayed window: the robot at rest at the window's first sample, the person
        settling on it, s.
    after_s : float
        After the window: the robot at rest at its last sample, s.
    record_every : int
        Record the state every this many steps.
    pad_axial : str
        ``planned``: the pads move as planned, along their axes too; ``held``: each pad's position
        along its own axis (world ``x``) is held at the window's first sample (plus the plane's
        offset), i.e. the planner's assumption that the contact may lie anywhere along the pad is
        made true; the pad's motion across its axis (what the mechanics models) is unchanged.
    pad_source : str
        ``fk``: the pads where the robot's planned joints put them (the package's forward
        kinematics; what the robot would do); ``targets``: the pad axes exactly at the planner's
        support targets of the planned patient state (contact ``+ R n``, ``timing.phases.pad_targets``,
        vectorized here), i.e. without the robot path's deviation from the rigid motion (≤
        ``pad_tolerance_m``); the axial coordinate and the orientation stay the FK's.
    pad_spin : str
        ``fk``: each pad turns about its own axis as the robot's forearm does (the FK: the roll the
        arm motion gives it); ``rolling``: while carried, the pad's spin about its axis is replaced
        by the supported link's planar rate (``head_side · φ̇3`` under the back, ``head_side · φ̇1``
        under the thigh, about world ``x``), i.e. its surface rolls with the skin as a free roller
        sleeve would. The pad is axisymmetric: only the surface velocity changes. The planner keeps
        each contact fixed on the body with the pad axis at ``contact + R n``, which needs exactly
        this spin; any other spin rubs the pad's surface along the skin at ``R (Ω − φ̇)``.
    backrest : bool
        Put the chair's backrest in (it stands behind the planned hip place, on the head side).
    noslip_iterations : int
        MuJoCo's no-slip post-pass (0: off). 30 iterations change none of the measured load errors
        by more than 0.07 (so the friction's soft-constraint creep is not what goes wrong).
    """

    patient: str = "cooperative"
    timestep_s: float = 1e-3
    kp_Nm_rad: tuple = (0.0, 800.0, 200.0)
    kv_Nms_rad: tuple = (20.0, 30.0, 5.0)
    servo_kp_Nm_rad: tuple = (2.0e4, 3000.0, 600.0)
    servo_kv_Nms_rad: tuple = (400.0, 60.0, 10.0)
    passive_damping_Nms_rad: tuple = (20.0, 5.0, 2.0)
    pad_solref: tuple = (0.005, 1.0)
    pad_solimp: tuple = (0.95, 0.99, 0.001)
    mattress_timeconst_s: float = 0.08
    seat_timeconst_s: float = 0.06
    soft_impedance: float = 0.5
    free_kp_Nm_rad: tuple = (2000.0, 800.0, 200.0)
    free_kv_Nms_rad: tuple = (80.0, 30.0, 5.0)
    settle_s: float = 0.5
    after_s: float = 2.0
    record_every: int = 10
    pad_axial: str = "held"
    pad_source: str = "fk"
    pad_spin: str = "fk"
    backrest: bool = False
    noslip_iterations: int = 0

    def __post_init__(self) -> None:
        if self.patient not in ("cooperative", "servo", "passive"):
            raise ValueError(f"patient = {self.patient!r}: expected cooperative, servo or passive")
        if self.pad_spin not in ("fk", "rolling"):
            raise ValueError(f"pad_spin = {self.pad_spin!r}: expected fk or rolling")
        if self.pad_source not in ("fk", "targets"):
            raise ValueError(f"pad_source = {self.pad_source!r}: expected fk or targets")
        if self.pad_axial not in ("planned", "held"):
            raise ValueError(f"pad_axial = {self.pad_axial!r}: expected planned or held")


def _xml(planned: PlannedTransfer, st: ReplaySettings) -> str:
    hm = planned.human.human
    sf = hm.surfaces
    pl = planned.placement
    robot = planned.robot
    sc = planned.scenario
    mu = float(planned.human.mu)
    e_b, e_t = sf.e_back_m, sf.e_thigh_m
    up, hd, th, sh = hm.upper_body, hm.head, hm.thigh, hm.shank

    def inertial(link, width):
        i_long = link.mass_kg * (0.5 * width) ** 2 / 2.0
        return (f'<inertial pos="{_f(link.com_m, 0, 0)}" mass="{link.mass_kg:.12g}" '
                f'diaginertia="{_f(i_long, link.inertia_kgm2, link.inertia_kgm2)}"/>')

    hs = pl.head_side
    bed_top = float(sc.bed.surface_height_m)
    bed_hip = np.array([pl.plane_x_m, pl.hip_y_m])
    seat_top = float(sc.chair.seat_height_m)
    chair_hip = np.asarray(planned.trajectory.plane_offset_m[-1]) + pl.to_world(0.0, 0.0)
    chair_hip[:2] = sc.chair.hip_robot_m
    # the seat runs from behind the hip (head side) towards the feet (patient -x = world -head_side y)
    seat_c = chair_hip[1] - hs * (0.5 * SEAT_DEPTH_M - SEAT_BEHIND_HIP_M)
    back_y = chair_hip[1] + hs * (SEAT_BEHIND_HIP_M + 0.02)
    kmat = f'solref="{st.mattress_timeconst_s:.6g} 1" solimp="{_f(st.soft_impedance, st.soft_impedance)} 0.001"'
    kseat = f'solref="{st.seat_timeconst_s:.6g} 1" solimp="{_f(st.soft_impedance, st.soft_impedance)} 0.001"'
    kpad = f'solref="{_f(*st.pad_solref)}" solimp="{_f(*st.pad_solimp)}"'
    fr = f'friction="{mu:.6g} {mu:.6g} 0.005 0.0001 0.0001"'
    passive = st.patient == "passive"

    def limited(name):
        if not passive:
            return ""
        r = ANATOMICAL_RANGES[name]
        return f' limited="true" range="{math.radians(r.low_deg):.9g} {math.radians(r.high_deg):.9g}"'

    pads = []
    for s in SIDES:
        p = robot.pads[s]
        half = 0.5 * p.length_m
        pads.append(f"""
    <body name="pad_{s}" gravcomp="1">
      <freejoint name="pad_{s}_free"/>
      <inertial pos="0 0 0" mass="{PAD_MASS_KG:g}" diaginertia="{_f(1e3, 1e3, 1e3)}"/>
      <geom name="pad_{s}" type="capsule" fromto="{_f(-half, 0, 0, half, 0, 0)}" size="{p.radius_m:.9g}"
            contype="0" conaffinity="0" mass="0" rgba="0.3 0.3 0.9 1"/>
    </body>""")
    body_geoms = ("back", "thigh", "shank", "head")
    pairs = []
    for s in SIDES:
        for g in body_geoms:
            pairs.append(f'<pair geom1="pad_{s}" geom2="{g}" condim="3" {fr} {kpad}/>')
    for g in body_geoms:
        pairs.append(f'<pair geom1="mattress" geom2="{g}" condim="3" friction="0.5 0.5 0.005 0.0001 0.0001" {kmat}/>')
        pairs.append(f'<pair geom1="seat" geom2="{g}" condim="3" friction="0.8 0.8 0.005 0.0001 0.0001" {kseat}/>')
        if st.backrest:
            pairs.append(f'<pair geom1="backrest" geom2="{g}" condim="3" friction="0.5 0.5 0.005 0.0001 0.0001" {kseat}/>')
        pairs.append(f'<pair geom1="floor" geom2="{g}" condim="3" friction="0.8 0.8 0.005 0.0001 0.0001"/>')
    return f"""
<mujoco model="transfer_replay">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{st.timestep_s:.9g}" gravity="0 0 {-G}" cone="elliptic" impratio="10" iterations="100"
          tolerance="1e-10" integrator="implicitfast" noslip_iterations="{st.noslip_iterations:d}"/>
  <worldbody>
    <geom name="mattress" type="box" size="{_f(0.5 * MATTRESS_WIDTH_M, 0.5 * MATTRESS_LENGTH_M, 0.5 * MATTRESS_THICKNESS_M)}"
          pos="{_f(bed_hip[0], bed_hip[1], bed_top - 0.5 * MATTRESS_THICKNESS_M)}" contype="0" conaffinity="0"/>
    <geom name="seat" type="box" size="{_f(0.5 * SEAT_WIDTH_M, 0.5 * SEAT_DEPTH_M, 0.04)}"
          pos="{_f(chair_hip[0], seat_c, seat_top - 0.04)}" contype="0" conaffinity="0"/>
    <geom name="backrest" type="box" size="{_f(0.5 * SEAT_WIDTH_M, 0.02, 0.5 * BACKREST_HEIGHT_M)}"
          pos="{_f(chair_hip[0], back_y, seat_top + 0.5 * BACKREST_HEIGHT_M)}" contype="0" conaffinity="0"
          rgba="{'0.5 0.5 0.5 1' if st.backrest else '0 0 0 0'}"/>
    <geom name="floor" type="plane" size="5 5 0.1" pos="0 0 0" contype="0" conaffinity="0"/>
    <body name="trunk">
      <freejoint name="root"/>
      {inertial(up, sf.back_width_m)}
      <geom name="back" type="box" size="{_f(0.5 * up.length_m, 0.5 * sf.back_width_m, 0.5 * e_b)}"
            pos="{_f(0.5 * up.length_m, 0, -0.5 * e_b)}" contype="0" conaffinity="0" mass="0"/>
      <body name="head" pos="{_f(up.length_m, 0, 0)}">
        <joint name="neck" type="hinge" axis="0 -1 0"{limited("theta_n")}/>
        {inertial(hd, 2 * e_b)}
        <geom name="head" type="capsule" fromto="{_f(0, 0, 0, hd.length_m - e_b, 0, 0)}" size="{e_b:.9g}"
              contype="0" conaffinity="0" mass="0"/>
      </body>
      <body name="thigh" pos="0 0 0" quat="0 0 1 0">
        <joint name="hip" type="hinge" axis="0 1 0"{limited("theta_h")}/>
        {inertial(th, sf.thigh_width_m)}
        <geom name="thigh" type="box" size="{_f(0.5 * th.length_m, 0.5 * sf.thigh_width_m, 0.5 * e_t)}"
              pos="{_f(0.5 * th.length_m, 0, 0.5 * e_t)}" contype="0" conaffinity="0" mass="0"/>
        <body name="shank" pos="{_f(th.length_m, 0, 0)}">
          <joint name="knee" type="hinge" axis="0 -1 0"{limited("theta_k")}/>
          {inertial(sh, sf.thigh_width_m)}
          <geom name="shank" type="capsule" fromto="{_f(0, 0, 0, sh.length_m, 0, 0)}" size="{SHANK_RADIUS_M:.9g}"
                contype="0" conaffinity="0" mass="0"/>
        </body>
      </body>
    </body>{''.join(pads)}
  </worldbody>
  <contact>
    {chr(10).join('    ' + p for p in pairs)}
  </contact>
  <actuator>
    <motor name="hip" joint="hip" gear="1"/>
    <motor name="knee" joint="knee" gear="1"/>
    <motor name="neck" joint="neck" gear="1"/>
  </actuator>
</mujoco>
"""


@dataclass(eq=False)
class Scene:
    """A built replay model and the ids needed to drive and read it."""

    planned: PlannedTransfer
    settings: ReplaySettings
    m: mujoco.MjModel
    d: mujoco.MjData
    gid: dict
    bid: dict
    jq: dict  # joint -> qpos address
    jv: dict  # joint -> dof address
    pad_q: dict  # side -> qpos address of the pad's free joint
    pad_v: dict


def build_scene(planned: PlannedTransfer, settings: ReplaySettings | None = None) -> Scene:
    """The MuJoCo model of ``planned`` (module docstring)."""
    st = settings or ReplaySettings()
    m = mujoco.MjModel.from_xml_string(_xml(planned, st))
    if st.patient == "passive":
        for i, j in enumerate(JOINTS):
            m.dof_damping[m.jnt_dofadr[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, j)]] = st.passive_damping_Nms_rad[i]
    d = mujoco.MjData(m)
    name = lambda kind, n: mujoco.mj_name2id(m, kind, n)  # noqa: E731
    gid = {n: name(mujoco.mjtObj.mjOBJ_GEOM, n) for n in ("back", "thigh", "shank", "head", "mattress", "seat", "backrest", "floor",
                                                           *(f"pad_{s}" for s in SIDES))}
    bid = {n: name(mujoco.mjtObj.mjOBJ_BODY, n) for n in ("trunk", "head", "thigh", "shank")}
    jids = {j: name(mujoco.mjtObj.mjOBJ_JOINT, j) for j in ("root", *JOINTS)}
    jq = {j: int(m.jnt_qposadr[i]) for j, i in jids.items()}
    jv = {j: int(m.jnt_dofadr[i]) for j, i in jids.items()}
    pad_q, pad_v = {}, {}
    for s in SIDES:
        i = name(mujoco.mjtObj.mjOBJ_JOINT, f"pad_{s}_free")
        pad_q[s], pad_v[s] = int(m.jnt_qposadr[i]), int(m.jnt_dofadr[i])
    return Scene(planned, st, m, d, gid, bid, jq, jv, pad_q, pad_v)


def set_person(scene: Scene, qh, offset=(0.0, 0.0, 0.0)) -> None:
    """Put the person at the package's ``q`` (6,) (plane translated by ``offset``, m), at rest."""
    pl = scene.planned.placement
    d = scene.d
    qh = np.asarray(qh, float)
    p = pl.to_world(qh[0], qh[1]) + np.asarray(offset, float)
    R = plane_frame(pl.head_side) @ r_ccw(qh[2])
    a = scene.jq["root"]
    d.qpos[a:a + 3] = p
    d.qpos[a + 3:a + 7] = _quat(R)
    for j, v in zip(JOINTS, posture_angles(qh)):
        d.qpos[scene.jq[j]] = v
    d.qvel[:] = 0.0


# ---------------------------------------------------------------------------------------------
# driving: pad poses from the package FK, the patient's joint torques
# ---------------------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Drive:
    """What the replay follows, sampled at every MuJoCo step of ``[t0, t1]`` (s)."""

    t_s: np.ndarray  # (k,)
    pad_p: dict  # side -> (k, 3) world position of the pad frame, m
    pad_R: dict  # side -> (k, 3, 3)
    angles: np.ndarray  # (k, 3) planned theta_h, theta_k, theta_n, rad
    rates: np.ndarray  # (k, 3)
    moments: np.ndarray  # (k, 3) the planner's M_hip, M_knee, M_neck (nan where not carried), N·m
    spin: dict | None = None  # side -> (k,) spin about world x replacing the FK's (nan: keep the FK's), rad/s


def make_drive(planned: PlannedTransfer, t0: float, t1: float, dt: float, loads=None, pad_axial: str = "planned",
               pad_source: str = "fk", pad_spin: str = "fk") -> Drive:
    """Robot joints interpolated (cubic Hermite in ``q``, ``qd`` of the control samples) at every
    step, pad poses by ``frame_poses``; planned posture angles likewise; the planner's joint moments
    interpolated linearly (zero-order where a neighbour is not carried)."""
    tr = planned.trajectory
    rb, hb = tr.layout.robot, tr.layout.human
    t = t0 + dt * np.arange(int(round((t1 - t0) / dt)) + 1)
    t = np.clip(t, 0.0, tr.t_s[-1])
    qr = CubicHermiteSpline(tr.t_s, tr.q[:, rb], tr.qd[:, rb])(t)
    ang = posture_angles(tr.q[:, hb])
    # rates of the angles are linear in qd (the pi offset drops out)
    angd = np.stack([tr.qd[:, hb][:, 2] - tr.qd[:, hb][:, 3], tr.qd[:, hb][:, 4] - tr.qd[:, hb][:, 3],
                     tr.qd[:, hb][:, 5] - tr.qd[:, hb][:, 2]], -1)
    spl = CubicHermiteSpline(tr.t_s, ang, angd)
    robot = planned.robot
    poses = frame_poses(robot, qr, [robot.pads[s].frame for s in SIDES])
    loads = loads if loads is not None else planner_loads(planned)
    M = np.stack([loads["M_hip"], loads["M_knee"], loads["M_neck"]], -1)
    Mi = np.stack([np.interp(t, tr.t_s, np.nan_to_num(M[:, k], nan=0.0)) for k in range(3)], -1)
    carried_i = np.interp(t, tr.t_s, tr.carried.astype(float)) > 0.5
    Mi[~carried_i] = np.nan
    pad_p = {s: np.array(poses[robot.pads[s].frame][0]) for s in SIDES}
    if pad_source == "targets":
        from transfer_planner.planning.geometry import contact_geometry

        qh = CubicHermiteSpline(tr.t_s, tr.q[:, hb], tr.qd[:, hb])(t)
        off = np.stack([np.interp(t, tr.t_s, tr.plane_offset_m[:, k]) for k in range(3)], -1)
        pl, hm = planned.placement, planned.human
        g = contact_geometry(hm.human, qh[:, 2], qh[:, 3], qh[:, 0], qh[:, 1], hm.d_back_m, hm.d_thigh_m)
        carried_t = np.interp(t, tr.t_s, tr.carried.astype(float)) > 0.5
        for side, region in ((pl.back_side, "back"), (pl.thigh_side, "thigh")):
            (cx, cz), (nx, nz) = g[region]
            c = pl.to_world(cx, cz) + off
            n = np.stack([np.zeros_like(nx), pl.head_side * nx, nz], -1)
            target = c + robot.pads[side].radius_m * n
            pad_p[side][carried_t, 1:] = target[carried_t, 1:]
    if pad_axial == "held":  # along the pad axis (world x, the support IK's forearm direction): held while carried
        carried_t = np.interp(t, tr.t_s, tr.carried.astype(float)) > 0.5
        off_x = np.interp(t, tr.t_s, tr.plane_offset_m[:, 0])
        for s in SIDES:
            step = np.diff(pad_p[s][:, 0])
            step = np.where(carried_t[:-1] & carried_t[1:], np.diff(off_x), step)  # free motions (retreat) as planned
            pad_p[s][1:, 0] = pad_p[s][0, 0] + np.cumsum(step)
    spin = None
    if pad_spin == "rolling":
        pl = planned.placement
        qhd = CubicHermiteSpline(tr.t_s, tr.q[:, hb], tr.qd[:, hb])(t, 1)
        carried_t = np.interp(t, tr.t_s, tr.carried.astype(float)) > 0.5
        # patient CCW is a rotation about world (head_side, 0, 0): phi3 under the back, phi1 under the thigh
        spin = {pl.back_side: np.where(carried_t, pl.head_side * qhd[:, 2], np.nan),
                pl.thigh_side: np.where(carried_t, pl.head_side * qhd[:, 3], np.nan)}
    return Drive(t, pad_p,
                 {s: np.asarray(poses[robot.pads[s].frame][1]) for s in SIDES}, spl(t), spl(t, 1), Mi, spin)


def _set_pads(scene: Scene, drive: Drive, k: int) -> None:
    d, dt = scene.d, scene.settings.timestep_s
    k1 = min(k + 1, drive.t_s.size - 1)
    for s in SIDES:
        a, v = scene.pad_q[s], scene.pad_v[s]
        p0, p1 = drive.pad_p[s][k], drive.pad_p[s][k1]
        R0, R1 = drive.pad_R[s][k], drive.pad_R[s][k1]
        d.qpos[a:a + 3] = p0
        d.qpos[a + 3:a + 7] = _quat(R0)
        d.qvel[v:v + 3] = (p1 - p0) / dt
        dR = R1 @ R0.T  # world-frame increment
        w = np.array([dR[2, 1] - dR[1, 2], dR[0, 2] - dR[2, 0], dR[1, 0] - dR[0, 1]]) * 0.5 / dt
        if drive.spin is not None and np.isfinite(drive.spin[s][k]):
            w[0] = drive.spin[s][k]  # about world x (the pad axis): rolling with the supported link
        d.qvel[v + 3:v + 6] = R0.T @ w  # free joint: angular velocity in the body frame


def _joint_torques(scene: Scene, drive: Drive, k: int) -> np.ndarray:
    st, d = scene.settings, scene.d
    th = np.array([d.qpos[scene.jq[j]] for j in JOINTS])
    thd = np.array([d.qvel[scene.jv[j]] for j in JOINTS])
    if st.patient == "passive":
        return np.array([float(passive_hip_moment_Nm(th[0], th[1])), 0.0, 0.0])
    if st.patient == "servo":
        kp, kv, ff = np.array(st.servo_kp_Nm_rad), np.array(st.servo_kv_Nms_rad), 0.0
    else:
        kp, kv = np.array(st.kp_Nm_rad), np.array(st.kv_Nms_rad)
        ff = drive.moments[k]
        if not np.all(np.isfinite(ff)):  # not carried: the patient holds the posture (servo, no planner moment)
            ff = 0.0
            kp, kv = np.array(st.free_kp_Nm_rad), np.array(st.free_kv_Nms_rad)
    return ff + kp * (drive.angles[k] - th) + kv * (drive.rates[k] - thd)


# ---------------------------------------------------------------------------------------------
# reading
# ---------------------------------------------------------------------------------------------


def _link_frame(scene: Scene, body: str):
    """World (u, posterior n, lateral) of the trunk or thigh body."""
    R = scene.d.xmat[scene.bid[body]].reshape(3, 3)
    u, lat, z = R[:, 0], R[:, 1], R[:, 2]
    return u, (-z if body == "trunk" else z), lat


def pad_loads(scene: Scene) -> dict[str, np.ndarray]:
    """Per pad side: the summed force of the pad on the person, world (3,), N (``mj_contactForce``)."""
    m, d = scene.m, scene.d
    out = {s: np.zeros(3) for s in SIDES}
    f6 = np.zeros(6)
    pads = {scene.gid[f"pad_{s}"]: s for s in SIDES}
    for i in range(d.ncon):
        con = d.contact[i]
        g1, g2 = int(con.geom[0]), int(con.geom[1])
        if g1 in pads or g2 in pads:
            mujoco.mj_contactForce(m, d, i, f6)
            world = con.frame.reshape(3, 3).T @ f6[:3]  # force of geom1 on geom2
            if g1 in pads:
                out[pads[g1]] += world
            else:
                out[pads[g2]] -= world
    return out


def _pair_name(scene: Scene, g1: int, g2: int) -> str:
    n1 = mujoco.mj_id2name(scene.m, mujoco.mjtObj.mjOBJ_GEOM, g1)
    n2 = mujoco.mj_id2name(scene.m, mujoco.mjtObj.mjOBJ_GEOM, g2)
    return f"{n1}<->{n2}"


def person_state(scene: Scene) -> dict:
    """Hip world position (3,), trunk inclination ``alpha`` and the joint angles (rad)."""
    d, pl = scene.d, scene.planned.placement
    a = scene.jq["root"]
    u = d.xmat[scene.bid["trunk"]].reshape(3, 3)[:, 0]
    xp = np.array([0.0, pl.head_side, 0.0])
    return {"hip": d.qpos[a:a + 3].copy(), "alpha": math.atan2(float(u[2]), float(u @ xp)),
            "angles": np.array([d.qpos[scene.jq[j]] for j in JOINTS]), "lateral_u": float(u[0])}


def lowest_body_gap(scene: Scene, ground: str) -> float:
    """Smallest signed distance of the person's geoms to ``ground`` (``mattress`` / ``seat``), m."""
    m, d = scene.m, scene.d
    ft = np.zeros(6)
    return min(mujoco.mj_geomDistance(m, d, scene.gid[g], scene.gid[ground], 1.0, ft) for g in ("back", "thigh", "shank", "head"))


# ---------------------------------------------------------------------------------------------
# the replay
# ---------------------------------------------------------------------------------------------


@dataclass(eq=False)
class Replay:
    """Recorded replay of ``[t0, t1]`` of the planned trajectory (plus ``settle_s`` before and ``after_s`` after).

    Time series at the recorded steps (``t_s``: trajectory time; the settle phase is at ``t0``):
    ``F`` side -> (r, 3) pad force on the person (world, N); ``N``/``f``/``lat`` region -> (r,)
    normal, tangential (along the link) and lateral force of the pad on the person; ``hip`` (r, 3);
    ``alpha`` (r,); ``angles`` (r, 3). ``contacts``: pair name -> list of (t, penetration m) while
    touching; ``phase`` per record: ``settle`` | ``replay`` | ``after``.
    """

    scene: Scene
    t_s: list = field(default_factory=list)
    phase: list = field(default_factory=list)
    F: dict = field(default_factory=lambda: {s: [] for s in SIDES})
    N: dict = field(default_factory=lambda: {"back": [], "thigh": []})
    f: dict = field(default_factory=lambda: {"back": [], "thigh": []})
    lat: dict = field(default_factory=lambda: {"back": [], "thigh": []})
    hip: list = field(default_factory=list)
    alpha: list = field(default_factory=list)
    angles: list = field(default_factory=list)
    tau: list = field(default_factory=list)
    contacts: dict = field(default_factory=dict)
    wall_s: float = 0.0
    release_gap_m: float | None = None

    def arrays(self) -> dict:
        out = {"t_s": np.array(self.t_s), "phase": np.array(self.phase), "hip": np.array(self.hip),
               "alpha": np.array(self.alpha), "angles": np.array(self.angles), "tau": np.array(self.tau)}
        for r in ("back", "thigh"):
            out[f"N_{r}"], out[f"f_{r}"], out[f"lat_{r}"] = np.array(self.N[r]), np.array(self.f[r]), np.array(self.lat[r])
        return out


def _record(rep: Replay, t: float, phase: str, tau) -> None:
    sc = rep.scene
    pl = sc.planned.placement
    F = pad_loads(sc)
    for s in SIDES:
        rep.F[s].append(F[s])
    for region, side, body in (("back", pl.back_side, "trunk"), ("thigh", pl.thigh_side, "thigh")):
        u, n, lat = _link_frame(sc, body)
        rep.N[region].append(float(-F[side] @ n))
        rep.f[region].append(float(F[side] @ u))
        rep.lat[region].append(float(F[side] @ lat))
    ps = person_state(sc)
    rep.t_s.append(t), rep.phase.append(phase), rep.hip.append(ps["hip"]), rep.alpha.append(ps["alpha"])
    rep.angles.append(ps["angles"]), rep.tau.append(np.asarray(tau, float).copy())


def _census(rep: Replay, t: float) -> None:
    d = rep.scene.d
    for i in range(d.ncon):
        con = d.contact[i]
        if con.dist < 0.0:
            rep.contacts.setdefault(_pair_name(rep.scene, int(con.geom[0]), int(con.geom[1])), []).append((t, -float(con.dist)))


def replay(planned: PlannedTransfer, t0: float, t1: float, settings: ReplaySettings | None = None, *,
           start_state=None, loads=None, release_t: float | None = None) -> Replay:
    """Replay the trajectory on ``[t0, t1]`` (s): the person starts at rest at the trajectory's
    patient state at ``t0`` (or ``start_state``: a ``(qpos, qvel)`` of an earlier replay), settles
    for ``settle_s`` with the robot at rest there, then follows; ``after_s`` at rest at the end.
    ``release_t``: at the first step at or after this time, the person's lowest gap to the seat is
    stored as ``release_gap_m``."""
    import time

    st = settings or ReplaySettings()
    sc = build_scene(planned, st)
    tr = planned.trajectory
    dt = st.timestep_s
    drive = make_drive(planned, t0, t1, dt, loads, st.pad_axial, st.pad_source, st.pad_spin)
    i0 = min(int(round(t0 * tr.rate_Hz)), tr.n - 1)
    if start_state is None:
        set_person(sc, tr.q[i0, tr.layout.human], tr.plane_offset_m[i0])
    else:
        qpos, qvel = start_state
        sc.d.qpos[:] = qpos
        sc.d.qvel[:] = qvel
    rep = Replay(sc)
    m, d = sc.m, sc.d
    k_settle, k_after = int(round(st.settle_s / dt)), int(round(st.after_s / dt))
    n = drive.t_s.size
    wall0 = time.perf_counter()
    plan = [("settle", 0)] * k_settle + [("replay", k) for k in range(n)] + [("after", n - 1)] * k_after
    for step, (phase, k) in enumerate(plan):
        _set_pads(sc, drive, k)
        if phase != "replay":  # the robot at rest
            for s in SIDES:
                d.qvel[sc.pad_v[s]:sc.pad_v[s] + 6] = 0.0
        tau = _joint_torques(sc, drive, k if phase == "replay" else (0 if phase == "settle" else n - 1))
        d.ctrl[:] = tau
        if release_t is not None and phase == "replay" and drive.t_s[k] >= release_t - 1e-9 and rep.release_gap_m is None:
            mujoco.mj_forward(m, d)
            rep.release_gap_m = lowest_body_gap(sc, "seat")
        mujoco.mj_step(m, d)
        if step % st.record_every == 0 or step == len(plan) - 1:
            _record(rep, float(drive.t_s[k]), phase, tau)
            _census(rep, float(drive.t_s[k]))
    rep.wall_s = time.perf_counter() - wall0
    return rep


def control_period_means(rep: Replay, planned: PlannedTransfer, segments) -> dict:
    """The replay's pad loads averaged over each control period (``1 / rate_Hz``, centred on the
    trajectory's samples) inside ``segments``, against the planner's at those samples.

    Averaging over the control period is what the planner's samples stand for (the momentum
    the pads pass on per period); it removes the single-step contact drop-outs of MuJoCo's
    capsule–box contact (one 1-ms step without the contact and a ~10 ms transient after it).
    Returns ``t_s`` (m,), and per region ``N_<r>``/``f_<r>`` (replay) and ``N_<r>_plan``/``f_<r>_plan`` (m,).
    """
    tr = planned.trajectory
    A = rep.arrays()
    t, ph = A["t_s"], A["phase"]
    on = ph == "replay"
    half = 0.5 / tr.rate_Hz
    idx = tr.segment_index()
    names = np.array([tr.segments[int(k)].name for k in idx])
    samples = [i for i in range(tr.n) if names[i] in segments and t[on].min() + half <= tr.t_s[i] <= t[on].max() - half]
    out = {"t_s": tr.t_s[samples]}
    loads = planner_loads(planned)
    for r in ("back", "thigh"):
        for c in ("N", "f"):
            vals = A[f"{c}_{r}"]
            out[f"{c}_{r}"] = np.array([vals[on & (np.abs(t - tr.t_s[i]) <= half + 1e-9)].mean() for i in samples])
            out[f"{c}_{r}_plan"] = loads[f"{c}_{r}"][samples]
    return out


def relative_errors(means: dict) -> dict:
    """Per region: the largest ``|F_replay − F_plan| / |F_plan|`` (in-plane force vector), and the
    largest normal and tangential errors over ``|F_plan|``."""
    out = {}
    for r in ("back", "thigh"):
        Fp = np.hypot(means[f"N_{r}_plan"], means[f"f_{r}_plan"])
        dN = means[f"N_{r}"] - means[f"N_{r}_plan"]
        df = means[f"f_{r}"] - means[f"f_{r}_plan"]
        out[r] = {"vector": float(np.max(np.hypot(dN, df) / Fp)), "normal": float(np.max(np.abs(dN) / Fp)),
                  "tangential": float(np.max(np.abs(df) / Fp))}
    return out


# ---------------------------------------------------------------------------------------------
# the questions: start, carry, end, contacts
# ---------------------------------------------------------------------------------------------

DECLARED = {
    "mattress": {("mattress", g) for g in ("back", "thigh", "shank", "head")},
    "seat": {(c, g) for c in ("seat", "backrest") for g in ("back", "thigh", "shank", "head")},
}


def declared_pairs(planned: PlannedTransfer, t: float) -> set:
    """The pairs issue 15 declares at time ``t``: pads ↔ body at the contacts (the carried samples);
    body ↔ mattress until the end of the lift-off; body ↔ seat and backrest from the set-down on."""
    pl = planned.placement
    out = set()
    tr = planned.trajectory
    i = min(int(round(t * tr.rate_Hz)), tr.n - 1)
    if tr.carried[i]:
        out |= {(f"pad_{pl.back_side}", "back"), (f"pad_{pl.thigh_side}", "thigh")}
    if t <= planned.segment("lift_off").t_end_s + 1e-9:
        out |= DECLARED["mattress"]
    if t >= planned.segment("set_down").t_start_s - 1e-9:
        out |= DECLARED["seat"]
    return out


def undeclared_contacts(rep: Replay) -> dict:
    """Pair name -> (first time s, last time s, largest penetration m, samples) of every touching pair
    that is not declared at its time (``declared_pairs``)."""
    out = {}
    for name, hits in rep.contacts.items():
        a, b = name.split("<->")
        bad = [(t, p) for t, p in hits if (a, b) not in declared_pairs(rep.scene.planned, t)
               and (b, a) not in declared_pairs(rep.scene.planned, t)]
        if bad:
            out[name] = (bad[0][0], bad[-1][0], max(p for _, p in bad), len(bad))
    return out


@dataclass(frozen=True)
class StartRest:
    """The person released at the planner's lying pose with the robot still away (the approach).

    ``planned_gap_m``: the lowest body surface above the mattress in the planned lying pose;
    ``hip_drop_m``: how far the hip fell to rest; ``sag_m``: the mattress's compression at rest
    (largest penetration of a body geom); ``stiffness_N_m``: weight / sag; ``support_N``: the
    mattress's total vertical force at rest; ``max_speed_m_s``: the hip's speed at the end;
    ``contacts``: the touching pairs at the end; ``alpha_rad``: trunk inclination at rest.
    """

    planned_gap_m: float
    hip_drop_m: float
    sag_m: float
    stiffness_N_m: float
    support_N: float
    weight_N: float
    max_speed_m_s: float
    contacts: tuple
    alpha_rad: float


def rest_on_mattress(planned: PlannedTransfer, settings: ReplaySettings | None = None, settle_s: float = 2.0) -> tuple:
    """The person starts at rest in the planner's lying pose with the robot in its start pose
    (the trajectory's first sample) and is left to settle for ``settle_s`` (s): where do they come
    to rest? Returns ``(StartRest, (qpos, qvel))`` (the rested state, to replay on from)."""
    st = dataclasses.replace(settings or ReplaySettings(), settle_s=settle_s, after_s=0.0, record_every=50)
    tr = planned.trajectory
    sc0 = build_scene(planned, st)
    set_person(sc0, tr.q[0, tr.layout.human], tr.plane_offset_m[0])
    mujoco.mj_forward(sc0.m, sc0.d)
    gap0 = lowest_body_gap(sc0, "mattress")
    hip0 = sc0.d.qpos[sc0.jq["root"] + 2]
    rep = replay(planned, 0.0, 0.0, st)
    sc = rep.scene
    m, d = sc.m, sc.d
    mujoco.mj_forward(m, d)
    support = np.zeros(3)
    f6 = np.zeros(6)
    pen = 0.0
    touching = set()
    for i in range(d.ncon):
        con = d.contact[i]
        if con.dist < 0:
            touching.add(_pair_name(sc, int(con.geom[0]), int(con.geom[1])))
        if sc.gid["mattress"] in (int(con.geom[0]), int(con.geom[1])):
            mujoco.mj_contactForce(m, d, i, f6)
            sign = 1.0 if int(con.geom[0]) == sc.gid["mattress"] else -1.0  # force of geom1 on geom2
            support += sign * (con.frame.reshape(3, 3).T @ f6[:3])
            pen = max(pen, -float(con.dist))
    weight = planned.human.human.total_mass_kg * G
    hip = d.qpos[sc.jq["root"]:sc.jq["root"] + 3]
    v = d.qvel[sc.jv["root"]:sc.jv["root"] + 3]
    start = StartRest(float(gap0), float(hip0 - hip[2]), pen, weight / pen if pen > 0 else math.inf, float(support[2]), weight,
                      float(np.linalg.norm(v)), tuple(sorted(touching)), person_state(sc)["alpha"])
    return start, (d.qpos.copy(), d.qvel.copy())


def approach_from_rest(planned: PlannedTransfer, rested, settings: ReplaySettings | None = None) -> dict:
    """From the rested state (``rest_on_mattress``), the approach and the insertion replayed: the
    undeclared contacts (``undeclared_contacts``) and how far the robot pushes the hip (m)."""
    st = dataclasses.replace(settings or ReplaySettings(), settle_s=0.0, after_s=0.0, record_every=5)
    rep = replay(planned, 0.0, planned.segment("insertion").t_end_s, st, start_state=rested)
    hip = np.asarray(rep.hip)
    return {"undeclared": undeclared_contacts(rep), "hip_displacement_m": float(np.max(np.linalg.norm(hip - hip[0], axis=1))),
            "hip_end_m": hip[-1]}


@dataclass(frozen=True)
class EndState:
    """Release and end of the transfer replayed from the lift-off to ``after_s`` past the retreat.

    Release (the retreat's first sample): ``release_gap_m`` (lowest body surface above the seat),
    ``release_hip_above_seat_m``. End: ``hip_m`` (3,), ``hip_offset_m`` (3,) from the planned seat
    place (the chair's ``hip_robot_m`` at ``seat + e_thigh``: the thigh's posterior surface on
    the seat), ``alpha_rad`` (trunk inclination, 90° upright), ``angles_rad`` (hip, knee, neck),
    ``touching`` (pairs touching at the end), ``undeclared`` (``undeclared_contacts``), and
    ``max_speed_m_s`` of the hip at the end.
    """

    release_gap_m: float
    release_hip_above_seat_m: float
    hip_m: np.ndarray
    hip_offset_m: np.ndarray
    alpha_rad: float
    angles_rad: np.ndarray
    touching: tuple
    undeclared: dict
    max_speed_m_s: float
    replay: Replay = field(repr=False, default=None)


def replay_to_end(planned: PlannedTransfer, settings: ReplaySettings | None = None, start: str = "set_down") -> EndState:
    """Replay from rest at the planned start of segment ``start`` (default the set-down) through the
    retreat (+ ``after_s``), recording the release and the end."""
    st = settings or ReplaySettings()
    t_rel = planned.segment("retreat").t_start_s
    rep = replay(planned, planned.segment(start).t_start_s, planned.segment("retreat").t_end_s, st, release_t=t_rel)
    sc = rep.scene
    A = rep.arrays()
    k = int(np.argmin(np.abs(np.where(A["phase"] == "replay", A["t_s"], np.inf) - t_rel)))
    seat_top = float(planned.scenario.chair.seat_height_m)
    release_hip = float(A["hip"][k][2] - seat_top)
    release_gap = float(rep.release_gap_m) if rep.release_gap_m is not None else math.nan
    d = sc.d
    touching = set()
    for i in range(d.ncon):
        con = d.contact[i]
        if con.dist < 0:
            touching.add(_pair_name(sc, int(con.geom[0]), int(con.geom[1])))
    ps = person_state(sc)
    place = np.array([*planned.scenario.chair.hip_robot_m, seat_top + planned.human.human.surfaces.e_thigh_m])
    v = d.qvel[sc.jv["root"]:sc.jv["root"] + 3]
    return EndState(release_gap, release_hip, ps["hip"], ps["hip"] - place, ps["alpha"], ps["angles"], tuple(sorted(touching)),
                    undeclared_contacts(rep), float(np.linalg.norm(v)), rep)
