# expect: line 5: timeline[0].pedal_pct: 150 is above the maximum 100
scenario: pedal_out_of_range
duration_s: 5
timeline:
  - {at_s: 0.0, selector: D, pedal_pct: 150}
