# The ESP's vehicle speed on ESP_BRAKE freezes inside a healthy frame (counter and CRC still
# right: a hung speed calculation, not a lost message).  The TCU must find it implausible
# against the wheel speeds and its own output speed, stop trusting it (no false wheel-slip
# torque cut) and keep shifting on the output speed.
scenario: vehicle_speed_frozen
description: >
  From 2.5 s to the end VehicleSpeed reads 12 km/h while the car keeps accelerating at 40 %
  pedal.  Once it leaves the wheel-speed range (and disagrees with the output speed) by more
  than the tolerance for the debounce time, the TCU must raise VEHICLE_SPEED_IMPLAUSIBLE,
  a latched code, go degraded (not limp home), and still shift up to 3rd.
duration_s: 12
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 40}
faults:
  - can: override_signal
    message: ESP_BRAKE
    signal: VehicleSpeed
    value: 12.0
    start_s: 2.5
    label: vehicle speed frozen
checks:
  - name: DTC vehicle speed implausible
    dtc: VEHICLE_SPEED_IMPLAUSIBLE
    after_fault: vehicle speed frozen
    reaction_ms: 1700
  - name: code latched to the end
    dtc: VEHICLE_SPEED_IMPLAUSIBLE
    latched: true
    from_s: 5.0
  - name: degraded, not limp home
    always: tcu_state == 2
    from_s: 5.0
  - name: never limp home
    never: tcu_limp_home == 1
  - name: the schedule goes on (1-2, 2-3, 3-4)
    metric: upshift_count
    at_least: 3
  - name: 3rd by 6 s (no false wheel-slip torque cut holding the car back)
    always: gear >= 3
    from_s: 6.0
  - name: still accelerating
    metric: final_speed_kmh
    at_least: 50
  - name: UDS VEHICLE_SPEED_IMPLAUSIBLE failed and confirmed, with its snapshot
    uds_dtc: VEHICLE_SPEED_IMPLAUSIBLE
    status: [testFailed, confirmedDTC]
    after_fault: vehicle speed frozen
    reaction_ms: 1800
    snapshot: {gear.actual: [1, 2], vehicle_speed: [5, 30]}   # at the first failure: a debounce later
