"""The robot's collision geometry, coal distances through pinocchio, named pairs, declared contacts and
the clearance check along a trajectory (issue 15 §3, §4, §6).

Independent answers: the URDF's own ``<visual>`` elements (read with ElementTree), the package's own
forward kinematics (``robot.kinematics``), and closed-form distances of spheres and boxes placed by
hand.
"""

from __future__ import annotations

import math
from xml.etree import ElementTree

import numpy as np
import pytest

from transfer_planner.errors import InputError
from transfer_planner.robot import frame_poses, load_robot
from transfer_planner.robot.model import PACKAGED_ROBOTS
from transfer_planner.world.clearance import trajectory_clearances
from transfer_planner.world.collision import (
    SELF_PAIR_MIN_TREE_DISTANCE,
    DeclaredContact,
    ShapePair,
    build_collision_scene,
    coal_geometry,
    distance_request,
    robot_collision_model,
    robot_self_pairs,
    standard_pairs,
)
from transfer_planner.world.distance import clearances
from transfer_planner.world.shapes import Box, Capsule, Cylinder, Pose, Shape, Sphere, pose_from_axis

GEOMETRY_TOL_M = 1e-9
"""coal's GJK/EPA run at 1e-9 m (collision.DISTANCE_TOLERANCE_M); closed-form answers agree to that."""


@pytest.fixture(scope="module", params=PACKAGED_ROBOTS)
def robot(request):
    return load_robot(request.param)


def _urdf_links(robot):
    return {el.get("name"): el for el in ElementTree.parse(robot.urdf_path).getroot().findall("link")}


def _geometry_xml(el):
    g = el.find("geometry")[0]
    return g.tag, {k: tuple(float(x) for x in v.split()) for k, v in g.attrib.items()}


# ---------------------------------------------------------------------------------------------
# the robot's volume
# ---------------------------------------------------------------------------------------------


def test_every_link_with_a_body_has_collision_geometry_equal_to_its_visual(robot):
    links = _urdf_links(robot)
    bodies = {name for name, el in links.items() if el.find("visual") is not None}
    assert len(bodies) == 17  # base, waist, torso and 7 per arm
    for name in bodies:
        el = links[name]
        vis, col = el.findall("visual"), el.findall("collision")
        assert len(col) == len(vis) == 1, name
        assert _geometry_xml(col[0]) == _geometry_xml(vis[0]), name
        assert col[0].find("origin").attrib == vis[0].find("origin").attrib, name
        tag, _ = _geometry_xml(col[0])
        assert tag in ("box", "cylinder", "sphere"), name
    rc = robot_collision_model(robot)
    assert sorted(rc.links) == sorted(bodies)
    assert rc.names == tuple(f"robot.{link}" for link in rc.links)


def _solid_inertia(geometry, mass_kg):
    """Principal inertia about the centre of a solid primitive, local axes (cylinder axis z), kg·m²."""
    if isinstance(geometry, Sphere):
        return np.full(3, 0.4 * mass_kg * geometry.radius_m**2)
    if isinstance(geometry, Cylinder):
        r, length = geometry.radius_m, 2 * geometry.half_length_m
        side = mass_kg * (3 * r**2 + length**2) / 12
        return np.array([side, side, 0.5 * mass_kg * r**2])
    a, b, c = (2 * h for h in geometry.half_extents_m)
    return mass_kg / 12 * np.array([b**2 + c**2, a**2 + c**2, a**2 + b**2])


def test_collision_shapes_carry_the_links_inertia(robot):
    """Each link's URDF inertia is that of a solid of its collision shape (centred on its centre of mass)."""
    rc = robot_collision_model(robot)
    q = np.zeros(robot.n_dof)
    for shape, link in zip(rc.shapes(q), rc.links):
        node = robot.frame_node(link)
        p, R = frame_poses(robot, q, [link])[link]
        np.testing.assert_allclose(shape.pose.translation_m, p + R @ robot.link_com[node], atol=1e-9, err_msg=link)
        local = shape.pose.rotation.T @ R  # link axes in the shape's axes
        inertia_shape_axes = local @ robot.link_inertia[node] @ local.T
        expected = _solid_inertia(shape.geometry, robot.link_mass[node])
        # the URDF states the inertias to 4-6 significant digits; rpy 1.5708 is pi/2 to 4e-6 rad
        np.testing.assert_allclose(np.diag(inertia_shape_axes), expected, rtol=2e-3, atol=1e-7, err_msg=link)


