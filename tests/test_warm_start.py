"""``plan --warm-start``: a warm start knows the scenario it was planned for.

plan.json's ``warm_start`` section carries the scenario hash, the patient and the bed/chair set-up.
From the same scenario the warm path is used alone (one IPOPT run, fewer iterations than the cold
solve). From another patient's plan.json the planner says so in one warning line naming what
differs, solves cold as well and keeps the cold plan unless the warm one is better by more than
``WARM_TIE_REL`` (1e-4 of the objective): the plan equals the cold solve's (same deterministic cold
starts, so equal to round-off; compared within IPOPT's tolerance, 1e-6 in the objective and the
contacts, 1e-6 rad in the posture — a different local optimum would differ by degrees, as the
issue's 53.6 vs 66.4 deg carry knee did). A malformed warm-start file is exit 2, one line naming
the field, before any work.
"""

import json

import numpy as np
import pytest
import yaml

from transfer_planner.cli import main

SMALL = {"plan": {"n_knots": 6}, "solver": {"n_starts": 1}}
OTHER_PATIENT = {"sex": "female", "height_m": 1.62, "mass_kg": 55.0}
FAST = ["--no-baselines", "--no-figures", "--no-trajectory"]


def _write(path, data):
    path.write_text(yaml.safe_dump(data))
    return path


def _plan(capsys, scenario, out, *extra):
    capsys.readouterr()
    rc = main(["plan", str(scenario), "--out", str(out), *FAST, *extra])
    text = capsys.readouterr().out
    return rc, text, json.loads((out / "plan.json").read_text())


@pytest.fixture(scope="module")
def plans(tmp_path_factory):
    """The default patient planned cold (A), another patient planned cold (B)."""
    base = tmp_path_factory.mktemp("warm")
    a = _write(base / "a.yaml", SMALL)
    b = _write(base / "b.yaml", SMALL | {"patient": OTHER_PATIENT})
    for scenario, out in ((a, base / "A"), (b, base / "B")):
        assert main(["plan", str(scenario), "--out", str(out), *FAST]) == 0
    return base, a, b


def test_plan_json_records_the_warm_starts_scenario(plans):
    base, a, _ = plans
    doc = json.loads((base / "A" / "plan.json").read_text())
    ws = doc["warm_start"]
    assert ws["scenario_sha256"] == doc["scenario"]["sha256"]
    assert ws["patient"] == {"sex": "male", "height_m": 1.75, "mass_kg": 70.0, "age_group": "young", "table": "de_leva",
                             "mode": "cooperative"}
    assert ws["setup"]["bed"]["surface_height_m"] == 0.6 and ws["setup"]["chair"]["hip_robot_m"] == [0.55, -1.6]
    assert len(ws["x"]) == doc["solver"]["n_variables"] and len(ws["lam_g"]) == doc["solver"]["n_constraints"]
    assert doc["solver"]["warm_start"] is None  # no --warm-start


def test_warm_start_from_another_patient_gives_the_cold_plan_and_one_warning(plans, tmp_path, capsys):
    base, _, b = plans
    cold = json.loads((base / "B" / "plan.json").read_text())
    rc, text, doc = _plan(capsys, b, tmp_path / "Bw", "--warm-start", str(base / "A" / "plan.json"))
    assert rc == 0 and doc["status"] == "feasible"
    lines = [ln for ln in text.splitlines() if "warm start" in ln]
    assert len(lines) == 1 and lines[0].startswith("warning   warm start from another scenario"), text
    for phrase in ("patient.sex male (warm start) vs female", "patient.height_m 1.75 (warm start) vs 1.62",
                   "patient.mass_kg 70 (warm start) vs 55", "solved cold as well", "kept the cold plan"):
        assert phrase in lines[0], (phrase, lines[0])
    assert sum("warm start" in w for w in doc["warnings"]) == 1
    record = doc["solver"]["warm_start"]
    assert record["same_scenario"] is False and record["used"] == "cold" and record["choice"].startswith("cold plan")
    assert [d.split(" ")[0] for d in record["differences"]] == ["patient.sex", "patient.height_m", "patient.mass_kg"]
    assert [s["label"] for s in doc["solver"]["starts"]] == ["warm", "cold0"]  # both were solved
    assert doc["solver"]["warm"] is False
    # the plan is the cold solve's
    assert doc["objective"]["nlp_objective"] == pytest.approx(cold["objective"]["nlp_objective"], rel=1e-6)
    assert doc["contacts"]["d_back_m"] == pytest.approx(cold["contacts"]["d_back_m"], abs=1e-6)
    assert doc["contacts"]["d_thigh_m"] == pytest.approx(cold["contacts"]["d_thigh_m"], abs=1e-6)
    for name, values in cold["knots"]["posture_deg"].items():
        np.testing.assert_allclose(doc["knots"]["posture_deg"][name], values, atol=np.degrees(1e-6), err_msg=name)
    # and it records its own scenario for the next warm start
    first = json.loads((base / "A" / "plan.json").read_text())
    assert doc["warm_start"]["scenario_sha256"] == cold["scenario"]["sha256"] != first["scenario"]["sha256"]


