"""The person's volume: the ANSUR II regressions, the shapes per link, the one body surface shared
with the mechanics (checked with coal, independently of the package's geometry), and resting on a
surface."""

import math

import coal
import numpy as np
import pytest

from transfer_planner.human.anthropometry import from_subject
from transfer_planner.human.mechanics import contact_points
from transfer_planner.human.model import ContactSurfaces
from transfer_planner.human.posture import posture_to_q
from transfer_planner.world.body import (
    MEASURES,
    PatientPlane,
    body_dimensions,
    body_shapes,
    lowest_z_m,
    regressions,
    rest_on_surface,
)
from transfer_planner.world.collision import coal_geometry
from transfer_planner.world.shapes import Box, Capsule, Cylinder, Sphere

# ---- regressions -----------------------------------------------------------------------------


def test_every_measure_has_a_regression_per_sex_with_its_fit():
    table = regressions()
    assert set(table) == {(s, m) for s in ("male", "female") for m in MEASURES}
    for r in table.values():
        assert r.n == (4082 if r.sex == "male" else 1986)  # the ANSUR II public release
        assert 0.1 < r.r2 < 0.9 and 0.0 < r.see_m < 0.03


def test_sample_means_are_ansur_ii_and_the_fit_passes_through_them():
    # Gordon et al. 2014 summary statistics: men 1756 mm and 85.5 kg, women 1629 mm and 67.8 kg.
    for r in regressions().values():
        stature, mass = (1.756, 85.5) if r.sex == "male" else (1.629, 67.8)
        assert r.mean_stature_m == pytest.approx(stature, abs=6e-4) and r.mean_mass_kg == pytest.approx(mass, abs=0.06)
        # least squares with an intercept passes through the means; the stored coefficients keep
        # 6-8 digits, so within 0.1 mm
        assert r(r.mean_stature_m, r.mean_mass_kg) == pytest.approx(r.mean_m, abs=1e-4), r.measure


def test_known_values_against_an_independent_source():
    # Drillis & Contini (1966) hip width 0.191 H (biomechanics-facts.md §1.3) against the ANSUR II
    # hip breadth at the male sample mean: another population and era, so within 5 %.
    d = body_dimensions("male", 1.756, 85.5)
    assert d["hipbreadth"] == pytest.approx(0.191 * 1.756, rel=0.05)
    # the mechanics' thigh offset (a thigh radius, 0.048 H) against the mean thigh radius here, 10 %
    r_thigh = 0.25 * (d["thighcircumference"] + d["lowerthighcircumference"]) / math.pi
    assert r_thigh == pytest.approx(0.048 * 1.756, rel=0.10)


@pytest.mark.parametrize("sex", ["male", "female"])
def test_regressions_grow_with_mass_and_with_stature_at_a_fixed_bmi(sex):
    for h in (1.5, 1.75, 2.0):
        lighter, heavier = body_dimensions(sex, h, 55.0), body_dimensions(sex, h, 95.0)
        for m in MEASURES:
            assert heavier[m] > lighter[m], (m, h)
    # At BMI 25 every measure grows with stature (at a fixed mass, girths fall with stature: slimmer).
    heights = np.linspace(1.5, 2.0, 11)
    for m in MEASURES:
        values = [body_dimensions(sex, h, 25.0 * h * h)[m] for h in heights]
        assert np.all(np.diff(values) > 0), m


@pytest.mark.parametrize("sex", ["male", "female"])
def test_regressions_stay_sane_over_the_scenario_domain(sex):
    # The scenario allows 1.2-2.2 m and BMI 12-60 (mass 20-250 kg): every measure stays a body size.
    for h in (1.2, 1.5, 1.8, 2.2):
        for bmi in (12.0, 18.5, 30.0, 60.0):
            mass = min(max(bmi * h * h, 20.0), 250.0)
            d = body_dimensions(sex, h, mass)
            for m in MEASURES:
                assert 0.02 < d[m] < 1.6, (m, h, bmi, d[m])
    mean = body_dimensions(sex, 1.70, 70.0)
    # the trunk is wider than deep, the chest breadth below the shoulder (bideltoid) breadth
    assert 0.6 < mean["chestdepth"] / mean["chestbreadth"] < 1.0
    assert mean["chestbreadth"] < mean["bideltoidbreadth"]


# ---- shapes and the one body surface ---------------------------------------------------------

PLANE = PatientPlane(plane_x_m=0.55, hip_y_m=0.0, head_side=1)


def _coal(shape):
    """coal geometry and placement of a ``world.shapes`` shape (the package's conversion, checked in
    test_world_collision.py)."""
    return coal_geometry(shape.geometry), coal.Transform3s(np.array(shape.pose.rotation), np.array(shape.pose.translation_m))


def _distance(a, b):
    ga, ta = _coal(a)
    gb, tb = _coal(b)
    return coal.distance(ga, ta, gb, tb, coal.DistanceRequest(), coal.DistanceResult())


def _pad(name, contact_xz, normal_xz, radius):
    """A forearm pad as the mechanics places it (DESIGN.md "Pad geometry"): its axis along world x
    (across the patient plane) at the contact point plus the pad radius along the outward normal."""
    from transfer_planner.world.shapes import Pose, Shape, pose_from_axis

    center = PLANE.to_world(np.asarray(contact_xz) + radius * np.asarray(normal_xz))
    pose = pose_from_axis(center - [0.25, 0, 0], center + [0.25, 0, 0])
    return Shape(name, Cylinder(radius, 0.25), Pose(pose.rotation, pose.translation_m))


def _random_postures(n, seed=3):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        alpha, hip, knee, neck = rng.uniform([-5, 0, 0, 0], [60, 110, 110, 30])
        q = posture_to_q(*np.radians([alpha, hip, knee, neck]), x_hip=rng.uniform(-0.2, 0.2), z_hip=rng.uniform(0.6, 1.1))
        yield q, rng


