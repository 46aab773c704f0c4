"""Cross-check of ``human.mechanics.loads`` against MuJoCo (an independent engine).

Issue: "a planar two-body person (trunk+head, thigh+shank) resting on two horizontal cylinders
with friction and a hip servo, let to settle, whose contact forces equal the model's for the
servo's hip moment within 1 %."

The MuJoCo scene is built in ``tests/mujoco_person.py`` (see its docstring for the full design
and the sign mapping). In short: body A = upper body + head welded at ``theta_n``, body B = thigh +
shank welded at ``theta_k``, joined by a hip hinge driven by a stiff position servo; the root has
slide x, slide z and a hinge about -y, so the system is exactly planar with dof
``(x_hip, z_hip, phi3, theta_h)``. Inertials are the exact sums of the package links. Each body
carries a flat box whose posterior face lies at the package's offset ``e`` from the link line; the
supports are world-fixed horizontal cylinders (axis y, radius 0.06 m), modelled as MuJoCo
capsules whose caps never touch (in the x–z plane a capsule's side *is* the cylinder; MuJoCo's
generic cylinder–box collision occasionally returned a wrong normal for this flat-on-round
contact, the capsule–box routine is exact). Friction mu = 1.2, condim 3, elliptic cones,
impratio 100, noslip iterations; stiff solref (penetration ~1e-7 m).

After settling (velocities ~1e-6), the test reads the posture (joint angles), the servo moment
(``actuator_force`` = flexion-sense ``M_h``, gear 1, hinge about +y), and the contact forces
(``mj_contactForce`` rotated to the world, on the human's geom, summed per support). The contact
distances ``d_b``, ``d_t`` fed to the package are measured: the point on ``hip + d u + e n`` whose
moment about the hip reproduces the summed contact force's moment (MuJoCo applies each force at
``contact.pos``). The package is then evaluated both with the nominal surface offsets and with the
measured ones (they differ by half the penetration).

Postures: lying nearly flat with a flexed hip, and an inclined trunk with the hip at 90 deg, the
latter also with a servo preload that squeezes the person between the supports (large hip moment,
so the M_h coupling of the model is exercised; flipping the sign of M_h there is far outside 1 %).
Friction is substantial at both contacts in every case and stays inside the cone (sticking).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mujoco")

import mujoco  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
import mujoco_person as mp  # noqa: E402
from transfer_planner.conventions import G  # noqa: E402
from transfer_planner.human.mechanics import loads  # noqa: E402

TOL = 0.01
"""The issue's 1 %: |MuJoCo - package| per force component, relative to that contact's force magnitude."""

MU = 1.2

CASES = {
    # name: (alpha, theta_h, theta_k, theta_n) deg, d_b, d_t (m), servo preload (rad)
    "flat_flexed_hip": ((5.0, 50.0, 90.0, 10.0), 0.30, 0.35, 0.002),
    "inclined_hip90": ((40.0, 90.0, 90.0, 10.0), 0.30, 0.35, 0.0),
    "inclined_hip90_preloaded": ((40.0, 90.0, 90.0, 10.0), 0.30, 0.35, -0.005),
}

COMPONENTS = ("N_back", "f_back", "N_thigh", "f_thigh")


def _settled(name):
    posture_deg, d_b, d_t, preload = CASES[name]
    person = mp.example_person()
    scene = mp.build(person, tuple(math.radians(v) for v in posture_deg), d_b, d_t, mu=MU, preload_rad=preload)
    mp.settle(scene, 3.0)
    return person, scene, mp.read(scene)


@pytest.fixture(scope="module", params=list(CASES))
def settled(request):
    return (request.param, *_settled(request.param))


def test_mujoco_inertials_are_the_sum_of_the_package_links(settled):
    _, person, scene, reading = settled
    m, d = scene.mjmodel, scene.mjdata
    up = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "upper")
    leg = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "leg")
    assert m.body_mass[up] == pytest.approx(person.upper_body.mass_kg + person.head.mass_kg, rel=1e-12)
    assert m.body_mass[leg] == pytest.approx(person.thigh.mass_kg + person.shank.mass_kg, rel=1e-12)
    # Whole-body COM from MuJoCo vs from the package's link geometry at the settled q.
    x, z, p3, p1, p2, p4 = reading.q
    hip = np.array([x, z])
    u = {k: np.array([math.cos(a), math.sin(a)]) for k, a in zip((1, 2, 3, 4), (p1, p2, p3, p4))}
    th, sh, ub, hd = person.links
    coms = [
        (th.mass_kg, hip + th.com_m * u[1]),
        (sh.mass_kg, hip + th.length_m * u[1] + sh.com_m * u[2]),
        (ub.mass_kg, hip + ub.com_m * u[3]),
        (hd.mass_kg, hip + ub.length_m * u[3] + hd.com_m * u[4]),
    ]
    com = sum(mass * c for mass, c in coms) / person.total_mass_kg
    mj_com = d.subtree_com[up]
    np.testing.assert_allclose([mj_com[0], mj_com[2]], com, atol=1e-9)
    assert abs(mj_com[1]) < 1e-12


def test_mujoco_settled_in_static_sticking_equilibrium(settled):
    _, person, scene, r = settled
    weight = person.total_mass_kg * G
    assert r.n_contacts[0] >= 1 and r.n_contacts[1] >= 1
    assert r.qvel_max < 1e-4 and r.qacc_max < 1e-3
    assert r.penetration_max < 1e-5
    # Whole-body equilibrium in MuJoCo: the two contact forces carry the weight.
    np.testing.assert_allclose(r.F_back + r.F_thigh, [0.0, weight], atol=1e-5 * weight)
    # The servo's moment is what acts on the hip dof (no other generalized force there at rest).
    hip_dof = scene.mjmodel.jnt_dofadr[mujoco.mj_name2id(scene.mjmodel, mujoco.mjtObj.mjOBJ_JOINT, "theta_h")]
    assert scene.mjdata.qfrc_actuator[hip_dof] == pytest.approx(r.M_h, rel=1e-12)
    # Both contacts push, carry real friction, and stick.
    for N, f in ((r.N_back, r.f_back), (r.N_thigh, r.f_thigh)):
        assert N > 0.05 * weight
        assert abs(f) < MU * N
    assert max(abs(r.f_back), abs(r.f_thigh)) > 0.1 * weight
    # The measured contact geometry is the intended one (softness moves it by micrometres).
    assert r.e_b == pytest.approx(person.surfaces.e_back_m, abs=1e-5)
    assert r.e_t == pytest.approx(person.surfaces.e_thigh_m, abs=1e-5)


@pytest.mark.parametrize("offsets", ["nominal", "measured"])
def test_contact_forces_equal_the_package_model_for_the_servo_moment(settled, offsets):
    name, person, _, r = settled
    model = person if offsets == "nominal" else mp.with_offsets(person, r.e_b, r.e_t)
    zeros = np.zeros(6)
    pkg = loads(model, r.q, zeros, zeros, r.d_b, r.d_t, r.M_h)
    weight = person.total_mass_kg * G
    scale = {"back": float(np.hypot(*r.F_back)), "thigh": float(np.hypot(*r.F_thigh))}
    lines, worst = [], 0.0
    for comp in COMPONENTS:
        mj_value, pkg_value = getattr(r, comp), float(getattr(pkg, comp))
        rel = abs(mj_value - pkg_value) / scale[comp.split("_")[1]]
        worst = max(worst, rel)
        lines.append(
            f"{comp}: mujoco {mj_value:9.3f} N  package {pkg_value:9.3f} N  "
            f"err/|F| {rel:.1e}  err/W {abs(mj_value - pkg_value) / weight:.1e}"
        )
    print(f"\n[{name}, {offsets} e] M_h = {r.M_h:.3f} N*m, d_b = {r.d_b:.6f}, d_t = {r.d_t:.6f}\n  " + "\n  ".join(lines))
    assert worst <= TOL, "\n".join(lines)


def test_sign_of_hip_moment_matters_in_the_comparison():
    """With the servo moment's sign flipped the package is far from MuJoCo: the check has teeth."""
    person, _, r = _settled("inclined_hip90_preloaded")
    assert abs(r.M_h) > 50.0
    zeros = np.zeros(6)
    flipped = loads(person, r.q, zeros, zeros, r.d_b, r.d_t, -r.M_h)
    err = max(abs(getattr(r, c) - float(getattr(flipped, c))) for c in COMPONENTS)
    assert err > 0.2 * person.total_mass_kg * G
