"""Robot description: parse a URDF (plus its ``.limits.yaml`` side file) once into a frozen tree.

The kinematic tree is stored as a list of *nodes*, one per URDF joint (fixed joints included), in
topological order (depth-first from the root link, children in file order). Node ``i`` moves the
URDF link ``link_names[i]``; that link's frame is the joint frame after the joint motion, exactly
as URDF defines it. The root link (usually ``world``) is the world frame.

Generalized coordinates ``q`` (shape ``(n_dof,)``) are the actuated (revolute or prismatic)
joints in node order; units rad or m. Continuous, floating and planar URDF joints are refused.

The side file ``<urdf stem>.limits.yaml`` next to the URDF holds what URDF cannot express:
acceleration and jerk limits, the 2R coupled joint pairs and their per-motor torque, joint groups
(``base``, ``torso``, ``left``, ``right``), the forearm pad frames, named configurations and the
comfortable configuration used by the support-pose IK. See ``data/robots/README.md``.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import os
import re
import types
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from xml.etree import ElementTree

import numpy as np
import pydantic
import yaml

from transfer_planner.errors import InputError

logger = logging.getLogger(__name__)

JOINT_TYPES = ("revolute", "prismatic", "fixed")
"""URDF joint types the model accepts."""

GROUPS = ("base", "torso", "left", "right")
"""Joint groups every robot side file names (every actuated joint belongs to exactly one)."""

SIDES = ("left", "right")
"""The two arms, each with one forearm pad."""

PACKAGED_ROBOTS = ("nursing_robot", "nursing_robot_small")
"""Robots shipped in ``transfer_planner/data/robots``."""


def _frozen_array(x, dtype=float) -> np.ndarray:
    a = np.array(x, dtype=dtype)
    a.setflags(write=False)
    return a


@dataclasses.dataclass(frozen=True, slots=True, kw_only=True)
class PadSpec:
    """A padded forearm cylinder.

    Attributes
    ----------
    side : str
        ``"left"`` or ``"right"``.
    frame : str
        Link name of the pad frame: origin at the pad centre, ``+x`` along the forearm axis.
    radius_m : float
        Cylinder radius, m.
    length_m : float
        Cylinder length along the forearm axis, m.
    """

    side: str
    frame: str
    radius_m: float
    length_m: float

    def __post_init__(self):
        if self.side not in SIDES:
            raise InputError("pads.side", self.side, f"expected one of {SIDES}")
        if not (self.radius_m > 0 and self.length_m > 0):
            raise InputError(f"pads.{self.side}", (self.radius_m, self.length_m), "radius and length must be > 0 m")


@dataclasses.dataclass(frozen=True, slots=True, kw_only=True)
class CoupledPair:
    """A 2R coupled joint pair driven by two motors through a differential.

    ``tau_1 = tau_m1 + tau_m2`` and ``tau_2 = tau_m1 - tau_m2``, so each motor carries
    ``(|tau_1| + |tau_2|) / 2`` at worst and one joint alone reaches ``2 * motor_torque_Nm``.

    Attributes
    ----------
    name : str
        Pair name, e.g. ``"left_shoulder"``.
    joints : tuple of str
        The two joint names.
    motor_torque_Nm : float
        Torque of one motor at the gearbox output, N·m.
    """

    name: str
    joints: tuple[str, str]
    motor_torque_Nm: float

    def __post_init__(self):
        if len(self.joints) != 2 or self.joints[0] == self.joints[1]:
            raise InputError(f"coupled_pairs.{self.name}.joints", self.joints, "expected two different joint names")
        if not self.motor_torque_Nm > 0:
            raise InputError(f"coupled_pairs.{self.name}.motor_torque_Nm", self.motor_torque_Nm, "must be > 0")


@dataclasses.dataclass(frozen=True, slots=True, kw_only=True, eq=False, weakref_slot=True)
class RobotModel:
    """Frozen kinematic tree and limits of a robot, parsed from URDF + side file.

    Attributes
    ----------
    name : str
        URDF robot name.
    urdf_path : str
        File the model came from.
    root_link : str
        Root link (world frame).
    node_names, node_types : tuple of str, shape (n_nodes,)
        URDF joint names and types in topological order.
    link_names : tuple of str, shape (n_nodes,)
        Child link of each node (the frame the node moves).
    node_parent : ndarray of int, shape (n_nodes,)
        Index of the parent node, ``-1`` when the parent link is the root.
    node_q_index : ndarray of int, shape (n_nodes,)
        Index into ``q`` of each actuated node, ``-1`` for fixed joints.
    node_origin : ndarray, shape (n_nodes, 4, 4)
        Joint origin ``T_parent_joint`` (m).
    node_axis : ndarray, shape (n_nodes, 3)
        Unit joint axis in the joint frame.
    link_mass : ndarray, shape (n_nodes,)
        Mass of each node's child link, kg.
    link_com : ndarray, shape (n_nodes, 3)
        Centre of mass in the link frame, m.
    link_inertia : ndarray, shape (n_nodes, 3, 3)
        Rotational inertia about the centre of mass, link axes, kg·m².
    joint_names, joint_types : tuple of str, shape (n_dof,)
        Actuated joints in ``q`` order.
    lower, upper : ndarray, shape (n_dof,)
        Position limits, rad or m.
    max_velocity : ndarray, shape (n_dof,)
        rad/s or m/s (URDF ``velocity``).
    max_acceleration, max_jerk : ndarray, shape (n_dof,)
        rad/s², rad/s³ or m/s², m/s³ (side file; ``inf`` when there is none).
    max_effort : ndarray, shape (n_dof,)
        N·m or N (URDF ``effort``; for a coupled pair the sum of its two motors).
    groups : Mapping[str, tuple of str]
        Joint names per group ``base``, ``torso``, ``left``, ``right``.
    pads : Mapping[str, PadSpec]
        Forearm pad per side.
    coupled_pairs : tuple of CoupledPair
    configurations : Mapping[str, ndarray]
        Named configurations, shape (n_dof,) each.
    comfort : str
        Name of the configuration the support-pose IK stays close to.
    """

    name: str
    urdf_path: str
    root_link: str
    node_names: tuple[str, ...]
    node_types: tuple[str, ...]
    link_names: tuple[str, ...]
    node_parent: np.ndarray
    node_q_index: np.ndarray
    node_origin: np.ndarray
    node_axis: np.ndarray
    link_mass: np.ndarray
    link_com: np.ndarray
    link_inertia: np.ndarray
    joint_names: tuple[str, ...]
    joint_types: tuple[str, ...]
    lower: np.ndarray
    upper: np.ndarray
    max_velocity: np.ndarray
    max_acceleration: np.ndarray
    max_jerk: np.ndarray
    max_effort: np.ndarray
    groups: Mapping[str, tuple[str, ...]]
    pads: Mapping[str, PadSpec]
    coupled_pairs: tuple[CoupledPair, ...]
    configurations: Mapping[str, np.ndarray]
    comfort: str

    def __post_init__(self):
        n_nodes, n_dof = len(self.node_names), len(self.joint_names)
        shapes = {
            "node_parent": (self.node_parent, (n_nodes,)),
            "node_q_index": (self.node_q_index, (n_nodes,)),
            "node_origin": (self.node_origin, (n_nodes, 4, 4)),
            "node_axis": (self.node_axis, (n_nodes, 3)),
            "link_mass": (self.link_mass, (n_nodes,)),
            "link_com": (self.link_com, (n_nodes, 3)),
            "link_inertia": (self.link_inertia, (n_nodes, 3, 3)),
            "lower": (self.lower, (n_dof,)),
            "upper": (self.upper, (n_dof,)),
            "max_velocity": (self.max_velocity, (n_dof,)),
            "max_acceleration": (self.max_acceleration, (n_dof,)),
            "max_jerk": (self.max_jerk, (n_dof,)),
            "max_effort": (self.max_effort, (n_dof,)),
        }
        for field, (arr, shape) in shapes.items():
            if arr.shape != shape:
                raise InputError(f"RobotModel.{field}", arr.shape, f"expected shape {shape}")
        for i, parent in enumerate(self.node_parent):
            if not -1 <= parent < i:
                raise InputError("RobotModel.node_parent", int(parent), f"node {i} needs a parent in [-1, {i})")
        bad = np.flatnonzero(~(self.lower < self.upper))
        if bad.size:
            j = int(bad[0])
            raise InputError(f"{self.joint_names[j]}.limit", (self.lower[j], self.upper[j]), "need lower < upper")
        for field in ("max_velocity", "max_acceleration", "max_jerk", "max_effort"):
            arr = getattr(self, field)
            if np.any(~(arr > 0)):
                j = int(np.flatnonzero(~(arr > 0))[0])
                raise InputError(f"{self.joint_names[j]}.{field}", float(arr[j]), "must be > 0")
        grouped = [j for g in GROUPS for j in self.groups.get(g, ())]
        if sorted(grouped) != sorted(self.joint_names) or set(self.groups) != set(GROUPS):
            raise InputError("groups", dict(self.groups), f"groups {GROUPS} must partition the actuated joints {self.joint_names}")
        if set(self.pads) != set(SIDES):
            raise InputError("pads", dict(self.pads), f"expected one pad per side {SIDES}")
        if self.comfort not in self.configurations:
            raise InputError("comfort", self.comfort, f"expected one of {tuple(self.configurations)}")

    # -- small helpers -------------------------------------------------------------------------
    @property
    def n_dof(self) -> int:
        """Number of actuated joints (length of ``q``)."""
        return len(self.joint_names)

    @property
    def frame_names(self) -> tuple[str, ...]:
        """All frames (link names), root link first."""
        return (self.root_link, *self.link_names)

    def joint_index(self, name: str) -> int:
        """Index of joint ``name`` in ``q``; raises InputError for an unknown name."""
        try:
            return self.joint_names.index(name)
        except ValueError:
            raise InputError("joint", name, f"expected one of {self.joint_names}") from None

    def frame_node(self, frame: str) -> int:
        """Node whose child link is ``frame`` (``-1`` for the root link)."""
        if frame == self.root_link:
            return -1
        try:
            return self.link_names.index(frame)
        except ValueError:
            raise InputError("frame", frame, f"expected one of {self.frame_names}") from None

    @property
    def base_frame(self) -> str:
        """The robot frame: child link of the last base joint (the root link if there is none)."""
        nodes = [i for i, j in enumerate(self.node_q_index) if j >= 0 and self.joint_names[j] in self.groups["base"]]
        return self.link_names[max(nodes)] if nodes else self.root_link

    def group_of(self, joint: str) -> str:
        """Group (``base``, ``torso``, ``left``, ``right``) of an actuated joint."""
        for g in GROUPS:
            if joint in self.groups[g]:
                return g
        raise InputError("joint", joint, f"expected one of {self.joint_names}")

    def short_name(self, name: str, group: str) -> str:
        """``name`` without the prefix its group's joints share (``left_elbow_pitch`` -> ``elbow_pitch``)."""
        names = self.groups[group]
        prefix = os.path.commonprefix(list(names)) if len(names) > 1 else ""
        prefix = prefix[: prefix.rfind("_") + 1]
        return name[len(prefix):] if prefix and name.startswith(prefix) and len(name) > len(prefix) else name

    def joint_label(self, joint: str) -> str:
        """Constraint-name stem of a joint, ``<group>/<short name>`` (e.g. ``left/shoulder_pitch``)."""
        g = self.group_of(joint)
        return f"{g}/{self.short_name(joint, g)}"

    def group_indices(self, group: str) -> np.ndarray:
        """Indices into ``q`` of the joints of ``group`` (``base``, ``torso``, ``left``, ``right``)."""
        if group not in self.groups:
            raise InputError("group", group, f"expected one of {GROUPS}")
        return np.array([self.joint_names.index(j) for j in self.groups[group]], dtype=int)

    def configuration(self, name: str) -> np.ndarray:
        """Named configuration, shape (n_dof,), rad or m (a writable copy)."""
        if name not in self.configurations:
            raise InputError("config", name, f"expected one of {tuple(self.configurations)}")
        return np.array(self.configurations[name], dtype=float)

    def ancestors(self, frame: str) -> np.ndarray:
        """Nodes from the root to the node of ``frame`` (inclusive), in topological order."""
        i = self.frame_node(frame)
        chain = []
        while i >= 0:
            chain.append(i)
            i = int(self.node_parent[i])
        return np.array(chain[::-1], dtype=int)

    def check_q(self, q, field: str = "q") -> np.ndarray:
        """Return ``q`` as a float array of shape (n_dof,) or (n_samples, n_dof), else InputError."""
        a = np.asarray(q, dtype=float)
        if a.ndim not in (1, 2) or a.shape[-1] != self.n_dof:
            raise InputError(field, a.shape, f"expected shape ({self.n_dof},) or (n_samples, {self.n_dof}) for {self.name}")
        if not np.all(np.isfinite(a)):
            raise InputError(field, "non-finite values", "every joint value must be finite")
        return a

    def within_limits(self, q, tol: float = 0.0) -> np.ndarray:
        """Boolean mask, shape (n_dof,), of joints with ``lower - tol <= q <= upper + tol``."""
        q = np.asarray(q, dtype=float)
        return (q >= self.lower - tol) & (q <= self.upper + tol)


