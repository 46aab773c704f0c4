"""``trajectory.csv``: a ``TransferTrajectory`` as a time-major table, and the validating reader.

One row per control sample, one header row; every column name ends in its unit:

* ``t_s`` (s), ``phase``, ``segment`` (names, ``transfer.PHASES`` / ``transfer.SEGMENTS``),
  ``carried`` (``0``/``1``: the patient rides on the pads);
* ``d_back_m``, ``d_thigh_m``: the plan's contacts (constant; the verification needs them);
* ``plane_dx_m``, ``plane_dy_m``, ``plane_dz_m``: world translation of the patient plane from the
  plan's (the base travel's out-of-plane part; zero when the travel lies in the plane);
* positions ``q_<joint>_<rad|m>`` for every robot joint (``robot.joint_names`` order) and
  ``q_patient_<coord>_<m|rad>`` for the patient's ``x_hip, z_hip, phi3, phi1, phi2, phi4``, then
  the velocities ``qd_..._<rad_s|m_s>`` and the accelerations ``qdd_..._<rad_s2|m_s2>`` in the same order.

Numbers are written with 12 significant digits (round trip to 1e-12 relative). ``read_trajectory``
checks the header against the scenario's robot (exact column names and order), every value
(finite numbers; known phase and segment names; 0/1 for ``carried``), uniform sample times from 0
and constant contacts, and raises one ``InputError`` naming the file, the line and the column.
"""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path

import numpy as np

from transfer_planner.errors import InputError
from transfer_planner.timing.limits import PathLayout
from transfer_planner.timing.transfer import PHASES, SEGMENTS, Segment, TransferTrajectory

PATIENT_COORDS = (("x_hip", "m"), ("z_hip", "m"), ("phi3", "rad"), ("phi1", "rad"), ("phi2", "rad"), ("phi4", "rad"))
META = ("t_s", "phase", "segment", "carried", "d_back_m", "d_thigh_m", "plane_dx_m", "plane_dy_m", "plane_dz_m")
MAX_BYTES = 512 << 20
"""Largest trajectory file read (512 MiB; an hour at 1 kHz of the shipped robot is ~1.5 GB, far beyond any transfer)."""


def columns(robot) -> list[str]:
    """The header of a trajectory file for ``robot`` (module docstring)."""
    coords = [(name, "m" if kind == "prismatic" else "rad") for name, kind in zip(robot.joint_names, robot.joint_types)]
    coords += [(f"patient_{name}", unit) for name, unit in PATIENT_COORDS]
    out = list(META)
    for prefix, suffix in (("q", ""), ("qd", "_s"), ("qdd", "_s2")):
        out += [f"{prefix}_{name}_{unit}{suffix}" for name, unit in coords]
    return out


def to_csv_text(trajectory: TransferTrajectory, robot) -> str:
    """The file's text (module docstring)."""
    if trajectory.layout.n_robot != robot.n_dof or not trajectory.layout.with_human:
        raise InputError("trajectory.layout", trajectory.layout.n_robot, f"expected {robot.n_dof} robot joints and the patient")
    seg = trajectory.segment_index()
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns(robot))
    num = np.hstack([trajectory.q, trajectory.qd, trajectory.qdd])
    for i in range(trajectory.n):
        s = trajectory.segments[seg[i]]
        row = [f"{trajectory.t_s[i]:.12g}", s.phase, s.name, "1" if trajectory.carried[i] else "0",
               f"{trajectory.d_back_m:.12g}", f"{trajectory.d_thigh_m:.12g}"]
        row += [f"{v:.12g}" for v in trajectory.plane_offset_m[i]]
        row += [f"{v:.12g}" for v in num[i]]
        w.writerow(row)
    return buf.getvalue()


def write_trajectory(path, trajectory: TransferTrajectory, robot) -> None:
    """Write ``trajectory.csv`` atomically (``io.write_text_atomic``)."""
    from transfer_planner.io import write_text_atomic

    write_text_atomic(Path(path), to_csv_text(trajectory, robot))


def read_trajectory(path, robot) -> TransferTrajectory:
    """Read and validate a trajectory file for ``robot``; ``InputError`` (one line) on any problem."""
    p = Path(path)
    field = str(path)
    if not p.is_file():
        raise InputError(field, "not found", "a trajectory.csv written by transfer-planner plan")
    if p.stat().st_size > MAX_BYTES:
        raise InputError(field, f"{p.stat().st_size} bytes", f"at most {MAX_BYTES} bytes")
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(field, exc.__class__.__name__, "a readable UTF-8 CSV file") from None
    return parse_trajectory(text, robot, source=field)


