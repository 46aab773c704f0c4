"""The person's volume: collision shapes per link from sex, stature and mass.

Dimensions. Breadths, depths and circumferences come from linear regressions on body mass and
stature, ``Y = b0 + b_mass · mass_kg + b_stature · stature_m`` (m), per sex, fitted by least squares
to the public ANSUR II anthropometric survey (Gordon et al. 2014, US Army, 4082 men and 1986 women;
``data/world/body_regressions.csv`` holds each coefficient with its R², standard error and the
sample means, and ``data/world/README.md`` the fit). ANSUR II is a military population (stature
1.41–1.99 m, BMI 15–43 kg/m²); outside it the regressions extrapolate linearly.

Shapes (names ``person.<part>``), in the patient's sagittal plane placed in the world
(``PatientPlane``; DESIGN.md conventions: patient ``x`` maps to robot ``±y`` by the head side, the
person's left to robot ``±x``):

* trunk (link 3, hip → C7) as three boxes — ``pelvis`` (hip breadth × buttock depth),
  ``abdomen`` (waist breadth × waist depth), ``chest`` (chest breadth × chest depth) — split at
  de Leva's (1996) omphalion and xiphion levels: the trunk is deeper than wide only in its own
  breadth and depth, not a round capsule;
* ``neck`` capsule (neck circumference) and ``head`` sphere (head circumference) on link 4;
* ``upper_arm_left/right`` (flexed biceps circumference) and ``forearm_left/right`` (flexed forearm
  circumference; hand included) along the trunk, hanging from the shoulder towards the hip (the
  default ``ARMS_ALONG_TRUNK`` of ``human.anthropometry``), axes at half the bideltoid breadth less
  the arm's radius;
* ``thigh_left/right`` capsules (mean of the thigh and lower-thigh circumferences) side by side
  within the hip breadth; ``shank_left/right`` capsules (calf circumference); ``foot_left/right``
  boxes (foot length × foot breadth × lateral malleolus height), 1/4 of the foot behind the ankle.

**One body surface.** The posterior surface the pads touch is the mechanics' one: the trunk boxes'
posterior faces lie ``e_back_m`` behind the hip–C7 line and the thighs' posterior surfaces
``e_thigh_m`` behind the hip–knee line (``HumanModel.surfaces``), for every contact distance along
the links. The regressions give the depth *in front* of that surface. The arms' and the head's
posterior surfaces lie in the back's plane (the wall test: occiput, shoulder blades and buttocks touch
a wall together); the neck's posterior surface passes through C7 (a skin landmark).
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from functools import lru_cache
from collections.abc import Mapping
from importlib import resources
from types import MappingProxyType

import numpy as np

from transfer_planner.errors import InputError
from transfer_planner.human.model import HumanModel
from transfer_planner.world.shapes import Box, Capsule, Pose, Shape, Sphere

MEASURES = (
    "chestbreadth", "chestdepth", "waistbreadth", "waistdepth", "hipbreadth", "buttockdepth", "bideltoidbreadth",
    "bicepscircumferenceflexed", "forearmcircumferenceflexed", "thighcircumference", "lowerthighcircumference",
    "calfcircumference", "neckcircumference", "headcircumference", "footlength", "footbreadthhorizontal",
    "lateralmalleolusheight",
)
"""ANSUR II measures used (their ANSUR II names; all lengths in m here)."""

TRUNK_SPLIT_FRACTIONS = {"male": (145.7 / 603.3, (145.7 + 215.5) / 603.3), "female": (181.5 / 614.8, (181.5 + 205.3) / 614.8)}
"""Omphalion and xiphion as fractions of the hip–C7 link from the hip: de Leva (1996) lower-trunk
(OMPH→MIDH) and middle-trunk (XYPH→OMPH) lengths over the Trunk-2 (C7→MIDH) length, mm."""

SHOULDER_FRACTION = {"male": 531.9 / 603.3, "female": 529.3 / 614.8}
"""Shoulder (suprasternale level, as in ``human.anthropometry``) as a fraction of the hip–C7 link:
de Leva (1996) Trunk (SUPR→MIDH) over Trunk-2 (C7→MIDH) lengths."""

HEEL_FRACTION = 0.25
"""Share of the foot length behind the ankle joint (assumption)."""


@dataclass(frozen=True, slots=True)
class Regression:
    """One measure: ``Y = b0 + b_mass · mass_kg + b_stature · stature_m`` (m) with its fit statistics."""

    sex: str
    measure: str
    b0_m: float
    b_mass_m_per_kg: float
    b_stature_m_per_m: float
    r2: float
    see_m: float
    n: int
    mean_m: float
    mean_stature_m: float
    mean_mass_kg: float

    def __call__(self, height_m: float, mass_kg: float) -> float:
        return self.b0_m + self.b_mass_m_per_kg * mass_kg + self.b_stature_m_per_m * height_m


REGRESSION_SOURCE = ("ANSUR II (Gordon C.C. et al. 2014, 2012 Anthropometric Survey of U.S. Army Personnel, "
                     "NATICK/TR-15/007), public data; least-squares fit on mass and stature (data/world/README.md)")


@lru_cache(maxsize=1)
def regressions() -> dict[tuple[str, str], Regression]:
    """Every shipped regression by ``(sex, measure)``."""
    text = resources.files("transfer_planner").joinpath("data", "world", "body_regressions.csv").read_text()
    out = {}
    for row in csv.DictReader(text.splitlines()):
        r = Regression(row["sex"], row["measure"], *(float(row[k]) for k in ("b0_m", "b_mass_m_per_kg", "b_stature_m_per_m", "r2", "see_m")),
                       int(row["n"]), *(float(row[k]) for k in ("mean_m", "mean_stature_m", "mean_mass_kg")))
        out[(r.sex, r.measure)] = r
    return out


@dataclass(frozen=True, slots=True)
class BodyDimensions:
    """The person's measures, m (ANSUR II names, see ``MEASURES``)."""

    sex: str
    height_m: float
    mass_kg: float
    values_m: Mapping[str, float]

    def __getitem__(self, measure: str) -> float:
        return self.values_m[measure]

    def radius_m(self, measure: str) -> float:
        """Radius of the circle with this circumference, m."""
        return self.values_m[measure] / (2.0 * math.pi)


