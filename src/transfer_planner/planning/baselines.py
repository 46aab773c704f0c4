"""Baselines of a plan, evaluated with the same model and constraints in the same run.

* ``textbook_baseline``: the fixed textbook placement — forearms at mid-back and mid-thigh
  (half the upper-body and half the thigh length from the hip), the posture moved along the
  straight line from the start posture to the middle of the allowed carry ranges. The human side
  is then fixed; ``solve_fixed_path`` lets IPOPT find the robot's best joints, hip path and base
  for it on the planner's own NLP (the same rows), so the baseline is judged on every constraint,
  robot included, and marked infeasible with the violated groups named when no robot motion
  holds it.
* ``friction_ratio_baseline``: the optimum of the planner with the older friction-ratio closure
  (``f_back = r N_back``, ``scenario.FRICTION_RATIO_DEFAULT``) instead of the surrogate, then
  re-evaluated with the reference closure (``reference_closure``: the reference recruitment model,
  or the passive hip for a passive patient; ``verify_plan(..., closure)``): what that model's plan
  really costs and which limits it breaks when the person behaves like the reference model says.

``versus_plan`` compares a re-checked baseline with the plan under the same reference closure. A
baseline that holds there with a lower peak back pressure than the plan *beats* it, and the report
must say why, never silently (``BaselineComparison.reason``): the baseline leaves the surrogate's
training domain, which the planner may not (``domain_excursions``: the row, its value, its bound
and the knot), the plan minimizes the peak of its own closure (the surrogate) or of its worst model
(a robust plan), whose reference peak differs by the network's model error, or the plan itself is
infeasible.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from transfer_planner.planning.guess import initial_guess
from transfer_planner.planning.nlp import PlanNLP, build_nlp
from transfer_planner.planning.paths import straight_paths
from transfer_planner.planning.problem import POSTURE, PlanProblem
from transfer_planner.planning.result import PlanResult
from transfer_planner.planning.settings import PlanSettings

__all__ = ["Baseline", "BaselineComparison", "DomainExcursion", "ReferenceCheck", "domain_excursions", "fixed_bounds",
           "friction_ratio_baseline", "reference_check", "solve_fixed_path", "textbook_baseline", "textbook_placement",
           "versus_plan", "violations"]


def fixed_bounds(nlp: PlanNLP, posture_rad, d_back_m: float, d_thigh_m: float):
    """``(lbx, ubx)`` of ``nlp`` with every knot's posture and the contacts (knot 0) fixed at the given values."""
    lay = nlp.layout
    lbx, ubx = nlp.lbx.copy(), nlp.ubx.copy()
    P = np.asarray(posture_rad, dtype=float)
    for i, name in enumerate(POSTURE):
        idx = lay.z_index(name)
        lbx[idx] = ubx[idx] = P[:, i]
    for name, value in (("d_b", d_back_m), ("d_t", d_thigh_m)):
        idx = lay.z_index(name, 0)  # the other knots' copies follow by contact/fixed_on_body (fixing them too
        lbx[idx] = ubx[idx] = value  # would count twice and make IPOPT see more equations than variables)
    return lbx, ubx


def solve_fixed_path(nlp: PlanNLP, settings: PlanSettings, posture_rad, d_back_m: float, d_thigh_m: float,
                     label: str = "fixed") -> PlanResult:
    """Best robot motion (hip path, joints, base) for a fixed posture path and contacts.

    The planner's NLP with the posture at every knot and the contacts fixed by their bounds; the
    squeeze follows from the closure row. Constraint reports are against the NLP's own bounds, so a
    fixed value outside them (e.g. a contact outside the surrogate's domain) is reported violated.
    """
    from transfer_planner.planning.solve import _converged, _run, make_result

    t0 = time.perf_counter()
    bounds = fixed_bounds(nlp, posture_rad, d_back_m, d_thigh_m)
    x0 = initial_guess(nlp, posture_rad=posture_rad, contacts_m=(d_back_m, d_thigh_m))
    summary, x, lam_g, lam_x = _run(nlp, settings, x0, label, bounds=bounds)
    return make_result(nlp, settings, summary, x, lam_g, lam_x, success=_converged(summary, settings.tol), t_start=t0)


