# Coast-down: accelerate to 100 km/h, shift to N and let the car roll.  With both clutches
# open the deceleration near 100 km/h is set by rolling resistance and drag: the paper's
# analytic value is 0.423 m/s2 (568 N on 1316 kg x 1.02); the gearbox's open-clutch and
# shaft drag add a little.
scenario: coast_down
description: >
  Full throttle from 1 s, lift at 8.2 s (about 100 km/h), N at 8.5 s.  The mean deceleration
  over 9.5-11.5 s must match the analytic 0.423 m/s2 within 10 %, with both clutches open.
duration_s: 12
requires: [upshift]
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 100}
  - {at_s: 8.2, pedal_pct: 0}
  - {at_s: 8.5, selector: N}
checks:
  - name: coasting near 100 km/h
    measure: speed_kmh
    stat: mean
    unit: km/h
    from_s: 9.5
    to_s: 11.5
    within: {target: 100, tolerance: 5}
  - name: coast-down deceleration (paper 0.423 m/s2)
    measure: -vehicle_accel_mps2
    stat: mean
    unit: m/s2
    from_s: 9.5
    to_s: 11.5
    within_percent: {target: 0.423, percent: 10}
  - name: clutches open in N (drag only)
    always: abs(clutch1_torque_nm) < 5 and abs(clutch2_torque_nm) < 5
    from_s: 9.0
  - dtc: none