def test_pad_collision_cylinder_is_the_pad_the_mechanics_uses(robot):
    rc = robot_collision_model(robot)
    shapes = {s.name: s for s in rc.shapes(robot.configuration(robot.comfort))}
    for side, pad in robot.pads.items():
        g = shapes[f"robot.{pad.frame}"].geometry
        assert isinstance(g, Cylinder)
        assert g.radius_m == pytest.approx(pad.radius_m, abs=1e-12)
        assert 2 * g.half_length_m == pytest.approx(pad.length_m, abs=1e-12)


def test_collision_shapes_follow_the_package_kinematics(robot):
    """pinocchio's placement of each collision shape = our FK of its link ∘ the URDF collision origin."""
    rng = np.random.default_rng(7)
    rc = robot_collision_model(robot)
    links = _urdf_links(robot)
    for _ in range(5):
        q = rng.uniform(np.maximum(robot.lower, -2.0), np.minimum(robot.upper, 2.0))
        poses = frame_poses(robot, q, list(rc.links))
        for shape, link in zip(rc.shapes(q), rc.links):
            p, R = poses[link]
            origin = links[link].find("collision/origin")
            xyz = np.array([float(v) for v in origin.get("xyz").split()])
            roll, pitch, yaw = (float(v) for v in origin.get("rpy").split())
            Rz = np.array([[math.cos(yaw), -math.sin(yaw), 0], [math.sin(yaw), math.cos(yaw), 0], [0, 0, 1]])
            Ry = np.array([[math.cos(pitch), 0, math.sin(pitch)], [0, 1, 0], [-math.sin(pitch), 0, math.cos(pitch)]])
            Rx = np.array([[1, 0, 0], [0, math.cos(roll), -math.sin(roll)], [0, math.sin(roll), math.cos(roll)]])
            np.testing.assert_allclose(shape.pose.translation_m, p + R @ xyz, atol=1e-9)
            np.testing.assert_allclose(shape.pose.rotation, R @ Rz @ Ry @ Rx, atol=1e-9)


def test_self_pairs_are_arm_against_other_arm_and_body(robot):
    pairs = robot_self_pairs(robot)
    names = {frozenset((p.a, p.b)) for p in pairs}
    pad_l, pad_r = (f"robot.{robot.pads[s].frame}" for s in ("left", "right"))
    assert frozenset((pad_l, pad_r)) in names
    assert frozenset(("robot.torso_link", pad_l)) in names
    assert frozenset(("robot.base_link", pad_r)) in names
    for p in pairs:
        arms = (_arm(p.a), _arm(p.b))
        assert arms[0] != arms[1] and set(arms) & {"left", "right"}, p.name  # never two links of one arm
    # the upper arm sits on the torso at the shoulder (2 joints apart): excluded by construction
    rc = robot_collision_model(robot)
    upper = [n for n in rc.names if "upper_arm" in n]
    assert all(frozenset(("robot.torso_link", u)) not in names for u in upper)
    assert SELF_PAIR_MIN_TREE_DISTANCE == 3
    # per arm: elbow, forearm, pad, wrist, hand against torso, waist, base (5 x 3), the upper arm against
    # waist and base, the shoulder against the base; arm against arm 7 x 7 less shoulder-shoulder
    # (2 joints apart through the torso)
    assert len(pairs) == 2 * (5 * 3 + 2 + 1) + 7 * 7 - 1


def _arm(name: str) -> str:
    link = name.split(".", 1)[1]
    return "left" if link.startswith(("left_", "l_")) else "right" if link.startswith(("right_", "r_")) else "body"


