# Shaft 1's speed sensor reads 600 rpm high (a damaged tone wheel): the TCU must find it
# implausible against output speed x ratio, stop using the odd shaft and limp home on the even
# gears.
scenario: shaft1_speed_offset
description: >
  From 4 s the shaft 1 speed on MECH_SPEEDS carries +600 rpm.  The TCU must raise
  SHAFT1_SPEED_IMPLAUSIBLE within 1 s, go to limp home, and drive on an even gear
  (clutch 2) from then on.
duration_s: 10
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 40}
faults:
  - sensor: offset
    quantity: shaft1_speed_rpm
    offset: 600
    start_s: 4.0
    label: shaft 1 reads high
checks:
  - name: DTC shaft 1 speed implausible
    dtc: SHAFT1_SPEED_IMPLAUSIBLE
    after_fault: shaft 1 reads high
    reaction_ms: 700
  - name: limp home
    eventually: tcu_limp_home == 1
    requires: [limp_home: [hold_gear, fixed_gear]]   # a limp home that keeps driving
    after_fault: shaft 1 reads high
    within_ms: 1000
  - name: drives on the even shaft only
    always: clutch1_torque_nm < 5 and (gear == 2 or gear == 4 or gear == 6)
    from_s: 6.0
  - name: still driving
    metric: final_speed_kmh
    at_least: 30
  - name: UDS SHAFT1_SPEED_IMPLAUSIBLE failed and confirmed, with its snapshot
    uds_dtc: SHAFT1_SPEED_IMPLAUSIBLE
    status: [testFailed, confirmedDTC]
    after_fault: shaft 1 reads high
    reaction_ms: 800
    snapshot: {vehicle_speed: [20, 40], gear.actual: [2, 2], engine_speed: [1500, 2800]}
