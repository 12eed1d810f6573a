# expect: line 6: invalid YAML
scenario: yaml_syntax
duration_s: 5
timeline:
  - {at_s: 0.0, selector: D
checks: []
