# expect: line 5: timeline[0].ramp_s: ramp_s needs a continuous input in the same entry
scenario: ramp_without_input
duration_s: 5
timeline:
  - {at_s: 0.0, selector: D, ramp_s: 1.0}
