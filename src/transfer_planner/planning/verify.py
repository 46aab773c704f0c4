"""Re-check a plan with the numpy models, independently of the NLP's CasADi graph.

Every constraint group of the NLP is re-evaluated from the ``PlanOptimum`` with the package's
numpy paths — ``mechanics.load_family`` / ``contact_points`` / ``contact_force_vectors`` /
``support_conditioning``, the surrogate closure's numpy ``residual`` and ``domain_violations``,
``human.hip``, the pressure model's ``evaluate``, the robot's numpy ``frame_poses`` and
``robot.loads.joint_loads`` (utilization of every joint and coupled pair) and
``robot.ik.contact_normals`` — not with the expressions the NLP was built from. Margins are in
physical units (``>= 0`` holds), named as the NLP's groups.
"""

from __future__ import annotations

import math

import numpy as np

from transfer_planner.human.closures import LoadQuery, PassiveHip
from transfer_planner.human.hip import hip_strength_Nm, passive_hip_moment_Nm
from transfer_planner.human.mechanics import contact_force_vectors, contact_points, load_family, support_conditioning
from transfer_planner.human.posture import ANATOMICAL_RANGES, posture_to_q
from transfer_planner.planning.nlp import PlanNLP
from transfer_planner.planning.problem import POSTURE
from transfer_planner.planning.result import PlanOptimum


