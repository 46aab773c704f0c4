"""The bed, the chair and the floor as named shapes, their footprints, and the checks between them.

Frames. Everything is in the robot world frame (``x`` forward, ``y`` left, ``z`` up, origin on the
floor under the robot base's start pose; ``world.shapes``). The floor is the plane ``z = 0``.

* **Bed frame**: ``x`` from the foot end to the head end (``bed.yaw_deg`` from robot ``+x``),
  origin on the floor under the centre of the footprint. The frame is a box from the clearance
  under the bed to the deck, the mattress a box on the deck centred on the footprint, and a castor
  leg stands at each corner.
* **Chair frame**: ``x`` the way the seated person faces (``chair.yaw_deg``), ``y`` to their left,
  origin on the floor under the middle of the seat's front edge (where ISO 7176-7 measures the
  seat height).

Placements left ``null`` in the scenario are derived here, from the patient's places
(``bed.hip_robot_m``, ``chair.hip_robot_m``) and the head side, with the constants below.
Geometry only: the transfer does not plan around these shapes yet (issue "The transfer in its
world").
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from pathlib import Path

import numpy as np

from transfer_planner.errors import InputError
from transfer_planner.world.shapes import Box, Cylinder, Pose, Shape

PATIENT_FROM_EDGE_M = 0.25
"""Derived bed placement: the patient's midline lies this far inside the mattress edge nearer the
robot (a patient is moved to the bedside before a lift; half a shoulder breadth, ANSUR II male
mean bideltoid breadth 0.51 m, plus nothing: the arms rest on the mattress). Assumption."""

HIP_FROM_HEAD_END_M = 0.95
"""Derived bed placement: the hip lies this far from the mattress's head end (hip to vertex is
0.486 H in de Leva 1996, 0.85 m at 1.75 m, plus 0.10 m above the head). Assumption."""

HIP_FROM_SEAT_BACK_M = 0.12
"""Derived chair placement: the seated hip joint centre lies this far ahead of the seat's rear edge
(the backrest): half the ANSUR II male mean buttock depth, 0.246 m (data/world/body_regressions.csv).
Assumption."""

TOUCH_TOLERANCE_M = 1e-9
"""Footprints that overlap by no more than this touch (round-off), m."""

FLOOR_HALF_EXTENT_M = 20.0
"""Half side of the floor slab, m (it only has to be larger than any room)."""

FLOOR_THICKNESS_M = 0.05
"""Thickness of the floor slab below ``z = 0``, m."""


# --------------------------------------------------------------------------------------------
# Footprints (rectangles on the floor)
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Footprint:
    """A rectangle on the floor: centre ``(x, y)`` m, half lengths along its own axes, heading rad."""

    name: str
    center_m: tuple[float, float]
    half_m: tuple[float, float]
    yaw_rad: float

    def axes(self) -> np.ndarray:
        c, s = math.cos(self.yaw_rad), math.sin(self.yaw_rad)
        return np.array([[c, s], [-s, c]])

    def corners(self) -> np.ndarray:
        """The four corners, ``(4, 2)`` m."""
        a = self.axes()
        signs = np.array([[1, 1], [1, -1], [-1, -1], [-1, 1]], dtype=float)
        return np.asarray(self.center_m) + (signs * self.half_m) @ a

    def contains(self, point_m, margin_m: float = 0.0) -> bool:
        """Whether ``point_m`` lies inside, at least ``margin_m`` from every edge."""
        local = self.axes() @ (np.asarray(point_m, float) - np.asarray(self.center_m))
        return bool(np.all(np.abs(local) <= np.asarray(self.half_m) - margin_m + 1e-12))

    def text(self) -> str:
        return (f"{self.name} footprint {2 * self.half_m[0]:.4g} x {2 * self.half_m[1]:.4g} m at "
                f"[{self.center_m[0]:.3g}, {self.center_m[1]:.3g}], yaw {math.degrees(self.yaw_rad):.3g} deg")


def overlap_depth_m(a: Footprint, b: Footprint) -> float:
    """Penetration depth of two rectangles (separating-axis theorem), m; ``<= 0``: apart by that much
    along the best separating axis of the four edge normals (0 when they touch)."""
    ca, cb = a.corners(), b.corners()
    depth = math.inf
    for axis in np.vstack([a.axes(), b.axes()]):
        pa, pb = ca @ axis, cb @ axis
        depth = min(depth, min(pa.max(), pb.max()) - max(pa.min(), pb.min()))
    return float(depth)


# --------------------------------------------------------------------------------------------
# Placements
# --------------------------------------------------------------------------------------------


def _head_side(scenario) -> int:
    return 1 if scenario.robot is None else int(scenario.robot.head_side)


def bed_yaw_rad(scenario) -> float:
    """Heading of the bed's foot-to-head axis, rad (``null``: the way the patient's head points)."""
    yaw = scenario.bed.yaw_deg
    return math.radians(90.0 * _head_side(scenario) if yaw is None else yaw)


def bed_center_m(scenario) -> np.ndarray:
    """Centre of the bed's footprint ``(x, y)``, m: given, or derived around the patient's hip — the
    midline ``PATIENT_FROM_EDGE_M`` inside the mattress edge nearer the robot, the hip
    ``HIP_FROM_HEAD_END_M`` from the head end — and, where the robot base's box is higher than the
    clearance under the bed, moved away until the frame's edge meets the base's front."""
    bed = scenario.bed
    if bed.position_robot_m is not None:
        return np.asarray(bed.position_robot_m, float)
    yaw = bed_yaw_rad(scenario)
    along = np.array([math.cos(yaw), math.sin(yaw)])
    side = np.array([-along[1], along[0]])
    hip = np.asarray(bed.hip_robot_m, float)
    if float(side @ hip) < 0.0 or (abs(float(side @ hip)) < 1e-12 and side[0] < 0.0):
        side = -side  # across the bed, away from the robot (at the origin)
    m = bed.mattress
    center = hip + side * (0.5 * m.width_m - PATIENT_FROM_EDGE_M) - along * (0.5 * m.length_m - HIP_FROM_HEAD_END_M)
    box = None if scenario.robot is None else base_box(scenario.robot.urdf)
    if box is not None and bed.clearance_m < box.top_m:
        # the base cannot reach under this bed: stand the bed beside it (frame edge at the base's front)
        base_corners = box.footprint().corners()
        reach = float(np.max(base_corners @ side))
        near_edge = float(center @ side) - 0.5 * bed.frame.width_m
        ends = (float(center @ along) - 0.5 * bed.frame.length_m, float(center @ along) + 0.5 * bed.frame.length_m)
        lengthwise = base_corners @ along
        if reach > near_edge and lengthwise.max() > ends[0] and lengthwise.min() < ends[1]:
            center = center + side * (reach - near_edge)
    return center


def bed_pose(scenario) -> Pose:
    """The bed frame in the world (origin on the floor under the footprint's centre)."""
    c = bed_center_m(scenario)
    return _planar_pose(c, bed_yaw_rad(scenario))


def chair_yaw_rad(scenario) -> float:
    """Heading of the chair's forward axis, rad: given, or (``null``) with its back to the bed — facing
    along the bed's axis away from the bed's centre (the default chair past the foot end then faces the
    way the carried person's thighs point)."""
    yaw = scenario.chair.yaw_deg
    if yaw is not None:
        return math.radians(yaw)
    b = bed_yaw_rad(scenario)
    along = np.array([math.cos(b), math.sin(b)])
    ahead = float((np.asarray(scenario.chair.hip_robot_m, float) - bed_center_m(scenario)) @ along)
    sign = math.copysign(1.0, ahead) if abs(ahead) > 1e-12 else -1.0
    return math.atan2(sign * along[1], sign * along[0])


def chair_origin_m(scenario) -> np.ndarray:
    """Chair origin ``(x, y)`` (floor under the seat's front edge), m (given, or derived from the hip)."""
    chair = scenario.chair
    if chair.position_robot_m is not None:
        return np.asarray(chair.position_robot_m, float)
    yaw = chair_yaw_rad(scenario)
    forward = np.array([math.cos(yaw), math.sin(yaw)])
    return np.asarray(chair.hip_robot_m, float) + forward * (chair.seat_depth_m - HIP_FROM_SEAT_BACK_M)


def chair_pose(scenario) -> Pose:
    """The chair frame in the world (origin on the floor under the seat's front edge)."""
    return _planar_pose(chair_origin_m(scenario), chair_yaw_rad(scenario))


def _planar_pose(xy, yaw: float) -> Pose:
    c, s = math.cos(yaw), math.sin(yaw)
    return Pose(np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]), np.array([xy[0], xy[1], 0.0]))