def textbook_placement(problem: PlanProblem) -> tuple[float, float, np.ndarray]:
    """``(d_b, d_t, posture_rad (K, 4))`` of the textbook placement (see the module docstring)."""
    d_b = 0.5 * problem.human.upper_body.length_m
    d_t = 0.5 * problem.human.thigh.length_m
    carry = np.array([0.5 * sum(problem.carry_ranges[n]) for n in POSTURE])
    return d_b, d_t, straight_paths(problem, carry)


@dataclass(frozen=True, slots=True)
class ReferenceCheck:
    """A plan re-evaluated with another closure (``verify_plan``; physical margins by group).

    ``holds``: every margin ``>= -tolerance`` of its unit (``recheck_tolerance``);
    ``max_squeeze_change_N``: ``max |s_plan - s_ref|``.
    """

    closure: str
    margins: dict
    violated: dict
    holds: bool
    peak_back_pressure_Pa: float
    peak_thigh_pressure_Pa: float
    max_squeeze_change_N: float

    def to_dict(self) -> dict[str, Any]:
        return {"closure": self.closure, "holds": self.holds, "violated": self.violated,
                "peak_back_pressure_kPa": self.peak_back_pressure_Pa * 1e-3,
                "peak_thigh_pressure_kPa": self.peak_thigh_pressure_Pa * 1e-3,
                "max_squeeze_change_N": self.max_squeeze_change_N, "margins": self.margins}


def recheck_tolerance(problem: PlanProblem) -> dict[str, float]:
    """Violation a numpy re-check allows per unit: what ``solve`` accepts of a converged run,
    ``paths.ACCEPT_SCALED`` (10 × IPOPT's tol 1e-6) in the NLP's scaled units — 1e-5 body weights
    for forces (N), 1e-5 m g H for the hip moment (N*m), 1e-5 m or rad, 1e-5 of a utilization (1);
    pressure margins 1 Pa (the force tolerance through the pressure model's slope, < 1 Pa here)."""
    from transfer_planner.planning.paths import ACCEPT_SCALED

    mg = problem.mg
    return {"N": ACCEPT_SCALED * mg, "N*m": ACCEPT_SCALED * mg * problem.human.height_m, "m": ACCEPT_SCALED,
            "rad": ACCEPT_SCALED, "1": ACCEPT_SCALED, "Pa": 1.0}


def _recheck_unit(name: str) -> str:
    if name.endswith("[Pa]"):
        return "Pa"
    if "[utilization]" in name or name.endswith("pad_pose") or name.endswith("forearm_forward"):
        return "1"
    if name == "human/hip/strength":
        return "N*m"
    if name.startswith("contact/") and not name.endswith("bounds"):
        return "N"
    return "rad"


def reference_closure(problem: PlanProblem):
    """``(closure, name)`` the plan is re-checked with: what the package takes as the truth for this
    patient — the reference recruitment model (the surrogate's teacher) for a cooperative patient,
    the passive hip moment for a passive one (a passive person recruits nothing)."""
    if problem.patient_mode == "passive":
        from transfer_planner.human.closures import PassiveHip

        return PassiveHip(), "passive hip"
    from transfer_planner.human.recruitment import RecruitmentConfig, ReferenceRecruitment

    return ReferenceRecruitment(RecruitmentConfig()), "reference recruitment"


