"""Robot kinematics and support-pose IK throughput, against pinocchio as the named baseline.

Run: ``/work/venv/bin/python benchmarks/bench_robot.py [--repeats 5] [--n 2000] [--robot nursing_robot]``

Prints evaluations per second (median of the repeats) and the ratio to pinocchio measured in the
same run (the machine is shared and noisy: compare ratios, not absolute numbers).

* FK + Jacobian: positions, rotations and world-aligned Jacobians of both forearm pads.
  pinocchio: ``computeJointJacobians`` + ``updateFramePlacements`` + 2 × ``getFrameJacobian``;
  numpy single: ``frame_kinematics(model, q, pads)`` per configuration; numpy batch: one call
  on ``(n, n_dof)``; CasADi: ``build_kinematics_function`` called per configuration, and its
  ``map(n)`` on all columns at once.
* IK: ``solve_pad_ik`` (SLSQP + polishing) on the same reachable targets with three kinematics
  back ends: pinocchio (baseline), numpy (default), CasADi.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import pinocchio as pin

from transfer_planner.robot import build_kinematics_function, frame_kinematics, load_robot, solve_pad_ik


def _median_rate(fn, n_items, repeats):
    rates = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        rates.append(n_items / (time.perf_counter() - t0))
    return statistics.median(rates)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="nursing_robot")
    parser.add_argument("--n", type=int, default=2000, help="configurations per FK repeat")
    parser.add_argument("--n-ik", type=int, default=20, help="IK targets per repeat")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)

    model = load_robot(args.robot)
    frames = [model.pads["left"].frame, model.pads["right"].frame]
    pmodel = pin.buildModelFromUrdf(model.urdf_path)
    pdata = pmodel.createData()
    perm = np.array([pmodel.joints[pmodel.getJointId(n)].idx_q for n in model.joint_names])
    fids = [pmodel.getFrameId(f) for f in frames]
    rng = np.random.default_rng(0)
    Q = rng.uniform(model.lower, model.upper, size=(args.n, model.n_dof))
    base_xy = [j for j in model.group_indices("base") if model.joint_types[j] == "prismatic"]
    Q[:, base_xy] = rng.uniform(-1, 1, size=(args.n, len(base_xy)))  # base translation: +-1 m
    Qp = np.zeros_like(Q)
    Qp[:, perm] = Q

    def pin_kin(qp):
        pin.computeJointJacobians(pmodel, pdata, qp)
        pin.updateFramePlacements(pmodel, pdata)
        out = {}
        for f, fid in zip(frames, fids):
            M = pdata.oMf[fid]
            J = pin.getFrameJacobian(pmodel, pdata, fid, pin.LOCAL_WORLD_ALIGNED)[:, perm]  # our q order
            out[f] = (M.translation.copy(), M.rotation.copy(), J)
        return out

    t0 = time.perf_counter()
    kin_fn = build_kinematics_function(model, frames)
    build_s = time.perf_counter() - t0
    kin_map = kin_fn.map(args.n)

    def ca_kin(q):
        o = kin_fn(q)
        return {f: (np.array(o[3 * k]).ravel(), np.array(o[3 * k + 1]), np.array(o[3 * k + 2]))
                for k, f in enumerate(frames)}

    fk_rates = {
        "pinocchio (baseline)": _median_rate(lambda: [pin_kin(qp) for qp in Qp], args.n, args.repeats),
        "numpy, one config per call": _median_rate(lambda: [frame_kinematics(model, q, frames) for q in Q], args.n,
                                                   args.repeats),
        "numpy, batch of n per call": _median_rate(lambda: frame_kinematics(model, Q, frames), args.n, args.repeats),
        "casadi Function, one config per call": _median_rate(lambda: [kin_fn(q) for q in Q], args.n, args.repeats),
        "casadi Function.map(n), one call": _median_rate(lambda: kin_map(Q.T), args.n, args.repeats),
    }

    # IK targets: forearm placements the numpy IK found for random support points in the workspace
    targets = []
    while len(targets) < args.n_ik:
        x, z = rng.uniform(0.55, 0.75), rng.uniform(0.8, 1.15) * (0.8 if "small" in model.name else 1.0)
        y = rng.uniform(0.25, 0.4) * (0.8 if "small" in model.name else 1.0)
        sup = {"left": (x, y, z), "right": (x + rng.uniform(-0.05, 0.05), -y + rng.uniform(-0.05, 0.05), z)}
        if solve_pad_ik(model, sup).success:
            targets.append(sup)

    def pin_kin_q(q):
        qp = np.zeros(pmodel.nq)
        qp[perm] = q
        return pin_kin(qp)

    backends = {"pinocchio (baseline)": pin_kin_q, "numpy (default)": None, "casadi Function": ca_kin}
    ik_rates, ik_ok = {}, {}
    for name, kin in backends.items():
        ik_ok[name] = sum(solve_pad_ik(model, t, kinematics=kin).success for t in targets)
        ik_rates[name] = _median_rate(lambda: [solve_pad_ik(model, t, kinematics=kin) for t in targets],
                                      len(targets), args.repeats)

    print(f"robot {model.name}: n_dof {model.n_dof}, frames {frames}; medians of {args.repeats} repeats")
    print(f"casadi kinematics function built in {1e3 * build_s:.0f} ms")
    print(f"\nFK + Jacobian of both pads ({args.n} random configurations)")
    base = fk_rates["pinocchio (baseline)"]
    for name, r in fk_rates.items():
        print(f"  {name:40s} {r:12,.0f} evals/s   {r / base:7.3f} x pinocchio   {1e6 / r:8.1f} us/eval")
    print(f"\nsupport-pose IK ({len(targets)} reachable targets, same SLSQP driver)")
    base = ik_rates["pinocchio (baseline)"]
    for name, r in ik_rates.items():
        print(f"  {name:40s} {r:12,.1f} solves/s  {r / base:7.3f} x pinocchio   solved {ik_ok[name]}/{len(targets)}")


if __name__ == "__main__":
    main()
