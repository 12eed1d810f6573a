# expect: line 5: checks[0].dtc: 'CLUTCH_ON_FIRE' is not a fault class of the library
scenario: unknown_dtc_name
duration_s: 5
checks:
  - dtc: CLUTCH_ON_FIRE
