# ENG_1 arrives with a wrong CRC: the TCU must reject every frame, raise ENGINE_MSG_LOST and
# hold its gear (no shift without a trustworthy engine speed and torque).
scenario: engine_msg_bad_crc
description: >
  From 4 s for 2 s every ENG_1 frame carries a corrupted CRC byte.  The TCU must raise
  ENGINE_MSG_LOST within 200 ms and request no shift while it is active.
duration_s: 10
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 30}
faults:
  - can: bad_crc
    message: ENG_1
    start_s: 4.0
    duration_s: 2.0
    label: ENG_1 CRC wrong
checks:
  - name: DTC engine message lost
    dtc: ENGINE_MSG_LOST
    after_fault: ENG_1 CRC wrong
    reaction_ms: 150
  - name: gear held while the engine message is invalid
    measure: tcu_gear_target
    stat: range
    during_fault: ENG_1 CRC wrong
    skip_ms: 200
    equals: 0
  - name: UDS ENGINE_MSG_LOST failed and confirmed, with its snapshot
    uds_dtc: ENGINE_MSG_LOST
    status: [testFailed, confirmedDTC]
    after_fault: ENG_1 CRC wrong
    reaction_ms: 250
    poll_ms: 20
    snapshot: {vehicle_speed: [15, 30], gear.actual: [2, 2], engine_speed: [1000, 2500]}
  - name: UDS ENGINE_MSG_LOST healed, still stored
    uds_dtc: ENGINE_MSG_LOST
    status: testFailed
    reported: false
    after_heal: ENG_1 CRC wrong
    reaction_ms: 500
  - name: UDS ENGINE_MSG_LOST stays confirmed after healing
    uds_dtc: ENGINE_MSG_LOST
    status: [confirmedDTC, testFailedSinceLastClear]
    after_heal: ENG_1 CRC wrong
    reaction_ms: 500