def reference_check(nlp: PlanNLP, result: PlanResult, closure=None, name: str | None = None) -> ReferenceCheck:
    """``verify_plan`` of ``result`` with ``closure`` (default ``reference_closure(problem)``).

    The equation ``closure`` becomes the squeeze change (not a limit); the objective row is not a
    limit either. Peaks are the pressure model's at the re-evaluated peak normal forces.
    """
    from transfer_planner.human.closures import LoadQuery
    from transfer_planner.human.mechanics import load_family
    from transfer_planner.human.posture import posture_to_q
    from transfer_planner.planning.verify import verify_plan

    if closure is None:
        closure, default_name = reference_closure(nlp.problem)
        name = name or default_name
    name = name or type(closure).__name__
    margins = verify_plan(nlp, result.optimum, closure)
    ds = -margins.pop("closure")
    margins.pop("objective/peak_back", None)
    peak_N = margins.pop("contact/back/peak_N")
    tolerance = recheck_tolerance(nlp.problem)
    violated = {k: v for k, v in margins.items() if not v >= -tolerance[_recheck_unit(k)]}
    problem, o = nlp.problem, result.optimum
    P = o.posture_rad
    q = posture_to_q(P[:, 0], P[:, 1], P[:, 2], P[:, 3])
    zeros = np.zeros_like(q)
    family = load_family(problem.human, q, zeros, zeros, o.d_back_m, o.d_thigh_m)
    K = problem.n_knots
    query = LoadQuery(q=q, qd=zeros, qdd=zeros, d_b=np.full(K, o.d_back_m), d_t=np.full(K, o.d_thigh_m), mu=problem.mu)
    N_thigh = family.at(np.asarray(closure.squeeze_N(problem.human, query, family), float)).N_thigh
    surf = problem.human.surfaces
    p_b = float(problem.pressure.evaluate("back", max(peak_N, 0.0), surf.back_width_m).peak_Pa)
    p_t = float(problem.pressure.evaluate("thigh", max(float(np.max(N_thigh)), 0.0), surf.thigh_width_m).peak_Pa)
    return ReferenceCheck(closure=name, margins=margins, violated=violated, holds=not violated, peak_back_pressure_Pa=p_b,
                          peak_thigh_pressure_Pa=p_t, max_squeeze_change_N=float(ds))


@dataclass(frozen=True, slots=True)
class Baseline:
    """One baseline: what it is, its plan on the same constraints, and optionally a re-check."""

    name: str
    description: str
    result: PlanResult
    violated: dict
    reference: ReferenceCheck | None = None
    extra: dict = field(default_factory=dict)

    @property
    def feasible(self) -> bool:
        return self.result.success and not self.violated

    def to_dict(self) -> dict[str, Any]:
        r, o = self.result, self.result.optimum
        out = {
            "description": self.description, "status": "feasible" if self.feasible else "infeasible",
            "solver_status": r.status.name, "message": r.message,
            "d_back_m": o.d_back_m, "d_thigh_m": o.d_thigh_m,
            "carry_posture_deg": dict(zip(POSTURE, np.degrees(o.posture_rad[-1]).tolist())),
            "peak_back_pressure_kPa": r.peak_back_pressure_Pa * 1e-3, "peak_thigh_pressure_kPa": r.peak_thigh_pressure_Pa * 1e-3,
            "peak_back_force_N": o.peak_back_force_N, "violated": self.violated, "binding": list(r.binding),
            "iterations": r.iterations, "solve_time_s": r.solve_time_s,
            "constraints": {k: {"value": v.value, "margin": v.margin, "unit": v.unit} for k, v in r.constraints.items()},
        }
        if self.reference is not None:
            out["reference_check"] = self.reference.to_dict()
        return out | self.extra


def violations(result: PlanResult, nlp: PlanNLP, tol: float) -> dict[str, float]:
    """Groups with a row violated by more than ``10 tol`` scaled (``name → margin``, physical)."""
    out = {}
    for grp in nlp.groups:
        if grp.name.startswith("objective/"):
            continue
        r = result.constraints[grp.name]
        if r.margin < -10 * tol * grp.scale:
            out[grp.name] = r.margin
    return out


def textbook_baseline(nlp: PlanNLP, settings: PlanSettings) -> Baseline:
    """The fixed textbook placement on ``nlp``'s constraints (see the module docstring)."""
    d_b, d_t, P = textbook_placement(nlp.problem)
    result = solve_fixed_path(nlp, settings, P, d_b, d_t, label="textbook")
    return Baseline(name="textbook", description=(
        "forearms at mid-back and mid-thigh (half the upper-body and thigh lengths from the hip), straight-line "
        "posture interpolation from the start to the middle of the carry ranges; robot motion solved for it"),
        result=result, violated=violations(result, nlp, settings.tol))


