# The pump or a seal fails and line pressure drops to 30 %: the TCU must report it and stop
# shifting (a shift needs pressure for the on-coming clutch).
scenario: line_pressure_loss
description: >
  From 4 s to the end the available line pressure falls to 30 % (about 5 bar).  The TCU must
  raise LINE_PRESSURE_LOW within 1 s and request no further shift.
duration_s: 10
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 40}
faults:
  - actuator: line_pressure_loss
    factor: 0.3
    start_s: 4.0
    label: line pressure lost
checks:
  - name: DTC line pressure low
    dtc: LINE_PRESSURE_LOW
    after_fault: line pressure lost
    reaction_ms: 500
  - name: no shift request once the code is set
    measure: tcu_gear_target
    stat: range
    after: tcu_active_dtc != 0
    skip_ms: 200
    equals: 0
  - name: no clutch tie-up
    never: clutch1_locked and clutch2_locked and shaft1_gear != 0 and shaft2_gear != 0
  - name: UDS LINE_PRESSURE_LOW failed and confirmed, with its snapshot
    uds_dtc: LINE_PRESSURE_LOW
    status: [testFailed, confirmedDTC]
    after_fault: line pressure lost
    reaction_ms: 600
    snapshot: {vehicle_speed: [25, 40], gear.actual: [2, 3], engine_speed: [1500, 3000]}
