"""CasADi signed distances of primitives (world.smooth) against coal, and their gradients against finite
differences of coal (issue 15 §4: "CasADi distances against coal on random primitive pairs, ≤ 1e-6 m
where smooth").

Values are exact everywhere, so every random sample is compared (≤ 1e-6 m), penetrating ones
included; the test asserts that each kind pair has both separated and penetrating samples. Gradients
exist only where the distance is differentiable: a sample counts as smooth there when coal's forward
and backward differences agree (``KINK_TOL``), the test asserts that most samples are smooth and
compares the CasADi gradient with coal's central difference on those.
"""

from __future__ import annotations

import coal
import casadi as ca
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from transfer_planner.errors import InputError
from transfer_planner.world.collision import distance_request
from transfer_planner.world.shapes import Box, Capsule, Cylinder, Pose, Sphere
from transfer_planner.world.smooth import (
    NORM_EPS_M,
    kind_function,
    pair_distances,
    signed_distance,
    smoothing_error_bound_m,
)

VALUE_TOL_M = 1e-6
"""The issue's bound; measured max |CasADi - coal| is ~1e-10 m (coal's 1e-9 GJK/EPA tolerance, NORM_EPS_M)."""

FD_STEP = 1e-5
"""Finite-difference step, m or rad: noise ~ coal's 1e-9 m error / step = 1e-4; truncation ~ step²/r ≈ 1e-8."""

GRAD_TOL = 5e-4
"""|CasADi gradient - coal central difference| (m/m, m/rad), a few times the FD noise."""

KINK_TOL = 1e-2
"""Forward and backward differences of coal that differ by more than this mark a non-smooth sample."""

PAIRS = [("sphere", "sphere"), ("capsule", "sphere"), ("sphere", "capsule"), ("capsule", "capsule"),
         ("sphere", "box"), ("box", "sphere"), ("capsule", "box"), ("box", "capsule"), ("box", "box")]
N_SAMPLES = {("box", "box"): 60}
"""Samples per kind pair (default 150; box–box is the slowest function)."""


def _random_size(kind, rng):
    if kind == "sphere":
        return np.array([rng.uniform(0.02, 0.2)])
    if kind in ("capsule", "cylinder"):
        return np.array([rng.uniform(0.02, 0.15), rng.uniform(0.02, 0.4)])
    return rng.uniform(0.03, 0.35, 3)


def _coal_shape(kind, size):
    if kind == "sphere":
        return coal.Sphere(size[0])
    if kind == "capsule":
        return coal.Capsule(size[0], 2 * size[1])
    if kind == "cylinder":
        return coal.Cylinder(size[0], 2 * size[1])
    return coal.Box(*(2 * size))


def _coal_distance(kind_a, Ra, pa, sa, kind_b, Rb, pb, sb):
    res = coal.DistanceResult()
    return coal.distance(_coal_shape(kind_a, sa), coal.Transform3s(Ra, pa), _coal_shape(kind_b, sb),
                         coal.Transform3s(Rb, pb), distance_request(), res)


def _samples(kind_a, kind_b, n, seed):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield (Rotation.random(random_state=rng).as_matrix(), rng.uniform(-0.3, 0.3, 3), _random_size(kind_a, rng),
               Rotation.random(random_state=rng).as_matrix(), rng.uniform(-0.3, 0.3, 3), _random_size(kind_b, rng))


@pytest.fixture(scope="module")
def functions():
    cache = {}

    def get(kind_a, kind_b, k=0.0):
        if (kind_a, kind_b, k) not in cache:
            cache[kind_a, kind_b, k] = kind_function(kind_a, kind_b, k)
        return cache[kind_a, kind_b, k]

    return get


@pytest.mark.parametrize("kind_a, kind_b", PAIRS)
def test_values_match_coal_on_random_pairs(functions, kind_a, kind_b):
    f = functions(kind_a, kind_b)
    n = N_SAMPLES.get((kind_a, kind_b), 150)
    d_ca, d_coal = [], []
    for Ra, pa, sa, Rb, pb, sb in _samples(kind_a, kind_b, n, seed=hash((kind_a, kind_b)) % 2**32):
        d_ca.append(float(f(Ra, pa, sa, Rb, pb, sb)))
        d_coal.append(_coal_distance(kind_a, Ra, pa, sa, kind_b, Rb, pb, sb))
    d_ca, d_coal = np.array(d_ca), np.array(d_coal)
    assert np.max(np.abs(d_ca - d_coal)) <= VALUE_TOL_M
    # both regimes are covered: separated and penetrating (coal's EPA depth)
    assert np.mean(d_coal < 0) >= 0.05 and np.mean(d_coal > 0) >= 0.2


