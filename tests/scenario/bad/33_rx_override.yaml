# expect: line 5: faults[0].can: TCU_CLUTCH_CMD is sent by the TCU; on what the bench receives it can only stop, drop, delay, bad_crc
scenario: rx_override
duration_s: 5
faults:
  - can: override_signal
    message: TCU_CLUTCH_CMD
    signal: Clutch1PressureCmd
    value: 5
    start_s: 1.0
