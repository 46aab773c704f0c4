"""``transfer-planner robot show``: print the robot's joints and limits and save a picture of it."""

from __future__ import annotations

import argparse
import logging
from pathlib import Path

import numpy as np

from transfer_planner.errors import InputError, check_range
from transfer_planner.io import OutputDir

logger = logging.getLogger(__name__)


def register(subparsers) -> None:
    """Add the ``robot`` sub-command (with its ``show`` action) to ``subparsers``."""
    parser = subparsers.add_parser("robot", help="inspect the robot model (URDF, limits, picture)")
    actions = parser.add_subparsers(dest="robot_command", required=True, metavar="ACTION")
    show = actions.add_parser("show", help="print joints and limits; save a PNG of the robot")
    show.add_argument("--urdf", default=None,
                      help="URDF file (with its .limits.yaml beside it) or a packaged robot name; "
                           "default nursing_robot")
    which = show.add_mutually_exclusive_group()
    which.add_argument("--config", default=None, help="named configuration from the side file (default home)")
    which.add_argument("--q", default=None, help="joint values v1,v2,... in rad or m, in the order printed")
    show.add_argument("--out", default=".", help="directory for the PNG (created if missing; default .)")
    show.set_defaults(func=run_show)


def _parse_q(model, text: str) -> np.ndarray:
    parts = [t for t in text.replace(" ", "").split(",") if t != ""]
    allowed = f"expected {model.n_dof} comma-separated numbers (rad or m) for {', '.join(model.joint_names)}"
    if len(parts) != model.n_dof:
        raise InputError("--q", text, allowed)
    q = np.empty(model.n_dof)
    for i, (name, part) in enumerate(zip(model.joint_names, parts)):
        unit = "m" if model.joint_types[i] == "prismatic" else "rad"
        q[i] = check_range(f"--q[{i}] ({name})", part, model.lower[i], model.upper[i], unit)
    return q


def _table(model, q, tau_g) -> str:
    head = ("#", "joint", "type", "group", "unit", "lower", "upper", "q", "vel_max", "acc_max", "jerk_max",
            "effort_max", "tau_gravity")
    rows = []
    for i, name in enumerate(model.joint_names):
        prismatic = model.joint_types[i] == "prismatic"
        rows.append((
            str(i), name, model.joint_types[i], model.group_of(name), "m" if prismatic else "rad",
            f"{model.lower[i]:.3f}", f"{model.upper[i]:.3f}", f"{q[i]:.3f}", f"{model.max_velocity[i]:.2f}",
            f"{model.max_acceleration[i]:.2f}", f"{model.max_jerk[i]:.1f}",
            f"{model.max_effort[i]:.0f} {'N' if prismatic else 'N.m'}", f"{tau_g[i]:.1f}",
        ))
    widths = [max(len(h), *(len(r[k]) for r in rows)) for k, h in enumerate(head)]
    fmt = "  ".join(f"{{:{'<' if k in (1, 2, 3, 4) else '>'}{w}}}" for k, w in enumerate(widths))
    lines = [fmt.format(*head), fmt.format(*("-" * w for w in widths))]
    lines += [fmt.format(*r) for r in rows]
    lines.append("units: vel_max rad/s or m/s, acc_max rad/s^2 or m/s^2, jerk_max rad/s^3 or m/s^3, "
                 "tau_gravity N.m or N (holding torque at q)")
    return "\n".join(lines)


def run_show(args: argparse.Namespace) -> int:
    """Handler of ``robot show``; returns the exit code."""
    import matplotlib

    matplotlib.use("Agg")
    from transfer_planner.robot.kinematics import gravity_torques
    from transfer_planner.robot.model import PACKAGED_ROBOTS, load_robot
    from transfer_planner.robot.plotting import draw_robot

    if args.urdf is not None and args.urdf not in PACKAGED_ROBOTS and not Path(args.urdf).is_file():
        raise InputError("--urdf", args.urdf, f"file not found (or name a packaged robot: {', '.join(PACKAGED_ROBOTS)})")
    model = load_robot(args.urdf)
    if args.q is not None:
        q, label = _parse_q(model, args.q), "custom"
    else:
        label = args.config or "home"
        q = model.configuration(label)
    name = f"robot_{model.name}_{label}.png"
    out = OutputDir.check(args.out, files=(name,))  # before any work; the folder appears only on success
    tau_g = gravity_torques(model, q)
    print(f"robot {model.name} ({model.urdf_path}): {model.n_dof} joints, configuration {label}")
    print(_table(model, q, tau_g))
    for side, pad in model.pads.items():
        print(f"pad {side}: frame {pad.frame}, radius {pad.radius_m:.3f} m, length {pad.length_m:.3f} m "
              f"(+x = forearm axis)")
    for pair in model.coupled_pairs:
        print(f"2R pair {pair.name}: {pair.joints[0]} + {pair.joints[1]}, "
              f"2 motors x {pair.motor_torque_Nm:g} N.m")
    fig = draw_robot(model, q, title=f"{model.name} — {label}")
    with out.staged() as stage:
        fig.savefig(stage / name, dpi=110)
    print(f"picture: {out.path / name}")
    return 0