def verify_plan(nlp: PlanNLP, plan: PlanOptimum, closure=None, *, model: str = "nominal") -> dict[str, float]:
    """Smallest margin of every constraint group, re-evaluated with numpy (name → margin, physical).

    Equations report minus their largest residual.

    Parameters
    ----------
    nlp : PlanNLP
    plan : PlanOptimum
    closure : LoadClosure, optional
        Re-check with the loads this closure picks (e.g. the reference recruitment model,
        ``human.recruitment.ReferenceRecruitment``) instead of the plan's squeeze: every load
        constraint then tells whether the plan also holds for the surrogate's teacher, and
        ``closure`` reports ``-max |s_plan - s_closure|`` (N).
    model : str
        Which of ``nlp.models`` to re-check (``nominal`` or a robust variant's name); the names
        returned are without the ``@<variant>`` suffix.
    """
    problem = nlp.problem
    names = [m.name for m in nlp.models]
    if model not in names:
        raise KeyError(f"model {model!r} not in {names}")
    lm = nlp.models[names.index(model)]
    human, mg, K = lm.human, lm.mg, problem.n_knots
    s_plan = plan.squeeze_N if model == "nominal" else plan.variant_squeeze_N[model]
    peak_plan = plan.peak_back_force_N if model == "nominal" else plan.variant_peak_back_force_N[model]
    P = plan.posture_rad
    q = posture_to_q(P[:, 0], P[:, 1], P[:, 2], P[:, 3], plan.hip_m[:, 0], plan.hip_m[:, 1])
    zeros = np.zeros_like(q)
    d_b, d_t = plan.d_back_m, plan.d_thigh_m
    family = load_family(human, q, zeros, zeros, d_b, d_t)
    out: dict[str, float] = {}
    query = LoadQuery(q=q, qd=zeros, qdd=zeros, d_b=np.full(K, d_b), d_t=np.full(K, d_t), mu=lm.mu)
    squeeze = s_plan
    if closure is not None:
        squeeze = np.asarray(closure.squeeze_N(human, query, family), dtype=float)
    loads = family.at(squeeze)
    if closure is not None:
        out["closure"] = -float(np.max(np.abs(s_plan - squeeze)))
    elif lm.closure_kind == "friction_ratio":
        from transfer_planner.human.closures import FrictionRatio

        out["closure"] = -float(np.max(np.abs(FrictionRatio(*lm.friction_ratio).residual(human, query, family, s_plan))))
    elif lm.patient_mode == "passive":
        out["closure"] = -float(np.max(np.abs(PassiveHip().residual(human, query, family, s_plan))))
    if lm.closure_kind == "network":
        from transfer_planner.surrogate.closure import SurrogateClosure

        surrogate = SurrogateClosure(lm.weights)
        if closure is None:
            res = surrogate.residual(human, query, family, s_plan)
            out["closure"] = -float(np.max(np.abs(res))) * (mg if lm.weights.output == "squeeze_bw" else 1.0)
        dom = nlp.domain  # recorded training domain, or the legacy generator ranges (planning.domain)
        values = {"alpha_rad": P[:, 0], "theta_h_rad": P[:, 1], "theta_k_rad": P[:, 2], "theta_n_rad": P[:, 3],
                  "d_back_m": np.array([d_b]), "d_thigh_m": np.array([d_t])}
        out["surrogate/domain[box]"] = float(min(np.min(np.minimum(values[k] - lo, hi - values[k])) for k, (lo, hi) in dom.box.items()))
        viol = surrogate.domain_violations(human, query)  # the surrogate's own check (recorded domains only)
        out["surrogate/domain[recorded]"] = -max([max(v.low - v.value, v.value - v.high) for v in viol], default=0.0)
        rules = [np.min(P[:, 1] - P[:, 0] - dom.thigh_elevation[0]), np.min(dom.thigh_elevation[1] - (P[:, 1] - P[:, 0])),
                 np.min(dom.max_hip_minus_knee - (P[:, 1] - P[:, 2]))]
        if dom.min_conditioning > 0:
            rules.append(np.min(support_conditioning(human, q, d_b, d_t) - dom.min_conditioning))
        out["surrogate/domain"] = float(min(rules))
    eta = (1.0 - problem.friction_safety_margin) * lm.mu
    for region, N, f in (("back", loads.N_back, loads.f_back), ("thigh", loads.N_thigh, loads.f_thigh)):
        out[f"contact/{region}/normal_min"] = float(np.min(N - problem.N_min_N))
        out[f"contact/{region}/friction"] = float(np.min(eta * N - np.abs(f)))
    surf = human.surfaces
    for region, N, L in (("back", loads.N_back, surf.back_width_m), ("thigh", loads.N_thigh, surf.thigh_width_m)):
        peak = np.asarray(lm.pressure.evaluate(region, N, L).peak_Pa)
        out[f"contact/{region}/pressure[Pa]"] = float(np.min(problem.pressure_limit_Pa[region] - peak))
    out["objective/peak_back"] = float(peak_plan - np.max(loads.N_back))
    out["contact/back/peak_N"] = float(np.max(loads.N_back))
    S_flex, S_ext = hip_strength_Nm(human.sex, human.age_group, human.mass_kg, human.height_m)
    active = loads.M_hip - passive_hip_moment_Nm(P[:, 1], P[:, 2])
    frac = problem.strength_fraction
    out["human/hip/strength"] = float(np.min(np.minimum(frac * S_flex - active, active + frac * S_ext)))
    if lm.patient_mode == "passive" and lm.closure_kind == "passive" and model == "nominal":
        from transfer_planner.human.mechanics import _numpy_lever_arms
        from transfer_planner.planning.nlp import PASSIVE_DEAD_POINT_MARGIN_RAD, dead_point_side

        (rbx, rbz), (rtx, rtz) = _numpy_lever_arms(human, q, d_b, d_t)  # signed conditioning from the lever arms
        signed = (rbx * rtz - rbz * rtx) / (np.hypot(rbx, rbz) * np.hypot(rtx, rtz))
        out["human/passive/dead_point"] = float(np.min(dead_point_side(problem) * signed - math.sin(PASSIVE_DEAD_POINT_MARGIN_RAD)))
    joint = []
    for i, name in enumerate(POSTURE):
        r = ANATOMICAL_RANGES[name]
        joint.append(np.min(np.minimum(P[:, i] - math.radians(r.low_deg), math.radians(r.high_deg) - P[:, i])))
    out["human/joint_range"] = float(min(joint))
    out["carry/posture_range"] = float(min(min(P[-1, i] - lo, hi - P[-1, i]) for i, (lo, hi) in
                                           enumerate(problem.carry_ranges[n] for n in POSTURE)))
    out["start/posture"] = -float(np.max(np.abs(P[0] - np.asarray(problem.start_posture))))
    bounds = problem.contact_bounds_m
    out["contact/bounds"] = float(min(d_b - bounds["d_back"][0], bounds["d_back"][1] - d_b, d_t - bounds["d_thigh"][0],
                                      bounds["d_thigh"][1] - d_t))
    steps = [problem.max_step["posture"] - np.max(np.abs(np.diff(P, axis=0)))]
    if problem.with_robot:
        steps.append(problem.max_step["hip"] - np.max(np.abs(np.diff(plan.hip_m, axis=0))))
        active_j = list(nlp.layout.active_joints)
        steps.append(problem.max_step["joint"] - np.max(np.abs(np.diff(plan.q_robot[:, active_j], axis=0))))
        out.update(_verify_robot(nlp, plan, q, loads))
    out["path/continuity"] = float(min(steps))
    return out


