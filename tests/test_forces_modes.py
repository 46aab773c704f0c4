"""Patient modes and the surrogate's training domain in ``forces``.

Tolerances: interval ends are closed-form members of the load family (1e-6 N·m on moments of
~10–100 N·m); worst-case checks are exact selections (no tolerance).
"""

from __future__ import annotations

import dataclasses
import json
import logging

import numpy as np
import pytest

from transfer_planner.case import prepare_case
from transfer_planner.cli import main
from transfer_planner.errors import InputError
from transfer_planner.forces import CheckStatus, evaluate_forces, forces_query
from transfer_planner.human.closures import PassiveHip
from transfer_planner.human.hip import hip_strength_Nm
from transfer_planner.scenario import Scenario
from transfer_planner.surrogate import SurrogateClosure


def _scenario(**patient) -> Scenario:
    return Scenario.from_mapping({"patient": patient, "robot": None})


def test_interval_mode_reports_both_ends_and_the_worst_case():
    case = prepare_case(_scenario(mode="interval"))
    res = evaluate_forces(case)
    low, high = res.interval
    assert (low.label, high.label) == ("passive", "cooperative")
    q = forces_query(case).q
    assert low.loads.M_hip == pytest.approx(float(PassiveHip().passive_moment_Nm(q)), abs=1e-6)
    # the cooperative end is what a cooperative patient gets
    coop = evaluate_forces(prepare_case(_scenario(mode="cooperative")))
    assert high.loads.M_hip == pytest.approx(coop.loads.M_hip, abs=1e-9)
    # every check is the worse of the two ends (smaller margin)
    for c, a, b in zip(res.checks, low.checks, high.checks):
        assert c.name == a.name == b.name
        assert c.margin == min(a.margin, b.margin)
    # the default cradle posture needs the cooperative hip: relaxed, the person slips (issue 7)
    assert low.back.friction_utilization > 1.0 and low.thigh.friction_utilization > 1.0
    assert {c.name for c in res.checks if c.status is CheckStatus.VIOLATED} >= {"contact/back/friction", "contact/thigh/friction"}


def test_interval_user_range_is_cut_to_strength():
    case = prepare_case(_scenario(mode="interval", hip_moment_range_Nm=[-1000.0, -10.0]))
    res = evaluate_forces(case)
    low, high = res.interval
    h = case.human
    S_flex, S_ext = hip_strength_Nm(h.sex, h.age_group, h.mass_kg, h.height_m)
    M_p = float(PassiveHip().passive_moment_Nm(forces_query(case).q))
    assert low.loads.M_hip == pytest.approx(M_p - S_ext, abs=1e-6)  # -1000 N*m is beyond his strength (S_ext ≈ 390 N*m)
    assert high.loads.M_hip == pytest.approx(-10.0, abs=1e-6)


def test_interval_mode_on_the_cli(tmp_path, capsys):
    rc = main(["forces", "--patient-mode", "interval", "--json"])
    out = json.loads(capsys.readouterr().out)
    assert rc == 0 and [e["label"] for e in out["interval"]] == ["passive", "cooperative"]
    assert out["status"] == "limits_violated"


def test_outside_the_training_domain_warns_or_fails(caplog):
    scen = _scenario(height_m=1.75)
    case = prepare_case(scen)
    w = case.closure.weights
    narrow = SurrogateClosure(dataclasses.replace(w, metadata=dict(w.metadata) | {"domain": {"height_m": [1.5, 1.7], "mu": [0.1, 1.0]}}))
    with caplog.at_level(logging.WARNING, logger="transfer_planner.forces"):
        res = evaluate_forces(dataclasses.replace(case, closure=narrow))
    assert len(res.domain_warnings) == 1 and "height_m" in res.domain_warnings[0]
    assert "outside the surrogate's training domain" in caplog.text
    strict = prepare_case(Scenario.from_mapping({"patient": {"height_m": 1.75}, "robot": None, "strict_domain": True}))
    with pytest.raises(InputError, match="strict_domain.*height_m"):
        evaluate_forces(dataclasses.replace(strict, closure=narrow))
    # inside the domain: nothing to say
    wide = SurrogateClosure(dataclasses.replace(w, metadata=dict(w.metadata) | {"domain": {"height_m": [1.5, 1.9]}}))
    assert evaluate_forces(dataclasses.replace(case, closure=wide)).domain_warnings == ()


def test_collinear_contacts_are_fine_for_the_squeeze_closures_only():
    from scipy.optimize import brentq

    from transfer_planner.human.posture import posture_to_q

    case = prepare_case(_scenario())
    h = case.human

    from transfer_planner.human.mechanics import contact_points

    def signed(t_deg):
        pb, pt = contact_points(h, posture_to_q(np.radians(15.0), np.radians(t_deg), np.radians(40.0), 0.0), 0.30, 0.25)
        return pb[0] * pt[1] - pb[1] * pt[0]

    th = brentq(signed, 5.0, 80.0, xtol=1e-12) + 0.01  # 0.01° from exact collinearity
    forces = {"posture_deg": {"alpha": 15.0, "theta_h": th, "theta_k": 40.0, "theta_n": 0.0}, "contacts_m": {"d_back": 0.30, "d_thigh": 0.25}}
    ok = evaluate_forces(prepare_case(Scenario.from_mapping({"robot": None, "forces": forces})))
    assert np.isfinite(ok.loads.N_thigh) and ok.support_conditioning < 1e-3
    with pytest.raises(InputError, match="collinear"):
        evaluate_forces(prepare_case(Scenario.from_mapping({"robot": None, "forces": forces | {"closure": {"kind": "hip_moment", "hip_moment_Nm": -30.0}}})))


def test_layered_pressure_is_reported_with_band_hertz_comparison_and_figures(tmp_path, capsys):
    out = tmp_path / "res"
    assert main(["forces", "--out", str(out), "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    for region in ("back", "thigh"):
        p = data["pressure"][region]
        band = p["band"]["peak_kPa"]
        assert band["low"] <= band["nominal"] <= band["high"] and band["nominal"] == pytest.approx(p["peak_kPa"])
        assert p["band"]["peak_mmHg"]["nominal"] == pytest.approx(p["peak_kPa"] * 1e3 / 133.322387415)
        assert p["hertz_comparison_peak_kPa"] > 0 and "capillary" in p["context"]
        assert (out / f"pressure_{region}.png").stat().st_size > 10_000
    # the band ends are the layered model evaluated at its parameter corners
    case = prepare_case(Scenario.from_mapping({"robot": None}))
    N = data["contacts"]["back"]["N_N"]
    lo, hi = (float(case.pressure.evaluate("back", N, case.human.surfaces.back_width_m, level=lv).peak_kPa) for lv in ("low", "high"))
    assert lo == pytest.approx(data["pressure"]["back"]["band"]["peak_kPa"]["low"], rel=1e-12)
    assert hi == pytest.approx(data["pressure"]["back"]["band"]["peak_kPa"]["high"], rel=1e-12)
