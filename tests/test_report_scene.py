"""Geometry of the report's animation frames (``report.scene``) and its load curves (``report.curves``).

The trajectory is the default scenario's plan carried through its toppra-retimed posture
adjustment (``report_fixtures``, ~2 s to build), with an approach before (not carried) and a base
travel after (carried).

Tolerances (written down, with their reasons):

* stick-figure segment lengths and directions, the projection's inverse, pad silhouettes of exactly
  known orientation: 1e-9 m (float64 trigonometry and sums of a few O(1) terms; differences are round-off);
* pad tangency (the pad axis at the contact point plus one pad radius along the outward normal, DESIGN.md
  "Pad geometry") where the patient is carried: 1e-6 m at the plan's knots (the planner's constraint
  tolerance; the first carried frame is knot 0), 1 mm in between (the robot's and the patient's
  coordinates are interpolated by one C2 spline each, so the rigid contact is kept only up to the
  interpolation error, measured ~2e-5 m here; 1 mm is 1/60 of the pad radius and below one pixel of
  the page's ~2.7 m wide scene);
* static equilibrium of the drawn forces (hold segment, qd = qdd = 0): 1e-9 of the body weight (the
  mechanics' linear solve; round-off);
* curves against the independent verification (``timing.verify.verify_samples``, its own load and
  pressure evaluation at the same samples): 1e-9 relative;
* meshes of the 3-D view (``report.scene3d``): vertices on the primitive's surface and the box's
  volume by the divergence theorem to 1e-12 (m, m³; sums of a few O(1) products, round-off); the
  3-D frames against the same shapes placed the slow way (``RobotCollisionModel.shapes``,
  ``Scene.person_shapes``): 1e-9 m (the same pinocchio placements and poses, composed in another order);
* furniture and robot-base silhouettes of the 2-D view against the scenario's numbers: 1e-9 m
  (a box's silhouette is its projected corners, exactly).
"""

import dataclasses
import math

import numpy as np
import pytest

import report_fixtures
from transfer_planner.conventions import G
from transfer_planner.errors import InputError
from transfer_planner.report.curves import load_curves
from transfer_planner.world.scene import build_scene as build_world
from transfer_planner.report.scene import PERSON_POINTS, build_scene, frame_indices, pad_silhouette, to_patient_plane


@pytest.fixture(scope="module")
def transfer():
    scenario, problem, robot, human, traj = report_fixtures.build()
    scene = build_scene(traj, problem=problem, robot=robot, human_limits=human, chair=scenario.chair,
                        world=build_world(scenario))
    return scenario, problem, robot, human, traj, scene


def test_frame_downsampling_keeps_the_first_and_last_state():
    t = np.arange(3001) / 100.0  # 30 s at 100 Hz
    idx = frame_indices(t, frame_rate_Hz=10.0, max_frames=400)
    assert idx[0] == 0 and idx[-1] == t.size - 1
    assert idx.size == 301 and np.all(np.diff(idx) > 0)  # ~10 Hz: 30 s · 10 + 1
    np.testing.assert_allclose(np.diff(t[idx]), 0.1, atol=0.011)  # even spread, one sample of jitter
    long = np.arange(12001) / 100.0  # 120 s: capped
    idx = frame_indices(long, frame_rate_Hz=10.0, max_frames=400)
    assert idx.size == 400 and idx[0] == 0 and idx[-1] == long.size - 1
    assert list(frame_indices(np.array([0.0, 0.01]))) == [0, 1]
    assert list(frame_indices(np.array([0.0]))) == [0]
    for bad in ({"frame_rate_Hz": 0.0}, {"max_frames": 1}, {"frame_rate_Hz": math.nan}):
        with pytest.raises(InputError):
            frame_indices(t, **bad)


def test_scene_frames_are_the_trajectory_samples(transfer):
    *_, traj, scene = transfer
    assert scene.index[0] == 0 and scene.index[-1] == traj.t_s.size - 1
    np.testing.assert_array_equal(scene.t_s, traj.t_s[scene.index])
    np.testing.assert_array_equal(scene.carried, traj.carried[scene.index])
    assert scene.carried.any() and not scene.carried.all()


