# Limits and semantics of nursing_robot_small.urdf that URDF cannot express (read by transfer_planner.robot).
# Units SI: rad, rad/s^2, rad/s^3 for revolute joints; m, m/s^2, m/s^3 for prismatic ones; N.m.
# Variant: shoulder and elbow pitch axes are +y here, so raising the arm forward is negative.
robot: nursing_robot_small

# Per actuated joint: max_acceleration and max_jerk (position, velocity and effort are in the URDF).
joints:
  base_px: {max_acceleration: 0.4, max_jerk: 1.5}
  base_py: {max_acceleration: 0.4, max_jerk: 1.5}
  base_rz: {max_acceleration: 0.8, max_jerk: 3.0}
  torso_yaw: {max_acceleration: 1.2, max_jerk: 5.0}
  torso_pitch: {max_acceleration: 0.8, max_jerk: 3.0}
  l_shoulder_pitch: {max_acceleration: 1.6, max_jerk: 8.0}
  l_shoulder_roll: {max_acceleration: 1.6, max_jerk: 8.0}
  l_upper_arm_yaw: {max_acceleration: 2.0, max_jerk: 10.0}
  l_elbow_pitch: {max_acceleration: 2.0, max_jerk: 10.0}
  l_wrist_pitch: {max_acceleration: 3.0, max_jerk: 15.0}
  l_wrist_yaw: {max_acceleration: 3.0, max_jerk: 15.0}
  r_shoulder_pitch: {max_acceleration: 1.6, max_jerk: 8.0}
  r_shoulder_roll: {max_acceleration: 1.6, max_jerk: 8.0}
  r_upper_arm_yaw: {max_acceleration: 2.0, max_jerk: 10.0}
  r_elbow_pitch: {max_acceleration: 2.0, max_jerk: 10.0}
  r_wrist_pitch: {max_acceleration: 3.0, max_jerk: 15.0}
  r_wrist_yaw: {max_acceleration: 3.0, max_jerk: 15.0}

# 2R coupled joint pairs (bevel differential): joint_1 = m1 + m2, joint_2 = m1 - m2 (unit ratio,
# motor torques at the gearbox output). Each motor gives motor_torque_Nm, so one joint alone
# reaches 2 x motor_torque_Nm (the URDF effort) and the pair obeys |tau_1| + |tau_2| <= 2 x motor_torque_Nm.
coupled_pairs:
  l_shoulder: {joints: [l_shoulder_pitch, l_shoulder_roll], motor_torque_Nm: 120.0}
  l_elbow: {joints: [l_upper_arm_yaw, l_elbow_pitch], motor_torque_Nm: 80.0}
  l_wrist: {joints: [l_wrist_pitch, l_wrist_yaw], motor_torque_Nm: 20.0}
  r_shoulder: {joints: [r_shoulder_pitch, r_shoulder_roll], motor_torque_Nm: 120.0}
  r_elbow: {joints: [r_upper_arm_yaw, r_elbow_pitch], motor_torque_Nm: 80.0}
  r_wrist: {joints: [r_wrist_pitch, r_wrist_yaw], motor_torque_Nm: 20.0}

# Joint groups: the base is held fixed by the support-pose IK; torso and arms are solved.
groups:
  base: [base_px, base_py, base_rz]
  torso: [torso_yaw, torso_pitch]
  left: [l_shoulder_pitch, l_shoulder_roll, l_upper_arm_yaw, l_elbow_pitch, l_wrist_pitch, l_wrist_yaw]
  right: [r_shoulder_pitch, r_shoulder_roll, r_upper_arm_yaw, r_elbow_pitch, r_wrist_pitch, r_wrist_yaw]

# Forearm pad frames (frame origin at the pad centre, +x along the forearm; radius and length
# come from the pad link's collision cylinder in the URDF).
pads:
  left: l_forearm_pad
  right: r_forearm_pad

# Named configurations (joints not listed are 0). home: upright, arms hanging, forearms forward.
# carry: leaning 0.25 rad with upper arms vertical and abducted 0.2 rad, forearms horizontal.
configurations:
  home: {}
  carry:
    torso_pitch: 0.25
    l_shoulder_pitch: -0.25
    l_shoulder_roll: 0.2
    r_shoulder_pitch: -0.25
    r_shoulder_roll: -0.2

# Configuration the support-pose IK stays close to (redundancy criterion).
comfort: carry