# ---------------------------------------------------------------------------------------------
# loading
# ---------------------------------------------------------------------------------------------


def packaged_urdf(name: str = "nursing_robot") -> Path:
    """Path of a URDF shipped with the package (``nursing_robot`` or ``nursing_robot_small``)."""
    if name not in PACKAGED_ROBOTS:
        raise InputError("robot", name, f"expected one of {PACKAGED_ROBOTS}")
    return Path(str(resources.files("transfer_planner") / "data" / "robots" / f"{name}.urdf"))


def limits_path_for(urdf_path) -> Path:
    """Side file of a URDF: ``<dir>/<stem>.limits.yaml``."""
    p = Path(urdf_path)
    return p.with_name(p.stem + ".limits.yaml")


@dataclasses.dataclass(frozen=True, slots=True)
class _UrdfLimit:
    lower: float | None
    upper: float | None
    velocity: float | None
    effort: float | None


@dataclasses.dataclass(frozen=True, slots=True)
class _UrdfJoint:
    name: str
    type: str | None
    parent: str
    child: str
    origin: np.ndarray | None  # (4, 4) T_parent_joint, None when the URDF gives no <origin>
    axis: np.ndarray  # (3,) as written (URDF default 1 0 0)
    limit: _UrdfLimit | None
    mimic: str | None  # the joint a <mimic> follows


