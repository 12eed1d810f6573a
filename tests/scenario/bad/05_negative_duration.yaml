# expect: line 3: duration_s: must be greater than 0
scenario: negative_duration
duration_s: -5
