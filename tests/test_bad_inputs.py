"""Bad inputs of every class end the same way: exit code 2, one line on stderr naming the field, and
nothing written or changed (the whole temporary folder, the output folder's old files included, is
compared byte for byte, with modification times, before and after).

Classes: scenario crashes (deep nesting, out-of-range thread counts and seeds), output locations (a
target that is a folder; the set swapped in whole, rolled back on a failure mid-swap; no folder
left behind by a failed ``train``), invalid JSON (limit states as named states with ``null``,
every JSON output strict), schema and planner agreeing on each range, a result file given as the
scenario.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
from pathlib import Path

import pytest

from transfer_planner.cli import main
from transfer_planner.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ROOT / "scenarios" / "forces_default.yaml"


def tree(root: Path) -> dict[str, tuple]:
    """Every entry under ``root``: kind, size, modification time (ns) and content hash of files."""
    out = {}
    for path in sorted(root.rglob("*")):
        st = path.lstat()
        if path.is_symlink():
            out[str(path.relative_to(root))] = ("link", os.readlink(path))
        elif path.is_dir():
            out[str(path.relative_to(root))] = ("dir",)
        else:
            out[str(path.relative_to(root))] = ("file", st.st_size, st.st_mtime_ns, hashlib.sha256(path.read_bytes()).hexdigest())
    return out


def refused(capsys, root: Path, argv: list[str], *expect: str) -> str:
    """Run the CLI; assert exit 2, one stderr line with every ``expect`` text, and ``root`` unchanged."""
    before = tree(root)
    capsys.readouterr()
    rc = main(argv)
    captured = capsys.readouterr()
    err = captured.err
    assert rc == 2, (rc, err, captured.out[-500:])
    assert err.startswith("error: ") and err.count("\n") == 1 and err.endswith("\n"), err
    assert "Traceback" not in err
    for text in expect:
        assert text in err, (text, err)
    assert tree(root) == before, "a refused command changed files"
    return err


def strict_json(text: str):
    """``json.loads`` that refuses NaN, Infinity and -Infinity (not JSON)."""
    def refuse(constant):
        raise ValueError(f"not JSON: {constant}")

    return json.loads(text, parse_constant=refuse)


# --- scenario crashes --------------------------------------------------------------------------


@pytest.mark.parametrize("command", ["forces", "plan"])
def test_scenario_nested_3000_deep(tmp_path, capsys, command):
    deep = tmp_path / "deep.yaml"
    deep.write_text("[" * 3000 + "]" * 3000 + "\n")
    refused(capsys, tmp_path, [command, str(deep), "--out", str(tmp_path / "out")], "deep.yaml", "nested more than 64 levels")


def test_deep_nesting_inside_a_section_names_where_it_starts(tmp_path, capsys):
    deep = tmp_path / "deep.yaml"
    deep.write_text("patient:\n  sex: " + "{a: " * 3000 + "1" + "}" * 3000 + "\n")
    refused(capsys, tmp_path, ["forces", str(deep)], "error: patient.sex.a.a", "nested more than 64 levels")


def test_deep_nesting_through_aliases(tmp_path, capsys):
    # each anchor holds a list of the previous one: 100 levels of nesting without 100 brackets
    lines = ["a0: &a0 [1]"] + [f"a{i}: &a{i} [*a{i - 1}]" for i in range(1, 100)]
    deep = tmp_path / "alias.yaml"
    deep.write_text("\n".join(lines) + "\n")
    refused(capsys, tmp_path, ["forces", str(deep)], "nested more than 64 levels", "through aliases")


def test_nesting_limit_leaves_real_files_alone():
    """The limit is far above the schema's depth: every shipped scenario is at most 4 levels deep."""
    from transfer_planner.scenario import MAX_NESTING, Scenario

    def depth(x):
        return 1 + max((depth(v) for v in (x.values() if isinstance(x, dict) else x)), default=0) if isinstance(x, (dict, list)) else 0

    assert depth(Scenario().to_dict()) <= 4 < MAX_NESTING
    for path in sorted((ROOT / "scenarios").glob("*.yaml")):
        from transfer_planner.scenario import load_yaml

        assert depth(load_yaml(path)) <= 4, path


def test_warm_start_nested_deep(tmp_path, capsys):
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100_000 + "]" * 100_000)
    refused(capsys, tmp_path, ["plan", str(DEFAULT), "--out", str(tmp_path / "out"), "--warm-start", str(deep)],
            "--warm-start", "nested too deeply")


@pytest.mark.parametrize("threads", ["-1", "0"])
def test_train_threads_out_of_range(tmp_path, capsys, threads):
    data = tmp_path / "d.csv"
    data.write_text("x\n1\n")
    refused(capsys, tmp_path, ["train", "--data", str(data), "--out", str(tmp_path / "w" / "w.npz"), f"--threads={threads}"],
            f"--threads = {threads}", ">= 1")


