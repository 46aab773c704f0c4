"""Reference musculoskeletal recruitment model: the hip moment a person "chooses".

Stands in for AnyBody (proprietary) as the generator of the surrogate's training labels. The
twelve D'Alembert equations leave every load affine in the hip moment ``M_h``
(``mechanics.affine_in_hip_moment``); this module fixes ``M_h`` by the AnyBody-style polynomial
recruitment criterion over the hip muscles and the two skin contacts treated as recruited
actuators.

Model (all quantities per sample, SI; angles of the passive model in degrees)
------------------------------------------------------------------------------
* Hip muscles: ``M_active = M_h - M_passive(theta_h, theta_k)``; strength ``S_flex`` for
  ``M_active > 0`` (flexion) and ``S_ext`` for ``M_active < 0`` (extension).
* Contacts (back, thigh): push-only actuators with the friction pyramid. In the sagittal plane
  the pyramid has two edges, ``F = λ1 (-n + μ u) + λ2 (-n - μ u)`` with ``λ ≥ 0``, so
  ``N = λ1 + λ2`` and ``f = μ (λ1 - λ2)``, i.e. ``λ1,2 = (N ± f/μ) / 2``. In 2-D this
  "linearised" pyramid *is* the friction cone ``|f| ≤ μ N``, exactly.
* Criterion ``G(M_h) = (|M_active| / S(sign))^p + Σ_contacts Σ_k (λ_k / S_contact)^p``,
  minimised over ``M_h`` subject to ``λ ≥ 0`` at both contacts. Every ``λ_k`` is affine in
  ``M_h``, so the feasible set is an interval ``[lo, hi]`` (possibly unbounded, possibly empty)
  and ``G`` is convex and C¹ on it (``|x|^p`` with ``p > 1`` and ``max(λ, 0)^p``), with a
  monotone derivative. The minimiser is found by bisection on ``G'`` over a bracket, vectorised
  over the batch, until the bracket is narrower than ``RecruitmentConfig.tol_Nm``: the returned
  ``M_h`` is within ``tol_Nm / 2`` of the exact minimiser (a minimiser on an end of the interval
  — a contact at the edge of its friction cone — is returned exactly).
* Activation bound: **not enforced** (AnyBody's polynomial criterion reports overloaded muscles
  rather than failing; enforcing ``|activation| ≤ 1`` would mix "too weak" into "slips"). The
  activation ``M_active / S`` is returned so overloads can be counted or filtered.
* Infeasible samples (no hip moment keeps both contacts inside the pyramid: the person slips
  whatever they do) are **flagged** (``feasible = False``) and keep a defined label: first the
  smallest uniform pyramid violation ``v* = min_M max_k (-λ_k(M))`` (N) is found exactly (vertex
  enumeration of a 1-D piecewise-linear convex function), then ``G`` is minimised over the relaxed
  interval ``{M : λ_k(M) ≥ -v*}`` (usually a single point).

Bilateral lumping: the model's thigh link carries both legs, so its hip moment is the sum of
both hips. Anderson et al. (2007) strengths and Riener & Edrich (1999) passive moments are
per leg; both are multiplied by ``RecruitmentConfig.bilateral_factor`` (2).

Only numpy batches are supported (the label generator is not differentiated); CasADi input
raises ``InputError``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Mapping

import numpy as np

from transfer_planner.conventions import G
from transfer_planner.errors import InputError
from transfer_planner.human.closures import LoadQuery
from transfer_planner.human.mechanics import AffineLoads, Loads, affine_in_hip_moment
from transfer_planner.human.model import AGE_GROUPS, SEXES, HumanModel
from transfer_planner.human.posture import q_to_posture

# ------------------------------------------------------------------------------------------------
# Data (transcribed with sources)
# ------------------------------------------------------------------------------------------------

ANDERSON_2007_HIP_C1: Mapping[tuple[str, str], tuple[float, float]] = MappingProxyType(
    {
        # (sex, age_group): (hip flexion c1, hip extension c1); peak isometric torque = c1·m·g·H
        # (one leg). Anderson, Madigan & Nussbaum 2007, J Biomech 40:3105, Table 3 means, as
        # embedded in rbdl addons/muscle/Millard2016TorqueMuscle.cc (Anderson2007Table3Mean).
        # Age groups: young 18–25 y, middle 55–65 y, senior > 65 y.
        ("male", "young"): (0.113, 0.161),
        ("female", "young"): (0.127, 0.181),
        ("male", "middle"): (0.107, 0.171),
        ("female", "middle"): (0.091, 0.140),
        ("male", "senior"): (0.101, 0.144),
        ("female", "senior"): (0.081, 0.138),
    }
)
"""Anderson et al. (2007) hip strength coefficients ``c1`` (flexion, extension), × m·g·H, per leg."""

RIENER_EDRICH_1999_HIP = (1.4655, -0.0034, -0.0750, 1.3403, -0.0226, 0.0305, 8.072)
"""Riener & Edrich (1999) J Biomech 32:539, passive hip moment coefficients (per leg):
``M = exp(c0 + c1 φK + c2 φH) - exp(c3 + c4 φK + c5 φH) + c6`` (N·m, φ in degrees, flexion
positive for angles and moment). Four independent public implementations agree on the values."""

ANYBODY_CONTACT_NODE_STRENGTH_N = 200.0
"""AnyBody AMMR ``FootPlateConditionalContact.any`` default ``Strength`` per contact node, N."""


def riener_edrich_hip_moment_Nm(theta_h_deg, theta_k_deg):
    """Passive elastic hip moment of one leg, N·m, flexion sense (Riener & Edrich 1999).

    Parameters
    ----------
    theta_h_deg, theta_k_deg : float or array_like
        Hip and knee flexion, degrees (flexion positive; the package's ``theta_h``, ``theta_k``
        use the same sense, so no sign change is needed). Values beyond the measured range of
        the original study are extrapolations.

    Returns
    -------
    ndarray
        ``exp(1.4655 − 0.0034 φK − 0.0750 φH) − exp(1.3403 − 0.0226 φK + 0.0305 φH) + 8.072``.
    """
    h = np.asarray(theta_h_deg, dtype=float)
    k = np.asarray(theta_k_deg, dtype=float)
    c = RIENER_EDRICH_1999_HIP
    return np.exp(c[0] + c[1] * k + c[2] * h) - np.exp(c[3] + c[4] * k + c[5] * h) + c[6]


# ------------------------------------------------------------------------------------------------
# Configuration
# ------------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True, kw_only=True)
class RecruitmentConfig:
    """Parameters of the reference recruitment model (all documented with their source).

    Parameters
    ----------
    power : float
        Exponent ``p`` of the polynomial criterion. 3 = AnyBody's default ``MR_Polynomial``
        (AnyBody tutorial, MuscleRecruitment lesson 4); AnyBody allows up to 5. Must be in (1, 5].
    hip_c1 : mapping (sex, age_group) -> (flexion c1, extension c1)
        Peak isometric hip torque coefficients, strength = ``c1 · m · g · H`` per leg
        (Anderson et al. 2007, Table 3 means; ``ANDERSON_2007_HIP_C1``).
    bilateral_factor : float
        Number of legs lumped into the model's thigh link (2): multiplies both the per-leg
        strength and the per-leg passive moment. Our modelling choice, from the link definition.
    passive_moment : bool
        Subtract the Riener & Edrich (1999) passive hip moment (depends on hip *and* knee
        flexion, degrees) from ``M_h`` to get the active moment (default ``True``).
    contact_node_strength_N : float
        Strength of one contact node, N: 200 N, AnyBody AMMR ``FootPlateConditionalContact``
        default.
    contact_nodes : int
        Nodes per forearm contact: 5 (our choice: a line contact across a ~0.3–0.35 m back or
        thigh pair, AnyBody-like node spacing of ~7 cm). ``contact_strength_N`` = node strength ×
        nodes = 1000 N per pyramid edge, i.e. 2000 N of normal capacity per contact — about 2–4
        body weights, so contacts are "cheap but not free" next to the hip muscles (activations
        of the same order for a lying person).
    tol_Nm : float
        Bisection stops when the bracket of the minimiser is narrower than this, N·m; the result
        is within ``tol_Nm / 2`` of the exact minimiser.
    feasibility_tol_N : float
        A sample is feasible when its minimal pyramid violation ``v*`` is at most this, N.
    """

    power: float = 3.0
    hip_c1: Mapping[tuple[str, str], tuple[float, float]] = field(default_factory=lambda: ANDERSON_2007_HIP_C1)
    bilateral_factor: float = 2.0
    passive_moment: bool = True
    contact_node_strength_N: float = ANYBODY_CONTACT_NODE_STRENGTH_N
    contact_nodes: int = 5
    tol_Nm: float = 1e-9
    feasibility_tol_N: float = 1e-9

    def __post_init__(self) -> None:
        if not (isinstance(self.power, (int, float)) and 1.0 < float(self.power) <= 5.0):
            raise InputError("recruitment.power", self.power, "allowed range is (1, 5] (AnyBody polynomial criterion)")
        for key in ((s, a) for s in SEXES for a in AGE_GROUPS):
            if key not in self.hip_c1:
                raise InputError("recruitment.hip_c1", key, "needs (flexion, extension) c1 for every sex and age group")
            fl, ex = self.hip_c1[key]
            if not (fl > 0 and ex > 0):
                raise InputError("recruitment.hip_c1", key, "c1 values must be > 0")
        for name in ("bilateral_factor", "contact_node_strength_N", "tol_Nm", "feasibility_tol_N"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and np.isfinite(value) and value > 0):
                raise InputError(f"recruitment.{name}", value, "must be a finite number > 0")
        if not (isinstance(self.contact_nodes, int) and self.contact_nodes >= 1):
            raise InputError("recruitment.contact_nodes", self.contact_nodes, "must be an integer >= 1")

    @property
    def contact_strength_N(self) -> float:
        """Strength of one pyramid-edge actuator of one contact, N (node strength × nodes)."""
        return float(self.contact_node_strength_N) * self.contact_nodes

    def hip_strength_Nm(self, model: HumanModel) -> tuple[float, float]:
        """``(S_flex, S_ext)`` of the model's (lumped) hip, N·m: ``bilateral · c1 · m · g · H``."""
        fl, ex = self.hip_c1[(model.sex, model.age_group)]
        scale = self.bilateral_factor * model.mass_kg * G * model.height_m
        return fl * scale, ex * scale

    def passive_hip_moment_Nm(self, theta_h, theta_k):
        """Passive hip moment of the lumped hip, N·m, from hip and knee flexion in **radians**."""
        if not self.passive_moment:
            return np.zeros(np.broadcast(np.asarray(theta_h), np.asarray(theta_k)).shape)
        return self.bilateral_factor * riener_edrich_hip_moment_Nm(np.degrees(theta_h), np.degrees(theta_k))

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready description (for manifests)."""
        return {
            "power": self.power,
            "hip_c1_flexion_extension": {f"{s}/{a}": list(self.hip_c1[(s, a)]) for s in SEXES for a in AGE_GROUPS},
            "bilateral_factor": self.bilateral_factor,
            "passive_moment": "riener_edrich_1999" if self.passive_moment else "none",
            "contact_node_strength_N": self.contact_node_strength_N,
            "contact_nodes": self.contact_nodes,
            "contact_strength_N": self.contact_strength_N,
            "activation_upper_bound": False,
            "tol_Nm": self.tol_Nm,
            "feasibility_tol_N": self.feasibility_tol_N,
        }


# ------------------------------------------------------------------------------------------------
# The 1-D problem
# ------------------------------------------------------------------------------------------------


def pyramid_lines(affine: AffineLoads, mu) -> tuple[np.ndarray, np.ndarray]:
    """Pyramid-edge forces as affine functions of ``M_h``: ``λ = a + b · M_h``.

    Returns
    -------
    a, b : ndarray, shape (4, ...)
        Rows: back edge 1, back edge 2, thigh edge 1, thigh edge 2 (N and N per N·m), with
        ``λ1,2 = (N ± f / μ) / 2``.
    """
    mu = np.asarray(mu, dtype=float)
    o, s = affine.offset, affine.slope
    a = [0.5 * (o.N_back + o.f_back / mu), 0.5 * (o.N_back - o.f_back / mu),
         0.5 * (o.N_thigh + o.f_thigh / mu), 0.5 * (o.N_thigh - o.f_thigh / mu)]
    b = [0.5 * (s.N_back + s.f_back / mu), 0.5 * (s.N_back - s.f_back / mu),
         0.5 * (s.N_thigh + s.f_thigh / mu), 0.5 * (s.N_thigh - s.f_thigh / mu)]
    a = np.stack(np.broadcast_arrays(*a))
    b = np.stack(np.broadcast_arrays(*b))
    return np.broadcast_arrays(a, b)


def criterion(M_h, a, b, M_passive, S_flex, S_ext, S_contact, power=3.0):
    """Recruitment criterion ``G(M_h)`` (dimensionless).

    ``a, b`` (shape (4, ...)) from ``pyramid_lines``; ``M_h`` of shape ``(..., batch)`` broadcasts
    against the batch (e.g. a grid of shape (k, n) for n samples). Negative edge forces (outside
    the pyramid) count as zero.
    """
    M_h = np.asarray(M_h, dtype=float)
    x = M_h - M_passive
    S = np.where(x > 0, S_flex, S_ext)
    lam = np.maximum(np.moveaxis(a, 0, -1) + np.moveaxis(b, 0, -1) * M_h[..., None], 0.0)
    return (np.abs(x) / S) ** power + np.sum((lam / S_contact) ** power, axis=-1)


def _dcriterion(M, a, b, M_passive, S_flex, S_ext, S_contact, p):
    x = M - M_passive
    S = np.where(x > 0, S_flex, S_ext)
    muscle = p * np.sign(x) * np.abs(x) ** (p - 1) / S**p
    lam = np.maximum(a + b * M, 0.0)
    return muscle + p * np.sum(b * lam ** (p - 1), axis=0) / S_contact**p


def min_max_violation(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``v* = min over M of max_k (-(a_k + b_k M))``, N, exactly (vertex enumeration), batch (...).

    ``v* ≤ 0`` means some ``M`` satisfies every ``λ_k ≥ 0``. Rows with no pair of lines of
    opposite slope are unbounded below (returned as ``-inf``) unless only flat lines remain.
    """
    k = a.shape[0]
    best = np.full(a.shape[1:], np.inf)
    any_vertex = np.zeros(a.shape[1:], dtype=bool)
    with np.errstate(divide="ignore", invalid="ignore"):
        for i in range(k):
            for j in range(i + 1, k):
                opposite = b[i] * b[j] < 0
                M = np.where(opposite, -(a[i] - a[j]) / np.where(opposite, b[i] - b[j], 1.0), 0.0)
                h = np.max(-(a + b * M), axis=0)
                best = np.where(opposite, np.minimum(best, h), best)
                any_vertex |= opposite
    flat = np.where(b == 0, -a, -np.inf).max(axis=0)
    return np.where(any_vertex, best, np.where(np.all(b == 0, axis=0), flat, -np.inf))


