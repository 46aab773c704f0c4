"""Signed distances between primitive shapes as CasADi expressions, for the NLP's clearance constraints.

Every function takes placed shapes (world rotation ``R`` (3, 3) and translation ``p`` (3,), numpy or
CasADi SX/MX) with numeric sizes, and returns the signed distance in m (> 0 apart, < 0 the
translational penetration depth, the quantity coal's EPA returns). With ``smoothing_m = 0`` the
values are exact (tested against coal to 1e-6 m; the only deviation is the ``NORM_EPS_M`` in the
norms, ≤ 1e-10 m):

* **sphere–sphere, capsule–sphere, capsule–capsule**: point–segment and segment–segment closest
  points (the exact clamped minimiser of the convex QP: solve, clamp, re-solve the other parameter,
  clamp), minus the radii. A capsule is a segment swept by a ball, so the signed distance is the
  cores' distance minus both radii, inside and out. The distance is C¹ (and its CasADi gradient is
  exact: the envelope theorem) wherever the closest pair of points is unique; it is not
  differentiable where two segments are parallel with overlapping projections, or where the cores
  touch (depth = sum of the radii). Second derivatives jump where a clamp becomes active. Within
  sin 1e-6 of parallel the first step is damped (``_PARALLEL_EPS``): the value errs there by at
  most 1e-6 × the segment length.
* **sphere–box**: the box's exact signed distance field at the sphere's centre, minus the radius:
  C¹ outside (the distance to a convex set), ``max`` of the three face distances inside (not
  differentiable on the box's medial planes).
* **capsule–box**: inside, the largest separation over the 6
  axes that are the face normals of the Minkowski difference of a segment and a box (3 box faces,
  3 segment × box edge), exact because the signed distance inside a convex polytope is its largest
  face-plane distance; outside, the smallest of the endpoints' box distances and the 12
  segment–edge distances (the closest points of a segment and a box are an endpoint and the box,
  or the segment and an edge: a segment whose interior point is closest to a face interior is
  parallel to that face, and its closest set then ends at an endpoint or above an edge). C¹ outside
  where the closest feature pair is unique; not differentiable where two candidates tie (a segment
  parallel to a face or an edge) and on the medial set inside.
* **box–box**: the same construction with the 15 separating axes (3 + 3 faces, 9 edge × edge) inside,
  and outside the smallest of the 16 vertex–box distances and the 144 edge–edge distances.
* **cylinders are treated as capsules of the same radius and axis length** (conservative: the capsule
  contains the cylinder, so the distance never exceeds coal's cylinder distance, and it is lower by
  at most the radius, near the flat ends). On the robots the upper arms' caps lie inside the
  shoulder and elbow spheres (radius ≥ the arm's), but the envelope grows at the waist (a cap of
  its radius above and below, into torso and base), at the forearm's wrist end (its radius past the
  wrist, beyond the smaller wrist sphere) and at both pad ends (the pad's radius).

**Smoothing.** ``smoothing_m = k > 0`` replaces each ``min``/``max`` over candidate features (outside)
and separating axes (inside) by the smooth ``(a + b ∓ sqrt((a - b)² + k²)) / 2``, shifted down by
``k/2`` per reduction level so the result is conservative: ``d - smoothing_error_bound_m(pair, k) <=
d_k <= d``. This removes the kinks where two *different* features tie (two vertices equally near,
a vertex and an edge, two separating axes inside): the smooth min/max is C∞ in its arguments. It
does not remove a kink inside one segment–segment candidate, i.e. where two box edges (or a
capsule axis and an edge) are parallel and their closest points jump from one end to the other.
Across the surface (the switch from the outside to the inside formula) the smoothed value may jump
by at most the same bound. ``k = 1e-3`` m gives a bound of a few millimetres; the clamps are never
smoothed (the envelope theorem makes them C¹).
"""

from __future__ import annotations

import math
from itertools import product

import casadi as ca
import numpy as np

