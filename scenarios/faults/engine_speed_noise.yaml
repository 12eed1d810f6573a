# Engine speed on ENG_1 carries 40 rpm of gaussian noise (a noisy crank sensor, still within
# plausibility): the TCU must filter it, shift normally and raise no DTC.
scenario: engine_speed_noise
description: >
  From 1 s to the end the engine speed sent on ENG_1 has 40 rpm (1 sigma) of seeded gaussian
  noise.  Robustness: no DTC, the 1-2 and 2-3 shifts at their usual speed and duration, no
  tie-up.
duration_s: 8
seed: 3
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 40}
faults:
  - sensor: noise
    quantity: engine_speed_rpm
    sigma: 40
    start_s: 1.0
    label: noisy crank sensor
checks:
  - dtc: none
  - name: third gear reached
    metric: gear_3_time_s
    at_most: 6
  - metric: max_shift_duration_s
    at_most: 0.6
  - name: no clutch tie-up
    never: clutch1_locked and clutch2_locked and shaft1_gear != 0 and shaft2_gear != 0
  - name: UDS no DTC pending or confirmed
    uds_dtc: any
    status: pendingDTC
    reported: false
    from_s: 0.5
