# The bench's vehicle-bus channel goes bus-off for 1 s: the TCU loses engine, ESP and selector
# data at once, and the engine ECU (the bench) loses the torque intervention request.
scenario: vehicle_bus_silence
description: >
  From 5 s for 1 s the bench's vehicle channel is silent both ways.  The bench must release any
  torque intervention (TCU_ENG_REQ timeout -> 'none') and the gearbox must not shift while the
  TCU is blind.  TCU_STATUS is silent too, so the TCU's report is checked when the bus returns:
  all five vehicle-bus messages stored as lost, limp home, and healed a while later.
duration_s: 10
timeline:
  - {at_s: 0.0, selector: D, brake_pressure_bar: 30}
  - {at_s: 0.8, brake_pressure_bar: 0}
  - {at_s: 1.0, pedal_pct: 40}
faults:
  - can: silence
    bus: vehicle
    start_s: 5.0
    duration_s: 1.0
    label: vehicle bus-off
checks:
  - name: five vehicle-bus messages reported lost when the bus returns
    eventually: tcu_dtc_count >= 5
    from_s: 6.0
    within_ms: 300
  - name: limp home reported when the bus returns
    eventually: tcu_limp_home == 1
    requires: [limp_home: [hold_gear, fixed_gear]]   # a limp home that keeps driving
    from_s: 6.0
    within_ms: 300
  - name: healed two seconds later
    always: tcu_active_dtc == 0 and tcu_state == 1
    from_s: 8.0
  - name: intervention released while the request is missing
    always: engine_intervention == 0
    during_fault: vehicle bus-off
    skip_ms: 50
  # (skip 150 ms: the 4th-gear preselection started before the fault ends at 5.10 s, its
  # cone's torque building and releasing along the plant's force profile, issue 28)
  - name: the plant sees no shift while the bus is off
    measure: shaft1_gear + 10 * shaft2_gear
    stat: range
    during_fault: vehicle bus-off
    skip_ms: 150
    equals: 0
  - name: UDS ENGINE_MSG_LOST failed and confirmed, with its snapshot
    uds_dtc: ENGINE_MSG_LOST
    status: [testFailed, confirmedDTC]
    from_s: 6.0
    within_ms: 1000
    snapshot: {vehicle_speed: [25, 45], gear.actual: [3, 3]}
