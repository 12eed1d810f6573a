# Clutch 1's valve is stuck with the clutch open from power-up: the TCU must see that the
# pressure does not follow its launch command, stop using the odd shaft and launch in 2nd on
# clutch 2 (limp home).
scenario: clutch1_stuck_open
description: >
  Clutch 1 holds 0 bar whatever is commanded, from t = 0.  The TCU must raise
  CLUTCH1_PRESSURE_LOW within 1.5 s of the launch request, go to limp home, and still
  get the car moving on clutch 2 (above 15 km/h by 8 s) without ever closing clutch 1.
duration_s: 8
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 40}
faults:
  - actuator: clutch_stuck
    clutch: 1
    start_s: 0.0
    label: clutch 1 stuck open
checks:
  - name: DTC clutch 1 pressure low
    dtc: CLUTCH1_PRESSURE_LOW
    from_s: 1.0
    within_ms: 1500
  - name: limp home
    eventually: tcu_limp_home == 1
    requires: [limp_home: [hold_gear, fixed_gear]]   # a limp home that keeps driving
    from_s: 1.0
    within_ms: 1500
  - name: clutch 1 never transmits
    never: abs(clutch1_torque_nm) > 5
  - name: moving on clutch 2
    metric: final_speed_kmh
    requires: [limp_home: [hold_gear, fixed_gear]]
    at_least: 15
  - name: UDS DTC clutch 1 pressure low, confirmed, with its snapshot
    uds_dtc: CLUTCH1_PRESSURE_LOW
    status: [testFailed, confirmedDTC]
    from_s: 1.0
    within_ms: 1600
    snapshot: {vehicle_speed: [0, 5], gear.actual: [1, 1], clutch_temperatures.clutch1: [60, 120]}
