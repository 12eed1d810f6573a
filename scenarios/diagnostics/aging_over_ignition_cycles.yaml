# Operation cycles are ignition cycles: a confirmed DTC whose test then passes in three ignition
# cycles in a row ages out of the memory (the calibration's diagnostics.aging_cycles), and its
# pending bit clears after the first cycle without the fault.  The car stands in P throughout.
scenario: aging_over_ignition_cycles
description: >
  ESP_BRAKE is stopped for 0.5 s at 1 s: BRAKE_MSG_LOST is confirmed.  Ignition off and on at
  3 s, 5 s, 7 s and 9 s: pendingDTC clears at the end of the first cycle without the fault,
  confirmedDTC stays until the third such cycle ends (9 s), then the DTC is erased.
duration_s: 11
timeline:
  - {at_s: 3.0, ignition: off}
  - {at_s: 3.5, ignition: on}
  - {at_s: 5.0, ignition: off}
  - {at_s: 5.5, ignition: on}
  - {at_s: 7.0, ignition: off}
  - {at_s: 7.5, ignition: on}
  - {at_s: 9.0, ignition: off}
  - {at_s: 9.5, ignition: on}
  - {at_s: 10.5, uds: read_extended, dtc: BRAKE_MSG_LOST, label: counters at the end}
faults:
  - can: stop
    message: ESP_BRAKE
    start_s: 1.0
    duration_s: 0.5
    label: brake message lost
checks:
  - name: confirmed in the first cycle
    uds_dtc: BRAKE_MSG_LOST
    status: [testFailed, confirmedDTC, pendingDTC]
    after_fault: brake message lost
    reaction_ms: 250
    poll_ms: 20
    snapshot: {gear.actual: [0, 0], vehicle_speed: [0, 1]}
  - name: pending until the end of the first cycle without the fault
    uds_dtc: BRAKE_MSG_LOST
    status: pendingDTC
    from_s: 3.6
    to_s: 4.9
  - name: not pending after a cycle without the fault
    uds_dtc: BRAKE_MSG_LOST
    status: pendingDTC
    reported: false
    from_s: 5.1
    to_s: 8.9
  - name: still confirmed through three aging cycles
    uds_dtc: BRAKE_MSG_LOST
    status: confirmedDTC
    from_s: 8.0
    before_aging: brake message lost
    reaction_ms: 100
  - name: aged out after the third cycle without the fault
    uds_dtc: BRAKE_MSG_LOST
    status: testFailedSinceLastClear
    reported: false
    after_aging: brake message lost
    reaction_ms: 100
  - {name: extended data readable after aging, uds_response: counters at the end, positive: true}
