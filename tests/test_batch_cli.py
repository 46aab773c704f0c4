"""``transfer-planner batch``: bad input is one line, exit 2, nothing written; runs, populations, resume."""

from __future__ import annotations

import csv
from pathlib import Path

import pytest

from transfer_planner.batch.population import parse_bmi_mix, population_from_csv, virtual_population
from transfer_planner.cli import main
from transfer_planner.datagen.sampling import DEFAULT_BMI_RANGES
from transfer_planner.errors import InputError

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = str(ROOT / "scenarios" / "forces_default.yaml")
SMALL = ["--grid", "d_b=0.2:0.4:5", "d_t=0.12:0.3:5", "hip=70:100:2", "--no-progress", "--no-figures"]


def _no_robot(tmp_path: Path) -> str:
    p = tmp_path / "no_robot.yaml"
    p.write_text("robot: null\n")
    return str(p)


def _pop(tmp_path: Path, rows, header=("sex", "height_m", "mass_kg")) -> str:
    p = tmp_path / "pop.csv"
    with p.open("w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(header)
        w.writerows(rows)
    return str(p)


def _fails(capsys, argv, match: str):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert match in err, err


BAD_GRIDS = [
    (["--grid", "foo=1:2:3"], "unknown axis"),
    (["--grid", "d_b=0.1:0.3"], "expected low:high:n"),
    (["--grid", "d_b=0.1:0.3:x"], "low:high:n"),
    (["--grid", "d_b=0.3:0.1:3"], "low <= high"),
    (["--grid", "d_b=0.1:0.3:0"], "number of points"),
    (["--grid", "hip=60:130:3"], "allowed range is [-30, 120] deg"),
    (["--grid", "mu=0.05"], "allowed range is [0.1, 1]"),
    (["--grid", "d_b=0.1:0.3:3", "d_b_frac=0.2:0.5:3"], "already given"),
    (["--grid", "d_b=0.1:0.9:3"], "beyond patient 0's upper body"),
    (["--grid", "d_b=0.1:0.3:1"], "one point needs low == high"),
    (["--chunk-size", "1000"], "multiple of the evaluation block"),
    (["--scheduler", "localhost:8786"], "tcp://host:8786"),
    (["--bmi-mix", "normal=1"], "only go with --virtual"),
    (["--virtual", "0"], "number of people"),
    (["--virtual", "4", "--bmi-mix", "slim=1"], "expected class=fraction"),
    (["--virtual", "4", "--bmi-mix", "normal=0"], "must not all be zero"),
    (["--threads", "0"], "--threads"),
]


@pytest.mark.parametrize("extra, match", BAD_GRIDS)
def test_bad_flags_are_one_line_exit_2_nothing_written(tmp_path, capsys, extra, match):
    out = tmp_path / "out"
    _fails(capsys, ["batch", SCENARIO, "--out", str(out), *extra], match)
    assert not out.exists()


BAD_POPULATIONS = [
    ([("male", "1.8", "80")], ("sex", "height_m"), "missing mass_kg"),
    ([("male", "1.8", "80", "1")], ("sex", "height_m", "mass_kg", "weight"), "unknown or repeated column"),
    ([("man", "1.8", "80")], None, "row 2: sex"),
    ([("male", "tall", "80")], None, "row 2: height_m"),
    ([("male", "1.8", "80"), ("female", "1.6", "600")], None, "row 3: mass_kg"),
    ([("male", "1.8", "80", "p1"), ("male", "1.7", "70", "p1")], ("sex", "height_m", "mass_kg", "patient_id"), "repeated"),
    ([], None, "has no patient rows"),
    ([("male", "1.8")], None, "expected 3 fields"),
    ([("male", "1.2", "200")], None, "patient 0"),  # BMI 139: outside the anthropometric tables
]


@pytest.mark.parametrize("rows, header, match", BAD_POPULATIONS)
def test_bad_population_files(tmp_path, capsys, rows, header, match):
    pop = _pop(tmp_path, rows, header or ("sex", "height_m", "mass_kg"))
    out = tmp_path / "out"
    _fails(capsys, ["batch", SCENARIO, "--population", pop, "--out", str(out), *SMALL], match)
    assert not out.exists()


def test_robot_needs_a_robot_and_out_must_be_this_run(tmp_path, capsys):
    _fails(capsys, ["batch", _no_robot(tmp_path), "--robot", "--out", str(tmp_path / "r")], "needs a robot section")
    other = tmp_path / "other"
    other.mkdir()
    (other / "notes.txt").write_text("x")
    _fails(capsys, ["batch", SCENARIO, "--out", str(other), *SMALL], "holds no batch manifest")
    assert sorted(p.name for p in other.iterdir()) == ["notes.txt"]


def test_population_run_summary_and_resume(tmp_path, capsys):
    pop = _pop(tmp_path, [("male", "1.80", "82", "young", "m1"), ("female", "1.62", "58", "senior", "f1")],
               ("sex", "height_m", "mass_kg", "age_group", "patient_id"))
    out = tmp_path / "out"
    argv = ["batch", _no_robot(tmp_path), "--population", pop, "--out", str(out), *SMALL[:-1]]
    assert main(argv) == 0
    first = capsys.readouterr().out
    assert "100 combinations" in first and "human: 1 chunks now" in first
    rows = list(csv.DictReader((out / "summary.csv").open()))
    assert [r["patient_id"] for r in rows] == ["m1", "f1"]
    assert [r["age_group"] for r in rows] == ["young", "senior"]
    assert all(0.0 <= float(r["feasible_fraction"]) <= 1.0 for r in rows)
    assert sorted(p.name for p in (out / "figures").iterdir()) == ["heatmap_back_pressure_f1.png", "heatmap_back_pressure_m1.png", "population.png"]
    assert main(argv) == 0  # the same command again: resumed, nothing left to do
    assert "human: 0 chunks now (all done before)" in capsys.readouterr().out
    changed = ["batch", _no_robot(tmp_path), "--population", pop, "--out", str(out), "--grid", "d_b=0.2:0.4:6", "d_t=0.12:0.3:5"]
    _fails(capsys, changed, "holds a different batch run")


def test_population_file_and_virtual_population():
    assert population_from_csv  # imported API
    with pytest.raises(InputError, match="must be an existing CSV file"):
        population_from_csv("/nonexistent/pop.csv")
    mix = parse_bmi_mix("normal=3,obese=1")
    assert mix == {"underweight": 0.0, "normal": 0.75, "overweight": 0.0, "obese": 0.25}
    pop = virtual_population(8, seed=5, bmi_mix=mix)
    bmis = [p.bmi for p in pop]
    assert sum(DEFAULT_BMI_RANGES["normal"][0] <= b < DEFAULT_BMI_RANGES["normal"][1] for b in bmis) == 6
    assert sum(DEFAULT_BMI_RANGES["obese"][0] <= b <= DEFAULT_BMI_RANGES["obese"][1] for b in bmis) == 2
    assert {p.sex for p in pop} == {"male", "female"}
    # the same people as the data-set generator's subjects of the same seed
    from transfer_planner.datagen.sampling import SamplingConfig, make_subject, subject_seeds

    seqs, _ = subject_seeds(5, 64)
    for p in pop:
        i = int(p.patient_id[1:])
        s, _ = make_subject(i, seqs[i], SamplingConfig())
        assert (s.sex, s.height_m, s.mass_kg, s.age_group) == (p.sex, p.height_m, p.mass_kg, p.age_group)


def test_training_domain_warning_and_strict_domain(tmp_path, capsys, caplog):
    from transfer_planner.batch import describe, parse_grid
    from transfer_planner.batch.description import domain_violations
    from transfer_planner.scenario import Scenario
    from transfer_planner.surrogate import load_default_weights

    domain = load_default_weights().domain
    if "mu" not in domain:
        pytest.skip("the shipped weights record no training domain")
    s = Scenario.from_mapping({"robot": None})
    inside = parse_grid(["d_b=0.2:0.4:3", "d_t=0.12:0.3:3", "mu=0.3:0.8:2"])
    assert domain_violations(s, describe(s, inside).axes, describe(s, inside).patients) == []
    d = describe(s, parse_grid(["d_b=0.2:0.4:3", "d_t=0.12:0.3:3", "neck=50"]))
    found = domain_violations(s, d.axes, d.patients)
    assert len(found) == 1 and found[0].startswith("theta_n_rad range [0.8727, 0.8727] outside the training domain")
    strict = tmp_path / "strict.yaml"
    strict.write_text("robot: null\nstrict_domain: true\n")
    out = tmp_path / "out"
    _fails(capsys, ["batch", str(strict), "--grid", "neck=50", "--out", str(out)], "outside the surrogate's training domain: theta_n_rad")
    assert not out.exists()


def test_the_combination_limit_applies_to_patients_times_grid(tmp_path, capsys):
    """Each factor passes alone (10 patients; a 1e12 grid is the limit), the product (1e13) does
    not: exit 2, one line naming the factors and the product, nothing written."""
    pop = _pop(tmp_path, [("male", f"1.7{i}", f"7{i}") for i in range(10)])
    out = tmp_path / "out"
    grid = ["--grid", "d_b=0.1:0.4:1000", "d_t=0.1:0.3:1000", "hip=60:100:1000", "knee=40:100:1000"]
    _fails(capsys, ["batch", SCENARIO, "--population", pop, "--out", str(out), *grid],
           "population x --grid = '10 patients x hip 1000 x knee 1000 x d_b 1000 x d_t 1000': 1e+13 combinations; at most 1e+12")
    assert not out.exists()
    # the scenario's default contact axes (21 x 21 points) count too: 2.3e9 given x 441 > 1e12
    grid = ["--grid", "hip=60:100:1000", "knee=40:100:1000", "trunk=20:40:2300"]
    _fails(capsys, ["batch", SCENARIO, "--out", str(out), *grid], "1.01e+12 combinations")
    assert not out.exists()
