"""CLI ``transfer-planner robot show``: table, PNG, one-line errors with exit code 2."""

import pytest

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