def test_pressure_fe_negative_seed(tmp_path, capsys):
    refused(capsys, tmp_path, ["pressure-fe", "--out", str(tmp_path / "fe"), "--grid", "none", "--heldout", "1", "--seed", "-5"],
            "--seed = -5", ">= 0")


# --- output locations --------------------------------------------------------------------------


def _old_outputs(folder: Path, names) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    for name in names:
        (folder / name).write_text(f"old {name}\n")


@pytest.mark.parametrize("target", ["plan.json", "report.html", "trajectory.csv"])
def test_plan_target_that_is_a_folder(tmp_path, capsys, target):
    out = tmp_path / "out"
    _old_outputs(out, ["path.png", "snapshots.png", "resolved_scenario.yaml"])
    (out / target).mkdir()
    (out / target / "inside.txt").write_text("keep")
    refused(capsys, tmp_path, ["plan", str(DEFAULT), "--out", str(out)], "--out", f"{target} is an existing folder")


def test_forces_target_that_is_a_folder(tmp_path, capsys):
    out = tmp_path / "out"
    _old_outputs(out, ["pressure_back.png", "pressure_thigh.png"])
    (out / "forces.json").mkdir()
    refused(capsys, tmp_path, ["forces", str(DEFAULT), "--out", str(out)], "--out", "forces.json is an existing folder")
    refused(capsys, tmp_path, ["forces", str(DEFAULT), "--json", "--out", str(out)], "forces.json is an existing folder")


def test_train_target_that_is_a_folder(tmp_path, capsys):
    out = tmp_path / "w"
    (out / "w.json").mkdir(parents=True)  # the metadata sidecar's place
    data = tmp_path / "d.csv"
    data.write_text("x\n1\n")
    refused(capsys, tmp_path, ["train", "--data", str(data), "--out", str(out / "w.npz")], "--out", "w.json is an existing folder")


def test_train_with_bad_data_leaves_no_new_folder(tmp_path, capsys):
    data = tmp_path / "bad.csv"
    data.write_text("a,b\n1,2\n")
    refused(capsys, tmp_path, ["train", "--data", str(data), "--out", str(tmp_path / "newdir" / "deeper" / "w.npz")], "bad.csv")
    assert not (tmp_path / "newdir").exists()


def test_failure_mid_swap_restores_the_old_set(tmp_path, capsys, monkeypatch):
    """A failure while the new set is moved in (here: the second file) puts every old file back."""
    import transfer_planner.io as io_module

    out = tmp_path / "out"
    _old_outputs(out, ["forces.json", "pressure_back.png", "pressure_thigh.png", "notes.txt"])
    before = tree(tmp_path)
    real_replace = os.replace
    moved_in = []

    def flaky_replace(src, dst):
        if Path(dst).parent == out:  # a new file moving into place
            moved_in.append(Path(dst).name)
            if len(moved_in) == 2:
                raise OSError(28, "No space left on device")
        return real_replace(src, dst)

    monkeypatch.setattr(io_module.os, "replace", flaky_replace)
    rc = main(["forces", str(DEFAULT), "--out", str(out)])
    err = capsys.readouterr().err
    assert rc == 1 and err.count("\n") == 1 and "No space left on device" in err, err
    monkeypatch.setattr(io_module.os, "replace", real_replace)
    assert len(moved_in) >= 2
    assert tree(tmp_path) == before  # old files back, byte for byte; no staging folder left


def test_rerun_replaces_the_whole_set(tmp_path, capsys):
    """A second run into the same folder replaces the set: files of the set this run does not write
    (the layered model's pressure figures, after a Hertz run) go; other files stay."""
    out = tmp_path / "out"
    assert main(["forces", str(DEFAULT), "--out", str(out)]) == 0
    assert {p.name for p in out.iterdir()} == {"forces.json", "pressure_back.png", "pressure_thigh.png"}
    (out / "notes.txt").write_text("mine")
    hertz = tmp_path / "hertz.yaml"
    hertz.write_text("pressure: {model: hertz}\n")
    assert main(["forces", str(hertz), "--out", str(out)]) == 0
    assert {p.name for p in out.iterdir()} == {"forces.json", "notes.txt"}
    assert strict_json((out / "forces.json").read_text())["scenario"]["pressure"]["model"] == "hertz"
    capsys.readouterr()


# --- invalid JSON ------------------------------------------------------------------------------


