# expect: line 4: seed: expected a whole number, got 1.5
scenario: seed_not_integer
duration_s: 5
seed: 1.5
