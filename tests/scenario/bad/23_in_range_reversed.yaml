# expect: line 6: checks[0].in_range: in_range minimum 5 is above its maximum 3
scenario: in_range_reversed
duration_s: 5
checks:
  - metric: vmax_kmh
    in_range: [5, 3]
