"""URDF + side-file parsing: structure, physical validity, limits, bad input."""

import shutil

import numpy as np
import pytest

from transfer_planner.errors import InputError
from transfer_planner.robot import load_robot, packaged_urdf

ROBOTS = ("nursing_robot", "nursing_robot_small")


@pytest.mark.parametrize("name", ROBOTS)
def test_structure_and_limits(name):
    model = load_robot(name)
    assert model.n_dof == 17
    assert [model.joint_types[j] for j in model.group_indices("base")] == ["prismatic", "prismatic", "revolute"]
    assert len(model.groups["torso"]) == 2 and len(model.groups["left"]) == len(model.groups["right"]) == 6
    for arr in (model.max_velocity, model.max_acceleration, model.max_jerk, model.max_effort):
        assert np.all(np.isfinite(arr)) and np.all(arr > 0)
    assert np.all(model.lower < model.upper)
    # 2R coupled pairs: URDF effort = sum of the pair's two motors
    assert len(model.coupled_pairs) == 6
    for pair in model.coupled_pairs:
        for joint in pair.joints:
            assert model.max_effort[model.joint_index(joint)] == pytest.approx(2 * pair.motor_torque_Nm)
    for side in ("left", "right"):
        pad = model.pads[side]
        assert pad.frame in model.link_names and 0.04 <= pad.radius_m <= 0.08 and pad.length_m >= 0.4
    for config in ("home", "carry"):
        assert np.all(model.within_limits(model.configuration(config)))


def _copy_robot(tmp_path, urdf_edit=None, yaml_edit=None, name="r"):
    """Copy of the packaged nursing_robot (URDF + side file) with text edits; returns the URDF path."""
    src = packaged_urdf("nursing_robot")
    urdf_text, yaml_text = src.read_text(), src.with_name("nursing_robot.limits.yaml").read_text()
    for old, new in (urdf_edit or {}).items():
        assert old in urdf_text
        urdf_text = urdf_text.replace(old, new, 1)
    for old, new in (yaml_edit or {}).items():
        assert old in yaml_text
        yaml_text = yaml_text.replace(old, new, 1)
    (tmp_path / f"{name}.urdf").write_text(urdf_text)
    (tmp_path / f"{name}.limits.yaml").write_text(yaml_text)
    return tmp_path / f"{name}.urdf"


@pytest.mark.parametrize(
    "old, new, needle",
    [
        ('<mass value="1"/>', '<mass value="0"/>', "mass"),
        ('ixx="0.0018"', 'ixx="-0.0018"', "principal moments must be > 0"),
        ('ixx="0.0018"', 'ixx="0.1"', "triangle inequality"),
    ],
)
def test_invalid_inertia_is_rejected(tmp_path, old, new, needle):
    with pytest.raises(InputError, match=needle):
        load_robot(_copy_robot(tmp_path, urdf_edit={old: new}))


def test_pair_effort_must_match_motor_torque(tmp_path):
    urdf = _copy_robot(tmp_path, yaml_edit={"motor_torque_Nm: 120.0": "motor_torque_Nm: 121.0"})
    with pytest.raises(InputError, match=r"left_upper_arm_yaw\.limit\.effort.*2 x motor_torque_Nm = 242"):
        load_robot(urdf)
    # within 1e-9 relative is accepted
    urdf = _copy_robot(tmp_path, yaml_edit={"motor_torque_Nm: 120.0": "motor_torque_Nm: 120.00000000001"})
    assert load_robot(urdf).n_dof == 17


def test_model_is_frozen():
    model = load_robot()
    with pytest.raises(AttributeError):
        model.name = "other"
    with pytest.raises(ValueError):
        model.lower[0] = 1.0


def test_labels_strip_group_prefix():
    big, small = load_robot("nursing_robot"), load_robot("nursing_robot_small")
    assert big.joint_label("left_shoulder_pitch") == "left/shoulder_pitch"
    assert small.joint_label("r_elbow_pitch") == "right/elbow_pitch"
    assert big.joint_label("hip_pitch") == "torso/hip_pitch"


def test_bad_inputs_raise_input_error(tmp_path):
    with pytest.raises(InputError, match="file not found"):
        load_robot(tmp_path / "missing.urdf")
    src = packaged_urdf("nursing_robot")
    urdf = tmp_path / "r.urdf"
    shutil.copy(src, urdf)
    with pytest.raises(InputError, match="limits.yaml"):
        load_robot(urdf)  # no side file next to it
    shutil.copy(src.with_name("nursing_robot.limits.yaml"), tmp_path / "r.limits.yaml")
    assert load_robot(urdf).n_dof == 17
    bad = tmp_path / "bad.urdf"
    bad.write_text(src.read_text().replace('ixx="0.0018"', 'ixx="0.1"', 1))  # left pad: violates the triangle inequality
    shutil.copy(src.with_name("nursing_robot.limits.yaml"), tmp_path / "bad.limits.yaml")
    with pytest.raises(InputError, match="triangle inequality"):
        load_robot(bad)
    broken = tmp_path / "broken.urdf"
    broken.write_text("<robot name='x'><link name='a'>")
    with pytest.raises(InputError, match="is not valid XML"):
        load_robot(broken)
