# Hill start: where does the car begin to roll back?  Grade x adhesion x mass on the 10 % hill
# start scenario; the brake is released at 1 s with 50 % pedal.  Roll-back begins where the
# tyres cannot hold the car (adhesion below about the grade) or the launch cannot (a heavy car
# on a steep grade).  `--budget 200` makes a finer grid (at most 200 variants).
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
    count: 4
  adhesion:
    path: road.adhesion
    range: [0.2, 0.8]
    count: 4
  mass:
    path: vehicle:vehicle.mass_kg
    values: [1316, 1800]
design: grid
report:
  map: [grade, adhesion]
  worst: 3
  rank: {margin: no roll-back}
