"""Closures of the missing thirteenth equation: what fixes the hip moment.

The twelve D'Alembert equations leave the loads free along one direction,
``loads = A + B · M_h`` (``mechanics.affine_in_hip_moment``). A closure picks ``M_h``. Every closure
implements ``hip_moment(model, query, affine) -> M_h`` and works on numpy batches; closures that
can also run on CasADi symbols say so. ``solve_loads`` applies a closure.

Shipped here: ``GivenHipMoment`` (a known hip moment) and ``FrictionRatio`` (the older baseline
that assumes a fixed ratio ``f / N`` at one contact). The reference recruitment model
(``transfer_planner.datagen``) and the surrogate (``transfer_planner.surrogate``) implement the
same protocol.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Protocol

from transfer_planner.errors import InputError
from transfer_planner.human.mechanics import AffineLoads, Loads, affine_in_hip_moment
from transfer_planner.human.model import HumanModel


@dataclass(frozen=True, slots=True)
class LoadQuery:
    """Everything a closure may need besides the model and the affine loads.

    Attributes
    ----------
    q, qd, qdd : array_like, shape (..., 6), or CasADi 6×1
        Generalized coordinates, rates and accelerations (SI).
    d_b, d_t : float or array_like, shape (...)
        Back and thigh contact distances from the hip, m.
    mu : float or array_like, shape (...), optional
        Friction coefficient at both contacts (closures that model friction need it).
    """

    q: Any
    qd: Any
    qdd: Any
    d_b: Any
    d_t: Any
    mu: Any = None


class HipMomentClosure(Protocol):
    """Anything that fixes the hip moment (N·m, flexion sense) of a load query."""

    def hip_moment(self, model: HumanModel, query: LoadQuery, affine: AffineLoads) -> Any: ...


@dataclass(frozen=True, slots=True)
class GivenHipMoment:
    """A known hip moment, N·m (flexion sense); scalar or broadcastable to the batch. CasADi-safe."""

    M_h_Nm: Any

    def hip_moment(self, model: HumanModel, query: LoadQuery, affine: AffineLoads) -> Any:
        return self.M_h_Nm


@dataclass(frozen=True, slots=True)
class FrictionRatio:
    """Older baseline: the friction force is a fixed fraction of the normal force at one contact.

    ``f_c = ratio · N_c`` at ``contact`` (``"back"`` or ``"thigh"``) is one linear equation in
    ``M_h``, solved exactly. CasADi-safe.

    Parameters
    ----------
    ratio : float
        ``f / N`` (dimensionless, signed along the link direction ``u``).
    contact : str
        Contact where the ratio is imposed.
    """

    ratio: float
    contact: str = "back"

    def __post_init__(self) -> None:
        if self.contact not in ("back", "thigh"):
            raise InputError("closure.contact", self.contact, "allowed values are back, thigh")

    def hip_moment(self, model: HumanModel, query: LoadQuery, affine: AffineLoads) -> Any:
        N, f = f"N_{self.contact}", f"f_{self.contact}"
        a, b = affine.offset, affine.slope
        residual_offset = getattr(a, f) - self.ratio * getattr(a, N)
        residual_slope = getattr(b, f) - self.ratio * getattr(b, N)
        return -residual_offset / residual_slope


def solve_loads(model: HumanModel, query: LoadQuery, closure: HipMomentClosure) -> Loads:
    """Loads with the hip moment chosen by ``closure``.

    Parameters
    ----------
    model : HumanModel
    query : LoadQuery
        State and contacts (numpy batch or CasADi symbols, as the closure allows).
    closure : HipMomentClosure

    Returns
    -------
    Loads
    """
    affine = affine_in_hip_moment(model, query.q, query.qd, query.qdd, query.d_b, query.d_t)
    return affine.at(closure.hip_moment(model, query, affine))
