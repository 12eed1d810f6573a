# ESP_WHEELS stops: the TCU must notice the missing wheel speeds (DTC within its debounce) and
# keep driving on substitute values (degraded, not limp home).
scenario: wheel_speed_lost
description: >
  The bench stops sending ESP_WHEELS at 5 s for 2 s.  The TCU must raise
  WHEEL_SPEED_MSG_LOST within 200 ms, stay out of limp home, and heal the code after
  the message returns.
duration_s: 12
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 40}
faults:
  - can: stop
    message: ESP_WHEELS
    start_s: 5.0
    duration_s: 2.0
    label: wheel speeds lost
checks:
  - name: DTC wheel speed message lost
    dtc: WHEEL_SPEED_MSG_LOST
    after_fault: wheel speeds lost
    reaction_ms: 150
  - name: degraded, not limp home
    never: tcu_limp_home == 1
  - name: the code heals after the message returns
    dtc: none
    after_heal: wheel speeds lost
    fault_class: WHEEL_SPEED_MSG_LOST
    reaction_ms: 1000
  - name: still accelerating
    metric: final_speed_kmh
    at_least: 50
  - name: UDS WHEEL_SPEED_MSG_LOST failed and confirmed, with its snapshot
    uds_dtc: WHEEL_SPEED_MSG_LOST
    status: [testFailed, confirmedDTC]
    after_fault: wheel speeds lost
    reaction_ms: 250
    poll_ms: 20
    snapshot: {vehicle_speed: [25, 45], gear.actual: [3, 3], engine_speed: [1200, 2200]}
  - name: UDS WHEEL_SPEED_MSG_LOST healed, still stored
    uds_dtc: WHEEL_SPEED_MSG_LOST
    status: testFailed
    reported: false
    after_heal: wheel speeds lost
    reaction_ms: 1000
  - name: UDS WHEEL_SPEED_MSG_LOST stays confirmed after healing
    uds_dtc: WHEEL_SPEED_MSG_LOST
    status: [confirmedDTC, testFailedSinceLastClear]
    after_heal: wheel speeds lost
    reaction_ms: 1000