from transfer_planner.errors import InputError
from transfer_planner.world.shapes import Box, Capsule, Cylinder, Geometry, Pose, Sphere

NORM_EPS_M = 1e-10
"""``sqrt(|v|² + eps²)`` keeps every norm differentiable at 0; it adds at most ``eps`` to a distance, m."""

_PARALLEL_EPS = 1e-12
"""Floor of ``|d1 × d2|² / (|d1|² |d2|²)`` (sin² of the angle between two segments) in the first
parameter's denominator. Below it (sin < 1e-6) the first parameter is damped instead of divided by
~0 (at parallel segments any parameter whose partner is re-solved gives the minimum); the value
errs there by at most ``length · sin`` ≤ 1e-6 × the length, and the parameter stays continuous, so
the gradient does too (the parameter is the minimiser where the floor takes over)."""

_AXIS_EPS = 1e-9
"""Relative length below which a cross-product separating axis is degenerate and skipped."""

_BIG_M = 1e3
"""Stands for ``-inf`` among separations (a skipped axis), m."""


def _norm(v):
    return ca.sqrt(ca.sumsqr(v) + NORM_EPS_M**2)


def _clamp01(x):
    return ca.fmin(ca.fmax(x, 0.0), 1.0)


def _smax(a, b, k: float):
    return ca.fmax(a, b) if k == 0 else 0.5 * (a + b + ca.sqrt((a - b) ** 2 + k**2)) - 0.5 * k


def _smin(a, b, k: float):
    return ca.fmin(a, b) if k == 0 else 0.5 * (a + b - ca.sqrt((a - b) ** 2 + k**2))


def _reduce(values: list, op, k: float):
    """Balanced-tree reduction (depth ``ceil(log2 n)``: the smoothing error adds per level)."""
    vals = list(values)
    while len(vals) > 1:
        nxt = [op(vals[i], vals[i + 1], k) for i in range(0, len(vals) - 1, 2)]
        if len(vals) % 2:
            nxt.append(vals[-1])
        vals = nxt
    return vals[0]


def _levels(n: int) -> int:
    return math.ceil(math.log2(n)) if n > 1 else 0


def _col(R, i):
    return R[:, i]


def _vec(x):
    if isinstance(x, (ca.SX, ca.MX, ca.DM)):
        return ca.reshape(x, 3, 1)
    return ca.DM(np.asarray(x, dtype=float).reshape(3, 1))


def _mat(x):
    if isinstance(x, (ca.SX, ca.MX, ca.DM)):
        return x
    return ca.DM(np.asarray(x, dtype=float).reshape(3, 3))


# ---------------------------------------------------------------------------------------------
# primitive closest-point problems
# ---------------------------------------------------------------------------------------------


def point_segment_distance(c, a, b):
    """Distance from point ``c`` to the segment ``a``–``b`` (all (3,)), m; exact clamped projection."""
    c, a, b = _vec(c), _vec(a), _vec(b)
    d = b - a
    t = _clamp01(ca.dot(c - a, d) / ca.fmax(ca.dot(d, d), NORM_EPS_M**2))
    return _norm(c - (a + t * d))


def segment_segment_distance(p1, q1, p2, q2):
    """Distance between segments ``p1``–``q1`` and ``p2``–``q2`` (non-degenerate), m.

    The exact minimiser of ``|p1 + s d1 - p2 - t d2|²`` over ``[0, 1]²``: unconstrained ``s``
    clamped, ``t`` from ``s``; if ``t`` leaves ``[0, 1]`` it is clamped and ``s`` re-solved and
    clamped. Near-parallel segments damp the first step (``_PARALLEL_EPS``).
    """
    p1, q1, p2, q2 = _vec(p1), _vec(q1), _vec(p2), _vec(q2)
    d1, d2, r = q1 - p1, q2 - p2, p1 - p2
    a, e = ca.dot(d1, d1), ca.dot(d2, d2)
    b, c, f = ca.dot(d1, d2), ca.dot(d1, r), ca.dot(d2, r)
    denom = ca.fmax(a * e - b * b, _PARALLEL_EPS * a * e)  # continuous through parallel: see _PARALLEL_EPS
    s = _clamp01((b * f - c * e) / denom)
    t = (b * s + f) / e
    s = ca.if_else(t < 0.0, _clamp01(-c / a), ca.if_else(t > 1.0, _clamp01((b - c) / a), s))
    t = _clamp01(t)
    return _norm(p1 + s * d1 - (p2 + t * d2))