def body_dimensions(sex: str, height_m: float, mass_kg: float) -> BodyDimensions:
    """Every ``MEASURES`` value of a person by the regressions (m)."""
    if sex not in ("male", "female"):
        raise InputError("patient.sex", sex, "expected male or female")
    table = regressions()
    values = {m: table[(sex, m)](height_m, mass_kg) for m in MEASURES}
    bad = [m for m, v in values.items() if not (math.isfinite(v) and v > 0.0)]
    if bad:
        raise InputError("patient", f"{sex}, {height_m:g} m, {mass_kg:g} kg", f"body regressions give no positive {bad[0]}")
    return BodyDimensions(sex, float(height_m), float(mass_kg), MappingProxyType(values))


# --------------------------------------------------------------------------------------------
# The patient plane in the world
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class PatientPlane:
    """Where the patient's sagittal plane lies in the world (``planning.problem.RobotPlacement``'s mapping).

    Patient ``(x, z)`` and a lateral offset ``left`` (towards the person's left, m) map to world
    ``(plane_x_m + head_side · left, hip_y_m + head_side · x, z)``.
    """

    plane_x_m: float
    hip_y_m: float = 0.0
    head_side: int = 1

    def __post_init__(self):
        if self.head_side not in (1, -1):
            raise InputError("robot.head_side", self.head_side, "expected +1 or -1")

    @classmethod
    def from_scenario(cls, scenario) -> "PatientPlane":
        """The plane through the hip on the bed (``bed.hip_robot_m``, ``robot.head_side``)."""
        hs = 1 if scenario.robot is None else int(scenario.robot.head_side)
        return cls(float(scenario.bed.hip_robot_m[0]), float(scenario.bed.hip_robot_m[1]), hs)

    def to_world(self, xz, left=0.0) -> np.ndarray:
        xz = np.asarray(xz, float)
        hs = self.head_side
        return np.array([self.plane_x_m + hs * left, self.hip_y_m + hs * xz[0], xz[1]])

    def direction(self, v_xz, left=0.0) -> np.ndarray:
        v = np.asarray(v_xz, float)
        return np.array([self.head_side * left, self.head_side * v[0], v[1]])


# --------------------------------------------------------------------------------------------
# Shapes
# --------------------------------------------------------------------------------------------


def _unit(phi: np.ndarray) -> np.ndarray:
    """Link direction ``(cos phi, sin phi)``, shape (n, 2)."""
    return np.stack([np.cos(phi), np.sin(phi)], -1)


def _posterior_trunk(phi: np.ndarray) -> np.ndarray:
    """``n3``-type posterior normal (trunk, head-neck): ``(sin phi, -cos phi)``, shape (n, 2)."""
    return np.stack([np.sin(phi), -np.cos(phi)], -1)


def _posterior_leg(phi: np.ndarray) -> np.ndarray:
    """``n1``-type posterior normal (thigh, shank): ``(-sin phi, cos phi)``, shape (n, 2)."""
    return np.stack([-np.sin(phi), np.cos(phi)], -1)