@pytest.mark.parametrize("other", ["sphere", "capsule", "box"])
def test_cylinder_is_a_conservative_capsule(functions, other):
    """The cylinder counts as the capsule around it: never farther than coal's cylinder, at most its radius nearer."""
    f = functions("cylinder", other)
    for Ra, pa, sa, Rb, pb, sb in _samples("cylinder", other, 80, seed=11):
        d = float(f(Ra, pa, sa, Rb, pb, sb))
        assert d == pytest.approx(_coal_distance("capsule", Ra, pa, sa, other, Rb, pb, sb), abs=VALUE_TOL_M)
        d_cyl = _coal_distance("cylinder", Ra, pa, sa, other, Rb, pb, sb)
        assert d_cyl - sa[0] - VALUE_TOL_M <= d <= d_cyl + VALUE_TOL_M


def test_geometry_api_is_symmetric_and_takes_poses():
    box = Box((0.2, 0.1, 0.05))
    cap = Capsule(0.05, 0.3)
    Rb = Rotation.from_rotvec([0.3, -0.2, 0.5]).as_matrix()
    pa, pb = np.array([0.0, 0.0, 0.0]), np.array([0.1, 0.35, 0.2])
    d_ab = float(signed_distance(box, Pose(np.eye(3), pa), cap, (Rb, pb)))
    d_ba = float(signed_distance(cap, Pose(Rb, pb), box, (np.eye(3), pa)))
    assert d_ab == pytest.approx(d_ba, abs=1e-15)
    assert d_ab == pytest.approx(_coal_distance("box", np.eye(3), pa, np.array(box.half_extents_m),
                                                "capsule", Rb, pb, np.array([0.05, 0.3])), abs=VALUE_TOL_M)
    with pytest.raises(InputError, match="smoothing_m"):
        signed_distance(box, Pose(), cap, Pose(), smoothing_m=-1.0)
    with pytest.raises(InputError, match="kind"):
        kind_function("cone", "box")


def _gradient_function(f, kind_a, kind_b):
    """d/d(translation, rotation vector) of shape b at (Rb, pb): CasADi AD of the first-order rotation."""
    x = ca.SX.sym("x", 6)
    Ra, pa, Rb, pb = ca.SX.sym("Ra", 3, 3), ca.SX.sym("pa", 3), ca.SX.sym("Rb", 3, 3), ca.SX.sym("pb", 3)
    sa, sb = ca.SX.sym("sa", f.size1_in(2)), ca.SX.sym("sb", f.size1_in(5))
    w = x[3:]
    skew = ca.vertcat(ca.horzcat(0, -w[2], w[1]), ca.horzcat(w[2], 0, -w[0]), ca.horzcat(-w[1], w[0], 0))
    d = f(Ra, pa, sa, ca.mtimes(ca.SX.eye(3) + skew, Rb), pb + x[:3], sb)  # first order = exp(skew) at x = 0
    return ca.Function("grad", [x, Ra, pa, sa, Rb, pb, sb], [ca.gradient(d, x)])


def _coal_slopes(kind_a, Ra, pa, sa, kind_b, Rb, pb, sb):
    """Forward, backward and central differences of coal's distance in the 6 directions, shape (3, 6)."""
    base = _coal_distance(kind_a, Ra, pa, sa, kind_b, Rb, pb, sb)
    out = np.empty((2, 6))
    for j in range(6):
        for s_i, sign in enumerate((1.0, -1.0)):
            e = np.zeros(6)
            e[j] = sign * FD_STEP
            R = Rotation.from_rotvec(e[3:]).as_matrix() @ Rb
            out[s_i, j] = sign * (_coal_distance(kind_a, Ra, pa, sa, kind_b, R, pb + e[:3], sb) - base) / FD_STEP
    return np.vstack([out, 0.5 * (out[0] + out[1])])


@pytest.mark.parametrize("kind_a, kind_b", [("sphere", "sphere"), ("capsule", "sphere"), ("capsule", "capsule"),
                                            ("sphere", "box"), ("capsule", "box"), ("box", "box")])
def test_gradients_match_finite_differences_of_coal_where_smooth(functions, kind_a, kind_b):
    f = functions(kind_a, kind_b)
    grad = _gradient_function(f, kind_a, kind_b)
    n = 40 if (kind_a, kind_b) != ("box", "box") else 25
    smooth, penetrating = 0, 0
    for Ra, pa, sa, Rb, pb, sb in _samples(kind_a, kind_b, n, seed=5):
        fwd, bwd, central = _coal_slopes(kind_a, Ra, pa, sa, kind_b, Rb, pb, sb)
        if np.max(np.abs(fwd - bwd)) > KINK_TOL:
            continue  # on or next to a kink (two features tie): no gradient to compare
        smooth += 1
        penetrating += _coal_distance(kind_a, Ra, pa, sa, kind_b, Rb, pb, sb) < 0
        g = np.array(grad(np.zeros(6), Ra, pa, sa, Rb, pb, sb)).ravel()
        np.testing.assert_allclose(g, central, atol=GRAD_TOL)
    assert smooth >= 0.75 * n
    assert penetrating >= 1 or kind_a == kind_b == "sphere"  # gradients of penetration depths checked too


