# MECH_SPEEDS keeps arriving but its alive counter stops (a hung sender that still transmits):
# the TCU must treat the shaft speeds as lost and hold its gear.
scenario: shaft_speed_freeze_counter
description: >
  From 4 s for 1.5 s the MECH_SPEEDS counter is frozen (CRC still right).  The TCU must reject
  the repeated counter, raise SHAFT_SPEED_MSG_LOST within 100 ms and request no
  shift while the speeds are missing.
duration_s: 9
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 40}
faults:
  - can: freeze_counter
    message: MECH_SPEEDS
    start_s: 4.0
    duration_s: 1.5
    label: counter frozen
checks:
  - name: DTC shaft speed message lost
    dtc: SHAFT_SPEED_MSG_LOST
    after_fault: counter frozen
    reaction_ms: 50
  - name: no shift while the speeds are missing
    measure: tcu_gear_target
    stat: range
    during_fault: counter frozen
    skip_ms: 100
    equals: 0
  - name: shifting resumes afterwards
    metric: gear_4_time_s
    in_range: [5.5, 9]
  - name: UDS SHAFT_SPEED_MSG_LOST failed and confirmed, with its snapshot
    uds_dtc: SHAFT_SPEED_MSG_LOST
    status: [testFailed, confirmedDTC]
    after_fault: counter frozen
    reaction_ms: 150
    poll_ms: 20
    snapshot: {vehicle_speed: [20, 40], gear.actual: [2, 2]}
  - name: UDS SHAFT_SPEED_MSG_LOST healed, still stored
    uds_dtc: SHAFT_SPEED_MSG_LOST
    status: testFailed
    reported: false
    after_heal: counter frozen
    reaction_ms: 500
  - name: UDS SHAFT_SPEED_MSG_LOST stays confirmed after healing
    uds_dtc: SHAFT_SPEED_MSG_LOST
    status: [confirmedDTC, testFailedSinceLastClear]
    after_heal: counter frozen
    reaction_ms: 500
