"""Warm starts from a previous ``plan.json``: read and validate, check the shape, compare the scenario.

``plan.json``'s ``warm_start`` section (``warm_start_section``) holds the primal and dual solution
(``x``, ``lam_g``, ``lam_x``), the NLP's shape (``n_knots``, ``with_robot``) and what it was solved
for: ``scenario_sha256`` (``Scenario.sha256``), ``patient`` (``provenance.patient_identity``: sex,
height, mass, age group, segment table, mode) and ``setup`` (``provenance.setup_identity``: bed
and chair heights and hip places).

``read_warm_start(path)`` → ``WarmStart`` (one-line ``InputError`` naming the field for a missing,
unreadable or malformed file: exit 2); ``check_shape(warm, nlp)`` refuses a plan of another shape
(exit 2); ``WarmStart.differences(scenario)`` names what differs from the scenario being planned.
A warm start from another scenario is not refused: ``plan`` says so in one warning line and
``solve(..., warm_start_other=...)`` runs the cold multi-start as well, keeping the warm plan only
when it is better (``solve.WARM_TIE_REL``). A ``plan.json`` written before the section carried its
scenario counts as another scenario.
"""

from __future__ import annotations

import json
import math
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from transfer_planner.errors import InputError
from transfer_planner.provenance import PATIENT_FIELDS, differences, patient_identity, setup_identity

__all__ = ["WarmStart", "check_shape", "read_warm_start", "warm_start_section"]

_SHA256 = re.compile(r"^[0-9a-f]{64}$")


def warm_start_section(result, problem, scenario) -> dict[str, Any]:
    """``plan.json``'s ``warm_start`` section of ``result`` (a ``PlanResult`` of ``problem``, planned for ``scenario``)."""
    return {**result.warm_start_data(), "n_knots": problem.n_knots, "with_robot": problem.with_robot,
            "scenario_sha256": scenario.sha256(), "patient": patient_identity(scenario), "setup": setup_identity(scenario)}


@dataclass(frozen=True, slots=True, eq=False)
class WarmStart:
    """A validated ``warm_start`` section (module docstring).

    Attributes
    ----------
    source : str
        The file it was read from.
    x, lam_g, lam_x : ndarray
        Primal solution and the multipliers of the rows and the variable bounds, shape (n_x,), (n_g,), (n_x,).
    n_knots : int or None
    with_robot : bool or None
    scenario_sha256 : str or None
        ``None`` for a plan.json written before the section carried its scenario.
    patient, setup : Mapping or None
    """

    source: str
    x: np.ndarray
    lam_g: np.ndarray
    lam_x: np.ndarray
    n_knots: int | None = None
    with_robot: bool | None = None
    scenario_sha256: str | None = None
    patient: Mapping[str, Any] | None = None
    setup: Mapping[str, Any] | None = None

    def data(self) -> dict[str, np.ndarray]:
        """What ``solve(..., warm_start=...)`` takes."""
        return {"x": self.x, "lam_g": self.lam_g, "lam_x": self.lam_x}

    def differences(self, scenario) -> tuple[str, ...]:
        """What differs from ``scenario``, one phrase each (``"patient.height_m 1.75 (warm start) vs 1.62"``);
        empty when it was planned for this very scenario (same hash)."""
        if self.scenario_sha256 is None:
            return ("a plan.json without its scenario's hash, from an older version",)
        if self.scenario_sha256 == scenario.sha256():
            return ()
        found = differences(dict(self.patient or {}), patient_identity(scenario), "patient.")
        found += differences(dict(self.setup or {}), setup_identity(scenario))
        out = tuple(f"{name} {_text(was)} (warm start) vs {_text(now)}" for name, was, now in found)
        return out or (f"scenario sha256 {self.scenario_sha256[:12]}... (warm start) vs {scenario.sha256()[:12]}... "
                       "(same patient, bed and chair; other settings differ)",)