@pytest.mark.parametrize("sex", ["male", "female"])
@pytest.mark.parametrize("mass", ["130", "135"])
def test_limit_state_is_named_with_null_values(tmp_path, capsys, sex, mass):
    """1.50 m and 130-135 kg are inside the allowed ranges; the back contact bottoms out there. The
    file and the --json output are strict JSON; the state is named and its values are null."""
    out = tmp_path / "out"
    argv = ["forces", "--sex", sex, "--height-m", "1.50", "--mass-kg", mass]
    assert main([*argv, "--out", str(out)]) == 0
    capsys.readouterr()
    doc = strict_json((out / "forces.json").read_text())
    assert main([*argv, "--json"]) == 0
    assert strict_json(capsys.readouterr().out) == doc
    back = doc["pressure"]["back"]
    assert back["model_status"] == "BOTTOMED_OUT" and back["limit_state"] == "BOTTOMED_OUT"
    assert back["peak_kPa"] is None and back["band"]["peak_kPa"]["nominal"] is None and back["indentation_mm"] is None
    assert back["band"]["peak_kPa"]["low"] > 0  # corners not past the state keep their values
    assert doc["checks"]["contact/back/pressure"]["value"] is None and doc["checks"]["contact/back/pressure"]["status"] == "violated"


def test_plan_outputs_are_strict_json(tmp_path, capsys):
    """The heavy patient's plan (infeasible: exit 3) writes plan.json and prints --json: both strict."""
    sc = tmp_path / "heavy.yaml"
    sc.write_text("patient: {sex: female, height_m: 1.50, mass_kg: 135}\nplan: {n_knots: 6}\nsolver: {n_starts: 1}\n")
    out = tmp_path / "out"
    rc = main(["plan", str(sc), "--out", str(out), "--json", "--no-baselines"])
    printed = strict_json(capsys.readouterr().out)
    assert rc in (0, 3)
    assert strict_json((out / "plan.json").read_text()) == printed
    for path in out.glob("*.json"):
        strict_json(path.read_text())
    from transfer_planner.pressure.model import PressureStatus

    for region in ("back", "thigh"):  # every knot's pressure names its model state; a null value is never OK
        entry = printed["pressures"][region]
        assert len(entry["status"]) == len(entry["peak_kPa"]) == 6
        assert set(entry["status"]) <= {s.name for s in PressureStatus}
        assert all(s != "OK" for v, s in zip(entry["peak_kPa"], entry["status"]) if v is None)


def test_json_writer_refuses_nan(tmp_path):
    from transfer_planner.io import json_text, write_json_atomic

    for bad in (math.nan, math.inf, -math.inf):
        with pytest.raises(ValueError):
            json_text({"v": bad})
        with pytest.raises(ValueError):
            write_json_atomic(tmp_path / "x.json", [bad])
    assert not list(tmp_path.iterdir())


# --- schema and planner agree ------------------------------------------------------------------


def test_n_knots_one_range_for_schema_flag_and_planner(tmp_path, capsys):
    from transfer_planner.case import prepare_case
    from transfer_planner.planning import problem_from_case
    from transfer_planner.scenario import N_KNOTS_RANGE, Scenario, schema_keys

    (doc,) = [k for k in schema_keys() if k.path == "plan.n_knots"]
    assert (doc.range.low, doc.range.high) == N_KNOTS_RANGE
    lo, hi = N_KNOTS_RANGE
    problem = problem_from_case(prepare_case(Scenario.from_mapping({"plan": {"n_knots": lo}})))
    assert problem.n_knots == lo and dataclasses.replace(problem, n_knots=hi).n_knots == hi  # the planner takes both ends
    for bad in (lo - 1, hi + 1):
        with pytest.raises(InputError, match="plan.n_knots"):
            Scenario.from_mapping({"plan": {"n_knots": bad}})
        with pytest.raises(InputError, match="plan.n_knots"):
            dataclasses.replace(problem, n_knots=bad)
    sc = tmp_path / "two.yaml"
    sc.write_text("plan: {n_knots: 2}\n")
    for command in ("plan", "forces"):
        refused(capsys, tmp_path, [command, str(sc), "--out", str(tmp_path / "out")], "plan.n_knots = 2", f"[{lo}, {hi}]")
    refused(capsys, tmp_path, ["plan", str(DEFAULT), "--out", str(tmp_path / "out"), "--knots", "2"], "--knots = 2", f"[{lo}, {hi}]")


