# Hill start: where does the car begin to roll back?  Grade x adhesion x mass (56 variants) on
# the 10 % hill start scenario: the brake is released at 1 s while the pedal goes to 50 %.
# Roll-back begins where the launch clutch cannot take the car's weight on the grade before it
# moves, or where the tyres cannot hold it at all (low adhesion on a steep grade).
# `--budget 400` makes a finer grid (at most 400 variants).
campaign: hill_start
description: >
  Grade x adhesion x vehicle mass around the launch_grade10 hill start: the pass/fail map shows
  where the car rolls back more than 0.5 km/h after the brake is released.
base: ../scenarios/launch_grade10.yaml
seed: 1
set:
  duration_s: 6
checks: [no roll-back, 20 km/h within 6 s]
parameters:
  grade:
    path: road.grade_pct
    range: [0, 30]
    count: 7
  adhesion:
    path: road.adhesion
    range: [0.15, 0.6]
    count: 4
  mass:
    path: vehicle:vehicle.mass_kg
    values: [1316, 1800]
design: grid
report:
  map: [grade, adhesion]
  worst: 3
  rank: {margin: no roll-back}
  metrics: [vmax_kmh, distance_m, clutch1_peak_temp_c, clutch1_energy_kj, gear_2_time_s]
