# Shaft 2's speed signal drops out (the sensor sends its Error value): the TCU must treat the
# shaft speeds as lost and hold its gear rather than shift on a missing speed.
scenario: shaft2_speed_dropout
description: >
  From 4 s for 1.5 s Shaft2Speed on MECH_SPEEDS carries its Error value.  The TCU must raise
  SHAFT_SPEED_MSG_LOST within 100 ms, request no shift while it lasts, and resume.
duration_s: 10
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 40}
faults:
  - sensor: dropout
    quantity: shaft2_speed_rpm
    start_s: 4.0
    duration_s: 1.5
    label: shaft 2 speed lost
checks:
  - name: DTC shaft speeds lost
    dtc: SHAFT_SPEED_MSG_LOST
    after_fault: shaft 2 speed lost
    reaction_ms: 50
  - name: no shift while the speed is missing
    measure: tcu_gear_target
    stat: range
    during_fault: shaft 2 speed lost
    skip_ms: 100
    equals: 0
  - name: shifting resumes
    metric: gear_4_time_s
    in_range: [5.5, 10]
  - name: UDS SHAFT_SPEED_MSG_LOST failed and confirmed, with its snapshot
    uds_dtc: SHAFT_SPEED_MSG_LOST
    status: [testFailed, confirmedDTC]
    after_fault: shaft 2 speed lost
    reaction_ms: 150
    poll_ms: 20
    snapshot: {vehicle_speed: [20, 40], gear.actual: [2, 2]}
  - name: UDS SHAFT_SPEED_MSG_LOST healed, still stored
    uds_dtc: SHAFT_SPEED_MSG_LOST
    status: testFailed
    reported: false
    after_heal: shaft 2 speed lost
    reaction_ms: 500
  - name: UDS SHAFT_SPEED_MSG_LOST stays confirmed after healing
    uds_dtc: SHAFT_SPEED_MSG_LOST
    status: [confirmedDTC, testFailedSinceLastClear]
    after_heal: shaft 2 speed lost
    reaction_ms: 500