@pytest.mark.parametrize("key", ["d_back", "d_thigh"])
def test_equal_contact_bounds_refused_by_the_schema(tmp_path, capsys, key):
    from transfer_planner.case import prepare_case
    from transfer_planner.planning import problem_from_case
    from transfer_planner.scenario import Scenario

    sc = tmp_path / "equal.yaml"
    sc.write_text(f"contact_bounds_m: {{{key}: [0.2, 0.2]}}\n")
    for command in ("plan", "forces"):
        refused(capsys, tmp_path, [command, str(sc), "--out", str(tmp_path / "out")], f"contact_bounds_m.{key}", "low < high")
    # the planner's own rule is the same one: equal bounds are refused there too, a free interval accepted
    problem = problem_from_case(prepare_case(Scenario.from_mapping({"contact_bounds_m": {key: [0.2, 0.25]}})))
    assert problem.contact_bounds_m[key] == (0.2, 0.25)
    with pytest.raises(InputError, match=f"contact_bounds_m.{key}"):
        dataclasses.replace(problem, contact_bounds_m=problem.contact_bounds_m | {key: (0.2, 0.2)})
    zero = tmp_path / "zero.yaml"
    zero.write_text(f"contact_bounds_m: {{{key}: [0.0, 0.2]}}\n")
    refused(capsys, tmp_path, ["forces", str(zero)], f"contact_bounds_m.{key}", "(0,")


def test_result_files_given_as_the_scenario(tmp_path, capsys):
    """A plan.json or forces.json passed as the scenario is named as such (its first unknown
    top-level key), not by a field inside one of its sections."""
    out = tmp_path / "out"
    assert main(["forces", str(DEFAULT), "--out", str(out)]) == 0
    capsys.readouterr()
    forces_json = out / "forces.json"
    err = refused(capsys, tmp_path, ["forces", str(forces_json)], "error: status = ", "looks like a forces.json", "not a scenario")
    assert "patient." not in err
    plan_like = tmp_path / "plan.json"  # the top level of a plan.json (its sections' contents do not matter here)
    plan_like.write_text(json.dumps({"package": {"name": "transfer_planner", "version": "0"}, "scenario": {"source": "x"},
                                     "status": "feasible", "patient": {"sex": "male", "mu": 0.5}, "knots": [],
                                     "warm_start": {"x": [0.0]}}))
    for command in ("forces", "plan"):
        err = refused(capsys, tmp_path, [command, str(plan_like), "--out", str(tmp_path / "o2")], "error: package = ",
                      "looks like a plan.json", "resolved_scenario.yaml")
        assert "patient.mu" not in err
    typo = tmp_path / "typo.yaml"
    typo.write_text("patiant: {sex: male}\npatient: {mu: 0.5}\n")
    refused(capsys, tmp_path, ["forces", str(typo)], "error: patiant = ", "unknown key; allowed here: patient, bed")


def test_deep_nesting_in_side_files(tmp_path, capsys):
    """The same crash class in the files a scenario points to: a weights sidecar and a robot's limits file."""
    import shutil

    from transfer_planner.surrogate.weights import default_weights_path

    weights = tmp_path / "w.npz"
    shutil.copy(default_weights_path(), weights)
    (tmp_path / "w.json").write_text("[" * 100_000 + "]" * 100_000)
    refused(capsys, tmp_path, ["forces", "--weights", str(weights), "--out", str(tmp_path / "out")],
            "forces.closure.weights", "nested too deeply")
    robots = Path(__import__("transfer_planner").__file__).parent / "data" / "robots"
    shutil.copy(robots / "nursing_robot.urdf", tmp_path / "r.urdf")
    (tmp_path / "r.limits.yaml").write_text("joints: " + "[" * 3000 + "]" * 3000 + "\n")
    refused(capsys, tmp_path, ["robot", "show", "--urdf", str(tmp_path / "r.urdf"), "--out", str(tmp_path / "fig")],
            "limits", "nested too deeply")
    sc = tmp_path / "robot.yaml"
    sc.write_text(f"robot: {{urdf: {tmp_path / 'r.urdf'}}}\n")
    refused(capsys, tmp_path, ["forces", str(sc), "--out", str(tmp_path / "out")], "robot.urdf", "nested too deeply")


def test_robot_picture_target_that_is_a_folder(tmp_path, capsys):
    out = tmp_path / "fig"
    (out / "robot_nursing_robot_carry.png").mkdir(parents=True)
    refused(capsys, tmp_path, ["robot", "show", "--config", "carry", "--out", str(out)], "--out",
            "robot_nursing_robot_carry.png is an existing folder")


@pytest.mark.parametrize("text, expect", [
    ("plan: {n_knots: 1" + "0" * 5000 + "}\n", ("plan.n_knots", "an integer of 5001 characters")),  # int() refuses > 4300 digits
    ("patient: {sex: male}\x00\n", ("scenario", "unacceptable character #x0000")),  # the YAML reader, before parsing
])
def test_scalars_the_yaml_library_cannot_read(tmp_path, capsys, text, expect):
    sc = tmp_path / "s.yaml"
    sc.write_text(text)
    refused(capsys, tmp_path, ["forces", str(sc), "--out", str(tmp_path / "out")], *expect)
