# expect: line 4: tcu.tcu_map: file
scenario: missing_tcu_map
duration_s: 5
tcu: {type: reference, tcu_map: no_such_tcu_map.yaml}