def test_stick_figure_has_the_models_segment_lengths_and_link_angles(transfer):
    _, _, _, human, traj, scene = transfer
    model = human.human
    P = {name: scene.person[:, i] for i, name in enumerate(PERSON_POINTS)}
    q = traj.q[scene.index][:, traj.layout.human]
    np.testing.assert_allclose(P["hip"], q[:, :2], atol=1e-12)
    # re-derived here: each segment is its link's length along its absolute angle (DESIGN.md conventions)
    for a, b, link, phi in (("hip", "knee", model.thigh, q[:, 3]), ("knee", "ankle", model.shank, q[:, 4]),
                            ("hip", "shoulder", model.upper_body, q[:, 2]), ("shoulder", "head", model.head, q[:, 5])):
        d = P[b] - P[a]
        np.testing.assert_allclose(np.linalg.norm(d, axis=1), link.length_m, rtol=0, atol=1e-9)
        np.testing.assert_allclose(d, link.length_m * np.stack([np.cos(phi), np.sin(phi)], -1), rtol=0, atol=1e-9)


def test_pads_touch_the_body_at_the_contacts_while_carried(transfer):
    _, problem, robot, human, traj, scene = transfer
    c = scene.carried
    for region in ("back", "thigh"):
        side = scene.pad_side[region]
        R = robot.pads[side].radius_m
        gap = np.linalg.norm(scene.pad_centre[side] - (scene.contact[region] + R * scene.normal[region]), axis=1)
        first = int(np.argmax(c))
        assert gap[first] < 1e-6, (region, gap[first])  # knot 0 of the plan
        assert np.max(gap[c]) < 1e-3, (region, np.max(gap[c]))
        # the check can fail: during the approach the arms are still 0.35 rad low at the shoulders
        assert gap[0] > 0.05, (region, gap[0])
        # the forearms lie along world x while carried: the silhouette is the pad's circle
        r = np.linalg.norm(scene.pad_outline[side][c] - scene.pad_centre[side][c][:, None], axis=-1)
        np.testing.assert_allclose(r, R, rtol=0, atol=1e-3)
    assert scene.pad_side["back"] == problem.placement.back_side


def test_projection_is_the_inverse_of_the_patient_plane_embedding(transfer):
    _, problem, robot, _, traj, scene = transfer
    pl = problem.placement
    rng = np.random.default_rng(3)
    x, z = rng.uniform(-2, 2, 50), rng.uniform(0, 2, 50)
    np.testing.assert_allclose(to_patient_plane(pl, pl.to_world(x, z)), np.stack([x, z], -1), rtol=0, atol=1e-12)
    # the robot frame (torso chain's first point) follows the base joints: x = head_side (base_y - hip_y), z = 0
    qr = traj.q[scene.index][:, traj.layout.robot]
    base_y = qr[:, robot.joint_names.index("base_y")]
    np.testing.assert_allclose(scene.torso[:, 0, 0], pl.head_side * (base_y - pl.hip_y_m), rtol=0, atol=1e-9)
    np.testing.assert_allclose(scene.torso[:, 0, 1], 0.0, atol=1e-9)
    assert np.ptp(base_y) > 0.5  # the base really travels in this trajectory


def test_pad_silhouette_of_known_orientations(transfer):
    pl = transfer[1].placement
    R_pad, L = 0.06, 0.5
    c = pl.to_world(0.3, 0.9)
    along_x = np.eye(3)  # forearm axis = world x: seen end-on, a circle
    out = pad_silhouette(pl, c, along_x, R_pad, L)
    np.testing.assert_allclose(np.linalg.norm(out - [0.3, 0.9], axis=1), R_pad, rtol=0, atol=1e-9)
    along_y = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # axis = world y: a 2R x L rectangle side-on
    out = pad_silhouette(pl, c, along_y, R_pad, L)
    np.testing.assert_allclose(out.min(0), [0.3 - L / 2, 0.9 - R_pad], atol=1e-9)
    np.testing.assert_allclose(out.max(0), [0.3 + L / 2, 0.9 + R_pad], atol=1e-9)


