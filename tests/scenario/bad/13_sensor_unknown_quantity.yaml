# expect: line 6: faults[0].quantity: 'wheel_speed_kmh' is not a sensor quantity of the plant
scenario: sensor_unknown_quantity
duration_s: 5
faults:
  - sensor: stuck
    quantity: wheel_speed_kmh
    start_s: 1.0
