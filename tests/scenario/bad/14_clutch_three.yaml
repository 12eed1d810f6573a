# expect: line 6: faults[0].clutch: 3 is above the maximum 2
scenario: clutch_three
duration_s: 5
faults:
  - actuator: clutch_stuck
    clutch: 3
    start_s: 1.0
