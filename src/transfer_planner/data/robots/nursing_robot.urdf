<?xml version="1.0"?>
<!--
  nursing_robot: dual-arm nursing-care robot for cradle-hold patient transfer (transfer_planner).

  Frames: robot (base_link) x forward, y left, z up; the root link "world" is the floor frame.
  The patient lies across the robot's front: patient sagittal x maps to robot +y or -y.

  Dimensions (why):
  * base: mecanum platform 0.80 x 0.60 x 0.32 m, 150 kg (batteries + drives), planar joints
    base_x, base_y (prismatic) and base_yaw (revolute); front edge at x = 0.40 m.
  * torso: waist yaw at z = 0.32 m (top of the base), hip pitch at z = 0.62 m; torso 0.62 m tall,
    so the shoulders are at z = 1.24 m upright (1.21 m at the 0.25 rad carry lean), about an adult
    carer's shoulder height when bending to lift.
  * shoulders 0.05 m in front of the hip axis, 0.24 m either side (0.48 m centre to centre):
    an adult's back and thigh supports lie 0.25-0.45 m either side of the hip, so with the
    patient centred the forearms are 0.5-0.8 m apart and the shoulders sit between them.
  * upper arm 0.38 m (shoulder pair to elbow pair): with the hip lean it brings the forearm axis
    down to z = 0.75-1.15 m, i.e. support points at 0.8-1.2 m.
  * forearm 0.58 m (elbow pair to wrist pair), longer than a human's so it passes under the whole
    width of an adult's back or both thighs (0.35-0.45 m) with the body centred on it.
  * pad: cylinder radius 0.06 m, length 0.50 m, centred 0.30 m from the elbow (spans 0.05-0.55 m);
    frame <side>_forearm_pad at its centre, +x = forearm axis (elbow to hand), z up when the
    forearm is horizontal. The support point lies on top of the cylinder: axis 0.06 m below it.
  * masses: base 150, waist 12, torso 30, per arm 1.5 + 5.0 + 1.0 + 4.0 + 1.0 (pad) + 0.4 + 0.6 kg;
    inertias of solid boxes, cylinders and spheres of the visual sizes (positive definite,
    triangle inequality holds by construction).
  * limits: position and velocity here; acceleration, jerk and the 2R coupling in
    nursing_robot.limits.yaml. Each arm has three 2R coupled pairs (shoulder pitch/roll,
    elbow = upper-arm yaw/elbow pitch, wrist pitch/yaw); both motors of a pair drive both joints
    through a differential, so one joint alone gets the sum of the two motor torques:
    shoulder 2 x 250 = 500 N.m, elbow 2 x 120 = 240 N.m, wrist 2 x 30 = 60 N.m (effort below).
    Hip pitch 900 N.m (carries torso, arms and patient), waist yaw 300 N.m.
  * zero configuration: torso upright, upper arms hanging along -z, forearms horizontal along +x.
  * collision: every link with a body has one <collision> element equal to its visual (the solid
    its inertia is computed for); see README.md "Collision geometry".