def bed_footprint(scenario) -> Footprint:
    f = scenario.bed.frame
    return Footprint("bed", tuple(bed_center_m(scenario)), (0.5 * f.length_m, 0.5 * f.width_m), bed_yaw_rad(scenario))


def mattress_footprint(scenario) -> Footprint:
    m = scenario.bed.mattress
    return Footprint("mattress", tuple(bed_center_m(scenario)), (0.5 * m.length_m, 0.5 * m.width_m), bed_yaw_rad(scenario))


def chair_footprint(scenario) -> Footprint:
    """The chair's outline: ``front_m`` ahead of the seat's front edge, ``length_m`` long, centred across."""
    fp = scenario.chair.footprint
    pose = chair_pose(scenario)
    center = pose.apply(np.array([fp.front_m - 0.5 * fp.length_m, 0.0, 0.0]))[:2]
    return Footprint("chair", tuple(center), (0.5 * fp.length_m, 0.5 * fp.width_m), chair_yaw_rad(scenario))


def seat_footprint(scenario) -> Footprint:
    c = scenario.chair
    center = chair_pose(scenario).apply(np.array([-0.5 * c.seat_depth_m, 0.0, 0.0]))[:2]
    return Footprint("seat", tuple(center), (0.5 * c.seat_depth_m, 0.5 * c.seat_width_m), chair_yaw_rad(scenario))


