# expect: line 6: YAML aliases (*name) are not supported
scenario: alias
duration_s: 5
timeline:
  - &start {at_s: 0.0, selector: D}
  - *start