def test_carry_configuration_is_free_of_self_collision_and_home_is_not(robot):
    """Numbers in data/robots/README.md: carry clear by >= 3 cm; home 3.0 cm into the torso's sides."""
    rep = clearances(robot.configuration("carry"), [], [], robot_self_pairs(robot), robot=robot)
    assert rep.min_distance_m > 0.029, rep.closest.name
    home = clearances(np.zeros(robot.n_dof), [], [], robot_self_pairs(robot), robot=robot)
    # upper arms hanging at the shoulder offset y_s: the elbow sphere (radius r) reaches y_s - r, the
    # torso's side is at its half width w: depth w - (y_s - r) = 0.21 - 0.18 (0.18 - 0.15 small robot)
    assert home.min_distance_m == pytest.approx(-0.03, abs=1e-6)
    assert "torso_link" in home.closest.name


# ---------------------------------------------------------------------------------------------
# distances against closed-form answers
# ---------------------------------------------------------------------------------------------


def _hand_frame(robot, q, side="left"):
    rc = robot_collision_model(robot)
    return next(s for s in rc.shapes(q) if "hand" in s.name and _arm(s.name) == side)


@pytest.mark.parametrize("height_m", [0.10, 0.02, 0.0])
def test_sphere_above_the_hand_box_closed_form(robot, height_m):
    """A sphere on the hand box's local z axis: d = height - half thickness - radius (negative inside)."""
    q = robot.configuration("carry")
    hand = _hand_frame(robot, q)
    hz = hand.geometry.half_extents_m[2]
    r = 0.03
    centre = hand.pose.apply(np.array([0.0, 0.0, height_m]))
    ball = Shape("person.ball", Sphere(r), Pose(translation_m=centre))
    pair = ShapePair(hand.name, "person.ball")
    rep = clearances(q, [ball], [], [pair], robot=robot)
    c = rep[pair.name]
    expected = height_m - hz - r if height_m >= hz else -(min(hand.geometry.half_extents_m) - height_m) - r
    assert c.distance_m == pytest.approx(expected, abs=GEOMETRY_TOL_M)
    # witness points: on the sphere's surface and the box's surface along the hand's z axis
    np.testing.assert_allclose(c.point_b_m, centre - r * hand.pose.rotation[:, 2], atol=1e-7)
    if height_m >= hz:
        np.testing.assert_allclose(c.point_a_m, hand.pose.apply(np.array([0.0, 0.0, hz])), atol=1e-7)
    assert c.penetration_m == pytest.approx(max(0.0, -expected), abs=GEOMETRY_TOL_M)


def test_world_shape_pairs_and_witness_order(robot):
    """Capsule ↔ box and cylinder ↔ sphere in the world, in both pair orders."""
    q = robot.configuration("carry")
    bed = Shape("bed.frame", Box((0.45, 1.0, 0.1)), Pose(translation_m=[3.0, 0.0, 0.5]))
    leg = Shape("person.leg", Capsule(0.05, 0.2), pose_from_axis([2.0, 0.0, 0.55], [2.4, 0.0, 0.55]))
    post = Shape("chair.post", Cylinder(0.02, 0.3), Pose(translation_m=[3.0, 2.0, 0.3]))
    ball = Shape("person.ball", Sphere(0.1), Pose(translation_m=[3.0, 1.93, 0.3]))
    pairs = [ShapePair("person.leg", "bed.frame"), ShapePair("bed.frame", "person.leg"),
             ShapePair("person.ball", "chair.post")]
    with pytest.raises(InputError, match="listed twice"):
        clearances(q, [leg, ball], [bed, post], pairs, robot=robot)
    rep = clearances(q, [leg, ball], [bed, post], pairs[1:], robot=robot)
    c = rep["bed.frame<->person.leg"]
    assert c.distance_m == pytest.approx(2.55 - 2.4 - 0.05, abs=GEOMETRY_TOL_M)
    assert c.point_a_m[0] == pytest.approx(2.55, abs=1e-7) and c.point_b_m[0] == pytest.approx(2.45, abs=1e-7)
    assert rep["person.leg<->bed.frame"] is c  # either order finds the pair
    c = rep["person.ball<->chair.post"]
    assert c.distance_m == pytest.approx(-(0.1 + 0.02 - 0.07), abs=GEOMETRY_TOL_M)
    assert c.distance_m < 0 and c.penetration_m == pytest.approx(-c.distance_m)
    assert rep.closest is c and rep.below(0.0) == (c,)