def point_box_signed_distance(c, R, p, half_extents, smoothing_m: float = 0.0):
    """Signed distance from point ``c`` to the box ``(R, p, half_extents)``, m (exact SDF for k = 0)."""
    c, R, p = _vec(c), _mat(R), _vec(p)
    h = [half_extents[i] for i in range(3)]
    local = ca.mtimes(R.T, c - p)
    q = ca.vertcat(*[ca.fabs(local[i]) - h[i] for i in range(3)])
    outside = _norm(ca.fmax(q, 0.0)) - NORM_EPS_M
    inside = ca.fmin(_reduce([q[0], q[1], q[2]], _smax, smoothing_m), 0.0)
    return outside + inside


def _box_edges(R, p, h):
    """The 12 edges of a box as (start, end) pairs, world frame."""
    axes = [_col(R, i) for i in range(3)]
    edges = []
    for i in range(3):
        j, k = (i + 1) % 3, (i + 2) % 3
        for sj, sk in product((-1.0, 1.0), repeat=2):
            centre = p + sj * h[j] * axes[j] + sk * h[k] * axes[k]
            edges.append((centre - h[i] * axes[i], centre + h[i] * axes[i]))
    return edges


def _box_vertices(R, p, h):
    axes = [_col(R, i) for i in range(3)]
    return [p + sx * h[0] * axes[0] + sy * h[1] * axes[1] + sz * h[2] * axes[2]
            for sx, sy, sz in product((-1.0, 1.0), repeat=3)]


def _separation(n, centre_gap, radii_terms):
    """Separation of two sets along the (unnormalised) axis ``n``: gap minus both support half-widths, times |n|."""
    return ca.fabs(ca.dot(n, centre_gap)) - sum(ca.fabs(ca.dot(n, v)) for v in radii_terms)


def _cross_axis_separation(n, centre_gap, radii_terms, scale):
    length = _norm(n)
    sep = _separation(n, centre_gap, radii_terms) / ca.fmax(length, _AXIS_EPS * scale)
    return ca.if_else(length > _AXIS_EPS * scale, sep, -_BIG_M)


def segment_box_signed_distance(a, b, R, p, half_extents, smoothing_m: float = 0.0):
    """Signed distance between the segment ``a``–``b`` and the box ``(R, p, half_extents)``, m."""
    a, b, R, p = _vec(a), _vec(b), _mat(R), _vec(p)
    h = [half_extents[i] for i in range(3)]
    k = smoothing_m
    axes = [_col(R, i) for i in range(3)]
    w = 0.5 * (b - a)
    gap = 0.5 * (a + b) - p
    box_terms = [h[i] * axes[i] for i in range(3)]
    seps = [_separation(axes[i], gap, [w, *box_terms]) for i in range(3)]
    scale = _norm(w)
    seps += [_cross_axis_separation(ca.cross(w, axes[i]), gap, [w, *box_terms], scale) for i in range(3)]
    inside = _reduce(seps, _smax, k)
    candidates = [point_box_signed_distance(a, R, p, h), point_box_signed_distance(b, R, p, h)]
    candidates += [segment_segment_distance(a, b, e0, e1) for e0, e1 in _box_edges(R, p, h)]
    outside = _reduce(candidates, _smin, k)
    return ca.if_else(_reduce(seps, _smax, 0.0) > 0.0, outside, inside)