def test_drawn_forces_balance_the_weight_at_rest_and_vanish_when_not_carried(transfer):
    _, problem, _, human, traj, scene = transfer
    hold = next(s for s in traj.segments if s.name == "hold")
    at_rest = scene.carried & (scene.t_s > hold.t_start_s + 1e-6) & (scene.t_s < hold.t_end_s - 1e-6)
    assert at_rest.sum() >= 3
    total = scene.force_N["back"][at_rest] + scene.force_N["thigh"][at_rest]  # the forces on the person
    mg = human.human.total_mass_kg * G
    np.testing.assert_allclose(total, np.tile([0.0, mg], (at_rest.sum(), 1)), rtol=0, atol=1e-9 * mg)
    assert np.all(np.isnan(scene.force_N["back"][~scene.carried]))
    arrows = scene.arrows("back")
    np.testing.assert_allclose(arrows[at_rest, 1] - arrows[at_rest, 0],
                               scene.force_scale_m_per_N * scene.force_N["back"][at_rest], atol=1e-12)
    np.testing.assert_allclose(scene.force_scale_m_per_N * mg, 0.25, rtol=1e-12)  # one body weight = 0.25 m


def test_curves_agree_with_the_independent_verification(transfer):
    _, _, robot, human, traj, _ = transfer
    curves = load_curves(traj, human)
    report = report_fixtures.verification(robot, human, traj)
    for region in ("back", "thigh"):
        assert np.all(np.isnan(curves.peak_kPa[region][~traj.carried]))
        peak = curves.peak(region)
        check = report.checks[f"contact/{region}/pressure"]
        np.testing.assert_allclose(1e3 * peak.peak_kPa, check.value, rtol=1e-9)
        assert peak.time_s == pytest.approx(check.time_s, abs=1e-9)
        assert peak.band_low_kPa < peak.peak_kPa < peak.band_high_kPa
        N_min = report.checks[f"contact/{region}/normal_min"]
        np.testing.assert_allclose(np.nanmin(curves.normal_N[region]), N_min.value, rtol=1e-9)
        # friction utilization |f| / (mu N) and the verification's |f| <= (1 - margin) mu N agree on the worst sample
        fr = report.checks[f"contact/{region}/friction"]
        util = curves.friction_utilization[region]
        margin = np.where(traj.carried, (curves.friction_limit - util) * curves.normal_N[region], np.inf)  # / mu
        k = int(np.argmin(margin))
        assert traj.t_s[k] == pytest.approx(fr.time_s, abs=1e-9)
    assert curves.friction_limit == pytest.approx(1.0 - human.friction_safety_margin)


def test_page_names_every_failed_limit_with_value_limit_and_time(transfer, tmp_path):
    """A robot with half the velocity limits fails verification; the page lists each failed check."""
    import dataclasses
    import re

    from transfer_planner.report import write_report

    scenario, problem, robot, human, traj, _ = transfer
    slow = dataclasses.replace(robot, max_velocity=0.5 * robot.max_velocity)
    report = report_fixtures.verification(slow, human, traj)
    assert not report.success and report.violated
    path = write_report(tmp_path / "report.html", traj, problem=problem, robot=robot, human_limits=human,
                        verification=report, chair=scenario.chair, scenario=scenario, summary={"scenario": "default"}, max_frames=20)
    page = path.read_text(encoding="utf-8")
    assert "Verification: FAILED" in page
    rows = re.findall(r"<table class=\"failed\">.*?</table>", page, re.S)[0]
    for name in report.violated:
        c = report.checks[name]
        assert re.search(rf"<td>{re.escape(name)}</td><td>{c.value:.4g}</td><td>{c.limit:.4g}</td><td>{re.escape(c.unit)}</td>"
                         rf"<td>{c.time_s:.4g}</td>", rows), name
    assert len(re.findall(r'"name":"f\d+"', page)) == 20  # the animation frames (plotly JSON): max_frames is honoured


# --- the 3-D view's meshes and the 2-D view's furniture ------------------------------------------


def _random_pose(rng):
    from transfer_planner.world.shapes import Pose

    Q, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    Q = Q * np.sign(np.linalg.det(Q))  # a proper rotation
    return Pose(Q, rng.uniform(-1, 1, 3))