def test_cylinder_in_a_box_corner_has_the_right_depth(robot):
    """The robot's waist (vertical cylinder) in the corner of a bed box: depth = radius - distance from
    the axis to the box's vertical edge. coal's EPA gets this wrong at tolerances <= 1e-8 m
    (collision.EPA_TOLERANCE_M)."""
    q = np.zeros(robot.n_dof)
    waist = next(s for s in robot_collision_model(robot).shapes(q) if s.name == "robot.waist_link")
    r = waist.geometry.radius_m
    corner = np.array([0.10, 0.02])  # the box (x, y beyond the corner) has its vertical edge inside the cylinder
    half = np.array([0.45, 1.0, 0.3])
    centre = [corner[0] + half[0], corner[1] + half[1], 0.3]
    bed = Shape("bed.solid", Box(tuple(half)), Pose(translation_m=centre))
    rep = clearances(q, [], [bed], [("robot.waist_link", "bed.solid")], robot=robot)
    expected = -(r - np.hypot(*corner))
    assert rep.closest.distance_m == pytest.approx(expected, abs=1e-6)
    # the same query straight to coal with the package's request (the configuration that fails at 1e-9)
    import coal

    res = coal.DistanceResult()
    d = coal.distance(coal_geometry(waist.geometry), coal.Transform3s(waist.pose.rotation, waist.pose.translation_m),
                      coal_geometry(bed.geometry), coal.Transform3s(np.eye(3), np.array(centre)), distance_request(), res)
    assert d == pytest.approx(expected, abs=1e-6)


def test_declared_contacts_are_reported_apart(robot):
    q = robot.configuration("carry")
    pad = f"robot.{robot.pads['left'].frame}"
    rc = robot_collision_model(robot)
    pad_shape = next(s for s in rc.shapes(q) if s.name == pad)
    body = Shape("person.upper_body", Capsule(0.05, 0.2),
                 pose_from_axis(pad_shape.pose.apply([0.09, 0.0, -0.2]), pad_shape.pose.apply([0.09, 0.0, 0.2])))
    pairs = [ShapePair(pad, "person.upper_body"), ShapePair("robot.torso_link", "person.upper_body")]
    rep = clearances(q, [body], [], pairs, robot=robot, declared=[(pad, "person.upper_body")])
    assert [c.name for c in rep.declared] == [pairs[0].name]
    # the capsule's axis runs 0.09 m above the pad's axis, parallel to it and within its length
    assert rep.declared[0].distance_m == pytest.approx(0.09 - robot.pads["left"].radius_m - 0.05, abs=1e-8)
    assert [c.name for c in rep.pairs] == [pairs[1].name]
    with pytest.raises(InputError, match="not one of the checked pairs"):
        clearances(q, [body], [], pairs[1:], robot=robot, declared=[(pad, "person.upper_body")])


@pytest.mark.parametrize("bad, match", [
    ([ShapePair("robot.torso_link", "person.nobody")], "no such shape"),
    ([("robot.torso_link", "robot.torso_link")], "not paired with itself"),
])
def test_bad_pairs_are_one_line_input_errors(robot, bad, match):
    with pytest.raises(InputError, match=match) as exc:
        clearances(robot.configuration("carry"), [], [], bad, robot=robot)
    assert "\n" not in str(exc.value)


def test_duplicate_shape_names_and_wrong_q_are_refused(robot):
    s = Shape("bed.frame", Box((0.1, 0.1, 0.1)))
    with pytest.raises(InputError, match="unique"):
        clearances(robot.configuration("carry"), [], [s, s], [], robot=robot)
    with pytest.raises(InputError, match="robot.torso_link"):
        clearances(robot.configuration("carry"), [], [Shape("robot.torso_link", Sphere(0.1))], [], robot=robot)
    with pytest.raises(InputError, match="robot_q"):
        clearances(np.zeros(3), [], [], [], robot=robot)


def test_standard_pairs_cover_every_robot_link_against_person_and_world(robot):
    person = [Shape("person.trunk", Capsule(0.1, 0.3)), Shape("person.thigh", Capsule(0.08, 0.2))]
    world = [Shape("bed.frame", Box((0.4, 1.0, 0.2)))]
    pairs = standard_pairs(robot, person, world)
    n_robot = len(robot_collision_model(robot).names)
    assert len(pairs) == n_robot * 3 + 2 * 1 + len(robot_self_pairs(robot))
    assert not any(p.a.startswith("person.") and p.b.startswith("person.") for p in pairs)


