# expect: line 6: timeline[1].at_s: the timeline must be in time order
scenario: timeline_unsorted
duration_s: 5
timeline:
  - {at_s: 2.0, selector: D}
  - {at_s: 1.0, pedal_pct: 20}