# --------------------------------------------------------------------------------------------
# Shapes
# --------------------------------------------------------------------------------------------


def floor_shape() -> Shape:
    """The floor: a slab whose top is the plane ``z = 0``."""
    h = (FLOOR_HALF_EXTENT_M, FLOOR_HALF_EXTENT_M, 0.5 * FLOOR_THICKNESS_M)
    return Shape("floor", Box(h), Pose(translation_m=np.array([0.0, 0.0, -0.5 * FLOOR_THICKNESS_M])))


def _box(name: str, frame: Pose, lo, hi, rotation=None) -> Shape:
    lo, hi = np.asarray(lo, float), np.asarray(hi, float)
    local = Pose(np.eye(3) if rotation is None else rotation, 0.5 * (lo + hi))
    return Shape(name, Box(tuple(0.5 * (hi - lo))), frame.compose(local))


def _vertical_cylinder(name: str, frame: Pose, xy, z_low: float, z_high: float, radius: float) -> Shape:
    local = Pose(translation_m=np.array([xy[0], xy[1], 0.5 * (z_low + z_high)]))
    return Shape(name, Cylinder(radius, 0.5 * (z_high - z_low)), frame.compose(local))


def bed_shapes(scenario) -> tuple[Shape, ...]:
    """``bed.frame``, ``bed.mattress`` and ``bed.leg_{0..3}`` (castors at the corners), world frame."""
    bed = scenario.bed
    f, m = bed.frame, bed.mattress
    pose = bed_pose(scenario)
    deck, clearance = bed.deck_height_m, bed.clearance_m
    hl, hw = 0.5 * f.length_m, 0.5 * f.width_m
    shapes = [
        _box("bed.frame", pose, (-hl, -hw, clearance), (hl, hw, deck)),
        _box("bed.mattress", pose, (-0.5 * m.length_m, -0.5 * m.width_m, deck), (0.5 * m.length_m, 0.5 * m.width_m, bed.surface_height_m)),
    ]
    if clearance > 0.0:
        r = f.leg_radius_m
        for i, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, -1), (-1, 1))):
            shapes.append(_vertical_cylinder(f"bed.leg_{i}", pose, (sx * (hl - r), sy * (hw - r)), 0.0, clearance, r))
    return tuple(shapes)


