"""Clearances of a planned transfer along its ``trajectory.csv``, and how long the dense check takes.

    PYTHONPATH=src python -m transfer_planner plan scenarios/forces_default.yaml --out /tmp/h6out
    PYTHONPATH=src OMP_NUM_THREADS=1 python benchmarks/bench_world_clearance.py scenarios/forces_default.yaml /tmp/h6out/trajectory.csv

Prints (1) the time of ``world.clearance.trajectory_clearances`` over every sample against the
baseline of one ``world.distance.clearances`` call per sample (a new GeometryModel each time), on
the same samples; (2) the robot's self pairs, robot ↔ a bed and robot ↔ a stand-in person;
(3) the world check of ``plan``/``verify`` (``world.check.check_transfer_world``: the scenario's
bed, chair and floor, the person's volume, every standard pair): its total time, the person's shapes
for every sample (``world.body.body_motion``, vectorized) against ``world.body.body_shapes`` per
sample (the baseline), and the dense distances with the broad phase against every pair at every
sample (the baseline), in the same run.

The world here is a stand-in until the scenario describes it (issue 15 §1-2):

* bed: a box whose top is ``bed.surface_height_m``, 0.90 m wide (x) and 2.00 m long (y), centred on
  ``bed.hip_robot_m``; two variants, solid to the floor and a frame slab with 0.30 m clear beneath.
* person: four capsules along the planner's links (hip–knee, knee–foot, hip–neck, neck–head top)
  in the patient plane of the trajectory, radii: thigh ``e_thigh`` and upper body ``e_back`` (the
  contact-surface offsets the mechanics uses, so the pads touch their surfaces), shank 0.05 m,
  head 0.08 m. The capsules are as deep as they are wide: the real trunk is wider and deeper, so
  penetrations found here are lower bounds.
* declared contacts: each pad ↔ the link it supports (the whole transfer), the person ↔ the bed
  until the end of lift-off.
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from transfer_planner.case import prepare_case
from transfer_planner.scenario import load_scenario
from transfer_planner.timing.csvio import read_trajectory
from transfer_planner.world.collision import DeclaredContact, ShapePair, robot_collision_model, robot_self_pairs
from transfer_planner.world.clearance import robot_samples, trajectory_clearances
from transfer_planner.world.distance import clearances
from transfer_planner.world.shapes import Box, Capsule, Pose, Shape, pose_from_axis

BED_WIDTH_M, BED_LENGTH_M, BED_CLEARANCE_M = 0.90, 2.00, 0.30
SHANK_RADIUS_M, HEAD_RADIUS_M = 0.05, 0.08


def bed_shapes(scenario) -> tuple[list[Shape], list[Shape]]:
    hx, hy = scenario.bed.hip_robot_m
    top = scenario.bed.surface_height_m
    solid = Shape("bed.solid", Box((BED_WIDTH_M / 2, BED_LENGTH_M / 2, top / 2)), Pose(translation_m=[hx, hy, top / 2]))
    slab_h = (top - BED_CLEARANCE_M) / 2
    slab = Shape("bed.frame", Box((BED_WIDTH_M / 2, BED_LENGTH_M / 2, slab_h)),
                 Pose(translation_m=[hx, hy, BED_CLEARANCE_M + slab_h]))
    return [solid], [slab]


def person_shapes_fn(human, scenario, trajectory):
    """``t -> four capsules`` of the stand-in person at the trajectory's patient coordinates."""
    hx, hy = scenario.bed.hip_robot_m
    side = scenario.robot.head_side
    qh = trajectory.q[:, trajectory.layout.n_robot:]
    offset = trajectory.plane_offset_m if trajectory.plane_offset_m is not None else np.zeros((trajectory.n, 3))
    L = {name: getattr(human, name).length_m for name in ("thigh", "shank", "upper_body", "head")}
    radius = {"thigh": human.surfaces.e_thigh_m, "upper_body": human.surfaces.e_back_m,
              "shank": SHANK_RADIUS_M, "head": HEAD_RADIUS_M}
    rate = trajectory.rate_Hz

    def world(i, x, z):
        return np.array([hx, hy + side * x, z]) + offset[i]

    def at(t_s: float):
        i = int(round(t_s * rate))
        x, z, p3, p1, p2, p4 = qh[i]
        u = {k: np.array([np.cos(a), np.sin(a)]) for k, a in (("3", p3), ("1", p1), ("2", p2), ("4", p4))}
        hip = np.array([x, z])
        knee = hip + L["thigh"] * u["1"]
        foot = knee + L["shank"] * u["2"]
        neck = hip + L["upper_body"] * u["3"]
        top = neck + L["head"] * u["4"]
        out = []
        for name, a, b in (("thigh", hip, knee), ("shank", knee, foot), ("upper_body", hip, neck), ("head", neck, top)):
            pa, pb = world(i, *a), world(i, *b)
            r = radius[name]
            out.append(Shape(f"person.{name}", Capsule(r, 0.5 * float(np.linalg.norm(pb - pa))), pose_from_axis(pa, pb)))
        return out

    return at


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenario")
    ap.add_argument("trajectory")
    ap.add_argument("--baseline-samples", type=int, default=100)
    args = ap.parse_args(argv)
    scenario = load_scenario(args.scenario)
    case = prepare_case(scenario)
    robot = case.robot
    traj = read_trajectory(args.trajectory, robot)
    t, q = robot_samples(traj, robot)
    solid, slab = bed_shapes(scenario)
    person = person_shapes_fn(case.human, scenario, traj)
    rc = robot_collision_model(robot)
    self_pairs = robot_self_pairs(robot)
    person_names = [s.name for s in person(0.0)]
    world = solid + slab
    pairs = list(self_pairs)
    pairs += [ShapePair(r, w.name) for r in rc.names for w in world]
    pairs += [ShapePair(r, p) for r in rc.names for p in person_names]
    pairs += [ShapePair(p, w.name) for p in person_names for w in world]
    lift_end = next(s.t_end_s for s in traj.segments if s.name == "lift_off")
    back, thigh = ("left", "right") if scenario.robot.head_side == 1 else ("right", "left")
    declared = [DeclaredContact(ShapePair(f"robot.{robot.pads[back].frame}", "person.upper_body")),
                DeclaredContact(ShapePair(f"robot.{robot.pads[thigh].frame}", "person.thigh"))]
    declared += [DeclaredContact(ShapePair(p, w.name), to_s=lift_end) for p in person_names for w in world]

    t0 = time.perf_counter()
    person_samples = [person(float(ti)) for ti in t]
    shapes_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    report = trajectory_clearances(robot, t, q, person_samples, world, pairs, declared)
    dense_s = time.perf_counter() - t0
    idx = np.linspace(0, t.size - 1, min(args.baseline_samples, t.size)).astype(int)
    t0 = time.perf_counter()
    for i in idx:
        clearances(q[i], person_samples[i], world, pairs, robot=robot, declared=declared, t_s=float(t[i]))
    base_per_sample = (time.perf_counter() - t0) / idx.size
    n_pairs = len(report.pairs)
    print(f"samples {t.size} ({t[-1]:.2f} s), pairs {n_pairs} ({len(self_pairs)} robot self)")
    print(f"stand-in person shapes for every sample: {shapes_s:.2f} s (not counted below)")
    print(f"dense check (trajectory_clearances): {dense_s:.2f} s = {1e3 * dense_s / t.size:.3f} ms/sample")
    print(f"baseline (clearances per sample, new scene): {1e3 * base_per_sample:.3f} ms/sample "
          f"-> ratio baseline/dense {base_per_sample * t.size / dense_s:.1f}")

    def show(title, keep):
        rows = [h for h in report.checked if keep(h)]
        rows.sort(key=lambda h: h.min_distance_m)
        print(f"\n{title}: {len(rows)} pairs; closest:")
        for h in rows[:8]:
            i = int(np.argmin(np.where(~report.declared[:, report.pairs.index(h.pair)],
                                       report.distances_m[:, report.pairs.index(h.pair)], np.inf)))
            print(f"  {h.name:60s} min {100 * h.min_distance_m:7.1f} cm at t = {h.time_min_s:6.2f} s ({traj.segments[traj.segment_index()[i]].name})")

    show("robot self", lambda h: h.pair.a.startswith("robot.") and h.pair.b.startswith("robot."))
    show("robot <-> bed (solid to the floor)", lambda h: h.pair.b == "bed.solid" and h.pair.a.startswith("robot."))
    show("robot <-> bed frame (0.30 m clear beneath)", lambda h: h.pair.b == "bed.frame" and h.pair.a.startswith("robot."))
    show("robot <-> stand-in person", lambda h: h.pair.a.startswith("robot.") and h.pair.b.startswith("person."))
    show("stand-in person <-> bed (after lift-off)", lambda h: h.pair.a.startswith("person."))
    print("\ndeclared contacts:")
    for h in report.contacts:
        print(f"  {h.name:60s} min {100 * h.min_distance_m:7.1f} cm at t = {h.time_min_s:6.2f} s over {h.n_samples} samples")
    bench_world_check(case, traj, robot)
    return 0