# ---------------------------------------------------------------------------------------------
# along a trajectory
# ---------------------------------------------------------------------------------------------


def _drive(robot, n=401, duration_s=4.0, y_end_m=-1.6):
    """The base drives along -y from 0 to ``y_end_m`` at constant speed, the arms in the carry pose."""
    t = np.linspace(0.0, duration_s, n)
    q = np.tile(robot.configuration("carry"), (n, 1))
    q[:, robot.joint_index(robot.groups["base"][1])] = y_end_m * t / duration_s
    return t, q


def test_planted_obstacle_in_the_base_path_is_caught_with_pair_and_time(robot):
    """A 0.2 m box on the floor at y = -1.0 in the base's path: the base's side face meets it when the
    base centre has driven ``1.0 - 0.1 - half width``; the deepest overlap is at the path's end."""
    t, q = _drive(robot)
    rc = robot_collision_model(robot)
    base = next(s for s in rc.shapes(q[0]) if s.name == "robot.base_link")
    half_width = base.geometry.half_extents_m[1]
    box = Shape("obstacle.box", Box((0.1, 0.1, 0.1)), Pose(translation_m=[0.0, -1.0, 0.1]))
    pairs = standard_pairs(robot, [], [box], self_pairs=False)
    report = trajectory_clearances(robot, t, q, [], [box], pairs)
    hits = report.violations(0.0)
    assert hits and hits[0].name == "robot.base_link<->obstacle.box"
    speed = 1.6 / 4.0
    t_contact = (1.0 - 0.1 - half_width) / speed
    k = report.pairs.index(hits[0].pair)
    first = report.t_s[np.flatnonzero(report.distances_m[:, k] < 0.0)[0]]
    assert first == pytest.approx(t_contact, abs=t[1] - t[0] + 1e-9)
    assert [(h.name, t_first) for h, t_first in report.first_below(0.0)] == [(hits[0].name, first)]
    # a 5 cm margin is crossed 5 cm of travel earlier
    t_margin = dict((h.name, tf) for h, tf in report.first_below(0.05))[hits[0].name]
    assert t_margin == pytest.approx(t_contact - 0.05 / speed, abs=t[1] - t[0] + 1e-9)
    # the translational depth is the smallest push that separates them: along y the overlap of the
    # two spans, along z the box's full 0.2 m height (the base spans z 0 to its top, above 0.2 m)
    y_c = -1.6 * report.t_s / 4.0
    overlap_y = np.minimum(-0.9, y_c + half_width) - np.maximum(-1.1, y_c - half_width)
    np.testing.assert_allclose(-report.distances_m[:, k], np.minimum(overlap_y, 0.2), atol=1e-6)
    assert hits[0].max_penetration_m == pytest.approx(0.2, abs=1e-6)
    i = int(np.searchsorted(report.t_s, hits[0].time_min_s))
    assert overlap_y[i] >= 0.2 - 1e-6
    # without the obstacle the same drive is clear
    far = Shape("obstacle.box", Box((0.1, 0.1, 0.1)), Pose(translation_m=[0.0, 3.0, 0.1]))
    assert not trajectory_clearances(robot, t, q, [], [far], pairs).violations(0.0)


def test_planted_obstacle_in_the_arm_path_names_the_arm_link(robot):
    """A box above the base, beside the left forearm's sweep when the waist turns: caught, named."""
    n = 201
    t = np.linspace(0.0, 2.0, n)
    q = np.tile(robot.configuration("carry"), (n, 1))
    q[:, robot.joint_index(robot.groups["torso"][0])] = np.linspace(0.0, 1.2, n)  # waist yaw to the left
    rc = robot_collision_model(robot)
    hand_end = next(s for s in rc.shapes(q[-1]) if "hand" in s.name and _arm(s.name) == "left")
    box = Shape("obstacle.box", Box((0.05, 0.05, 0.05)), Pose(translation_m=hand_end.pose.translation_m))
    report = trajectory_clearances(robot, t, q, [], [box], standard_pairs(robot, [], [box], self_pairs=False))
    hits = report.violations(0.0)
    assert hits and any("hand" in h.name for h in hits)
    assert all(h.pair.a.startswith("robot.") and h.pair.b == "obstacle.box" for h in hits)
    assert all(h.time_min_s > 1.0 for h in hits)  # only late in the turn


