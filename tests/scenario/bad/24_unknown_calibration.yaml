# expect: line 4: tcu.calibration: no calibration named 'golf7'
scenario: unknown_calibration
duration_s: 5
tcu: {type: reference, calibration: golf7}
