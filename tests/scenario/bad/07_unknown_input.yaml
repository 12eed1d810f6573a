# expect: line 7: timeline[1]: unknown key 'pedel_pct' (did you mean 'pedal_pct'?)
scenario: unknown_input
duration_s: 5
timeline:
  - {at_s: 0.0, selector: D}
  - at_s: 1.0
    pedel_pct: 20
