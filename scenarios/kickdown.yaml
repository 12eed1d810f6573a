# Kickdown: cruising at light throttle in a high gear, the driver floors the pedal; the TCU
# must downshift at once (power-on downshift) and the car must pull much harder.
scenario: kickdown
description: >
  50 % pedal from rest to 60 km/h, then 15 % (the TCU upshifts for economy), then at 14 s the
  pedal goes to 100 % in 0.1 s.  The TCU must request a lower gear within 300 ms of the
  kickdown, complete the downshift within 0.8 s, and the acceleration must at least triple.
duration_s: 18
requires: [kickdown]
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 50}
  - {at_s: 7.0, pedal_pct: 15, ramp_s: 0.5}
  - {at_s: 14.0, pedal_pct: 100, ramp_s: 0.1}
checks:
  # timed from the driver leaving the cruise pedal: the reference TCU asks for the lower gear
  # at 91.5 % (its kickdown threshold), before the pedal reaches 95 %, so a trigger at 95 %
  # would time nothing (such a check now fails: the reaction came before its trigger)
  - name: downshift requested within 300 ms of the kickdown
    eventually: tcu_gear_target < gear
    after: pedal_pct > 20
    from_s: 13.0
    within_ms: 300
  - name: downshift done within 0.8 s
    metric: max_shift_duration_s
    shifts: down
    at_most: 0.8
  - name: light-throttle acceleration before
    measure: vehicle_accel_mps2
    stat: mean
    unit: m/s2
    from_s: 12.0
    to_s: 14.0
    at_most: 0.8
  - name: full-throttle acceleration after
    measure: vehicle_accel_mps2
    stat: mean
    unit: m/s2
    from_s: 15.0
    to_s: 17.0
    at_least: 2.4
  - dtc: none
