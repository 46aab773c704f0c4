# Upholstered armchair of a care home or ward (no standard found; typical values, checked against
# ANSUR II seated anthropometry: src/transfer_planner/data/world/README.md ("armchair")).
# Chair frame as in wheelchair_standard.yaml. Lengths m, angles deg.
seat_height_m: 0.45          # top of the seat cushion at its front edge (assumption; see README)
seat_depth_m: 0.48           # seat cushion depth (assumption; see README)
seat_width_m: 0.52           # between the armrests (assumption; see README)
seat_thickness_m: 0.15       # cushion and seat frame (assumption)
backrest:
  height_m: 0.62             # above the seat: shoulders supported (assumption; see README)
  recline_deg: 15.0          # from vertical (assumption)
  thickness_m: 0.12          # upholstered back (assumption)
armrests:
  height_m: 0.22             # above the seat (assumption; see README)
  length_m: 0.50             # full-length arms, ending 2 cm behind the seat front (assumption)
  width_m: 0.10              # upholstered arms (assumption)
footrest: null
footprint:
  length_m: 0.82             # overall depth: seat, reclined back and front rail (assumption)
  width_m: 0.75              # overall width: seat plus both arms (0.52 + 2 x 0.10) plus upholstery
  front_m: 0.03              # the front rail ahead of the seat edge (assumption)
legs:
  radius_m: 0.02             # wooden legs (assumption)
wheels: null
