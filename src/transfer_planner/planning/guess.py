"""Deterministic, non-degenerate initial guesses of the planning NLP.

A start variant fixes where in their bounds the contacts start and where in its range the carry
posture starts (``StartVariant``); the rest follows:

* posture: straight-line interpolation from the start posture to the carry target (every linear
  domain rule holds at both ends, so it holds along the line);
* contacts: the variant's fractions of the contact bounds (narrowed to the surrogate domain);
* squeeze: the closure solved at each knot with the numpy model (squeeze weights: ``m g · net``;
  hip-moment weights and the passive hip: ``family.squeeze_for_hip_moment``, clipped to ±2 body
  weights where the hip and contacts are nearly collinear);
* hip: ``x = 0``; ``z`` from the lowest height at which both forearms clear the bed at knot 0,
  rising by ``RISE_M`` to the carry posture;
* robot: the support IK (``robot.ik.solve_pad_ik``, pad axis at contact + R n) at each knot from
  the base guess, each knot seeded with the previous knot's joints (continuation); knots it cannot
  reach keep its closest configuration — a guess need not be feasible;
* epigraph: ``t = max_k N_b / (m g) + 0.05`` (a feasible start of the epigraph, libraries.md §3.5).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from transfer_planner.human.closures import LoadQuery
from transfer_planner.human.hip import passive_hip_moment_Nm
from transfer_planner.human.mechanics import load_family
from transfer_planner.planning.geometry import contact_geometry
from transfer_planner.planning.nlp import PlanNLP
from transfer_planner.planning.problem import POSTURE

RISE_M = 0.15
"""Hip rise of the guess from knot 0 to the carry posture, m."""

GUESS_SQUEEZE_CLIP_BW = 2.0
"""Clip of the guessed squeeze, body weights."""


@dataclass(frozen=True, slots=True)
class StartVariant:
    """Where a cold start begins: fractions of the contact bounds and of the carry ranges (0–1)."""

    back_fraction: float = 0.5
    thigh_fraction: float = 0.5
    carry_fraction: float = 0.5


START_VARIANTS = (
    StartVariant(0.5, 0.5, 0.5),
    StartVariant(0.25, 0.75, 0.35),
    StartVariant(0.75, 0.3, 0.65),
    StartVariant(0.5, 0.8, 0.25),
    StartVariant(0.3, 0.4, 0.75),
)
"""The deterministic multi-start variants, in order (``PlanSettings.n_starts`` of them are used,
cycling with shifted fractions beyond five)."""


def start_variants(n: int) -> list[StartVariant]:
    """The first ``n`` start variants."""
    out = list(START_VARIANTS[:n])
    k = 0
    while len(out) < n:
        b = START_VARIANTS[k % len(START_VARIANTS)]
        shift = 0.1 * (1 + k // len(START_VARIANTS))
        out.append(StartVariant((b.back_fraction + shift) % 1.0, (b.thigh_fraction + 2 * shift) % 1.0, (b.carry_fraction + 3 * shift) % 1.0))
        k += 1
    return out


def numpy_q(Z: np.ndarray) -> np.ndarray:
    """``q`` (K, 6) from the knot matrix (rows alpha, theta_h, theta_k, theta_n, x_hip, z_hip, ...)."""
    alpha, th, tk, tn, xh, zh = Z[:6]
    phi1 = alpha + np.pi - th
    return np.stack([xh, zh, alpha, phi1, phi1 + tk, alpha + tn], -1)


def guess_squeeze_bw(nlp: PlanNLP, Z: np.ndarray, model=None) -> np.ndarray:
    """The closure's squeeze (body weights) at each knot of ``Z`` (numpy model), clipped.

    ``model``: one of ``nlp.models`` (default the nominal one)."""
    model = model or nlp.models[0]
    human, mg = model.human, model.mg
    q = numpy_q(Z)
    zeros = np.zeros_like(q)
    lay = nlp.layout
    d_b, d_t = Z[lay.z_row("d_b")], Z[lay.z_row("d_t")]
    family = load_family(human, q, zeros, zeros, d_b, d_t)
    if model.closure_kind == "friction_ratio":
        from transfer_planner.human.closures import FrictionRatio

        with np.errstate(divide="ignore", invalid="ignore"):
            s = FrictionRatio(*model.friction_ratio).squeeze_N(human, None, family)
    elif model.patient_mode == "passive":
        M = passive_hip_moment_Nm(Z[1], Z[2])
        with np.errstate(divide="ignore", invalid="ignore"):
            s = family.squeeze_for_hip_moment(M)
    else:
        from transfer_planner.surrogate.closure import SurrogateClosure

        query = LoadQuery(q=q, qd=zeros, qdd=zeros, d_b=d_b, d_t=d_t, mu=model.mu)
        with np.errstate(divide="ignore", invalid="ignore"):
            s = SurrogateClosure(model.weights).squeeze_N(human, query, family)
    s = np.where(np.isfinite(s), s, 0.0) / mg
    return np.clip(s, -GUESS_SQUEEZE_CLIP_BW, GUESS_SQUEEZE_CLIP_BW)


def base_guess(nlp: PlanNLP) -> np.ndarray:
    """``(x, y, yaw)`` of the base: fixed, or (free) the comfort pads' ``x`` in the patient plane and
    the base centred on the hip, clipped to the bounds."""
    from transfer_planner.robot.kinematics import frame_pose

    placement = nlp.problem.placement
    if placement.base_fixed is not None:
        return np.array(placement.base_fixed, dtype=float)
    robot = placement.robot
    q = robot.configuration(robot.comfort)
    q[robot.group_indices("base")] = 0.0
    pad_x = 0.5 * sum(frame_pose(robot, q, robot.pads[s].frame)[0][0] for s in ("left", "right"))
    b = np.array([placement.plane_x_m - pad_x, placement.hip_y_m, 0.0])
    bounds = np.array(placement.base_bounds)
    return np.clip(b, bounds[:, 0], bounds[:, 1])


def initial_guess(nlp: PlanNLP, variant: StartVariant = StartVariant(), *, ik_seeds=None, posture_rad=None,
                  contacts_m=None) -> np.ndarray:
    """Deterministic initial point ``x0`` of the NLP for ``variant`` (see the module docstring).

    Parameters
    ----------
    nlp : PlanNLP
    variant : StartVariant
    ik_seeds : ndarray, shape (K, n_dof), optional
        Robot configurations to seed the IK with at each knot (e.g. another start's guess).
    posture_rad : ndarray, shape (K, 4), optional
        Use this posture path instead of the straight line to the variant's carry target (not clipped).
    contacts_m : (float, float), optional
        Use these contacts ``(d_b, d_t)`` instead of the variant's fractions (not clipped).

    Returns
    -------
    ndarray, shape (n_x,)
    """
    problem, lay = nlp.problem, nlp.layout
    K = lay.n_knots
    lbx, ubx = nlp.lbx, nlp.ubx
    Z = np.zeros((lay.n_z, K))
    lam = np.linspace(0.0, 1.0, K)
    for i, name in enumerate(POSTURE):
        idx = lay.z_index(name)
        lo, hi = lbx[idx[-1]], ubx[idx[-1]]
        target = lo + variant.carry_fraction * (hi - lo)
        Z[i] = np.clip((1 - lam) * problem.start_posture[i] + lam * target, lbx[idx], ubx[idx])
    for name, frac in (("d_b", variant.back_fraction), ("d_t", variant.thigh_fraction)):
        idx = lay.z_index(name)
        Z[lay.z_row(name)] = lbx[idx[0]] + frac * (ubx[idx[0]] - lbx[idx[0]])
    if posture_rad is not None:
        Z[:4] = np.asarray(posture_rad, dtype=float).T
    if contacts_m is not None:
        Z[lay.z_row("d_b")], Z[lay.z_row("d_t")] = contacts_m
    xi, zi = lay.z_index("x_hip"), lay.z_index("z_hip")
    base = None
    if problem.with_robot:
        placement, robot = problem.placement, problem.placement.robot
        R_pad = max(robot.pads[s].radius_m for s in ("left", "right"))
        q0 = numpy_q(Z[:, :1])[0]
        geo = contact_geometry(problem.human, q0[2], q0[3], 0.0, 0.0, Z[lay.z_row("d_b"), 0], Z[lay.z_row("d_t"), 0])
        lowest = min(c[1] + R_pad * n[1] - R_pad for c, n in geo.values())  # pad bottom below the hip, m
        z0 = problem.bed_height_m + problem.bed_clearance_m - lowest + 0.5 * problem.start_lift_m
        Z[4] = 0.0
        Z[5] = np.clip(z0 + RISE_M * lam, lbx[zi], ubx[zi])
        base = base_guess(nlp)
    else:
        Z[4], Z[5] = lbx[xi], lbx[zi]
    own = [m for m in nlp.models if m.own_loads]
    for model in own:
        Z[lay.z_row(f"s_bw{model.suffix}")] = guess_squeeze_bw(nlp, Z, model)
    if problem.with_robot:
        Z[lay.q_row0:] = _robot_guess(nlp, Z, base, ik_seeds)
    x0 = np.zeros(lay.n_x)
    x0[: lay.t_index] = Z.T.ravel()
    if lay.base_free:
        x0[lay.base_index] = base
    # feasible epigraph start: t_m = max_k N_b / (m g) + 0.05 per model, then T = worst pressure + 1 %
    M = lay.n_models
    x0[lay.t_index: lay.t_index + M] = 0.0
    _, g = nlp.evaluate(x0)
    for m_i, model in enumerate(own):
        N_b = g[nlp.group(f"objective/peak_back{model.suffix}").index]  # N_b/(m g) - t with t = 0
        i = lay.t_index + m_i
        x0[i] = float(np.clip(np.max(N_b) + 0.05, lbx[i], ubx[i]))
    if lay.robust:
        x0[lay.T_index] = 0.0
        _, g = nlp.evaluate(x0)
        worst = max(np.max(g[nlp.group(f"objective/worst_peak{m.suffix}").index]) for m in nlp.models)
        x0[lay.T_index] = worst + 0.01
    if posture_rad is not None or contacts_m is not None:
        return x0
    return np.clip(x0, lbx, ubx)


def _robot_guess(nlp: PlanNLP, Z: np.ndarray, base: np.ndarray, ik_seeds) -> np.ndarray:
    """Active joints (n_active, K) from the support IK at every knot."""
    from transfer_planner.robot.ik import IKSettings, solve_pad_ik

    problem, lay = nlp.problem, nlp.layout
    placement, robot = problem.placement, problem.placement.robot
    K = lay.n_knots
    q_start = robot.configuration(robot.comfort)
    base_idx = robot.group_indices("base")
    q_start[base_idx] = base
    c, s = np.cos(base[2]), np.sin(base[2])
    R_base = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    p_base = np.array([base[0], base[1], 0.0])
    # a guess needs millimetres, not 1e-9: loose tolerances, few starts, no unreachability diagnosis
    settings = IKSettings(pad_margin_m=placement.pad_margin_m, n_starts=2, max_iter=60, tol_m=1e-5, tol_rad=1e-5,
                          diagnose=False)
    q = numpy_q(Z)
    out = np.zeros((len(lay.active_joints), K))
    prev = None
    for k in range(K):
        geo = contact_geometry(problem.human, q[k, 2], q[k, 3], q[k, 0], q[k, 1], Z[lay.z_row("d_b"), k], Z[lay.z_row("d_t"), k])
        supports, normals = {}, {}
        for side, region in ((placement.back_side, "back"), (placement.thigh_side, "thigh")):
            (cx, cz), (nx, nz) = geo[region]
            w = placement.to_world(cx, cz)
            supports[side] = R_base.T @ (w - p_base)
            n_local = R_base.T @ np.array([0.0, placement.head_side * nx, nz])
            n_local[0] = 0.0  # the IK aligns the forearm with the base x axis (exact for yaw 0)
            normals[side] = n_local / np.linalg.norm(n_local)
        seeds = [x for x in (prev, None if ik_seeds is None else ik_seeds[k]) if x is not None]
        res = solve_pad_ik(robot, supports, normals_robot=normals, q_start=q_start, settings=settings, seeds=seeds)
        prev = res.q
        out[:, k] = res.q[list(lay.active_joints)]
    return out
