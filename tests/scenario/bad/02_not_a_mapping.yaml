# expect: line 2: expected a mapping, got a list
- scenario: not_a_mapping
- duration_s: 5