def chair_shapes(scenario) -> tuple[Shape, ...]:
    """The chair's shapes in the world frame: ``chair.seat``, ``chair.backrest``,
    ``chair.armrest_left``/``_right``, ``chair.leg_{0..3}``, ``chair.footrest``,
    ``chair.wheel_left``/``_right`` (those the chair has)."""
    c = scenario.chair
    pose = chair_pose(scenario)
    top, depth, half_w = c.seat_height_m, c.seat_depth_m, 0.5 * c.seat_width_m
    bottom = top - c.seat_thickness_m
    shapes = [_box("chair.seat", pose, (-depth, -half_w, bottom), (0.0, half_w, top))]
    b = c.backrest
    tilt = math.radians(b.recline_deg)
    # the backrest leans back about the seat's rear edge (chair -x as it rises): a box whose front
    # face starts at the rear edge at seat level, rotated about chair y by the recline
    rot = np.array([[math.cos(tilt), 0.0, -math.sin(tilt)], [0.0, 1.0, 0.0], [math.sin(tilt), 0.0, math.cos(tilt)]])
    center_local = np.array([-0.5 * b.thickness_m, 0.0, 0.5 * b.height_m])
    back_pose = Pose(rot, rot @ center_local + np.array([-depth, 0.0, top]))
    shapes.append(Shape("chair.backrest", Box((0.5 * b.thickness_m, half_w, 0.5 * b.height_m)), pose.compose(back_pose)))
    if c.armrests is not None:
        a = c.armrests
        for side, sign in (("left", 1.0), ("right", -1.0)):
            y0, y1 = sorted((sign * half_w, sign * (half_w + a.width_m)))
            shapes.append(_box(f"chair.armrest_{side}", pose, (-depth, y0, top + a.height_m - 0.03), (-depth + a.length_m, y1, top + a.height_m)))
    if bottom > 0.0:
        r = c.legs.radius_m
        for i, (x, sy) in enumerate(((-r, 1), (-r, -1), (-depth + r, -1), (-depth + r, 1))):
            shapes.append(_vertical_cylinder(f"chair.leg_{i}", pose, (x, sy * (half_w - r)), 0.0, bottom, r))
    if c.footrest is not None:
        fr = c.footrest
        z0 = fr.clearance_m
        shapes.append(_box("chair.footrest", pose, (fr.front_m - fr.depth_m, -half_w, z0), (fr.front_m, half_w, z0 + fr.thickness_m)))
    if c.wheels is not None:
        w = c.wheels
        radius = 0.5 * w.diameter_m
        y = 0.5 * c.footprint.width_m - 0.5 * w.width_m
        axis_y = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])  # local z -> chair y
        for side, sign in (("left", 1.0), ("right", -1.0)):
            local = Pose(axis_y, np.array([-w.axle_behind_front_m, sign * y, radius]))
            shapes.append(Shape(f"chair.wheel_{side}", Cylinder(radius, 0.5 * w.width_m), pose.compose(local)))
    return tuple(shapes)


# --------------------------------------------------------------------------------------------
# The robot base's box (from the URDF) and the checks of the world
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class BaseBox:
    """The robot base's collision box in its own frame at the start pose (the world frame): centre, half extents, m."""

    center_m: tuple[float, float, float]
    half_m: tuple[float, float, float]

    @property
    def top_m(self) -> float:
        return self.center_m[2] + self.half_m[2]

    def footprint(self) -> Footprint:
        return Footprint("robot base", (self.center_m[0], self.center_m[1]), (self.half_m[0], self.half_m[1]), 0.0)


@lru_cache(maxsize=16)
def base_box(urdf: str | None) -> BaseBox | None:
    """The ``base_link`` collision box of a robot (``robot.urdf``: ``None``, a shipped name or a path).

    ``None`` when the URDF has no ``base_link`` with one axis-aligned collision box (no check then).
    """
    name = "nursing_robot" if urdf is None else urdf
    shipped = resources.files("transfer_planner").joinpath("data", "robots", f"{name}.urdf")
    # a shipped robot's name, else a path (transfer_planner.robot avoided: it imports CasADi)
    path = Path(str(shipped)) if "/" not in name and "\\" not in name and not name.endswith(".urdf") else Path(name)
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError):
        return None  # the robot loader reports a bad URDF, naming robot.urdf
    link = root.find("./link[@name='base_link']")
    boxes = [] if link is None else link.findall("./collision")
    if len(boxes) != 1 or boxes[0].find("./geometry/box") is None:
        return None
    col = boxes[0]
    size = [float(v) for v in col.find("./geometry/box").get("size").split()]
    origin = col.find("./origin")
    xyz = [float(v) for v in (origin.get("xyz", "0 0 0") if origin is not None else "0 0 0").split()]
    rpy = [float(v) for v in (origin.get("rpy", "0 0 0") if origin is not None else "0 0 0").split()]
    if any(abs(v) > 1e-9 for v in rpy):
        return None
    return BaseBox(tuple(xyz), tuple(0.5 * v for v in size))


