# A communication fault sets its DTC, the message returns and the code heals (testFailed off,
# still stored), then a tester clears the memory: nothing is stored any more and the DTC count
# DID says 0.  Everything is read over UDS, so the same checks hold for any TCU.
scenario: clear_and_heal
description: >
  ESP_WHEELS stops for 1 s at 3 s: WHEEL_SPEED_MSG_LOST must be failed and confirmed within
  300 ms, heal (testFailed 0) once the message has been back for the TCU's heal time and stay
  stored; ClearDiagnosticInformation (0x14 FFFFFF) at 7 s must be answered within P2/P2* and
  leave no DTC stored.
duration_s: 10
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 25}
  - {at_s: 6.5, uds: read_dtcs, mask: [confirmedDTC], label: before clear}
  - {at_s: 7.0, uds: clear, label: clear}
  - {at_s: 8.0, uds: read_dtcs, label: after clear}
faults:
  - can: stop
    message: ESP_WHEELS
    start_s: 3.0
    duration_s: 1.0
    label: wheel speeds lost
checks:
  - name: DTC set, failed and confirmed
    uds_dtc: WHEEL_SPEED_MSG_LOST
    status: [testFailed, confirmedDTC]
    after_fault: wheel speeds lost
    reaction_ms: 250
    poll_ms: 20
    snapshot: {gear.actual: [1, 3], vehicle_speed: [5, 40]}
  - name: healed but stored before the clear
    uds_dtc: WHEEL_SPEED_MSG_LOST
    status: [confirmedDTC, testFailedSinceLastClear]
    after_heal: wheel speeds lost
    reaction_ms: 500
    to_s: 6.9
  - name: not failed any more before the clear
    uds_dtc: WHEEL_SPEED_MSG_LOST
    status: testFailed
    reported: false
    after_heal: wheel speeds lost
    reaction_ms: 500
    to_s: 6.9
  - {name: the clear is accepted, uds_response: clear, positive: true}
  - {name: the clear answers within P2 and P2*, uds_response: clear, timing: p2}
  - name: nothing stored after the clear
    uds_dtc: any
    status: testFailedSinceLastClear
    reported: false
    from_s: 7.3
  - name: DTC count 0 after the clear
    uds_did: dtc_count
    equals: 0
    from_s: 7.5
    to_s: 9.0
  - {dtc: none, after_heal: wheel speeds lost, fault_class: WHEEL_SPEED_MSG_LOST, reaction_ms: 500}
