# ESP_BRAKE's counter jumps by 5 every frame (frames lost upstream): the TCU must reject the
# jumps, report the brake message lost and keep driving (degraded).
scenario: brake_skip_counter
description: >
  From 4 s for 2 s the ESP_BRAKE alive counter advances by 5 per frame.  The TCU must raise
  BRAKE_MSG_LOST within 200 ms, not go to limp home, and heal after the fault.
duration_s: 10
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 40}
faults:
  - can: skip_counter
    message: ESP_BRAKE
    step: 5
    start_s: 4.0
    duration_s: 2.0
    label: counter jumps
checks:
  - name: DTC brake message lost
    dtc: BRAKE_MSG_LOST
    after_fault: counter jumps
    reaction_ms: 150
  - name: degraded, not limp home
    never: tcu_limp_home == 1
  - name: healed after the fault
    dtc: none
    after_heal: counter jumps
    fault_class: BRAKE_MSG_LOST
    reaction_ms: 1000
  - name: UDS BRAKE_MSG_LOST failed and confirmed, with its snapshot
    uds_dtc: BRAKE_MSG_LOST
    status: [testFailed, confirmedDTC]
    after_fault: counter jumps
    reaction_ms: 250
    poll_ms: 20
    snapshot: {vehicle_speed: [20, 40], gear.actual: [2, 2], engine_speed: [1500, 2600]}
  - name: UDS BRAKE_MSG_LOST healed, still stored
    uds_dtc: BRAKE_MSG_LOST
    status: testFailed
    reported: false
    after_heal: counter jumps
    reaction_ms: 500
  - name: UDS BRAKE_MSG_LOST stays confirmed after healing
    uds_dtc: BRAKE_MSG_LOST
    status: [confirmedDTC, testFailedSinceLastClear]
    after_heal: counter jumps
    reaction_ms: 500