@pytest.mark.parametrize("surfaces", [None, ContactSurfaces(e_back_m=0.07, e_thigh_m=0.06, back_width_m=0.3, thigh_width_m=0.3)])
def test_pads_placed_by_the_mechanics_touch_the_volume(surfaces):
    # One body surface: a pad tangent to the mechanics' contact point (offsets e_b, e_t from the
    # joint lines) touches the trunk box holding the contact and both thighs - distance 0 by coal -
    # for any posture and contact, and for contact offsets other than the defaults.
    human = from_subject("male", 1.75, 70.0, surfaces=surfaces)
    R = 0.06
    for q, rng in _random_postures(25):
        d_b = rng.uniform(0.05, 0.95) * human.upper_body.length_m
        d_t = rng.uniform(0.05, 0.95) * human.thigh.length_m
        shapes = {s.name: s for s in body_shapes(human, q, PLANE)}
        p_b, p_t = contact_points(human, q, d_b, d_t)
        phi3, phi1 = q[2], q[3]
        n3, n1 = np.array([np.sin(phi3), -np.cos(phi3)]), np.array([-np.sin(phi1), np.cos(phi1)])
        back, thigh = _pad("pad.back", p_b, n3, R), _pad("pad.thigh", p_t, n1, R)
        frac = d_b / human.upper_body.length_m
        trunk = "person.pelvis" if frac < 0.2415 else "person.abdomen" if frac < 0.5987 else "person.chest"
        if min(abs(frac - 0.2415), abs(frac - 0.5987)) > 0.01:  # not on the edge between two boxes
            assert _distance(back, shapes[trunk]) == pytest.approx(0.0, abs=1e-6), (trunk, frac)
        for side in ("left", "right"):
            assert _distance(thigh, shapes[f"person.thigh_{side}"]) == pytest.approx(0.0, abs=1e-6)
        # ... and one millimetre further out it is clear of them
        back_out = _pad("x", p_b + 1e-3 * n3, n3, R)
        assert min(_distance(back_out, shapes[n]) for n in ("person.pelvis", "person.abdomen", "person.chest")) == pytest.approx(1e-3, abs=2e-6)


def test_shapes_follow_the_head_side_and_anatomy():
    # The person's left is superior x anterior: lying supine with the head to robot +y and the face
    # up, their left is robot +x (head_side +1); head_side -1 mirrors it.
    human = from_subject("female", 1.62, 60.0)
    q = posture_to_q(0.0, 0.0, 0.0, 0.0, z_hip=0.8)
    for hs in (1, -1):
        plane = PatientPlane(0.55, 0.0, hs)
        s = {x.name: x for x in body_shapes(human, q, plane)}
        left, right = s["person.thigh_left"].pose.translation_m, s["person.thigh_right"].pose.translation_m
        assert np.sign(left[0] - right[0]) == hs
        assert np.sign(s["person.head"].pose.translation_m[1]) == hs and np.sign(s["person.foot_left"].pose.translation_m[1]) == -hs
    # breadth and depth of the chest box are the regressions', the depth vertical when lying
    d = body_dimensions("female", 1.62, 60.0)
    chest = s["person.chest"]
    extents_world = np.abs(chest.pose.rotation) @ np.asarray(chest.geometry.half_extents_m)
    assert 2 * extents_world[0] == pytest.approx(d["chestbreadth"]) and 2 * extents_world[2] == pytest.approx(d["chestdepth"])


def test_rest_on_surface_puts_the_lowest_point_on_it():
    # Lying flat, the lowest body point lies max(offset) below the hip line: the thighs' e_t, the
    # back plane's e_b (trunk, arms, head), the calves' radius, the heels (foot length behind the
    # ankle x 1/4). Written out here from the dimensions.
    human = from_subject("male", 1.75, 70.0)
    d = body_dimensions("male", 1.75, 70.0)
    q = posture_to_q(0.0, 0.0, 0.0, 0.0, z_hip=0.824)
    offsets = {"thigh": human.surfaces.e_thigh_m, "back": human.surfaces.e_back_m,
               "calf": d["calfcircumference"] / (2 * math.pi), "heel": 0.25 * d["footlength"]}
    r = rest_on_surface(human, q, PLANE, 0.60)
    assert r.float_m == pytest.approx(0.824 - max(offsets.values()) - 0.60, abs=1e-12)
    assert r.touching == ("person.thigh_left", "person.thigh_right")
    rested = body_shapes(human, np.r_[q[:1], r.z_hip_m, q[2:]], PLANE)
    assert min(lowest_z_m(s) for s in rested) == pytest.approx(0.60, abs=1e-12)


def test_lowest_point_of_each_primitive():
    # Checked against coal: the distance from each shape to a thin slab just below its reported
    # lowest point is the gap left.
    from transfer_planner.world.shapes import Pose, Shape, pose_from_axis

    rng = np.random.default_rng(5)
    for geom in (Sphere(0.1), Capsule(0.05, 0.2), Cylinder(0.07, 0.15), Box((0.1, 0.2, 0.05))):
        for _ in range(10):
            a = rng.normal(size=3)
            pose = pose_from_axis([0, 0, 1.0], np.array([0, 0, 1.0]) + a)
            shape = Shape("s", geom, Pose(pose.rotation, [0.1, -0.2, 1.0]))
            low = lowest_z_m(shape)
            slab = Shape("slab", Box((5.0, 5.0, 0.01)), Pose(translation_m=[0, 0, low - 0.01 - 0.02]))
            assert _distance(shape, slab) == pytest.approx(0.02, abs=1e-6)