def test_warm_start_from_the_same_scenario_uses_the_warm_path(plans, tmp_path, capsys):
    base, a, _ = plans
    cold = json.loads((base / "A" / "plan.json").read_text())
    rc, text, doc = _plan(capsys, a, tmp_path / "Aw", "--warm-start", str(base / "A" / "plan.json"))
    assert rc == 0 and doc["status"] == "feasible"
    assert "warm start from another scenario" not in text and not any("warm start" in w for w in doc["warnings"])
    record = doc["solver"]["warm_start"]
    assert record == {"same_scenario": True, "differences": [], "used": "warm", "choice": "warm plan (the warm start converged)"}
    assert [s["label"] for s in doc["solver"]["starts"]] == ["warm"]  # no cold start: it stays fast
    assert doc["solver"]["warm"] is True and doc["solver"]["iterations"] < cold["solver"]["iterations"]
    assert doc["objective"]["nlp_objective"] == pytest.approx(cold["objective"]["nlp_objective"], rel=1e-6)


def test_warm_start_without_a_scenario_hash_counts_as_another_scenario(plans, tmp_path, capsys):
    """A plan.json of an older version (no hash, no patient in its warm-start data): cold as well."""
    base, a, _ = plans
    doc = json.loads((base / "A" / "plan.json").read_text())
    for key in ("scenario_sha256", "patient", "setup"):
        del doc["warm_start"][key]
    old = tmp_path / "old.json"
    old.write_text(json.dumps(doc))
    rc, text, out = _plan(capsys, a, tmp_path / "o", "--warm-start", str(old))
    assert rc == 0 and "without its scenario's hash" in text
    assert [s["label"] for s in out["solver"]["starts"]] == ["warm", "cold0"]


def test_a_better_warm_run_is_kept_when_no_cold_start_converges():
    """The other branch of the choice: cold starts cut off after 8 IPOPT iterations (they need ~30)
    do not converge; the warm run from this problem's own optimum (3-4 iterations) does and is kept."""
    from transfer_planner.case import prepare_case
    from transfer_planner.planning import PlanSettings, problem_from_case, solve
    from transfer_planner.scenario import Scenario

    problem = problem_from_case(prepare_case(Scenario.from_mapping({})), n_knots=6)
    base = solve(problem, PlanSettings(n_starts=1))
    assert base.success, base.message
    cut = PlanSettings(n_starts=1, max_iter=8)
    result = solve(problem, cut, warm_start=base.warm_start_data(), warm_start_other="test: another scenario")
    assert [s.label for s in result.starts] == ["warm", "cold0"]
    assert result.starts[1].status.name not in ("SOLVED", "ACCEPTABLE")
    assert result.warm and result.success and result.start_choice == "warm plan (no cold start converged)"
    assert sum(w.startswith("warm start from another scenario (test: another scenario)") for w in result.warnings) == 1


def _edit(key, value):
    def edit(ws):
        if "." in key:
            a, b = key.split(".")
            ws[a][b] = value
        elif value is KeyError:
            del ws[key]
        else:
            ws[key] = value
    return edit


@pytest.mark.parametrize("edit, needle", [
    (_edit("x", ["a"]), "warm_start.x"),
    (_edit("lam_x", [0.0]), "warm_start.lam_x"),
    (_edit("n_knots", 6.5), "warm_start.n_knots"),
    (_edit("with_robot", "yes"), "warm_start.with_robot"),
    (_edit("scenario_sha256", "zz"), "warm_start.scenario_sha256"),
    (_edit("patient.height_m", "tall"), "warm_start.patient.height_m"),
    (_edit("patient.sex", 1), "warm_start.patient.sex"),
    (_edit("patient", KeyError), "warm_start.patient"),
    (_edit("patient", [1]), "warm_start.patient"),
    (_edit("setup", "bed"), "warm_start.setup"),
])
def test_malformed_warm_start_is_one_line_exit_2_before_work(plans, tmp_path, monkeypatch, capsys, edit, needle):
    import transfer_planner.planning.pipeline as pipeline

    def no_work(*a, **k):
        raise AssertionError("the solve started before the warm start was checked")
    monkeypatch.setattr(pipeline, "run_plan", no_work)
    base, a, _ = plans
    doc = json.loads((base / "A" / "plan.json").read_text())
    edit(doc["warm_start"])
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(doc))
    out = tmp_path / "out"
    capsys.readouterr()
    assert main(["plan", str(a), "--out", str(out), *FAST, "--warm-start", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: ") and needle in err and "Traceback" not in err, err
    assert not out.exists()


def test_a_warm_start_with_nan_is_not_json(plans, tmp_path, capsys):
    base, a, _ = plans
    text = (base / "A" / "plan.json").read_text()
    bad = tmp_path / "nan.json"
    bad.write_text(text.replace('"x": [', '"x": [NaN, ', 1))
    capsys.readouterr()
    assert main(["plan", str(a), "--out", str(tmp_path / "out"), *FAST, "--warm-start", str(bad)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not a readable JSON plan file" in err