@dataclasses.dataclass(frozen=True, slots=True)
class _UrdfInertial:
    mass: float
    origin: np.ndarray | None  # (4, 4) T_link_com
    inertia: np.ndarray  # (3, 3) about the centre of mass, inertial-frame axes, kg.m^2


@dataclasses.dataclass(frozen=True, slots=True)
class _UrdfCylinder:
    origin: np.ndarray | None  # (4, 4) T_link_cylinder
    radius: float
    length: float


@dataclasses.dataclass(frozen=True, slots=True)
class _UrdfLink:
    name: str
    inertial: _UrdfInertial | None
    collision_cylinders: tuple[_UrdfCylinder, ...]


@dataclasses.dataclass(frozen=True, slots=True)
class _UrdfRobot:
    name: str
    links: tuple[_UrdfLink, ...]
    joints: tuple[_UrdfJoint, ...]


def _parse_urdf(path: Path) -> _UrdfRobot:
    """Read the elements of a URDF the model uses (URDF 1.0 defaults), with ``xml.etree``.

    Only what :func:`load_robot` needs is read: links (inertial, collision cylinders), joints
    (type, parent, child, origin, axis, limit, mimic); visuals, materials and meshes are ignored,
    so no mesh or scene-graph library is imported.
    """
    try:
        root = ElementTree.parse(path).getroot()
    except ElementTree.ParseError as exc:
        raise InputError("urdf", str(path), f"is not valid XML: {str(exc).splitlines()[0]}") from None
    if root.tag != "robot":
        raise InputError("urdf", str(path), f"not a readable URDF (root element <{root.tag}>, expected <robot>)")
    return _UrdfRobot(name=_attribute(root, "name", "robot", path),
                      links=tuple(_parse_link(e, path) for e in root.findall("link")),
                      joints=tuple(_parse_joint(e, path) for e in root.findall("joint")))


