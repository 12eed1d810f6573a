# expect: line 5: timeline[0].selector: 'X' is not one of P, R, N, D, S
scenario: bad_selector
duration_s: 5
timeline:
  - {at_s: 0.0, selector: X}
