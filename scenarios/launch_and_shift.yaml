# The short smoke test for every TCU: a part-throttle standing start through 1-2-3 in 10 s.
scenario: launch_and_shift
description: >
  Brake held in D, 30 % pedal from 1 s.  The TCU must launch on clutch 1, shift 1-2 and 2-3
  (once each) within about 10 s with short, smooth shifts, and raise no DTC.
duration_s: 10
seed: 0
tcu: reference
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 30}
checks:
  - name: one 1-2 shift
    metric: shift_count
    shifts: 1-2
    equals: 1
  - name: one 2-3 shift
    metric: shift_count
    shifts: 2-3
    equals: 1
  - name: in third at the end
    always: gear == 3 and tcu_gear_target == 3
    from_s: 9.0
  # the reference TCU reaches 0.32 s, a 0 % hole and 12.9 m/s3 (torque-phase boost, hand-over
  # held one actuator lag, intervention ramped in and out); 10.5 kJ on clutch 1
  - metric: max_shift_duration_s
    at_most: 0.35
  - metric: max_torque_hole_pct
    at_most: 5
  - metric: max_shift_jerk_mps3
    at_most: 15
  - name: launch slip energy
    metric: clutch1_energy_kj
    at_most: 12
  - name: no clutch tie-up
    never: clutch1_locked and clutch2_locked and shaft1_gear != 0 and shaft2_gear != 0
  - dtc: none
