"""CLI ``transfer-planner robot show``: table, PNG, one-line errors with exit code 2."""


import pytest

from transfer_planner.robot import packaged_urdf

from transfer_planner.cli import main


@pytest.mark.parametrize("extra", [["--config", "carry"], ["--urdf", "nursing_robot_small"]])
def test_robot_show_writes_png(tmp_path, capsys, extra):
    assert main(["robot", "show", "--out", str(tmp_path), *extra]) == 0
    out = capsys.readouterr().out
    pngs = list(tmp_path.glob("robot_*.png"))
    assert len(pngs) == 1 and pngs[0].stat().st_size > 10_000
    assert f"picture: {pngs[0]}" in out
    assert "effort_max" in out and "shoulder_pitch" in out


def test_robot_show_explicit_q(tmp_path, capsys):
    q = ",".join(["0"] * 17)
    assert main(["robot", "show", "--q", q, "--out", str(tmp_path)]) == 0
    assert (tmp_path / "robot_nursing_robot_custom.png").is_file()


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["--urdf", "/no/such/robot.urdf"], "--urdf"),
        (["--q", "0,1,2"], "--q"),
        (["--q", ",".join(["9"] * 17)], "--q[2] (base_yaw)"),
        (["--config", "dance"], "config"),
    ],
)
def test_robot_show_bad_input_exit_2(tmp_path, capsys, argv, needle):
    assert main(["robot", "show", "--out", str(tmp_path), *argv]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and needle in err and len(err.strip().splitlines()) == 1
    assert not list(tmp_path.glob("*.png"))


def _exit_2_one_line(tmp_path, capsys, urdf, needle):
    assert main(["robot", "show", "--out", str(tmp_path / "out"), "--urdf", str(urdf)]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and needle in lines[0], captured.err
    assert "Traceback" not in captured.err and not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    "old, new, needle",
    [
        ("base_x: {max_acceleration: 0.5, max_jerk: 2.0}", "base_x: {max_acceleration: 0.5}",
         "limits.joints.base_x.max_jerk"),
        ("base_x: {max_acceleration: 0.5, max_jerk: 2.0}", "base_x: 3", "limits.joints.base_x = 3"),
        ("    hip_pitch: 0.25", "    hip_pitch: abc", "limits.configurations.carry.hip_pitch = 'abc'"),
        ("base_x: {max_acceleration: 0.5, max_jerk: 2.0}", "base_x: {max_acceleration: 0.5, max_jerk: 2.0, jerk: 1}",
         "limits.joints.base_x.jerk = 1: unknown key"),
        ("motor_torque_Nm: 250.0}", "motor_torque_Nm: 250.0, ratio: 1}", "limits.coupled_pairs.left_shoulder.ratio"),
    ],
)
def test_bad_side_file_exit_2_one_line(tmp_path, capsys, old, new, needle):
    src = packaged_urdf("nursing_robot")
    text = src.with_name("nursing_robot.limits.yaml").read_text()
    assert old in text
    (tmp_path / "r.urdf").write_text(src.read_text())
    (tmp_path / "r.limits.yaml").write_text(text.replace(old, new, 1))
    _exit_2_one_line(tmp_path, capsys, tmp_path / "r.urdf", needle)


def test_side_file_groups_as_list_exit_2(tmp_path, capsys):
    src = packaged_urdf("nursing_robot")
    lines = src.with_name("nursing_robot.limits.yaml").read_text().splitlines()
    start = lines.index("groups:")
    end = next(i for i in range(start + 1, len(lines)) if not lines[i].startswith("  "))
    (tmp_path / "r.urdf").write_text(src.read_text())
    (tmp_path / "r.limits.yaml").write_text("\n".join([*lines[:start], "groups: [base_x]", *lines[end:]]) + "\n")
    _exit_2_one_line(tmp_path, capsys, tmp_path / "r.urdf", "limits.groups = ['base_x']")


def test_non_xml_urdf_exit_2_one_line(tmp_path, capsys):
    (tmp_path / "r.urdf").write_text("this is not XML\n")
    (tmp_path / "r.limits.yaml").write_text(packaged_urdf("nursing_robot").with_name("nursing_robot.limits.yaml").read_text())
    _exit_2_one_line(tmp_path, capsys, tmp_path / "r.urdf", "is not valid XML")


def test_unwritable_out_fails_before_any_work(tmp_path, capsys):
    (tmp_path / "file").write_text("")  # a regular file cannot hold a folder, even for root
    assert main(["robot", "show", "--out", str(tmp_path / "file" / "pics")]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and len(captured.err.strip().splitlines()) == 1 and "--out" in captured.err