def _verify_robot(nlp: PlanNLP, plan: PlanOptimum, q: np.ndarray, loads) -> dict[str, float]:
    from transfer_planner.robot.ik import contact_normals
    from transfer_planner.robot.kinematics import frame_poses
    from transfer_planner.robot.loads import PadLoad, joint_loads

    problem = nlp.problem
    placement, robot = problem.placement, problem.placement.robot
    hs = placement.head_side
    p_back, p_thigh = contact_points(problem.human, q, plan.d_back_m, plan.d_thigh_m)
    n_back, n_thigh = contact_normals(q)
    F_back, F_thigh = contact_force_vectors(q, loads)
    contacts = {"back": (p_back, n_back, F_back), "thigh": (p_thigh, n_thigh, F_thigh)}
    out: dict[str, list] = {}

    def put(name, value):
        out.setdefault(name, []).append(float(value))

    ex = np.array([1.0, 0.0, 0.0])
    frames = [robot.pads[s].frame for s in ("left", "right")]
    for k in range(problem.n_knots):
        poses = frame_poses(robot, plan.q_robot[k], frames)
        pad_loads, bottoms = [], []
        for side, region in ((placement.back_side, "back"), (placement.thigh_side, "thigh")):
            p, R = poses[robot.pads[side].frame]
            point, normal, F = contacts[region]
            s_w = placement.to_world(point[k, 0], point[k, 1])
            n_w = np.array([0.0, hs * normal[k, 0], normal[k, 1]])
            radius = robot.pads[side].radius_m
            axis = R[:, 0]
            foot = p + ((s_w - p) @ axis) * axis
            # pad pose: axis along world x, and the pad surface tangent to the body at the contact
            put(f"robot/{side}/pad_pose", -np.linalg.norm(np.cross(axis, ex)))
            put(f"robot/{side}/pad_pose", -np.linalg.norm((s_w - foot) - (-radius * n_w)))
            put(f"robot/{side}/forearm_forward", axis @ ex - 0.5)
            half = 0.5 * robot.pads[side].length_m - placement.pad_margin_m
            put(f"robot/{side}/pad_contact", half - abs((p - (s_w + radius * n_w)) @ ex))
            bottom = p[2] - radius
            bottoms.append(bottom)
            put("bed/clearance", bottom - problem.bed_height_m - problem.bed_clearance_m)
            pad_loads.append(PadLoad(side=side, force_N=(0.0, -hs * F[k, 0], -F[k, 1]), point_world_m=tuple(s_w)))
        if k == 0:
            put("bed/start_lift", problem.start_lift_m - (0.5 * sum(bottoms) - problem.bed_height_m - problem.bed_clearance_m))
        report = joint_loads(robot, plan.q_robot[k], pad_loads)
        for name, u in report.utilization.items():
            parts = name.split("/")  # robot/<group>/<joint>/torque or robot/<group>/<pair>/motor_torque
            put(f"robot/{parts[1]}/{parts[-1]}[utilization]", 1.0 - u)
        for j in list(nlp.layout.active_joints):
            group = robot.group_of(robot.joint_names[j])
            put(f"robot/{group}/q_limits", min(plan.q_robot[k, j] - robot.lower[j], robot.upper[j] - plan.q_robot[k, j]))
    return {name: min(values) for name, values in out.items()}
