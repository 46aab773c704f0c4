"""Primitive collision shapes placed in the world frame.

One vocabulary for every volume the package knows: the person's links, the bed, mattress and
chair, and the robot's links. Shapes are frozen, in SI units (m), and carry their pose as a
rotation matrix and a translation in the robot's world frame (``x`` forward, ``y`` left, ``z``
up, origin on the floor under the robot base's start pose). Each primitive's local axis
conventions follow coal (hpp-fcl): capsules and cylinders along the local ``z`` axis, centred on
their origin; boxes centred on their origin with half extents along the local axes.

Distances and collision checks on these shapes are in :mod:`transfer_planner.world.distance`
(coal, exact) and :mod:`transfer_planner.world.smooth` (CasADi, differentiable).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


def _rotation(value) -> np.ndarray:
    r = np.asarray(value, dtype=float).reshape(3, 3)
    if not np.allclose(r @ r.T, np.eye(3), atol=1e-9) or np.linalg.det(r) < 0:
        raise ValueError("rotation must be a proper orthonormal 3x3 matrix")
    r = r.copy()
    r.setflags(write=False)
    return r


def _vector3(value) -> np.ndarray:
    v = np.asarray(value, dtype=float).reshape(3).copy()
    if not np.all(np.isfinite(v)):
        raise ValueError("translation must be finite")
    v.setflags(write=False)
    return v


@dataclass(frozen=True, slots=True)
class Pose:
    """Rigid placement: ``p_world = rotation @ p_local + translation_m``."""

    rotation: np.ndarray = field(default_factory=lambda: np.eye(3))
    translation_m: np.ndarray = field(default_factory=lambda: np.zeros(3))

    def __post_init__(self):
        object.__setattr__(self, "rotation", _rotation(self.rotation))
        object.__setattr__(self, "translation_m", _vector3(self.translation_m))

    def compose(self, other: "Pose") -> "Pose":
        """``self ∘ other``: ``other`` expressed in the frame that ``self`` places."""
        return Pose(self.rotation @ other.rotation, self.rotation @ other.translation_m + self.translation_m)

    def apply(self, points_m: np.ndarray) -> np.ndarray:
        """Map local points ``(..., 3)`` to the world frame."""
        return np.asarray(points_m, dtype=float) @ self.rotation.T + self.translation_m


def pose_from_axis(start_m, end_m) -> Pose:
    """Pose whose local ``z`` runs from ``start_m`` to ``end_m`` (centred between them)."""
    a, b = _vector3(start_m), _vector3(end_m)
    z = b - a
    n = float(np.linalg.norm(z))
    if n <= 0.0:
        raise ValueError("axis end points coincide")
    z = z / n
    helper = np.array([1.0, 0.0, 0.0]) if abs(z[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    return Pose(np.column_stack([x, y, z]), 0.5 * (a + b))


def _positive(name: str, value: float) -> float:
    v = float(value)
    if not (np.isfinite(v) and v > 0.0):
        raise ValueError(f"{name} must be a positive finite length, got {value!r}")
    return v


@dataclass(frozen=True, slots=True)
class Sphere:
    radius_m: float

    def __post_init__(self):
        object.__setattr__(self, "radius_m", _positive("radius_m", self.radius_m))


@dataclass(frozen=True, slots=True)
class _AlongZ:
    """A round primitive along local ``z``: ``radius_m`` and ``half_length_m`` (positive, m)."""

    radius_m: float
    half_length_m: float

    def __post_init__(self):
        object.__setattr__(self, "radius_m", _positive("radius_m", self.radius_m))
        object.__setattr__(self, "half_length_m", _positive("half_length_m", self.half_length_m))


@dataclass(frozen=True, slots=True)
class Capsule(_AlongZ):
    """Segment of length ``2·half_length_m`` along local ``z``, swept by a sphere of ``radius_m``."""


@dataclass(frozen=True, slots=True)
class Cylinder(_AlongZ):
    """Flat-ended cylinder along local ``z``, length ``2·half_length_m``."""


@dataclass(frozen=True, slots=True)
class Box:
    """Box centred on its origin with half extents along local ``x, y, z``."""

    half_extents_m: tuple[float, float, float]

    def __post_init__(self):
        h = tuple(_positive("half_extents_m", v) for v in self.half_extents_m)
        if len(h) != 3:
            raise ValueError("half_extents_m needs three values")
        object.__setattr__(self, "half_extents_m", h)


Geometry = Sphere | Capsule | Cylinder | Box


@dataclass(frozen=True, slots=True)
class Shape:
    """A named primitive placed in the world frame.

    ``name``: unique, dotted by owner (``person.thigh``, ``bed.frame``, ``robot.right_upper_arm_link``);
    collision pairs and reports use it.
    """

    name: str
    geometry: Geometry
    pose: Pose = field(default_factory=Pose)

    def moved(self, pose: Pose) -> "Shape":
        """The same shape placed by ``pose ∘ self.pose``."""
        return Shape(self.name, self.geometry, pose.compose(self.pose))
