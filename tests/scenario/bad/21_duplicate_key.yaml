# expect: line 4: duplicate key 'duration_s' (first given on line 3)
scenario: duplicate_key
duration_s: 5
duration_s: 6
