"""Static check of a plan between its knots, on the exact path the timing stage retimes.

The NLP states its constraints at the knots only. The timing stage moves along the C2 cubic spline
through the knots (``timing.retime.plan_path``: robot joints and the patient's ``q``, not-a-knot, in
the normalized chord length of the knots; for a human-only plan the same spline of the patient's
``q`` alone, ``geometric_path`` with an empty robot block) — one definition, used by both stages
(``timing_path``).

That spline is the motion the robot executes, and between knots it may leave the box the knots keep
to: after the small first step of a lift from lying flat it tilts the trunk below lying flat (the
1.68 m / 88 kg woman of issue 16: alpha -0.57 deg at s = 0.076, between knots 0 and 1). The
surrogate's training domain (``surrogate/domain``, ``surrogate/domain[box]``) is a statement about
where the network's loads are valid, not a physical limit of the person or the robot: where the path
leaves it between the knots, the check reports a warning with the worst point's location, and the
loads at every sample outside are evaluated with the reference closure (``baselines.reference_closure``:
the reference recruitment model the network was trained on), so the physical rows there are judged
by the physics, not by an extrapolating network. At the knots the NLP keeps the domain as a bound.
Why not reshape the path instead: the dip is a sub-degree tilt of a person already lifted clear of
the mattress (knot 0 is the lifted-flat start), physically harmless; a monotone C2 path (tried)
removes it but retimes the whole posture adjustment, and with it how long the carry lingers near the
hip's dead point (the MuJoCo replay's rolling-pad loads then leave their 10 % band for ~1.5 s
instead of ~0.6 s), a change of its own.

``check_between_knots`` samples that path densely — ``samples_per_interval`` points in every knot
interval, ends included — and re-evaluates every static human-side constraint there with the numpy
models and the plan's own closure (``paths.evaluate_paths``: ``mechanics.load_family`` at rest, the
closure's squeeze — the surrogate network, the passive hip or the friction-ratio baseline —, the
pressure model, hip strength, the surrogate's domain, the joint ranges), plus the passive patient's
dead-point row (``human/passive/dead_point``, ``planning.nlp``). Margins are physical (``>= 0``
holds), named as the NLP's groups; a group fails when some sample violates it by more than ``tol``
in the NLP's scaled units (``paths.ACCEPT_SCALED``, what a converged solve accepts at the knots).
Every group, the surrogate's domain included, is evaluated per sample, so the location reported —
the knot interval ``k`` and the path parameter ``s`` — is that of the worst sample itself.

It is what ``timing.retime.static_violations`` asks of the same path at rest, so a plan that passes
is not ``UNCONTROLLABLE`` for a human-side reason; the dynamic terms are the timing stage's.
Not re-checked here: the robot's rows (pad pose, torques, bed clearance) between knots — the
timing stage's dense check covers the torques.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from types import MappingProxyType
from typing import Mapping

import numpy as np

from transfer_planner.errors import InputError
from transfer_planner.human.hip import hip_strength_Nm, passive_hip_moment_Nm
from transfer_planner.human.posture import ANATOMICAL_RANGES, posture_to_q, q_to_posture
from transfer_planner.planning.geometry import signed_support
from transfer_planner.planning.nlp import PASSIVE_DEAD_POINT_MARGIN_RAD, dead_point_side, pressure_force_limit
from transfer_planner.planning.paths import ACCEPT_SCALED, default_closure, evaluate_paths
from transfer_planner.planning.problem import POSTURE, PlanProblem

__all__ = ["BETWEEN_GROUPS", "BetweenKnotCheck", "BetweenStatus", "check_between_knots", "timing_path"]

BETWEEN_GROUPS = ("contact/back/normal_min", "contact/back/friction", "contact/back/pressure", "contact/thigh/normal_min",
                  "contact/thigh/friction", "contact/thigh/pressure", "human/hip/strength", "human/joint_range",
                  "surrogate/domain", "surrogate/domain[box]", "human/passive/dead_point")
"""Groups re-checked between knots (those that apply to the problem's closure)."""

DOMAIN_GROUPS = ("surrogate/domain", "surrogate/domain[box]")
"""The network's training domain: between the knots a warning, the loads there from the reference closure."""

PREFIX = "between_knots/"
"""Prefix of a group's name in ``PlanRun.violated`` when it fails between the knots."""


class BetweenStatus(enum.Enum):
    OK = "ok"
    VIOLATED = "violated"


@dataclass(frozen=True, slots=True)
class BetweenKnotCheck:
    """Result of ``check_between_knots``.

    Attributes
    ----------
    success : bool
        Every group holds at every sample (within ``tol``).
    status : BetweenStatus
    message : str
        Names the failing groups, with the knot interval and path parameter of the worst sample.
    margins : Mapping[str, float]
        Smallest margin of each group over the samples (physical unit of the group).
    units : Mapping[str, str]
    worst_interval : Mapping[str, int]
        ``k``: the worst sample lies between knots ``k`` and ``k + 1``.
    worst_s : Mapping[str, float]
        Path parameter (``timing.retime.GeometricPath``, ``[0, 1]``) of the worst sample.
    violated : tuple of str
    n_samples : int
    closure : str
        Class name of the closure the loads were evaluated with.
    warnings : tuple of str
        The surrogate-domain groups that fail between the knots, with the worst point's location
        (not in ``violated``: the module docstring).
    outside_domain : int
        Samples outside the network's training domain (their loads: ``outside_closure``).
    outside_closure : str or None
        The reference closure those samples were evaluated with (``None``: no sample outside).
    """

    success: bool
    status: BetweenStatus
    message: str
    margins: Mapping[str, float]
    units: Mapping[str, str]
    worst_interval: Mapping[str, int]
    worst_s: Mapping[str, float]
    violated: tuple[str, ...]
    n_samples: int
    closure: str
    warnings: tuple[str, ...] = ()
    outside_domain: int = 0
    outside_closure: str | None = None

    def describe(self, name: str) -> str:
        """``"margin m unit between knots k and k+1 (s=...)"`` of group ``name``."""
        k = self.worst_interval[name]
        return f"margin {self.margins[name]:.4g} {self.units[name]} between knots {k} and {k + 1} (s={self.worst_s[name]:.4f})"

    def to_dict(self) -> dict:
        return {"success": self.success, "status": self.status.value, "message": self.message, "n_samples": self.n_samples,
                "closure": self.closure, "violated": list(self.violated), "warnings": list(self.warnings),
                "outside_domain_samples": self.outside_domain, "outside_domain_closure": self.outside_closure,
                "groups": {n: {"margin": self.margins[n], "unit": self.units[n], "worst_interval": self.worst_interval[n],
                               "worst_s": self.worst_s[n]} for n in self.margins}}


def timing_path(optimum):
    """The path the timing stage retimes: ``timing.retime.plan_path`` (robot plans) or, for a
    human-only plan, ``geometric_path`` of the patient's ``q`` with an empty robot block."""
    from transfer_planner.timing.path import geometric_path, plan_path  # timing imports planning: here

    if optimum.q_robot is not None:
        return plan_path(optimum)
    P, hip = optimum.posture_rad, optimum.hip_m
    q = posture_to_q(P[:, 0], P[:, 1], P[:, 2], P[:, 3], hip[:, 0], hip[:, 1])
    return geometric_path(np.zeros((q.shape[0], 0)), q)


def _units(problem: PlanProblem) -> dict[str, str]:
    return {n: "N" if n.startswith("contact/") else "N*m" if n == "human/hip/strength" else "1" if n.endswith("dead_point")
            else "rad" if n == "human/joint_range" else "rad or m" for n in BETWEEN_GROUPS}


def check_between_knots(problem: PlanProblem, optimum, *, closure=None, samples_per_interval: int = 400,
                        tol: float = ACCEPT_SCALED, path=None) -> BetweenKnotCheck:
    """Re-check the static human-side constraints of ``optimum`` along its timing path (module docstring).

    Parameters
    ----------
    problem : PlanProblem
    optimum : PlanOptimum
    closure : LoadClosure, optional
        Default: the problem's own (``paths.default_closure``), as ``timing.HumanLimits.from_problem``.
    samples_per_interval : int
        Samples per knot interval, ends included (>= 2).
    tol : float
        Allowed violation in the NLP's scaled units (body weights, ``m g H``, rad, 1).
    path : GeometricPath, optional
        The path to check (default ``timing_path(optimum)``); its knots must be the plan's.
    """

    if isinstance(samples_per_interval, bool) or not isinstance(samples_per_interval, int) or samples_per_interval < 2:
        raise InputError("samples_per_interval", samples_per_interval, "must be an integer >= 2")
    path = timing_path(optimum) if path is None else path
    ss = np.asarray(path.ss, dtype=float)
    u = np.linspace(0.0, 1.0, samples_per_interval)
    s = ss[:-1, None] + u[None, :] * np.diff(ss)[:, None]  # (intervals, samples)
    q = np.asarray(path(s.ravel()), dtype=float)[:, path.layout.human].reshape(*s.shape, 6)
    P = np.stack(q_to_posture(q), axis=-1)  # (intervals, samples, 4)
    d_b, d_t = float(optimum.d_back_m), float(optimum.d_thigh_m)
    # each sample as a one-knot path: every margin (the domain's too) per sample, shape (intervals, samples)
    ev = evaluate_paths(problem, P[..., None, :], d_b, d_t, closure=closure, tol=tol)
    used = default_closure(problem) if closure is None else closure
    loads = {n: np.array(getattr(ev, n)[..., 0]) for n in ("N_back_N", "f_back_N", "N_thigh_N", "f_thigh_N", "M_hip_Nm")}
    outside = np.zeros(s.shape, dtype=bool)  # samples outside the network's training domain
    for name in DOMAIN_GROUPS:
        if name in ev.margins:
            outside |= ~(np.asarray(ev.margins[name], float) >= -tol)
    reference_name = None
    if outside.any():  # the network's loads are not known there: the reference closure's instead
        from transfer_planner.planning.baselines import reference_closure  # baselines imports the planner: here

        reference, reference_name = reference_closure(problem)
        ref = evaluate_paths(problem, P[outside][:, None, :], d_b, d_t, closure=reference, tol=tol)
        for n, v in loads.items():
            v[outside] = getattr(ref, n)[:, 0]
    per: dict[str, np.ndarray] = {}  # group -> (intervals, samples) margins
    eta = (1.0 - problem.friction_safety_margin) * problem.mu
    surf = problem.human.surfaces
    widths = {"back": surf.back_width_m, "thigh": surf.thigh_width_m}
    for region in ("back", "thigh"):
        N, f = loads[f"N_{region}_N"], loads[f"f_{region}_N"]
        per[f"contact/{region}/normal_min"] = N - problem.N_min_N
        per[f"contact/{region}/friction"] = eta * N - np.abs(f)
        limit = pressure_force_limit(problem.pressure, region, widths[region], problem.pressure_limit_Pa[region])
        if math.isfinite(limit):
            per[f"contact/{region}/pressure"] = limit - N
    h = problem.human
    S_flex, S_ext = hip_strength_Nm(h.sex, h.age_group, h.mass_kg, h.height_m)
    active = loads["M_hip_Nm"] - passive_hip_moment_Nm(P[..., 1], P[..., 2])
    per["human/hip/strength"] = np.minimum(problem.strength_fraction * S_flex - active, active + problem.strength_fraction * S_ext)
    per["human/joint_range"] = np.minimum.reduce([np.minimum(P[..., i] - math.radians(ANATOMICAL_RANGES[n].low_deg),
                                                             math.radians(ANATOMICAL_RANGES[n].high_deg) - P[..., i])
                                                  for i, n in enumerate(POSTURE)])
    for name in ("surrogate/domain", "surrogate/domain[box]"):
        if name in ev.margins:
            per[name] = np.asarray(ev.margins[name], float)
    if problem.patient_mode == "passive" and problem.friction_ratio is None and closure is None:
        per["human/passive/dead_point"] = (dead_point_side(problem) * signed_support(h, P[..., 1], d_b, d_t)
                                           - math.sin(PASSIVE_DEAD_POINT_MARGIN_RAD))
    mg = problem.mg
    scale = {n: mg if n.startswith("contact/") else mg * h.height_m if n == "human/hip/strength" else 1.0 for n in per}
    units = _units(problem)
    margins, where, at_s, violated, warnings = {}, {}, {}, [], []
    for name, m in per.items():
        m = np.where(np.isfinite(m), m, -np.inf)
        i = int(np.argmin(m))
        k, j = np.unravel_index(i, m.shape)
        margins[name], where[name], at_s[name] = float(m[k, j]), int(k), float(s[k, j])
        if margins[name] >= -tol * scale[name]:
            continue
        if name in DOMAIN_GROUPS:  # a model-validity statement between the knots, not a physical limit
            warnings.append(f"{name}: the path leaves the surrogate's training domain between the knots, worst "
                            f"margin {margins[name]:.4g} {units[name]} between knots {k} and {k + 1} (s={at_s[name]:.4f}); "
                            f"{int(outside.sum())} of {outside.size} samples outside, their loads evaluated with the "
                            f"{reference_name} closure")
        else:
            violated.append(name)
    n_int = s.shape[0]
    where_text = f"{samples_per_interval} samples in each of {n_int} intervals of the timing path"
    if violated:
        msg = f"violated between the knots ({where_text}): " + "; ".join(
            f"{n} margin {margins[n]:.4g} {units[n]} between knots {where[n]} and {where[n] + 1} (s={at_s[n]:.4f})" for n in violated)
    else:
        msg = f"every static human-side constraint holds between the knots ({where_text})"
    return BetweenKnotCheck(success=not violated, status=BetweenStatus.VIOLATED if violated else BetweenStatus.OK, message=msg,
                            margins=MappingProxyType(margins), units=MappingProxyType({n: units[n] for n in margins}),
                            worst_interval=MappingProxyType(where), worst_s=MappingProxyType(at_s), violated=tuple(violated),
                            n_samples=int(s.size), closure=type(used).__name__, warnings=tuple(warnings),
                            outside_domain=int(outside.sum()), outside_closure=reference_name)