def _attribute(element, key: str, where: str, path: Path) -> str:
    value = element.get(key)
    if value is None:
        raise InputError(f"{where}.{key}", None, f"missing in {path.name}: not a readable URDF")
    return value


def _number(text: str | None, field: str, default: float | None = None) -> float | None:
    if text is None:
        return default
    try:
        return float(text)
    except ValueError:
        raise InputError(field, text, "expected a number") from None


def _numbers(text: str, field: str, n: int) -> np.ndarray:
    parts = text.split()
    try:
        values = np.array([float(v) for v in parts])
    except ValueError:
        raise InputError(field, text, f"expected {n} numbers") from None
    if values.shape != (n,):
        raise InputError(field, text, f"expected {n} numbers")
    return values


def _rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF fixed-axis roll-pitch-yaw, ``R = Rz(yaw) Ry(pitch) Rx(roll)``, shape (3, 3)."""
    si, sj, sk = np.sin(roll), np.sin(pitch), np.sin(yaw)
    ci, cj, ck = np.cos(roll), np.cos(pitch), np.cos(yaw)
    cc, cs, sc, ss = ci * ck, ci * sk, si * ck, si * sk
    return np.array([[cj * ck, sj * sc - cs, sj * cc + ss],
                     [cj * sk, sj * ss + cc, sj * cs - sc],
                     [-sj, cj * si, cj * ci]])


def _parse_origin(element, where: str) -> np.ndarray | None:
    """``<origin xyz rpy>`` as a (4, 4) transform (None without the element)."""
    if element is None:
        return None
    T = np.eye(4)
    T[:3, :3] = _rpy_matrix(*_numbers(element.get("rpy", "0 0 0"), f"{where}.origin.rpy", 3))
    T[:3, 3] = _numbers(element.get("xyz", "0 0 0"), f"{where}.origin.xyz", 3)
    return T


def _parse_link(element, path: Path) -> _UrdfLink:
    name = _attribute(element, "name", "link", path)
    inertial = None
    e = element.find("inertial")
    if e is not None:
        m, i = e.find("mass"), e.find("inertia")
        if m is None or i is None:
            raise InputError(f"{name}.inertial", "no <mass>" if m is None else "no <inertia>",
                             f"an <inertial> needs <mass> and <inertia> in {path.name}")
        mass = _number(m.get("value"), f"{name}.inertial.mass", 0.0)
        inertia = np.empty((3, 3))
        for (r, c), key in np.ndenumerate(np.array([["ixx", "ixy", "ixz"], ["ixy", "iyy", "iyz"], ["ixz", "iyz", "izz"]])):
            inertia[r, c] = _number(i.get(key), f"{name}.inertial.inertia.{key}", 1.0 if r == c else 0.0)
        inertial = _UrdfInertial(mass=mass, origin=_parse_origin(e.find("origin"), f"{name}.inertial"), inertia=inertia)
    cylinders = []
    for c in element.findall("collision"):
        cylinder = c.find("geometry/cylinder")
        if cylinder is not None:
            cylinders.append(_UrdfCylinder(
                origin=_parse_origin(c.find("origin"), f"{name}.collision"),
                radius=_number(_attribute(cylinder, "radius", f"{name}.collision.cylinder", path), f"{name}.collision.cylinder.radius"),
                length=_number(_attribute(cylinder, "length", f"{name}.collision.cylinder", path), f"{name}.collision.cylinder.length")))
    return _UrdfLink(name=name, inertial=inertial, collision_cylinders=tuple(cylinders))


def _parse_joint(element, path: Path) -> _UrdfJoint:
    name = _attribute(element, "name", "joint", path)
    ends = {}
    for end in ("parent", "child"):
        e = element.find(end)
        if e is None:
            raise InputError(f"{name}.{end}", None, f"missing in {path.name}: every joint names its parent and child link")
        ends[end] = _attribute(e, "link", f"{name}.{end}", path)
    axis = element.find("axis")
    limit = element.find("limit")
    mimic = element.find("mimic")
    return _UrdfJoint(
        name=name, type=element.get("type"), parent=ends["parent"], child=ends["child"],
        origin=_parse_origin(element.find("origin"), name),
        axis=_numbers(axis.get("xyz", "1 0 0") if axis is not None else "1 0 0", f"{name}.axis", 3),
        limit=None if limit is None else _UrdfLimit(**{k: _number(limit.get(k), f"{name}.limit.{k}")
                                                       for k in ("lower", "upper", "velocity", "effort")}),
        mimic=None if mimic is None else (mimic.get("joint") or "?"))


def _topological_nodes(robot, path: Path):
    links = {link.name: link for link in robot.links}
    children: dict[str, list] = {}
    child_links = set()
    for joint in robot.joints:
        if joint.type not in JOINT_TYPES:
            raise InputError(f"{joint.name}.type", joint.type, f"supported joint types are {JOINT_TYPES}")
        if joint.mimic is not None:
            raise InputError(f"{joint.name}.mimic", joint.mimic, "mimic joints are not supported")
        children.setdefault(joint.parent, []).append(joint)
        child_links.add(joint.child)
    roots = [name for name in links if name not in child_links]
    if len(roots) != 1:
        raise InputError("urdf", str(path), f"expected exactly one root link, found {roots}")
    order, parents = [], []

    def visit(link_name: str, parent_node: int):
        for joint in children.get(link_name, []):
            order.append(joint)
            parents.append(parent_node)
            visit(joint.child, len(order) - 1)

    visit(roots[0], -1)
    return roots[0], links, order, parents


def _pad_spec(side: str, frame: str, link, path: Path) -> PadSpec:
    cyl = link.collision_cylinders
    if len(cyl) != 1:
        raise InputError(f"pads.{side}", frame, f"pad link needs exactly one collision cylinder in {path.name}")
    origin = np.eye(4) if cyl[0].origin is None else np.asarray(cyl[0].origin, dtype=float)
    axis = origin[:3, :3] @ np.array([0.0, 0.0, 1.0])  # URDF cylinders lie along their local z
    if abs(abs(axis[0]) - 1.0) > 1e-3 or np.linalg.norm(origin[:3, 3]) > 1e-9:
        raise InputError(f"pads.{side}", frame, "pad cylinder must be centred on the frame and lie along its +x axis")
    return PadSpec(side=side, frame=frame, radius_m=float(cyl[0].radius), length_m=float(cyl[0].length))


class _Strict(pydantic.BaseModel):
    model_config = pydantic.ConfigDict(extra="forbid", strict=True, frozen=True)


class _JointLimitsSpec(_Strict):
    max_acceleration: float
    max_jerk: float


class _CoupledPairSpec(_Strict):
    joints: list[str]
    motor_torque_Nm: float


class _GroupsSpec(_Strict):
    base: list[str] = []
    torso: list[str] = []
    left: list[str] = []
    right: list[str] = []


class _PadsSpec(_Strict):
    left: str
    right: str


class _SideFile(_Strict):
    """Schema of ``<urdf stem>.limits.yaml`` (types and keys; values are checked by the model)."""

    robot: str | None = None
    joints: dict[str, _JointLimitsSpec] | None = None
    coupled_pairs: dict[str, _CoupledPairSpec] | None = None
    groups: _GroupsSpec | None = None
    pads: _PadsSpec | None = None
    configurations: dict[str, dict[str, float] | None] | None = None
    comfort: str | None = None


def _read_side_file(path: Path) -> _SideFile:
    if not path.is_file():
        raise InputError("limits", str(path), "side file <urdf stem>.limits.yaml not found next to the URDF")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise InputError("limits", str(path), f"not valid YAML ({str(exc).splitlines()[0]})") from None
    except RecursionError:  # the YAML composer recurses once per level
        raise InputError("limits", str(path), "nested too deeply; not a limits side file") from None
    if not isinstance(data, dict):
        raise InputError("limits", str(path), "expected a mapping at the top level")
    try:
        return _SideFile.model_validate(data)
    except pydantic.ValidationError as exc:
        err = exc.errors()[0]
        # union members add their type name to the location (e.g. ``dict[str,...]``): drop those
        loc = [str(k) for k in err["loc"] if not (isinstance(k, str) and ("[" in k or k in ("none", "function-after")))]
        field = ".".join(["limits", *loc])
        allowed = "unknown key" if err["type"] == "extra_forbidden" else re.sub(r" or instance of \w+", "", err["msg"])
        raise InputError(field, err.get("input"), f"{allowed} in {path.name} (see data/robots/README.md)") from None


def load_robot(urdf_path=None, limits_path=None) -> RobotModel:
    """Parse a URDF and its side file into a :class:`RobotModel` (done once; the model is frozen).

    Parameters
    ----------
    urdf_path : str or Path, optional
        URDF file, or the name of a packaged robot (``"nursing_robot"``, ``"nursing_robot_small"``).
        Default: the packaged ``nursing_robot``.
    limits_path : str or Path, optional
        Side file; default ``<urdf stem>.limits.yaml`` next to the URDF.

    Returns
    -------
    RobotModel

    Raises
    ------
    InputError
        Missing or malformed file (not XML, side-file section of the wrong type or with unknown
        keys), unsupported joint type, invalid inertia or limits, coupled-pair URDF effort other
        than 2 x motor_torque_Nm.
    """
    if urdf_path is None:
        urdf_path = packaged_urdf("nursing_robot")
    elif str(urdf_path) in PACKAGED_ROBOTS:
        urdf_path = packaged_urdf(str(urdf_path))
    path = Path(urdf_path)
    if not path.is_file():
        raise InputError("urdf", str(urdf_path), "file not found")
    robot = _parse_urdf(path)
    root, links, order, parents = _topological_nodes(robot, path)
    side = _read_side_file(Path(limits_path) if limits_path is not None else limits_path_for(path))
    if side.robot is not None and side.robot != robot.name:
        raise InputError("limits.robot", side.robot, f"side file is for another robot; the URDF is {robot.name!r}")

    n_nodes = len(order)
    origin = np.zeros((n_nodes, 4, 4))
    axis = np.zeros((n_nodes, 3))
    mass = np.zeros(n_nodes)
    com = np.zeros((n_nodes, 3))
    inertia = np.zeros((n_nodes, 3, 3))
    q_index = -np.ones(n_nodes, dtype=int)
    joint_names, joint_types, lim = [], [], []
    for i, joint in enumerate(order):
        origin[i] = np.eye(4) if joint.origin is None else np.asarray(joint.origin, dtype=float)
        a = np.array([1.0, 0.0, 0.0]) if joint.axis is None else np.asarray(joint.axis, dtype=float)
        if joint.type != "fixed":
            norm = np.linalg.norm(a)
            if not norm > 0:
                raise InputError(f"{joint.name}.axis", a.tolist(), "axis must be non-zero")
            a = a / norm
            if joint.limit is None or joint.limit.lower is None or joint.limit.upper is None:
                raise InputError(f"{joint.name}.limit", None, "actuated joints need lower, upper, velocity, effort")
            q_index[i] = len(joint_names)
            joint_names.append(joint.name)
            joint_types.append(joint.type)
            lim.append((joint.limit.lower, joint.limit.upper, joint.limit.velocity, joint.limit.effort))
        axis[i] = a
        link = links[joint.child]
        if link.inertial is not None:
            m = float(link.inertial.mass)
            T = np.eye(4) if link.inertial.origin is None else np.asarray(link.inertial.origin, dtype=float)
            I = np.asarray(link.inertial.inertia, dtype=float)
            I_link = T[:3, :3] @ I @ T[:3, :3].T
            _check_inertia(joint.child, m, I_link)
            mass[i], com[i], inertia[i] = m, T[:3, 3], I_link
    lim = np.array(lim, dtype=float).reshape(-1, 4)
    n_dof = len(joint_names)

    acc = np.full(n_dof, np.inf)
    jerk = np.full(n_dof, np.inf)
    for name, spec in (side.joints or {}).items():
        if name not in joint_names:
            raise InputError("limits.joints", name, f"unknown joint; expected one of {tuple(joint_names)}")
        j = joint_names.index(name)
        acc[j] = spec.max_acceleration
        jerk[j] = spec.max_jerk
    missing = [joint_names[j] for j in range(n_dof) if not np.isfinite(acc[j])]
    if missing:
        logger.warning("%s: no acceleration/jerk limits for %s (treated as unlimited)", path.name, missing)

    pairs = []
    for pname, spec in (side.coupled_pairs or {}).items():
        pair = CoupledPair(name=pname, joints=tuple(spec.joints), motor_torque_Nm=spec.motor_torque_Nm)
        for j in pair.joints:
            if j not in joint_names:
                raise InputError(f"coupled_pairs.{pname}", j, "unknown joint")
            effort, expected = lim[joint_names.index(j), 3], 2.0 * pair.motor_torque_Nm
            if not abs(effort - expected) <= 1e-9 * expected:
                raise InputError(f"{j}.limit.effort", float(effort),
                                 f"coupled pair {pname} needs the URDF effort = 2 x motor_torque_Nm = {expected:g}")
        pairs.append(pair)

    groups = {g: tuple(getattr(side.groups, g) if side.groups is not None else ()) for g in GROUPS}
    pads = {}
    for s, frame in (dict(side.pads) if side.pads is not None else {}).items():
        if frame not in links:
            raise InputError(f"pads.{s}", frame, "no such link in the URDF")
        pads[s] = _pad_spec(s, frame, links[frame], path)

    configs = {}
    for cname, values in (side.configurations or {"home": {}}).items():
        qc = np.zeros(n_dof)
        for jn, v in (values or {}).items():
            if jn not in joint_names:
                raise InputError(f"configurations.{cname}", jn, "unknown joint")
            qc[joint_names.index(jn)] = v
        inside = (qc >= lim[:, 0]) & (qc <= lim[:, 1])
        if not inside.all():
            j = int(np.flatnonzero(~inside)[0])
            raise InputError(f"configurations.{cname}.{joint_names[j]}", qc[j], f"outside [{lim[j, 0]:g}, {lim[j, 1]:g}]")
        configs[cname] = _frozen_array(qc)

    return RobotModel(
        name=robot.name,
        urdf_path=str(path),
        root_link=root,
        node_names=tuple(j.name for j in order),
        node_types=tuple(j.type for j in order),
        link_names=tuple(j.child for j in order),
        node_parent=_frozen_array(parents, int),
        node_q_index=_frozen_array(q_index, int),
        node_origin=_frozen_array(origin),
        node_axis=_frozen_array(axis),
        link_mass=_frozen_array(mass),
        link_com=_frozen_array(com),
        link_inertia=_frozen_array(inertia),
        joint_names=tuple(joint_names),
        joint_types=tuple(joint_types),
        lower=_frozen_array(lim[:, 0]),
        upper=_frozen_array(lim[:, 1]),
        max_velocity=_frozen_array(lim[:, 2]),
        max_acceleration=_frozen_array(acc),
        max_jerk=_frozen_array(jerk),
        max_effort=_frozen_array(lim[:, 3]),
        groups=types.MappingProxyType(groups),
        pads=types.MappingProxyType(pads),
        coupled_pairs=tuple(pairs),
        configurations=types.MappingProxyType(configs),
        comfort=side.comfort if side.comfort is not None else "home",
    )


def _check_inertia(link: str, mass: float, I: np.ndarray) -> None:
    """Physical validity: m > 0, I symmetric positive definite, principal moments obey the triangle inequality."""
    if not (math.isfinite(mass) and mass > 0):
        raise InputError(f"{link}.inertial.mass", mass, "must be > 0 kg")
    if not np.allclose(I, I.T, atol=1e-12):
        raise InputError(f"{link}.inertial.inertia", I.tolist(), "must be symmetric")
    ev = np.linalg.eigvalsh(I)
    if ev[0] <= 0:
        raise InputError(f"{link}.inertial.inertia", ev.tolist(), "principal moments must be > 0 kg.m^2")
    if ev[2] > ev[0] + ev[1] + 1e-12 * ev[2]:
        raise InputError(f"{link}.inertial.inertia", ev.tolist(), "principal moments violate the triangle inequality")
