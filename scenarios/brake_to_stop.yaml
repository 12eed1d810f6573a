# Braking to a stop: from about 60 km/h the driver lifts off and brakes firmly; the TCU must
# downshift on the way down, open the clutch before the engine stalls and be in 1st at rest.
scenario: brake_to_stop
description: >
  40 % pedal to 9 s, then pedal off and 25 bar of brake from 9.5 s.  The car must stop
  (below 0.5 km/h within 6.5 s of the brake: 25 bar gives about 2.5 m/s²), the TCU must downshift at least twice on the way, the engine must
  never stall, and the TCU must have 1st selected at standstill.
duration_s: 17
requires: [downshift]
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 40}
  - {at_s: 9.0, pedal_pct: 0, ramp_s: 0.3}
  - {at_s: 9.5, brake_pressure_bar: 25, ramp_s: 0.3}
checks:
  - name: stopped
    eventually: abs(speed_kmh) < 0.5
    from_s: 9.5
    within_ms: 6500
  - name: downshifts on the way down
    metric: downshift_count
    at_least: 2
  - name: engine never stalls
    never: engine_speed_rpm < 600
    from_s: 1.0
  - name: 1st selected at standstill
    always: tcu_gear_target == 1
    from_s: 16.0
  - name: firm braking
    metric: peak_decel_mps2
    at_least: 3
  - dtc: none
