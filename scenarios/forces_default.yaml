# Default contact-force case: a 1.75 m, 70 kg man in a cradle hold.
# Units: lengths m, masses kg, angles deg, moments N*m. Unknown keys are errors.
subject:
  sex: male
  height_m: 1.75
  mass_kg: 70.0
  age_group: young        # young (18-25), middle (55-65), senior (>65): strength data
  table: de_leva          # de_leva | zatsiorsky | shan_bohn_chinese | path/to/table.csv
posture_deg:
  alpha: 30.0             # trunk inclination, 0 = lying flat, 90 = upright
  theta_h: 90.0           # hip flexion
  theta_k: 90.0           # knee flexion
  theta_n: 10.0           # neck flexion
contacts_m:
  d_back: 0.30            # along the upper body from the hip
  d_thigh: 0.25           # along the thigh from the hip
closure:
  kind: surrogate         # surrogate | reference | hip_moment | friction_ratio
  hip_moment_Nm: -35.0    # flexion positive (negative = extension); used when kind = hip_moment
  ratio: 0.1              # f/N at the back; used when kind = friction_ratio
mu: 0.5                   # friction coefficient for the utilization report
robot:                    # the robot's support pose and joint loads (robot: null skips them)
  urdf: null              # null = the shipped nursing_robot; or a path to a URDF (+ .limits.yaml)
  hip_robot_m: [0.55, 0.0, 0.95]   # patient hip in the robot base frame (x fwd, y left, z up), m
  head_side: 1            # +1: head towards robot +y (the left arm takes the back), -1: towards -y
