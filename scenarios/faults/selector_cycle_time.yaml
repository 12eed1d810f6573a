# SELECTOR is sent every 200 ms instead of 20 ms (a misconfigured gateway): the TCU must time
# the message out, report it and keep the driving range it had.
scenario: selector_cycle_time
description: >
  From 4 s for 2 s the bench sends SELECTOR every 200 ms (timeout 60 ms).  The TCU must raise
  SELECTOR_MSG_LOST within 200 ms, keep driving in D (no neutral, no limp home).
duration_s: 10
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 40}
faults:
  - can: cycle_time
    message: SELECTOR
    cycle_ms: 200
    start_s: 4.0
    duration_s: 2.0
    label: selector slow
checks:
  - name: DTC selector message lost
    dtc: SELECTOR_MSG_LOST
    after_fault: selector slow
    reaction_ms: 150
  - name: keeps driving (drive gear engaged)
    always: gear >= 1
    during_fault: selector slow
  - name: degraded, not limp home
    never: tcu_limp_home == 1
  - name: UDS SELECTOR_MSG_LOST failed and confirmed, with its snapshot
    uds_dtc: SELECTOR_MSG_LOST
    status: [testFailed, confirmedDTC]
    after_fault: selector slow
    reaction_ms: 250
    poll_ms: 20
    snapshot: {vehicle_speed: [20, 40], gear.actual: [2, 2]}
  - name: UDS SELECTOR_MSG_LOST healed, still stored
    uds_dtc: SELECTOR_MSG_LOST
    status: testFailed
    reported: false
    after_heal: selector slow
    reaction_ms: 500
  - name: UDS SELECTOR_MSG_LOST stays confirmed after healing
    uds_dtc: SELECTOR_MSG_LOST
    status: [confirmedDTC, testFailedSinceLastClear]
    after_heal: selector slow
    reaction_ms: 500
