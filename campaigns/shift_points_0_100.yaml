# Calibration sweep: the full-load upshift speeds 1-2 and 2-3 of the reference TCU against the
# paper's 0-100 km/h (CONAT 2010 Table 3: 7.84 s).  The paper_table3 run is cut to 12 s and
# keeps its 0-100 km/h check, narrowed to the paper's figure +- 0.3 s, so the pass/fail map
# shows which shift points reproduce it.  `--budget 64` makes a finer grid.
campaign: shift_points_0_100
description: >
  Full-throttle 0-100 km/h against the full-load 1-2 and 2-3 upshift speeds of the calibration
  (pedal 90 % and 100 % columns), checked against the paper's 7.84 s +- 0.3 s.
base: ../scenarios/paper_table3.yaml
seed: 3
set:
  duration_s: 12
  checks[0].in_range: [7.54, 8.14]
checks: [0-100 km/h]
parameters:
  upshift_1_2_kmh:
    path:
      - calibration:schedule.upshift_kmh.1-2[5]
      - calibration:schedule.upshift_kmh.1-2[6]
    range: [26, 35]
    count: 4
  upshift_2_3_kmh:
    path:
      - calibration:schedule.upshift_kmh.2-3[5]
      - calibration:schedule.upshift_kmh.2-3[6]
    range: [44, 58]
    count: 3
design: grid
report:
  map: [upshift_1_2_kmh, upshift_2_3_kmh]
  worst: 2
  rank: {max: t_0_100_kmh_s}
  metrics: [t_0_100_kmh_s, peak_accel_mps2, gear_2_speed_kmh, gear_3_speed_kmh, max_shift_duration_s]
