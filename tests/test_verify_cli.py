"""``transfer-planner plan`` writes a verified trajectory.csv; ``transfer-planner verify`` re-checks any such file.

The plan runs once (default scenario, 6 knots, one start, 25 Hz, no figures or baselines). An
over-fast copy of its file (time compressed by 2: velocities ×2, accelerations ×4, jerks ×8) must
fail with exit 3, naming the limit and the time; the worst violation it names is re-derived here
independently from the file's numbers (finite-difference jerk against the side file's limits).
Malformed files are bad input: exit 2, one line on stderr, no traceback.
"""

import csv
import io
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import yaml

from transfer_planner.case import prepare_case
from transfer_planner.cli import main
from transfer_planner.scenario import Scenario
from transfer_planner.timing.transfer import PHASES

SCENARIOS = Path(__file__).resolve().parent.parent / "scenarios"
SMALL = {"plan": {"n_knots": 6}, "solver": {"n_starts": 1}, "trajectory": {"rate_Hz": 50.0, "hold_s": 0.5}}


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    base = tmp_path_factory.mktemp("verify")
    scenario = base / "small.yaml"
    scenario.write_text(yaml.safe_dump(SMALL))
    out = base / "out"
    rc = main(["plan", str(scenario), "--out", str(out), "--no-figures", "--no-baselines", "--rate-hz", "25"])
    return rc, scenario, out


def _rows(path: Path):
    rows = list(csv.reader(path.open()))
    return rows[0], rows[1:]


def _write(path: Path, header, rows) -> Path:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows([header, *rows])
    path.write_text(buf.getvalue())
    return path


def test_plan_writes_a_verified_trajectory_and_the_phase_durations(planned):
    rc, _, out = planned
    assert rc == 0
    assert (out / "trajectory.csv").is_file()
    doc = json.loads((out / "plan.json").read_text())
    tr = doc["trajectory"]
    assert tr["status"] == "verified" and tr["verification"]["success"]
    assert tr["rate_Hz"] == 25.0  # --rate-hz overrides trajectory.rate_Hz of the scenario
    assert list(tr["phase_durations_s"]) == list(PHASES)
    assert sum(tr["phase_durations_s"].values()) == pytest.approx(tr["duration_s"], abs=1e-9)
    assert 0.5 - 1e-9 <= tr["segment_durations_s"]["hold"] < 0.5 + 1 / 25  # trajectory.hold_s of the scenario, whole samples
    header, rows = _rows(out / "trajectory.csv")
    assert header[0] == "t_s" and all(h.split("_")[-1] in {"s", "m", "rad", "s2", "phase", "segment", "carried"} for h in header)
    assert len(rows) == tr["n_samples"]


def test_verify_accepts_the_planners_file(planned, capsys):
    _, scenario, out = planned
    capsys.readouterr()
    assert main(["verify", str(out / "trajectory.csv"), "--scenario", str(scenario)]) == 0
    assert "every limit holds" in capsys.readouterr().out


def test_over_fast_trajectory_fails_naming_the_limit_and_the_time(planned, tmp_path, capsys):
    _, scenario, out = planned
    header, rows = _rows(out / "trajectory.csv")
    fast = []
    for r in rows:
        r = list(r)
        r[0] = repr(float(r[0]) / 2)
        for k, name in enumerate(header):
            if name.startswith("qd_"):
                r[k] = repr(2 * float(r[k]))
            elif name.startswith("qdd_"):
                r[k] = repr(4 * float(r[k]))
        fast.append(r)
    path = _write(tmp_path / "fast.csv", header, fast)
    capsys.readouterr()
    assert main(["verify", str(path), "--scenario", str(scenario), "--json"]) == 3
    report = json.loads(capsys.readouterr().out)
    worst = report["checks"][report["violated"][0]]
    # independent re-derivation of the worst robot violation (relative margin) from the file's numbers
    robot = prepare_case(Scenario.from_yaml(scenario)).robot
    t = np.array([float(r[0]) for r in fast])
    best = None
    for j, name in enumerate(robot.joint_names):
        unit = "m" if robot.joint_types[j] == "prismatic" else "rad"
        for kind, col, lim in (("velocity", f"qd_{name}_{unit}_s", robot.max_velocity[j]),
                               ("acceleration", f"qdd_{name}_{unit}_s2", robot.max_acceleration[j])):
            v = np.abs([float(r[header.index(col)]) for r in fast])
            k = int(np.argmax(v))
            cand = ((lim - v[k]) / max(lim, 1.0), f"robot/{robot.joint_label(name)}/{kind}", t[k])
            best = min(best, cand) if best else cand
        a = np.array([float(r[header.index(f"qdd_{name}_{unit}_s2")]) for r in fast])
        jerk = np.abs(np.diff(a) / np.diff(t))
        k = int(np.argmax(jerk))
        cand = ((robot.max_jerk[j] - jerk[k]) / max(robot.max_jerk[j], 1.0), f"robot/{robot.joint_label(name)}/jerk", t[k])
        best = min(best, cand)
    rel = worst["margin"] / max(abs(worst["limit"]), 1.0)
    if report["violated"][0].startswith("robot/"):
        assert report["violated"][0] == best[1] and worst["time_s"] == pytest.approx(best[2], abs=1e-9)
    else:  # a human-side check is worse still: it must be at least as bad as the worst robot one
        assert rel <= best[0]
    # the text output names the limit, the joint and the time
    assert main(["verify", str(path), "--scenario", str(scenario)]) == 3
    text = capsys.readouterr().out
    assert "VIOLATED" in text and f"violated  {report['violated'][0]} " in text and "at t = " in text


