# expect: line 5: faults[0].can: 'explode' is not one of drop, stop
scenario: unknown_fault_kind
duration_s: 5
faults:
  - can: explode
    message: ENG_1
    start_s: 1.0