def box_box_signed_distance(R1, p1, h1, R2, p2, h2, smoothing_m: float = 0.0):
    """Signed distance between two boxes, m (15 separating axes inside; vertices and edges outside)."""
    R1, p1, R2, p2 = _mat(R1), _vec(p1), _mat(R2), _vec(p2)
    h1, h2 = [h1[i] for i in range(3)], [h2[i] for i in range(3)]
    k = smoothing_m
    A = [_col(R1, i) for i in range(3)]
    B = [_col(R2, i) for i in range(3)]
    gap = p2 - p1
    terms = [h1[i] * A[i] for i in range(3)] + [h2[i] * B[i] for i in range(3)]
    seps = [_separation(n, gap, terms) for n in (*A, *B)]
    seps += [_cross_axis_separation(ca.cross(A[i], B[j]), gap, terms, 1.0) for i in range(3) for j in range(3)]
    inside = _reduce(seps, _smax, k)
    candidates = [point_box_signed_distance(v, R2, p2, h2) for v in _box_vertices(R1, p1, h1)]
    candidates += [point_box_signed_distance(v, R1, p1, h1) for v in _box_vertices(R2, p2, h2)]
    candidates += [segment_segment_distance(e0, e1, f0, f1)
                   for e0, e1 in _box_edges(R1, p1, h1) for f0, f1 in _box_edges(R2, p2, h2)]
    outside = _reduce(candidates, _smin, k)
    return ca.if_else(_reduce(seps, _smax, 0.0) > 0.0, outside, inside)


# ---------------------------------------------------------------------------------------------
# shapes
# ---------------------------------------------------------------------------------------------


def _placed(pose):
    """(R, p) of a ``Pose`` or an ``(R, p)`` pair."""
    if isinstance(pose, Pose):
        return _mat(pose.rotation), _vec(pose.translation_m)
    R, p = pose
    return _mat(R), _vec(p)


KINDS = ("sphere", "capsule", "cylinder", "box")
"""Primitive kinds of :func:`kind_function`; sizes: sphere ``[r]``, capsule/cylinder ``[r, half_length]``,
box ``[hx, hy, hz]`` (m)."""

_SIZE_LEN = {"sphere": 1, "capsule": 2, "cylinder": 2, "box": 3}


def geometry_kind(geometry: Geometry) -> tuple[str, list]:
    """``(kind, sizes)`` of a ``world.shapes`` geometry (sizes as in ``KINDS``)."""
    if isinstance(geometry, Sphere):
        return "sphere", [geometry.radius_m]
    if isinstance(geometry, Capsule):
        return "capsule", [geometry.radius_m, geometry.half_length_m]
    if isinstance(geometry, Cylinder):
        return "cylinder", [geometry.radius_m, geometry.half_length_m]
    if isinstance(geometry, Box):
        return "box", list(geometry.half_extents_m)
    raise InputError("shape.geometry", type(geometry).__name__, "expected Sphere, Capsule, Cylinder or Box")


def _core(kind: str, R, p, size):
    """('point', c, r) | ('segment', (a, b), r) | ('box', half_extents, 0): cylinders become capsules."""
    if kind == "sphere":
        return "point", p, size[0]
    if kind in ("capsule", "cylinder"):
        z = _col(R, 2) * size[1]
        return "segment", (p - z, p + z), size[0]
    if kind == "box":
        return "box", [size[0], size[1], size[2]], 0.0
    raise InputError("kind", kind, f"expected one of {KINDS}")


