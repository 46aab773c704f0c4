"""MuJoCo twin of the package's human on two support cylinders (used by test_mechanics_mujoco.py).

Model design (all in MuJoCo's x–z plane, which *is* the patient plane: MuJoCo x = patient x,
MuJoCo z = patient z, gravity (0, 0, -G)):

* Sign mapping. A MuJoCo hinge about +y turns +z towards +x, i.e. clockwise in the patient
  (x→z counter-clockwise) sense. Hence the root hinge uses the axis ``0 -1 0`` so that its angle
  *is* ``phi3`` (CCW positive), and the hip hinge uses ``0 1 0`` so that its angle *is* the hip
  flexion ``theta_h`` (``phi1 = phi3 + pi - theta_h``). The generalized force conjugate to
  ``theta_h`` is exactly the package's flexion-sense hip moment (virtual work
  ``M_h (dphi3 - dphi1) = M_h dtheta_h``), so ``M_h = actuator_force`` of the hip servo (gear 1).
* Body A ("upper"): upper body + head welded at ``theta_n``. Local frame: x along ``u3``,
  local z = ``-n3`` (anterior). Joints: slide x, slide z, hinge (-y) → the system is exactly
  planar (4 dof: x_hip, z_hip, phi3, theta_h).
* Body B ("leg"): thigh + shank welded at ``theta_k``; child of A at the hip, body quat = rotation
  of pi about y, so local x = ``u1`` and local z = ``+n1`` (posterior).
* Inertials: explicit, the exact sum of the package links each body stands for (masses, COM,
  parallel-axis inertia about y). The out-of-plane principal moments are set equal to the
  in-plane one (they must satisfy MuJoCo's triangle inequality; they do not enter a planar
  system whose angular velocity is always along y).
* Contact surfaces: a thin box on each body whose posterior face lies at offset ``e`` from the
  link line (body material between the line and the face), long in y and long along the link
  around the intended contact, so the contact is always on the flat face. Supports: world-fixed
  horizontal cylinders with axis along y, radius ``R_CYL``, placed so that the target posture
  touches at the target ``d``. They are MuJoCo *capsules* longer than the boxes are wide, so only
  their cylindrical side is ever touched (in the x–z plane the same circle): MuJoCo's generic
  (convex) cylinder–box collision sometimes returned a wrong normal for this flat-on-round
  contact, whereas the dedicated capsule–box routine is exact. Only the two explicit ``<pair>``s collide (back box–cylinder 1, thigh
  box–cylinder 2); condim 3, elliptic cones, ``impratio`` large, stiff ``solref``.
* Hip servo: ``<position>`` actuator on the hip hinge, large ``kp``; joint damping on all four dof
  lets the system settle (zero at rest).

After settling, the contact forces are read with ``mj_contactForce`` (contact frame, rows of
``contact.frame``: normal first, pointing from geom1 to geom2; the returned force is the one
geom1 exerts on geom2, so it is negated when the human's geom is geom1), rotated to the world and
summed per support. MuJoCo applies a contact's force at ``contact.pos`` (midway in the
penetration), so the contact distance fed to the package is the point on the line
``hip + d u + e n`` where the summed force's moment about the hip is reproduced, with ``e`` the
measured normal offset of ``contact.pos`` (differs from the nominal offset by half the
penetration, micrometres).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import mujoco
import numpy as np

from transfer_planner.conventions import G
from transfer_planner.human.model import HumanModel, Link

R_CYL = 0.06
"""Support cylinder radius, m."""


def _combine(parts):
    """Mass, COM (x, z) and inertia about y at the COM of planar point-links ``(m, (x, z), I)``."""
    mass = sum(m for m, _, _ in parts)
    com = sum(m * np.asarray(c, dtype=float) for m, c, _ in parts) / mass
    inertia = sum(I + m * float(np.sum((np.asarray(c) - com) ** 2)) for m, c, I in parts)
    return mass, com, inertia


def _body_a(model: HumanModel, theta_n: float):
    """Upper body + head in A's local (x along u3, z = CCW normal) coordinates."""
    up, hd = model.upper_body, model.head
    neck = np.array([up.length_m, 0.0])
    head_com = neck + hd.com_m * np.array([math.cos(theta_n), math.sin(theta_n)])
    return _combine([(up.mass_kg, (up.com_m, 0.0), up.inertia_kgm2), (hd.mass_kg, head_com, hd.inertia_kgm2)])


def _body_b(model: HumanModel, theta_k: float):
    """Thigh + shank in B's local coordinates (x along u1, z = CCW normal = +n1)."""
    th, sh = model.thigh, model.shank
    knee = np.array([th.length_m, 0.0])
    shank_com = knee + sh.com_m * np.array([math.cos(theta_k), math.sin(theta_k)])
    return _combine([(th.mass_kg, (th.com_m, 0.0), th.inertia_kgm2), (sh.mass_kg, shank_com, sh.inertia_kgm2)])


def _f(*v) -> str:
    return " ".join(f"{x:.12g}" for x in v)


