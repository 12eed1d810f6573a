# A hill start on a 10 % grade: the car must not roll back when the brake is released, must
# pull away under part throttle and keep the launch clutch within its thermal limits.
scenario: launch_grade10
description: >
  On a 10 % uphill grade, brake held in D, released at 1.0 s while the pedal goes to 50 %.
  No roll-back beyond 0.5 km/h, 20 km/h within 6 s of the launch, 1-2 shift done, clutch 1
  below 200 degC.
duration_s: 10
requires: [launch, grade_hold]
road: {grade_pct: 10, adhesion: 0.8}
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 40}
  - {at_s: 1.0, brake_pressure_bar: 0, pedal_pct: 50}
checks:
  - name: no roll-back
    measure: speed_kmh
    stat: min
    unit: km/h
    at_least: -0.5
  - name: 20 km/h within 6 s
    eventually: speed_kmh >= 20
    from_s: 1.0
    within_ms: 6000
  - name: shifted to 2nd
    metric: gear_2_time_s
    at_most: 8
  - metric: clutch1_peak_temp_c
    at_most: 200
  - dtc: none