def _bad(tmp_path, planned, edit):
    _, _, out = planned
    header, rows = _rows(out / "trajectory.csv")
    header, rows = edit(list(header), [list(r) for r in rows[:20]])
    return _write(tmp_path / "bad.csv", header, rows)


@pytest.mark.parametrize("edit, needle", [
    (lambda h, r: (h[:-1], [x[:-1] for x in r]), "missing"),
    (lambda h, r: (h, [x if i != 3 else x[:5] + ["abc"] + x[6:] for i, x in enumerate(r)]), "line 5"),
    (lambda h, r: (h, [x if i != 4 else [repr(float(x[0]) + 0.013)] + x[1:] for i, x in enumerate(r)]), "uniform"),
    (lambda h, r: (h, [x if i != 2 else x[:1] + ["teleport"] + x[2:] for i, x in enumerate(r)]), "phase"),
    (lambda h, r: (h, [x if i != 2 else x[:3] + ["2"] + x[4:] for i, x in enumerate(r)]), "carried"),
    (lambda h, r: (h, [x if i != 6 else x + ["1"] for i, x in enumerate(r)]), "fields"),
    (lambda h, r: (h, r[:1]), "sample"),
])
def test_malformed_file_is_one_line_exit_2(planned, tmp_path, capsys, edit, needle):
    _, scenario, _ = planned
    path = _bad(tmp_path, planned, edit)
    capsys.readouterr()
    assert main(["verify", str(path), "--scenario", str(scenario)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and err.startswith("error: ") and needle in err and "Traceback" not in err


def test_missing_file_and_a_trajectory_of_another_robot_are_bad_input(planned, tmp_path, capsys):
    _, scenario, out = planned
    assert main(["verify", str(tmp_path / "nope.csv"), "--scenario", str(scenario)]) == 2
    capsys.readouterr()
    assert main(["verify", str(out / "trajectory.csv"), "--scenario", str(SCENARIOS / "small_robot.yaml")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "nursing_robot_small" in err


def test_a_trajectory_failing_verification_is_not_written(planned, tmp_path, monkeypatch, capsys):
    import dataclasses

    from transfer_planner.timing import transfer

    _, scenario, planned_out = planned
    out = tmp_path / "out"
    shutil.copytree(planned_out, out)  # a folder holding a previous run's valid trajectory.csv
    real = transfer.verify_transfer

    def stricter(trajectory, robot, human, **kw):  # the same trajectory checked against halved jerk limits
        return real(trajectory, dataclasses.replace(robot, max_jerk=0.5 * robot.max_jerk), human, **kw)

    monkeypatch.setattr(transfer, "verify_transfer", stricter)
    capsys.readouterr()
    rc = main(["plan", str(scenario), "--out", str(out), "--no-figures", "--no-baselines", "--rate-hz", "25"])
    text = capsys.readouterr().out
    assert rc == 3
    assert not (out / "trajectory.csv").exists()  # the previous run's valid file is gone too: it is not this plan's
    doc = json.loads((out / "plan.json").read_text())
    assert doc["trajectory"]["status"] == "rejected" and not doc["trajectory"]["verification"]["success"]
    worst = doc["trajectory"]["verification"]["violated"][0]
    assert worst.endswith("/jerk") and "trajectory REJECTED" in text and f"violated  {worst} " in text and "at t = " in text