@dataclass(frozen=True, slots=True)
class RecruitmentSolution:
    """Optimum of the 1-D recruitment problem, each field of batch shape ``(...)``.

    Attributes
    ----------
    M_hip : ndarray
        Hip moment (N·m, flexion sense) minimising the criterion (the label).
    feasible : ndarray of bool
        ``True`` where some hip moment keeps both contacts inside the friction pyramid.
    violation_N : ndarray
        Minimal uniform pyramid violation ``max(v*, 0)``, N (0 where feasible).
    lower_Nm, upper_Nm : ndarray
        The (relaxed, for infeasible samples) interval the minimisation ran over.
    """

    M_hip: np.ndarray
    feasible: np.ndarray
    violation_N: np.ndarray
    lower_Nm: np.ndarray
    upper_Nm: np.ndarray


def solve_recruitment(affine: AffineLoads, mu, M_passive, S_flex, S_ext, config: RecruitmentConfig) -> RecruitmentSolution:
    """Minimise the recruitment criterion over ``M_h`` for every sample of a numpy batch.

    Parameters
    ----------
    affine : AffineLoads
        ``loads = offset + slope · M_h`` (numpy, batch shape ``(...)``).
    mu : float or array_like, shape (...)
        Friction coefficient at both contacts (> 0).
    M_passive : array_like, shape (...)
        Passive hip moment, N·m.
    S_flex, S_ext : float or array_like, shape (...)
        Hip flexion / extension strength, N·m (> 0).
    config : RecruitmentConfig

    Returns
    -------
    RecruitmentSolution
    """
    mu_arr = np.asarray(mu, dtype=float)
    if np.any(~np.isfinite(mu_arr) | (mu_arr <= 0)):
        raise InputError("mu", float(mu_arr[~np.isfinite(mu_arr) | (mu_arr <= 0)].flat[0]), "must be finite and > 0")
    a, b = pyramid_lines(affine, mu_arr)
    shape = a.shape[1:]
    M_passive = np.broadcast_to(np.asarray(M_passive, dtype=float), shape)
    S_flex = np.broadcast_to(np.asarray(S_flex, dtype=float), shape)
    S_ext = np.broadcast_to(np.asarray(S_ext, dtype=float), shape)
    p, S_c = float(config.power), config.contact_strength_N

    v_star = min_max_violation(a, b)
    feasible = v_star <= config.feasibility_tol_N
    shift = np.maximum(v_star, 0.0)
    a_rel = a + shift  # λ_k ≥ -v*  ⇔  a_k + v* + b_k M ≥ 0

    with np.errstate(divide="ignore", invalid="ignore"):
        bound = -a_rel / b
    lo = np.where(b > 0, bound, -np.inf).max(axis=0)
    hi = np.where(b < 0, bound, np.inf).min(axis=0)
    crossed = lo > hi  # rounding of a single-point relaxed interval
    mid = 0.5 * (lo + hi)
    lo = np.where(crossed, mid, lo)
    hi = np.where(crossed, mid, hi)

    def dG(M):
        return _dcriterion(M, a, b, M_passive, S_flex, S_ext, S_c, p)

    # Bracket [L, U]: each end is either a true bound of the interval or has dG of the right sign.
    reach = np.maximum(S_flex, S_ext)
    L = np.where(np.isfinite(lo), lo, np.minimum(M_passive, hi) - reach)
    U = np.where(np.isfinite(hi), hi, np.maximum(M_passive, lo) + reach)
    for _ in range(200):
        bad_L = ~np.isfinite(lo) & (dG(L) > 0)
        bad_U = ~np.isfinite(hi) & (dG(U) < 0)
        if not (bad_L.any() or bad_U.any()):
            break
        L = np.where(bad_L, L - 2.0 * (U - L), L)
        U = np.where(bad_U, U + 2.0 * (U - L), U)
    else:  # pragma: no cover - G is coercive, this cannot happen for finite inputs
        raise RuntimeError("recruitment: could not bracket the minimiser")

    tol = config.tol_Nm
    for _ in range(400):
        width = U - L
        if not np.any(width > tol):
            break
        M = 0.5 * (L + U)
        up = dG(M) > 0
        U = np.where(up, M, U)
        L = np.where(up, L, M)
    M_hip = 0.5 * (L + U)
    # A minimiser on the boundary of the interval is returned exactly (not tol/2 inside it).
    with np.errstate(invalid="ignore"):
        at_lo = np.isfinite(lo) & (dG(np.where(np.isfinite(lo), lo, 0.0)) >= 0)
        at_hi = np.isfinite(hi) & (dG(np.where(np.isfinite(hi), hi, 0.0)) <= 0)
    M_hip = np.where(at_lo, lo, np.where(at_hi, hi, M_hip))
    return RecruitmentSolution(M_hip=M_hip, feasible=feasible, violation_N=shift, lower_Nm=lo, upper_Nm=hi)


