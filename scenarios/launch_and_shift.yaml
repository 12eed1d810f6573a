# The short smoke test for every TCU: a part-throttle standing start through 1-2-3 in 10 s.
scenario: launch_and_shift
description: >
  Brake held in D, 30 % pedal from 1 s.  The TCU must launch on clutch 1, shift 1-2 and 2-3
  (once each) within about 10 s with short, smooth shifts, and raise no DTC.
duration_s: 10
requires: [launch, upshift]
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
  # Shift metrics span request to settled lock-up (scenarios/README.md "Shift metrics"), so the
  # lock-up clunk counts.  The reference TCU (shaped lock-up: the slip rate fades with the slip,
  # the intervention does most of the engine's deceleration so the clutch torque the wheels
  # feel stays near the driver's) reaches 0.48 s to lock, 0.54 s to settled, an 8 % hole (the
  # last of the inertia torque at the lock), a 25 % surge (the torque-phase boost arrives ahead
  # of the hand-over) and 12.8 m/s3; 10.5 kJ on clutch 1.  (Before issue 13 the metrics stopped
  # at the lock: 0.32 s, "0 %" and "12.9 m/s3" hid an 84 m/s3 clunk.)
  - metric: max_shift_duration_s
    at_most: 0.5
  - metric: max_shift_settle_s
    at_most: 0.6
  - metric: max_torque_hole_pct
    at_most: 10
  - metric: max_torque_surge_pct
    at_most: 30
  - metric: max_shift_jerk_mps3
    at_most: 15
  # Preselections are judged like shifts: the plant's cone force profile (issue 28) keeps them
  # at 5.8 m/s3 against the reference TCU (21.9 with cones that grip and let go at once).
  - metric: max_preselect_jerk_mps3
    at_most: 15
  # The launch is judged like the shifts too (scenarios/README.md "Launch metrics"): the
  # reference TCU's shaped launch lock-up reaches 9.9 m/s3 from pedal to settled and a 33 Nm
  # step at the lock (39 m/s3 and 240 Nm before issue 28).
  - metric: launch_peak_jerk_mps3
    at_most: 15
  - metric: launch_lockup_step_nm
    at_most: 60
  - name: launch slip energy
    metric: clutch1_energy_kj
    at_most: 12
  - name: no clutch tie-up
    never: clutch1_locked and clutch2_locked and shaft1_gear != 0 and shaft2_gear != 0
  - dtc: none