def test_declared_window_along_a_trajectory(robot):
    """The same pair counts as a declared contact inside its window and as a violation outside it."""
    t, q = _drive(robot)
    box = Shape("obstacle.box", Box((0.1, 0.1, 0.1)), Pose(translation_m=[0.0, -1.0, 0.1]))
    pair = ShapePair("robot.base_link", "obstacle.box")
    report = trajectory_clearances(robot, t, q, [], [box], [pair], [DeclaredContact(pair, from_s=2.0, to_s=3.0)])
    declared = report.history(pair.name, declared=True)
    checked = report.history(pair.name)
    assert declared.n_samples + checked.n_samples == t.size
    assert declared.min_distance_m < 0 and 2.0 <= declared.time_min_s <= 3.0
    # the base (half width w) overlaps the box while its centre is within 0.1 + w of y = -1.0
    w = next(s for s in robot_collision_model(robot).shapes(q[0]) if s.name == "robot.base_link").geometry.half_extents_m[1]
    assert checked.min_distance_m < 0 and not 2.0 <= checked.time_min_s <= 3.0
    k = report.pairs.index(pair)
    hit_t = report.t_s[(report.distances_m[:, k] < 0) & ~report.declared[:, k]]
    t_in, t_out = (1.0 - 0.1 - w) / 0.4, (1.0 + 0.1 + w) / 0.4
    assert hit_t.min() == pytest.approx(t_in, abs=0.011) and hit_t.max() == pytest.approx(t_out, abs=0.011)
    assert report.violations(0.0) == (checked,)


def test_person_shapes_move_per_sample(robot):
    """A ball that moves with time: its distance to a fixed wall is known in closed form at every sample."""
    t = np.linspace(0.0, 1.0, 11)
    q = np.tile(robot.configuration("carry"), (t.size, 1))
    wall = Shape("room.wall", Box((0.05, 1.0, 1.0)), Pose(translation_m=[5.0, 0.0, 1.0]))

    def ball(ti):
        return [Shape("person.ball", Sphere(0.1), Pose(translation_m=[4.0 + 0.5 * ti, 0.0, 1.0]))]

    report = trajectory_clearances(robot, t, q, ball, [wall], [("person.ball", "room.wall")])
    np.testing.assert_allclose(report.distances_m[:, 0], 4.95 - (4.0 + 0.5 * t) - 0.1, atol=GEOMETRY_TOL_M)
    h = report.checked[0]
    assert h.time_min_s == 1.0 and h.min_distance_m == pytest.approx(0.35, abs=GEOMETRY_TOL_M)
    np.testing.assert_allclose(h.point_b_m, [4.95, 0.0, 1.0], atol=1e-7)
    scene = build_collision_scene(robot, ball(0.0), [wall], [("person.ball", "room.wall")])
    with pytest.raises(InputError, match="person.ball"):  # only poses may change, not sizes
        scene.update(q[0], [Shape("person.ball", Sphere(0.2))])
    with pytest.raises(InputError, match="once each"):
        scene.update(q[0], [])


def test_bad_trajectory_input_is_a_one_line_error(robot):
    t, q = _drive(robot, n=5)
    box = Shape("obstacle.box", Box((0.1, 0.1, 0.1)))
    pairs = [("robot.base_link", "obstacle.box")]
    for args, match in [((t[::-1], q), "increase"), ((t, q[:3]), "one row per sample"),
                        ((t, q[:, :3]), "robot_q")]:
        with pytest.raises(InputError, match=match) as exc:
            trajectory_clearances(robot, *args, [], [box], pairs)
        assert "\n" not in str(exc.value)
    with pytest.raises(InputError, match="one shape list per sample"):
        trajectory_clearances(robot, t, q, [[box]], [], pairs)
    with pytest.raises(InputError, match="from_s <= to_s"):
        DeclaredContact(ShapePair(*pairs[0]), from_s=2.0, to_s=1.0)
