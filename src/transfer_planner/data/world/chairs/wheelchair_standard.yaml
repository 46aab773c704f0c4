# Standard adult manual wheelchair (the measures of ISO 7176-7; values of a typical standard adult chair).
# Sources and assumptions per key: src/transfer_planner/data/world/README.md ("wheelchair_standard").
# Chair frame: x forward (the way the seated person faces), y to their left, z up; origin on the floor
# under the middle of the seat's front edge. Lengths m, angles deg.
seat_height_m: 0.48          # seat surface height at the front edge: 19 in (ADA Fig. A3: 485 mm; HCPCS K0001: >= 19 in)
seat_depth_m: 0.41           # effective seat depth: 16 in, the average adult size (K0001: 15-19 in)
seat_width_m: 0.46           # effective seat width: 18 in, the average adult size (ADA Fig. A3: 18 in between footrests)
seat_thickness_m: 0.05       # sling seat and frame rail (assumption)
backrest:
  height_m: 0.41             # above the seat: 16 in (average adult 16-16.5 in); push handles then at 0.89-0.92 m (ADA: 915 mm)
  recline_deg: 8.0           # backrest angle from vertical (assumption: fixed backs of standard chairs, 95-100 deg to the seat)
  thickness_m: 0.03          # sling back (assumption)
armrests:
  height_m: 0.28             # above the seat: ADA Fig. A3 armrest 30 in (760 mm) above the floor minus the seat
  length_m: 0.30             # desk-length armrest (assumption)
  width_m: 0.05              # armrest pad (assumption)
footrest:
  clearance_m: 0.05          # lowest point above the floor: 2 in
  front_m: 0.40              # front edge ahead of the seat's front edge (ADA Fig. A3 length 42 in, see README)
  depth_m: 0.15              # footplate depth (assumption)
  thickness_m: 0.02          # footplate (assumption)
footprint:
  length_m: 1.065            # back of the rear wheels to the front of the footrests: 42 in (ADA Fig. A3)
  width_m: 0.66              # outside of the rear wheels: 26 in (ADA Fig. A3)
  front_m: 0.40              # how far the footprint reaches ahead of the seat's front edge (the footrests)
legs:
  radius_m: 0.0125           # frame tubes under the seat corners, 1 in (assumption)
wheels:
  diameter_m: 0.61           # 24 in rear wheels (assumption: the usual size of standard chairs)
  width_m: 0.03              # tyre and rim (assumption)
  axle_behind_front_m: 0.36  # axle behind the seat's front edge (assumption: under the rear of the seat)