def read_warm_start(path: str) -> WarmStart:
    """The validated ``warm_start`` section of a ``plan.json``; ``InputError`` (one line naming the field) otherwise."""
    p = Path(path)
    if not p.is_file():
        raise InputError("--warm-start", path, "file not found (a plan.json written by transfer-planner plan)")
    try:
        doc = json.loads(p.read_text(encoding="utf-8"), parse_constant=_no_constant)
    except RecursionError:  # json's decoder stops at the interpreter's depth limit; a plan.json is a few levels deep
        raise InputError("--warm-start", path, "JSON nested too deeply; not a plan.json written by transfer-planner plan") from None
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise InputError("--warm-start", path, f"not a readable JSON plan file ({exc.__class__.__name__})") from None
    data = doc.get("warm_start") if isinstance(doc, dict) else None
    if not isinstance(data, dict):
        raise InputError("--warm-start", path, "no warm_start section: give a plan.json written by transfer-planner plan")

    def bad(key: str, value: Any, allowed: str):
        return InputError(f"--warm-start {path}: warm_start.{key}", _short(value), allowed)

    arrays = {}
    for key in ("x", "lam_g", "lam_x"):
        v = data.get(key)
        if not (isinstance(v, list) and v and all(isinstance(e, (int, float)) and not isinstance(e, bool) and math.isfinite(e)
                                                  for e in v)):
            raise bad(key, v, "must be a non-empty list of finite numbers")
        arrays[key] = np.asarray(v, dtype=float)
    if arrays["x"].shape != arrays["lam_x"].shape:
        raise bad("lam_x", f"{arrays['lam_x'].size} numbers", f"one per variable ({arrays['x'].size}, the length of warm_start.x)")
    n_knots = data.get("n_knots")
    if n_knots is not None and not (isinstance(n_knots, int) and not isinstance(n_knots, bool) and 2 <= n_knots <= 200):
        raise bad("n_knots", n_knots, "an integer in [2, 200]")
    with_robot = data.get("with_robot")
    if with_robot is not None and not isinstance(with_robot, bool):
        raise bad("with_robot", with_robot, "true or false")
    sha = data.get("scenario_sha256")
    if sha is not None and not (isinstance(sha, str) and _SHA256.match(sha)):
        raise bad("scenario_sha256", sha, "64 lower-case hex digits (Scenario.sha256)")
    patient = data.get("patient")
    if patient is not None:
        if not isinstance(patient, dict):
            raise bad("patient", patient, f"a mapping of {', '.join(PATIENT_FIELDS)}")
        for key in PATIENT_FIELDS:
            v = patient.get(key)
            want_text = key in ("sex", "age_group", "table", "mode")
            if want_text and not isinstance(v, str):
                raise bad(f"patient.{key}", v, "a string")
            if not want_text and not (isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v > 0):
                raise bad(f"patient.{key}", v, "a finite number > 0")
    setup = data.get("setup")
    if setup is not None and not isinstance(setup, dict):
        raise bad("setup", setup, "a mapping with bed and chair")
    if (sha is None) != (patient is None):
        missing = "patient" if patient is None else "scenario_sha256"
        raise bad(missing, None, "scenario_sha256 and patient come together (both written by transfer-planner plan)")
    return WarmStart(source=str(path), x=arrays["x"], lam_g=arrays["lam_g"], lam_x=arrays["lam_x"], n_knots=n_knots,
                     with_robot=with_robot, scenario_sha256=sha, patient=patient, setup=setup)


def check_shape(warm: WarmStart, nlp) -> None:
    """Refuse (``InputError``) a warm start of another NLP shape: knots, robot, variable or row counts."""
    problem = nlp.problem
    for key, value in (("n_knots", problem.n_knots), ("with_robot", problem.with_robot)):
        stored = getattr(warm, key)
        if stored is not None and stored != value:
            raise InputError("--warm-start", warm.source, f"plan of another shape: {key} {stored} (this problem: {value})")
    if warm.x.size != nlp.layout.n_x or warm.lam_x.size != nlp.layout.n_x or warm.lam_g.size != len(nlp.lbg):
        raise InputError("--warm-start", warm.source, f"plan of another shape: {warm.x.size} variables / {warm.lam_g.size} rows "
                                                      f"(this problem: {nlp.layout.n_x} / {len(nlp.lbg)}; robust or robot differ)")


def _no_constant(name: str):
    raise ValueError(f"{name} is not JSON")


def _text(value) -> str:
    if isinstance(value, float):
        return f"{value:.6g}"
    if isinstance(value, list):
        return "(" + ", ".join(_text(v) for v in value) + ")"
    return "missing" if value is None else str(value)


def _short(value: Any, limit: int = 40) -> Any:
    text = repr(value)
    return value if len(text) <= limit else text[:limit] + "..."
