# The paper's full-throttle standing start (CONAT 2010, Table 3 and Figures 10-12).
#
# 60 s at full throttle from rest in D; the bands are the paper's simulation results with the
# tolerances of the task (0-100 km/h is given a wide band: the paper's 7.84 s is not consistent
# with its own 0-400 m figure; an independent faithful model gives about 7.0 s).
scenario: paper_table3
description: >
  Full-throttle standing start for 60 s; checks peak acceleration, 0-100 km/h, 0-400 m,
  0-1000 m, top speed and the 6th-gear engagement speed against the paper's Table 3.
duration_s: 60
requires: [launch, upshift]
seed: 0
tags: [slow]
tcu: {type: reference, calibration: paper_dsg}
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 100}
checks:
  - name: peak acceleration (Table 3, 1st gear)
    metric: peak_accel_mps2
    within: {target: 7.6, tolerance: 0.2}
  - name: 0-100 km/h
    metric: t_0_100_kmh_s
    in_range: [6.6, 8.1]
  - name: 0-400 m
    metric: t_0_400_m_s
    within: {target: 15.07, tolerance: 0.4}
  - name: 0-1000 m
    metric: t_0_1000_m_s
    within: {target: 28.09, tolerance: 0.6}
  - name: top speed
    metric: vmax_kmh
    within: {target: 207.5, tolerance: 3}
  - name: 6th gear engaged at
    metric: gear_6_speed_kmh
    within: {target: 140, tolerance: 10}
  - name: five upshifts, no downshift
    metric: upshift_count
    equals: 5
  - metric: downshift_count
    equals: 0
  - metric: max_shift_duration_s
    at_most: 0.8
  - name: no clutch tie-up
    never: clutch1_locked and clutch2_locked and shaft1_gear != 0 and shaft2_gear != 0
  - dtc: none
