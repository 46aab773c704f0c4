# A passive (non-cooperating) patient: a 1.75 m, 70 kg man who does not hold the posture with
# his hip muscles (unconscious, sedated or paralysed): only the passive elastic hip moment acts
# (Riener & Edrich 1999; closure PassiveHip). Such a person folds at the hip unless the contacts
# sit close to it: at the default forces case (alpha 30, hip 90, contacts 0.30 / 0.25 m) both
# contacts would need more friction than mu = 0.5 gives; closer contacts and a deeper hip
# flexion hold him. `transfer-planner plan` on this scenario exits 3 naming human/passive/dead_point:
# on the way from lying flat to any cradle carry (hip flexion >= 60 deg) the hip passes the point
# where it and both contacts are collinear (hip flexion atan(e_b/d_b) + atan(e_t/d_t) <= 57.5 deg
# here), where the squeeze cannot change the hip moment and a passive hip folds (planning.nlp).
# Units: lengths m, masses kg, angles deg, pressures kPa. Sections left out take their defaults
# (scenarios/README.md lists every key, its default and its range; forces_default.yaml shows them all).
patient:
  sex: male
  height_m: 1.75
  mass_kg: 70.0
  age_group: young
  mode: passive
limits:
  strength_fraction: 0.0          # no active hip moment
forces:                           # no closure kind: the passive hip moment closes the system
  posture_deg: {alpha: 25.0, theta_h: 100.0, theta_k: 90.0, theta_n: 10.0}
  contacts_m: {d_back: 0.20, d_thigh: 0.15}