# ------------------------------------------------------------------------------------------------
# Closure
# ------------------------------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class RecruitmentResult:
    """Reference recruitment of a load query (numpy batch).

    Attributes
    ----------
    success : bool
        ``True`` when every sample is feasible.
    status : str
        ``"ok"`` or ``"infeasible_samples"``.
    message : str
        Human-readable summary.
    M_hip, M_passive, M_active, hip_activation : ndarray
        Total, passive (Riener & Edrich), active hip moment (N·m) and ``M_active / S`` (signed,
        flexion positive; may exceed 1 in magnitude: no upper bound is enforced).
    feasible : ndarray of bool
    violation_N : ndarray
        Minimal pyramid violation, N (0 where feasible).
    loads : Loads
        All loads at ``M_hip`` (contact forces, reactions, knee and neck moments).
    """

    success: bool
    status: str
    message: str
    M_hip: np.ndarray
    M_passive: np.ndarray
    M_active: np.ndarray
    hip_activation: np.ndarray
    feasible: np.ndarray
    violation_N: np.ndarray
    loads: Loads


def _check_numeric(*values: Any) -> None:
    try:
        import casadi as ca
    except ImportError:  # pragma: no cover
        return
    if any(isinstance(v, (ca.SX, ca.MX, ca.DM)) for v in values):
        raise InputError("closure", "reference", "the reference recruitment model runs on numpy batches only")