def test_smoothing_is_conservative_within_its_bound(functions):
    k = 1e-3
    for kind_a, kind_b in [("capsule", "box"), ("sphere", "box"), ("box", "box")]:
        f, fk = functions(kind_a, kind_b), functions(kind_a, kind_b, k)
        ga = {"capsule": Capsule(0.1, 0.1), "sphere": Sphere(0.1), "box": Box((0.1, 0.1, 0.1))}
        bound = smoothing_error_bound_m(ga[kind_a], ga[kind_b], k)
        assert 0 < bound <= 5 * k
        for args in _samples(kind_a, kind_b, 30, seed=3):
            d, dk = float(f(*args)), float(fk(*args))
            assert d - bound - 1e-12 <= dk <= d + 1e-12
    assert smoothing_error_bound_m(Capsule(0.1, 0.1), Sphere(0.1), k) == 0.0  # no min/max: exact


def test_smoothing_removes_the_kink_where_two_vertices_tie(functions):
    """A box 0.1 m above another, turned 0.5 rad about z, faces parallel: tilting it about x lowers one
    bottom vertex or the other, so the exact distance has a kink at zero tilt (slope jump 2 × 0.15 m);
    smoothed, the slope is continuous: its jump across ±delta vanishes with delta."""
    h = np.array([0.2, 0.15, 0.05])
    gap = 0.1
    pa, pb = np.zeros(3), np.array([0.0, 0.0, 2 * h[2] + gap])
    turn = Rotation.from_rotvec([0.0, 0.0, 0.5]).as_matrix()

    def jump(fn, delta):
        x = ca.SX.sym("x")
        tilt = ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, ca.cos(x), -ca.sin(x)), ca.horzcat(0, ca.sin(x), ca.cos(x)))
        g = ca.Function("g", [x], [ca.gradient(fn(np.eye(3), pa, h, ca.mtimes(tilt, ca.DM(turn)), pb, h), x)])
        return abs(float(g(-delta)) - float(g(delta)))

    exact, smooth = functions("box", "box"), functions("box", "box", 1e-3)
    for delta in (1e-5, 1e-7):
        assert jump(exact, delta) == pytest.approx(0.3, rel=1e-3)
    assert jump(smooth, 1e-5) < 1e-2 * 0.3
    assert jump(smooth, 1e-7) < 2e-2 * jump(smooth, 1e-5)  # linear in delta (ratio 1e-2): no kink left
    assert float(smooth(np.eye(3), pa, h, turn, pb, h)) <= gap  # conservative at the tie
    assert float(exact(np.eye(3), pa, h, turn, pb, h)) == pytest.approx(gap, abs=2 * NORM_EPS_M)


@pytest.mark.parametrize("robot_name", ["nursing_robot", "nursing_robot_small"])
def test_robot_pair_distances_in_casadi_match_coal(robot_name):
    """The NLP's distances (package FK in CasADi + smooth primitives) against coal through pinocchio:
    equal where neither shape is a cylinder, conservative by at most the cylinder's radius otherwise."""
    from transfer_planner.robot import load_robot
    from transfer_planner.world.collision import robot_collision_model, robot_self_pairs
    from transfer_planner.world.distance import clearances
    from transfer_planner.world.shapes import Shape, pose_from_axis

    robot = load_robot(robot_name)
    rng = np.random.default_rng(2)
    rc = robot_collision_model(robot)
    geometry = dict(zip(rc.names, (s.geometry for s in rc.shapes(np.zeros(robot.n_dof)))))
    world = [Shape("bed.frame", Box((0.45, 1.0, 0.1)), Pose(translation_m=[0.75, 0.0, 0.5])),
             Shape("person.thigh", Capsule(0.08, 0.2), pose_from_axis([0.6, -0.3, 0.95], [0.6, 0.1, 0.95])),
             Shape("person.knee", Sphere(0.06), Pose(translation_m=[0.6, -0.35, 0.95]))]
    pairs = [(r, w.name) for r in rc.names for w in world] + [(p.a, p.b) for p in robot_self_pairs(robot)]
    q_sym = ca.SX.sym("q", robot.n_dof)
    f = ca.Function("d", [q_sym], [pair_distances(robot, q_sym, world, pairs)])
    for _ in range(4):
        q = robot.configuration("carry") + rng.uniform(-0.3, 0.3, robot.n_dof)
        q = np.clip(q, robot.lower, robot.upper)
        d = np.array(f(q)).ravel()
        rep = clearances(q, world[1:], world[:1], pairs, robot=robot)
        ref = np.array([rep[f"{a}<->{b}"].distance_m for a, b in pairs])
        for k, (a, b) in enumerate(pairs):
            radii = [g.radius_m for g in (geometry.get(a), geometry.get(b)) if isinstance(g, Cylinder)]
            if not radii:
                assert d[k] == pytest.approx(ref[k], abs=VALUE_TOL_M), (a, b)
            else:
                assert ref[k] - sum(radii) - VALUE_TOL_M <= d[k] <= ref[k] + VALUE_TOL_M, (a, b)
