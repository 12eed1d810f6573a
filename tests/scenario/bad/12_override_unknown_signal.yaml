# expect: line 7: faults[0].signal: message 'SELECTOR' has no signal 'Lever'
scenario: override_unknown_signal
duration_s: 5
faults:
  - can: override_signal
    message: SELECTOR
    signal: Lever
    value: 1
    start_s: 1.0
