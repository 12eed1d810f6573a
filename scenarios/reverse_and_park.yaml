# Reverse and park: from P with the brake on, select R, creep backwards with a little throttle,
# brake to a stop and select P.  Reverse must engage only at rest, the car must move
# backwards only, and P must leave the gearbox with no drive.
scenario: reverse_and_park
description: >
  P -> R at 1 s (brake held), 15 % pedal from 2 s to 5 s, brake at 5 s, P at 7 s.  The car
  must reach 3 km/h backwards, never move forwards, stop, and no clutch may transmit in P.
duration_s: 9
requires: [reverse, park]
timeline:
  - {at_s: 0.0, selector: P, brake_pressure_bar: 30}
  - {at_s: 1.0, selector: R}
  - {at_s: 1.8, brake_pressure_bar: 0}
  - {at_s: 2.0, pedal_pct: 15}
  - {at_s: 5.0, pedal_pct: 0, brake_pressure_bar: 30}
  - {at_s: 7.0, selector: P}
checks:
  - name: reverse engaged
    eventually: gear == -1
    from_s: 1.0
    within_ms: 1500
  - name: backwards at 3 km/h or more
    measure: speed_kmh
    stat: min
    unit: km/h
    at_most: -3
  - name: never forwards
    never: speed_kmh > 0.5
  - name: stopped after braking
    always: abs(speed_kmh) < 0.3
    from_s: 6.5
  - name: no drive in P
    always: abs(clutch1_torque_nm) < 2 and abs(clutch2_torque_nm) < 2
    from_s: 8.0
  - dtc: none
