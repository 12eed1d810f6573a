# expect: line 5: checks[0]: the check's window is empty (4 s to 3 s)
scenario: empty_window
duration_s: 5
checks:
  - always: gear == 1
    from_s: 4
    to_s: 3