def check_world(scenario) -> None:
    """Refuse a world that cannot exist: one ``InputError`` line naming the field and the conflict.

    Checked: the mattress fits on the frame and the frame has a positive depth above the floor; the
    patient's hip lies on the mattress and over the seat; the bed's and the chair's footprints do
    not overlap; the robot base's box at its start pose does not stand inside the chair, nor inside
    the bed unless it fits under it (clearance ≥ the box's top) between its legs.
    """
    bed, chair = scenario.bed, scenario.chair
    f, m = bed.frame, bed.mattress
    if m.length_m > f.length_m + 1e-12 or m.width_m > f.width_m + 1e-12:
        raise InputError("bed.mattress", f"{m.length_m:g} x {m.width_m:g} m",
                         f"must fit on the frame's footprint bed.frame = {f.length_m:g} x {f.width_m:g} m")
    if bed.clearance_m < 0.0:
        raise InputError("bed.frame.thickness_m", f.thickness_m,
                         f"must not exceed the deck height {bed.deck_height_m:.3g} m (bed.surface_height_m − bed.mattress.thickness_m)")
    hip_bed = np.asarray(bed.hip_robot_m, float)
    mat = mattress_footprint(scenario)
    if not mat.contains(hip_bed):
        raise InputError("bed.hip_robot_m", list(bed.hip_robot_m), f"the patient's hip must lie on the mattress ({mat.text()})")
    if chair.seat_thickness_m >= chair.seat_height_m:
        raise InputError("chair.seat_thickness_m", chair.seat_thickness_m, f"must be below chair.seat_height_m = {chair.seat_height_m:g} m")
    fp = chair.footprint
    if fp.width_m < chair.seat_width_m or fp.front_m + chair.seat_depth_m > fp.length_m + 1e-12:
        raise InputError("chair.footprint", f"{fp.length_m:g} x {fp.width_m:g} m, front {fp.front_m:g} m",
                         f"must hold the seat ({chair.seat_depth_m:g} deep behind front_m, {chair.seat_width_m:g} m wide)")
    if chair.footrest is not None and chair.footrest.clearance_m + chair.footrest.thickness_m > chair.seat_height_m - chair.seat_thickness_m:
        raise InputError("chair.footrest.clearance_m", chair.footrest.clearance_m, "the footrest must lie below the seat")
    seat = seat_footprint(scenario)
    if not seat.contains(np.asarray(chair.hip_robot_m, float)):
        raise InputError("chair.hip_robot_m", list(chair.hip_robot_m), f"the patient's hip must lie over the seat ({seat.text()})")
    bed_fp, chair_fp = bed_footprint(scenario), chair_footprint(scenario)
    depth = overlap_depth_m(bed_fp, chair_fp)
    if depth > TOUCH_TOLERANCE_M:
        raise InputError("chair.position_robot_m", _xy(chair_origin_m(scenario)),
                         f"the {chair_fp.text()} overlaps the {bed_fp.text()} by {depth:.3g} m; move the chair or the bed")
    if scenario.robot is not None:
        _check_base(scenario, bed_fp, chair_fp)


def _check_base(scenario, bed_fp: Footprint, chair_fp: Footprint) -> None:
    box = base_box(scenario.robot.urdf)
    if box is None:
        return
    base = box.footprint()
    into_chair = overlap_depth_m(base, chair_fp)
    if into_chair > TOUCH_TOLERANCE_M:
        raise InputError("chair.position_robot_m", _xy(chair_origin_m(scenario)),
                         f"the robot base's box at its start pose ({base.text()}) reaches {into_chair:.3g} m into the {chair_fp.text()}")
    into_bed = overlap_depth_m(base, bed_fp)
    if into_bed <= TOUCH_TOLERANCE_M:
        return
    bed = scenario.bed
    if bed.clearance_m < box.top_m:
        raise InputError("bed.frame.thickness_m", bed.frame.thickness_m,
                         f"the robot base's box at its start pose ({base.text()}, {box.top_m:.3g} m high) reaches {into_bed:.3g} m "
                         f"into the {bed_fp.text()}, whose clearance underneath is only {bed.clearance_m:.3g} m "
                         "(deck height − frame thickness); raise the bed, thin its frame or move it away")
    for leg in (s for s in bed_shapes(scenario) if s.name.startswith("bed.leg_")):
        c = leg.pose.translation_m[:2]
        r = leg.geometry.radius_m
        local = np.abs(c - np.asarray(base.center_m)) - np.asarray(base.half_m)
        if float(np.linalg.norm(np.maximum(local, 0.0))) < r:
            raise InputError("bed.position_robot_m", _xy(bed_center_m(scenario)),
                             f"the robot base's box at its start pose ({base.text()}) hits the bed's castor {leg.name} at [{c[0]:.3g}, {c[1]:.3g}]")


def _xy(v) -> list[float]:
    return [round(float(x), 4) for x in v]