def friction_ratio_baseline(problem: PlanProblem, settings: PlanSettings, *, ratio: float | None = None,
                            contact: str = "back", reference=None) -> Baseline:
    """The friction-ratio model's optimum, re-evaluated with the reference closure."""
    from transfer_planner.planning.solve import solve
    from transfer_planner.scenario import FRICTION_RATIO_DEFAULT

    ratio = FRICTION_RATIO_DEFAULT if ratio is None else float(ratio)
    fr = dataclasses.replace(problem, friction_ratio=(ratio, contact), variants=())
    nlp = build_nlp(fr, smoothness_weight=settings.smoothness_weight)
    result = solve(fr, settings, nlp=nlp)
    check = reference_check(nlp, result, reference)
    return Baseline(name="friction_ratio", description=(
        f"optimum of the planner with the friction-ratio closure f_{contact} = {ratio:g} N_{contact} (no surrogate), "
        f"re-evaluated with the {check.closure} closure"), result=result, violated=violations(result, nlp, settings.tol),
        reference=check, extra={"ratio": ratio, "contact": contact})


@dataclass(frozen=True, slots=True)
class DomainExcursion:
    """Worst point of a plan outside one row of the surrogate's training domain.

    ``row``: the NLP group and the quantity (``surrogate/domain[box] d_thigh_m``,
    ``surrogate/domain theta_h - alpha`` …); ``value`` and the allowed ``[low, high]`` in ``unit``
    (rad, m or 1); ``knot``: where the value is furthest outside.
    """

    row: str
    value: float
    low: float
    high: float
    unit: str
    knot: int

    def text(self) -> str:
        return f"{self.row} = {self.value:.4g} {self.unit} at knot {self.knot}, outside [{self.low:.4g}, {self.high:.4g}]"

    def to_dict(self) -> dict[str, Any]:
        return {"row": self.row, "value": self.value, "low": self.low, "high": self.high, "unit": self.unit, "knot": self.knot}


def domain_excursions(domain, human, posture_rad, d_back_m: float, d_thigh_m: float, *,
                      tol: float | None = None) -> tuple[DomainExcursion, ...]:
    """Rows of ``domain`` (``planning.domain.SurrogateDomain``) that the knots ``posture_rad`` (K, 4)
    with contacts ``d_back_m``, ``d_thigh_m`` leave by more than ``tol`` (default ``paths.ACCEPT_SCALED``,
    what a converged solve accepts), worst first by how far outside."""
    from transfer_planner.human.mechanics import support_conditioning
    from transfer_planner.human.posture import posture_to_q
    from transfer_planner.planning.paths import ACCEPT_SCALED

    tol = ACCEPT_SCALED if tol is None else tol
    P = np.asarray(posture_rad, dtype=float)
    K = P.shape[0]
    values = {"alpha_rad": P[:, 0], "theta_h_rad": P[:, 1], "theta_k_rad": P[:, 2], "theta_n_rad": P[:, 3],
              "d_back_m": np.full(K, float(d_back_m)), "d_thigh_m": np.full(K, float(d_thigh_m))}
    rows = [(f"surrogate/domain[box] {k}", values[k], lo, hi, "m" if k.startswith("d_") else "rad")
            for k, (lo, hi) in domain.box.items() if k in values]
    rows.append(("surrogate/domain theta_h - alpha", P[:, 1] - P[:, 0], *domain.thigh_elevation, "rad"))
    rows.append(("surrogate/domain theta_h - theta_k", P[:, 1] - P[:, 2], -math.inf, domain.max_hip_minus_knee, "rad"))
    if domain.min_conditioning > 0:
        q = posture_to_q(P[:, 0], P[:, 1], P[:, 2], P[:, 3])
        rows.append(("surrogate/domain support_conditioning", support_conditioning(human, q, d_back_m, d_thigh_m),
                     domain.min_conditioning, math.inf, "1"))
    found = []
    for row, v, lo, hi, unit in rows:
        outside = np.maximum(lo - v, v - hi)
        k = int(np.argmax(outside))
        if outside[k] > tol:
            found.append((float(outside[k]), DomainExcursion(row, float(v[k]), float(lo), float(hi), unit, k)))
    return tuple(e for _, e in sorted(found, key=lambda x: -x[0]))


