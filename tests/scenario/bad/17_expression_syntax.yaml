# expect: line 5: checks[0].always: cannot parse condition 'gear = = 3'
scenario: expression_syntax
duration_s: 5
checks:
  - always: gear = = 3
