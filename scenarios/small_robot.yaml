# The small robot variant (nursing_robot_small: shoulders at 1.02 m, 2 x 120 N*m shoulder pairs,
# 50 mm pads) lifting a 1.55 m, 48 kg woman; the patient is held lower and closer than for the
# full-size robot so that both forearms reach their supports.
# Units: lengths m, masses kg, angles deg, pressures kPa. Sections left out take their defaults
# (scenarios/README.md lists every key, its default and its range; forces_default.yaml shows them all).
patient:
  sex: female
  height_m: 1.55
  mass_kg: 48.0
  age_group: young
  mode: cooperative
bed:
  surface_height_m: 0.50
  hip_robot_m: [0.45, 0.0]
  frame: {thickness_m: 0.08}      # 0.28 m clear under the frame: the small base (0.26 m high) fits under it
chair:
  seat_height_m: 0.45
  hip_robot_m: [0.45, -1.55]      # a wheelchair past the bed's foot end (at -0.8 m it stood where her legs lie)
pressure:                         # the small robot's pads have a 50 mm outer radius
  back: {cover_radius_m: 0.05, effective_modulus_kPa: 38.0}
  thigh: {cover_radius_m: 0.05, effective_modulus_kPa: 29.0}
robot:
  urdf: nursing_robot_small       # a shipped robot's name, or a path to a .urdf (+ .limits.yaml)
  hip_robot_m: [0.45, 0.0, 0.72]
  head_side: 1
forces:
  contacts_m: {d_back: 0.27, d_thigh: 0.22}
