"""Figures of a transfer trajectory (matplotlib, Agg, PNG, written atomically).

* ``joints_figure``: every robot joint's position and velocity over time, the phases shaded and
  named (prismatic base joints in m and m/s, the others in rad and rad/s, separate panels);
* ``contacts_figure``: the dynamic peak pressure at the back and thigh contacts and the friction
  utilization ``|f| / (mu N)`` of both over time (carried samples; ``transfer.contact_series``),
  with the limits drawn.

A trajectory that failed verification carries "REJECTED" in the title.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from transfer_planner.io import pyplot, write_png_atomic
from transfer_planner.timing.transfer import PHASES, contact_series

__all__ = ["contacts_figure", "joints_figure"]

_SHADES = ("#f2f2f2", "#ffffff")




def _phases(ax, trajectory, label: bool) -> None:
    spans = {}
    for s in trajectory.segments:
        lo, hi = spans.get(s.phase, (s.t_start_s, s.t_end_s))
        spans[s.phase] = (min(lo, s.t_start_s), max(hi, s.t_end_s))
    for k, phase in enumerate(p for p in PHASES if p in spans):
        lo, hi = spans[phase]
        ax.axvspan(lo, hi, color=_SHADES[k % 2], zorder=0)
        if label and hi > lo:
            ax.text(0.5 * (lo + hi), 1.01, str(PHASES.index(phase) + 1), transform=ax.get_xaxis_transform(), ha="center",
                    va="bottom", fontsize=8)


def _phase_key(fig) -> None:
    key = "   ".join(f"{k + 1} {p.replace('_', ' ')}" for k, p in enumerate(PHASES))
    fig.text(0.5, 0.005, f"phases: {key}", ha="center", va="bottom", fontsize=8)


def joints_figure(path, trajectory, robot, *, rejected: bool = False) -> Path:
    """Joint positions and velocities over time (module docstring)."""
    plt = pyplot()
    t = trajectory.t_s
    prism = np.array([k == "prismatic" for k in robot.joint_types])
    groups = [("revolute joints", ~prism, "rad"), ("base (prismatic)", prism, "m")]
    groups = [g for g in groups if np.any(g[1])]
    fig, axes = plt.subplots(2, len(groups), figsize=(7.5 * len(groups), 8.5), sharex=True, squeeze=False)
    labels = [robot.joint_label(j) for j in robot.joint_names]
    for c, (title, mask, unit) in enumerate(groups):
        idx = np.flatnonzero(mask)
        for r, (data, name, u) in enumerate(((trajectory.q, "position", unit), (trajectory.qd, "velocity", f"{unit}/s"))):
            ax = axes[r, c]
            _phases(ax, trajectory, r == 0)
            for j in idx:
                moving = np.ptp(trajectory.q[:, j]) > 1e-9
                ax.plot(t, data[:, j], lw=1.1, label=labels[j] if moving else None)
            ax.set_ylabel(f"{name} ({u})")
            ax.grid(alpha=0.3)
            if r == 1:
                ax.set_xlabel("time (s)")
        axes[0, c].set_title(title, pad=16)
        handles, _ = axes[0, c].get_legend_handles_labels()
        if handles:
            axes[0, c].legend(fontsize=6, ncol=2, loc="best")
    head = f"Transfer trajectory: {trajectory.duration_s:.2f} s at {trajectory.rate_Hz:g} Hz"
    fig.suptitle(("REJECTED (fails verification): " if rejected else "") + head, fontsize=11)
    fig.tight_layout(rect=(0, 0.025, 1, 1))
    _phase_key(fig)
    return write_png_atomic(fig, Path(path), dpi=110)


def contacts_figure(path, trajectory, human, *, rejected: bool = False) -> Path:
    """Dynamic contact pressure and friction utilization over time with the limits (module docstring)."""
    plt = pyplot()
    c = contact_series(trajectory, human)
    t = c["t_s"]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(9, 7), sharex=True)
    for ax in (a1, a2):
        _phases(ax, trajectory, ax is a1)
        ax.grid(alpha=0.3)
    colours = {"back": "tab:blue", "thigh": "tab:orange"}
    for region, col in colours.items():
        a1.plot(t, c[f"pressure_{region}_kPa"], color=col, lw=1.3, label=f"{region} peak pressure")
        a1.axhline(c[f"pressure_limit_{region}_kPa"][0], color=col, ls="--", lw=1.0, label=f"{region} limit")
        a2.plot(t, c[f"friction_{region}"], color=col, lw=1.3, label=f"{region}")
    a2.axhline(c["friction_limit"][0], color="k", ls="--", lw=1.0, label="limit 1 - safety margin")
    a1.set_ylabel("dynamic peak pressure (kPa)")
    a2.set_ylabel("friction utilization |f| / (mu N)")
    a2.set_xlabel("time (s)")
    a1.legend(fontsize=7, loc="best")
    a2.legend(fontsize=7, loc="best")
    title = "Contacts while carried (D'Alembert loads, quasi-static closure)"
    fig.suptitle(("REJECTED (fails verification): " if rejected else "") + title, fontsize=11)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    _phase_key(fig)
    return write_png_atomic(fig, Path(path), dpi=110)