def bench_world_check(case, traj, robot) -> None:
    """(3) of the module docstring."""
    from transfer_planner.world.body import body_shapes
    from transfer_planner.world.check import BROAD_PHASE_MARGIN_M, check_transfer_world, person_motion
    from transfer_planner.world.collision import standard_pairs
    from transfer_planner.world.scene import build_scene

    clearance = case.scenario.limits.world_clearance_m
    t0 = time.perf_counter()
    w = check_transfer_world(case, traj, robot, clearance_m=clearance)
    check_s = time.perf_counter() - t0
    print(f"\nworld check (check_transfer_world, {w.n_pairs} pairs, {w.n_samples} samples): {check_s:.2f} s")
    t0 = time.perf_counter()
    motion = person_motion(case.human, case.scenario, traj)
    motion_s = time.perf_counter() - t0
    scene = build_scene(case.scenario)
    plane = scene.plane
    qh = traj.q[:, robot.n_dof:]
    t0 = time.perf_counter()
    per_sample = [body_shapes(case.human, qh[i], plane) for i in range(traj.n)]
    shapes_s = time.perf_counter() - t0
    print(f"  person shapes, every sample: body_motion {1e3 * motion_s:.1f} ms; baseline body_shapes per sample "
          f"{shapes_s:.2f} s -> ratio {shapes_s / motion_s:.0f}")
    t, q = robot_samples(traj, robot)
    pairs = standard_pairs(robot, per_sample[0], scene.shapes)
    t0 = time.perf_counter()
    trajectory_clearances(robot, t, q, motion, scene.shapes, pairs, broad_phase_m=clearance + BROAD_PHASE_MARGIN_M)
    broad_s = time.perf_counter() - t0
    t0 = time.perf_counter()
    trajectory_clearances(robot, t, q, motion, scene.shapes, pairs)
    every_s = time.perf_counter() - t0
    print(f"  dense distances: broad phase {broad_s:.2f} s; baseline every pair at every sample {every_s:.2f} s "
          f"-> ratio {every_s / broad_s:.1f}")
    print(f"  {w.message}")
    for line in w.summary_lines(8):
        print(f"  {line}")


if __name__ == "__main__":
    sys.exit(main())
