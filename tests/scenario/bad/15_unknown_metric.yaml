# expect: line 5: checks[0].metric: unknown metric 't_0_100_s'
scenario: unknown_metric
duration_s: 5
checks:
  - metric: t_0_100_s
    at_most: 10
