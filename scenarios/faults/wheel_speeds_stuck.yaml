# The four wheel speeds on ESP_WHEELS freeze (a hung ESP that keeps sending a healthy frame):
# the TCU must find its output speed implausible against them and hold the gear.
scenario: wheel_speeds_stuck
description: >
  From 3 s to the end all four wheel speeds stay at their values of 3 s while the car keeps
  accelerating.  Once the output speed leaves the wheel-speed range by more than the tolerance
  for the debounce time, the TCU must raise OUTPUT_SPEED_IMPLAUSIBLE, a latched code,
  and stop shifting.
duration_s: 10
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 40}
faults:
  - {sensor: stuck, quantity: wheel_speed_fl_kmh, start_s: 3.0, label: wheel speeds stuck}
  - {sensor: stuck, quantity: wheel_speed_fr_kmh, start_s: 3.0}
  - {sensor: stuck, quantity: wheel_speed_rl_kmh, start_s: 3.0}
  - {sensor: stuck, quantity: wheel_speed_rr_kmh, start_s: 3.0}
checks:
  - name: DTC output speed implausible
    dtc: OUTPUT_SPEED_IMPLAUSIBLE
    after_fault: wheel speeds stuck
    reaction_ms: 2200
  - name: code latched to the end
    dtc: OUTPUT_SPEED_IMPLAUSIBLE
    latched: true
    from_s: 6.0
  - name: no shift once the code is set
    measure: tcu_gear_target
    stat: range
    from_s: 6.0
    equals: 0
  - name: the ESP vehicle speed is not blamed (it agrees with the output speed)
    dtc: VEHICLE_SPEED_IMPLAUSIBLE
    reported: false
  - name: UDS OUTPUT_SPEED_IMPLAUSIBLE failed and confirmed, with its snapshot
    uds_dtc: OUTPUT_SPEED_IMPLAUSIBLE
    status: [testFailed, confirmedDTC]
    after_fault: wheel speeds stuck
    reaction_ms: 2300
    snapshot: {vehicle_speed: [20, 40], gear.actual: [2, 2]}
