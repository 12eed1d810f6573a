# 30 % of the ENG_2 frames are lost at random (seeded): lone losses are within E2E tolerance;
# the TCU must keep shifting normally and never go to limp home.
scenario: engine_torque_drop
description: >
  From 1 s to the end, each ENG_2 frame is dropped with probability 0.3.  The TCU must keep
  shifting normally (3rd reached, shifts short) and never limp home; a short-lived ENG_2 code
  (degraded) is acceptable.
duration_s: 9
seed: 7
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 40}
faults:
  - can: drop
    message: ENG_2
    probability: 0.3
    start_s: 1.0
    label: ENG_2 lossy
checks:
  - name: never limp home
    never: tcu_limp_home == 1
  - name: third gear reached
    metric: gear_3_time_s
    at_most: 7
  - metric: max_shift_duration_s
    at_most: 0.6
  - name: UDS ENGINE_TORQUE_MSG_LOST failed and confirmed, with its snapshot
    uds_dtc: ENGINE_TORQUE_MSG_LOST
    status: [testFailed, confirmedDTC]
    after_fault: ENG_2 lossy
    snapshot: {gear.actual: [1, 2], vehicle_speed: [0, 20]}
