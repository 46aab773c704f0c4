"""Provenance helpers: file and canonical-JSON hashes, and who and where a result is for.

``file_sha256`` identifies data files (data set, weights, URDF); ``json_sha256`` a JSON-ready
value (``Scenario.sha256`` is that of the resolved scenario). ``patient_identity`` and
``setup_identity`` are the parts of a scenario that a stored result (a warm start in plan.json,
the header of trajectory.csv) must share with the scenario it is used with: the patient (sex,
height, mass, age group, segment table, mode) and the physical set-up (bed and chair surface
heights and hip places, the robot's URDF name and hash, the head side).
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

PATIENT_FIELDS = ("sex", "height_m", "mass_kg", "age_group", "table", "mode")
"""``patient.*`` fields that make two patients the same person for a stored plan or trajectory."""


def file_sha256(path: str | Path) -> str:
    """SHA-256 hex digest of a file's bytes, read in 4 MiB blocks."""
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 22), b""):
            h.update(block)
    return h.hexdigest()


def json_sha256(value: Any) -> str:
    """SHA-256 hex digest of ``value`` as canonical JSON (sorted keys, no spaces, NaN refused)."""
    text = json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode()).hexdigest()


def patient_identity(scenario) -> dict[str, Any]:
    """``{field: value}`` of ``PATIENT_FIELDS`` of ``scenario.patient`` (JSON-ready)."""
    p = scenario.patient
    return {name: _plain(getattr(p, name)) for name in PATIENT_FIELDS}


def setup_identity(scenario, robot=None) -> dict[str, dict[str, Any]]:
    """The physical set-up of ``scenario``: ``bed`` (``surface_height_m``, ``hip_robot_m``), ``chair``
    (``seat_height_m``, ``hip_robot_m``) and, with ``robot`` (the loaded ``RobotModel``), ``robot``
    (``name``, ``urdf_sha256`` of its URDF file, ``head_side``). m, JSON-ready."""
    out = {"bed": {"surface_height_m": float(scenario.bed.surface_height_m), "hip_robot_m": _plain(scenario.bed.hip_robot_m)},
           "chair": {"seat_height_m": float(scenario.chair.seat_height_m), "hip_robot_m": _plain(scenario.chair.hip_robot_m)}}
    if robot is not None:
        out["robot"] = {"name": robot.name, "urdf_sha256": file_sha256(robot.urdf_path),
                        "head_side": int(scenario.robot.head_side) if scenario.robot is not None else 1}
    return out


def differences(stored: dict[str, Any], current: dict[str, Any], prefix: str = "") -> list[tuple[str, Any, Any]]:
    """``(dotted field, stored value, current value)`` for every leaf where two identity mappings
    differ (numbers compared to 1e-9 relative, so a JSON round trip is equal), in ``current``'s order;
    a leaf missing from ``stored`` counts as different (stored value ``None``)."""
    out = []
    for key, now in current.items():
        name = f"{prefix}{key}"
        was = stored.get(key) if isinstance(stored, dict) else None
        if isinstance(now, dict):
            out += differences(was if isinstance(was, dict) else {}, now, f"{name}.")
        elif not _same(was, now):
            out.append((name, was, now))
    return out


def _same(a, b) -> bool:
    if isinstance(a, bool) or isinstance(b, bool) or isinstance(a, str) or isinstance(b, str):
        return type(a) is type(b) and a == b
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return abs(a - b) <= 1e-9 * max(abs(a), abs(b), 1e-3)
    return a == b


def _plain(value):
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, int):
        return int(value)
    return float(value)