@dataclass
class Scene:
    """A built MuJoCo scene and what is needed to read it back."""

    mjmodel: mujoco.MjModel
    mjdata: mujoco.MjData
    theta_n: float
    theta_k: float
    mu: float


def build(model: HumanModel, posture, d_b: float, d_t: float, *, mu: float = 1.2, kp: float = 2.0e4,
          timestep: float = 5e-4, preload_rad: float = 0.0) -> Scene:
    """MuJoCo scene for ``posture = (alpha, theta_h, theta_k, theta_n)`` (rad), hip at the origin.

    The cylinders are placed so that this posture touches the back at ``d_b`` and the thigh at
    ``d_t``; the hip servo's set point is ``theta_h + preload_rad``: a preload makes the servo
    squeeze the person against the supports (friction holds it), which sets a sizeable hip
    moment in the statically indeterminate two-support equilibrium.
    """
    alpha, theta_h, theta_k, theta_n = posture
    e_b, e_t = model.surfaces.e_back_m, model.surfaces.e_thigh_m
    phi3, phi1 = alpha, alpha + math.pi - theta_h
    u3, n3 = np.array([math.cos(phi3), math.sin(phi3)]), np.array([math.sin(phi3), -math.cos(phi3)])
    u1, n1 = np.array([math.cos(phi1), math.sin(phi1)]), np.array([-math.sin(phi1), math.cos(phi1)])
    cyl_b = d_b * u3 + (e_b + R_CYL) * n3
    cyl_t = d_t * u1 + (e_t + R_CYL) * n1

    mA, cA, IA = _body_a(model, theta_n)
    mB, cB, IB = _body_b(model, theta_k)
    # B's local z is its CCW normal (= +n1, posterior), so the CCW coordinates are local (x, z).
    cB_local = (cB[0], cB[1])
    half_box = 0.01  # box half thickness (normal direction), m
    L = 0.25  # box half length along the link, m
    W = 0.3  # box half width along y, m
    xml = f"""
<mujoco model="person_on_cylinders">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="{timestep}" gravity="0 0 {-G}" cone="elliptic" impratio="100"
          iterations="200" tolerance="1e-12" noslip_iterations="50" noslip_tolerance="1e-12"
          integrator="implicitfast"/>
  <worldbody>
    <geom name="cyl_back" type="capsule" size="{R_CYL} 0.4" pos="{_f(cyl_b[0], 0, cyl_b[1])}"
          euler="{math.pi / 2} 0 0" contype="0" conaffinity="0"/>
    <geom name="cyl_thigh" type="capsule" size="{R_CYL} 0.4" pos="{_f(cyl_t[0], 0, cyl_t[1])}"
          euler="{math.pi / 2} 0 0" contype="0" conaffinity="0"/>
    <body name="upper" pos="0 0 0">
      <joint name="x_hip" type="slide" axis="1 0 0" damping="300"/>
      <joint name="z_hip" type="slide" axis="0 0 1" damping="300"/>
      <joint name="phi3" type="hinge" axis="0 -1 0" damping="60" ref="0"/>
      <inertial pos="{_f(cA[0], 0, cA[1])}" mass="{mA:.12g}" diaginertia="{_f(IA, IA, IA)}"/>
      <geom name="back" type="box" size="{_f(L, W, half_box)}" pos="{_f(d_b, 0, -e_b + half_box)}"
            contype="0" conaffinity="0" mass="0"/>
      <body name="leg" pos="0 0 0" quat="0 0 1 0">
        <joint name="theta_h" type="hinge" axis="0 1 0" damping="40"/>
        <inertial pos="{_f(cB_local[0], 0, cB_local[1])}" mass="{mB:.12g}" diaginertia="{_f(IB, IB, IB)}"/>
        <geom name="thigh" type="box" size="{_f(L, W, half_box)}" pos="{_f(d_t, 0, e_t - half_box)}"
              contype="0" conaffinity="0" mass="0"/>
      </body>
    </body>
  </worldbody>
  <contact>
    <pair geom1="back" geom2="cyl_back" condim="3" friction="{mu} {mu} 0.005 0.0001 0.0001"
          solref="0.002 1" solimp="0.99 0.999 0.001"/>
    <pair geom1="thigh" geom2="cyl_thigh" condim="3" friction="{mu} {mu} 0.005 0.0001 0.0001"
          solref="0.002 1" solimp="0.99 0.999 0.001"/>
  </contact>
  <actuator>
    <position name="hip_servo" joint="theta_h" kp="{kp}" ctrlrange="-3 3"/>
  </actuator>
</mujoco>
"""
    mjm = mujoco.MjModel.from_xml_string(xml)
    mjd = mujoco.MjData(mjm)
    mjd.qpos[:] = [0.0, 0.0, phi3, theta_h]
    mjd.ctrl[0] = theta_h + preload_rad
    return Scene(mjm, mjd, theta_n, theta_k, mu)


