<?xml version="1.0"?>
<!--
  nursing_robot_small: a smaller variant of nursing_robot (for small adults and children) with
  different dimensions, limits, joint names (prefixes l_/r_, base_px/base_py/base_rz,
  torso_yaw/torso_pitch), the right arm listed first and shoulder/elbow pitch axes along +y.
  It exists so that no code is hard-coded to one robot.

  Frames: robot (base_link) x forward, y left, z up; root link "world" is the floor frame.
  * base 0.60 x 0.46 x 0.26 m, 90 kg; waist yaw at z = 0.26 m, torso pitch at z = 0.50 m.
  * torso 0.52 m: shoulders at z = 1.02 m upright, 0.04 m forward, 0.20 m either side.
  * upper arm 0.30 m, forearm 0.48 m; pad radius 0.05 m, length 0.40 m, centred 0.26 m from the
    elbow (spans 0.06-0.46 m); frame <l|r>_forearm_pad at its centre, +x = forearm axis.
  * 2R coupled pairs: shoulder 2 x 120 = 240 N.m, elbow 2 x 80 = 160 N.m, wrist 2 x 20 = 40 N.m;
    torso pitch 500 N.m. Acceleration and jerk limits in nursing_robot_small.limits.yaml.
  * zero configuration: torso upright, upper arms hanging, forearms horizontal along +x.
  * collision: every link with a body has one <collision> element equal to its visual; see
    README.md "Collision geometry".
