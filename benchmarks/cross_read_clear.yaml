# Cross-process UDS in real time: the bench reads and clears the DTCs of a TCU in another
# process (benchmarks/bench_cross_process.py, run "uds").  Standing in P, so VM stalls matter little.
scenario: cross_read_clear
duration_s: 5
timeline:
  - {at_s: 2.2, uds: read_dtcs, mask: confirmedDTC, label: before clear}
  - {at_s: 2.5, uds: clear, label: clear}
  - {at_s: 3.0, uds: read_dtcs, label: after clear}
  - {at_s: 4.6, uds: read_dtcs, label: at the end}
faults:
  - {can: stop, message: ESP_WHEELS, start_s: 1.0, duration_s: 0.4, label: wheels lost}
  - {can: stop, message: ESP_BRAKE, start_s: 3.5, duration_s: 0.4, label: brake lost}
checks:
  - name: wheel speed DTC read over UDS
    uds_dtc: WHEEL_SPEED_MSG_LOST
    status: [testFailed, confirmedDTC]
    after_fault: wheels lost
    within_ms: 1000
    poll_ms: 50
  - {name: clear accepted, uds_response: clear, positive: true}
  - name: wheel speed DTC gone after the clear
    uds_dtc: WHEEL_SPEED_MSG_LOST
    status: testFailedSinceLastClear
    reported: false
    from_s: 2.9
    to_s: 3.4
  - name: brake DTC after the clear
    uds_dtc: BRAKE_MSG_LOST
    status: confirmedDTC
    after_fault: brake lost
    within_ms: 1000
    poll_ms: 50
