"""Pictures of the robot: pure functions ``(model, q) -> matplotlib Figure`` (never shown)."""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from transfer_planner.robot.kinematics import frame_poses
from transfer_planner.robot.model import SIDES, RobotModel

__all__ = ["draw_robot"]

_COLORS = {"base": "0.45", "torso": "tab:blue", "left": "tab:green", "right": "tab:red", None: "0.6"}
_VIEWS = (("side view (x-z)", 0, 2), ("front view (y-z)", 1, 2), ("top view (x-y)", 0, 1))


def _node_group(model: RobotModel, i: int):
    """Group of the nearest actuated joint at or above node ``i``."""
    while i >= 0:
        j = int(model.node_q_index[i])
        if j >= 0:
            return model.group_of(model.joint_names[j])
        i = int(model.node_parent[i])
    return None


def draw_robot(model: RobotModel, q, title: str | None = None) -> Figure:
    """Stick figure of the robot in side, front and top views.

    Parameters
    ----------
    model : RobotModel
    q : array_like, shape (n_dof,)
        Joint positions, rad or m.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure
        Three axes, metres, robot world frame (x forward, y left, z up); pads drawn as
        cylinders of their radius and length.
    """
    q = model.check_q(q)
    poses = frame_poses(model, q)
    origin = {model.root_link: np.zeros(3), **{f: p for f, (p, _) in poses.items()}}
    fig = Figure(figsize=(13, 4.8), constrained_layout=True)
    axes = fig.subplots(1, 3)
    pad_frames = {model.pads[s].frame: model.pads[s] for s in SIDES}
    for ax, (label, a, b) in zip(axes, _VIEWS):
        for i, link in enumerate(model.link_names):
            parent = int(model.node_parent[i])
            p0 = origin[model.root_link] if parent < 0 else origin[model.link_names[parent]]
            p1 = origin[link]
            # the segment belongs to the parent link; the joint marker to the joint's own group
            seg_color = _COLORS[_node_group(model, parent) if parent >= 0 else None]
            ax.plot([p0[a], p1[a]], [p0[b], p1[b]], "-", color=seg_color, lw=2.5, solid_capstyle="round")
            if model.node_types[i] != "fixed":
                ax.plot(p1[a], p1[b], "o", color=_COLORS[_node_group(model, i)], ms=5, mfc="white")
        for frame, pad in pad_frames.items():
            p, R = poses[frame]
            ends = np.array([p - 0.5 * pad.length_m * R[:, 0], p + 0.5 * pad.length_m * R[:, 0]])
            # outline of the cylinder projected on the view plane (axis ± radius, perpendicular in-plane)
            d = ends[1, [a, b]] - ends[0, [a, b]]
            if np.linalg.norm(d) < pad.radius_m:  # seen along its axis: a disc
                t = np.linspace(0.0, 2.0 * np.pi, 41)
                ax.fill(p[a] + pad.radius_m * np.cos(t), p[b] + pad.radius_m * np.sin(t),
                        color=_COLORS[pad.side], alpha=0.3, lw=1)
                continue
            n = np.array([-d[1], d[0]]) / np.linalg.norm(d) * pad.radius_m  # |d| >= radius > 0 here
            corners = np.array([ends[0, [a, b]] + n, ends[1, [a, b]] + n, ends[1, [a, b]] - n, ends[0, [a, b]] - n,
                                ends[0, [a, b]] + n])
            ax.fill(corners[:, 0], corners[:, 1], color=_COLORS[pad.side], alpha=0.3, lw=1)
        if b == 2:
            ax.axhline(0.0, color="0.3", lw=1)
        ax.set_title(label)
        ax.set_xlabel(f"{'xyz'[a]} (m)")
        ax.set_ylabel(f"{'xyz'[b]} (m)")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(True, alpha=0.3)
    fig.suptitle(title or model.name)
    return fig
