# expect: line 11: checks[0].after_fault: no fault labelled 'lost wheels'
scenario: unknown_fault_label
duration_s: 5
faults:
  - can: stop
    message: ESP_WHEELS
    start_s: 1.0
    label: wheels lost
checks:
  - dtc: any
    after_fault: lost wheels