def _edges_pair_up(triangles):
    """Closed and consistently oriented: every directed edge appears once, and its reverse once."""
    directed = [(int(a), int(b)) for t in triangles for a, b in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0]))]
    return len(set(directed)) == len(directed) and all((b, a) in set(directed) for a, b in directed)


def test_mesh_vertices_lie_on_the_primitives_surfaces():
    from transfer_planner.report.scene3d import MESH_AROUND, shape_mesh
    from transfer_planner.world.shapes import Box, Capsule, Cylinder, Shape, Sphere

    rng = np.random.default_rng(11)
    for _ in range(5):
        r, h = rng.uniform(0.02, 0.3), rng.uniform(0.02, 0.5)
        half = tuple(rng.uniform(0.02, 0.6, 3))
        for geometry in (Sphere(r), Capsule(r, h), Cylinder(r, h), Box(half)):
            pose = _random_pose(rng)
            mesh = shape_mesh(Shape("s", geometry, pose))
            local = (mesh.vertices_m - pose.translation_m) @ pose.rotation  # back to the primitive's frame
            x, y, z = local.T
            rho = np.hypot(x, y)
            if isinstance(geometry, Sphere):
                np.testing.assert_allclose(np.linalg.norm(local, axis=1), r, rtol=0, atol=1e-12)
            elif isinstance(geometry, Capsule):  # distance from the axis segment z in [-h, h]
                d = np.hypot(rho, np.maximum(np.abs(z) - h, 0.0))
                np.testing.assert_allclose(d, r, rtol=0, atol=1e-12)
            elif isinstance(geometry, Cylinder):  # on the side (rho = r) or on a cap (|z| = h), never outside
                on_side, on_cap = np.abs(rho - r) < 1e-12, np.abs(np.abs(z) - h) < 1e-12
                assert np.all(on_side | on_cap) and np.all(rho <= r + 1e-12) and np.all(np.abs(z) <= h + 1e-12)
            else:  # a box's vertices are its corners: every coordinate at ± its half extent
                np.testing.assert_allclose(np.abs(local), np.tile(half, (8, 1)), rtol=0, atol=1e-12)
            assert _edges_pair_up(mesh.triangles), type(geometry).__name__
            if not isinstance(geometry, Box):  # MESH_AROUND vertices on each ring around the axis
                assert (mesh.vertices_m.shape[0] - 2) % MESH_AROUND == 0


def test_mesh_volumes_by_the_divergence_theorem():
    from transfer_planner.report.scene3d import MESH_AROUND, shape_mesh
    from transfer_planner.world.shapes import Box, Capsule, Cylinder, Shape, Sphere

    rng = np.random.default_rng(5)
    n = MESH_AROUND
    for _ in range(5):
        half = rng.uniform(0.02, 0.6, 3)
        box = shape_mesh(Shape("b", Box(tuple(half)), _random_pose(rng)))
        assert box.triangles.shape == (12, 3)
        np.testing.assert_allclose(box.volume_m3(), 8.0 * np.prod(half), rtol=0, atol=1e-12)
        r, h = rng.uniform(0.02, 0.3), rng.uniform(0.02, 0.5)
        # the cylinder's mesh is the prism over the inscribed n-gon: (n / 2) r² sin(2π / n) · 2h
        cyl = shape_mesh(Shape("c", Cylinder(r, h), _random_pose(rng)))
        np.testing.assert_allclose(cyl.volume_m3(), 0.5 * n * r**2 * math.sin(2 * math.pi / n) * 2 * h, rtol=1e-12)
        # inscribed round meshes enclose a little less than the primitive (outward orientation: positive)
        for geometry, exact in ((Sphere(r), 4 / 3 * math.pi * r**3), (Capsule(r, h), math.pi * r**2 * (2 * h + 4 / 3 * r))):
            v = shape_mesh(Shape("s", geometry, _random_pose(rng))).volume_m3()
            assert 0.8 * exact < v < exact, (geometry, v, exact)


