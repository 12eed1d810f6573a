# Worst-case search on the hill start: differential evolution (scipy) looks for the grade,
# adhesion and mass that roll the car back furthest, within 20 runs of 6 s.  The grade is
# kept to 0-15 %, where the grid of hill_start.yaml still passes at 10 %.  `--budget 100`
# searches longer.
campaign: hill_start_worst
description: >
  Minimise the margin of the no-roll-back check over grade 0-15 %, adhesion 0.3-0.8 and mass
  1200-1900 kg: the hill start closest to (or furthest past) rolling back.
base: ../scenarios/launch_grade10.yaml
seed: 4
set:
  duration_s: 6
checks: [no roll-back]
parameters:
  grade:
    path: road.grade_pct
    range: [0, 15]
  adhesion:
    path: road.adhesion
    range: [0.3, 0.8]
  mass:
    path: vehicle:vehicle.mass_kg
    range: [1200, 1900]
search:
  minimise_margin: no roll-back
  budget: 20
  population: 5
report:
  map: [grade, mass]
  worst: 2
  metrics: [vmax_kmh, clutch1_peak_temp_c]
