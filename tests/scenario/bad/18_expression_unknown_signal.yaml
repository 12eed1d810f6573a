# expect: line 5: checks[0].never: unknown signal 'gaer'
scenario: expression_unknown_signal
duration_s: 5
checks:
  - never: gaer == 3
