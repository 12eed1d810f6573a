# MECH_TEMPS arrives 800 ms late (a congested gateway): the gap when the delay starts exceeds
# the 500 ms timeout, so the TCU must report the temperatures lost, then heal once delayed
# frames flow again, without leaving normal driving.
scenario: temps_delay
description: >
  From 3 s for 3 s every MECH_TEMPS frame goes out 800 ms late.  The TCU must raise
  TEMPERATURE_MSG_LOST within 700 ms of the fault start (the timeout is 5 x 100 ms),
  never limp home, and heal after the frames return.
duration_s: 12
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 40}
faults:
  - can: delay
    message: MECH_TEMPS
    delay_ms: 800
    start_s: 3.0
    duration_s: 3.0
    label: temps late
checks:
  - name: DTC temperature message lost
    dtc: TEMPERATURE_MSG_LOST
    after_fault: temps late
    reaction_ms: 650
  - name: degraded, not limp home
    never: tcu_limp_home == 1
  - name: healed at the end
    dtc: none
    after_heal: temps late
    fault_class: TEMPERATURE_MSG_LOST
    reaction_ms: 3000
  - name: UDS TEMPERATURE_MSG_LOST failed and confirmed, with its snapshot
    uds_dtc: TEMPERATURE_MSG_LOST
    status: [testFailed, confirmedDTC]
    after_fault: temps late
    reaction_ms: 750
    snapshot: {vehicle_speed: [15, 35], gear.actual: [2, 2]}
  - name: UDS TEMPERATURE_MSG_LOST healed, still stored
    uds_dtc: TEMPERATURE_MSG_LOST
    status: testFailed
    reported: false
    after_heal: temps late
    reaction_ms: 1000
  - name: UDS TEMPERATURE_MSG_LOST stays confirmed after healing
    uds_dtc: TEMPERATURE_MSG_LOST
    status: [confirmedDTC, testFailedSinceLastClear]
    after_heal: temps late
    reaction_ms: 1000
