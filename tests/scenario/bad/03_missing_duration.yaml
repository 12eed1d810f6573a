# expect: missing required key 'duration_s'
scenario: missing_duration
timeline:
  - {at_s: 0.0, selector: D}
