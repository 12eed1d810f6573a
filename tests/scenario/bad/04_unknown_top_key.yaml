# expect: line 4: unknown key 'timline' (did you mean 'timeline'?)
scenario: unknown_top_key
duration_s: 5
timline:
  - {at_s: 0.0, selector: D}