-->
<robot name="nursing_robot">
  <link name="world"/>
  <!-- planar base: x, y translation and yaw (mecanum wheels, holonomic) -->
  <joint name="base_x" type="prismatic">
    <parent link="world"/>
    <child link="base_x_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-10" upper="10" velocity="0.8" effort="800"/>
  </joint>
  <link name="base_x_link"/>
  <joint name="base_y" type="prismatic">
    <parent link="base_x_link"/>
    <child link="base_y_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-10" upper="10" velocity="0.8" effort="800"/>
  </joint>
  <link name="base_y_link"/>
  <joint name="base_yaw" type="revolute">
    <parent link="base_y_link"/>
    <child link="base_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.1416" upper="3.1416" velocity="1" effort="300"/>
  </joint>
  <link name="base_link">
    <inertial>
      <origin xyz="0 0 0.16" rpy="0 0 0"/>
      <mass value="150"/>
      <inertia ixx="5.78" ixy="0" ixz="0" iyy="9.28" iyz="0" izz="12.5"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.16" rpy="0 0 0"/>
      <geometry><box size="0.8 0.6 0.32"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.16" rpy="0 0 0"/>
      <geometry><box size="0.8 0.6 0.32"/></geometry>
    </collision>
  </link>
  <!-- torso: waist yaw (left-right swing) on top of the base -->
  <joint name="waist_yaw" type="revolute">
    <parent link="base_link"/>
    <child link="waist_link"/>
    <origin xyz="0 0 0.32" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.5708" upper="1.5708" velocity="0.8" effort="300"/>
  </joint>
  <link name="waist_link">
    <inertial>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <mass value="12"/>
      <inertia ixx="0.1488" ixy="0" ixz="0" iyy="0.1488" iyz="0" izz="0.1176"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.14" length="0.3"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.15" rpy="0 0 0"/>
      <geometry><cylinder radius="0.14" length="0.3"/></geometry>
    </collision>
  </link>
  <!-- torso: hip pitch (forward-backward bend), positive bends forward -->
  <joint name="hip_pitch" type="revolute">
    <parent link="waist_link"/>
    <child link="torso_link"/>
    <origin xyz="0 0 0.3" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.2618" upper="0.8727" velocity="0.6" effort="900"/>
  </joint>
  <link name="torso_link">
    <inertial>
      <origin xyz="0 0 0.31" rpy="0 0 0"/>
      <mass value="30"/>
      <inertia ixx="1.402" ixy="0" ixz="0" iyy="1.13" iyz="0" izz="0.61"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0.31" rpy="0 0 0"/>
      <geometry><box size="0.26 0.42 0.62"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0.31" rpy="0 0 0"/>
      <geometry><box size="0.26 0.42 0.62"/></geometry>
    </collision>
  </link>
  <!-- ===== left arm: three 2R coupled joint pairs (shoulder, elbow, wrist) ===== -->
  <!-- 2R coupled pair "shoulder" (joint 1 of 2): two motors of 250 N.m each, joint effort = sum = 500 N.m -->
  <joint name="left_shoulder_pitch" type="revolute">
    <parent link="torso_link"/>
    <child link="left_shoulder_link"/>
    <origin xyz="0.05 0.24 0.62" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.8" upper="2.4" velocity="1.2" effort="500"/>
  </joint>
  <link name="left_shoulder_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.00294" ixy="0" ixz="0" iyy="0.00294" iyz="0" izz="0.00294"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
    </collision>
  </link>
  <!-- 2R coupled pair "shoulder" (joint 2 of 2); positive roll moves the elbow towards +y -->
  <joint name="left_shoulder_roll" type="revolute">
    <parent link="left_shoulder_link"/>
    <child link="left_upper_arm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.35" upper="1.4" velocity="1.2" effort="500"/>
  </joint>
  <link name="left_upper_arm_link">
    <inertial>
      <origin xyz="0 0 -0.19" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.0639479" ixy="0" ixz="0" iyy="0.0639479" iyz="0" izz="0.0075625"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.19" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.38"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.19" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.38"/></geometry>
    </collision>
  </link>
  <!-- 2R coupled pair "elbow" (joint 1 of 2: rotation about the upper-arm axis): two motors of 120 N.m each, joint effort 240 N.m -->
  <joint name="left_upper_arm_yaw" type="revolute">
    <parent link="left_upper_arm_link"/>
    <child link="left_elbow_link"/>
    <origin xyz="0 0 -0.38" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.4" upper="1.4" velocity="1.5" effort="240"/>
  </joint>
  <link name="left_elbow_link">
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
  <!-- 2R coupled pair "elbow" (joint 2 of 2): at zero the forearm points along +x, at 90 deg to the upper arm -->
  <joint name="left_elbow_pitch" type="revolute">
    <parent link="left_elbow_link"/>
    <child link="left_forearm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.2" upper="1.4" velocity="1.5" effort="240"/>
  </joint>
  <link name="left_forearm_link">
    <inertial>
      <origin xyz="0.29 0 0" rpy="0 0 0"/>
      <mass value="4"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.114633" iyz="0" izz="0.114633"/>
    </inertial>
    <visual>
      <origin xyz="0.29 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.05" length="0.58"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.29 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.05" length="0.58"/></geometry>
    </collision>
  </link>
  <!-- padded support cylinder: frame at the pad centre, +x = forearm axis (elbow to hand), radius 0.06 m, length 0.5 m -->
  <joint name="left_forearm_pad_joint" type="fixed">
    <parent link="left_forearm_link"/>
    <child link="left_forearm_pad"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
  </joint>
  <link name="left_forearm_pad">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.0018" ixy="0" ixz="0" iyy="0.0217333" iyz="0" izz="0.0217333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.06" length="0.5"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.06" length="0.5"/></geometry>
    </collision>
  </link>
  <!-- 2R coupled pair "wrist" (joint 1 of 2): two motors of 30 N.m each, joint effort 60 N.m -->
  <joint name="left_wrist_pitch" type="revolute">
    <parent link="left_forearm_link"/>
    <child link="left_wrist_link"/>
    <origin xyz="0.58 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1" upper="1" velocity="2" effort="60"/>
  </joint>
  <link name="left_wrist_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.000256" ixy="0" ixz="0" iyy="0.000256" iyz="0" izz="0.000256"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
  </link>
  <!-- 2R coupled pair "wrist" (joint 2 of 2) -->
  <joint name="left_wrist_yaw" type="revolute">
    <parent link="left_wrist_link"/>
    <child link="left_hand_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="2" effort="60"/>
  </joint>
  <link name="left_hand_link">
    <inertial>
      <origin xyz="0.08 0 0" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.000365" ixy="0" ixz="0" iyy="0.001325" iyz="0" izz="0.0016"/>
    </inertial>
    <visual>
      <origin xyz="0.08 0 0" rpy="0 0 0"/>
      <geometry><box size="0.16 0.08 0.03"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.08 0 0" rpy="0 0 0"/>
      <geometry><box size="0.16 0.08 0.03"/></geometry>
    </collision>
  </link>
  <!-- ===== right arm: three 2R coupled joint pairs (shoulder, elbow, wrist) ===== -->
  <!-- 2R coupled pair "shoulder" (joint 1 of 2): two motors of 250 N.m each, joint effort = sum = 500 N.m -->
  <joint name="right_shoulder_pitch" type="revolute">
    <parent link="torso_link"/>
    <child link="right_shoulder_link"/>
    <origin xyz="0.05 -0.24 0.62" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-0.8" upper="2.4" velocity="1.2" effort="500"/>
  </joint>
  <link name="right_shoulder_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.00294" ixy="0" ixz="0" iyy="0.00294" iyz="0" izz="0.00294"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.07"/></geometry>
    </collision>
  </link>
  <!-- 2R coupled pair "shoulder" (joint 2 of 2); positive roll moves the elbow towards +y -->
  <joint name="right_shoulder_roll" type="revolute">
    <parent link="right_shoulder_link"/>
    <child link="right_upper_arm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1.4" upper="0.35" velocity="1.2" effort="500"/>
  </joint>
  <link name="right_upper_arm_link">
    <inertial>
      <origin xyz="0 0 -0.19" rpy="0 0 0"/>
      <mass value="5"/>
      <inertia ixx="0.0639479" ixy="0" ixz="0" iyy="0.0639479" iyz="0" izz="0.0075625"/>
    </inertial>
    <visual>
      <origin xyz="0 0 -0.19" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.38"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 -0.19" rpy="0 0 0"/>
      <geometry><cylinder radius="0.055" length="0.38"/></geometry>
    </collision>
  </link>
  <!-- 2R coupled pair "elbow" (joint 1 of 2: rotation about the upper-arm axis): two motors of 120 N.m each, joint effort 240 N.m -->
  <joint name="right_upper_arm_yaw" type="revolute">
    <parent link="right_upper_arm_link"/>
    <child link="right_elbow_link"/>
    <origin xyz="0 0 -0.38" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.4" upper="1.4" velocity="1.5" effort="240"/>
  </joint>
  <link name="right_elbow_link">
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
  <!-- 2R coupled pair "elbow" (joint 2 of 2): at zero the forearm points along +x, at 90 deg to the upper arm -->
  <joint name="right_elbow_pitch" type="revolute">
    <parent link="right_elbow_link"/>
    <child link="right_forearm_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1.2" upper="1.4" velocity="1.5" effort="240"/>
  </joint>
  <link name="right_forearm_link">
    <inertial>
      <origin xyz="0.29 0 0" rpy="0 0 0"/>
      <mass value="4"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.114633" iyz="0" izz="0.114633"/>
    </inertial>
    <visual>
      <origin xyz="0.29 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.05" length="0.58"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.29 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.05" length="0.58"/></geometry>
    </collision>
  </link>
  <!-- padded support cylinder: frame at the pad centre, +x = forearm axis (elbow to hand), radius 0.06 m, length 0.5 m -->
  <joint name="right_forearm_pad_joint" type="fixed">
    <parent link="right_forearm_link"/>
    <child link="right_forearm_pad"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
  </joint>
  <link name="right_forearm_pad">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="1"/>
      <inertia ixx="0.0018" ixy="0" ixz="0" iyy="0.0217333" iyz="0" izz="0.0217333"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.06" length="0.5"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5708 0"/>
      <geometry><cylinder radius="0.06" length="0.5"/></geometry>
    </collision>
  </link>
  <!-- 2R coupled pair "wrist" (joint 1 of 2): two motors of 30 N.m each, joint effort 60 N.m -->
  <joint name="right_wrist_pitch" type="revolute">
    <parent link="right_forearm_link"/>
    <child link="right_wrist_link"/>
    <origin xyz="0.58 0 0" rpy="0 0 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="-1" upper="1" velocity="2" effort="60"/>
  </joint>
  <link name="right_wrist_link">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.4"/>
      <inertia ixx="0.000256" ixy="0" ixz="0" iyy="0.000256" iyz="0" izz="0.000256"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="0.04"/></geometry>
    </collision>
  </link>
  <!-- 2R coupled pair "wrist" (joint 2 of 2) -->
  <joint name="right_wrist_yaw" type="revolute">
    <parent link="right_wrist_link"/>
    <child link="right_hand_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" velocity="2" effort="60"/>
  </joint>
  <link name="right_hand_link">
    <inertial>
      <origin xyz="0.08 0 0" rpy="0 0 0"/>
      <mass value="0.6"/>
      <inertia ixx="0.000365" ixy="0" ixz="0" iyy="0.001325" iyz="0" izz="0.0016"/>
    </inertial>
    <visual>
      <origin xyz="0.08 0 0" rpy="0 0 0"/>
      <geometry><box size="0.16 0.08 0.03"/></geometry>
    </visual>
    <collision>
      <origin xyz="0.08 0 0" rpy="0 0 0"/>
      <geometry><box size="0.16 0.08 0.03"/></geometry>
    </collision>
  </link>
</robot>