-->
<robot name="nursing_robot_small">
  <link name="world"/>
  <!-- planar base: x, y translation and yaw (mecanum wheels, holonomic) -->
  <joint name="base_px" type="prismatic">
    <parent link="world"/>
    <child link="base_px_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-5" upper="5" velocity="0.5" effort="400"/>
  </joint>
  <link name="base_px_link"/>
  <joint name="base_py" type="prismatic">
    <parent link="base_px_link"/>
    <child link="base_py_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-5" upper="5" velocity="0.5" effort="400"/>
  </joint>
  <link name="base_py_link"/>
  <joint name="base_rz" type="revolute">
    <parent link="base_py_link"/>
    <child link="base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="3.1416" velocity="0.8" effort="150"/>
  </joint>
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.13" rpy="0 0 0"/>
      <mass value="90"/>
      <inertia ixx="2.094" ixy="0" ixz="0" iyy="3.207" iyz="0" izz="4.287"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.13" rpy="0 0 0"/>
      <geometry><box size="0.6 0.46 0.26"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.13" rpy="0 0 0"/>
      <geometry><box size="0.6 0.46 0.26"/></geometry>
    </collision>
  </link>
  <!-- torso: waist yaw (left-right swing) on top of the base -->
  <joint name="torso_yaw" type="revolute">
    <parent link="base_link"/>
    <child link="waist_link"/>
    <origin xyz="0 0 0.26" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.2" upper="1.2" velocity="0.6" effort="150"/>
  </joint>
  <link name="waist_link">
    <inertial>
      <origin xyz="0 0 0.12" rpy="0 0 0"/>
      <mass value="7"/>
      <inertia ixx="0.054775" ixy="0" ixz="0" iyy="0.054775" iyz="0" izz="0.04235"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.12" rpy="0 0 0"/>
      <geometry><cylinder radius="0.11" length="0.24"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.12" rpy="0 0 0"/>
      <geometry><cylinder radius="0.11" length="0.24"/></geometry>
    </collision>
  </link>
  <!-- torso: hip pitch (forward-backward bend), positive bends forward -->
  <joint name="torso_pitch" type="revolute">
    <parent link="waist_link"/>
    <child link="torso_link"/>
    <origin xyz="0 0 0.24" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.2" upper="0.7" velocity="0.5" effort="500"/>
  </joint>
  <link name="torso_link">
    <inertial>
      <origin xyz="0 0 0.26" rpy="0 0 0"/>
      <mass value="18"/>
      <inertia ixx="0.6" ixy="0" ixz="0" iyy="0.4782" iyz="0" izz="0.267"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.26" rpy="0 0 0"/>
      <geometry><box size="0.22 0.36 0.52"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.26" rpy="0 0 0"/>
      <geometry><box size="0.22 0.36 0.52"/></geometry>
    </collision>
  </link>
  <!-- ===== right arm: three 2R coupled joint pairs (shoulder, elbow, wrist) ===== -->
  <!-- 2R coupled pair "shoulder" (joint 1 of 2): two motors of 120 N.m each, joint effort = sum = 240 N.m -->
  <joint name="r_shoulder_pitch" type="revolute">
    <parent link="torso_link"/>
    <child link="r_shoulder_link"/>
    <origin xyz="0.04 -0.2 0.52" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.2" upper="0.6" velocity="1" effort="240"/>
  </joint>
  <link name="r_shoulder_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.00144" ixy="0" ixz="0" iyy="0.00144" iyz="0" izz="0.00144"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
  </link>
  <!-- 2R coupled pair "shoulder" (joint 2 of 2); positive roll moves the elbow towards +y -->
  <joint name="r_shoulder_roll" type="revolute">
    <parent link="r_shoulder_link"/>
    <child link="r_upper_arm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.2" upper="0.3" velocity="1" effort="240"/>
  </joint>
  <link name="r_upper_arm_link">
    <inertial>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <mass value="3.5"/>
      <inertia ixx="0.0280219" ixy="0" ixz="0" iyy="0.0280219" iyz="0" izz="0.00354375"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.3"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.3"/></geometry>
    </collision>
  </link>
  <!-- 2R coupled pair "elbow" (joint 1 of 2: rotation about the upper-arm axis): two motors of 80 N.m each, joint effort 160 N.m -->
  <joint name="r_upper_arm_yaw" type="revolute">
    <parent link="r_upper_arm_link"/>
    <child link="r_elbow_link"/>
    <origin xyz="0 0 -0.3" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.2" upper="1.2" velocity="1.2" effort="160"/>
  </joint>
  <link name="r_elbow_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.7"/>
      <inertia ixx="0.0007" ixy="0" ixz="0" iyy="0.0007" iyz="0" izz="0.0007"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
  </link>
  <!-- 2R coupled pair "elbow" (joint 2 of 2): at zero the forearm points along +x, at 90 deg to the upper arm -->
  <joint name="r_elbow_pitch" type="revolute">
    <parent link="r_elbow_link"/>
    <child link="r_forearm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2" upper="1" velocity="1.2" effort="160"/>
  </joint>
  <link name="r_forearm_link">
    <inertial>
      <origin xyz="0.24 0 0" rpy="0 0 0"/>
      <mass value="2.8"/>
      <inertia ixx="0.00224" ixy="0" ixz="0" iyy="0.05488" iyz="0" izz="0.05488"/>
    </inertial>
    <visual>
      <origin xyz="0.24 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.04" length="0.48"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.24 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.04" length="0.48"/></geometry>
    </collision>
  </link>
  <!-- padded support cylinder: frame at the pad centre, +x = forearm axis (elbow to hand), radius 0.05 m, length 0.4 m -->
  <joint name="r_forearm_pad_joint" type="fixed">
    <parent link="r_forearm_link"/>
    <child link="r_forearm_pad"/>
    <origin xyz="0.26 0 0" rpy="0 0 0"/>
  </joint>
  <link name="r_forearm_pad">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.00075" ixy="0" ixz="0" iyy="0.008375" iyz="0" izz="0.008375"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.05" length="0.4"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.05" length="0.4"/></geometry>
    </collision>
  </link>
  <!-- 2R coupled pair "wrist" (joint 1 of 2): two motors of 20 N.m each, joint effort 40 N.m -->
  <joint name="r_wrist_pitch" type="revolute">
    <parent link="r_forearm_link"/>
    <child link="r_wrist_link"/>
    <origin xyz="0.48 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.9" upper="0.9" velocity="1.5" effort="40"/>
  </joint>
  <link name="r_wrist_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.000147" ixy="0" ixz="0" iyy="0.000147" iyz="0" izz="0.000147"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry>
    </collision>
  </link>
  <!-- 2R coupled pair "wrist" (joint 2 of 2) -->
  <joint name="r_wrist_yaw" type="revolute">
    <parent link="r_wrist_link"/>
    <child link="r_hand_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.9" upper="0.9" velocity="1.5" effort="40"/>
  </joint>
  <link name="r_hand_link">
    <inertial>
      <origin xyz="0.06 0 0" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.000193333" ixy="0" ixz="0" iyy="0.00051" iyz="0" izz="0.000643333"/>
    </inertial>
    <visual>
      <origin xyz="0.06 0 0" rpy="0 0 0"/>
      <geometry><box size="0.12 0.07 0.03"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.06 0 0" rpy="0 0 0"/>
      <geometry><box size="0.12 0.07 0.03"/></geometry>
    </collision>
  </link>
  <!-- ===== left arm: three 2R coupled joint pairs (shoulder, elbow, wrist) ===== -->
  <!-- 2R coupled pair "shoulder" (joint 1 of 2): two motors of 120 N.m each, joint effort = sum = 240 N.m -->
  <joint name="l_shoulder_pitch" type="revolute">
    <parent link="torso_link"/>
    <child link="l_shoulder_link"/>
    <origin xyz="0.04 0.2 0.52" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-2.2" upper="0.6" velocity="1" effort="240"/>
  </joint>
  <link name="l_shoulder_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.00144" ixy="0" ixz="0" iyy="0.00144" iyz="0" izz="0.00144"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.06"/></geometry>
    </collision>
  </link>
  <!-- 2R coupled pair "shoulder" (joint 2 of 2); positive roll moves the elbow towards +y -->
  <joint name="l_shoulder_roll" type="revolute">
    <parent link="l_shoulder_link"/>
    <child link="l_upper_arm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.3" upper="1.2" velocity="1" effort="240"/>
  </joint>
  <link name="l_upper_arm_link">
    <inertial>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <mass value="3.5"/>
      <inertia ixx="0.0280219" ixy="0" ixz="0" iyy="0.0280219" iyz="0" izz="0.00354375"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.3"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.3"/></geometry>
    </collision>
  </link>
  <!-- 2R coupled pair "elbow" (joint 1 of 2: rotation about the upper-arm axis): two motors of 80 N.m each, joint effort 160 N.m -->
  <joint name="l_upper_arm_yaw" type="revolute">
    <parent link="l_upper_arm_link"/>
    <child link="l_elbow_link"/>
    <origin xyz="0 0 -0.3" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.2" upper="1.2" velocity="1.2" effort="160"/>
  </joint>
  <link name="l_elbow_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.7"/>
      <inertia ixx="0.0007" ixy="0" ixz="0" iyy="0.0007" iyz="0" izz="0.0007"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.05"/></geometry>
    </collision>
  </link>
  <!-- 2R coupled pair "elbow" (joint 2 of 2): at zero the forearm points along +x, at 90 deg to the upper arm -->
  <joint name="l_elbow_pitch" type="revolute">
    <parent link="l_elbow_link"/>
    <child link="l_forearm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2" upper="1" velocity="1.2" effort="160"/>
  </joint>
  <link name="l_forearm_link">
    <inertial>
      <origin xyz="0.24 0 0" rpy="0 0 0"/>
      <mass value="2.8"/>
      <inertia ixx="0.00224" ixy="0" ixz="0" iyy="0.05488" iyz="0" izz="0.05488"/>
    </inertial>
    <visual>
      <origin xyz="0.24 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.04" length="0.48"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.24 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.04" length="0.48"/></geometry>
    </collision>
  </link>
  <!-- padded support cylinder: frame at the pad centre, +x = forearm axis (elbow to hand), radius 0.05 m, length 0.4 m -->
  <joint name="l_forearm_pad_joint" type="fixed">
    <parent link="l_forearm_link"/>
    <child link="l_forearm_pad"/>
    <origin xyz="0.26 0 0" rpy="0 0 0"/>
  </joint>
  <link name="l_forearm_pad">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.00075" ixy="0" ixz="0" iyy="0.008375" iyz="0" izz="0.008375"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.05" length="0.4"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.05" length="0.4"/></geometry>
    </collision>
  </link>
  <!-- 2R coupled pair "wrist" (joint 1 of 2): two motors of 20 N.m each, joint effort 40 N.m -->
  <joint name="l_wrist_pitch" type="revolute">
    <parent link="l_forearm_link"/>
    <child link="l_wrist_link"/>
    <origin xyz="0.48 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.9" upper="0.9" velocity="1.5" effort="40"/>
  </joint>
  <link name="l_wrist_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3"/>
      <inertia ixx="0.000147" ixy="0" ixz="0" iyy="0.000147" iyz="0" izz="0.000147"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.035"/></geometry>
    </collision>
  </link>
  <!-- 2R coupled pair "wrist" (joint 2 of 2) -->
  <joint name="l_wrist_yaw" type="revolute">
    <parent link="l_wrist_link"/>
    <child link="l_hand_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.9" upper="0.9" velocity="1.5" effort="40"/>
  </joint>
  <link name="l_hand_link">
    <inertial>
      <origin xyz="0.06 0 0" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.000193333" ixy="0" ixz="0" iyy="0.00051" iyz="0" izz="0.000643333"/>
    </inertial>
    <visual>
      <origin xyz="0.06 0 0" rpy="0 0 0"/>
      <geometry><box size="0.12 0.07 0.03"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.06 0 0" rpy="0 0 0"/>
      <geometry><box size="0.12 0.07 0.03"/></geometry>
    </collision>
  </link>
</robot>
