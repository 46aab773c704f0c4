"""MuJoCo replay of the default transfer (issue 15, "An independent physics replay"): the numbers.

    PYTHONPATH=src OMP_NUM_THREADS=1 python benchmarks/bench_replay.py [--rate-hz 50] [--timestep 1e-3]

The model is ``tests/mujoco_replay.py`` (its docstring: pads driven kinematically by the package's
forward kinematics, the person a free 4-link body with the package's links, soft mattress and
seat). Prints, for the cooperative patient (the planner's joint moments, knee/neck servo), the
position-servo patient and the passive patient (Riener & Edrich hip):

* pad loads vs the planner per carried segment, each replayed from rest at the planned state at
  its start (max over the segment's control samples of |F_replay − F_plan| / |F_plan|, per pad,
  and its normal / tangential parts), plus the carry replayed continuously from the lift-off;
  with the pads turning about their axes as the robot's forearms do (FK) and rolling with the skin;
* the start: the person released in the planner's lying pose, where they come to rest (hip drop,
  mattress sag and effective stiffness, contacts);
* the end: release height, the end pose against the planned seat place, the contact census
  (replayed from rest at the retreat's start, i.e. the planned release pose; from the set-down's
  start; and continuously from the lift-off), without and with the chair's backrest;
* the replay's wall time against the simulated time (real-time factor) and, as the baseline in
  the same run, MuJoCo's bare ``mj_step`` loop over the same number of steps.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))

import mujoco  # noqa: E402

import mujoco_replay as mr  # noqa: E402

CARRIED = ("lift_off", "hold", "posture_adjustment", "base_travel", "set_down")


def _errors_line(e: dict) -> str:
    return "  ".join(f"{r}: {d['vector']:.3f} (N {d['normal']:.3f}, f {d['tangential']:.3f})" for r, d in e.items())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rate-hz", type=float, default=50.0)
    ap.add_argument("--timestep", type=float, default=1e-3)
    args = ap.parse_args(argv)
    t0 = time.perf_counter()
    planned = mr.plan_transfer(rate_Hz=args.rate_hz)
    print(f"plan + transfer: {time.perf_counter() - t0:.1f} s; segments: "
          + ", ".join(f"{s.name} {s.t_start_s:.2f}-{s.t_end_s:.2f}" for s in planned.trajectory.segments))
    loads = mr.planner_loads(planned)
    for patient in ("cooperative", "servo", "passive"):
        print(f"\n== {patient} patient")
        seg0, seg1 = planned.segment("lift_off"), planned.segment("base_travel")
        for spin in ("fk", "rolling"):
            st = mr.ReplaySettings(patient=patient, timestep_s=args.timestep, record_every=1, after_s=0.0, pad_spin=spin)
            print(f"  pads turning about their axes: {'as the forearms do (FK)' if spin == 'fk' else 'rolling with the skin'}")
            for name in CARRIED:
                seg = planned.segment(name)
                rep = mr.replay(planned, seg.t_start_s, seg.t_end_s, st, loads=loads)
                e = mr.relative_errors(mr.control_period_means(rep, planned, (name,)))
                print(f"    {name:20s} from rest at its start: {_errors_line(e)}")
            rep = mr.replay(planned, seg0.t_start_s, seg1.t_end_s, st, loads=loads)
            for name in mr.CARRY_SEGMENTS:
                e = mr.relative_errors(mr.control_period_means(rep, planned, (name,)))
                print(f"    {name:20s} continuous from lift-off: {_errors_line(e)}")
        st = mr.ReplaySettings(patient=patient, timestep_s=args.timestep, record_every=1, after_s=0.0)
        rep = mr.replay(planned, seg0.t_start_s, seg1.t_end_s, st, loads=loads)
        A = rep.arrays()
        on = A["phase"] == "replay"
        ang_plan = mr.posture_angles(np.array([planned.trajectory.q[min(int(round(t * planned.trajectory.rate_Hz)),
                                                                          planned.trajectory.n - 1), planned.trajectory.layout.human]
                                               for t in A["t_s"][on]]))
        dev = np.degrees(np.max(np.abs(A["angles"][on] - ang_plan), axis=0))
        print(f"  posture deviation from the plan, lift-off..base travel: hip {dev[0]:.1f}, knee {dev[1]:.1f}, neck {dev[2]:.1f} deg")
        und = {k: f"{v[0]:.2f}-{v[1]:.2f} s, max depth {v[2] * 1e3:.1f} mm" for k, v in mr.undeclared_contacts(rep).items()}
        print(f"  undeclared contacts lift-off..base travel: {und or 'none'}")
        rep_b = mr.replay(planned, seg0.t_start_s, seg1.t_end_s, mr.ReplaySettings(patient=patient, timestep_s=args.timestep,
                                                                                   backrest=True), loads=loads)
        und = {k: f"{v[0]:.2f}-{v[1]:.2f} s, max depth {v[2] * 1e3:.1f} mm" for k, v in mr.undeclared_contacts(rep_b).items()}
        print(f"  with the chair's backrest, undeclared contacts lift-off..base travel: {und or 'none'}")
        for start, kw in (("retreat", {}), ("retreat", {"backrest": True}), ("set_down", {}), ("lift_off", {}),
                          ("lift_off", {"pad_axial": "planned"})):
            end = mr.replay_to_end(planned, mr.ReplaySettings(patient=patient, timestep_s=args.timestep, **kw), start=start)
            label = f"from rest at the {start} start" + "".join(f", {k}={v}" for k, v in kw.items())
            print(f"  end, {label}: release: lowest body surface {end.release_gap_m:.3f} m above the seat, hip "
                  f"{end.release_hip_above_seat_m:.3f} m above it; after the retreat + {mr.ReplaySettings().after_s:g} s: hip "
                  f"offset from the planned seat place (x, y, z) {np.round(end.hip_offset_m, 3).tolist()} m (|.| "
                  f"{np.linalg.norm(end.hip_offset_m):.3f}); trunk alpha {math.degrees(end.alpha_rad):.1f} deg; hip/knee/neck "
                  f"{np.round(np.degrees(end.angles_rad), 1).tolist()} deg; hip speed {end.max_speed_m_s:.3f} m/s; touching at "
                  f"the end: {', '.join(end.touching) or 'nothing'}")
            und = {k: f"{v[0]:.2f}-{v[1]:.2f} s, max depth {v[2] * 1e3:.1f} mm" for k, v in end.undeclared.items()}
            print(f"      undeclared contacts: {und or 'none'}")
        if patient == "cooperative":
            start, rested = mr.rest_on_mattress(planned, mr.ReplaySettings(timestep_s=args.timestep))
            ap = mr.approach_from_rest(planned, rested, mr.ReplaySettings(timestep_s=args.timestep))
            print(f"\n  start: planned lying pose {start.planned_gap_m:.3f} m above the mattress; the hip drops "
                  f"{start.hip_drop_m:.3f} m to rest; mattress sag {start.sag_m * 1e3:.1f} mm, effective stiffness "
                  f"{start.stiffness_N_m / 1e3:.1f} kN/m; support {start.support_N:.1f} N of {start.weight_N:.1f} N; "
                  f"hip speed {start.max_speed_m_s:.4f} m/s; trunk alpha {math.degrees(start.alpha_rad):.1f} deg; "
                  f"touching: {', '.join(start.contacts)}")
            print(f"  approach + insertion from that rest: the robot moves the hip up to {ap['hip_displacement_m']:.3f} m; "
                  f"undeclared contacts {ap['undeclared'] or 'none'}")
    # wall time: the full replay lift-off .. retreat + after_s against bare mj_step on the same model
    st = mr.ReplaySettings(timestep_s=args.timestep)
    t_a, t_b = planned.segment("lift_off").t_start_s, planned.segment("retreat").t_end_s
    w0 = time.perf_counter()
    rep = mr.replay(planned, t_a, t_b, st, loads=loads)
    wall = time.perf_counter() - w0
    n_steps = int(round((t_b - t_a + st.settle_s + st.after_s) / st.timestep_s))
    sc = mr.build_scene(planned, st)
    tr = planned.trajectory
    i0 = int(round(t_a * tr.rate_Hz))
    mr.set_person(sc, tr.q[i0, tr.layout.human])
    w1 = time.perf_counter()
    mujoco.mj_step(sc.m, sc.d, nstep=n_steps)
    bare = time.perf_counter() - w1
    sim = n_steps * st.timestep_s
    print(f"\nwall time: replay {wall:.2f} s for {sim:.2f} s simulated ({n_steps} steps of {st.timestep_s * 1e3:g} ms; "
          f"real-time factor {sim / wall:.1f}); bare mj_step loop {bare:.2f} s; replay / bare = {wall / bare:.1f} "
          f"(the difference is the Python driving: pad poses, joint torques, contact readout)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