def _points(plane: PatientPlane, xz: np.ndarray, left: float = 0.0) -> np.ndarray:
    """``PatientPlane.to_world`` of ``(n, 2)`` patient-plane points, shape (n, 3)."""
    hs = plane.head_side
    return np.stack([np.full(xz.shape[0], plane.plane_x_m + hs * left), plane.hip_y_m + hs * xz[:, 0], xz[:, 1]], -1)


def _directions(plane: PatientPlane, v: np.ndarray) -> np.ndarray:
    """``PatientPlane.direction`` of ``(n, 2)`` in-plane vectors, shape (n, 3)."""
    hs = plane.head_side
    return np.stack([np.zeros(v.shape[0]), hs * v[:, 0], v[:, 1]], -1)


def _in_plane_frame(plane: PatientPlane, along: np.ndarray) -> np.ndarray:
    """Rotations ``[x, y, x × y]`` (n, 3, 3) with ``x`` the in-plane ``along`` and ``y`` the person's left."""
    x_w = _directions(plane, along)
    y_w = np.broadcast_to(np.array([float(plane.head_side), 0.0, 0.0]), x_w.shape)
    return np.stack([x_w, y_w, np.cross(x_w, y_w)], -1)


def _axis_frames(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``shapes.pose_from_axis`` rotations of the axes ``a → b`` (n, 3) each, shape (n, 3, 3)."""
    z = b - a
    z = z / np.linalg.norm(z, axis=-1, keepdims=True)
    helper = np.where((np.abs(z[:, 0]) < 0.9)[:, None], np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]))
    x = np.cross(helper, z)
    x = x / np.linalg.norm(x, axis=-1, keepdims=True)
    return np.stack([x, np.cross(z, x), z], -1)


@dataclass(frozen=True, slots=True, eq=False)
class BodyMotion:
    """The person's shapes along ``n`` postures: fixed geometry, one placement per posture.

    Attributes
    ----------
    names : tuple of str
        ``person.<part>`` (``body_shapes`` order).
    geometries : tuple of Geometry
        Each shape's primitive (the link lengths are fixed, so are the sizes).
    rotations : ndarray, shape (n, k, 3, 3)
        World rotation of shape ``j`` at posture ``i``.
    translations_m : ndarray, shape (n, k, 3)
        World position of its origin, m.
    """

    names: tuple[str, ...]
    geometries: tuple
    rotations: np.ndarray
    translations_m: np.ndarray

    @property
    def n(self) -> int:
        return int(self.rotations.shape[0])

    def shapes(self, i: int) -> tuple[Shape, ...]:
        """The shapes at posture ``i`` (validated ``Shape`` objects)."""
        return tuple(Shape(name, g, Pose(self.rotations[i, j], self.translations_m[i, j]))
                     for j, (name, g) in enumerate(zip(self.names, self.geometries)))


def body_shapes(human: HumanModel, q, plane: PatientPlane, dims: BodyDimensions | None = None) -> tuple[Shape, ...]:
    """The person's collision shapes at posture ``q`` placed in the world.

    Parameters
    ----------
    human : HumanModel
        Link lengths and the posterior contact-surface offsets ``surfaces.e_back_m``, ``e_thigh_m``.
    q : array_like, shape (6,)
        ``[x_hip, z_hip, phi3, phi1, phi2, phi4]`` in the patient plane (m, m, rad ×4).
    plane : PatientPlane
        The patient plane in the world.
    dims : BodyDimensions or None
        The measures; ``None``: ``body_dimensions`` of the human model's sex, height and mass.

    Returns
    -------
    tuple of Shape
        ``person.pelvis``, ``person.abdomen``, ``person.chest``, ``person.neck``, ``person.head``,
        ``person.upper_arm_left/right``, ``person.forearm_left/right``, ``person.thigh_left/right``,
        ``person.shank_left/right``, ``person.foot_left/right``.
    """
    return body_motion(human, np.asarray(q, float).reshape(1, 6), plane, dims).shapes(0)


def body_motion(human: HumanModel, q, plane: PatientPlane, dims: BodyDimensions | None = None,
                offsets_m=None) -> BodyMotion:
    """The person's shapes at every posture of ``q`` (``body_shapes`` for many postures at once).

    Parameters
    ----------
    human, plane, dims
        As in ``body_shapes``.
    q : array_like, shape (n, 6)
        Postures in the patient plane (m, m, rad ×4).
    offsets_m : array_like, shape (n, 3), optional
        World translation of the patient plane per posture (``TransferTrajectory.plane_offset_m``), m.

    Returns
    -------
    BodyMotion
    """
    q = np.asarray(q, float).reshape(-1, 6)
    n = q.shape[0]
    d = body_dimensions(human.sex, human.height_m, human.mass_kg) if dims is None else dims
    hip = q[:, :2]
    phi3, phi1, phi2, phi4 = q[:, 2], q[:, 3], q[:, 4], q[:, 5]
    u3, u1, u2, u4 = _unit(phi3), _unit(phi1), _unit(phi2), _unit(phi4)
    n3, n1, n2, n4 = _posterior_trunk(phi3), _posterior_leg(phi1), _posterior_leg(phi2), _posterior_trunk(phi4)
    e_b, e_t = human.surfaces.e_back_m, human.surfaces.e_thigh_m
    l3 = human.upper_body.length_m
    knee = hip + human.thigh.length_m * u1
    ankle = knee + human.shank.length_m * u2
    neck = hip + l3 * u3
    names: list[str] = []
    geometries: list = []
    rotations: list[np.ndarray] = []
    translations: list[np.ndarray] = []

    def add(name, geometry, rotation, translation):
        names.append(name)
        geometries.append(geometry)
        rotations.append(np.broadcast_to(rotation, (n, 3, 3)))
        translations.append(translation)

    def link_box(name, start_xz, u, normal, length, breadth, depth, e_posterior, left=0.0):
        """Box along ``u`` from ``start_xz`` over ``length``; posterior face ``e_posterior`` behind the line."""
        center_xz = start_xz + 0.5 * length * u + (e_posterior - 0.5 * depth) * normal
        rotation = _in_plane_frame(plane, u)
        if not np.allclose(rotation[:, :, 2], _directions(plane, normal), atol=1e-12):
            raise AssertionError("box axes: length x left must be the posterior normal")
        add(name, Box((0.5 * length, 0.5 * breadth, 0.5 * depth)), rotation, _points(plane, center_xz, left))

    def capsule(name, a_xz, b_xz, radius, left=0.0):
        a, b = _points(plane, a_xz, left), _points(plane, b_xz, left)
        half = 0.5 * float(np.linalg.norm(b[0] - a[0]))  # the same for every posture: fixed link lengths
        if half <= 1e-9:
            add(name, Capsule(radius, 1e-6), np.eye(3), 0.5 * (a + b))
        else:
            add(name, Capsule(radius, half), _axis_frames(a, b), 0.5 * (a + b))

    # trunk: three boxes sharing the posterior plane e_b behind the hip–C7 line
    f_omph, f_xyph = TRUNK_SPLIT_FRACTIONS[human.sex]
    for name, lo, hi, breadth, depth in (
        ("pelvis", 0.0, f_omph, "hipbreadth", "buttockdepth"),
        ("abdomen", f_omph, f_xyph, "waistbreadth", "waistdepth"),
        ("chest", f_xyph, 1.0, "chestbreadth", "chestdepth"),
    ):
        link_box(f"person.{name}", hip + lo * l3 * u3, u3, n3, (hi - lo) * l3, d[breadth], d[depth], e_b)

    # head-neck: the neck's posterior surface through C7, the head's in the back plane
    r_neck, r_head = d.radius_m("neckcircumference"), d.radius_m("headcircumference")
    l4 = human.head.length_m
    head_center = neck + max(l4 - r_head, 0.0) * u4 + (e_b - r_head) * n4
    neck_top = neck + max(l4 - r_head, 0.0) * u4
    capsule("person.neck", neck - r_neck * n4, neck_top - r_neck * n4, r_neck)
    add("person.head", Sphere(r_head), np.eye(3), _points(plane, head_center))

    # arms along the trunk, hanging from the shoulder towards the hip, posterior in the back plane
    seg = _arm_segments(human)
    r_upper, r_fore = d.radius_m("bicepscircumferenceflexed"), d.radius_m("forearmcircumferenceflexed")
    shoulder_d = SHOULDER_FRACTION[human.sex] * l3
    elbow_d = shoulder_d - seg["upper_arm"]
    hand_d = elbow_d - seg["forearm"] - seg["hand"]
    lateral = 0.5 * d["bideltoidbreadth"]
    for side, sign in (("left", 1.0), ("right", -1.0)):
        for part, a_d, b_d, r in (("upper_arm", shoulder_d, elbow_d, r_upper), ("forearm", elbow_d, hand_d, r_fore)):
            off = (e_b - r) * n3
            capsule(f"person.{part}_{side}", hip + a_d * u3 + off, hip + b_d * u3 + off, r, sign * max(lateral - r_upper, r))

    # legs: the thighs' posterior surface e_t behind the hip–knee line
    r_thigh = 0.25 * (d["thighcircumference"] + d["lowerthighcircumference"]) / math.pi
    r_shank = d.radius_m("calfcircumference")
    leg_lateral = max(0.5 * d["hipbreadth"] - r_thigh, r_thigh)
    foot_len, foot_breadth, foot_height = d["footlength"], d["footbreadthhorizontal"], d["lateralmalleolusheight"]
    for side, sign in (("left", 1.0), ("right", -1.0)):
        left = sign * leg_lateral
        off = (e_t - r_thigh) * n1
        capsule(f"person.thigh_{side}", hip + off, knee + off, r_thigh, left)
        capsule(f"person.shank_{side}", knee, ankle, r_shank, left)
        # foot: from the heel (behind the ankle) to the toes along the anterior normal -n2, from the
        # ankle to the sole along the shank
        anterior = -n2
        center = ankle + 0.5 * foot_height * u2 + (0.5 - HEEL_FRACTION) * foot_len * anterior
        add(f"person.foot_{side}", Box((0.5 * foot_len, 0.5 * foot_breadth, 0.5 * foot_height)),
            _in_plane_frame(plane, anterior), _points(plane, center, left))

    R = np.stack(rotations, 1)
    T = np.stack(translations, 1)
    if offsets_m is not None:
        off = np.asarray(offsets_m, float)
        if off.shape != (n, 3):
            raise InputError("offsets_m", off.shape, f"expected ({n}, 3)")
        T = T + off[:, None, :]
    R.setflags(write=False)
    T.setflags(write=False)
    return BodyMotion(tuple(names), tuple(geometries), R, T)


def _arm_segments(human: HumanModel) -> dict[str, float]:
    """Upper arm, forearm and hand lengths of the human model's person, m (``human.anthropometry``)."""
    return _arm_segments_of(human.sex, float(human.height_m), float(human.mass_kg), human.table)


@lru_cache(maxsize=64)
def _arm_segments_of(sex: str, height_m: float, mass_kg: float, table) -> dict[str, float]:
    from transfer_planner.human.anthropometry import segment_parameters

    seg = segment_parameters(sex, height_m, mass_kg, table=table)
    return MappingProxyType({k: seg[k].length_m for k in ("upper_arm", "forearm", "hand")})


# --------------------------------------------------------------------------------------------
# Lowest points and resting on a surface
# --------------------------------------------------------------------------------------------


def lowest_z_m(shape: Shape) -> float:
    """World height of a shape's lowest point, m (exact for every primitive)."""
    g, p = shape.geometry, shape.pose
    cz = float(p.translation_m[2])
    if isinstance(g, Sphere):
        return cz - g.radius_m
    if isinstance(g, Box):
        return cz - float(np.abs(p.rotation[2]) @ np.asarray(g.half_extents_m))
    axis_z = float(p.rotation[2, 2])
    if isinstance(g, Capsule):
        return cz - abs(axis_z) * g.half_length_m - g.radius_m
    # cylinder: the rim's lowest point
    return cz - abs(axis_z) * g.half_length_m - g.radius_m * math.sqrt(max(0.0, 1.0 - axis_z**2))


@dataclass(frozen=True, slots=True)
class RestingPlacement:
    """The hip height at which the body rests on a horizontal surface, and each shape's gap above it.

    ``z_hip_m``: hip height with the lowest body point on the surface, m; ``float_m``: how far the
    given posture's lowest point lies above the surface (negative: below it), m; ``gaps_m``: each
    shape's lowest point above the surface at the resting placement, m; ``touching``: the shapes
    within ``tolerance_m`` of it.
    """

    z_hip_m: float
    float_m: float
    gaps_m: Mapping[str, float]
    touching: tuple[str, ...]


def rest_on_surface(human: HumanModel, q, plane: PatientPlane, surface_z_m: float, *, tolerance_m: float = 0.005,
                    dims: BodyDimensions | None = None) -> RestingPlacement:
    """Lower (or raise) the body at posture ``q`` until its lowest point rests on ``z = surface_z_m``."""
    q = np.asarray(q, float).reshape(6)
    shapes = body_shapes(human, q, plane, dims)
    lows = {s.name: lowest_z_m(s) for s in shapes}
    low = min(lows.values())
    float_m = low - float(surface_z_m)
    gaps = {name: v - low for name, v in lows.items()}
    touching = tuple(n for n, g in gaps.items() if g <= tolerance_m)
    return RestingPlacement(float(q[1] - float_m), float(float_m), MappingProxyType(gaps), touching)
