# Limits and semantics of nursing_robot.urdf that URDF cannot express (read by transfer_planner.robot).
# Units SI: rad, rad/s^2, rad/s^3 for revolute joints; m, m/s^2, m/s^3 for prismatic ones; N.m.
# Accelerations are about a third of what the drives reach unloaded: the patient's comfort sets them.
robot: nursing_robot

# Per actuated joint: max_acceleration and max_jerk (position, velocity and effort are in the URDF).
joints:
  base_x: {max_acceleration: 0.5, max_jerk: 2.0}
  base_y: {max_acceleration: 0.5, max_jerk: 2.0}
  base_yaw: {max_acceleration: 1.0, max_jerk: 4.0}
  waist_yaw: {max_acceleration: 1.5, max_jerk: 6.0}
  hip_pitch: {max_acceleration: 1.0, max_jerk: 4.0}
  left_shoulder_pitch: {max_acceleration: 2.0, max_jerk: 10.0}
  left_shoulder_roll: {max_acceleration: 2.0, max_jerk: 10.0}
  left_upper_arm_yaw: {max_acceleration: 2.5, max_jerk: 12.0}
  left_elbow_pitch: {max_acceleration: 2.5, max_jerk: 12.0}
  left_wrist_pitch: {max_acceleration: 4.0, max_jerk: 20.0}
  left_wrist_yaw: {max_acceleration: 4.0, max_jerk: 20.0}
  right_shoulder_pitch: {max_acceleration: 2.0, max_jerk: 10.0}
  right_shoulder_roll: {max_acceleration: 2.0, max_jerk: 10.0}
  right_upper_arm_yaw: {max_acceleration: 2.5, max_jerk: 12.0}
  right_elbow_pitch: {max_acceleration: 2.5, max_jerk: 12.0}
  right_wrist_pitch: {max_acceleration: 4.0, max_jerk: 20.0}
  right_wrist_yaw: {max_acceleration: 4.0, max_jerk: 20.0}

# 2R coupled joint pairs (bevel differential): joint_1 = m1 + m2, joint_2 = m1 - m2 (unit ratio,
# motor torques at the gearbox output). Each motor gives motor_torque_Nm, so one joint alone
# reaches 2 x motor_torque_Nm (the URDF effort) and the pair obeys |tau_1| + |tau_2| <= 2 x motor_torque_Nm.
coupled_pairs:
  left_shoulder: {joints: [left_shoulder_pitch, left_shoulder_roll], motor_torque_Nm: 250.0}
  left_elbow: {joints: [left_upper_arm_yaw, left_elbow_pitch], motor_torque_Nm: 120.0}
  left_wrist: {joints: [left_wrist_pitch, left_wrist_yaw], motor_torque_Nm: 30.0}
  right_shoulder: {joints: [right_shoulder_pitch, right_shoulder_roll], motor_torque_Nm: 250.0}
  right_elbow: {joints: [right_upper_arm_yaw, right_elbow_pitch], motor_torque_Nm: 120.0}
  right_wrist: {joints: [right_wrist_pitch, right_wrist_yaw], motor_torque_Nm: 30.0}

# Joint groups: the base is held fixed by the support-pose IK; torso and arms are solved.
groups:
  base: [base_x, base_y, base_yaw]
  torso: [waist_yaw, hip_pitch]
  left: [left_shoulder_pitch, left_shoulder_roll, left_upper_arm_yaw, left_elbow_pitch, left_wrist_pitch, left_wrist_yaw]
  right: [right_shoulder_pitch, right_shoulder_roll, right_upper_arm_yaw, right_elbow_pitch, right_wrist_pitch, right_wrist_yaw]

# Forearm pad frames (frame origin at the pad centre, +x along the forearm; radius and length
# come from the pad link's collision cylinder in the URDF).
pads:
  left: left_forearm_pad
  right: right_forearm_pad

# Named configurations (joints not listed are 0). home: upright, arms hanging, forearms forward.
# carry: leaning 0.25 rad with upper arms vertical and abducted 0.2 rad, forearms horizontal.
configurations:
  home: {}
  carry:
    hip_pitch: 0.25
    left_shoulder_pitch: 0.25
    left_shoulder_roll: 0.2
    right_shoulder_pitch: 0.25
    right_shoulder_roll: -0.2

# Configuration the support-pose IK stays close to (redundancy criterion).
comfort: carry
