# expect: line 5: timeline[0].at_s: 9 s is beyond the run's duration (5 s)
scenario: beyond_duration
duration_s: 5
timeline:
  - {at_s: 9, pedal_pct: 10}