@dataclass(frozen=True, slots=True)
class BaselineComparison:
    """A baseline against the plan under the same reference closure (``versus_plan``).

    ``beats_plan``: the baseline holds under the closure and its peak back pressure is lower than
    the plan's by more than ``recheck_tolerance``'s 1 Pa; ``reason`` says why (``None`` when it does
    not beat the plan); ``domain_excursions``: the baseline's rows outside the plan's surrogate domain.
    """

    baseline: str
    closure: str
    beats_plan: bool
    baseline_peak_back_Pa: float
    plan_peak_back_Pa: float
    reason: str | None
    domain_excursions: tuple[DomainExcursion, ...] = ()

    def warning(self) -> str | None:
        """The line the plan's report carries when the baseline beats the plan, else ``None``."""
        if not self.beats_plan:
            return None
        return (f"the {self.baseline} baseline beats the plan under the {self.closure} closure "
                f"(peak back {self.baseline_peak_back_Pa / 1e3:.3f} vs {self.plan_peak_back_Pa / 1e3:.3f} kPa, "
                f"{self.plan_peak_back_Pa - self.baseline_peak_back_Pa:.3g} Pa lower): {self.reason}")

    def to_dict(self) -> dict[str, Any]:
        return {"closure": self.closure, "beats_plan": self.beats_plan,
                "baseline_peak_back_kPa": self.baseline_peak_back_Pa * 1e-3, "plan_peak_back_kPa": self.plan_peak_back_Pa * 1e-3,
                "reason": self.reason, "domain_excursions": [e.to_dict() for e in self.domain_excursions]}


def versus_plan(baseline: Baseline, nlp: PlanNLP, result: PlanResult, plan_reference: ReferenceCheck | None = None, *,
                plan_feasible: bool = True) -> tuple[Baseline, BaselineComparison]:
    """Compare a re-checked ``baseline`` with the plan (``nlp``, ``result``) under the baseline's
    reference closure (the module docstring). ``plan_reference``: the plan's own re-check with that
    closure (computed when ``None``). Returns the baseline with ``extra["versus_plan"]`` (what
    ``plan.json``'s baselines section shows) and the comparison."""
    if baseline.reference is None:
        raise ValueError(f"baseline {baseline.name!r} has no reference re-check to compare with the plan")
    from transfer_planner.planning.domain import surrogate_domain
    from transfer_planner.planning.paths import default_closure

    problem = nlp.problem
    ref = baseline.reference
    if plan_reference is None or plan_reference.closure != ref.closure:
        plan_reference = reference_check(nlp, result)
    if plan_reference.closure != ref.closure:
        raise ValueError(f"the plan is re-checked with {plan_reference.closure!r}, the baseline with {ref.closure!r}")
    network = problem.friction_ratio is None and problem.patient_mode == "cooperative"
    o = baseline.result.optimum
    excursions = () if not network else domain_excursions(surrogate_domain(problem.weights, problem.human, problem.mu),
                                                            problem.human, o.posture_rad, o.d_back_m, o.d_thigh_m)
    b_peak, p_peak = ref.peak_back_pressure_Pa, plan_reference.peak_back_pressure_Pa
    beats = bool(ref.holds and b_peak < p_peak - recheck_tolerance(problem)["Pa"])
    reason = None
    if beats:
        why = []
        if not plan_feasible:
            why.append("the plan itself is infeasible")
        if excursions:
            why.append("it leaves the surrogate's training domain, which the planner may not: "
                       + "; ".join(e.text() for e in excursions))
        own = "its worst model's" if problem.variants else f"its own closure's ({type(default_closure(problem)).__name__})"
        model_error = abs(result.peak_back_pressure_Pa - p_peak)
        if not why or problem.variants or model_error >= 0.5 * (p_peak - b_peak):  # much of the gap, or nothing else
            why.append(f"the plan minimizes {own} peak back pressure, {result.peak_back_pressure_Pa / 1e3:.2f} kPa, "
                       f"not the {ref.closure} closure's ({p_peak / 1e3:.2f} kPa; max |squeeze change| "
                       f"{plan_reference.max_squeeze_change_N:.1f} N)"
                       + (f"; binding at the plan: {', '.join(result.binding)}" if result.binding else ""))
        reason = "; ".join(why)
    comparison = BaselineComparison(baseline=baseline.name, closure=ref.closure, beats_plan=beats, baseline_peak_back_Pa=b_peak,
                                    plan_peak_back_Pa=p_peak, reason=reason, domain_excursions=excursions)
    return dataclasses.replace(baseline, extra=baseline.extra | {"versus_plan": comparison.to_dict()}), comparison