@pytest.fixture(scope="module")
def scene3d(transfer):
    from transfer_planner.report.scene3d import build_scene3d

    scenario, problem, robot, human, traj, scene = transfer
    return build_scene3d(traj, scene.index, world=build_world(scenario), robot=robot, human=human.human)


def test_3d_frames_are_the_2d_frames_and_move_the_shapes(transfer, scene3d):
    from transfer_planner.report.scene3d import merge_meshes, shape_mesh
    from transfer_planner.world.collision import robot_collision_model
    from transfer_planner.world.shapes import Pose

    scenario, problem, robot, human, traj, scene = transfer
    assert scene3d.n_frames == scene.n_frames
    np.testing.assert_array_equal(scene3d.index, scene.index)
    for name in ("robot", "person"):
        v = scene3d.moving_vertices[name]
        assert v.shape[0] == scene.n_frames and v.shape[2] == 3
        assert scene3d.moving_triangles[name].max() == v.shape[1] - 1
        assert np.max(np.ptp(v, axis=0)) > 0.3  # it moves (the base travels 0.9 m)
    assert set(scene3d.static) == {"floor", "bed", "mattress", "chair"}
    # the same frames placed the slow way: Shape objects from the collision model and the world's person
    world = dataclasses.replace(build_world(scenario), human=human.human)
    model = robot_collision_model(robot)
    lay = traj.layout
    for k in (0, scene.n_frames // 2, scene.n_frames - 1):
        q = traj.q[scene.index[k]]
        robot_mesh = merge_meshes(shape_mesh(s) for s in model.shapes(q[lay.robot]))
        np.testing.assert_allclose(scene3d.moving_vertices["robot"][k], robot_mesh.vertices_m, rtol=0, atol=1e-9)
        np.testing.assert_array_equal(scene3d.moving_triangles["robot"], robot_mesh.triangles)
        o = Pose(translation_m=traj.plane_offset_m[scene.index[k]])
        person = merge_meshes(shape_mesh(s.moved(o)) for s in world.person_shapes(q[lay.human]))
        np.testing.assert_allclose(scene3d.moving_vertices["person"][k], person.vertices_m, rtol=0, atol=1e-9)


def _pieces(outline):
    """The NaN-separated pieces of a silhouette polyline."""
    cut = np.flatnonzero(np.isnan(outline[:, 0]))
    pieces = [p[np.isfinite(p).all(1)] for p in np.split(outline, cut)]
    return [p for p in pieces if p.size]


def test_2d_furniture_has_the_scenarios_heights_and_extents(transfer):
    from transfer_planner.world.furniture import HIP_FROM_HEAD_END_M

    scenario, problem, robot, human, traj, scene = transfer
    bed = scenario.bed
    assert problem.placement.head_side == 1 and bed.yaw_deg is None  # the default: the bed runs along y, head at +y
    deck = bed.surface_height_m - bed.mattress.thickness_m
    (mattress,) = _pieces(scene.mattress)
    # the hip lies HIP_FROM_HEAD_END_M from the mattress's head end: patient-plane x from there back one mattress length
    head_end = HIP_FROM_HEAD_END_M
    np.testing.assert_allclose(mattress.min(0), [head_end - bed.mattress.length_m, deck], rtol=0, atol=1e-9)
    np.testing.assert_allclose(mattress.max(0), [head_end, bed.surface_height_m], rtol=0, atol=1e-9)
    frame, *legs = _pieces(scene.bed)
    np.testing.assert_allclose([frame[:, 1].min(), frame[:, 1].max()], [bed.clearance_m, deck], rtol=0, atol=1e-9)
    assert len(legs) == 4 and all(abs(leg[:, 1].min()) < 1e-9 and abs(leg[:, 1].max() - bed.clearance_m) < 1e-9 for leg in legs)
    chair = np.concatenate(_pieces(scene.chair))
    top = scenario.chair.seat_height_m
    assert chair[:, 1].min() == pytest.approx(0.0, abs=1e-9)  # legs and wheels on the floor
    backrest_top = top + scenario.chair.backrest.height_m * math.cos(math.radians(scenario.chair.backrest.recline_deg))
    assert chair[:, 1].max() == pytest.approx(backrest_top, abs=1e-9)  # the backrest's front top edge, reclined
    # the chair stands around its hip place (patient-plane x of the chair's hip)
    assert chair[:, 0].min() < scene.chair_hip_x_m < chair[:, 0].max()


def test_2d_robot_base_stands_where_the_kinematics_put_it_under_the_bed_frame(transfer):
    from transfer_planner.world.furniture import base_box

    scenario, problem, robot, human, traj, scene = transfer
    box = base_box(scenario.robot.urdf)
    qr = traj.q[scene.index][:, traj.layout.robot]
    assert np.allclose(qr[:, robot.joint_names.index("base_yaw")], 0.0)  # the base box stays axis-aligned
    base = np.stack([_pieces(body)[0] for body in scene.robot_body])  # base_link's shape comes first
    # its silhouette: the URDF box's y-extent around the base's y, from the floor to its top
    y = problem.placement.head_side * (qr[:, robot.joint_names.index("base_y")] + box.center_m[1] - problem.placement.hip_y_m)
    np.testing.assert_allclose(base[..., 0].min(1), y - box.half_m[1], rtol=0, atol=1e-9)
    np.testing.assert_allclose(base[..., 0].max(1), y + box.half_m[1], rtol=0, atol=1e-9)
    np.testing.assert_allclose(base[..., 1].min(1), 0.0, atol=1e-9)
    np.testing.assert_allclose(base[..., 1].max(1), box.top_m, atol=1e-9)
    # the same place as the stick torso's first point (robot.kinematics, not pinocchio)
    np.testing.assert_allclose(0.5 * (base[..., 0].min(1) + base[..., 0].max(1)), scene.torso[:, 0, 0], atol=1e-9)
    # drawn under the bed frame, not inside the bed: its top stays below the frame's underside wherever they overlap
    frame = _pieces(scene.bed)[0]
    over = (base[..., 0].max(1) > frame[:, 0].min()) & (base[..., 0].min(1) < frame[:, 0].max())
    assert over.any()
    assert np.all(base[over][..., 1].max(-1) < frame[:, 1].min()), (box.top_m, scenario.bed.clearance_m)


def test_furniture_nearer_the_viewer_is_drawn_over_the_robot(transfer, scene3d):
    """head_side +1: the view looks along world -x, from beyond the bed; the robot (base at x <= 0) stands
    behind the bed and the chair (centres at x > 0), which the page draws after (over) the robot's traces."""
    from transfer_planner.report.html import build_figure
    from transfer_planner.world.furniture import bed_center_m, chair_origin_m

    scenario, problem, robot, human, traj, scene = transfer
    base_x = traj.q[scene.index][:, robot.joint_names.index("base_x")]
    assert problem.placement.head_side == 1 and base_x.max() < min(bed_center_m(scenario)[0], chair_origin_m(scenario)[0])
    assert dict(scene.in_front) == {"bed": True, "mattress": True, "chair": True}
    fig = build_figure(traj, scene, load_curves(traj, human), scene3d=scene3d)
    names = [t.get("name") for t in fig["data"]]
    for name in ("bed (frame, legs)", "mattress", "chair"):
        assert names.index(name) > names.index("robot base and torso (collision shapes)") > names.index("person")
    # and the frames move the 3-D robot and person with the 2-D traces, one frame per slider step
    assert len(fig["frames"]) == len(fig["layout"]["sliders"][0]["steps"]) == scene.n_frames
    moving = [names.index("robot (3-D)"), names.index("person (3-D)")]
    assert all(set(moving) <= set(f["traces"]) for f in fig["frames"])
    # with the opposite head side the robot stands nearer the viewer: the same furniture goes behind it
    flipped = dataclasses.replace(problem.placement, head_side=-1)
    from transfer_planner.report.scene import furniture_in_front
    from transfer_planner.report.scene3d import static_groups

    base = np.stack([base_x, np.zeros_like(base_x), np.zeros_like(base_x)], -1)
    assert furniture_in_front(flipped, static_groups(build_world(scenario)), base) == {"bed": False, "mattress": False, "chair": False}
