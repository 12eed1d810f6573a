# Tip-in / tip-out: cruise at light throttle, lift off completely, then tip back in.  Load
# changes through the driveline must stay smooth and must not cause a shift hunt.
scenario: tip_in_tip_out
description: >
  20 % pedal from rest to 6 s, pedal off (0.2 s ramp) to 9 s, 60 % tip-in (0.1 s) to 13 s.
  No DTC, no shift hunting (at most 6 shifts), jerk within comfort limits during shifts,
  and the car accelerates again after the tip-in.
duration_s: 13
requires: [upshift]
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 20}
  - {at_s: 6.0, pedal_pct: 0, ramp_s: 0.2}
  - {at_s: 9.0, pedal_pct: 60, ramp_s: 0.1}
checks:
  - name: no shift hunting
    metric: shift_count
    at_most: 6
  - metric: max_shift_jerk_mps3
    at_most: 75
  - name: decelerates on tip-out
    measure: vehicle_accel_mps2
    stat: mean
    unit: m/s2
    from_s: 6.5
    to_s: 8.5
    at_most: 0
  - name: accelerates after tip-in
    measure: vehicle_accel_mps2
    stat: mean
    unit: m/s2
    from_s: 9.5
    to_s: 12.5
    at_least: 1.0
  - name: engine never stalls
    never: engine_speed_rpm < 600
    from_s: 1.0
  - dtc: none