def settle(scene: Scene, seconds: float = 3.0) -> None:
    """Integrate with the servo on until the motion has died out."""
    m, d = scene.mjmodel, scene.mjdata
    mujoco.mj_step(m, d, nstep=int(round(seconds / m.opt.timestep)))
    mujoco.mj_forward(m, d)


@dataclass
class Reading:
    """Settled state read from MuJoCo, in the package's conventions."""

    q: np.ndarray  # package q = [x_hip, z_hip, phi3, phi1, phi2, phi4]
    M_h: float  # servo moment, flexion sense, N·m
    F_back: np.ndarray  # world (x, z) force on the human at the back, N
    F_thigh: np.ndarray
    N_back: float
    f_back: float
    N_thigh: float
    f_thigh: float
    d_b: float
    d_t: float
    e_b: float  # measured normal offset of contact.pos from the link line, m
    e_t: float
    n_contacts: tuple[int, int]
    qvel_max: float
    qacc_max: float
    penetration_max: float


def read(scene: Scene) -> Reading:
    """Settled posture, servo moment and per-support contact forces on the human."""
    m, d = scene.mjmodel, scene.mjdata
    x, z, phi3, theta_h = (float(v) for v in d.qpos)
    phi1 = phi3 + math.pi - theta_h
    q = np.array([x, z, phi3, phi1, phi1 + scene.theta_k, phi3 + scene.theta_n])
    hip = np.array([x, z])
    frames = {
        "back": (np.array([math.cos(phi3), math.sin(phi3)]), np.array([math.sin(phi3), -math.cos(phi3)])),
        "thigh": (np.array([math.cos(phi1), math.sin(phi1)]), np.array([-math.sin(phi1), math.cos(phi1)])),
    }
    gid = {name: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, name) for name in ("back", "thigh")}
    total = {k: np.zeros(2) for k in gid}
    moment = dict.fromkeys(gid, 0.0)
    offs = {k: [] for k in gid}
    count = dict.fromkeys(gid, 0)
    pen = 0.0
    f6 = np.zeros(6)
    for i in range(d.ncon):
        con = d.contact[i]
        mujoco.mj_contactForce(m, d, i, f6)
        world = con.frame.reshape(3, 3).T @ f6[:3]  # force of geom1 on geom2, world
        for key, g in gid.items():
            if g in (con.geom1, con.geom2):
                sign = -1.0 if con.geom1 == g else 1.0  # force on the human's geom
                F = sign * np.array([world[0], world[2]])
                r = np.array([con.pos[0], con.pos[2]]) - hip
                total[key] += F
                moment[key] += r[0] * F[1] - r[1] * F[0]
                offs[key].append(float(r @ frames[key][1]))
                count[key] += 1
        pen = max(pen, -float(con.dist))
    out = {}
    for key, (u, n) in frames.items():
        F = total[key]
        e = float(np.mean(offs[key])) if offs[key] else float("nan")
        # Point hip + d u + e n on the surface line with the same moment about the hip.
        uxF = u[0] * F[1] - u[1] * F[0]
        nxF = n[0] * F[1] - n[1] * F[0]
        out[key] = dict(F=F, N=float(-F @ n), f=float(F @ u), d=(moment[key] - e * nxF) / uxF, e=e)
    aid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_ACTUATOR, "hip_servo")
    return Reading(
        q=q,
        M_h=float(d.actuator_force[aid]),
        F_back=out["back"]["F"],
        F_thigh=out["thigh"]["F"],
        N_back=out["back"]["N"],
        f_back=out["back"]["f"],
        N_thigh=out["thigh"]["N"],
        f_thigh=out["thigh"]["f"],
        d_b=out["back"]["d"],
        d_t=out["thigh"]["d"],
        e_b=out["back"]["e"],
        e_t=out["thigh"]["e"],
        n_contacts=(count["back"], count["thigh"]),
        qvel_max=float(np.max(np.abs(d.qvel))),
        qacc_max=float(np.max(np.abs(d.qacc))),
        penetration_max=pen,
    )


def with_offsets(model: HumanModel, e_b: float, e_t: float) -> HumanModel:
    """The same person with the contact-surface offsets replaced (measured ones)."""
    return dataclasses.replace(model, surfaces=dataclasses.replace(model.surfaces, e_back_m=e_b, e_thigh_m=e_t))


def example_person() -> HumanModel:
    """A 70 kg adult, round numbers in the range of the usual anthropometric tables."""
    from transfer_planner.human.model import ContactSurfaces

    return HumanModel(
        thigh=Link(mass_kg=14.0, length_m=0.43, com_m=0.19, inertia_kgm2=0.25),
        shank=Link(mass_kg=8.4, length_m=0.50, com_m=0.25, inertia_kgm2=0.16),
        upper_body=Link(mass_kg=42.0, length_m=0.52, com_m=0.28, inertia_kgm2=1.6),
        head=Link(mass_kg=5.6, length_m=0.25, com_m=0.12, inertia_kgm2=0.03),
        surfaces=ContactSurfaces(e_back_m=0.10, e_thigh_m=0.07, back_width_m=0.3, thigh_width_m=0.25),
    )
