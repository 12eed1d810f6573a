# expect: line 5: checks[0]: needs exactly one limit
scenario: two_limits
duration_s: 5
checks:
  - metric: vmax_kmh
    at_most: 10
    at_least: 5
