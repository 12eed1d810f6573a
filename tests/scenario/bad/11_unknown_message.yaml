# expect: line 6: faults[0].message: no bus carries a message 'TCU_CLUTCH_CMDX'
scenario: unknown_message
duration_s: 5
faults:
  - can: stop
    message: TCU_CLUTCH_CMDX
    start_s: 1.0
