# expect: line 6: checks[0].never: unknown signal 'valid.TCU_NOPE'
scenario: unknown_valid_message
duration_s: 5
checks:
  - name: a message the bench does not receive
    never: valid.TCU_NOPE == 0
