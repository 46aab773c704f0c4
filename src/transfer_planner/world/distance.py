"""Exact signed distances between the robot, the person and the world at one configuration (coal).

``clearances(robot_q, person_shapes, world_shapes, pairs, robot=...)`` places the robot's URDF
collision shapes at ``robot_q``, the person's and the world's ``Shape``s where they are, and asks
coal (through pinocchio's ``GeometryModel``) for every pair's signed distance: positive = clearance,
negative = penetration depth (EPA's translational depth), with the witness points. Declared contacts
are reported apart. For many samples use :mod:`transfer_planner.world.clearance`, which builds the
scene once.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from transfer_planner.errors import InputError
from transfer_planner.world.collision import (
    PAIR_SEPARATOR,
    CollisionScene,
    ShapePair,
    as_declared,
    as_pairs,
    build_collision_scene,
)
from transfer_planner.world.shapes import Shape


def _frozen3(x) -> np.ndarray:
    a = np.array(x, dtype=float).reshape(3)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, slots=True, eq=False)
class PairClearance:
    """One pair's signed distance.

    Attributes
    ----------
    pair : ShapePair
    distance_m : float
        Signed distance, m: > 0 clearance, < 0 penetration (its magnitude is the depth).
    point_a_m, point_b_m : ndarray, shape (3,)
        Witness points on ``pair.a`` and ``pair.b``, world frame, m (the deepest points when penetrating).
    declared : bool
        The pair is a declared contact (reported apart).
    """

    pair: ShapePair
    distance_m: float
    point_a_m: np.ndarray
    point_b_m: np.ndarray
    declared: bool = False

    @property
    def name(self) -> str:
        return self.pair.name

    @property
    def penetration_m(self) -> float:
        """Penetration depth, m (0 when apart)."""
        return max(0.0, -self.distance_m)


@dataclass(frozen=True, slots=True, eq=False)
class ClearanceReport:
    """Every checked pair at one configuration.

    Attributes
    ----------
    pairs : tuple of PairClearance
        The pairs that must stay apart, in the order given.
    declared : tuple of PairClearance
        The declared contacts (may touch), in the order given.
    """

    pairs: tuple[PairClearance, ...]
    declared: tuple[PairClearance, ...]

    def __getitem__(self, name: str) -> PairClearance:
        for p in (*self.pairs, *self.declared):
            if p.name == name or p.pair.matches(ShapePair(*name.split(PAIR_SEPARATOR))):
                return p
        raise KeyError(name)

    @property
    def closest(self) -> PairClearance | None:
        """The undeclared pair with the smallest signed distance (None when there is no pair)."""
        return min(self.pairs, key=lambda p: p.distance_m, default=None)

    @property
    def min_distance_m(self) -> float:
        """Smallest signed distance of the undeclared pairs, m (``inf`` when there is none)."""
        return min((p.distance_m for p in self.pairs), default=math.inf)

    def below(self, margin_m: float) -> tuple[PairClearance, ...]:
        """Undeclared pairs closer than ``margin_m`` (m), closest first."""
        return tuple(sorted((p for p in self.pairs if p.distance_m < margin_m), key=lambda p: p.distance_m))


def scene_report(scene: CollisionScene, declared_mask: np.ndarray | None = None) -> ClearanceReport:
    """The report of a scene at its current placements (``declared_mask``: (n_pairs,) bool)."""
    mask = np.zeros(len(scene.pairs), bool) if declared_mask is None else np.asarray(declared_mask, bool)
    scene.distances()
    out = []
    for k, p in enumerate(scene.pairs):
        d, pa, pb = scene.witness(k)
        out.append(PairClearance(p, d, _frozen3(pa), _frozen3(pb), bool(mask[k])))
    return ClearanceReport(pairs=tuple(c for c in out if not c.declared), declared=tuple(c for c in out if c.declared))


def declared_mask(pairs: Sequence[ShapePair], declared, t_s) -> np.ndarray:
    """(n_samples, n_pairs) bool: pair ``k`` is a declared contact at time ``t_s[i]``."""
    t = np.atleast_1d(np.asarray(t_s, dtype=float))
    mask = np.zeros((t.size, len(pairs)), bool)
    column = {}
    for k, p in enumerate(pairs):
        column.setdefault(frozenset((p.a, p.b)), k)
    for d in as_declared(declared):
        k = column.get(frozenset((d.pair.a, d.pair.b)))
        if k is None:
            raise InputError("declared", d.pair.name, "is not one of the checked pairs")
        mask[:, k] |= d.active(t)
    return mask


def clearances(robot_q, person_shapes: Sequence[Shape], world_shapes: Sequence[Shape], pairs, *, robot,
               declared=(), t_s: float = 0.0) -> ClearanceReport:
    """Signed distances of ``pairs`` with the robot at ``robot_q``.

    Parameters
    ----------
    robot_q : array_like, shape (n_dof,)
        Robot configuration, our joint order (``robot.joint_names``), rad or m.
    person_shapes, world_shapes : sequence of Shape
        The person's and the world's shapes, world frame.
    pairs : iterable of ShapePair or (a, b)
        Shape names; robot shapes are ``robot.<link>`` (``collision.standard_pairs`` lists the usual ones).
    robot : RobotModel
    declared : iterable of DeclaredContact or (a, b)
        Intended contacts, reported in ``ClearanceReport.declared`` when active at ``t_s``.
    t_s : float
        The time at which the declared windows are evaluated, s.

    Returns
    -------
    ClearanceReport
    """
    pairs = as_pairs(pairs)
    scene = build_collision_scene(robot, person_shapes, world_shapes, pairs)
    scene.update(robot_q, person_shapes)
    return scene_report(scene, declared_mask(pairs, declared, [t_s])[0])
