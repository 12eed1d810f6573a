# ESP_WHEELS stops: the TCU must notice the missing wheel speeds (DTC within its debounce) and
# keep driving on substitute values (degraded, not limp home).
scenario: wheel_speed_lost
description: >
  The bench stops sending ESP_WHEELS at 5 s for 2 s.  The TCU must raise
  WHEEL_SPEED_MSG_LOST (0x0104) within 200 ms, stay out of limp home, and heal the code after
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
    within_ms: 200
  - name: degraded, not limp home
    never: tcu_limp_home == 1
  - name: the code heals after the message returns
    always: tcu_active_dtc == 0
    from_s: 9.0
  - name: still accelerating
    metric: final_speed_kmh
    at_least: 50
  - name: UDS WHEEL_SPEED_MSG_LOST failed and confirmed, with its snapshot
    uds_dtc: WHEEL_SPEED_MSG_LOST
    status: [testFailed, confirmedDTC]
    after_fault: wheel speeds lost
    within_ms: 300
    poll_ms: 20
    snapshot: {vehicle_speed: [25, 45], gear.actual: [3, 3], engine_speed: [1200, 2200]}
  - name: UDS WHEEL_SPEED_MSG_LOST healed, still stored
    uds_dtc: WHEEL_SPEED_MSG_LOST
    status: testFailed
    reported: false
    from_s: 9.0
  - name: UDS WHEEL_SPEED_MSG_LOST stays confirmed after healing
    uds_dtc: WHEEL_SPEED_MSG_LOST
    status: [confirmedDTC, testFailedSinceLastClear]
    from_s: 9.0