def kind_signed_distance(kind_a: str, pose_a, size_a, kind_b: str, pose_b, size_b, smoothing_m: float = 0.0):
    """Signed distance of two placed primitives given by kind and sizes (numbers or CasADi), m."""
    if not (smoothing_m >= 0.0 and math.isfinite(smoothing_m)):
        raise InputError("smoothing_m", smoothing_m, "must be a finite length >= 0 m")
    Ra, pa = _placed(pose_a)
    Rb, pb = _placed(pose_b)
    ka, ca_, ra = _core(kind_a, Ra, pa, size_a)
    kb, cb, rb = _core(kind_b, Rb, pb, size_b)
    if ka == "box" and kb != "box":  # symmetric: put the box second
        return kind_signed_distance(kind_b, (Rb, pb), size_b, kind_a, (Ra, pa), size_a, smoothing_m)
    k = smoothing_m
    if ka == "point" and kb == "point":
        core = _norm(ca_ - cb) - NORM_EPS_M
    elif ka == "point" and kb == "segment":
        core = point_segment_distance(ca_, *cb)
    elif ka == "segment" and kb == "point":
        core = point_segment_distance(cb, *ca_)
    elif ka == "segment" and kb == "segment":
        core = segment_segment_distance(*ca_, *cb)
    elif ka == "point" and kb == "box":
        core = point_box_signed_distance(ca_, Rb, pb, cb, k)
    elif ka == "segment" and kb == "box":
        core = segment_box_signed_distance(*ca_, Rb, pb, cb, k)
    else:
        core = box_box_signed_distance(Ra, pa, ca_, Rb, pb, cb, k)
    return core - ra - rb


def signed_distance(geometry_a: Geometry, pose_a, geometry_b: Geometry, pose_b, smoothing_m: float = 0.0):
    """Signed distance between two placed primitives, m, as a CasADi expression.

    Parameters
    ----------
    geometry_a, geometry_b : Sphere, Capsule, Cylinder or Box
        Sizes (numbers). Cylinders are treated as capsules (conservative; see the module docstring).
    pose_a, pose_b : Pose or (R, p)
        World placement: ``R`` (3, 3) and ``p`` (3,), numbers or CasADi SX/MX (e.g. from the FK).
    smoothing_m : float
        0 (exact) or the smooth-min/max width ``k``, m; the result then lies in
        ``[d - smoothing_error_bound_m(...), d]``.
    """
    kind_a, size_a = geometry_kind(geometry_a)
    kind_b, size_b = geometry_kind(geometry_b)
    return kind_signed_distance(kind_a, pose_a, size_a, kind_b, pose_b, size_b, smoothing_m)


def kind_function(kind_a: str, kind_b: str, smoothing_m: float = 0.0) -> ca.Function:
    """``casadi.Function`` ``(R_a, p_a, size_a, R_b, p_b, size_b) -> d_m`` for one pair of kinds.

    One function serves every size (sizes as in ``KINDS``); build it once per kind pair for an NLP.
    """
    for kind in (kind_a, kind_b):
        if kind not in KINDS:
            raise InputError("kind", kind, f"expected one of {KINDS}")
    Ra, Rb = ca.SX.sym("R_a", 3, 3), ca.SX.sym("R_b", 3, 3)
    pa, pb = ca.SX.sym("p_a", 3), ca.SX.sym("p_b", 3)
    sa, sb = ca.SX.sym("size_a", _SIZE_LEN[kind_a]), ca.SX.sym("size_b", _SIZE_LEN[kind_b])
    d = kind_signed_distance(kind_a, (Ra, pa), sa, kind_b, (Rb, pb), sb, smoothing_m)
    return ca.Function(f"signed_distance_{kind_a}_{kind_b}", [Ra, pa, sa, Rb, pb, sb], [d],
                       ["R_a", "p_a", "size_a", "R_b", "p_b", "size_b"], ["d_m"])


def smoothing_error_bound_m(geometry_a: Geometry, geometry_b: Geometry, smoothing_m: float) -> float:
    """Largest amount, m, by which ``signed_distance(..., smoothing_m)`` may fall below the exact distance.

    Each smooth min/max level errs by at most ``k/2`` (a shifted smooth max by ``k/2`` the other way),
    and the reductions are balanced trees: ``k/2 · levels``, with levels ``ceil(log2 n)`` of the
    ``n`` candidates (outside) or axes (inside), whichever is larger.
    """
    kinds = {type(geometry_a), type(geometry_b)}
    if Box not in kinds:
        return 0.0
    if kinds == {Box}:
        levels = max(_levels(16 + 144), _levels(15))
    elif Sphere in kinds:
        levels = _levels(3)
    else:
        levels = max(_levels(2 + 12), _levels(6))
    return 0.5 * smoothing_m * levels


