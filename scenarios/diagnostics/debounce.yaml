# Faults shorter than the TCU's debounce set no DTC; the same fault held longer does.  A
# message-lost code needs its message invalid for diagnostics.comm_fault_ms (50 ms), a speed
# plausibility code the disagreement for speed_fault_ms (300 ms).
scenario: debounce
description: >
  One ENG_1 frame with a bad CRC (invalid for about 30 ms) and a 200 ms shaft-1 speed offset
  set nothing; ENG_1 with a bad CRC for 300 ms sets ENGINE_MSG_LOST.
duration_s: 10
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 25}
faults:
  - can: bad_crc
    message: ENG_1
    start_s: 3.0
    duration_s: 0.01
    label: one bad ENG_1 frame
  - sensor: offset
    quantity: shaft1_speed_rpm
    offset: 1500
    start_s: 4.5
    duration_s: 0.2
    label: short shaft 1 offset
  - can: bad_crc
    message: ENG_1
    start_s: 7.0
    duration_s: 0.3
    label: ENG_1 bad for 300 ms
checks:
  - name: a 30 ms message loss sets nothing
    uds_dtc: ENGINE_MSG_LOST
    status: testFailedSinceLastClear
    reported: false
    below_debounce: one bad ENG_1 frame
    reaction_ms: 20
    to_s: 6.9
    poll_ms: 20
  - name: a 200 ms speed disagreement sets nothing
    uds_dtc: SHAFT1_SPEED_IMPLAUSIBLE
    status: testFailedSinceLastClear
    reported: false
    below_debounce: short shaft 1 offset
    reaction_ms: 50
    to_s: 6.0
    poll_ms: 20
  - name: nothing at all before the long fault
    uds_dtc: any
    status: testFailedSinceLastClear
    reported: false
    from_s: 0.5
    to_s: 6.9
  - name: a 300 ms message loss sets the DTC
    uds_dtc: ENGINE_MSG_LOST
    status: [testFailed, confirmedDTC]
    after_fault: ENG_1 bad for 300 ms
    reaction_ms: 250
    poll_ms: 20
    snapshot: {gear.actual: [2, 4], vehicle_speed: [20, 60]}