def parse_trajectory(text: str, robot, *, source: str = "trajectory") -> TransferTrajectory:
    """``read_trajectory`` on the file's text."""
    try:
        rows = list(csv.reader(io.StringIO(text)))
    except csv.Error as exc:
        raise InputError(source, "malformed CSV", str(exc)) from None
    rows = [r for r in rows if r]
    if not rows:
        raise InputError(source, "empty file", "a header row and at least two samples")
    want = columns(robot)
    header = [h.strip() for h in rows[0]]
    if header != want:
        missing = [c for c in want if c not in header]
        extra = [c for c in header if c not in want]
        if missing or extra:
            what = f"missing {missing[0]}" if missing else f"unknown column {extra[0]}"
            raise InputError(f"{source} header", what, f"the {len(want)} columns of robot {robot.name} (timing.csvio.columns)")
        k = next(i for i, (a, b) in enumerate(zip(header, want)) if a != b)
        raise InputError(f"{source} header", f"column {k + 1} is {header[k]}", f"expected {want[k]} there (fixed column order)")
    data = rows[1:]
    if len(data) < 2:
        raise InputError(source, f"{len(data)} sample(s)", "at least two samples")
    n, m = len(data), len(want)
    phases, segs, carried = [], [], np.empty(n, bool)
    names = {s for s, _, _ in SEGMENTS}
    seg_phase = {s: p for s, p, _ in SEGMENTS}
    for i, row in enumerate(data):
        line = i + 2
        if len(row) != m:
            raise InputError(f"{source} line {line}", f"{len(row)} fields", f"{m} fields (one per header column)")
        ph, sg, ca = row[1].strip(), row[2].strip(), row[3].strip()
        if ph not in PHASES:
            raise InputError(f"{source} line {line} phase", ph, f"allowed values are {', '.join(PHASES)}")
        if sg not in names:
            raise InputError(f"{source} line {line} segment", sg, f"allowed values are {', '.join(sorted(names))}")
        if seg_phase[sg] != ph:
            raise InputError(f"{source} line {line} segment", sg, f"belongs to phase {seg_phase[sg]}, not {ph}")
        if ca not in ("0", "1"):
            raise InputError(f"{source} line {line} carried", ca, "0 or 1")
        phases.append(ph), segs.append(sg)
        carried[i] = ca == "1"
    cols = [0] + list(range(4, m))
    try:
        num = np.array([[row[k] for k in cols] for row in data], dtype=float)
    except ValueError:
        num = None
    if num is None or not np.all(np.isfinite(num)):
        for i, row in enumerate(data):  # find the first bad cell for the message
            for k in cols:
                try:
                    ok = math.isfinite(float(row[k]))
                except ValueError:
                    ok = False
                if not ok:
                    raise InputError(f"{source} line {i + 2} {want[k]}", row[k][:40], "a finite number")
    t = num[:, 0]
    dts = np.diff(t)
    if abs(t[0]) > 1e-9 or np.any(dts <= 0):
        bad = 0 if abs(t[0]) > 1e-9 else int(np.argmax(dts <= 0)) + 1
        raise InputError(f"{source} line {bad + 2} t_s", float(t[bad]), "sample times start at 0 and increase")
    dt = float(np.mean(dts))
    if np.max(np.abs(dts - dt)) > 1e-6 * max(dt, 1e-3):
        bad = int(np.argmax(np.abs(dts - dt))) + 1
        raise InputError(f"{source} line {bad + 2} t_s", float(t[bad]), f"uniform samples {dt:.6g} s apart (the control rate)")
    for j, name in ((1, "d_back_m"), (2, "d_thigh_m")):
        col = num[:, j]
        if np.any(col != col[0]) or not col[0] > 0:
            bad = int(np.argmax(col != col[0])) if np.any(col != col[0]) else 0
            raise InputError(f"{source} line {bad + 2} {name}", float(col[bad]), "one value > 0 on every row (the plan's contact)")
    dof = robot.n_dof + 6
    q, qd, qdd = (num[:, 6 + k * dof:6 + (k + 1) * dof] for k in range(3))
    segments = []
    start = 0
    for i in range(1, n + 1):
        if i == n or segs[i] != segs[start]:
            end = min(i, n - 1)
            # a boundary sample at rest on the pads is carried in both neighbours: the segment's own is the next one
            own = carried[min(start + 1, i - 1)]
            segments.append(Segment(segs[start], phases[start], float(t[start]), float(t[end]), bool(own)))
            start = i
    if len({s.name for s in segments}) != len(segments):
        dup = next(s.name for k, s in enumerate(segments) if s.name in {x.name for x in segments[:k]})
        raise InputError(f"{source} segment", dup, "each segment in one contiguous block of rows")
    return TransferTrajectory(t_s=t, q=q, qd=qd, qdd=qdd, layout=PathLayout(n_robot=robot.n_dof, with_human=True),
                              segments=tuple(segments), carried=carried, rate_Hz=1.0 / dt, d_back_m=float(num[0, 1]),
                              d_thigh_m=float(num[0, 2]), plane_offset_m=num[:, 3:6].copy())