def distance_function(geometry_a: Geometry, geometry_b: Geometry, smoothing_m: float = 0.0) -> ca.Function:
    """``casadi.Function`` ``(R_a (3x3), p_a (3), R_b (3x3), p_b (3)) -> d (m)`` for one pair of sizes."""
    Ra, Rb = ca.SX.sym("R_a", 3, 3), ca.SX.sym("R_b", 3, 3)
    pa, pb = ca.SX.sym("p_a", 3), ca.SX.sym("p_b", 3)
    d = signed_distance(geometry_a, (Ra, pa), geometry_b, (Rb, pb), smoothing_m)
    return ca.Function("signed_distance", [Ra, pa, Rb, pb], [d], ["R_a", "p_a", "R_b", "p_b"], ["d_m"])


# ---------------------------------------------------------------------------------------------
# the robot's shapes as functions of q (for the NLP)
# ---------------------------------------------------------------------------------------------


def robot_link_shapes(robot) -> tuple[tuple[str, str, Geometry, Pose], ...]:
    """``(name, link, geometry, origin)`` of each robot collision shape; ``origin`` places it in its link's frame."""
    from transfer_planner.world.collision import from_se3, robot_collision_model, shape_geometry

    rc = robot_collision_model(robot)
    out = []
    for name, link, obj in zip(rc.names, rc.links, rc.geometry.geometryObjects):
        frame = rc.model.frames[obj.parentFrame]
        origin = from_se3(frame.placement.actInv(obj.placement))  # joint-relative -> link-relative
        out.append((name, link, shape_geometry(obj.geometry), origin))
    return tuple(out)


def robot_shape_poses(robot, q) -> dict:
    """``name -> (geometry, (R, p))`` of every robot collision shape at ``q`` (n_dof, numbers or CasADi)."""
    from transfer_planner.robot.kinematics import build_fk_function

    out = {}
    for name, link, geometry, origin in robot_link_shapes(robot):
        p_link, R_link = build_fk_function(robot, link)(q)
        R = ca.mtimes(R_link, ca.DM(origin.rotation))
        p = p_link + ca.mtimes(R_link, ca.DM(origin.translation_m))
        out[name] = (geometry, (R, p))
    return out


def pair_distances(robot, q, shapes, pairs, smoothing_m: float = 0.0):
    """Signed distances of ``pairs`` (CasADi column, m) with the robot at ``q`` (numbers or CasADi).

    ``shapes``: the other shapes, as ``Shape``s or ``(name, geometry, (R, p))`` with CasADi poses
    (e.g. the person's links from the NLP's posture variables). Cylinders count as capsules.
    """
    from transfer_planner.world.collision import as_pairs
    from transfer_planner.world.shapes import Shape

    placed = robot_shape_poses(robot, q)
    for s in shapes:
        name, geometry, pose = (s.name, s.geometry, s.pose) if isinstance(s, Shape) else s
        if name in placed:
            raise InputError("shapes.name", name, "shape names must be unique (robot shapes are robot.<link>)")
        placed[name] = (geometry, pose)
    rows = []
    for p in as_pairs(pairs):
        for n in (p.a, p.b):
            if n not in placed:
                raise InputError(f"pairs.{p.name}", n, "no such shape (robot or given)")
        (ga, pa), (gb, pb) = placed[p.a], placed[p.b]
        rows.append(signed_distance(ga, pa, gb, pb, smoothing_m))
    return ca.vertcat(*rows) if rows else ca.DM.zeros(0, 1)