@dataclass(frozen=True, slots=True)
class ReferenceRecruitment:
    """``HipMomentClosure``: the hip moment that minimises the reference recruitment criterion.

    ``solve_loads(model, query, ReferenceRecruitment(cfg))`` works on numpy batches; the query
    must carry ``mu``. Uses ``model.sex``, ``model.age_group``, ``model.mass_kg``,
    ``model.height_m`` for the strength and the hip/knee flexion from ``query.q`` for the passive
    moment.
    """

    config: RecruitmentConfig = field(default_factory=RecruitmentConfig)

    def recruit(self, model: HumanModel, query: LoadQuery, affine: AffineLoads | None = None) -> RecruitmentResult:
        """Full result: hip moment, feasibility, passive/active split and all loads."""
        _check_numeric(query.q, query.qd, query.qdd, query.d_b, query.d_t, query.mu)
        if query.mu is None:
            raise InputError("query.mu", None, "the reference recruitment model needs the friction coefficient mu (> 0)")
        if affine is None:
            affine = affine_in_hip_moment(model, query.q, query.qd, query.qdd, query.d_b, query.d_t)
        _, theta_h, theta_k, _ = q_to_posture(query.q)
        cfg = self.config
        M_p = cfg.passive_hip_moment_Nm(theta_h, theta_k)
        S_flex, S_ext = cfg.hip_strength_Nm(model)
        sol = solve_recruitment(affine, query.mu, M_p, S_flex, S_ext, cfg)
        M_p = np.broadcast_to(M_p, sol.M_hip.shape)
        M_act = sol.M_hip - M_p
        act = np.where(M_act > 0, M_act / S_flex, M_act / S_ext)
        n_bad = int(np.size(sol.feasible) - np.count_nonzero(sol.feasible))
        ok = n_bad == 0
        return RecruitmentResult(
            success=ok,
            status="ok" if ok else "infeasible_samples",
            message="all samples feasible" if ok else f"{n_bad} of {np.size(sol.feasible)} samples slip for every hip moment (contact/*/friction)",
            M_hip=sol.M_hip,
            M_passive=M_p,
            M_active=M_act,
            hip_activation=act,
            feasible=sol.feasible,
            violation_N=sol.violation_N,
            loads=affine.at(sol.M_hip),
        )

    def hip_moment(self, model: HumanModel, query: LoadQuery, affine: AffineLoads) -> np.ndarray:
        """Recruited hip moment, N·m (flexion sense), batch shape of the query."""
        return self.recruit(model, query, affine).M_hip
